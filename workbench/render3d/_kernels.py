"""Numba kernels of the pipeline's own glue (not stage variants): primitive
assembly, the window transform fused with culling, the split of visible
pixels, renormalisation, scatters, and the frame buffer's conversion to
8 bits.  Each does in one parallel pass over memory what the readable NumPy
in :mod:`.pipeline` does in several; both are tested equal
(tests/test_render3d.py).  Compiled on first use and cached on disk.

The direct path (issue 3's speed work; tests/test_render3d_fastpaths.py):
:func:`vertex_window` transforms and snaps each vertex once and computes
the clipper's outcodes; :func:`classify` decides per triangle what the
clipper's trivial tests and the cull would decide (reject, copy unchanged
and cull, copy unchanged, clip); :func:`merge_positions`,
:func:`fill_direct` and :func:`scatter_window` write the window batch in
source order straight from the per-vertex arrays, with the rasterizer's
setup (:func:`raster_setup`), so only triangles that really need clipping
are assembled as (T, 3, 4) copies.  For the 1M-triangle terrain that took
a frame from 530 to about 150 ms on one thread.  When the fused rasterizer
reads batches at their vertices (one mesh, nothing clipped: the benchmark
scenes), :func:`fill_indexed` writes only vertex ids, sources and the
rasterizer's setup (52 instead of 224 bytes a triangle; the terrain's
fill 22 -> 9 ms, its frame about 110 -> 90 ms on one thread) and
:func:`gather_indexed` makes the gathered arrays if anything else reads them.  :class:`BufferPool`
reuses frame-sized arrays between frames, :func:`threads_for` keeps small
batches on one thread.  Degenerate input: empty batches are never passed
in (the callers return early)."""

import contextlib
import os

# Idle OpenMP workers sleep rather than spin between parallel regions (unless the
# user chose otherwise).  libgomp reads this when Numba starts its threads (the
# first parallel kernel or numba.set_num_threads), so it helps only if this module
# is imported before that; benchmarks/conftest.py should set it itself.  Spinning
# threads take the cores the main thread and other processes need: on the shared
# 2-core machine the 2-thread icosphere frame took 60-64 ms with ACTIVE, 32-45 ms
# unset and 22-23 ms PASSIVE (interleaved runs; one thread: 22-26 ms).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba import types  # noqa: E402
from numba.extending import intrinsic  # noqa: E402

#: Batches below this many elements run the glue kernels on one thread: each
#: parallel region costs a wake-up of every thread and a wait for the last
#: one, which on a busy machine can cost more than a kernel of a few thousand
#: elements.  Was 2**17, which kept the icosphere's per-vertex and per-triangle
#: passes (41k vertices, 82k triangles, about 4 ms a frame) on one thread; at
#: 2**14 they use both: 2-thread frames 1.04-1.10x faster (Gouraud culled and
#: unculled, Phong; paired frames in one process, OMP_WAIT_POLICY=PASSIVE, with
#: the lighting's and the binning's thresholds lowered alike).
PARALLEL_MIN = 1 << 14


@intrinsic
def fetch_add(typingctx, arr, v):
    """Atomically ``old = arr[0]; arr[0] += v``, returning ``old`` (an LLVM
    ``atomicrmw add``, monotonic: the counter is the only datum the threads
    share).  The work queue of the parallel kernels whose tasks differ in cost
    or whose threads the host may slow: ``for _ in prange(workers): k =
    fetch_add(next, 1); while k < n: ...; k = fetch_add(next, 1)``.  Numba's
    ``prange`` (OpenMP layer) splits its range statically even under
    ``numba.parallel_chunksize(1)``, so one slow thread holds the others at
    the end."""
    if not (isinstance(arr, types.Array) and arr.ndim == 1 and arr.dtype == types.int64
            and isinstance(v, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        a = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.atomic_rmw("add", a.data, context.cast(builder, args[1], signature.args[1], types.int64),
                                  "monotonic")
    return types.int64(arr, v), codegen


@contextlib.contextmanager
def threads_for(n: int, minimum: int = PARALLEL_MIN):
    """Run the enclosed kernels on one Numba thread when the batch has fewer
    than ``minimum`` elements (this thread's setting only; restored after).
    The results are the same bits either way."""
    threads = numba.get_num_threads()
    if n < minimum and threads > 1:
        numba.set_num_threads(1)
    try:
        yield
    finally:
        if numba.get_num_threads() != threads:
            numba.set_num_threads(threads)


@numba.njit(cache=True, nogil=True)
def all_finite(bits):
    """Whether every float64 whose bits are the int64 array ``bits`` is
    finite: none has an all-ones exponent (inf, NaN).  An integer min
    reduction, which LLVM vectorises (a float one it may not reorder)."""
    e = np.int64(0x7FF0000000000000)
    acc = e
    for k in range(bits.shape[0]):
        acc = min(acc, (bits[k] & e) ^ e)  # 0 exactly for an all-ones exponent
    return acc != 0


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
def pack_eye_normals(eye, normals, attrs, at_eye, at_normal):
    """attrs[:, at_eye:at_eye + 3] = eye and attrs[:, at_normal:at_normal + 3]
    = normals (rows of 3) in one pass: the per-vertex attribute array of
    Phong shading (the two NumPy strided copies took 0.44 ms a frame for the
    icosphere's 41k vertices, this 0.14 ms)."""
    for v in numba.prange(eye.shape[0]):
        attrs[v, at_eye], attrs[v, at_eye + 1], attrs[v, at_eye + 2] = eye[v, 0], eye[v, 1], eye[v, 2]
        attrs[v, at_normal], attrs[v, at_normal + 1], attrs[v, at_normal + 2] = \
            normals[v, 0], normals[v, 1], normals[v, 2]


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


@numba.njit(cache=True, nogil=True, inline="always")
def _window_vertex(v, x, y, z, w, r, c, w_min, x0, y0, hw, hh, scale, rcode, ccode, win, snap):
    """Vertex v's outcodes (``c`` gains bit 7 where w < w_min) and, where w >=
    w_min, its window coordinates (x, y, depth in [0, 1], 1/w) and the
    rasterizer's snapped x, y (``rint(window * scale)``); zeros elsewhere."""
    if not w >= w_min:
        c |= 128
    rcode[v], ccode[v] = r, c
    if w >= w_min:
        xw = x0 + (x / w + 1.0) * hw
        yw = y0 + (y / w + 1.0) * hh
        win[v, 0], win[v, 1], win[v, 2], win[v, 3] = xw, yw, (z / w + 1.0) / 2.0, 1.0 / w
        snap[v, 0], snap[v, 1] = np.int64(np.rint(xw * scale)), np.int64(np.rint(yw * scale))
    else:
        win[v, 0] = win[v, 1] = win[v, 2] = win[v, 3] = 0.0
        snap[v, 0] = snap[v, 1] = 0


@numba.njit(cache=True, nogil=True, parallel=True)
def vertex_window(clip, x0, y0, hw, hh, scale, w_min, caxis, csign, cscale, raxis, rsign, rscale,
                  win, snap, rcode, ccode):
    """Per vertex, once (a vertex is shared by about six triangles of a
    mesh): the window coordinates win (V, 4) = (x, y, z, 1 / w) by the
    expressions of :func:`window_orientation` and the snapped (x, y)
    (int64, 1/``scale`` pixel), for w >= w_min (else 0, unused); and the
    outcodes the clipper's trivial tests use, with its very expressions:
    rcode bit p set when the vertex is strictly outside reject plane p
    (``rscale w + rsign x_axis < 0``), ccode bit p likewise for clip plane
    p, and ccode bit 7 when w < w_min.  Returns how many vertices have a
    coordinate that is not finite (the renderer refuses those; the other
    outputs are then meaningless but were written without harm), so the
    clip array needs no separate :func:`all_finite` pass."""
    bad = 0
    for v in numba.prange(clip.shape[0]):
        x, y, z, w = clip[v, 0], clip[v, 1], clip[v, 2], clip[v, 3]
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z) and np.isfinite(w)):
            bad += 1
        r = 0
        for q in range(raxis.shape[0]):
            if rscale[q] * w + rsign[q] * clip[v, raxis[q]] < 0.0:
                r |= 1 << q
        c = 0
        for q in range(caxis.shape[0]):
            if cscale[q] * w + csign[q] * clip[v, caxis[q]] < 0.0:
                c |= 1 << q
        _window_vertex(v, x, y, z, w, r, c, w_min, x0, y0, hw, hh, scale, rcode, ccode, win, snap)
    return bad


@numba.njit(cache=True, nogil=True, inline="always")
def _outside(scale_w, sign, x, y, z, axis):
    """1 when ``scale w + sign x_axis < 0`` (``scale_w`` = scale w), else 0:
    :func:`vertex_window`'s plane test with the coordinate picked by a
    select."""
    return np.int64(scale_w + sign * (x if axis == 0 else (y if axis == 1 else z)) < 0.0)


@numba.njit(cache=True, nogil=True, parallel=True)
def vertex_window6(clip, x0, y0, hw, hh, scale, w_min, caxis, csign, cscale, raxis, rsign, rscale,
                   win, snap, rcode, ccode):
    """:func:`vertex_window` (the same bits) for at most six clip and six
    reject planes, their tests written out with the planes' numbers in
    scalars (padded with planes nothing is outside: scale and sign 0): the
    loops over plane arrays cost about two thirds of the pass (the
    terrain's 500k vertices about 7.7 -> 6.7 ms)."""
    P = np.zeros((2, 6, 3))
    for q in range(raxis.shape[0]):
        P[0, q, 0], P[0, q, 1], P[0, q, 2] = raxis[q], rsign[q], rscale[q]
    for q in range(caxis.shape[0]):
        P[1, q, 0], P[1, q, 1], P[1, q, 2] = caxis[q], csign[q], cscale[q]
    a0, a1, a2, a3, a4, a5 = (np.int64(P[0, 0, 0]), np.int64(P[0, 1, 0]), np.int64(P[0, 2, 0]),
                              np.int64(P[0, 3, 0]), np.int64(P[0, 4, 0]), np.int64(P[0, 5, 0]))
    s0, s1, s2, s3, s4, s5 = P[0, 0, 1], P[0, 1, 1], P[0, 2, 1], P[0, 3, 1], P[0, 4, 1], P[0, 5, 1]
    k0, k1, k2, k3, k4, k5 = P[0, 0, 2], P[0, 1, 2], P[0, 2, 2], P[0, 3, 2], P[0, 4, 2], P[0, 5, 2]
    b0, b1, b2, b3, b4, b5 = (np.int64(P[1, 0, 0]), np.int64(P[1, 1, 0]), np.int64(P[1, 2, 0]),
                              np.int64(P[1, 3, 0]), np.int64(P[1, 4, 0]), np.int64(P[1, 5, 0]))
    t0, t1, t2, t3, t4, t5 = P[1, 0, 1], P[1, 1, 1], P[1, 2, 1], P[1, 3, 1], P[1, 4, 1], P[1, 5, 1]
    m0, m1, m2, m3, m4, m5 = P[1, 0, 2], P[1, 1, 2], P[1, 2, 2], P[1, 3, 2], P[1, 4, 2], P[1, 5, 2]
    bad = 0
    for v in numba.prange(clip.shape[0]):
        x, y, z, w = clip[v, 0], clip[v, 1], clip[v, 2], clip[v, 3]
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z) and np.isfinite(w)):
            bad += 1
        r = (_outside(k0 * w, s0, x, y, z, a0) | (_outside(k1 * w, s1, x, y, z, a1) << 1)
             | (_outside(k2 * w, s2, x, y, z, a2) << 2) | (_outside(k3 * w, s3, x, y, z, a3) << 3)
             | (_outside(k4 * w, s4, x, y, z, a4) << 4) | (_outside(k5 * w, s5, x, y, z, a5) << 5))
        c = (_outside(m0 * w, t0, x, y, z, b0) | (_outside(m1 * w, t1, x, y, z, b1) << 1)
             | (_outside(m2 * w, t2, x, y, z, b2) << 2) | (_outside(m3 * w, t3, x, y, z, b3) << 3)
             | (_outside(m4 * w, t4, x, y, z, b4) << 4) | (_outside(m5 * w, t5, x, y, z, b5) << 5))
        _window_vertex(v, x, y, z, w, r, c, w_min, x0, y0, hw, hh, scale, rcode, ccode, win, snap)
    return bad


@numba.njit(cache=True, nogil=True, inline="always")
def _area_sign(snap, a, b, c):
    """Sign of twice the snapped signed area of vertices a, b, c (as
    :func:`window_orientation`)."""
    bx, by = snap[b, 0] - snap[a, 0], snap[b, 1] - snap[a, 1]
    cx, cy = snap[c, 0] - snap[a, 0], snap[c, 1] - snap[a, 1]
    a2 = bx * cy - by * cx
    return 1 if a2 > 0 else (-1 if a2 < 0 else 0)


@numba.njit(cache=True, nogil=True, parallel=True)
def classify(clip, tris, kept, snap, rcode, ccode, same_planes, cull, cls):
    """What the clipper and the cull would do with triangle tris[kept[n]]
    (every triangle when ``kept`` is empty), from the outcodes of
    :func:`vertex_window`, decided as the clipper's trivial tests decide:

    * 3: rejected (all three vertices strictly outside one reject plane);
    * 0: copied unchanged by the clipper (inside the reject volume, or,
      when the clip planes are not the reject planes, inside every clip
      plane; every w >= w_min) and removed by culling (``cull`` 0 off, 1
      back: counter-clockwise kept, 2 front) by its snapped signed area;
    * 2: the clipper must see it (not copied unchanged: not inside, or two
      equal clip positions);
    * 1: copied unchanged and kept."""
    n_all = kept.shape[0] if kept.shape[0] else tris.shape[0]
    use_kept = kept.shape[0] > 0
    for n in numba.prange(n_all):
        t = np.uint64(kept[n]) if use_kept else np.uint64(n)  # unsigned: no wraparound per access
        a, b, c = np.uint64(tris[t, 0]), np.uint64(tris[t, 1]), np.uint64(tris[t, 2])
        if rcode[a] & rcode[b] & rcode[c]:
            cls[n] = 3
            continue
        inside = (rcode[a] | rcode[b] | rcode[c]) == 0 or (
            not same_planes and ((ccode[a] | ccode[b] | ccode[c]) & 127) == 0)
        if not inside or (ccode[a] | ccode[b] | ccode[c]) & 128:
            cls[n] = 2
            continue
        if cull != 0:  # copied unchanged: culled now exactly when the later cull would remove it
            sg = _area_sign(snap, a, b, c)
            if not (sg > 0 if cull == 1 else sg < 0):
                cls[n] = 0
                continue
        cls[n] = 1
        for p, q in ((a, b), (b, c), (c, a)):
            # equal clip positions snap alike: the clip coordinates are read only for equal snaps
            # (never when culling, which removed the zero-area triangle already)
            if snap[p, 0] == snap[q, 0] and snap[p, 1] == snap[q, 1] and clip[p, 0] == clip[q, 0] \
                    and clip[p, 1] == clip[q, 1] and clip[p, 2] == clip[q, 2] and clip[p, 3] == clip[q, 3]:
                cls[n] = 2


@numba.njit(cache=True, nogil=True)
def merge_positions(cls, ids, src0, clipped_source, dst, clipped_dst, pos, k, flush, counts):
    """Where each direct triangle of one chunk (cls 1, scene source
    ``src0 + ids[n]``, or ``src0 + n`` when ``ids`` is empty, increasing) and
    each clipped-and-windowed piece (source clipped_source[k], non-decreasing)
    goes in the merged batch: in source order, the pieces of one source in
    their order (the order the clipper would have given).  Chunks are merged
    one after another in source order, carrying ``pos`` (the next row) and
    ``k`` (the next piece); ``flush`` places the pieces left after the last
    chunk.  ``counts[c] += `` the number of triangles of class c (0..3).
    Returns (pos, k)."""
    m2 = clipped_source.shape[0]
    use_ids = ids.shape[0] > 0
    n0 = n1 = n3 = 0  # (counters in registers: counts[c] += 1 would chain through memory)
    for n in range(cls.shape[0]):
        s = src0 + (ids[n] if use_ids else np.int64(n))
        while k < m2 and clipped_source[k] < s:
            clipped_dst[k] = pos
            pos += 1
            k += 1
        c = cls[n]
        n0 += c == 0
        n3 += c == 3
        if c == 1:
            dst[n] = pos
            pos += 1
            n1 += 1
    counts[0] += n0
    counts[1] += n1
    counts[2] += cls.shape[0] - n0 - n1 - n3
    counts[3] += n3
    if flush:
        while k < m2:
            clipped_dst[k] = pos
            pos += 1
            k += 1
    return pos, k


@numba.njit(cache=True, nogil=True, inline="always")
def snap_box(x0, y0, x1, y1, x2, y2, sx0, sy0, sx1, sy1, S, box, o):
    """The edge-function rasterizer's snap and box from snapped vertices (1/256
    pixel, int64): S[o] the vertices (int32), box[o] the half-open box of
    centres (i0, i1, j0, j1) clipped to the scissor, empty for zero area (a
    shift by 8 is the floor division by 256); returns twice the signed area.
    The one definition: ``workbench_plugins.raster.edge_function_numba``'s
    setup calls it too."""
    S[o, 0], S[o, 1], S[o, 2], S[o, 3], S[o, 4], S[o, 5] = x0, y0, x1, y1, x2, y2
    a2 = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    i0 = max(-((128 - min(x0, x1, x2)) >> 8), sx0)  # first centre at or right of the box
    i1 = min(((max(x0, x1, x2) - 128) >> 8) + 1, sx1)
    j0 = max(-((128 - min(y0, y1, y2)) >> 8), sy0)
    j1 = min(((max(y0, y1, y2) - 128) >> 8) + 1, sy1)
    if a2 == 0 or i0 >= i1 or j0 >= j1:
        i0 = i1 = j0 = j1 = 0
    box[o, 0], box[o, 1], box[o, 2], box[o, 3] = i0, i1, j0, j1
    return a2


@numba.njit(cache=True, nogil=True, inline="always")
def raster_setup(x0, y0, x1, y1, x2, y2, sx0, sy0, sx1, sy1, S, box, rs, o):
    """:func:`snap_box` and rs[o] = sign(2A) / |2A| (0 for zero area): the
    rasterizer's per-triangle setup for ``resolve_image``."""
    a2 = snap_box(x0, y0, x1, y1, x2, y2, sx0, sy0, sx1, sy1, S, box, o)
    if a2 == 0:
        rs[o] = 0.0
    else:
        r = 1.0 / np.float64(abs(a2))
        rs[o] = r if a2 > 0 else -r


@numba.njit(cache=True, nogil=True, inline="always")
def _direct_row(n, kept, use_kept, dst, tris, source, src0):
    """Direct triangle n's mesh triangle t (``kept[n]`` when ``use_kept``), its
    output row o = dst[n] (whose source src0 + t is written here) and its
    vertex ids, all unsigned (no negative-index wraparound per access)."""
    t = np.uint64(kept[n]) if use_kept else np.uint64(n)
    o = np.uint64(dst[n])
    source[o] = src0 + np.int64(t)
    return t, o, np.uint64(tris[t, 0]), np.uint64(tris[t, 1]), np.uint64(tris[t, 2])


@numba.njit(cache=True, nogil=True, parallel=True)
def fill_direct(win, snap, attrs, tris, kept, cls, dst, src0, xy, z, inv_w, source, attrs_o,
                sx0, sy0, sx1, sy1, S, box, rs):
    """Window triangles of the direct class (cls 1) gathered from the
    per-vertex window coordinates of :func:`vertex_window` (the values the
    clipper's copy and :func:`window_orientation` would have given) and
    attributes, at rows dst, with source src0 + t; and their rasterizer
    setup (:func:`raster_setup`) from the per-vertex snapped coordinates.
    Indices are unsigned (no negative-index wraparound per access) and three
    attributes (a colour) are copied without an inner loop: the unculled
    icosphere's 82k triangles 2.0 -> 1.5 ms, the terrain's 24 -> 22 ms."""
    k = attrs.shape[1]
    use_kept = kept.shape[0] > 0
    for n in numba.prange(cls.shape[0]):
        if cls[n] != 1:
            continue
        t, o, va, vb, vc = _direct_row(n, kept, use_kept, dst, tris, source, src0)
        for c in range(3):
            v = va if c == 0 else (vb if c == 1 else vc)
            xy[o, c, 0] = win[v, 0]
            xy[o, c, 1] = win[v, 1]
            z[o, c] = win[v, 2]
            inv_w[o, c] = win[v, 3]
            if k == 3:
                attrs_o[o, c, 0] = attrs[v, 0]
                attrs_o[o, c, 1] = attrs[v, 1]
                attrs_o[o, c, 2] = attrs[v, 2]
            else:
                for a in range(k):
                    attrs_o[o, c, a] = attrs[v, a]
        raster_setup(snap[va, 0], snap[va, 1], snap[vb, 0], snap[vb, 1], snap[vc, 0], snap[vc, 1],
                     sx0, sy0, sx1, sy1, S, box, rs, np.int64(o))


@numba.njit(cache=True, nogil=True, parallel=True)
def fill_indexed(snap, tris, kept, cls, dst, src0, vid, source, sx0, sy0, sx1, sy1, S, box):
    """:func:`fill_direct` for an indexed batch: per direct triangle (cls 1)
    at row dst[n] only its vertex ids ``vid`` (int32), source src0 + t and
    the rasterizer's snap and box (:func:`snap_box`; no 1 / 2A) are
    written, 52 bytes instead of 224 (the terrain's 828k triangles: the
    window coordinates and attributes stay per vertex, read there by the
    rasterizer and gathered by :func:`gather_indexed` only on demand)."""
    use_kept = kept.shape[0] > 0
    for n in numba.prange(cls.shape[0]):
        if cls[n] != 1:
            continue
        t, o, va, vb, vc = _direct_row(n, kept, use_kept, dst, tris, source, src0)
        vid[o, 0], vid[o, 1], vid[o, 2] = np.int32(va), np.int32(vb), np.int32(vc)
        snap_box(snap[va, 0], snap[va, 1], snap[vb, 0], snap[vb, 1], snap[vc, 0], snap[vc, 1],
                 sx0, sy0, sx1, sy1, S, box, np.int64(o))


@numba.njit(cache=True, nogil=True, parallel=True)
def gather_indexed(win, attrs, vid, xy, z, inv_w, attrs_o):
    """The gathered arrays of an indexed batch: what :func:`fill_direct`
    writes, from the per-vertex window coordinates ``win`` (x, y, z, 1/w)
    and attributes at the vertex ids ``vid``."""
    k = attrs.shape[1]
    for o in numba.prange(vid.shape[0]):
        for c in range(3):
            v = np.uint64(vid[o, c])
            xy[o, c, 0] = win[v, 0]
            xy[o, c, 1] = win[v, 1]
            z[o, c] = win[v, 2]
            inv_w[o, c] = win[v, 3]
            for a in range(k):
                attrs_o[o, c, a] = attrs[v, a]


@numba.njit(cache=True, nogil=True, parallel=True)
def scatter_window(dst, xy, z, inv_w, source, attrs, xy_o, z_o, inv_w_o, source_o, attrs_o,
                   sx0, sy0, sx1, sy1, S, box, rs):
    """Row n of a window-triangle batch to row dst[n] of the merged one,
    with its rasterizer setup (:func:`raster_setup`, snapping as the
    rasterizer does)."""
    k = attrs.shape[2]
    for n in numba.prange(dst.shape[0]):
        o = dst[n]
        raster_setup(np.int64(np.rint(xy[n, 0, 0] * 256.0)), np.int64(np.rint(xy[n, 0, 1] * 256.0)),
                     np.int64(np.rint(xy[n, 1, 0] * 256.0)), np.int64(np.rint(xy[n, 1, 1] * 256.0)),
                     np.int64(np.rint(xy[n, 2, 0] * 256.0)), np.int64(np.rint(xy[n, 2, 1] * 256.0)),
                     sx0, sy0, sx1, sy1, S, box, rs, o)
        source_o[o] = source[n]
        for c in range(3):
            xy_o[o, c, 0] = xy[n, c, 0]
            xy_o[o, c, 1] = xy[n, c, 1]
            z_o[o, c] = z[n, c]
            inv_w_o[o, c] = inv_w[n, c]
            for a in range(k):
                attrs_o[o, c, a] = attrs[n, c, a]


