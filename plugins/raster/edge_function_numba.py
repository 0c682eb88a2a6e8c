"""Triangle rasterization with integer edge functions, Numba backend (the fast path).

Computes exactly what :mod:`.edge_function` computes, bit for bit (the same
integer edge functions, tie rule and floating-point expressions
``b_k = E_k * (1 / |2A|)``, ``z = (b0 z0 + b1 z1) + b2 z2``), on whole
batches:

* **Setup** (:func:`_setup`, parallel over triangles): snap the vertices,
  twice the signed area, the box of centres inside the bounding box,
  intersected with the scissor; zero-area triangles and empty boxes get an
  empty box (the early-out for tiny triangles: most sub-pixel triangles
  contain no centre at all and cost nothing more).
* **rasterize** (count, prefix sum, fill; parallel over triangles): per
  triangle the three edge functions are evaluated once at the box's first
  centre and then stepped incrementally, ``-256 dy`` per pixel and
  ``+256 dx`` per row, in int64; the row loop stops at the first centre
  past the span (triangles are convex).  Fragments come in triangle order,
  within a triangle by row then column, exactly as the reference emits them.
* **resolve** (the fused path): triangles are binned into screen tiles,
  by default full-width bands of ``2**BAND_SHIFT = 16`` rows (two passes:
  count per tile, prefix sum, fill in triangle order; the batch is cut into
  one chunk per thread, counted and filled in parallel), then the tiles run
  in parallel (``numba.prange``; tiles dealt round-robin to the threads),
  each one clearing its part of the buffer and processing its triangles in
  order, clipped to the tile, with the z-test of :class:`DepthTest` (the
  depth quantised exactly as :func:`quantize_depth`, ``less`` against the
  clear value ``depth_clear_value``) or the painter's last write when
  ``depth`` is None, writing the :class:`Visibility` (tri, b, z) directly.
  Every pixel belongs to one tile and every tile keeps triangle order, so
  the result equals ``rasterize`` + :func:`resolve_fragments` exactly,
  whatever the number of threads or the tile shape.

Performance notes (measured, see benchmarks/bench_raster.py): the
Visibility of a 1024 x 1024 buffer is 40 MB (int64 tri, 3 float64 b,
float64 z), so clearing and writing it is a large part of a frame.  Full-
width bands keep each band's clear one contiguous run per array (memset
speed, prefetch-friendly) and the band (640 KiB) in L2 while it is drawn;
32 x 32 tiles cleared row by row were 3x slower to clear.  Flat 1-D views
indexed with unsigned integers avoid Numba's negative-index wraparound in
the inner loop.  Tried and dropped: a branch-free (select) pixel loop
over the box or the span (slower: not vectorised), exact per-row spans by
integer division (no faster than stepping with an early exit).

Overflow: with ``|x|, |y| <= 2**21`` the snapped coordinates are below
2**29, edge-function products below 2**60 and their sums below 2**61.
Degenerate input: zero-area triangles cover nothing; an empty batch gives
empty fragments (the stage boundary returns before calling in).

Complexity: O(M + sum of clipped bounding-box areas) for rasterize; resolve
adds O(M x tiles per triangle) for binning and O(W H) for clearing the
buffer.  Kernels are compiled with ``cache=True``: a second process loads
them from the cache in well under a second.

References: J. Pineda, "A parallel algorithm for polygon rasterization",
SIGGRAPH 1988 (incremental edge functions, tiles); Angel & Shreiner 6.9-6.11
and 6.11's z-buffer; OpenGL 4.6 14.6 (polygon rasterization) and 2.3.5.1
(fixed-point depth).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange

from workbench.stages.raster import (Fragments3D, Scissor, Visibility, WindowTriangles,
                                     depth_clear_value)

#: Rows per band of the fused resolve (2**BAND_SHIFT): a band of a 1024-wide
#: buffer is 640 KiB of Visibility, so it stays in L2 while it is drawn.
BAND_SHIFT = 4


@numba.njit(cache=True, nogil=True, inline="always")
def _edges(x0, y0, x1, y1, x2, y2):
    """|2A| and, per input vertex k, the counter-clockwise edge opposite it:
    start (ax_k, ay_k) and direction (dx_k, dy_k)."""
    a2 = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    if a2 >= 0:  # edge opposite k: p[k+1] -> p[k+2]
        return (a2, x1, y1, x2 - x1, y2 - y1, x2, y2, x0 - x2, y0 - y2,
                x0, y0, x1 - x0, y1 - y0)
    # clockwise: edge opposite k runs p[k+2] -> p[k+1]
    return (-a2, x2, y2, x1 - x2, y1 - y2, x0, y0, x2 - x0, y2 - y0,
            x1, y1, x0 - x1, y0 - y1)


@numba.njit(cache=True, nogil=True, inline="always")
def _bias(dx, dy):
    """0 for an edge whose centres are covered (left, or horizontal bottom), else -1."""
    return np.int64(dy < 0) + np.int64((dy == 0) & (dx > 0)) - 1  # branch-free


@numba.njit(cache=True, nogil=True, inline="always")
def _quantize(z, code):
    """quantize_depth for one value already in [0, 1]."""
    if code == 0:
        return np.float64(np.float32(z))
    if code == 1:
        return np.rint(z * 16777215.0)
    if code == 2:
        return np.rint(z * 65535.0)
    return z


@numba.njit(cache=True, nogil=True, inline="always")
def _start(S, z, t, i0, j0):
    """Per-triangle setup shared by both kernels: 1/|2A|, the vertex depths,
    the edge biases and steps, and the biased edge functions at the first
    centre (i0, j0) of the box; a centre is covered iff all three are >= 0."""
    (a2, ax0, ay0, dx0, dy0, ax1, ay1, dx1, dy1,
     ax2, ay2, dx2, dy2) = _edges(np.int64(S[t, 0]), np.int64(S[t, 1]), np.int64(S[t, 2]),
                                  np.int64(S[t, 3]), np.int64(S[t, 4]), np.int64(S[t, 5]))
    c0, c1, c2 = _bias(dx0, dy0), _bias(dx1, dy1), _bias(dx2, dy2)
    px = i0 * 256 + 128
    py = j0 * 256 + 128
    f0 = dx0 * (py - ay0) - dy0 * (px - ax0) + c0
    f1 = dx1 * (py - ay1) - dy1 * (px - ax1) + c1
    f2 = dx2 * (py - ay2) - dy2 * (px - ax2) + c2
    return (1.0 / np.float64(a2), z[t, 0], z[t, 1], z[t, 2], c0, c1, c2,
            dx0, dy0, dx1, dy1, dx2, dy2, f0, f1, f2)


@numba.njit(cache=True, nogil=True, parallel=True)
def _setup(xy, sx0, sy0, sx1, sy1, S, box):
    """Snap (S (M, 6)) and clip each triangle's box of centres (box (M, 4):
    i0, i1, j0, j1, half-open; empty for zero area), both int32 arrays.  A shift
    by 8 is the floor division by 256, exactly."""
    for t in prange(xy.shape[0]):
        x0 = np.int64(np.rint(xy[t, 0, 0] * 256.0))
        y0 = np.int64(np.rint(xy[t, 0, 1] * 256.0))
        x1 = np.int64(np.rint(xy[t, 1, 0] * 256.0))
        y1 = np.int64(np.rint(xy[t, 1, 1] * 256.0))
        x2 = np.int64(np.rint(xy[t, 2, 0] * 256.0))
        y2 = np.int64(np.rint(xy[t, 2, 1] * 256.0))
        S[t, 0], S[t, 1], S[t, 2], S[t, 3], S[t, 4], S[t, 5] = x0, y0, x1, y1, x2, y2
        a2 = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
        i0 = max(-((128 - min(x0, x1, x2)) >> 8), sx0)  # first centre at or right of the box
        i1 = min(((max(x0, x1, x2) - 128) >> 8) + 1, sx1)
        j0 = max(-((128 - min(y0, y1, y2)) >> 8), sy0)
        j1 = min(((max(y0, y1, y2) - 128) >> 8) + 1, sy1)
        if a2 == 0 or i0 >= i1 or j0 >= j1:
            i0 = i1 = j0 = j1 = 0
        box[t, 0] = i0
        box[t, 1] = i1
        box[t, 2] = j0
        box[t, 3] = j1


@numba.njit(cache=True, nogil=True, parallel=True)
def _rasterize(S, box, z, offsets, write, o_tri, o_i, o_j, o_b, o_z):
    """Count (write False: offsets[t] = fragments of t) or fill (write True:
    offsets are the prefix sums) every triangle's fragments."""
    for t in prange(S.shape[0]):
        i0, i1 = np.int64(box[t, 0]), np.int64(box[t, 1])
        j0, j1 = np.int64(box[t, 2]), np.int64(box[t, 3])
        if i0 >= i1:
            if not write:
                offsets[t] = 0
            continue
        (r, z0, z1, z2, c0, c1, c2, dx0, dy0, dx1, dy1, dx2, dy2,
         f0, f1, f2) = _start(S, z, t, i0, j0)
        n = offsets[t] if write else 0
        for j in range(j0, j1):
            e0, e1, e2 = f0, f1, f2
            seen = False
            for i in range(i0, i1):
                if (e0 | e1 | e2) >= 0:
                    seen = True
                    w0 = np.float64(e0 - c0) * r
                    w1 = np.float64(e1 - c1) * r
                    w2 = np.float64(e2 - c2) * r
                    zz = w0 * z0 + w1 * z1 + w2 * z2
                    if zz >= 0.0 and zz <= 1.0:
                        if write:
                            o_tri[n] = t
                            o_i[n] = i
                            o_j[n] = j
                            o_b[n, 0] = w0
                            o_b[n, 1] = w1
                            o_b[n, 2] = w2
                            o_z[n] = zz
                        n += 1
                elif seen:
                    break  # past the span: the triangle is convex
                e0 -= dy0 * 256
                e1 -= dy1 * 256
                e2 -= dy2 * 256
            f0 += dx0 * 256
            f1 += dx1 * 256
            f2 += dx2 * 256
        if not write:
            offsets[t] = n


@numba.njit(cache=True, nogil=True, parallel=True)
def _bin(box, ntx, nty, sx, sy, nchunks):
    """Two-pass binning: (start (T + 1,), items) with the triangles meeting
    tile k, in triangle order, at items[start[k]:start[k + 1]].  The batch is
    cut into ``nchunks`` consecutive chunks counted and filled in parallel;
    chunk c's triangles go after those of chunks < c in every tile, so the
    order is the batch's whatever the chunking."""
    m = box.shape[0]
    nt = ntx * nty
    per = (m + nchunks - 1) // nchunks
    count = np.zeros((nchunks, nt), np.int64)
    for c in prange(nchunks):
        for t in range(c * per, min(m, (c + 1) * per)):
            if box[t, 0] >= box[t, 1]:
                continue
            tx0, tx1 = box[t, 0] >> sx, (box[t, 1] - 1) >> sx
            ty0, ty1 = box[t, 2] >> sy, (box[t, 3] - 1) >> sy
            for ty in range(ty0, ty1 + 1):
                for tx in range(tx0, tx1 + 1):
                    count[c, ty * ntx + tx] += 1
    start = np.zeros(nt + 1, np.int64)
    for k in range(nt):  # chunk offsets inside each tile, then the tiles' starts
        acc = start[k]
        for c in range(nchunks):
            n = count[c, k]
            count[c, k] = acc
            acc += n
        start[k + 1] = acc
    items = np.empty(start[nt], np.int32)
    for c in prange(nchunks):
        for t in range(c * per, min(m, (c + 1) * per)):
            if box[t, 0] >= box[t, 1]:
                continue
            tx0, tx1 = box[t, 0] >> sx, (box[t, 1] - 1) >> sx
            ty0, ty1 = box[t, 2] >> sy, (box[t, 3] - 1) >> sy
            for ty in range(ty0, ty1 + 1):
                for tx in range(tx0, tx1 + 1):
                    k = ty * ntx + tx
                    items[count[c, k]] = t
                    count[c, k] += 1
    return start, items


@numba.njit(cache=True, nogil=True, parallel=True)
def _resolve_tiles(S, box, z, start, items, ntx, nty, sx, sy, nslots, code, clear,
                   vtri, fb, vz, want_b):
    """Clear every tile of the buffer and draw its triangles in order with the
    depth test (code 0..3) or painter's last write (code -1).  ``fb`` is the
    flat (H W 3) barycentric buffer, written only when ``want_b`` (otherwise
    the Visibility computes them where they are needed)."""
    height, width = vtri.shape
    ft, fz = vtri.reshape(height * width), vz.reshape(height * width)
    for s in prange(nslots):
        for tile in range(s, ntx * nty, nslots):
            ty, tx = tile // ntx, tile % ntx
            X0, Y0 = tx << sx, ty << sy
            X1, Y1 = min(X0 + (1 << sx), width), min(Y0 + (1 << sy), height)
            for j in range(Y0, Y1):  # clear the tile: one contiguous run per array and row
                q0, q1 = j * width + X0, j * width + X1
                ft[q0:q1] = -1
                fz[q0:q1] = clear
                if want_b:
                    fb[3 * q0:3 * q1] = 0.0
            for k in range(start[tile], start[tile + 1]):
                t = items[k]
                i0, i1 = max(np.int64(box[t, 0]), X0), min(np.int64(box[t, 1]), X1)
                j0, j1 = max(np.int64(box[t, 2]), Y0), min(np.int64(box[t, 3]), Y1)
                if i0 >= i1 or j0 >= j1:
                    continue
                (r, z0, z1, z2, c0, c1, c2, dx0, dy0, dx1, dy1, dx2, dy2,
                 f0, f1, f2) = _start(S, z, t, i0, j0)
                for j in range(j0, j1):
                    e0, e1, e2 = f0, f1, f2
                    seen = False
                    for i in range(i0, i1):
                        if (e0 | e1 | e2) >= 0:
                            seen = True
                            w0 = np.float64(e0 - c0) * r
                            w1 = np.float64(e1 - c1) * r
                            w2 = np.float64(e2 - c2) * r
                            zz = w0 * z0 + w1 * z1 + w2 * z2
                            if zz >= 0.0 and zz <= 1.0:
                                if code < 0:
                                    zs = zz
                                else:
                                    zs = _quantize(zz, code)
                                q = np.uint64(j * width + i)
                                if code < 0 or zs < fz[q]:
                                    ft[q] = t
                                    if want_b:
                                        fb[3 * q] = w0
                                        fb[3 * q + 1] = w1
                                        fb[3 * q + 2] = w2
                                    fz[q] = zs
                        elif seen:
                            break
                        e0 -= dy0 * 256
                        e1 -= dy1 * 256
                        e2 -= dy2 * 256
                    f0 += dx0 * 256
                    f1 += dx1 * 256
                    f2 += dx2 * 256


def setup(tris: WindowTriangles, scissor: Scissor):
    """Snapped vertices (M, 6) and clipped centre boxes (M, 4), stored as
    int32 (|snapped| < 2**30; half the memory traffic of int64), computed
    and used in int64."""
    xy = np.ascontiguousarray(tris.xy, dtype=np.float64)
    S = np.empty((tris.n, 6), np.int32)
    box = np.empty((tris.n, 4), np.int32)
    _setup(xy, scissor.x0, scissor.y0, scissor.x1, scissor.y1, S, box)
    return S, box


class Numba:
    """``raster/edge_function@numba``: whole-batch kernels on every Numba thread."""

    def __init__(self, shift_x: int | None = None, shift_y: int = BAND_SHIFT, store_b: bool = False):
        # tiles of 2**shift_x x 2**shift_y pixels; shift_x None: full-width bands.  store_b False:
        # the resolve writes only triangle ids and depths, and the Visibility computes the
        # barycentrics (bit-identically) where they are needed.
        self.shift_x, self.shift_y, self.store_b = shift_x, shift_y, store_b

    def rasterize(self, tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
        S, box = setup(tris, scissor)
        z = np.ascontiguousarray(tris.z, dtype=np.float64)
        counts = np.empty(tris.n, np.int64)
        e_i, e_b = np.empty(0, np.int64), np.empty((0, 3))
        _rasterize(S, box, z, counts, False, e_i, e_i, e_i, e_b, e_b[:, 0])
        offsets = np.zeros(tris.n, np.int64)
        np.cumsum(counts[:-1], out=offsets[1:])
        n = int(offsets[-1] + counts[-1])
        tri, i, j = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
        b, zf = np.empty((n, 3)), np.empty(n)
        if n:
            _rasterize(S, box, z, offsets, True, tri, i, j, b, zf)
        return Fragments3D(tri, i, j, b, zf)

    def resolve(self, tris: WindowTriangles, scissor: Scissor, width: int, height: int,
                depth) -> Visibility:
        S, box = setup(tris, scissor)
        z = np.ascontiguousarray(tris.z, dtype=np.float64)
        sx, sy = self.shift_x, self.shift_y
        if sx is None:
            sx = max(5, (width - 1).bit_length())
        ntx, nty = -(-width >> sx), -(-height >> sy)
        nthreads = numba.get_num_threads()
        start, items = _bin(box, ntx, nty, sx, sy, nthreads if tris.n >= 4096 else 1)
        code = -1 if depth is None else depth.code
        clear = 1.0 if depth is None else depth_clear_value(code)
        vtri = np.empty((height, width), np.int64)
        fb = np.empty(height * width * 3 if self.store_b else 0)
        vz = np.empty((height, width))
        _resolve_tiles(S, box, z, start, items, ntx, nty, sx, sy, nthreads,
                       code, clear, vtri, fb, vz, self.store_b)
        if self.store_b:
            return Visibility(vtri, fb.reshape(height, width, 3), vz)
        return Visibility(vtri, None, vz, tris)
