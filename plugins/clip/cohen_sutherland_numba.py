"""Cohen-Sutherland outcode line clipping, Numba backend (Angel & Shreiner 6.4).

Computes exactly what :mod:`workbench_plugins.clip.cohen_sutherland`
computes: its per-segment functions (outcodes, trivial accept / reject,
bounded subdivision from the original parameterisation) are compiled here
unchanged with ``numba.njit`` (no fastmath), and the endpoints are finished
by the same compiled ``clipped_point_2d`` / ``clipped_point_4d`` as
Liang-Barsky's, so this backend equals the reference bit for bit.

The batch loop runs inside one compiled, single-threaded kernel (the
homogeneous kernel text of :mod:`workbench_plugins.clip.liang_barsky_numba`
around this module's per-segment functions, repeated on purpose: a kernel
that takes the per-segment function as an argument is never loaded from
Numba's on-disk cache (measured: a cache miss in every process); ``prange`` was measured slower
on one thread, and the benchmarks compare on one thread).  The outcode
subdivision is inherently branchy, so on random segments it runs at about
the speed of the plain compiled Liang-Barsky, not of its branch-free 2D kernel.

Degenerate input: empty batches give empty results; zero-length segments
are accepted iff inside.  Complexity: O(N), at most 8 (4D: 12)
subdivisions per segment.

References: Cohen and Sutherland (1967) in Newman and Sproull, Principles
of Interactive Computer Graphics, 1973; J. F. Blinn and M. E. Newell,
SIGGRAPH 1978; Angel & Shreiner 6.4.
"""

from __future__ import annotations

import numba
import numpy as np

from . import cohen_sutherland as _cs
from .liang_barsky_numba import BatchClipper, apex_only, point_2d, point_4d

_jit = numba.njit(cache=True, nogil=True)

segment_2d = _jit(_cs.cohen_sutherland_2d)
segment_4d = _jit(_cs.cohen_sutherland_4d)


@numba.njit(cache=True, nogil=True)
def _window_kernel(p0, p1, xmin, ymin, xmax, ymax, accepted, q0, q1, t0s, t1s):
    nan = np.nan
    for i in range(p0.shape[0]):
        x0 = p0[i, 0]
        y0 = p0[i, 1]
        x1 = p1[i, 0]
        y1 = p1[i, 1]
        ok, t0, t1, k0, k1 = segment_2d(x0, y0, x1, y1, xmin, ymin, xmax, ymax)
        if ok:
            ax, ay = point_2d(x0, y0, x1, y1, t0, k0, 0, xmin, ymin, xmax, ymax)
            bx, by = point_2d(x0, y0, x1, y1, t1, k1, 1, xmin, ymin, xmax, ymax)
            accepted[i] = True
            q0[i, 0] = ax
            q0[i, 1] = ay
            q1[i, 0] = bx
            q1[i, 1] = by
            t0s[i] = t0
            t1s[i] = t1
        else:
            accepted[i] = False
            q0[i, 0] = nan
            q0[i, 1] = nan
            q1[i, 0] = nan
            q1[i, 1] = nan
            t0s[i] = nan
            t1s[i] = nan

@numba.njit(cache=True, nogil=True)
def _homogeneous_kernel(p0, p1, accepted, q0, q1, t0s, t1s):
    nan = np.nan
    for i in range(p0.shape[0]):
        x0 = p0[i, 0]
        y0 = p0[i, 1]
        z0 = p0[i, 2]
        w0 = p0[i, 3]
        x1 = p1[i, 0]
        y1 = p1[i, 1]
        z1 = p1[i, 2]
        w1 = p1[i, 3]
        ok, t0, t1, k0, k1 = segment_4d(x0, y0, z0, w0, x1, y1, z1, w1)
        if ok:
            ax, ay, az, aw = point_4d(x0, y0, z0, w0, x1, y1, z1, w1, t0, k0, 0)
            bx, by, bz, bw = point_4d(x0, y0, z0, w0, x1, y1, z1, w1, t1, k1, 1)
            ok = not apex_only(ax, ay, az, aw, bx, by, bz, bw)
        if ok:
            accepted[i] = True
            q0[i, 0] = ax
            q0[i, 1] = ay
            q0[i, 2] = az
            q0[i, 3] = aw
            q1[i, 0] = bx
            q1[i, 1] = by
            q1[i, 2] = bz
            q1[i, 3] = bw
            t0s[i] = t0
            t1s[i] = t1
        else:
            accepted[i] = False
            for c in range(4):
                q0[i, c] = nan
                q1[i, c] = nan
            t0s[i] = nan
            t1s[i] = nan


class Numba(BatchClipper):
    """Cohen-Sutherland compiled with Numba, bit-identical to the reference."""

    def __init__(self):
        super().__init__(_window_kernel, _homogeneous_kernel)
