"""Liang-Barsky parametric line clipping, OpenCL backend (Angel & Shreiner 6.4).

Computes exactly what :mod:`workbench_plugins.clip.liang_barsky` computes,
bit for bit (t0, t1 and the clipped endpoints), with one OpenCL work item
per segment (``liang_barsky.cl``, after the shared ``clip_common.cl``):

* 2D: the branch-free restatement of the Numba kernel (entering and leaving
  crossing per axis picked by the sign of p, running strict max / min in
  the edge order left, right, bottom, top, rejection by t0 > t1 or by a
  parallel edge outside) and the snap-and-clamp endpoint finishing.
* 4D: ``liang_barsky_4d`` on the Blinn-Newell boundary coordinates
  w +- x, w +- y, w +- z (scaled by 1/4 above 2**1021), then the apex rule.

Floating point: IEEE float64 with ``FP_CONTRACT OFF`` (no fused
multiply-add) and no fast-math options; OpenCL's double division is
correctly rounded, so every operation rounds as in NumPy.  Stated
tolerance against the reference: 0 (bit-identical; tested), rejected rows
included: they hold NumPy's NaN bits (0x7ff8000000000000), not OpenCL's
``NAN`` macro (the float NaN widened, another payload).

Buffers wrap the NumPy arrays (``USE_HOST_PTR``), so on PoCL's CPU device
the kernel reads the inputs and writes the outputs in place, no copies.
The program is built (or loaded from the binary cache) on the first call.

Degenerate input: an empty batch returns an empty result without touching
OpenCL; zero-length segments are accepted iff inside; a zero-width window
is valid.  Complexity: O(N) work, O(1) per work item.

References: Y.-D. Liang and B. A. Barsky, ACM TOG 3(1), 1984; J. F. Blinn
and M. E. Newell, SIGGRAPH 1978; Angel & Shreiner 6.3-6.4.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from workbench import opencl as ocl
from workbench.stages.clip import ClipResult, Window

_HERE = Path(__file__).resolve().parent


class OpenCLClipper:
    """The clip protocol over one ``.cl`` file's ``clip_window`` / ``clip_homogeneous`` kernels."""

    cl_file = "liang_barsky.cl"
    name = "clip/liang_barsky@opencl"
    #: Largest difference from the reference, in ulp, on every output (bit-identical).
    tolerance_ulp = 0

    def __init__(self):
        self.kernels = ocl.Kernels(_HERE / self.cl_file, includes=(_HERE / "clip_common.cl",))
        self._first = True

    def _run(self, kernel_name, p0, p1, dim, scalars):
        n = p0.shape[0]
        out = (np.empty(n, dtype=np.bool_), np.empty((n, dim)), np.empty((n, dim)),
               np.empty(n), np.empty(n))
        if n == 0:
            return ClipResult(*out)
        t = time.perf_counter()
        k = self.kernels
        kernel = getattr(k, kernel_name)
        ctx, queue = k.context, k.queue
        ins = [ocl.wrap_host(ctx, a, writable=False) for a in (p0, p1)]
        outs = [ocl.wrap_host(ctx, a) for a in out]
        ocl.run(kernel, queue, n, *ins, *scalars, *outs)
        for b, a in zip(outs, out):
            ocl.sync_host(queue, b, a)
        if self._first:
            ocl.COUNTERS.first_calls[self.name] = time.perf_counter() - t
            self._first = False
        return ClipResult(*out)

    def clip_window(self, p0: np.ndarray, p1: np.ndarray, window: Window) -> ClipResult:
        """Clip validated (N, 2) segments against ``window``."""
        return self._run("clip_window", p0, p1, 2, [np.float64(v) for v in window.as_tuple()])

    def clip_homogeneous(self, p0: np.ndarray, p1: np.ndarray) -> ClipResult:
        """Clip validated (N, 4) segments against -w <= x, y, z <= w."""
        return self._run("clip_homogeneous", p0, p1, 4, [])


class OpenCL(OpenCLClipper):
    """Liang-Barsky on OpenCL, bit-identical to the reference."""
