"""Numba kernels shared by the interpolation variants: one parallel pass
over the pixels, weights and the weighted sum fused (no (P, 3) temporary)."""

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, parallel=True)
def interpolate(b, inv_w, attrs, perspective, out):
    for p in numba.prange(b.shape[0]):
        if perspective:
            q0 = b[p, 0] * inv_w[p, 0]
            q1 = b[p, 1] * inv_w[p, 1]
            q2 = b[p, 2] * inv_w[p, 2]
            s = q0 + q1 + q2
            l0, l1, l2 = q0 / s, q1 / s, q2 / s
        else:
            l0, l1, l2 = b[p, 0], b[p, 1], b[p, 2]
        for c in range(attrs.shape[2]):
            out[p, c] = l0 * attrs[p, 0, c] + l1 * attrs[p, 1, c] + l2 * attrs[p, 2, c]


@numba.njit(cache=True, nogil=True, parallel=True)
def weights(b, inv_w, perspective, out):
    for p in numba.prange(b.shape[0]):
        if perspective:
            q0 = b[p, 0] * inv_w[p, 0]
            q1 = b[p, 1] * inv_w[p, 1]
            q2 = b[p, 2] * inv_w[p, 2]
            s = q0 + q1 + q2
            out[p, 0], out[p, 1], out[p, 2] = q0 / s, q1 / s, q2 / s
        else:
            out[p, 0], out[p, 1], out[p, 2] = b[p, 0], b[p, 1], b[p, 2]


@numba.njit(cache=True, nogil=True, parallel=True)
def interpolate_indexed(tri, b, inv_w, attrs, perspective, out):
    for p in numba.prange(b.shape[0]):
        t = tri[p]
        if perspective:
            q0 = b[p, 0] * inv_w[t, 0]
            q1 = b[p, 1] * inv_w[t, 1]
            q2 = b[p, 2] * inv_w[t, 2]
            s = q0 + q1 + q2
            l0, l1, l2 = q0 / s, q1 / s, q2 / s
        else:
            l0, l1, l2 = b[p, 0], b[p, 1], b[p, 2]
        for c in range(attrs.shape[2]):
            out[p, c] = l0 * attrs[t, 0, c] + l1 * attrs[t, 1, c] + l2 * attrs[t, 2, c]


@numba.njit(cache=True, nogil=True, parallel=True)
def interpolate_visible(tri, b, inv_w, attrs, perspective, out):
    h, w = tri.shape
    for j in numba.prange(h):
        for i in range(w):
            t = tri[j, i]
            if t < 0:
                continue
            if perspective:
                q0 = b[j, i, 0] * inv_w[t, 0]
                q1 = b[j, i, 1] * inv_w[t, 1]
                q2 = b[j, i, 2] * inv_w[t, 2]
                s = q0 + q1 + q2
                l0, l1, l2 = q0 / s, q1 / s, q2 / s
            else:
                l0, l1, l2 = b[j, i, 0], b[j, i, 1], b[j, i, 2]
            for c in range(attrs.shape[2]):
                out[j, i, c] = l0 * attrs[t, 0, c] + l1 * attrs[t, 1, c] + l2 * attrs[t, 2, c]


@numba.njit(cache=True, nogil=True, parallel=True)
def interpolate_visible_edges(tri, S, rs, inv_w, attrs, perspective, out):
    """interpolate_visible with the barycentrics evaluated per pixel from the
    snapped vertices: b_k = float(E_k) * rs[t] (the rasterizer's values, bit
    for bit), E_k the edge function of p[k+1] -> p[k+2] at the centre."""
    h, w = tri.shape
    for j in numba.prange(h):
        py = np.int64(j) * 256 + 128
        for i in range(w):
            t = tri[j, i]
            if t < 0:
                continue
            px = np.int64(i) * 256 + 128
            x0, y0, x1, y1, x2, y2 = S[t, 0], S[t, 1], S[t, 2], S[t, 3], S[t, 4], S[t, 5]
            r = rs[t]
            b0 = np.float64((x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)) * r
            b1 = np.float64((x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)) * r
            b2 = np.float64((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) * r
            if perspective:
                q0 = b0 * inv_w[t, 0]
                q1 = b1 * inv_w[t, 1]
                q2 = b2 * inv_w[t, 2]
                s = q0 + q1 + q2
                l0, l1, l2 = q0 / s, q1 / s, q2 / s
            else:
                l0, l1, l2 = b0, b1, b2
            for c in range(attrs.shape[2]):
                out[j, i, c] = l0 * attrs[t, 0, c] + l1 * attrs[t, 1, c] + l2 * attrs[t, 2, c]


@numba.njit(cache=True, nogil=True, parallel=True)
def interpolate_pixels_edges(pixels, tri, S, rs, width, inv_w, attrs, perspective, out):
    """interpolate_visible_edges at a list of flat pixel indices."""
    for p in numba.prange(pixels.shape[0]):
        t = tri[p]
        j, i = pixels[p] // width, pixels[p] % width
        px = np.int64(i) * 256 + 128
        py = np.int64(j) * 256 + 128
        x0, y0, x1, y1, x2, y2 = S[t, 0], S[t, 1], S[t, 2], S[t, 3], S[t, 4], S[t, 5]
        r = rs[t]
        b0 = np.float64((x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)) * r
        b1 = np.float64((x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)) * r
        b2 = np.float64((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) * r
        if perspective:
            q0 = b0 * inv_w[t, 0]
            q1 = b1 * inv_w[t, 1]
            q2 = b2 * inv_w[t, 2]
            s = q0 + q1 + q2
            l0, l1, l2 = q0 / s, q1 / s, q2 / s
        else:
            l0, l1, l2 = b0, b1, b2
        for c in range(attrs.shape[2]):
            out[p, c] = l0 * attrs[t, 0, c] + l1 * attrs[t, 1, c] + l2 * attrs[t, 2, c]


@numba.njit(cache=True, nogil=True, inline="always")
def to_u8(v):
    """rint(clamp(v, 0, 1) * 255) as workbench.render3d.pipeline.to_image_reference."""
    if v < 0.0:
        v = 0.0
    elif v > 1.0:
        v = 1.0
    return np.uint8(np.rint(v * 255.0))


@numba.njit(cache=True, nogil=True, parallel=True)
def interpolate_visible_image(tri, S, rs, inv_w, attrs, perspective, background, out):
    """Every pixel of the 8-bit image ``out`` (H, W, 3): the background where
    nothing is visible, else the interpolated colour (attrs K = 3) clamped and
    rounded.  Barycentrics evaluated as in interpolate_visible_edges."""
    h, w = tri.shape
    for j in numba.prange(h):
        py = np.int64(j) * 256 + 128
        for i in range(w):
            t = tri[j, i]
            if t < 0:
                out[j, i, 0], out[j, i, 1], out[j, i, 2] = background[0], background[1], background[2]
                continue
            px = np.int64(i) * 256 + 128
            x0, y0, x1, y1, x2, y2 = S[t, 0], S[t, 1], S[t, 2], S[t, 3], S[t, 4], S[t, 5]
            r = rs[t]
            b0 = np.float64((x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)) * r
            b1 = np.float64((x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)) * r
            b2 = np.float64((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) * r
            if perspective:
                q0 = b0 * inv_w[t, 0]
                q1 = b1 * inv_w[t, 1]
                q2 = b2 * inv_w[t, 2]
                s = q0 + q1 + q2
                l0, l1, l2 = q0 / s, q1 / s, q2 / s
            else:
                l0, l1, l2 = b0, b1, b2
            for c in range(3):
                out[j, i, c] = to_u8(l0 * attrs[t, 0, c] + l1 * attrs[t, 1, c] + l2 * attrs[t, 2, c])


def run_interpolate_indexed(tri, b, inv_w, attrs, perspective):
    out = np.empty((b.shape[0], attrs.shape[2]))
    if b.shape[0]:
        interpolate_indexed(tri, b, inv_w, attrs, perspective, out)
    return out


def run_interpolate(b, inv_w, attrs, perspective):
    out = np.empty((b.shape[0], attrs.shape[2]))
    if b.shape[0]:
        interpolate(b, inv_w, attrs, perspective, out)
    return out


def run_weights(b, inv_w, perspective):
    out = np.empty_like(b)
    if b.shape[0]:
        weights(b, inv_w, perspective, out)
    return out
