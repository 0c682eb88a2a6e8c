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
  by default full-width bands of ``2**BAND_SHIFT = 32`` rows (two passes:
  count per tile, prefix sum, fill in triangle order; the batch is cut into
  one chunk per thread, counted and filled in parallel), then the tiles run
  in parallel (tiles handed out one at a time from a shared counter,
  ``workbench.render3d._kernels.fetch_add``, to whichever thread is free:
  ``prange`` alone splits them statically),
  each one clearing its part of the buffer and processing its triangles in
  order, clipped to the tile, with the z-test of :class:`DepthTest` (the
  depth quantised exactly as :func:`quantize_depth`, ``less`` against the
  clear value ``depth_clear_value``) or the painter's last write when
  ``depth`` is None, writing the :class:`Visibility` (tri, b, z) directly.
  Every pixel belongs to one tile and every tile keeps triangle order, so
  the result equals ``rasterize`` + :func:`resolve_fragments` exactly,
  whatever the number of threads or the tile shape.
* **resolve_image** (an optional fast path the renderer calls, issue 3):
  the resolve fused with the 8-bit frame buffer's write.  Interpolated
  colours (Gouraud, flat, unlit) are written as each fragment is stored,
  from the barycentrics the depth test computed (no depth buffer, or more
  than :data:`IMMEDIATE_MIN` triangles: by default always);
  otherwise, and for Phong shading, each tile is shaded right after it is
  drawn (:func:`_shade_tile`: barycentrics from the snapped vertices,
  interpolation, renormalisation, ``light_point`` of the shade backend;
  for Phong :func:`_shade_rows`, the same in passes over each row),
  one colour per visible pixel.  The bytes equal the unfused chain's
  (interpolate_visible_image, or interpolate_pixels_edges +
  split_renormalise + the lighting kernel + the conversion), tested in
  tests/test_render3d_fastpaths.py; Phong's up to the last bit of the
  normal and view vector (:func:`_shade_rows`): a byte may differ by one
  level where a colour lies within an ulp of a rounding boundary (none on
  the benchmark sphere).  The renderer may pass the setup
  (snapped vertices, boxes, 1 / 2A) it computed while writing the batch.
  An indexed batch (``indexed_batches``: the renderer's
  ``IndexedWindowTriangles``, vertex ids into per-vertex window
  coordinates and attributes) drawn with interpolated colours is read at
  its vertices: the renderer then writes 52 bytes a triangle instead of
  224 and the draw reads about 60 instead of 170 (the 1M-triangle
  terrain's frame about 110 -> 88 ms on one thread; tests/test_render3d_indexed.py).

Performance notes (measured, see benchmarks/bench_raster.py): the
Visibility of a 1024 x 1024 buffer is 40 MB (int64 tri, 3 float64 b,
float64 z), so clearing and writing it is a large part of a frame.  Full-
width bands keep each band's clear one contiguous run per array (memset
speed, prefetch-friendly) and the band (1.2 MiB of triangle ids and depths
and 96 KiB of image at 32 rows) in the 2 MiB L2 while it is drawn;
32 x 32 tiles cleared row by row were 3x slower to clear.  Flat 1-D views
indexed with unsigned integers avoid Numba's negative-index wraparound in
the inner loop.  Tried and dropped: a branch-free (select) pixel loop
over the box or the span (slower: not vectorised), exact per-row spans by
integer division, or stepped from row to row with a carried remainder
(no faster than stepping with an early exit: the icosphere's triangles
cover about 3 centres per row, so the per-row bookkeeping costs what the
skipped centres did), deferred shading of interpolated colours in passes
(slower than the immediate write: the barycentrics are recomputed).
Phong shading per tile (:func:`_shade_rows`) runs in passes over a row's
lit pixels with selects instead of branches, so consecutive pixels'
square roots and divisions overlap instead of forming one dependency
chain per pixel: the 1024^2 icosphere's fused kernel 43 -> 32 ms on one
thread, the same bytes.  The immediate interpolated-colour fragment loop
has its own copy with the vertex colours in locals (about 5%), and its own
loops without a depth buffer (:func:`_paint_rows`) and with one
(:func:`_depth_colour_rows`, a 24-bit buffer's loop apart) that leave out
the depth-range test and the colour clamp where the triangle's vertex
depths and colours show they cannot act: the culled icosphere's kernel 12.0
-> 10.4 ms, the unculled one's 25.2 -> 23.2 ms (one thread), the same
bytes.  The culled painter's loop then takes eight centres of a row per pass
(:func:`_paint8`: explicit LLVM vectors, masked stores, no per-centre
branch; :func:`_rows8`): the 1024^2 culled icosphere's frame 15.0 ->
12.6 ms on one thread (raster 11.5 -> 8.8), the same bytes; the
depth-tested immediate loop likewise (:func:`_depth8`, the z-test on the
lanes with a masked load; :func:`_rows8`): the unculled icosphere's
frame 1.1-1.4x faster in paired processes (one thread, a loaded host), the
1M-triangle terrain unchanged (its boxes are mostly below ``DEPTH_ROWS_MIN``).
Tried and dropped in that round: the span start computed exactly
from the left edges (a float estimate corrected by the integer edge
functions: 11.8 ms, slower than scanning), coverage collected per
triangle into buffers and shaded by a vectorised loop (12.2 ms: the
triangles' ~20 fragments leave LLVM's vector loop mostly to its scalar
remainder), unsigned triangle indices (no change), the same depth-range
shortcut in Phong's id-and-depth loop (0.3 ms of 32), one band for the
whole frame (1.2-1.35x slower on the icospheres, 0.98x on the terrain).
Tried and dropped in the sixth round: boxes of at most 2 x 2 centres
(89% of the terrain's) tested centre by centre without the row loops
(the draw 32.4 against 31.9 ms: no gain; as a helper function with 31
arguments, which Numba cannot inline, 35% slower).
Bands of 32 rows instead of 16 (fewer triangles drawn twice, once per band
they meet): frame time ratios 16-row / 32-row of 1.03 / 1.03 / 1.01 /
1.02 (culled, unculled, Phong, terrain) on one thread and 1.03 / 1.00 /
1.00 / 1.03 on two, interleaved frames.
Serial helpers called inside the parallel loop (:func:`_draw_tile`,
:func:`_shade_tile` and the inlined helpers) are compiled with
``error_model="numpy"``: with Python's error model every float division
carries a zero test that raises, which made the per-pixel lighting 6x
slower than in a ``prange`` body (parallel bodies use NumPy's model) and
the draw loop 2x slower; every division here has a non-zero divisor for
valid input, so results are unchanged.  Frame-sized buffers (Visibility,
snapped vertices, boxes) come from a per-instance
``workbench.render3d._kernels.BufferPool``: a buffer still referenced by
an earlier frame is never reused.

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
from llvmlite import ir
from numba import prange, types
from numba.core import cgutils
from numba.extending import intrinsic

from workbench.render3d._kernels import fetch_add, snap_box
from workbench.stages.raster import (Fragments3D, Scissor, Visibility, WindowTriangles,
                                     depth_clear_value)
from workbench_plugins.interp._kernels_numba import _lambda, to_u8
from workbench_plugins.shade._lighting_numba import light_point, one_sun, sun_lighting  # noqa: F401

#: resolve_image with a depth buffer writes interpolated colours as fragments
#: are stored (immediate) for batches above this many triangles, else per
#: tile after the tile is drawn (deferred: one colour per pixel whatever the
#: overdraw).  Without a depth buffer: immediate.  0: always immediate since
#: the immediate loop leaves out the depth-range test and the clamp where a
#: triangle allows it (:func:`_depth_colour_rows`): the unculled icosphere
#: (depth complexity 2) took 35.7-35.9 ms a frame immediate against
#: 36.9-41 ms deferred on one thread, 22.1 against 23.5-24.5 ms on two.
#: Scenes of much higher depth complexity may prefer a larger value.
IMMEDIATE_MIN = 0

#: Rows per band of the fused resolve (2**BAND_SHIFT): a band of a 1024-wide
#: buffer is 1.2 MiB of triangle ids and depths, so it stays in the 2 MiB L2
#: while it is drawn (16 rows measured 1-3% slower: more triangles meet two bands).
BAND_SHIFT = 5


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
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


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _bias(dx, dy):
    """0 for an edge whose centres are covered (left, or horizontal bottom), else -1."""
    return np.int64(dy < 0) + np.int64((dy == 0) & (dx > 0)) - 1  # branch-free


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _quantize(z, code):
    """quantize_depth for one value already in [0, 1]."""
    if code == 0:
        return np.float64(np.float32(z))
    if code == 1:
        return np.rint(z * 16777215.0)
    if code == 2:
        return np.rint(z * 65535.0)
    return z


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _start(S, t, i0, j0):
    """Per-triangle setup shared by both kernels: 1/|2A|,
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
    return (1.0 / np.float64(a2), c0, c1, c2,
            dx0, dy0, dx1, dy1, dx2, dy2, f0, f1, f2)


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _weights(e0, e1, e2, c0, c1, c2, r, z0, z1, z2):
    """Barycentrics ``b_k = E_k * (1 / |2A|)`` of a covered centre (e_k the
    biased edge functions, c_k their biases, r = 1 / |2A|) and its depth
    ``(b0 z0 + b1 z1) + b2 z2``."""
    w0 = np.float64(e0 - c0) * r
    w1 = np.float64(e1 - c1) * r
    w2 = np.float64(e2 - c2) * r
    return w0, w1, w2, w0 * z0 + w1 * z1 + w2 * z2


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _tile_span(box, t, sx, sy):
    """The tiles (tx0..tx1, ty0..ty1, inclusive) that triangle t's non-empty
    box meets, tiles being 2**sx x 2**sy pixels."""
    return box[t, 0] >> sx, (box[t, 1] - 1) >> sx, box[t, 2] >> sy, (box[t, 3] - 1) >> sy


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _pixel_bary(S, r, t, px, py):
    """Barycentrics of the centre (px, py) (1/256 pixel units) in snapped
    triangle t, ``float(E_k) * r`` with r = sign(2A) / |2A| (:func:`_inverse_areas`)."""
    x0, y0, x1, y1 = np.int64(S[t, 0]), np.int64(S[t, 1]), np.int64(S[t, 2]), np.int64(S[t, 3])
    x2, y2 = np.int64(S[t, 4]), np.int64(S[t, 5])
    b0 = np.float64((x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)) * r
    b1 = np.float64((x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)) * r
    b2 = np.float64((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) * r
    return b0, b1, b2


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _interp3(attrs, t, a, l0, l1, l2):
    """Attributes a, a + 1, a + 2 of triangle t interpolated with weights l_k."""
    return (l0 * attrs[t, 0, a] + l1 * attrs[t, 1, a] + l2 * attrs[t, 2, a],
            l0 * attrs[t, 0, a + 1] + l1 * attrs[t, 1, a + 1] + l2 * attrs[t, 2, a + 1],
            l0 * attrs[t, 0, a + 2] + l1 * attrs[t, 1, a + 2] + l2 * attrs[t, 2, a + 2])


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _interp3_at(attrs, r0, r1, r2, c0, c1, c2, a, l0, l1, l2):
    """:func:`_interp3` with corner k's attributes at attrs[r_k, c_k]
    (a gathered batch: r_k = t, c_k = k; an indexed one: r_k the vertex, c_k = 0)."""
    return (l0 * attrs[r0, c0, a] + l1 * attrs[r1, c1, a] + l2 * attrs[r2, c2, a],
            l0 * attrs[r0, c0, a + 1] + l1 * attrs[r1, c1, a + 1] + l2 * attrs[r2, c2, a + 1],
            l0 * attrs[r0, c0, a + 2] + l1 * attrs[r1, c1, a + 2] + l2 * attrs[r2, c2, a + 2])


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _corners(indexed, vid, t):
    """Where triangle t's corner k has its data: row R_k, depth column Z_k,
    1/w column W_k and attribute corner A_k.  A gathered batch: row t,
    columns k (z (T, 3), inv_w (T, 3), attrs (T, 3, K)); an indexed one
    (``vid`` the vertex ids): row vid[t, k] of the per-vertex window
    coordinates (x, y, z, 1/w: columns 2 and 3) and attrs (V, 1, K)."""
    if indexed:
        R0, R1, R2 = np.int64(vid[t, 0]), np.int64(vid[t, 1]), np.int64(vid[t, 2])
        return R0, R1, R2, 2, 2, 2, 3, 3, 3, 0, 0, 0
    R = np.int64(t)
    return R, R, R, 0, 1, 2, 0, 1, 2, 0, 1, 2


@numba.njit(cache=True, nogil=True, parallel=True)
def _setup(xy, sx0, sy0, sx1, sy1, S, box):
    """Snap (S (M, 6)) and clip each triangle's box of centres (box (M, 4):
    i0, i1, j0, j1, half-open; empty for zero area), both int32 arrays, by the
    renderer's shared :func:`workbench.render3d._kernels.snap_box`."""
    for t in prange(xy.shape[0]):
        snap_box(np.int64(np.rint(xy[t, 0, 0] * 256.0)), np.int64(np.rint(xy[t, 0, 1] * 256.0)),
                 np.int64(np.rint(xy[t, 1, 0] * 256.0)), np.int64(np.rint(xy[t, 1, 1] * 256.0)),
                 np.int64(np.rint(xy[t, 2, 0] * 256.0)), np.int64(np.rint(xy[t, 2, 1] * 256.0)),
                 sx0, sy0, sx1, sy1, S, box, t)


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
        r, c0, c1, c2, dx0, dy0, dx1, dy1, dx2, dy2, f0, f1, f2 = _start(S, t, i0, j0)
        z0, z1, z2 = z[t, 0], z[t, 1], z[t, 2]
        n = offsets[t] if write else 0
        for j in range(j0, j1):
            e0, e1, e2 = f0, f1, f2
            seen = False
            for i in range(i0, i1):
                if (e0 | e1 | e2) >= 0:
                    seen = True
                    w0, w1, w2, zz = _weights(e0, e1, e2, c0, c1, c2, r, z0, z1, z2)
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
            tx0, tx1, ty0, ty1 = _tile_span(box, t, sx, sy)
            if tx0 == tx1 and ty0 == ty1:  # one tile (most triangles): no loop to mispredict
                count[c, ty0 * ntx + tx0] += 1
                continue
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
            tx0, tx1, ty0, ty1 = _tile_span(box, t, sx, sy)
            if tx0 == tx1 and ty0 == ty1:
                k = ty0 * ntx + tx0
                items[count[c, k]] = t
                count[c, k] += 1
                continue
            for ty in range(ty0, ty1 + 1):
                for tx in range(tx0, tx1 + 1):
                    k = ty * ntx + tx
                    items[count[c, k]] = t
                    count[c, k] += 1
    return start, items


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _u8_unit(v):
    """:func:`to_u8` of a v known to lie in [0, 1 + a few ulps]: rint(v * 255)
    is at most 255 there, so the clamp changes nothing and is left out."""
    return np.uint8(np.rint(v * 255.0))


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _span_rows(DEPTH, FAST, t, i0, i1, j0, j1, width, code, edges, bias, depths, inv_w, perspective,
               colours, ft, fz, out):
    """The row walk shared by :func:`_paint_rows` and
    :func:`_depth_colour_rows`: triangle t's rows j0..j1-1, columns
    i0..i1-1, edge functions f_k at (i0, j0) stepped by -s_k per pixel and
    +u_k per row (int64), a row left at the first centre past its span (the
    triangle is convex).  Each covered centre's depth zz and perspective
    weights give an interpolated colour written with the fragment.  The
    callers pass the flags as constants, so each call compiles to its own
    loop: ``DEPTH`` the z-test (``less`` against ``fz``, the depth
    quantised by ``code``) or the painter's last write; ``FAST`` leaves out the depth-range test and
    the colour clamp (valid when the caller has shown neither can fail).
    The per-triangle values come as tuples (a call of more than 30
    arguments is a ``*args`` call in CPython 3.11, which Numba cannot
    inline): ``edges`` (f_k, s_k, u_k), ``bias`` (c_k, r), ``depths``
    z_k, ``inv_w`` 1/w_k, ``colours`` a_kc row by row."""
    f0, f1, f2, s0, s1, s2, u0, u1, u2 = edges
    c0, c1, c2, r = bias
    z0, z1, z2 = depths
    iw0, iw1, iw2 = inv_w
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = colours
    for j in range(j0, j1):
        e0, e1, e2 = f0, f1, f2
        seen = False
        qb = j * width
        for i in range(i0, i1):
            if (e0 | e1 | e2) >= 0:
                seen = True
                w0, w1, w2, zz = _weights(e0, e1, e2, c0, c1, c2, r, z0, z1, z2)
                if FAST or (zz >= 0.0 and zz <= 1.0):
                    q = np.uint64(qb + i)
                    zs = zz
                    if DEPTH:
                        zs = _quantize(zz, code)
                    if not DEPTH or zs < fz[q]:
                        ft[q] = t
                        if DEPTH:  # (the painter's raw depths are left to Visibility.z)
                            fz[q] = zs
                        l0, l1, l2 = _lambda(w0, w1, w2, iw0, iw1, iw2, perspective)
                        v0 = l0 * a00 + l1 * a10 + l2 * a20
                        v1 = l0 * a01 + l1 * a11 + l2 * a21
                        v2 = l0 * a02 + l1 * a12 + l2 * a22
                        if FAST:
                            out[3 * q], out[3 * q + 1], out[3 * q + 2] = _u8_unit(v0), _u8_unit(v1), _u8_unit(v2)
                        else:
                            out[3 * q], out[3 * q + 1], out[3 * q + 2] = to_u8(v0), to_u8(v1), to_u8(v2)
            elif seen:
                break  # past the span: the triangle is convex
            e0 -= s0
            e1 -= s1
            e2 -= s2
        f0 += u0
        f1 += u1
        f2 += u2


# -- eight centres of a row at once (the culled painter's loop) -----------------------------------------
#
# Most rows of a small triangle's box hold a span of 2-5 covered centres.  The scalar loop pays a branch
# per centre and mispredicts where the span starts and ends; :func:`_paint8` evaluates eight consecutive
# centres of a row as LLVM vectors (AVX-512: one register per quantity) and stores the covered ones with
# masked stores, so a short span costs one pass and no per-centre branch.  Every lane computes exactly the
# scalar expressions, in the same order, with no contraction: b_k = float(E_k) * r, q_k = b_k / w_k,
# l_k = q_k * (1 / ((q0 + q1) + q2)), v = (l0 a0 + l1 a1) + l2 a2, rint(v * 255) (round half to even, as
# np.rint); IEEE operations on vector lanes round as the scalar ones do, so the bytes are the same.

_I1, _I8, _I32, _I64, _F64 = ir.IntType(1), ir.IntType(8), ir.IntType(32), ir.IntType(64), ir.DoubleType()


def _lanes(idx):
    """A shufflevector mask of i32 indices."""
    return ir.Constant(ir.VectorType(_I32, len(idx)), [ir.Constant(_I32, int(x)) for x in idx])


def _vector_name(vt) -> str:
    e = vt.element
    return f"v{vt.count}" + ("f64" if isinstance(e, ir.DoubleType) else f"i{e.width}")


def _masked_intrinsic(builder, op: str, vt, ret, args):
    """Declare ``llvm.masked.<op>`` for vector type ``vt`` (its name mangled
    for opaque or typed pointers, whichever this llvmlite emits)."""
    pt = vt.as_pointer()
    suffix = "p0" if getattr(pt, "is_opaque", False) else "p0" + _vector_name(vt)
    fnty = ir.FunctionType(ret, [a.type if hasattr(a, "type") else a for a in args])
    return cgutils.get_or_insert_function(builder.module, fnty, f"llvm.masked.{op}.{_vector_name(vt)}.{suffix}")


def _masked_store(builder, value, ptr, align: int, mask) -> None:
    """llvm.masked.store of vector ``value`` at ``ptr``, lanes where ``mask``."""
    vt = value.type
    args = [value, builder.bitcast(ptr, vt.as_pointer()), ir.Constant(_I32, align), mask]
    builder.call(_masked_intrinsic(builder, "store", vt, ir.VoidType(), args), args)


def _masked_load(builder, ptr, align: int, mask, passthru):
    """llvm.masked.load of a vector like ``passthru`` at ``ptr``: lanes where
    ``mask``, ``passthru``'s elsewhere (nothing is read there)."""
    vt = passthru.type
    args = [builder.bitcast(ptr, vt.as_pointer()), ir.Constant(_I32, align), mask, passthru]
    return builder.call(_masked_intrinsic(builder, "load", vt, vt, args), args)


def _int_tuple(x, count: int) -> bool:
    return isinstance(x, types.UniTuple) and x.count == count and isinstance(x.dtype, types.Integer)


def _flat_array(x, dtype) -> bool:
    return isinstance(x, types.Array) and x.ndim == 1 and x.dtype == dtype


def _chunk8_codegen(depth: bool):
    """Code generation of :func:`_paint8` (``depth`` False) and
    :func:`_depth8` (True): the arguments (e, steps, weights, t, ft, [fz,]
    out, q, n, [code])."""
    def codegen(context, builder, signature, args):
        if depth:
            e_, steps_, weights_, t_, ft_, fz_, out_, q_, n_, code_ = args
            te, tst, tw, tt, tft, tfz, tout, tq, tn, tcode = signature.args
        else:
            e_, steps_, weights_, t_, ft_, out_, q_, n_ = args
            te, tst, tw, tt, tft, tout, tq, tn = signature.args
        fta, outa = context.make_array(tft)(context, builder, ft_), context.make_array(tout)(context, builder, out_)
        V8I, V8F = ir.VectorType(_I64, 8), ir.VectorType(_F64, 8)

        def splat(x, vt):
            v = builder.insert_element(ir.Constant(vt, ir.Undefined), x, ir.Constant(_I32, 0))
            return builder.shuffle_vector(v, ir.Constant(vt, ir.Undefined), _lanes([0] * vt.count))

        def const(x):
            return ir.Constant(V8F, [ir.Constant(_F64, x)] * 8)

        def item(tup, k, ty, to):
            return context.cast(builder, builder.extract_value(tup, k), ty.dtype, to)

        lane = ir.Constant(V8I, [ir.Constant(_I64, k) for k in range(8)])
        ev = [builder.sub(splat(item(e_, k, te, types.int64), V8I),
                          builder.mul(splat(item(steps_, k, tst, types.int64), V8I), lane)) for k in range(3)]
        covered = builder.icmp_signed(">=", builder.or_(builder.or_(ev[0], ev[1]), ev[2]), ir.Constant(V8I, None))
        inside = builder.icmp_signed("<", lane, splat(context.cast(builder, n_, tn, types.int64), V8I))
        mask = builder.and_(covered, inside)
        bits = builder.zext(builder.bitcast(mask, _I8), _I64)
        with builder.if_then(builder.icmp_unsigned("!=", bits, ir.Constant(_I64, 0)), likely=True):
            w = [item(weights_, k, tw, types.float64) for k in range(tw.count)]
            qq = context.cast(builder, q_, tq, types.int64)
            bk = []
            for k in range(3):  # b_k = float(E_k) r with E_k = e_k - c_k
                bk.append(builder.fmul(builder.sitofp(
                    builder.sub(ev[k], splat(item(steps_, 3 + k, tst, types.int64), V8I)), V8F), splat(w[0], V8F)))
            store = mask
            if depth:  # (b0 z0 + b1 z1) + b2 z2, quantised by the code, the z-test "less"
                zz = builder.fadd(builder.fadd(builder.fmul(bk[0], splat(w[13], V8F)),
                                               builder.fmul(bk[1], splat(w[14], V8F))),
                                  builder.fmul(bk[2], splat(w[15], V8F)))
                rint = cgutils.get_or_insert_function(builder.module, ir.FunctionType(V8F, [V8F]), "llvm.rint.v8f64")
                code = context.cast(builder, code_, tcode, types.int64)
                z24 = builder.call(rint, [builder.fmul(zz, const(16777215.0))])
                z16 = builder.call(rint, [builder.fmul(zz, const(65535.0))])
                z32 = builder.fpext(builder.fptrunc(zz, ir.VectorType(ir.FloatType(), 8)), V8F)
                zs = builder.select(builder.icmp_signed("==", code, ir.Constant(_I64, 1)), z24,
                                    builder.select(builder.icmp_signed("==", code, ir.Constant(_I64, 2)), z16,
                                                   builder.select(builder.icmp_signed("==", code, ir.Constant(_I64, 0)),
                                                                  z32, zz)))
                fza = context.make_array(tfz)(context, builder, fz_)
                zptr = builder.gep(fza.data, [qq])
                old = _masked_load(builder, zptr, 8, mask, const(0.0))
                store = builder.and_(mask, builder.fcmp_ordered("<", zs, old))
                _masked_store(builder, zs, zptr, 8, store)
            def shade_and_store(store):  # the lanes' colours, then the stores where ``store``
                qk = [builder.fmul(bk[k], splat(w[1 + k], V8F)) for k in range(3)]  # q_k = b_k / w_k
                rr = builder.fdiv(const(1.0), builder.fadd(builder.fadd(qk[0], qk[1]), qk[2]))
                lk = [builder.fmul(x, rr) for x in qk]
                rint = cgutils.get_or_insert_function(builder.module, ir.FunctionType(V8F, [V8F]), "llvm.rint.v8f64")
                chan = []
                for c in range(3):
                    v = builder.fadd(builder.fadd(builder.fmul(lk[0], splat(w[4 + c], V8F)),
                                                  builder.fmul(lk[1], splat(w[7 + c], V8F))),
                                     builder.fmul(lk[2], splat(w[10 + c], V8F)))
                    x = builder.call(rint, [builder.fmul(v, const(255.0))])
                    chan.append(builder.trunc(builder.fptosi(x, ir.VectorType(_I32, 8)), ir.VectorType(_I8, 8)))
                _masked_store(builder, splat(context.cast(builder, t_, tt, types.int64), V8I),
                              builder.gep(fta.data, [qq]), 8, store)
                rg = builder.shuffle_vector(chan[0], chan[1], _lanes(range(16)))
                b16 = builder.shuffle_vector(chan[2], ir.Constant(ir.VectorType(_I8, 8), None), _lanes(range(16)))
                # byte 3 k + c of the run is channel c of lane k (16 + k: the blue vector's lane k)
                rgb = builder.shuffle_vector(rg, b16, _lanes([(m % 3) * 8 + m // 3 for m in range(24)] + [0] * 8))
                m32 = builder.shuffle_vector(store, ir.Constant(ir.VectorType(_I1, 8), None),
                                             _lanes([m // 3 for m in range(24)] + [8] * 8))  # (8: a false lane)
                _masked_store(builder, rgb, builder.gep(outa.data, [builder.mul(qq, ir.Constant(_I64, 3))]), 1, m32)

            if depth:  # every lane behind what is stored (a back face drawn late): no colours
                with builder.if_then(builder.icmp_unsigned("!=", builder.bitcast(store, _I8), ir.Constant(_I8, 0))):
                    shade_and_store(store)
            else:
                shade_and_store(store)
        return bits

    return codegen


@intrinsic
def _paint8(typingctx, e, steps, weights, t, ft, out, q, n):
    """Centres q .. q + n - 1 (n <= 8) of one row for triangle ``t``, the
    culled painter's fast loop (perspective weights, no depth, colours known
    in [0, 1]): lane k's biased edge functions are ``e_j - k s_j`` (``e`` the
    three at lane 0, ``steps`` (s_0, s_1, s_2, c_0, c_1, c_2): per-centre
    steps and biases, int64); a lane is covered where all three are >= 0
    and k < n.  Covered lanes get ``ft[q + k] = t`` and their three colour
    bytes ``out[3 (q + k) ..]`` from ``weights`` (r = 1 / |2A|, 1/w_0..2,
    the vertex colours a_jc row by row: 13 floats).  Returns the covered
    lanes as a bit mask (bit k: lane k).  No bounds checks: the caller
    guarantees that the n centres lie in ``ft`` and ``out``; lanes past n
    are neither read nor written."""
    if not (_int_tuple(e, 3) and _int_tuple(steps, 6) and isinstance(weights, types.UniTuple)
            and weights.count == 13 and isinstance(weights.dtype, types.Float) and _flat_array(ft, types.int64)
            and _flat_array(out, types.uint8) and all(isinstance(x, types.Integer) for x in (t, q, n))):
        return None
    return types.int64(e, steps, weights, t, ft, out, q, n), _chunk8_codegen(False)


@intrinsic
def _depth8(typingctx, e, steps, weights, t, ft, fz, out, q, n, code):
    """:func:`_paint8` with the z-test (the depth-tested loop where the
    triangle's depths and colours allow the fast form): ``weights`` gains
    the vertex depths z_0..2 (16 floats); a covered lane's depth ``(b0 z0 +
    b1 z1) + b2 z2`` quantised by ``code`` (0 float32, 1 24-bit, 2 16-bit,
    3 float64, as :func:`_quantize`) is stored with its id and colour where
    it is less than ``fz[q + k]`` (read only at covered lanes).  Returns the
    covered lanes (not the passing ones) as a bit mask."""
    if not (_int_tuple(e, 3) and _int_tuple(steps, 6) and isinstance(weights, types.UniTuple)
            and weights.count == 16 and isinstance(weights.dtype, types.Float) and _flat_array(ft, types.int64)
            and _flat_array(fz, types.float64) and _flat_array(out, types.uint8)
            and all(isinstance(x, types.Integer) for x in (t, q, n, code))):
        return None
    return types.int64(e, steps, weights, t, ft, fz, out, q, n, code), _chunk8_codegen(True)


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _rows8(DEPTH, t, i0, i1, j0, j1, width, code, f0, f1, f2, s0, s1, s2, u0, u1, u2, c0, c1, c2, weights,
           ft, fz, out):
    """:func:`_span_rows`'s fast case (no depth-range test, no clamp,
    perspective weights) eight centres of a row at a time: the culled
    painter's (:func:`_paint8`, ``DEPTH`` False: ``fz`` and ``code``
    unused) or with the z-test (:func:`_depth8`, ``weights`` then ending
    with the vertex depths); the same stores, so the same bits.  The caller
    passes ``DEPTH`` as a constant, so each call compiles to its own loop.
    A row ends at the first chunk whose covered lanes stop before its last
    valid lane, or at the first empty chunk after a covered one (a convex
    triangle covers one run of centres per row)."""
    steps = (s0, s1, s2, c0, c1, c2)
    for j in range(j0, j1):
        e0, e1, e2 = f0, f1, f2
        seen = False
        qb = j * width
        i = i0
        while i < i1:
            n = min(8, i1 - i)
            if DEPTH:
                bits = _depth8((e0, e1, e2), steps, weights, t, ft, fz, out, qb + i, n, code)
            else:
                bits = _paint8((e0, e1, e2), steps, weights, t, ft, out, qb + i, n)
            if bits != 0:
                seen = True
                if (bits >> (n - 1)) & 1 == 0:
                    break  # the run ended inside this chunk
            elif seen:
                break
            e0 -= 8 * s0
            e1 -= 8 * s1
            e2 -= 8 * s2
            i += 8
        f0 += u0
        f1 += u1
        f2 += u2


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _safe_depths_colours(z0, z1, z2, a00, a01, a02, a10, a11, a12, a20, a21, a22):
    """(zsafe, unit): every vertex depth strictly inside (0, 1), so the
    depth-range test cannot fail (z is a convex combination, up to
    rounding); every colour in [0, 1], so the interpolated one lies in [0, 1
    + a few ulps] (weights >= 0 summing to 1 up to rounding), for which
    rint(v * 255) <= 255 and the clamp changes nothing."""
    zsafe = min(z0, z1, z2) > 1e-9 and max(z0, z1, z2) < 1.0 - 1e-9
    unit = min(a00, a01, a02, a10, a11, a12, a20, a21, a22) >= 0.0 and \
        max(a00, a01, a02, a10, a11, a12, a20, a21, a22) <= 1.0
    return zsafe, unit


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _paint_rows(t, i0, i1, j0, j1, width, f0, f1, f2, dx0, dy0, dx1, dy1, dx2, dy2, c0, c1, c2, r,
                z0, z1, z2, iw0, iw1, iw2, perspective, a00, a01, a02, a10, a11, a12, a20, a21, a22, ft, fz, out):
    """The immediate interpolated-colour loop of :func:`_draw_tile` without a
    depth buffer (the painter's last write: the culled convex icosphere):
    triangle t's rows j0..j1-1, columns i0..i1-1 (edge functions f_k at
    (i0, j0), biases c_k, r = 1 / |2A|, vertex depths z_k, 1/w_k iw_k,
    colours a_kc).  Where :func:`_safe_depths_colours` shows that neither
    the depth-range test nor the colour clamp can fail, the loop runs
    without both (:func:`_span_rows`), the same bytes.  The 1024^2 culled
    icosphere's fused kernel: 12.0 -> 10.4 ms on one thread.  No depth is
    stored (``fz`` is not written): :meth:`EdgeFunctionNumba.resolve_image`
    leaves the painter's raw depths to ``Visibility.z``."""
    s0, s1, s2 = dy0 * 256, dy1 * 256, dy2 * 256
    u0, u1, u2 = dx0 * 256, dx1 * 256, dx2 * 256
    zsafe, unit = _safe_depths_colours(z0, z1, z2, a00, a01, a02, a10, a11, a12, a20, a21, a22)
    E, C, Z, W = (f0, f1, f2, s0, s1, s2, u0, u1, u2), (c0, c1, c2, r), (z0, z1, z2), (iw0, iw1, iw2)
    A = (a00, a01, a02, a10, a11, a12, a20, a21, a22)
    if zsafe and unit and perspective:
        _rows8(False, t, i0, i1, j0, j1, width, -1, f0, f1, f2, s0, s1, s2, u0, u1, u2, c0, c1, c2,
               (r, iw0, iw1, iw2, a00, a01, a02, a10, a11, a12, a20, a21, a22), ft, fz, out)
    else:
        _span_rows(False, False, t, i0, i1, j0, j1, width, -1, E, C, Z, W, perspective, A, ft, fz, out)


#: Boxes of at least this many pixels take :func:`_depth_colour_rows` (its
#: per-triangle tests cost more than they save on the terrain's 1-pixel triangles).
DEPTH_ROWS_MIN = 6


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _depth_colour_rows(t, i0, i1, j0, j1, width, code, f0, f1, f2, dx0, dy0, dx1, dy1, dx2, dy2, c0, c1, c2, r,
                       z0, z1, z2, iw0, iw1, iw2, perspective, a00, a01, a02, a10, a11, a12, a20, a21, a22,
                       ft, fz, out):
    """:func:`_paint_rows` with the depth test (code 0..3, ``less``): the
    same two per-triangle facts leave out the depth-range test and the
    colour clamp, the same bytes; the 24-bit depth buffer (code 1) has a
    loop of its own."""
    s0, s1, s2 = dy0 * 256, dy1 * 256, dy2 * 256
    u0, u1, u2 = dx0 * 256, dx1 * 256, dx2 * 256
    zsafe, unit = _safe_depths_colours(z0, z1, z2, a00, a01, a02, a10, a11, a12, a20, a21, a22)
    E, C, Z, W = (f0, f1, f2, s0, s1, s2, u0, u1, u2), (c0, c1, c2, r), (z0, z1, z2), (iw0, iw1, iw2)
    A = (a00, a01, a02, a10, a11, a12, a20, a21, a22)
    if zsafe and unit and perspective:
        _rows8(True, t, i0, i1, j0, j1, width, code, f0, f1, f2, s0, s1, s2, u0, u1, u2, c0, c1, c2,
               (r, iw0, iw1, iw2, a00, a01, a02, a10, a11, a12, a20, a21, a22, z0, z1, z2), ft, fz, out)
    elif zsafe and unit:
        _span_rows(True, True, t, i0, i1, j0, j1, width, code, E, C, Z, W, perspective, A, ft, fz, out)
    else:
        _span_rows(True, False, t, i0, i1, j0, j1, width, code, E, C, Z, W, perspective, A, ft, fz, out)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _draw_tile(S, box, z, items, k0, k1, X0, X1, Y0, Y1, width, code, clear, ft, fb, fz, want_b,
               immediate, inv_w, attrs, perspective, source, const, colour8, background, colour_at, out, vid):
    """Clear the tile [X0, X1) x [Y0, Y1) of the flat buffers and draw the
    triangles items[k0:k1] into it in order, with the depth test (code
    0..3) or the painter's last write (code -1).  ``fz`` empty (painter
    only): no depths are cleared or stored.  ``immediate``: also write
    each stored fragment's 8-bit colour into ``out`` (flat H W 3; the tile
    cleared to ``background``): the source's constant ``colour8`` or the
    colour attributes at ``colour_at`` interpolated with the fragment's
    barycentrics, which are bit for bit those :func:`_shade_tile` evaluates
    (``float(E_k) / |2A|`` either way), so the bytes are the same.

    Per-triangle data: ``z`` (M, 3), ``inv_w`` (M, 3), ``attrs`` (M, 3, K);
    or, for an indexed batch (``vid`` (M, 3) the triangles' vertex ids,
    not empty), per vertex: ``z`` and ``inv_w`` both the (V, 4) window
    coordinates (x, y, z, 1/w) and ``attrs`` (V, 1, K), read at the
    triangle's vertices (the values a gathered batch holds)."""
    indexed = vid.shape[0] > 0
    store_z = fz.shape[0] > 0  # else (the painter only) depths are left to Visibility.z
    for j in range(Y0, Y1):  # clear the tile: one contiguous run per array and row
        q0, q1 = j * width + X0, j * width + X1
        ft[q0:q1] = -1
        if store_z:
            fz[q0:q1] = clear
        if want_b:
            fb[3 * q0:3 * q1] = 0.0
        if immediate:
            if background[0] == background[1] and background[1] == background[2]:
                out[3 * q0:3 * q1] = background[0]  # a grey background: one fill
            else:
                for q in range(q0, q1):
                    out[3 * q], out[3 * q + 1], out[3 * q + 2] = background[0], background[1], background[2]
    for k in range(k0, k1):
        t = items[k]
        i0, i1 = max(np.int64(box[t, 0]), X0), min(np.int64(box[t, 1]), X1)
        j0, j1 = max(np.int64(box[t, 2]), Y0), min(np.int64(box[t, 3]), Y1)
        if i0 >= i1 or j0 >= j1:
            continue
        r, c0, c1, c2, dx0, dy0, dx1, dy1, dx2, dy2, f0, f1, f2 = _start(S, t, i0, j0)
        R0, R1, R2, Z0, Z1, Z2, W0, W1, W2, A0, A1, A2 = _corners(indexed, vid, t)
        z0, z1, z2 = z[R0, Z0], z[R1, Z1], z[R2, Z2]
        flat = False
        r8 = g8 = b8 = np.uint8(0)
        iw0 = iw1 = iw2 = 0.0
        if immediate:
            s = source[t]
            flat = const[s]
            if flat:  # (colour8 may have one row only when no source is constant)
                r8, g8, b8 = colour8[s, 0], colour8[s, 1], colour8[s, 2]
            iw0, iw1, iw2 = inv_w[R0, W0], inv_w[R1, W1], inv_w[R2, W2]
        if immediate and not flat and not want_b:
            # the interpolated-colour loop on its own, the vertex colours in locals (stores into
            # ``out`` could alias ``attrs`` as far as LLVM knows): fewer flags tested per fragment
            a = colour_at
            a00, a01, a02 = attrs[R0, A0, a], attrs[R0, A0, a + 1], attrs[R0, A0, a + 2]
            a10, a11, a12 = attrs[R1, A1, a], attrs[R1, A1, a + 1], attrs[R1, A1, a + 2]
            a20, a21, a22 = attrs[R2, A2, a], attrs[R2, A2, a + 1], attrs[R2, A2, a + 2]
            painter = code < 0
            if painter:  # no depth buffer: every fragment in the depth range is written
                _paint_rows(t, i0, i1, j0, j1, width, f0, f1, f2, dx0, dy0, dx1, dy1, dx2, dy2, c0, c1, c2, r,
                            z0, z1, z2, iw0, iw1, iw2, perspective, a00, a01, a02, a10, a11, a12, a20, a21, a22,
                            ft, fz, out)
                continue
            if (j1 - j0) * (i1 - i0) >= DEPTH_ROWS_MIN:
                _depth_colour_rows(t, i0, i1, j0, j1, width, code, f0, f1, f2, dx0, dy0, dx1, dy1, dx2, dy2,
                                   c0, c1, c2, r, z0, z1, z2, iw0, iw1, iw2, perspective, a00, a01, a02, a10,
                                   a11, a12, a20, a21, a22, ft, fz, out)
                continue
            for j in range(j0, j1):
                e0, e1, e2 = f0, f1, f2
                seen = False
                for i in range(i0, i1):
                    if (e0 | e1 | e2) >= 0:
                        seen = True
                        w0, w1, w2, zz = _weights(e0, e1, e2, c0, c1, c2, r, z0, z1, z2)
                        if zz >= 0.0 and zz <= 1.0:
                            q = np.uint64(j * width + i)
                            zs = zz if painter else _quantize(zz, code)
                            if painter or zs < fz[q]:
                                ft[q] = t
                                fz[q] = zs
                                l0, l1, l2 = _lambda(w0, w1, w2, iw0, iw1, iw2, perspective)
                                out[3 * q] = to_u8(l0 * a00 + l1 * a10 + l2 * a20)
                                out[3 * q + 1] = to_u8(l0 * a01 + l1 * a11 + l2 * a21)
                                out[3 * q + 2] = to_u8(l0 * a02 + l1 * a12 + l2 * a22)
                    elif seen:
                        break
                    e0 -= dy0 * 256
                    e1 -= dy1 * 256
                    e2 -= dy2 * 256
                f0 += dx0 * 256
                f1 += dx1 * 256
                f2 += dx2 * 256
            continue
        for j in range(j0, j1):
            e0, e1, e2 = f0, f1, f2
            seen = False
            for i in range(i0, i1):
                if (e0 | e1 | e2) >= 0:
                    seen = True
                    w0, w1, w2, zz = _weights(e0, e1, e2, c0, c1, c2, r, z0, z1, z2)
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
                            if store_z:
                                fz[q] = zs
                            if immediate:
                                if flat:
                                    out[3 * q], out[3 * q + 1], out[3 * q + 2] = r8, g8, b8
                                else:
                                    l0, l1, l2 = _lambda(w0, w1, w2, iw0, iw1, iw2, perspective)
                                    for c in range(3):
                                        a = colour_at + c
                                        out[3 * q + c] = to_u8(l0 * attrs[R0, A0, a] + l1 * attrs[R1, A1, a]
                                                               + l2 * attrs[R2, A2, a])
                elif seen:
                    break
                e0 -= dy0 * 256
                e1 -= dy1 * 256
                e2 -= dy2 * 256
            f0 += dx0 * 256
            f1 += dx1 * 256
            f2 += dx2 * 256


@numba.njit(cache=True, nogil=True, parallel=True)
def _resolve_tiles(S, box, z, start, items, ntx, nty, sx, sy, workers, code, clear,
                   vtri, fb, vz, want_b):
    """Clear every tile of the buffer and draw its triangles in order with the
    depth test (code 0..3) or painter's last write (code -1).  ``fb`` is the
    flat (H W 3) barycentric buffer, written only when ``want_b`` (otherwise
    the Visibility computes them where they are needed)."""
    height, width = vtri.shape
    ft, fz = vtri.reshape(height * width), vz.reshape(height * width)
    dummy_w, dummy_a, dummy_s = np.empty((0, 3)), np.empty((0, 3, 0)), np.empty(0, np.int64)
    dummy_c, dummy_8 = np.empty(0, np.bool_), np.empty((1, 3), np.uint8)
    no_vid = np.empty((0, 3), np.int32)
    ntiles = ntx * nty
    nxt = np.zeros(1, np.int64)  # the next tile to draw: each thread takes one when it is free
    for _worker in prange(max(1, min(workers, ntiles))):
        tile = fetch_add(nxt, 1)
        while tile < ntiles:
            ty, tx = tile // ntx, tile % ntx
            X0, Y0 = tx << sx, ty << sy
            X1, Y1 = min(X0 + (1 << sx), width), min(Y0 + (1 << sy), height)
            _draw_tile(S, box, z, items, start[tile], start[tile + 1], X0, X1, Y0, Y1, width, code, clear,
                       ft, fb, fz, want_b, False, dummy_w, dummy_a, False, dummy_s, dummy_c, dummy_8, dummy_8[0],
                       0, dummy_8[0], no_vid)
            tile = fetch_add(nxt, 1)


@numba.njit(cache=True, nogil=True, parallel=True)
def _inverse_areas(S, rs):
    """rs[t] = sign(2A) / |2A| of the snapped triangle (0 for zero area), as
    :meth:`workbench.stages.raster.Visibility.edge_setup` computes it."""
    for t in prange(S.shape[0]):
        x0, y0 = np.int64(S[t, 0]), np.int64(S[t, 1])
        a2 = (np.int64(S[t, 2]) - x0) * (np.int64(S[t, 5]) - y0) - (np.int64(S[t, 3]) - y0) * (np.int64(S[t, 4]) - x0)
        if a2 == 0:
            rs[t] = 0.0
        else:
            r = 1.0 / np.float64(abs(a2))
            rs[t] = r if a2 > 0 else -r


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _shade_tile(S, rs, X0, X1, Y0, Y1, width, ft, inv_w, attrs, perspective, source, const, colour8,
                material, background, colour_at, eye_at, normal_at, lit, light, out):
    """Write the 8-bit colour of every pixel of the tile into ``out`` (flat
    H W 3): the background where ``ft`` is -1; a source's constant colour;
    else the colour attributes at ``colour_at`` interpolated (``lit``
    False), or the eye position and normal interpolated, the normal
    renormalised and lit (``lit`` True: Phong shading).  The operations are
    those of interpolate_visible_image, interpolate_pixels_edges,
    split_renormalise and light_point, in their order: the same bits."""
    # unpacked once: indexing the tuple per pixel costs a reference-count update per array
    (m_ambient, m_diffuse, m_specular, m_emissive, m_shininess, kind, l_ambient, l_diffuse, l_specular,
     l_position, l_direction, cos_cutoff, exponent, attenuation, blinn, bands, threshold) = light
    for j in range(Y0, Y1):
        py = np.int64(j) * 256 + 128
        for i in range(X0, X1):
            q = j * width + i
            t = ft[q]
            if t < 0:
                out[3 * q], out[3 * q + 1], out[3 * q + 2] = background[0], background[1], background[2]
                continue
            s = source[t]
            if const[s]:
                out[3 * q], out[3 * q + 1], out[3 * q + 2] = colour8[s, 0], colour8[s, 1], colour8[s, 2]
                continue
            px = np.int64(i) * 256 + 128
            b0, b1, b2 = _pixel_bary(S, rs[t], t, px, py)
            l0, l1, l2 = _lambda(b0, b1, b2, inv_w[t, 0], inv_w[t, 1], inv_w[t, 2], perspective)
            if not lit:
                a = colour_at
                for c in range(3):
                    out[3 * q + c] = to_u8(l0 * attrs[t, 0, a + c] + l1 * attrs[t, 1, a + c] + l2 * attrs[t, 2, a + c])
                continue
            a, e = eye_at, normal_at
            ex, ey, ez = _interp3(attrs, t, a, l0, l1, l2)
            x, y, zn = _interp3(attrs, t, e, l0, l1, l2)
            n = np.sqrt(x * x + y * y + zn * zn)  # split_renormalise: a vanished normal faces the eye
            if not n > 0.0:
                x, y, zn = -ex, -ey, -ez
                n = np.sqrt(x * x + y * y + zn * zn)
                if not n > 0.0:
                    x, y, zn, n = 0.0, 0.0, 1.0, 1.0
            c0, c1, c2 = light_point(ex, ey, ez, x / n, y / n, zn / n, material[s], m_ambient, m_diffuse,
                                     m_specular, m_emissive, m_shininess, kind, l_ambient, l_diffuse, l_specular,
                                     l_position, l_direction, cos_cutoff, exponent, attenuation, blinn, bands,
                                     threshold)
            out[3 * q], out[3 * q + 1], out[3 * q + 2] = to_u8(c0), to_u8(c1), to_u8(c2)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _shade_rows(S, rs, X0, X1, Y0, Y1, width, ft, inv_w, attrs, perspective, source, const, colour8,
                material, background, colour_at, eye_at, normal_at, lit, light, power_n, sun, bi, bf, b8, out,
                vid):
    """:func:`_shade_tile` for Phong shading (``lit``), one row at a time in
    passes over the row's lit pixels: a scalar pass writes
    the background and constant colours and lists the other pixels (``bi``
    (4, W) int64 scratch: pixel, column, triangle, material), a pass
    interpolates the eye position and normal and renormalises the normal
    (independent from pixel to pixel, so the divisions and square roots of
    consecutive pixels overlap; the rare vanished normal takes a branch to
    its fallback, the eye direction, else +z), then the
    lighting: ``sun_lighting``'s passes when ``power_n`` >= 0 (one distant
    light, see ``one_sun``; ``sun`` its parameters; with ``unit``: the
    normal is not normalised again, the view vector takes one reciprocal), else
    ``light_point`` per pixel.  The normal is normalised by one reciprocal
    and three products (split_renormalise divides three times), so the
    normal and view vector may differ from the unfused chain's in the last
    bit: the divisions and square roots saved were 8% of the icosphere's
    Phong frame (39.8 -> 36.8 ms, one thread), the bytes on the benchmark
    sphere are the same.  With one material (a mesh's) ``sun_lighting`` hoists its terms out of
    its last pass, which LLVM then vectorises, and no per-pixel material index is listed: the
    icosphere's Phong kernel 30.1 -> 27.0 ms on one thread, the same bytes (Numba's cache of this
    module is keyed on this file's text only: a change to the inlined ``sun_lighting`` needs
    a change here, or a cleared cache, to take effect); the bytes are converted in a pass of their
    own (vectorised) before they are scattered into the image (25.9 -> 24.9 ms).  ``bf`` (13, W) float64
    and ``b8`` (3, W) uint8 scratch.  ``vid`` not empty: an
    indexed batch (``inv_w`` the (V, 4) window coordinates, ``attrs`` (V, 1,
    K): :func:`_draw_tile`)."""
    indexed = vid.shape[0] > 0
    (m_ambient, m_diffuse, m_specular, m_emissive, m_shininess, kind, l_ambient, l_diffuse, l_specular,
     l_position, l_direction, cos_cutoff, exponent, attenuation, blinn, bands, threshold) = light
    pq, pi, pt = bi[0], bi[1], bi[2]
    for j in range(Y0, Y1):
        py = np.int64(j) * 256 + 128
        n = 0
        for i in range(X0, X1):
            q = j * width + i
            t = ft[q]
            if t < 0:
                out[3 * q], out[3 * q + 1], out[3 * q + 2] = background[0], background[1], background[2]
                continue
            s = source[t]
            if const[s]:
                out[3 * q], out[3 * q + 1], out[3 * q + 2] = colour8[s, 0], colour8[s, 1], colour8[s, 2]
                continue
            pq[n], pi[n], pt[n] = q, i, t
            n += 1
        if n == 0:
            continue
        a, e = eye_at, normal_at
        fex, fey, fez, fnx, fny, fnz = bf[0], bf[1], bf[2], bf[3], bf[4], bf[5]
        for p in range(n):  # interpolation and split_renormalise
            t = pt[p]
            px = pi[p] * 256 + 128
            b0, b1, b2 = _pixel_bary(S, rs[t], t, px, py)
            R0, R1, R2, _z0, _z1, _z2, W0, W1, W2, A0, A1, A2 = _corners(indexed, vid, t)
            l0, l1, l2 = _lambda(b0, b1, b2, inv_w[R0, W0], inv_w[R1, W1], inv_w[R2, W2], perspective)
            ex, ey, ez = _interp3_at(attrs, R0, R1, R2, A0, A1, A2, a, l0, l1, l2)
            x, y, zn = _interp3_at(attrs, R0, R1, R2, A0, A1, A2, e, l0, l1, l2)
            nrm = np.sqrt(x * x + y * y + zn * zn)
            if not nrm > 0.0:  # a vanished normal faces the eye, else +z (rare: a branch)
                x, y, zn = -ex, -ey, -ez
                nrm = np.sqrt(x * x + y * y + zn * zn)
                if not nrm > 0.0:
                    x, y, zn, nrm = 0.0, 0.0, 1.0, 1.0
            fex[p], fey[p], fez[p] = ex, ey, ez
            inv = 1.0 / nrm
            fnx[p], fny[p], fnz[p] = x * inv, y * inv, zn * inv
        if power_n < 0:  # any other lighting: light_point per pixel
            for p in range(n):
                q = pq[p]
                c0, c1, c2 = light_point(fex[p], fey[p], fez[p], fnx[p], fny[p], fnz[p], material[source[pt[p]]],
                                         m_ambient, m_diffuse, m_specular, m_emissive, m_shininess, kind,
                                         l_ambient, l_diffuse, l_specular, l_position, l_direction, cos_cutoff,
                                         exponent, attenuation, blinn, bands, threshold)
                out[3 * q], out[3 * q + 1], out[3 * q + 2] = to_u8(c0), to_u8(c1), to_u8(c2)
            continue
        pm = bi[3]
        if m_ambient.shape[0] != 1:  # (one material: sun_lighting reads no index)
            for p in range(n):
                pm[p] = material[source[pt[p]]]
        c = bf[10:13]
        sun_lighting(fex, fey, fez, fnx, fny, fnz, pm, n, m_ambient, m_diffuse, m_specular, m_emissive, power_n, sun,
                     bf[6:10], c, True)
        for p in range(n):  # the conversion in a pass of its own (vectorised), then the scatter
            b8[0, p], b8[1, p], b8[2, p] = to_u8(c[0, p]), to_u8(c[1, p]), to_u8(c[2, p])
        for p in range(n):
            q = pq[p]
            out[3 * q], out[3 * q + 1], out[3 * q + 2] = b8[0, p], b8[1, p], b8[2, p]


@numba.njit(cache=True, nogil=True, parallel=True)
def _resolve_shade_tiles(S, box, z, start, items, ntx, nty, sx, sy, workers, code, clear, vtri, vz,
                         rs, inv_w, attrs, perspective, source, const, colour8, material, background,
                         colour_at, eye_at, normal_at, lit, immediate, light, power_n, sun, image, vid):
    """:func:`_resolve_tiles` (no stored barycentrics) writing the 8-bit
    image too.  Interpolated colours (``lit`` False) are written as each
    fragment is stored (the triangle's data is at hand; for a culled convex
    object each pixel is written once); lit fragments (Phong) are shaded
    per tile by :func:`_shade_tile` right after it is drawn, while its
    visibility is in cache (deferred shading: one lighting computation per
    pixel, whatever the overdraw).  ``vid`` not empty: an indexed batch
    (``z``, ``inv_w`` and ``attrs`` per vertex, see :func:`_draw_tile`),
    drawn immediate or lit (:func:`_shade_rows`), never by :func:`_shade_tile`."""
    height, width = vtri.shape
    ft, fz = vtri.reshape(height * width), vz.reshape(vz.size)  # (vz empty: no depths stored)
    out = image.reshape(height * width * 3)
    fb = np.empty(0)
    ntiles = ntx * nty
    nxt = np.zeros(1, np.int64)  # the next tile to draw: each thread takes one when it is free
    for _worker in prange(max(1, min(workers, ntiles))):
        tile = fetch_add(nxt, 1)
        while tile < ntiles:
            ty, tx = tile // ntx, tile % ntx
            X0, Y0 = tx << sx, ty << sy
            X1, Y1 = min(X0 + (1 << sx), width), min(Y0 + (1 << sy), height)
            _draw_tile(S, box, z, items, start[tile], start[tile + 1], X0, X1, Y0, Y1, width, code, clear,
                       ft, fb, fz, False, immediate, inv_w, attrs, perspective, source, const, colour8,
                       background, colour_at, out, vid)
            if immediate:  # colours were written as the fragments were stored
                pass
            elif not lit:  # interpolated colours: per pixel (passes measured no faster)
                _shade_tile(S, rs, X0, X1, Y0, Y1, width, ft, inv_w, attrs, perspective, source, const, colour8,
                            material, background, colour_at, eye_at, normal_at, lit, light, out)
            else:
                bi = np.empty((4, X1 - X0), np.int64)  # one row's scratch (_shade_rows)
                bf = np.empty((13, X1 - X0))
                b8 = np.empty((3, X1 - X0), np.uint8)
                _shade_rows(S, rs, X0, X1, Y0, Y1, width, ft, inv_w, attrs, perspective, source, const,
                            colour8, material, background, colour_at, eye_at, normal_at, lit, light, power_n, sun,
                            bi, bf, b8, out, vid)
            tile = fetch_add(nxt, 1)


def setup(tris: WindowTriangles, scissor: Scissor, pool=None):
    """Snapped vertices (M, 6) and clipped centre boxes (M, 4), stored as
    int32 (|snapped| < 2**30; half the memory traffic of int64), computed
    and used in int64.  ``pool``: a ``BufferPool`` to take them from."""
    xy = np.ascontiguousarray(tris.xy, dtype=np.float64)
    if pool is None:
        S, box = np.empty((tris.n, 6), np.int32), np.empty((tris.n, 4), np.int32)
    else:
        S, box = pool.empty("S", (tris.n, 6), np.int32), pool.empty("box", (tris.n, 4), np.int32)
    _setup(xy, scissor.x0, scissor.y0, scissor.x1, scissor.y1, S, box)
    return S, box


class Numba:
    """``raster/edge_function@numba``: whole-batch kernels on every Numba thread."""

    #: resolve_image reads an indexed batch (``vertex_ids`` into per-vertex arrays) at its vertices.
    indexed_batches = True

    def __init__(self, shift_x: int | None = None, shift_y: int = BAND_SHIFT, store_b: bool = False):
        # tiles of 2**shift_x x 2**shift_y pixels; shift_x None: full-width bands.  store_b False:
        # the resolve writes only triangle ids and depths, and the Visibility computes the
        # barycentrics (bit-identically) where they are needed.
        self.shift_x, self.shift_y, self.store_b = shift_x, shift_y, store_b
        from workbench.render3d.buffers import BufferPool

        self._pool = BufferPool()  # frame-sized buffers reused between calls (never while referenced)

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

    def _binned(self, tris: WindowTriangles, scissor: Scissor, width: int, height: int, S=None, box=None):
        if S is None:
            S, box = setup(tris, scissor, self._pool)
        sx, sy = self.shift_x, self.shift_y
        if sx is None:
            sx = max(5, (width - 1).bit_length())
        ntx, nty = -(-width >> sx), -(-height >> sy)
        nthreads = numba.get_num_threads()
        from workbench.render3d._kernels import PARALLEL_MIN, threads_for

        # one chunk on one thread: no parallel region whose second thread the OS may be slow to run
        with threads_for(tris.n):  # batches under PARALLEL_MIN binned by one thread, in one chunk
            start, items = _bin(box, ntx, nty, sx, sy, nthreads if tris.n >= PARALLEL_MIN else 1)
        return S, box, start, items, ntx, nty, sx, sy, nthreads

    def resolve(self, tris: WindowTriangles, scissor: Scissor, width: int, height: int,
                depth) -> Visibility:
        S, box, start, items, ntx, nty, sx, sy, nthreads = self._binned(tris, scissor, width, height)
        z = np.ascontiguousarray(tris.z, dtype=np.float64)
        code = -1 if depth is None else depth.code
        clear = 1.0 if depth is None else depth_clear_value(code)
        vtri = self._pool.empty("tri", (height, width), np.int64)
        fb = np.empty(height * width * 3 if self.store_b else 0)
        vz = self._pool.empty("z", (height, width))
        # tiles handed out one at a time (fetch_add): a thread the host slows takes fewer
        _resolve_tiles(S, box, z, start, items, ntx, nty, sx, sy, numba.get_num_threads(),
                       code, clear, vtri, fb, vz, self.store_b)
        if self.store_b:
            return Visibility(vtri, fb.reshape(height, width, 3), vz)
        return Visibility(vtri, None, vz, tris)

    def resolve_image(self, tris: WindowTriangles, scissor: Scissor, width: int, height: int, depth,
                      image: np.ndarray, *, background, source_const, source_colour8, source_material,
                      perspective: bool = True, colour_at: int = -1, eye_at: int = -1, normal_at: int = -1,
                      lighting: tuple | None = None, setup: tuple | None = None) -> Visibility:
        """:meth:`resolve` fused with the frame buffer's write (an optional
        fast path the renderer calls when its chain is this variant, a Numba
        interpolation and a Numba lighting; Angel & Shreiner 6.11 with
        deferred shading per tile): each tile is drawn, then every pixel of
        it gets its 8-bit colour in ``image`` (uint8 (H, W, 3)) while the
        tile's visibility is in cache.

        Per pixel showing triangle t of source s = ``tris.source[t]``: the
        constant ``source_colour8[s]`` where ``source_const[s]``; else the
        attributes at ``colour_at`` (3 colour channels) interpolated
        (``lighting`` None), or the eye position at ``eye_at`` and normal at
        ``normal_at`` interpolated, the normal renormalised and lit with
        material ``source_material[s]`` (``lighting``: the shade variant's
        ``lighting_arrays``); interpolation perspective-correct or affine
        (``perspective``).  ``background`` (3,) uint8 elsewhere.  ``setup``:
        (S, box, rs) already computed for ``tris`` and ``scissor`` exactly as
        :func:`setup` and :func:`_inverse_areas` compute them (the renderer
        computes them while it writes the batch), else None (rs None alone:
        computed here when needed).  An indexed batch (``tris.vertex_ids``
        (M, 3) int32, ``tris.vertex_window`` (V, 4) window x, y, z, 1/w and
        ``tris.vertex_attrs`` (V, K), as the renderer's
        ``workbench.render3d.pipeline.IndexedWindowTriangles`` holds them)
        drawn with interpolated colours or lit (Phong) is read at its
        vertices (no gathered (M, 3) arrays); otherwise its gathered arrays
        are used.
        Returns the
        :class:`Visibility` :meth:`resolve` returns (barycentrics not stored;
        without a depth test the raw depths not stored either, but computed,
        the same bits, when ``Visibility.z`` is first read); the image has
        the bytes of the unfused chain.  Degenerate input: an
        empty batch gives the background."""
        S, box, rs = (None, None, None) if setup is None else setup
        S, box, start, items, ntx, nty, sx, sy, nthreads = self._binned(tris, scissor, width, height, S, box)
        code = -1 if depth is None else depth.code
        clear = 1.0 if depth is None else depth_clear_value(code)
        vtri = self._pool.empty("tri", (height, width), np.int64)
        # without a depth test the raw depths are left to Visibility.z (computed if ever read):
        # 8 MB less to clear and a store less per fragment
        vz = self._pool.empty("z", (height, width)) if depth is not None else np.empty((0, 0))
        lit = lighting is not None
        immediate = not lit and (depth is None or tris.n > IMMEDIATE_MIN)
        vid = getattr(tris, "vertex_ids", None)
        if vid is not None and (immediate or lit):  # read at the vertices: z and 1/w from the window coordinates
            win = np.ascontiguousarray(tris.vertex_window, dtype=np.float64)
            va = np.ascontiguousarray(tris.vertex_attrs, dtype=np.float64)
            z = inv_w = win
            attrs = va.reshape(va.shape[0], 1, va.shape[1])
            vid = np.ascontiguousarray(vid, dtype=np.int32)
        else:
            z = np.ascontiguousarray(tris.z, dtype=np.float64)
            inv_w = np.ascontiguousarray(tris.inv_w, dtype=np.float64)
            attrs = np.ascontiguousarray(tris.attrs, dtype=np.float64)
            vid = np.empty((0, 3), np.int32)
        if rs is None:
            rs = self._pool.empty("rs", tris.n)
            if not immediate:  # (the immediate draw computes 1 / |2A| itself)
                _inverse_areas(S, rs)
        if not lit:  # the kernel's argument types stay fixed: a dummy lighting tuple
            from workbench.stages.shade import Lights, Materials
            from workbench_plugins.shade._lighting_numba import lighting_arrays

            lighting = lighting_arrays(Materials.single(), Lights.from_list([]), "phong")
        # tiles handed out one at a time (fetch_add): a thread the host slows takes fewer
        _resolve_shade_tiles(S, box, z, start, items, ntx, nty, sx, sy, numba.get_num_threads(), code, clear,
                             vtri, vz,
                             rs, inv_w, attrs, bool(perspective),
                             np.ascontiguousarray(tris.source, dtype=np.int64),
                             np.ascontiguousarray(source_const, dtype=np.bool_),
                             np.ascontiguousarray(source_colour8, dtype=np.uint8).reshape(-1, 3),
                             np.ascontiguousarray(source_material, dtype=np.int64),
                             np.ascontiguousarray(background, dtype=np.uint8), int(colour_at), int(eye_at),
                             int(normal_at), lit, immediate, lighting, *one_sun(lighting), image, vid)
        return Visibility(vtri, None, vz if depth is not None else None, tris)
