"""Bresenham's line algorithm, OpenCL backend (Angel & Shreiner 6.9).

The same integer decision-variable algorithm and tie rule as
:mod:`workbench_plugins.line.bresenham` (ties go to the smaller minor
coordinate, so the pixel set is reversal symmetric); its fragments and
drawn frame buffers are bit-identical to the reference's and the Numba
backend's (``bresenham.cl``, after the shared ``line_common.cl``).

* ``rasterize``: two passes, as the Numba backend: the counts are
  ``Segments.fragment_counts()``, their prefix sum (host, NumPy) gives each
  segment's offset, and one work item per segment writes prim / i / j.
* ``draw``: **bands**.  Work item b owns the rows [b R, (b + 1) R) of the
  frame buffer and loops over every segment in order, drawing only the
  part inside its band: the segment's step range is cut to the band (for
  a y-major segment exactly; for an x-major one to a superset, from
  |k(t) - B t / A| <= 1/2, with a per-pixel row test) and the decision
  variable is started in closed form at the first step,
  k = ceil((2 B t - A - thr) / 2A), D = 2 B (t + 1) - (2 k + 1) A.
  Bands are disjoint, so every pixel has one writer, which writes the
  segments in order: later segments overwrite earlier ones with plain
  stores, no atomics, the same picture as the sequential draw.  Bands:
  ``max(16, 8 x compute units)`` (at most one per row), each its own
  work-group (size 1) so they spread over the compute units.  Each band reads
  the whole segment batch (a cheap row-range rejection per segment), so
  the overhead is O(N x bands) on top of the pixels.
* ``draw_owner`` (kept for measurement, not the draw): the owner-buffer
  formulation, atomic_max of the segment index per pixel then a resolve
  pass; the same picture, 4x slower than the bands on PoCL.
* The frame buffer is handled as bytes (channels x itemsize per pixel),
  so one kernel serves every dtype; buffers wrap the NumPy memory.

Degenerate input: zero-length segments draw one pixel; an empty batch gives
empty Fragments / leaves the frame buffer untouched, without touching OpenCL.
Complexity: O(total fragments) for rasterize; O(pixels inside the buffer +
N x bands) for draw.

References: J. E. Bresenham, IBM Systems Journal 4(1), 1965.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from workbench import opencl as ocl
from workbench.stages.line import Fragments, Segments

from ._common import empty_fragments, framebuffer_views, offsets

_HERE = Path(__file__).resolve().parent


class LineKernels:
    """Shared driver of the OpenCL line variants (rasterize, draw)."""

    cl_file = "bresenham.cl"
    name = "line/bresenham@opencl"

    def __init__(self):
        self.kernels = ocl.Kernels(_HERE / self.cl_file, includes=(_HERE / "line_common.cl",))
        self._first = True

    def _timed_first(self, t0: float) -> None:
        if self._first:
            ocl.COUNTERS.first_calls[self.name] = time.perf_counter() - t0
            self._first = False

    def _segment_buffers(self, ctx, segments: Segments):
        return [ocl.wrap_host(ctx, a, writable=False)
                for a in (segments.i0, segments.j0, segments.i1, segments.j1)]

    def _extra_args(self, segments: Segments) -> list:
        return []

    def rasterize(self, segments: Segments) -> Fragments:
        """Fragments of every segment (count, prefix sum, fill), in segment order."""
        if segments.n == 0:
            return empty_fragments()
        k = self.kernels
        kernel = k.rasterize  # builds / loads the program before the timing starts
        t0 = time.perf_counter()
        offs, total = offsets(segments.fragment_counts())
        out = [np.empty(total, dtype=np.int64) for _ in range(3)]
        ctx, queue = k.context, k.queue
        bufs = [ocl.wrap_host(ctx, a) for a in out]
        ocl.run(kernel, queue, segments.n, *self._segment_buffers(ctx, segments),
                *self._extra_args(segments), ocl.wrap_host(ctx, offs, writable=False), *bufs)
        for b, a in zip(bufs, out):
            ocl.sync_host(queue, b, a)
        self._timed_first(t0)
        return Fragments(*out)

    @staticmethod
    def _byte_views(framebuffer, colours):
        fb3, cols, writeback = framebuffer_views(framebuffer, colours)
        h, w, nc = fb3.shape
        bpp = nc * fb3.dtype.itemsize
        return fb3, fb3.reshape(-1).view(np.uint8), np.ascontiguousarray(cols).reshape(-1).view(np.uint8), \
            bpp, h, w, writeback

    def draw(self, segments: Segments, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """Write ``colours[k]`` on segment k's pixels inside the buffer, later segments winning."""
        if segments.n == 0:
            return
        k = self.kernels
        kernel = k.draw_bands
        t0 = time.perf_counter()
        fb3, fb_bytes, col_bytes, bpp, h, w, writeback = self._byte_views(framebuffer, colours)
        ctx, queue = k.context, k.queue
        bands = min(h, max(16, 8 * int(k.device.max_compute_units)))
        rows = -(-h // bands)
        bands = -(-h // rows)
        fbuf = ocl.wrap_host(ctx, fb_bytes)
        ocl.run(kernel, queue, bands, *self._segment_buffers(ctx, segments), np.int64(segments.n),
                fbuf, ocl.wrap_host(ctx, col_bytes, writable=False), np.int32(bpp),
                np.int64(h), np.int64(w), np.int64(rows), local=1)
        ocl.sync_host(queue, fbuf, fb_bytes)
        writeback()
        self._timed_first(t0)

    def draw_owner(self, segments: Segments, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """The owner-buffer formulation of :meth:`draw` (atomic_max of the segment
        index per pixel, then ``resolve``): the same picture; kept for measurement."""
        if segments.n == 0:
            return
        k = self.kernels
        fb3, fb_bytes, col_bytes, bpp, h, w, writeback = self._byte_views(framebuffer, colours)
        ctx, queue = k.context, k.queue
        owner = np.full(h * w, -1, dtype=np.int32)
        obuf = ocl.wrap_host(ctx, owner)
        ocl.run(k.draw_owner, queue, segments.n, *self._segment_buffers(ctx, segments),
                *self._extra_args(segments), obuf, np.int64(h), np.int64(w))
        fbuf = ocl.wrap_host(ctx, fb_bytes)
        ocl.run(k.resolve, queue, h * w, obuf, fbuf, ocl.wrap_host(ctx, col_bytes, writable=False),
                np.int32(bpp))
        ocl.sync_host(queue, fbuf, fb_bytes)
        writeback()


class OpenCL(LineKernels):
    """Bresenham's algorithm on OpenCL (rasterize, and a banded ordered draw)."""
