"""Exact references and error metrics for stages ``line`` and ``line_aa``.

The ideal line (docs/conventions.md, "Lines"; Angel & Shreiner 6.8-6.9) of
a segment (i0, j0) -> (i1, j1) is the exact segment between the two pixel
centres.  It is x-major when |di| >= |dj| (so a zero-length or diagonal
segment is x-major), else y-major.  With A = max(|di|, |dj|), t = 0..A
steps along the major axis, the ideal minor coordinate is
``minor0 + d_minor * t / A``; the admissible pixel at step t is the one
nearest it, or either of two on an exact tie (the ideal line halfway
between two centres).  Everything here is decided in integers (int64 never
overflows: |coordinates| <= 2**24) or :class:`fractions.Fraction`.

Metrics of :func:`score` (a variant's ``rasterize`` run through the stage
boundary on ``segments`` and on the reversed segments):

``segments``
    Number of segments scored.
``pixels_differing``
    Drawn pixels that are not admissible (wrong minor coordinate, or a
    major coordinate outside the segment's range), plus major positions of
    the range that were missed, plus extra pixels at a major position drawn
    more than once.  A tie never counts: either admissible pixel is right
    (but drawing both counts one extra).
``max_deviation``
    The largest minor-axis distance from a drawn pixel centre to the ideal
    line (the infinite line through the two centres), computed exactly as a
    Fraction and returned as a float; ideal <= 0.5.  For a zero-length
    segment, the Chebyshev distance from its one pixel.  0.0 when nothing
    is drawn.
``disconnected``
    Segments whose fragments, in emitted order, are not 8-connected (each
    consecutive pair at Chebyshev distance exactly 1).
``asymmetric``
    Segments whose pixel set from p0 -> p1 differs from the set from p1 -> p0.
``endpoints_missing``
    Segments that do not draw both endpoint pixels.

Antialiased lines (:func:`exact_wu`, :func:`score_aa`): the definition of
:mod:`workbench.stages.line_aa` in rationals.  ``score_aa`` returns
``max_coverage_error`` (largest |coverage - exact| over the union of drawn
and exact pixels, a missing pixel counting coverage 0; repeated fragments
of one pixel in one segment are summed), ``rmse_coverage`` (over the same
union) and ``pixels_differing`` (pixels in exactly one of the two sets).

>>> ideal_pixels(0, 0, 2, 1)           # a tie at i = 1
{0: {0}, 1: {0, 1}, 2: {1}}
>>> ideal_pixels(0, 0, 1, 3)           # y-major: j -> admissible i
{0: {0}, 1: {0}, 2: {1}, 3: {1}}
>>> [(i, j, str(c)) for (i, j), c in exact_wu((0, 0, 3, 1)).items()]
[(0, 0, '1'), (1, 0, '2/3'), (1, 1, '1/3'), (2, 0, '1/3'), (2, 1, '2/3'), (3, 1, '1')]
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from ..stages.line import Fragments, Segments, rasterize


def _impl(obj):
    """A Variant's implementation, or the object itself."""
    return obj.implementation() if hasattr(obj, "implementation") else obj


def _segments(segments) -> Segments:
    return segments if isinstance(segments, Segments) else Segments.from_array(segments)


def is_x_major(i0: int, j0: int, i1: int, j1: int) -> bool:
    """True when |di| >= |dj| (zero-length and diagonal segments are x-major)."""
    return abs(i1 - i0) >= abs(j1 - j0)


def ideal_pixels(i0: int, j0: int, i1: int, j1: int) -> dict[int, set[int]]:
    """The exact ideal set of one segment: major coordinate -> admissible minor coordinates.

    The major coordinate is i for an x-major segment (see :func:`is_x_major`),
    else j.  Each set holds one minor coordinate, or two on an exact tie.
    Computed with Fractions.  A zero-length segment gives ``{i0: {j0}}``.
    """
    i0, j0, i1, j1 = int(i0), int(j0), int(i1), int(j1)
    if is_x_major(i0, j0, i1, j1):
        m0, n0, dm, dn = i0, j0, i1 - i0, j1 - j0
    else:
        m0, n0, dm, dn = j0, i0, j1 - j0, i1 - i0
    big_a = abs(dm)
    if big_a == 0:
        return {m0: {n0}}
    s = 1 if dm > 0 else -1
    out = {}
    for t in range(big_a + 1):
        y = n0 + Fraction(dn * t, big_a)
        fl = math.floor(y)
        frac = y - fl
        if frac < Fraction(1, 2):
            out[m0 + s * t] = {fl}
        elif frac > Fraction(1, 2):
            out[m0 + s * t] = {fl + 1}
        else:
            out[m0 + s * t] = {fl, fl + 1}
    return out


def _geometry(segs: Segments):
    """Per-segment major/minor description in int64 arrays."""
    di = segs.i1 - segs.i0
    dj = segs.j1 - segs.j0
    xm = np.abs(di) >= np.abs(dj)
    big_a = np.where(xm, np.abs(di), np.abs(dj))
    d_major = np.where(xm, di, dj)
    d_minor = np.where(xm, dj, di)
    s = np.where(d_major >= 0, 1, -1)
    m0 = np.where(xm, segs.i0, segs.j0)
    n0 = np.where(xm, segs.j0, segs.i0)
    return xm, big_a, d_minor, s, m0, n0


def _ideal_minor(d_minor, big_a, t):
    """Admissible minor offsets (lo, hi) at step t (hi == lo unless a tie),
    in integers: floor(d t / A + 1/2) and the tie test 2 d t = (2q + 1) A."""
    a = np.maximum(big_a, 1)
    num = 2 * d_minor * t + a
    hi = num // (2 * a)
    tie = (num % (2 * a) == 0) & (big_a > 0)
    lo = np.where(tie, hi - 1, hi)
    return lo, hi


def score(impl, segments) -> dict:
    """Score a line variant (or implementation) against the ideal sets; keys in the module docstring.

    An empty batch scores zeros everywhere.
    """
    impl = _impl(impl)
    segs = _segments(segments)
    n = segs.n
    fwd = rasterize(impl, segs).check(n)
    rev = rasterize(impl, segs.reversed()).check(n)
    result = dict(segments=n, pixels_differing=0, max_deviation=0.0, disconnected=0,
                  asymmetric=0, endpoints_missing=0)
    if n == 0:
        return result
    xm, big_a, d_minor, s, m0, n0 = _geometry(segs)
    p = fwd.prim
    major = np.where(xm[p], fwd.i, fwd.j)
    minor = np.where(xm[p], fwd.j, fwd.i)
    t = s[p] * (major - m0[p])
    dmin = minor - n0[p]
    a_p = big_a[p]
    in_range = (t >= 0) & (t <= a_p)
    lo, hi = _ideal_minor(d_minor[p], a_p, np.clip(t, 0, a_p))
    wrong = ~in_range | ((dmin != lo) & (dmin != hi))
    # major positions missed or drawn twice
    offs = np.zeros(n, dtype=np.int64)
    np.cumsum(big_a[:-1] + 1, out=offs[1:])
    total = int(offs[-1] + big_a[-1] + 1)
    hits = np.bincount(offs[p[in_range]] + t[in_range], minlength=total)
    result["pixels_differing"] = int(wrong.sum() + (hits == 0).sum() + np.maximum(hits - 1, 0).sum())
    # deviation: |dmin * A - d_minor * t| / A (Chebyshev distance when A == 0)
    if fwd.n:
        num = np.where(a_p > 0, np.abs(dmin * a_p - d_minor[p] * t), np.maximum(np.abs(dmin), np.abs(t)))
        den = np.maximum(a_p, 1)
        k = int(np.argmax(num / den))
        best = Fraction(int(num[k]), int(den[k]))
        # exact maximum among the float near-ties
        cand = np.flatnonzero(num / den >= float(best) * (1 - 1e-12))
        best = max(Fraction(int(num[c]), int(den[c])) for c in cand)
        result["max_deviation"] = float(best)
    # 8-connectedness in emitted order
    if fwd.n > 1:
        same = p[1:] == p[:-1]
        cheb = np.maximum(np.abs(np.diff(fwd.i)), np.abs(np.diff(fwd.j)))
        bad = same & (cheb != 1)
        result["disconnected"] = int(np.unique(p[1:][bad]).shape[0])
    # endpoints
    e0 = (fwd.i == segs.i0[p]) & (fwd.j == segs.j0[p])
    e1 = (fwd.i == segs.i1[p]) & (fwd.j == segs.j1[p])
    has0 = np.bincount(p[e0], minlength=n) > 0
    has1 = np.bincount(p[e1], minlength=n) > 0
    result["endpoints_missing"] = int((~(has0 & has1)).sum())
    # reversal symmetry: rows (prim, i, j) present in exactly one of the two sets
    a = _unique_rows(fwd.prim, fwd.i, fwd.j)
    b = _unique_rows(rev.prim, rev.i, rev.j)
    rows = np.concatenate([a, b], axis=1)
    if rows.shape[1]:
        order = np.lexsort(rows[::-1])
        rows = rows[:, order]
        start = np.ones(rows.shape[1], dtype=bool)
        start[1:] = (rows[:, 1:] != rows[:, :-1]).any(axis=0)
        group = np.cumsum(start) - 1
        single = np.bincount(group) == 1
        result["asymmetric"] = int(np.unique(rows[0, start][single]).shape[0])
    return result


def _unique_rows(*cols) -> np.ndarray:
    """The distinct rows of the columns, as a (len(cols), K) int64 array, sorted."""
    rows = np.stack(cols)
    if rows.shape[1] == 0:
        return rows
    rows = rows[:, np.lexsort(rows[::-1])]
    keep = np.ones(rows.shape[1], dtype=bool)
    keep[1:] = (rows[:, 1:] != rows[:, :-1]).any(axis=0)
    return rows[:, keep]


def exact_wu(segment) -> dict[tuple[int, int], Fraction]:
    """Wu's coverage of one segment (i0, j0, i1, j1) in rationals:
    {(i, j): coverage}, in order p0 -> p1 and floor(y) before floor(y) + 1
    within a column; zero coverage is not listed.  A zero-length segment
    gives ``{(i0, j0): 1}``."""
    i0, j0, i1, j1 = (int(v) for v in segment)
    xm = is_x_major(i0, j0, i1, j1)
    m0, n0, dm, dn = (i0, j0, i1 - i0, j1 - j0) if xm else (j0, i0, j1 - j0, i1 - i0)
    big_a = abs(dm)
    if big_a == 0:
        return {(i0, j0): Fraction(1)}
    s = 1 if dm > 0 else -1
    out = {}
    for t in range(big_a + 1):
        y = n0 + Fraction(dn * t, big_a)
        fl = math.floor(y)
        frac = y - fl
        for minor, c in ((fl, 1 - frac), (fl + 1, frac)):
            if c:
                key = (m0 + s * t, minor) if xm else (minor, m0 + s * t)
                out[key] = out.get(key, 0) + c
    return out


def score_aa(impl, segments) -> dict:
    """Score an antialiased line variant (or implementation) against :func:`exact_wu`.

    Keys: ``segments``, ``max_coverage_error``, ``rmse_coverage``,
    ``pixels_differing`` (module docstring).  An empty batch scores zeros.
    """
    impl = _impl(impl)
    segs = _segments(segments)
    f = rasterize(impl, segs).check(segs.n)
    cov = np.ones(f.n) if f.coverage is None else f.coverage
    bounds = np.searchsorted(f.prim, np.arange(segs.n + 1))
    max_err, sq, count, differing = Fraction(0), Fraction(0), 0, 0
    for k in range(segs.n):
        exact = exact_wu(segs.as_array()[k])
        got: dict = {}
        for q in range(bounds[k], bounds[k + 1]):
            key = (int(f.i[q]), int(f.j[q]))
            got[key] = got.get(key, Fraction(0)) + Fraction(float(cov[q]))
        differing += len(set(got) ^ set(exact))
        for key in set(got) | set(exact):
            e = abs(got.get(key, Fraction(0)) - exact.get(key, Fraction(0)))
            max_err = max(max_err, e)
            sq += e * e
            count += 1
    return dict(segments=segs.n, max_coverage_error=float(max_err),
                rmse_coverage=math.sqrt(float(sq / count)) if count else 0.0,
                pixels_differing=differing)
