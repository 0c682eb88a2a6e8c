"""Xiaolin Wu's antialiased line, Numba backend (Wu 1991; Angel & Shreiner 6.12).

The same integer-accumulator form of Wu's algorithm as
:mod:`workbench_plugins.line.wu` (y = f + n / A, coverages (A - n) / A and
n / A), so the fragments and coverages are bit-identical to the reference
and within half an ulp (< 1.2e-16; tolerance stated: 1e-12) of the exact
rational definition.  No ``intery += gradient`` float drift: coverage zero
is decided exactly (n == 0), so no spurious near-zero pixels appear.

* ``rasterize``: two passes: the exact count per segment,
  2A + 1 - gcd(|d_minor|, A) (1 for a zero-length segment; columns where
  A divides d_minor * t draw one pixel, the others two), prefix sum, fill.
* ``draw``: blends straight into the frame buffer, fragment by fragment in
  rasterize order, exactly as :func:`workbench.stages.line.scatter` does:
  ``c * colour + (1 - c) * dst`` in float64, rounded to nearest (ties to
  even) for integer buffers, ``!= 0`` for boolean ones; pixels outside the
  buffer are skipped.  Refuses batches over the fragment budget (as the
  core's fallback would).

Degenerate input: zero-length segments give one pixel of coverage 1; empty
batches give empty Fragments / draw nothing.  Complexity O(A + 1) per segment.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.line import Fragments, Segments, check_fragment_budget

from ._common import blend_kind, empty_fragments, framebuffer_views, offsets


@numba.njit(cache=True, nogil=True)
def _counts(i0, j0, i1, j1, out):
    for k in range(i0.shape[0]):
        a = abs(i1[k] - i0[k])
        b = abs(j1[k] - j0[k])
        big_a = max(a, b)
        x = big_a
        y = min(a, b)
        while y:                      # Euclid: g = gcd(B, A)
            x, y = y, x % y
        out[k] = 2 * big_a + 1 - x if big_a > 0 else 1


@numba.njit(cache=True, nogil=True, inline="always")
def _setup(i0, j0, i1, j1, k):
    di = i1[k] - i0[k]
    dj = j1[k] - j0[k]
    if abs(di) >= abs(dj):
        return True, abs(di), dj, (1 if di >= 0 else -1), i0[k], j0[k]
    return False, abs(dj), di, (1 if dj >= 0 else -1), j0[k], i0[k]


@numba.njit(cache=True, nogil=True)
def _fill(i0, j0, i1, j1, offs, prim, out_i, out_j, cov):
    for k in range(i0.shape[0]):
        p = offs[k]
        x_major, big_a, d_minor, s_major, major, floor_y = _setup(i0, j0, i1, j1, k)
        if big_a == 0:
            prim[p] = k
            out_i[p] = i0[k]
            out_j[p] = j0[k]
            cov[p] = 1.0
            continue
        n = 0
        for _ in range(big_a + 1):
            prim[p] = k
            cov[p] = (big_a - n) / big_a
            if x_major:
                out_i[p] = major
                out_j[p] = floor_y
            else:
                out_i[p] = floor_y
                out_j[p] = major
            p += 1
            if n:
                prim[p] = k
                cov[p] = n / big_a
                if x_major:
                    out_i[p] = major
                    out_j[p] = floor_y + 1
                else:
                    out_i[p] = floor_y + 1
                    out_j[p] = major
                p += 1
            n += d_minor
            if n >= big_a:
                n -= big_a
                floor_y += 1
            elif n < 0:
                n += big_a
                floor_y -= 1
            major += s_major


@numba.njit(cache=True, nogil=True, inline="always")
def _blend(flat, cols, k, nc, kind, h, w, i, j, c):
    if 0 <= i < w and 0 <= j < h:
        idx = (j * w + i) * nc
        for ch in range(nc):
            val = c * np.float64(cols[k, ch]) + (1.0 - c) * np.float64(flat[idx + ch])
            if kind == 1:
                flat[idx + ch] = np.rint(val)
            elif kind == 2:
                flat[idx + ch] = val != 0.0
            else:
                flat[idx + ch] = val


@numba.njit(cache=True, nogil=True)
def _draw(i0, j0, i1, j1, flat, h, w, nc, cols, kind):
    for k in range(i0.shape[0]):
        x_major, big_a, d_minor, s_major, major, floor_y = _setup(i0, j0, i1, j1, k)
        if big_a == 0:
            _blend(flat, cols, k, nc, kind, h, w, i0[k], j0[k], 1.0)
            continue
        n = 0
        for _ in range(big_a + 1):
            c0 = (big_a - n) / big_a
            c1 = n / big_a
            if x_major:
                _blend(flat, cols, k, nc, kind, h, w, major, floor_y, c0)
                if n:
                    _blend(flat, cols, k, nc, kind, h, w, major, floor_y + 1, c1)
            else:
                _blend(flat, cols, k, nc, kind, h, w, floor_y, major, c0)
                if n:
                    _blend(flat, cols, k, nc, kind, h, w, floor_y + 1, major, c1)
            n += d_minor
            if n >= big_a:
                n -= big_a
                floor_y += 1
            elif n < 0:
                n += big_a
                floor_y -= 1
            major += s_major


def wu_counts(segments: Segments) -> np.ndarray:
    """The exact number of fragments of each segment (int64, (N,))."""
    out = np.empty(segments.n, dtype=np.int64)
    _counts(segments.i0, segments.j0, segments.i1, segments.j1, out)
    return out


class Numba:
    """Wu's antialiased line compiled with Numba (rasterize and a blending draw)."""

    def rasterize(self, segments: Segments) -> Fragments:
        """Fragments with coverage (exact counts, prefix sum, fill)."""
        if segments.n == 0:
            return empty_fragments(coverage=True)
        offs, total = offsets(wu_counts(segments))
        prim = np.empty(total, dtype=np.int64)
        out_i = np.empty(total, dtype=np.int64)
        out_j = np.empty(total, dtype=np.int64)
        cov = np.empty(total, dtype=np.float64)
        _fill(segments.i0, segments.j0, segments.i1, segments.j1, offs, prim, out_i, out_j, cov)
        return Fragments(prim, out_i, out_j, cov)

    def draw(self, segments: Segments, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """Blend ``colours[k]`` over segment k's pixels by coverage, in fragment order."""
        if segments.n == 0:
            return
        check_fragment_budget(segments, per_step=2)
        fb3, cols, writeback = framebuffer_views(framebuffer, colours)
        h, w, nc = fb3.shape
        _draw(segments.i0, segments.j0, segments.i1, segments.j1, fb3.reshape(-1), h, w, nc,
              cols, blend_kind(framebuffer))
        writeback()
