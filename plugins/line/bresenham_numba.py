"""Bresenham's line algorithm, Numba backend (Angel & Shreiner 6.9).

The same integer decision-variable algorithm and tie rule as
:mod:`workbench_plugins.line.bresenham` (ties go to the smaller minor
coordinate, so the pixel set is reversal symmetric), compiled with Numba;
its fragments are bit-identical to the reference's.

* ``rasterize``: two passes over the batch inside compiled kernels: the
  counts are ``Segments.fragment_counts()`` (max(|di|, |dj|) + 1), their
  prefix sum gives each segment's offset, and the fill kernel writes
  prim / i / j in place.
* ``draw``: writes colours straight into the frame buffer, no fragment
  arrays.  The major-axis range of each segment is first clipped to the
  buffer and the decision variable is started in closed form at the first
  visible step, k = ceil((2 B t - A - thr) / 2A), D = 2 B (t + 1) - (2 k + 1) A,
  so a segment costs O(pixels inside the buffer's major extent), however
  long it is.  The inner loop walks a flat index into the C-contiguous
  (H, W, C) buffer: + stride_major per step, + stride_minor per minor step
  (x-major: strides C and W*C; y-major: W*C and C), three channels written
  directly (branch-free minor step when the segment's minor extent is
  inside).  Pixels whose minor coordinate is outside are skipped.

Degenerate input: zero-length segments draw one pixel; empty batches do
nothing.  Complexity: O(total fragments) for rasterize, O(visible extent)
for draw; single-threaded.

References: J. E. Bresenham, IBM Systems Journal 4(1), 1965.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.line import Fragments, Segments

from ._common import empty_fragments, framebuffer_views, offsets


@numba.njit(cache=True, nogil=True)
def _fill(i0, j0, i1, j1, offs, prim, out_i, out_j):
    for k in range(i0.shape[0]):
        p = offs[k]
        di = i1[k] - i0[k]
        dj = j1[k] - j0[k]
        si = 1 if di >= 0 else -1
        sj = 1 if dj >= 0 else -1
        a = abs(di)
        b = abs(dj)
        i = i0[k]
        j = j0[k]
        if a >= b:
            thr = 0 if sj > 0 else -1
            d = 2 * b - a
            for _ in range(a + 1):
                prim[p] = k
                out_i[p] = i
                out_j[p] = j
                p += 1
                if d > thr:
                    j += sj
                    d -= 2 * a
                d += 2 * b
                i += si
        else:
            thr = 0 if si > 0 else -1
            d = 2 * a - b
            for _ in range(b + 1):
                prim[p] = k
                out_i[p] = i
                out_j[p] = j
                p += 1
                if d > thr:
                    i += si
                    d -= 2 * b
                d += 2 * a
                j += sj


@numba.njit(cache=True, nogil=True, inline="always")
def _run(flat, cols, k, nc, major0, minor0, s_major, s_minor, big_a, small_b,
         size_major, size_minor, stride_major, stride_minor):
    """One segment in major/minor terms, clipped to the buffer's major extent."""
    thr = 0 if s_minor > 0 else -1
    if s_major > 0:
        t_lo = max(0, -major0)
        t_hi = min(big_a, size_major - 1 - major0)
    else:
        t_lo = max(0, major0 - (size_major - 1))
        t_hi = min(big_a, major0)
    if t_lo > t_hi:
        return
    kk = 0
    if t_lo > 0:
        num = 2 * small_b * t_lo - big_a - thr
        kk = -((-num) // (2 * big_a))       # ceil(num / 2A)
        if kk < 0:
            kk = 0
    d = 2 * small_b * (t_lo + 1) - (2 * kk + 1) * big_a
    minor = minor0 + s_minor * kk
    major = major0 + s_major * t_lo
    idx = major * stride_major + minor * stride_minor
    step_major = s_major * stride_major
    step_minor = s_minor * stride_minor
    two_a = 2 * big_a
    two_b = 2 * small_b
    if nc == 3:
        c0 = cols[k, 0]
        c1 = cols[k, 1]
        c2 = cols[k, 2]
        if 0 <= minor0 < size_minor and 0 <= minor0 + s_minor * small_b < size_minor:
            # the whole minor extent is inside: no per-pixel test, and the
            # minor step is taken branch-free (the decision is data dependent)
            for _ in range(t_hi - t_lo + 1):
                flat[idx] = c0
                flat[idx + 1] = c1
                flat[idx + 2] = c2
                step = np.int64(d > thr)
                idx += step_major + step * step_minor
                d += two_b - step * two_a
            return
        for _ in range(t_hi - t_lo + 1):
            if 0 <= minor < size_minor:
                flat[idx] = c0
                flat[idx + 1] = c1
                flat[idx + 2] = c2
            if d > thr:
                idx += step_minor
                minor += s_minor
                d -= two_a
            d += two_b
            idx += step_major
        return
    for _ in range(t_hi - t_lo + 1):
        if 0 <= minor < size_minor:
            for c in range(nc):
                flat[idx + c] = cols[k, c]
        if d > thr:
            idx += step_minor
            minor += s_minor
            d -= two_a
        d += two_b
        idx += step_major


@numba.njit(cache=True, nogil=True)
def _draw(i0, j0, i1, j1, flat, h, w, nc, cols):
    for k in range(i0.shape[0]):
        di = i1[k] - i0[k]
        dj = j1[k] - j0[k]
        si = 1 if di >= 0 else -1
        sj = 1 if dj >= 0 else -1
        a = abs(di)
        b = abs(dj)
        if a >= b:
            _run(flat, cols, k, nc, i0[k], j0[k], si, sj, a, b, w, h, nc, w * nc)
        else:
            _run(flat, cols, k, nc, j0[k], i0[k], sj, si, b, a, h, w, w * nc, nc)


class Numba:
    """Bresenham's algorithm compiled with Numba (rasterize and a direct draw)."""

    def rasterize(self, segments: Segments) -> Fragments:
        """Fragments of every segment (count, prefix sum, fill)."""
        if segments.n == 0:
            return empty_fragments()
        offs, total = offsets(segments.fragment_counts())
        prim = np.empty(total, dtype=np.int64)
        out_i = np.empty(total, dtype=np.int64)
        out_j = np.empty(total, dtype=np.int64)
        _fill(segments.i0, segments.j0, segments.i1, segments.j1, offs, prim, out_i, out_j)
        return Fragments(prim, out_i, out_j)

    def draw(self, segments: Segments, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """Write ``colours[k]`` on segment k's pixels inside the buffer, later segments winning."""
        if segments.n == 0:
            return
        fb3, cols, writeback = framebuffer_views(framebuffer, colours)
        h, w, nc = fb3.shape
        _draw(segments.i0, segments.j0, segments.i1, segments.j1, fb3.reshape(-1), h, w, nc, cols)
        writeback()
