"""Exact reference and error metrics for stage ``clip`` (docs/conventions.md, "Clipping").

The exact clip is the stage's computation in rational arithmetic
(:class:`fractions.Fraction`) on the float inputs (``Fraction(float)`` is
exact), so it decides touching, along-an-edge and through-the-apex cases
without rounding:

* 2D: each window edge is ``p_k t <= q_k`` (Liang & Barsky 1984); t0 is
  the largest entering crossing (or 0), t1 the smallest leaving one (or
  1); accepted iff no parallel edge is violated and t0 <= t1.
* 4D: the same on the six boundary coordinates BC = (w + x, w - x, w + y,
  w - y, w + z, w - z), linear in t (Blinn & Newell 1978); a segment whose
  clipped part is only the apex (0, 0, 0, 0) is rejected.
* Zero-length segments: accepted iff inside, with t0 = 0, t1 = 1.

``margin`` grows (> 0) or shrinks (< 0) the window / volume by an
absolute amount (each boundary moved outwards by ``margin``; 4D: BC >=
-margin); :func:`expected_decisions` uses it to tell well-conditioned
segments, whose float decision is guaranteed, from near-degenerate ones.

Metrics of :func:`score` (keys):

``segments``
    N.
``accept_disagreements``
    segments accepted by one side only.
``max_endpoint_error``
    the largest distance of an output endpoint from the exact one, over
    segments both accept that have positive length; 2D in units of the
    window diagonal; for a window of zero diagonal (a point window)
    absolute, and a variant is then correct when it is within 2 ulp of
    the window's coordinates (``endpoint_tolerance``).  4D: measured in
    NDC after perspective division, in units of the volume's span 2
    (so 1.0 is a whole cube side), skipping endpoints where the exact or
    the output w is 0 (the apex; counted in ``apex_endpoints_skipped``).
``max_t_error``
    the largest |t - t_exact| of t0, t1 over the same segments.
``endpoint_error_units``
    "window diagonal", "absolute" or "NDC / 2".

Zero-length segments are scored on accept / reject only.

>>> import numpy as np
>>> from workbench.stages.clip import Window
>>> e = exact_clip_window([[-1.0, 1.0]], [[1.0, -1.0]], Window(0, 0, 10, 10))[0]
>>> e.accepted, e.t0, e.t1, e.p0
(True, Fraction(1, 2), Fraction(1, 2), (Fraction(0, 1), Fraction(0, 1)))
>>> exact_clip_homogeneous([[-2.0, 0, 0, -1]], [[2.0, 0, 0, 1]])[0].accepted  # apex only
False
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..stages.clip import Window, check_segments, clip_homogeneous, clip_window

EPS = Fraction(2) ** -52


@dataclass(frozen=True)
class ExactClip:
    """One exactly clipped segment; t0, t1, p0, p1 are None when rejected."""

    accepted: bool
    t0: Fraction | None = None
    t1: Fraction | None = None
    p0: tuple[Fraction, ...] | None = None
    p1: tuple[Fraction, ...] | None = None
    zero_length: bool = False


_REJECT = ExactClip(False)


def _clip_constraints(a: list[Fraction], b: list[Fraction]):
    """Exact parametric clip of ``a_k + t (b_k - a_k) >= 0`` for every k,
    0 <= t <= 1: (t0, t1) or None when empty."""
    t0, t1 = Fraction(0), Fraction(1)
    for ak, bk in zip(a, b):
        p, q = ak - bk, ak  # p t <= q
        if p == 0:
            if q < 0:
                return None
        elif p < 0:
            t0 = max(t0, q / p)
        else:
            t1 = min(t1, q / p)
    return (t0, t1) if t0 <= t1 else None


def _point(P0, D, t):
    return tuple(c + t * d for c, d in zip(P0, D))


def exact_clip_window(p0, p1, window, margin=0) -> list[ExactClip]:
    """Exactly clip (N, 2) segments against the closed ``window`` grown by
    ``margin`` (negative: shrunk; a window shrunk past empty rejects
    everything).  Inputs are validated as by the stage (InputError on bad
    shapes, NaN, inf, overflow)."""
    a, b = check_segments(p0, p1, 2)
    w = Window.of(window)
    m = Fraction(margin)
    xmin, ymin = Fraction(w.xmin) - m, Fraction(w.ymin) - m
    xmax, ymax = Fraction(w.xmax) + m, Fraction(w.ymax) + m
    out = []
    for row0, row1 in zip(a.tolist(), b.tolist()):
        P0 = tuple(Fraction(v) for v in row0)
        P1 = tuple(Fraction(v) for v in row1)
        if xmin > xmax or ymin > ymax:
            out.append(_REJECT)
            continue
        # boundary functions x - xmin, xmax - x, y - ymin, ymax - y at both ends
        A = [P0[0] - xmin, xmax - P0[0], P0[1] - ymin, ymax - P0[1]]
        B = [P1[0] - xmin, xmax - P1[0], P1[1] - ymin, ymax - P1[1]]
        out.append(_finish(P0, P1, _clip_constraints(A, B), apex_rule=False))
    return out


def exact_clip_homogeneous(p0, p1, margin=0) -> list[ExactClip]:
    """Exactly clip (N, 4) homogeneous segments against -w <= x, y, z <= w
    (each boundary coordinate >= -``margin``).  With margin 0 a clipped part
    that is only the apex is rejected, as the convention says."""
    a, b = check_segments(p0, p1, 4)
    m = Fraction(margin)
    out = []
    for row0, row1 in zip(a.tolist(), b.tolist()):
        P0 = tuple(Fraction(v) for v in row0)
        P1 = tuple(Fraction(v) for v in row1)
        out.append(_finish(P0, P1, _clip_constraints(_bc(P0, m), _bc(P1, m)), apex_rule=(m == 0)))
    return out


def _bc(P, m):
    x, y, z, w = P
    return [w + x + m, w - x + m, w + y + m, w - y + m, w + z + m, w - z + m]


def _finish(P0, P1, interval, apex_rule: bool) -> ExactClip:
    if interval is None:
        return _REJECT
    t0, t1 = interval
    D = tuple(q - p for p, q in zip(P0, P1))
    zero = all(d == 0 for d in D)
    e0, e1 = _point(P0, D, t0), _point(P0, D, t1)
    if apex_rule and all(c == 0 for c in e0 + e1):
        return _REJECT
    return ExactClip(True, t0, t1, e0, e1, zero)


def segment_scale(p0, p1, window=None) -> np.ndarray:
    """Per segment, the largest coordinate magnitude involved (both ends and,
    in 2D, the window): the scale of the float algorithms' rounding errors."""
    a, b = np.abs(np.asarray(p0, dtype=float)), np.abs(np.asarray(p1, dtype=float))
    m = np.maximum(a.max(axis=1, initial=0.0), b.max(axis=1, initial=0.0))
    if window is not None:
        m = np.maximum(m, max(abs(v) for v in Window.of(window).as_tuple()))
    return m


def expected_decisions(p0, p1, window=None, ulps: int = 64):
    """What a float clipper is guaranteed to decide, per segment.

    Returns (decisions, grown, shrunk): decisions[i] is ``True`` (must
    accept: the exact clip against the window shrunk by
    delta = ulps * 2**-52 * M accepts, M = :func:`segment_scale`), ``False``
    (must reject: the clip against the window grown by delta rejects) or
    ``None`` (near-degenerate: within delta of touching, either answer is
    defensible).  ``grown`` and ``shrunk`` are the two exact clips; where
    both accept, an accepted float t0 lies in [grown.t0, shrunk.t0] and t1
    in [shrunk.t1, grown.t1].  Why 64 ulps: the float algorithms' decision
    quantities (q_k, r_k, intersection coordinates, boundary coordinates)
    carry at most a few ulp of M of rounding error (Liang-Barsky: 1.5 ulp
    in r_k, i.e. 3 ulp of M in position; Cohen-Sutherland's intermediate
    points about 6 ulp of M), so 64 leaves a wide safety factor while still
    flagging only segments that pass within ~1e-14 M of touching.
    """
    dim = 4 if window is None else 2
    p0, p1 = check_segments(p0, p1, dim)
    m = segment_scale(p0, p1, window)
    grown, shrunk = [], []
    for i, mi in enumerate(m.tolist()):
        delta = ulps * EPS * Fraction(mi)
        sl = slice(i, i + 1)
        if window is None:
            grown.append(exact_clip_homogeneous(p0[sl], p1[sl], delta)[0])
            shrunk.append(exact_clip_homogeneous(p0[sl], p1[sl], -delta)[0])
        else:
            grown.append(exact_clip_window(p0[sl], p1[sl], window, delta)[0])
            shrunk.append(exact_clip_window(p0[sl], p1[sl], window, -delta)[0])
    decisions = [True if s.accepted else (False if not g.accepted else None)
                 for g, s in zip(grown, shrunk)]
    return decisions, grown, shrunk


def _dist(a, b) -> float:
    return math.sqrt(float(sum((x - y) ** 2 for x, y in zip(a, b))))


def score(impl, p0, p1, window=None) -> dict:
    """Score a variant (a :class:`~workbench.registry.Variant` or an
    implementation object) against the exact clip; ``window=None`` means
    the homogeneous (N, 4) case.  Keys: see the module docstring."""
    if hasattr(impl, "implementation") and hasattr(impl, "stage"):
        impl = impl.implementation()
    homogeneous = window is None
    if homogeneous:
        res = clip_homogeneous(impl, p0, p1)
        exact = exact_clip_homogeneous(p0, p1)
    else:
        res = clip_window(impl, p0, p1, window)
        exact = exact_clip_window(p0, p1, window)
        diag = Window.of(window).diagonal
    disagreements = 0
    max_err = 0.0
    max_t = 0.0
    skipped = 0
    for i, e in enumerate(exact):
        acc = bool(res.accepted[i])
        if acc != e.accepted:
            disagreements += 1
            continue
        if not acc or e.zero_length:
            continue
        max_t = max(max_t, abs(float(Fraction(float(res.t0[i])) - e.t0)),
                    abs(float(Fraction(float(res.t1[i])) - e.t1)))
        for got, want in ((res.p0[i], e.p0), (res.p1[i], e.p1)):
            g = tuple(Fraction(float(v)) for v in got)
            if homogeneous:
                if want[3] == 0 or g[3] <= 0:
                    skipped += 1
                    continue
                err = _dist([c / g[3] for c in g[:3]], [c / want[3] for c in want[:3]]) / 2.0
            else:
                err = _dist(g, want)
                if diag > 0:
                    err /= diag
            max_err = max(max_err, err)
    out = {
        "segments": len(exact),
        "accept_disagreements": disagreements,
        "max_endpoint_error": max_err,
        "max_t_error": max_t,
        "endpoint_error_units": "NDC / 2" if homogeneous else ("window diagonal" if diag > 0 else "absolute"),
    }
    if homogeneous:
        out["apex_endpoints_skipped"] = skipped
    elif diag == 0:
        w = Window.of(window)
        out["endpoint_tolerance"] = 2 * float(np.spacing(max(abs(w.xmin), abs(w.ymin), 1e-300)))
    return out
