"""Liang-Barsky parametric line clipping, Numba backend (Angel & Shreiner 6.4).

Computes exactly what :mod:`workbench_plugins.clip.liang_barsky` computes
(same conventions: closed window / homogeneous volume, direction kept,
touching accepted as a point, NaN rows for rejected, apex-only rejected):
the per-segment functions of the reference module are compiled here
unchanged with ``numba.njit`` (no fastmath, so no reassociation and no
fused multiply-add) for the homogeneous case; the 2D kernel restates
them with selects instead of early exits (random segments make those
branches unpredictable; this halves the time) but performs the same IEEE
float operations on the same values.  Either way the two backends agree
bit for bit, on t0 / t1 and on the endpoints alike (tested).

The batch loop runs inside one compiled kernel over the (N, 2) / (N, 4)
float64 arrays, single-threaded: with ``numba.prange`` (parallel=True) the
2D kernel measured 25 ms instead of 20 ms per million segments on one
thread, and the benchmarks compare on one thread.  (Segments are
independent, so a prange version would give the same bits.)

Degenerate input: empty batches give empty results; zero-length segments
are accepted iff inside; a zero-width window is valid.  Complexity: O(N),
no allocation per segment.

References: Y.-D. Liang and B. A. Barsky, ACM TOG 3(1), 1984; J. F. Blinn
and M. E. Newell, SIGGRAPH 1978; Angel & Shreiner 6.3-6.4.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.clip import ClipResult, Window

from . import liang_barsky as _lb

_jit = numba.njit(cache=True, nogil=True)

segment_2d = _jit(_lb.liang_barsky_2d)
segment_4d = _jit(_lb.liang_barsky_4d)
point_2d = _jit(_lb.clipped_point_2d)
point_4d = _jit(_lb.clipped_point_4d)
apex_only = _jit(_lb.apex_only)


# The batch kernels.  2D: a branch-free restatement of liang_barsky_2d (below);
# 4D: the reference's per-segment functions called as they are
# (cohen_sutherland_numba.py holds the same kernel text around its own
# per-segment functions; closures are avoided because Numba's cache keys on names).
@numba.njit(cache=True, nogil=True, error_model="numpy")
def _window_kernel(p0, p1, xmin, ymin, xmax, ymax, accepted, q0, q1, t0s, t1s):
    """Liang-Barsky over the batch with few data-dependent branches.

    The same float operations as :func:`liang_barsky_2d` and
    :func:`clipped_point_2d` (r = q / p with p = -dx, q = x0 - xmin for the
    left edge, ...; p0 + t (p1 - p0); the same comparisons), restated so
    that LLVM emits selects instead of mispredicted branches: each axis'
    entering and leaving edge is picked by the sign of its p (a parallel
    axis contributes -inf / +inf), t0 / t1 are the running strict max / min
    in edge order left, right, bottom, top (so the same edge wins ties),
    and rejection is the final test t0 > t1, which is equivalent to the
    reference's early exits.  A division by a zero p gives an unused inf or
    NaN (error_model "numpy").  Bit-identical to the reference (tested).
    """
    nan = np.nan
    inf = np.inf
    for i in range(p0.shape[0]):
        x0 = p0[i, 0]
        y0 = p0[i, 1]
        x1 = p1[i, 0]
        y1 = p1[i, 1]
        dx = x1 - x0
        dy = y1 - y0
        r_left = (x0 - xmin) / -dx
        r_right = (xmax - x0) / dx
        r_bottom = (y0 - ymin) / -dy
        r_top = (ymax - y0) / dy
        px = dx > 0.0
        nx = dx < 0.0
        py = dy > 0.0
        ny = dy < 0.0
        ex = r_left if px else (r_right if nx else -inf)  # entering / leaving crossings
        lx = r_right if px else (r_left if nx else inf)
        ey = r_bottom if py else (r_top if ny else -inf)
        ly = r_top if py else (r_bottom if ny else inf)
        t0 = ex if ex > 0.0 else 0.0
        y_sets_t0 = ey > t0
        t0 = ey if y_sets_t0 else t0
        t1 = lx if lx < 1.0 else 1.0
        y_sets_t1 = ly < t1
        t1 = ly if y_sets_t1 else t1
        bad_x = (dx == 0.0) & ((x0 < xmin) | (x0 > xmax))  # parallel and outside
        bad_y = (dy == 0.0) & ((y0 < ymin) | (y0 > ymax))
        ok = (t0 <= t1) & ~(bad_x | bad_y)
        if ok:
            x_sets_t0 = (ex > 0.0) & ~y_sets_t0
            x_sets_t1 = (lx < 1.0) & ~y_sets_t1
            ax = x0 + t0 * dx
            ay = y0 + t0 * dy
            bx = x0 + t1 * dx
            by = y0 + t1 * dy
            if x_sets_t0:
                ax = xmin if px else xmax  # snapped onto the edge
            if y_sets_t0:
                ay = ymin if py else ymax
            if not (x_sets_t0 | y_sets_t0):
                ax = x0
                ay = y0
            if x_sets_t1:
                bx = xmax if px else xmin
            if y_sets_t1:
                by = ymax if py else ymin
            if not (x_sets_t1 | y_sets_t1):
                bx = x1
                by = y1
            accepted[i] = True
            q0[i, 0] = xmin if ax < xmin else (xmax if ax > xmax else ax)
            q0[i, 1] = ymin if ay < ymin else (ymax if ay > ymax else ay)
            q1[i, 0] = xmin if bx < xmin else (xmax if bx > xmax else bx)
            q1[i, 1] = ymin if by < ymin else (ymax if by > ymax else by)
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


class BatchClipper:
    """The implementation protocol over a pair of compiled batch kernels."""

    def __init__(self, window_kernel, homogeneous_kernel):
        self._window_kernel = window_kernel
        self._homogeneous_kernel = homogeneous_kernel

    @staticmethod
    def _outputs(n, dim):
        return (np.empty(n, dtype=np.bool_), np.empty((n, dim)), np.empty((n, dim)),
                np.empty(n), np.empty(n))

    def clip_window(self, p0: np.ndarray, p1: np.ndarray, window: Window) -> ClipResult:
        """Clip validated (N, 2) segments against ``window``."""
        out = self._outputs(p0.shape[0], 2)
        if p0.shape[0]:
            self._window_kernel(p0, p1, window.xmin, window.ymin, window.xmax, window.ymax, *out)
        return ClipResult(*out)

    def clip_homogeneous(self, p0: np.ndarray, p1: np.ndarray) -> ClipResult:
        """Clip validated (N, 4) segments against -w <= x, y, z <= w."""
        out = self._outputs(p0.shape[0], 4)
        if p0.shape[0]:
            self._homogeneous_kernel(p0, p1, *out)
        return ClipResult(*out)


class Numba(BatchClipper):
    """Liang-Barsky compiled with Numba, bit-identical to the reference."""

    def __init__(self):
        super().__init__(_window_kernel, _homogeneous_kernel)
