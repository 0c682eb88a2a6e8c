"""The DDA line, Numba backend (Angel & Shreiner 6.8), float64 and float32.

Same algorithm, parameters (:func:`workbench_plugins.line.dda.dda_parameters`)
and rounding (``floor(y + 0.5)`` after repeated ``y += m``) as the
reference; the kernel is compiled separately for float64 and float32 from
the dtype of the slope array, so the arithmetic is the reference's, bit for
bit (no fastmath, no reassociation).

* ``rasterize``: counts ``fragment_counts()``, prefix sum, fill kernel.
* ``draw``: the same loop writing colours directly into the frame buffer,
  pixels outside it skipped.  DDA cannot jump ahead without redoing the
  accumulation, so draw costs O(A + 1) per segment even when most of it is
  outside; it therefore refuses batches over the fragment budget, as the
  core's rasterize-then-scatter fallback does.

Degenerate input: zero-length segments draw one pixel; empty batches do nothing.
References: Angel & Shreiner 6.8.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.line import Fragments, Segments, check_fragment_budget

from ._common import empty_fragments, framebuffer_views, offsets
from .dda import dda_parameters


@numba.njit(cache=True, nogil=True)
def _fill(x_major, big_a, major0, s_major, minor0, slope, half, offs, prim, out_i, out_j):
    for k in range(big_a.shape[0]):
        p = offs[k]
        y = minor0[k]
        m = slope[k]
        x = major0[k]
        s = s_major[k]
        xm = x_major[k]
        for _ in range(big_a[k] + 1):
            minor = np.int64(np.floor(y + half))
            prim[p] = k
            if xm:
                out_i[p] = x
                out_j[p] = minor
            else:
                out_i[p] = minor
                out_j[p] = x
            p += 1
            y = y + m
            x += s


@numba.njit(cache=True, nogil=True)
def _draw(x_major, big_a, major0, s_major, minor0, slope, half, flat, h, w, nc, cols):
    for k in range(big_a.shape[0]):
        y = minor0[k]
        m = slope[k]
        x = major0[k]
        s = s_major[k]
        xm = x_major[k]
        for _ in range(big_a[k] + 1):
            minor = np.int64(np.floor(y + half))
            if xm:
                i = x
                j = minor
            else:
                i = minor
                j = x
            if 0 <= i < w and 0 <= j < h:
                idx = (j * w + i) * nc
                for c in range(nc):
                    flat[idx + c] = cols[k, c]
            y = y + m
            x += s


class Numba:
    """Textbook DDA in float64, compiled with Numba."""

    dtype = np.float64

    def rasterize(self, segments: Segments) -> Fragments:
        """Fragments of every segment (count, prefix sum, fill)."""
        if segments.n == 0:
            return empty_fragments()
        params = dda_parameters(segments, self.dtype)
        offs, total = offsets(segments.fragment_counts())
        prim = np.empty(total, dtype=np.int64)
        out_i = np.empty(total, dtype=np.int64)
        out_j = np.empty(total, dtype=np.int64)
        _fill(*params, self.dtype(0.5), offs, prim, out_i, out_j)
        return Fragments(prim, out_i, out_j)

    def draw(self, segments: Segments, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """Write ``colours[k]`` on segment k's pixels inside the buffer, later segments winning."""
        if segments.n == 0:
            return
        check_fragment_budget(segments)
        params = dda_parameters(segments, self.dtype)
        fb3, cols, writeback = framebuffer_views(framebuffer, colours)
        h, w, nc = fb3.shape
        _draw(*params, self.dtype(0.5), fb3.reshape(-1), h, w, nc, cols)
        writeback()


class Float32Numba(Numba):
    """The same DDA accumulating in float32, compiled with Numba."""

    dtype = np.float32
