"""Numba kernels of the pipeline's own glue (not stage variants): primitive
assembly, the window transform fused with culling, the split of visible
pixels, renormalisation, scatters, and the frame buffer's conversion to
8 bits.  Each does in one parallel pass over memory what the readable NumPy
in :mod:`.pipeline` does in several; both are tested equal
(tests/test_render3d.py).  Compiled on first use and cached on disk."""

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, parallel=True)
def to_image(colour, out):
    """out[j, i, c] = rint(clamp(colour, 0, 1) * 255) as uint8."""
    h, w, c = colour.shape
    for j in numba.prange(h):
        for i in range(w):
            for k in range(c):
                v = colour[j, i, k]
                if v < 0.0:
                    v = 0.0
                elif v > 1.0:
                    v = 1.0
                out[j, i, k] = np.uint8(np.rint(v * 255.0))


@numba.njit(cache=True, nogil=True, parallel=True)
def assemble(clip, attrs, tris, xyzw_out, attrs_out):
    """Primitive assembly: gather the clip coordinates and attributes of
    each indexed triangle's three vertices."""
    k = attrs.shape[1]
    for t in numba.prange(tris.shape[0]):
        for c in range(3):
            v = tris[t, c]
            for r in range(4):
                xyzw_out[t, c, r] = clip[v, r]
            for a in range(k):
                attrs_out[t, c, a] = attrs[v, a]


@numba.njit(cache=True, nogil=True, parallel=True)
def window_orientation(xyzw, x0, y0, hw, hh, scale, xy, z, inv_w, area_sign):
    """Perspective division and the viewport transform of (M, 3, 4) clip
    vertices (the expressions of :func:`workbench.render3d.pipeline._ndc_to_window`) fused with the sign
    of each triangle's snapped signed area (+1 counter-clockwise, -1
    clockwise, 0 degenerate), computed exactly as
    :func:`workbench.stages.raster.signed_area2` does (rint to the
    fixed-point grid, int64 cross product)."""
    for t in numba.prange(xyzw.shape[0]):
        for k in range(3):
            w = xyzw[t, k, 3]
            xy[t, k, 0] = x0 + (xyzw[t, k, 0] / w + 1.0) * hw
            xy[t, k, 1] = y0 + (xyzw[t, k, 1] / w + 1.0) * hh
            z[t, k] = (xyzw[t, k, 2] / w + 1.0) / 2.0
            inv_w[t, k] = 1.0 / w
        ax = np.int64(np.rint(xy[t, 0, 0] * scale))
        ay = np.int64(np.rint(xy[t, 0, 1] * scale))
        bx = np.int64(np.rint(xy[t, 1, 0] * scale)) - ax
        by = np.int64(np.rint(xy[t, 1, 1] * scale)) - ay
        cx = np.int64(np.rint(xy[t, 2, 0] * scale)) - ax
        cy = np.int64(np.rint(xy[t, 2, 1] * scale)) - ay
        a2 = bx * cy - by * cx
        area_sign[t] = 1 if a2 > 0 else (-1 if a2 < 0 else 0)


@numba.njit(cache=True, nogil=True, parallel=True)
def compact(index, xy, z, inv_w, source, attrs, xy_o, z_o, inv_w_o, source_o, attrs_o):
    """Gather the rows ``index`` of a window-triangle batch."""
    k = attrs.shape[2]
    for n in numba.prange(index.shape[0]):
        t = index[n]
        source_o[n] = source[t]
        for c in range(3):
            xy_o[n, c, 0] = xy[t, c, 0]
            xy_o[n, c, 1] = xy[t, c, 1]
            z_o[n, c] = z[t, c]
            inv_w_o[n, c] = inv_w[t, c]
            for a in range(k):
                attrs_o[n, c, a] = attrs[t, c, a]


@numba.njit(cache=True, nogil=True, parallel=True)
def _row_counts(tri, tri_source, src_const, nv, nc):
    h, w = tri.shape
    for j in numba.prange(h):
        a = b = 0
        for i in range(w):
            t = tri[j, i]
            if t >= 0:
                if src_const[tri_source[t]]:
                    b += 1
                else:
                    a += 1
        nv[j] = a
        nc[j] = b


@numba.njit(cache=True, nogil=True, parallel=True)
def _row_fill(tri, tri_source, src_const, ov, oc, vp, vt, vs, cp, cs):
    h, w = tri.shape
    for j in numba.prange(h):
        a, b = ov[j], oc[j]
        for i in range(w):
            t = tri[j, i]
            if t >= 0:
                s = tri_source[t]
                q = j * w + i
                if src_const[s]:
                    cp[b] = q
                    cs[b] = s
                    b += 1
                else:
                    vp[a] = q
                    vt[a] = t
                    vs[a] = s
                    a += 1


def visible_pixels(tri, tri_source, src_const):
    """The pixels showing a triangle, split by whether their source has a
    constant colour: (var_pixels, var_tri, var_source, const_pixels,
    const_source), flat indices j * W + i in raster order.  Rows are
    counted in parallel, offset by a prefix sum and filled in parallel."""
    h = tri.shape[0]
    nv, nc = np.empty(h, np.int64), np.empty(h, np.int64)
    _row_counts(tri, tri_source, src_const, nv, nc)
    ov, oc = np.zeros(h, np.int64), np.zeros(h, np.int64)
    np.cumsum(nv[:-1], out=ov[1:])
    np.cumsum(nc[:-1], out=oc[1:])
    n_v, n_c = int(nv.sum()), int(nc.sum())
    vp, vt, vs = np.empty(n_v, np.int64), np.empty(n_v, np.int64), np.empty(n_v, np.int64)
    cp, cs = np.empty(n_c, np.int64), np.empty(n_c, np.int64)
    _row_fill(tri, tri_source, src_const, ov, oc, vp, vt, vs, cp, cs)
    return vp, vt, vs, cp, cs


@numba.njit(cache=True, nogil=True, parallel=True)
def split_renormalise(eye_n, points, normals):
    """Split interpolated (P, 6) eye positions and normals into contiguous
    (P, 3) arrays, normalising the normals; one that vanished (opposite
    vertex normals) faces the eye, -p (or +z at the eye itself)."""
    for p in numba.prange(eye_n.shape[0]):
        px, py, pz = eye_n[p, 0], eye_n[p, 1], eye_n[p, 2]
        points[p, 0], points[p, 1], points[p, 2] = px, py, pz
        x, y, z = eye_n[p, 3], eye_n[p, 4], eye_n[p, 5]
        n = np.sqrt(x * x + y * y + z * z)
        if not n > 0.0:
            x, y, z = -px, -py, -pz
            n = np.sqrt(x * x + y * y + z * z)
            if not n > 0.0:
                x, y, z, n = 0.0, 0.0, 1.0, 1.0
        normals[p, 0], normals[p, 1], normals[p, 2] = x / n, y / n, z / n


@numba.njit(cache=True, nogil=True, parallel=True)
def scatter_rows(flat_out, pixels, values):
    """flat_out[pixels[p]] = values[p] (rows of 3)."""
    for p in numba.prange(pixels.shape[0]):
        q = pixels[p]
        flat_out[q, 0] = values[p, 0]
        flat_out[q, 1] = values[p, 1]
        flat_out[q, 2] = values[p, 2]


@numba.njit(cache=True, nogil=True, parallel=True)
def scatter_rows_u8(flat_out, pixels, values):
    """flat_out[pixels[p]] = rint(clamp(values[p], 0, 1) * 255) (rows of 3, uint8), as
    :func:`workbench.render3d.pipeline.to_image_reference`."""
    for p in numba.prange(pixels.shape[0]):
        q = pixels[p]
        for c in range(3):
            v = values[p, c]
            if v < 0.0:
                v = 0.0
            elif v > 1.0:
                v = 1.0
            flat_out[q, c] = np.uint8(np.rint(v * 255.0))


@numba.njit(cache=True, nogil=True, parallel=True)
def early_cull(clip, tris, x0, y0, hw, hh, scale, w_min, front_kept, keep):
    """keep[t] = False for the triangles that need no clipping (every vertex
    inside the closed clip volume with w >= w_min: both clippers pass them
    unchanged) and that culling would remove: the same window transform and
    snapped signed area as :func:`window_orientation`, so the decision is
    the later cull's, bit for bit.  ``front_kept``: True for cull "back"
    (counter-clockwise kept), False for "front".  Triangles that need
    clipping are kept (culled after it)."""
    for t in numba.prange(tris.shape[0]):
        inside = True
        for k in range(3):
            v = tris[t, k]
            x, y, z, w = clip[v, 0], clip[v, 1], clip[v, 2], clip[v, 3]
            if not (w >= w_min and -w <= x and x <= w and -w <= y and y <= w and -w <= z and z <= w):
                inside = False
        if not inside:
            keep[t] = True
            continue
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        ax = np.int64(np.rint((x0 + (clip[a, 0] / clip[a, 3] + 1.0) * hw) * scale))
        ay = np.int64(np.rint((y0 + (clip[a, 1] / clip[a, 3] + 1.0) * hh) * scale))
        bx = np.int64(np.rint((x0 + (clip[b, 0] / clip[b, 3] + 1.0) * hw) * scale)) - ax
        by = np.int64(np.rint((y0 + (clip[b, 1] / clip[b, 3] + 1.0) * hh) * scale)) - ay
        cx = np.int64(np.rint((x0 + (clip[c, 0] / clip[c, 3] + 1.0) * hw) * scale)) - ax
        cy = np.int64(np.rint((y0 + (clip[c, 1] / clip[c, 3] + 1.0) * hh) * scale)) - ay
        a2 = bx * cy - by * cx
        keep[t] = a2 > 0 if front_kept else a2 < 0
