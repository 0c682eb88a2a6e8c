"""The DDA line, OpenCL backend (Angel & Shreiner 6.8), float64 and float32.

Same algorithm, parameters (:func:`workbench_plugins.line.dda.dda_parameters`,
computed on the host) and rounding (``floor(y + 0.5)`` after repeated
``y += m``) as the reference; ``dda.cl`` is built twice, with
``-DREAL=double`` and ``-DREAL=float``, ``FP_CONTRACT OFF`` and no fast-math
options, so the arithmetic is the reference's, bit for bit (fragments and
frame buffers identical; tested).  The float64 program needs the device's
``cl_khr_fp64`` (PoCL's CPU device has it); without it the float64 variant
raises ``VariantUnavailableError`` on first use.  ``floor(y + 0.5)`` is
taken by truncation corrected for negative non-integers (``floor_to_long``
in ``dda.cl``), which equals ``(long)floor(v)`` exactly and avoids PoCL's
slow library ``floor`` (2.5x on the draw).

* ``rasterize``: counts, prefix sum (host), one work item per segment.
* ``draw``: bands, as :mod:`.bresenham_opencl` (each work item owns a band
  of rows and draws every segment's pixels inside it, in segment order:
  later segments win with plain stores).  The DDA cannot start at an
  arbitrary step in closed form (y is a running float sum), so a first
  kernel runs each segment's accumulation once and keeps y every
  ``CP_STEP`` = 64 steps (*checkpoints*); a band resumes at the last
  checkpoint before it (y-major: from the band's first row, exactly;
  x-major: by binary search, the rounded row being monotone in t) and stops
  once the row has passed the band.  Resuming from a stored y repeats the
  very same additions, so the pixels are bit-identical.  Cost: one
  accumulation pass (O(A) per segment, no stores) plus O(pixels + 64) per
  band a segment meets.  Like the Numba draw it refuses batches over the
  fragment budget.

Degenerate input: zero-length segments draw one pixel; empty batches do
nothing (no OpenCL call).  Complexity: O(total fragments) for rasterize.

References: Angel & Shreiner 6.8.
"""

from __future__ import annotations

import time

import numpy as np

from workbench import opencl as ocl
from workbench.errors import VariantUnavailableError
from workbench.stages.line import Segments, check_fragment_budget

from ._common import offsets
from .bresenham_opencl import _HERE, LineKernels

#: Steps between the accumulator checkpoints that bands resume from (dda.cl's CP_STEP).
CP_STEP = 64
from .dda import dda_parameters


class OpenCL(LineKernels):
    """Textbook DDA in float64 on OpenCL."""

    dtype = np.float64
    cl_file = "dda.cl"
    name = "line/dda@opencl"
    options = ("-DREAL=double", "-DUSE_FP64")

    def __init__(self):
        self.kernels = ocl.Kernels(_HERE / self.cl_file, options=self.options + (f"-DCP_STEP={CP_STEP}",),
                                   includes=(_HERE / "line_common.cl",))
        self._first = True

    def _check_device(self):
        if self.dtype == np.float64 and "cl_khr_fp64" not in self.kernels.device.extensions:
            raise VariantUnavailableError(f"{self.name}: the OpenCL device has no cl_khr_fp64")

    def _segment_buffers(self, ctx, segments: Segments):
        self._check_device()
        xm, big_a, major0, s_major, minor0, slope = dda_parameters(segments, self.dtype)
        self._keep = (xm.view(np.uint8), big_a, major0, s_major, minor0, slope)
        return [ocl.wrap_host(ctx, np.ascontiguousarray(a), writable=False) for a in self._keep]

    def draw(self, segments: Segments, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """Write ``colours[k]`` on segment k's pixels inside the buffer, later segments winning."""
        if segments.n == 0:
            return
        check_fragment_budget(segments)
        k = self.kernels
        kernel = k.draw_bands
        t0 = time.perf_counter()
        fb3, fb_bytes, col_bytes, bpp, h, w, writeback = self._byte_views(framebuffer, colours)
        ctx, queue = k.context, k.queue
        bands = min(h, max(16, 8 * int(k.device.max_compute_units)))
        rows = -(-h // bands)
        bands = -(-h // rows)
        fbuf = ocl.wrap_host(ctx, fb_bytes)
        ends = [ocl.wrap_host(ctx, a, writable=False)
                for a in (segments.i0, segments.j0, segments.i1, segments.j1)]
        params = self._segment_buffers(ctx, segments)
        big_a = self._keep[1]
        cp_offs, total = offsets(big_a // CP_STEP + 1)
        cp = ocl.empty_buffer(ctx, total * np.dtype(self.dtype).itemsize)
        offs_buf = ocl.wrap_host(ctx, cp_offs, writable=False)
        ocl.run(k.checkpoints, queue, segments.n, params[1], params[4], params[5], offs_buf, cp)
        ocl.run(kernel, queue, bands, *params, offs_buf, cp, *ends, np.int64(segments.n),
                fbuf, ocl.wrap_host(ctx, col_bytes, writable=False), np.int32(bpp),
                np.int64(h), np.int64(w), np.int64(rows), local=1)
        ocl.sync_host(queue, fbuf, fb_bytes)
        writeback()
        self._timed_first(t0)


class Float32OpenCL(OpenCL):
    """The same DDA accumulating in float32 on OpenCL."""

    dtype = np.float32
    name = "line/dda_float32@opencl"
    options = ("-DREAL=float",)
