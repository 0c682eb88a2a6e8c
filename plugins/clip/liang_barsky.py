"""Liang-Barsky parametric line clipping, readable reference (Angel & Shreiner 6.4).

What it computes
----------------
Each segment p(t) = p0 + t (p1 - p0), 0 <= t <= 1, is clipped against the
closed window xmin <= x <= xmax, ymin <= y <= ymax (2D) or against the
homogeneous clip volume -w <= x, y, z <= w (4D, before perspective
division).  Every boundary is one inequality ``p_k t <= q_k``:

====== ========== ===============
edge   p_k        q_k
====== ========== ===============
left   -dx        x0 - xmin
right  dx         xmax - x0
bottom -dy        y0 - ymin
top    dy         ymax - y0
====== ========== ===============

(Liang & Barsky 1984).  p_k = 0 means the segment is parallel to the edge:
it is rejected when q_k < 0 (wholly outside that edge), else the edge puts
no bound on t.  Otherwise r_k = q_k / p_k is where the line crosses the
edge; p_k < 0 is an *entering* edge (t0 = max(t0, r_k)), p_k > 0 a
*leaving* one (t1 = min(t1, r_k)); the segment is rejected as soon as
t0 > t1.  Closed inequalities, so a segment that only touches the window
(t0 == t1) is accepted as that point and one running along an edge is
accepted whole.

In 4D the six boundary coordinates of Blinn & Newell, BC = (w + x, w - x,
w + y, w - y, w + z, w - z), are linear in t: with a = BC(p0), b = BC(p1)
the inequality a + t (b - a) >= 0 is ``p t <= q`` with p = a - b, q = a.
Segments with coordinates above 2**1021 are scaled by 1/4 (exactly; the
volume is a cone, invariant under positive scaling) before forming a - b,
so nothing overflows.

Finishing an endpoint (shared with Cohen-Sutherland)
----------------------------------------------------
``clipped_point_2d`` / ``clipped_point_4d`` turn (t, boundary) into the
output point: an unclipped end is the input point itself (bit for bit);
a clipped one is p0 + t (p1 - p0) with the clipped coordinate set exactly
onto its boundary (2D: x = xmin ...; 4D: x = -w ...), then clamped into the
window / volume (4D: w >= 0, |x|, |y|, |z| <= w).  Clamping moves a point
only by rounding-level amounts, never away from the exact answer, and makes
clipping idempotent: a clipped segment is trivially inside.

Conventions (workbench.stages.clip): direction kept (t0 <= t1, p0' is the
end nearer p0); rejected rows hold NaN; zero-length segments are accepted
iff their point is inside; 4D: a segment whose clipped part is only the
apex (0, 0, 0, 0) is rejected (both finished endpoints equal the apex).

Numerics: q_k has the exact sign (IEEE subtraction), r_k is within 1.5 ulp
of q_k / p_k, so decisions can differ from exact arithmetic only when the
segment passes within a few ulp (of the largest coordinate) of touching.
An overflowing q_k (|x0 - xmin| > 1.8e308) becomes +-inf with the right
sign, and the crossing it stands for lies beyond t = 1 anyway.

Complexity: O(1) per segment, O(N) per batch (a Python loop here; the
Numba backend compiles these very per-segment functions for 4D and
restates them branch-free for 2D with the same float operations, so both
backends agree bit for bit).

References: Y.-D. Liang and B. A. Barsky, "A new concept and method for
line clipping", ACM TOG 3(1), 1984; J. F. Blinn and M. E. Newell,
"Clipping using homogeneous coordinates", SIGGRAPH 1978; Angel & Shreiner,
Interactive Computer Graphics, 6.3-6.4.

Examples
--------
>>> import numpy as np
>>> from workbench.stages.clip import Window, clip_window
>>> r = clip_window(Reference(), [[-5.0, 5.0], [1, 1], [-1, 1], [20, 20]],
...                 [[15.0, 5.0], [2, 3], [1, -1], [30, 5]], Window(0, 0, 10, 10))
>>> r.accepted
array([ True,  True,  True, False])
>>> r.p0
array([[ 0.,  5.],
       [ 1.,  1.],
       [ 0.,  0.],
       [nan, nan]])
>>> r.p1
array([[10.,  5.],
       [ 2.,  3.],
       [ 0.,  0.],
       [nan, nan]])
>>> r.t0, r.t1
(array([0.25, 0.  , 0.5 ,  nan]), array([0.75, 1.  , 0.5 ,  nan]))
"""

from __future__ import annotations

import numpy as np

from workbench.stages.clip import ClipResult, Window

#: Above this magnitude a homogeneous segment is scaled by 1/4 before a - b is formed.
BIG = 2.0 ** 1021


def liang_barsky_2d(x0, y0, x1, y1, xmin, ymin, xmax, ymax):
    """Clip one 2D segment; return (accepted, t0, t1, k0, k1).

    ``k0`` / ``k1`` name the edge that set t0 / t1 (0 left, 1 right,
    2 bottom, 3 top) or -1 where the end is not clipped.  Degenerate
    input: a zero-length segment has every p_k = 0, so it is accepted
    (t0 = 0, t1 = 1) iff its point is inside; a zero-width window works
    (both x edges give the same r).
    """
    dx = x1 - x0
    dy = y1 - y0
    t0 = 0.0
    t1 = 1.0
    k0 = -1
    k1 = -1
    for k in range(4):
        if k == 0:
            p = -dx
            q = x0 - xmin
        elif k == 1:
            p = dx
            q = xmax - x0
        elif k == 2:
            p = -dy
            q = y0 - ymin
        else:
            p = dy
            q = ymax - y0
        if p == 0.0:
            if q < 0.0:  # parallel to this edge and outside it
                return False, 0.0, 0.0, -1, -1
        else:
            r = q / p
            if p < 0.0:  # entering edge
                if r > t1:
                    return False, 0.0, 0.0, -1, -1
                if r > t0:
                    t0 = r
                    k0 = k
            else:  # leaving edge
                if r < t0:
                    return False, 0.0, 0.0, -1, -1
                if r < t1:
                    t1 = r
                    k1 = k
    return True, t0, t1, k0, k1


def liang_barsky_4d(x0, y0, z0, w0, x1, y1, z1, w1):
    """Clip one homogeneous segment against -w <= x, y, z <= w; return
    (accepted, t0, t1, k0, k1) with boundary k in 0..5 for w+x, w-x, w+y,
    w-y, w+z, w-z (-1: end not clipped).  The apex rule is applied by the
    caller after finishing the endpoints (see :func:`apex_only`).
    Degenerate input: zero-length segments are accepted iff inside."""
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
    t0 = 0.0
    t1 = 1.0
    k0 = -1
    k1 = -1
    for k in range(6):
        p = a[k] - b[k]
        q = a[k]
        if p == 0.0:
            if q < 0.0:
                return False, 0.0, 0.0, -1, -1
        else:
            r = q / p
            if p < 0.0:
                if r > t1:
                    return False, 0.0, 0.0, -1, -1
                if r > t0:
                    t0 = r
                    k0 = k
            else:
                if r < t0:
                    return False, 0.0, 0.0, -1, -1
                if r < t1:
                    t1 = r
                    k1 = k
    return True, t0, t1, k0, k1


def clipped_point_2d(x0, y0, x1, y1, t, k, end, xmin, ymin, xmax, ymax):
    """The finished endpoint at parameter ``t`` clipped by edge ``k``.

    ``k < 0``: the original end (``end`` 0 or 1), unchanged.  Otherwise
    p0 + t (p1 - p0) with the clipped coordinate set exactly onto edge k.
    Either way the point is then clamped into the window (a no-op for a
    point that is inside).
    """
    if k < 0:
        if end == 0:
            x = x0
            y = y0
        else:
            x = x1
            y = y1
    else:
        x = x0 + t * (x1 - x0)
        y = y0 + t * (y1 - y0)
        if k == 0:
            x = xmin
        elif k == 1:
            x = xmax
        elif k == 2:
            y = ymin
        else:
            y = ymax
    if x < xmin:
        x = xmin
    elif x > xmax:
        x = xmax
    if y < ymin:
        y = ymin
    elif y > ymax:
        y = ymax
    return x, y


def clipped_point_4d(x0, y0, z0, w0, x1, y1, z1, w1, t, k, end):
    """The finished homogeneous endpoint at ``t`` clipped by boundary ``k``
    (as :func:`clipped_point_2d`): p0 + t (p1 - p0), the clipped coordinate
    set onto its plane (k = 0: x = -w, 1: x = w, 2: y = -w, ...), then
    w >= 0 and |x|, |y|, |z| <= w enforced.  A point that is already inside
    is returned unchanged; the apex stays the apex."""
    if k < 0:
        if end == 0:
            x = x0
            y = y0
            z = z0
            w = w0
        else:
            x = x1
            y = y1
            z = z1
            w = w1
    else:
        x = x0 + t * (x1 - x0)
        y = y0 + t * (y1 - y0)
        z = z0 + t * (z1 - z0)
        w = w0 + t * (w1 - w0)
        if k == 0:
            x = -w
        elif k == 1:
            x = w
        elif k == 2:
            y = -w
        elif k == 3:
            y = w
        elif k == 4:
            z = -w
        else:
            z = w
    if w < 0.0:
        w = 0.0
    if x < -w:
        x = -w
    elif x > w:
        x = w
    if y < -w:
        y = -w
    elif y > w:
        y = w
    if z < -w:
        z = -w
    elif z > w:
        z = w
    return x, y, z, w


def apex_only(x0, y0, z0, w0, x1, y1, z1, w1):
    """True when both finished endpoints are the apex (0, 0, 0, 0): the
    clipped part is only the apex, which the convention rejects."""
    return (x0 == 0.0 and y0 == 0.0 and z0 == 0.0 and w0 == 0.0
            and x1 == 0.0 and y1 == 0.0 and z1 == 0.0 and w1 == 0.0)


def clip_window_loop(segment_fn, p0: np.ndarray, p1: np.ndarray, window: Window) -> ClipResult:
    """Clip a validated 2D batch one segment at a time with ``segment_fn``
    (a per-segment clipper returning (accepted, t0, t1, k0, k1)).  The
    readable batch driver of both reference backends; empty batches give
    an empty result."""
    n = p0.shape[0]
    xmin, ymin, xmax, ymax = window.as_tuple()
    accepted = np.zeros(n, dtype=bool)
    q0 = np.full((n, 2), np.nan)
    q1 = np.full((n, 2), np.nan)
    t0s = np.full(n, np.nan)
    t1s = np.full(n, np.nan)
    for i, (x0, y0, x1, y1) in enumerate(zip(p0[:, 0].tolist(), p0[:, 1].tolist(),
                                             p1[:, 0].tolist(), p1[:, 1].tolist())):
        ok, t0, t1, k0, k1 = segment_fn(x0, y0, x1, y1, xmin, ymin, xmax, ymax)
        if not ok:
            continue
        accepted[i] = True
        t0s[i] = t0
        t1s[i] = t1
        q0[i] = clipped_point_2d(x0, y0, x1, y1, t0, k0, 0, xmin, ymin, xmax, ymax)
        q1[i] = clipped_point_2d(x0, y0, x1, y1, t1, k1, 1, xmin, ymin, xmax, ymax)
    return ClipResult(accepted, q0, q1, t0s, t1s)


def clip_homogeneous_loop(segment_fn, p0: np.ndarray, p1: np.ndarray) -> ClipResult:
    """The 4D batch driver (as :func:`clip_window_loop`), applying the apex rule."""
    n = p0.shape[0]
    accepted = np.zeros(n, dtype=bool)
    q0 = np.full((n, 4), np.nan)
    q1 = np.full((n, 4), np.nan)
    t0s = np.full(n, np.nan)
    t1s = np.full(n, np.nan)
    for i in range(n):
        a = p0[i].tolist()
        b = p1[i].tolist()
        ok, t0, t1, k0, k1 = segment_fn(*a, *b)
        if not ok:
            continue
        e0 = clipped_point_4d(*a, *b, t0, k0, 0)
        e1 = clipped_point_4d(*a, *b, t1, k1, 1)
        if apex_only(*e0, *e1):
            continue
        accepted[i] = True
        t0s[i] = t0
        t1s[i] = t1
        q0[i] = e0
        q1[i] = e1
    return ClipResult(accepted, q0, q1, t0s, t1s)


class Reference:
    """Liang-Barsky, one segment at a time in Python (the stage's baseline)."""

    def clip_window(self, p0: np.ndarray, p1: np.ndarray, window: Window) -> ClipResult:
        """Clip validated (N, 2) segments against ``window`` (see the module docstring)."""
        return clip_window_loop(liang_barsky_2d, p0, p1, window)

    def clip_homogeneous(self, p0: np.ndarray, p1: np.ndarray) -> ClipResult:
        """Clip validated (N, 4) segments against -w <= x, y, z <= w."""
        return clip_homogeneous_loop(liang_barsky_4d, p0, p1)
