"""Cohen-Sutherland outcode line clipping, readable reference (Angel & Shreiner 6.4).

What it computes
----------------
The same clipped segments as :mod:`workbench_plugins.clip.liang_barsky`
(closed window or homogeneous clip volume, direction kept, touching
accepted as a point), the textbook's way:

1. Each endpoint gets an *outcode*, one bit per boundary it is strictly
   outside of.  2D, as in the textbook's 9-region diagram: b0 = above
   (y > ymax), b1 = below (y < ymin), b2 = right (x > xmax), b3 = left
   (x < xmin), i.e. 1001 is the top-left region.  4D: six bits, one per
   negative boundary coordinate w + x, w - x, w + y, w - y, w + z, w - z
   (Blinn & Newell 1978).
2. o0 = o1 = 0: trivially accepted.  o0 & o1 != 0: both ends outside the
   same boundary, trivially rejected.
3. Otherwise one endpoint that is outside is moved onto one boundary it
   violates (the highest-priority bit: top, bottom, right, left), its
   outcode recomputed, and 2. tried again.

Numerical care (decisions the textbook leaves open):

* Every intersection is computed from the *original* segment, t =
  (boundary - x0) / dx (4D: t = a / (a - b) for boundary coordinates a at
  p0 and b at p1), never from an already-moved endpoint, so error does
  not accumulate and t0 / t1 are reported.  The moved coordinate is set
  exactly onto the boundary (x = xmin ...).
* Bounded iteration: each endpoint handles each boundary at most once.
  A handled boundary is masked out of that endpoint's outcode afterwards:
  in exact arithmetic the endpoint only moves inwards along the segment,
  so it cannot fall outside that boundary again, and a rounding-level
  violation must not trigger it a second time.  Hence at most 8 (4D: 12)
  subdivisions; floating rounding can never loop forever.
* The endpoint parameter only moves inwards (t0 = max(t0, t), t1 = min(t1,
  t), t clamped into [0, 1]); if rounding leaves t0 > t1 the segment is
  rejected (it touched the window within rounding only).
* The output endpoints are finished exactly as Liang-Barsky's
  (:func:`~workbench_plugins.clip.liang_barsky.clipped_point_2d`): snapped
  onto the clipped boundary and clamped into the window, so a clipped
  segment re-clips to itself.  4D: the apex-only rule as there.

Because the intermediate outcodes are computed from rounded intersection
points, Cohen-Sutherland can differ from exact arithmetic in more
near-degenerate cases than Liang-Barsky (a segment through a window corner
with an inexact t, or one grazing an edge): the decision is then that of a
window perturbed by a few ulp of the largest coordinate.

Degenerate input: a zero-length segment has equal outcodes, so it is
accepted iff inside; a zero-width window is fine; empty batches give empty
results.  Complexity: O(1) per segment (at most 8 / 12 subdivisions).

References: D. Cohen and I. Sutherland (1967), as presented in W. M.
Newman and R. F. Sproull, Principles of Interactive Computer Graphics,
1973; J. F. Blinn and M. E. Newell, "Clipping using homogeneous
coordinates", SIGGRAPH 1978; Angel & Shreiner, 6.4.

Examples
--------
>>> from workbench.stages.clip import Window, clip_window
>>> r = clip_window(Reference(), [[-5.0, 5.0], [1, 1], [-1, 1], [20, 20]],
...                 [[15.0, 5.0], [2, 3], [1, -1], [30, 5]], Window(0, 0, 10, 10))
>>> r.accepted
array([ True,  True,  True, False])
>>> r.p0[0], r.p1[0], float(r.t0[0]), float(r.t1[0])
(array([0., 5.]), array([10.,  5.]), 0.25, 0.75)
>>> r.p0[2], r.p1[2]
(array([0., 0.]), array([0., 0.]))
"""

from __future__ import annotations

import numpy as np

from workbench.stages.clip import ClipResult, Window

from .liang_barsky import BIG, clip_homogeneous_loop, clip_window_loop

TOP, BOTTOM, RIGHT, LEFT = 8, 4, 2, 1  # b0 b1 b2 b3 of the textbook's outcode


def cohen_sutherland_2d(x0, y0, x1, y1, xmin, ymin, xmax, ymax):
    """Clip one 2D segment; return (accepted, t0, t1, k0, k1) with the edge
    indices of :func:`~workbench_plugins.clip.liang_barsky.liang_barsky_2d`
    (0 left, 1 right, 2 bottom, 3 top, -1 not clipped)."""
    dx = x1 - x0
    dy = y1 - y0
    c0 = ((TOP if y0 > ymax else 0) | (BOTTOM if y0 < ymin else 0)
          | (RIGHT if x0 > xmax else 0) | (LEFT if x0 < xmin else 0))
    c1 = ((TOP if y1 > ymax else 0) | (BOTTOM if y1 < ymin else 0)
          | (RIGHT if x1 > xmax else 0) | (LEFT if x1 < xmin else 0))
    t0 = 0.0
    t1 = 1.0
    k0 = -1
    k1 = -1
    done0 = 0  # boundaries endpoint 0 has already handled
    done1 = 0
    for _ in range(8):
        if (c0 | c1) == 0:
            break  # trivially accepted
        if (c0 & c1) != 0:
            return False, 0.0, 0.0, -1, -1  # trivially rejected
        code = c0 if c0 != 0 else c1
        # the intersection with one violated boundary, on the original segment
        if code & TOP:
            bit = TOP
            k = 3
            t = (ymax - y0) / dy
        elif code & BOTTOM:
            bit = BOTTOM
            k = 2
            t = (ymin - y0) / dy
        elif code & RIGHT:
            bit = RIGHT
            k = 1
            t = (xmax - x0) / dx
        else:
            bit = LEFT
            k = 0
            t = (xmin - x0) / dx
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        if k >= 2:
            x = x0 + t * dx
            y = ymax if k == 3 else ymin
        else:
            x = xmax if k == 1 else xmin
            y = y0 + t * dy
        c = ((TOP if y > ymax else 0) | (BOTTOM if y < ymin else 0)
             | (RIGHT if x > xmax else 0) | (LEFT if x < xmin else 0))
        if c0 != 0:  # move endpoint 0 inwards
            done0 |= bit
            if t > t0:
                t0 = t
                k0 = k
                c0 = c & ~done0
            else:
                c0 = c0 & ~done0
        else:  # move endpoint 1 inwards
            done1 |= bit
            if t < t1:
                t1 = t
                k1 = k
                c1 = c & ~done1
            else:
                c1 = c1 & ~done1
    if (c0 | c1) != 0 or t0 > t1:
        return False, 0.0, 0.0, -1, -1
    return True, t0, t1, k0, k1


def cohen_sutherland_4d(x0, y0, z0, w0, x1, y1, z1, w1):
    """Clip one homogeneous segment with six-bit outcodes of the boundary
    coordinates (bit k set when boundary coordinate k is negative); return
    (accepted, t0, t1, k0, k1) as
    :func:`~workbench_plugins.clip.liang_barsky.liang_barsky_4d` (the apex
    rule is applied by the caller)."""
    s = 1.0
    m = max(abs(x0), abs(y0), abs(z0), abs(w0), abs(x1), abs(y1), abs(z1), abs(w1))
    if m > BIG:
        s = 0.25
    X0 = x0 * s
    Y0 = y0 * s
    Z0 = z0 * s
    W0 = w0 * s
    X1 = x1 * s
    Y1 = y1 * s
    Z1 = z1 * s
    W1 = w1 * s
    a = (W0 + X0, W0 - X0, W0 + Y0, W0 - Y0, W0 + Z0, W0 - Z0)  # boundary coordinates of p0
    b = (W1 + X1, W1 - X1, W1 + Y1, W1 - Y1, W1 + Z1, W1 - Z1)  # ... and of p1
    c0 = 0
    c1 = 0
    for j in range(6):
        if a[j] < 0.0:
            c0 |= 1 << j
        if b[j] < 0.0:
            c1 |= 1 << j
    t0 = 0.0
    t1 = 1.0
    k0 = -1
    k1 = -1
    done0 = 0
    done1 = 0
    for _ in range(12):
        if (c0 | c1) == 0:
            break
        if (c0 & c1) != 0:
            return False, 0.0, 0.0, -1, -1
        code = c0 if c0 != 0 else c1
        k = 0
        while not (code >> k) & 1:
            k += 1
        bit = 1 << k
        t = a[k] / (a[k] - b[k])  # where boundary coordinate k is zero
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        # outcode of the new point from the boundary coordinates, linear in t
        c = 0
        for j in range(6):
            if j != k and a[j] + t * (b[j] - a[j]) < 0.0:
                c |= 1 << j
        if c0 != 0:
            done0 |= bit
            if t > t0:
                t0 = t
                k0 = k
                c0 = c & ~done0
            else:
                c0 = c0 & ~done0
        else:
            done1 |= bit
            if t < t1:
                t1 = t
                k1 = k
                c1 = c & ~done1
            else:
                c1 = c1 & ~done1
    if (c0 | c1) != 0 or t0 > t1:
        return False, 0.0, 0.0, -1, -1
    return True, t0, t1, k0, k1


class Reference:
    """Cohen-Sutherland, one segment at a time in Python."""

    def clip_window(self, p0: np.ndarray, p1: np.ndarray, window: Window) -> ClipResult:
        """Clip validated (N, 2) segments against ``window`` (see the module docstring)."""
        return clip_window_loop(cohen_sutherland_2d, p0, p1, window)

    def clip_homogeneous(self, p0: np.ndarray, p1: np.ndarray) -> ClipResult:
        """Clip validated (N, 4) segments against -w <= x, y, z <= w."""
        return clip_homogeneous_loop(cohen_sutherland_4d, p0, p1)
