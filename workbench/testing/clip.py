"""Contract checks for stage ``clip`` (workbench.stages.clip; docs/conventions.md "Clipping").

Each check calls the variant through the stage's boundary functions
(:func:`workbench.stages.clip.clip_window` / ``clip_homogeneous``), so
validation is part of what is checked, and raises ``AssertionError`` with
the failing input.  Inputs are small integers or dyadic fractions, chosen
so that the exact answer is representable and every intermediate of a
careful float algorithm is exact or nearly so.

Tolerance: endpoints must lie within ``TOL_ULPS`` = 64 ulp of the largest
coordinate involved (64 * 2**-52 * M, absolute) of the exact result, and
t0 / t1 within 64 * 2**-52 of it; decisions (accept / reject) and the
touching cases must be exact.  Idempotence allows 4 ulp of M.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import InputError
from ..registry import Variant
from ..stages.clip import Window, clip_homogeneous, clip_window
from ..exact.clip import exact_clip_homogeneous, exact_clip_window, segment_scale
from . import contract

TOL_ULPS = 64
EPS = 2.0 ** -52
WIN = Window(0.0, 0.0, 10.0, 8.0)


def _impl(variant: Variant):
    return variant.implementation()


def _arr(rows, dim):
    return np.asarray(rows, dtype=np.float64).reshape(-1, dim)


def _clip2(variant, p0, p1, window=WIN):
    p0, p1 = _arr(p0, 2), _arr(p1, 2)
    res = clip_window(_impl(variant), p0, p1, window)
    _wellformed(res, p0.shape[0], 2, f"clip_window(p0={p0.tolist()}, p1={p1.tolist()}, window={window})")
    return p0, p1, res


def _clip4(variant, p0, p1):
    p0, p1 = _arr(p0, 4), _arr(p1, 4)
    res = clip_homogeneous(_impl(variant), p0, p1)
    _wellformed(res, p0.shape[0], 4, f"clip_homogeneous(p0={p0.tolist()}, p1={p1.tolist()})")
    return p0, p1, res


def _wellformed(res, n, dim, where):
    try:
        res.check(n, dim)
    except InputError as exc:
        raise AssertionError(f"{where}: malformed ClipResult: {exc}") from None


def _compare_exact(p0, p1, res, window=None, where=""):
    """Decisions exact; endpoints and t within the stated tolerance."""
    exact = exact_clip_window(p0, p1, window) if window is not None else exact_clip_homogeneous(p0, p1)
    scale = segment_scale(p0, p1, window)
    for i, e in enumerate(exact):
        ctx = f"{where} segment {i}: p0={p0[i].tolist()} p1={p1[i].tolist()}"
        assert bool(res.accepted[i]) == e.accepted, \
            f"{ctx}: accepted={bool(res.accepted[i])}, exact says {e.accepted}"
        if not e.accepted:
            continue
        tol = TOL_ULPS * EPS * max(scale[i], 1.0 if window is None else 0.0)
        for name, got, want in (("p0", res.p0[i], e.p0), ("p1", res.p1[i], e.p1)):
            err = max(abs(Fraction(float(g)) - w) for g, w in zip(got, want))
            assert err <= tol, f"{ctx}: {name}={got.tolist()}, exact {[float(w) for w in want]} (tolerance {tol:g})"
        if not e.zero_length:
            for name, got, want in (("t0", res.t0[i], e.t0), ("t1", res.t1[i], e.t1)):
                assert abs(Fraction(float(got)) - want) <= TOL_ULPS * EPS, \
                    f"{ctx}: {name}={float(got)!r}, exact {float(want)!r}"
    return exact


@contract("clip")
def check_result_well_formed(variant: Variant):
    """Random crossing / inside / outside segments give a valid ClipResult (2D and 4D)."""
    rng = np.random.default_rng(7)
    p0, p1 = rng.uniform(-5, 15, (200, 2)), rng.uniform(-5, 15, (200, 2))
    _, _, res = _clip2(variant, p0, p1)
    assert res.accepted.any() and not res.accepted.all(), "random batch: expected a mix of accepted and rejected"
    h0, h1 = rng.uniform(-2, 2, (200, 4)), rng.uniform(-2, 2, (200, 4))
    _clip4(variant, h0, h1)


@contract("clip")
def check_trivially_inside_unchanged(variant: Variant):
    """Segments inside the window (boundary included) come back bit for bit, t0 = 0, t1 = 1."""
    p0 = [[1.0, 1.0], [0.0, 0.0], [10.0, 8.0], [3.3, 7.9], [0.0, 4.0]]
    p1 = [[9.0, 7.0], [10.0, 8.0], [0.0, 0.0], [0.1, 0.2], [0.0, 6.0]]
    p0, p1, res = _clip2(variant, p0, p1)
    where = f"inside segments p0={p0.tolist()} p1={p1.tolist()}"
    assert res.accepted.all(), f"{where}: accepted={res.accepted.tolist()}"
    assert (res.t0 == 0).all() and (res.t1 == 1).all(), f"{where}: t0={res.t0.tolist()} t1={res.t1.tolist()}"
    assert np.array_equal(res.p0, p0) and np.array_equal(res.p1, p1), \
        f"{where}: changed to p0={res.p0.tolist()} p1={res.p1.tolist()}"
    h0 = [[0.5, -0.5, 0.25, 1.0], [-1.0, 1.0, 1.0, 1.0]]
    h1 = [[0.0, 0.0, 0.0, 2.0], [3.0, -3.0, 3.0, 3.0]]
    h0, h1, r4 = _clip4(variant, h0, h1)
    assert r4.accepted.all() and np.array_equal(r4.p0, h0) and np.array_equal(r4.p1, h1) \
        and (r4.t0 == 0).all() and (r4.t1 == 1).all(), \
        f"inside homogeneous segments p0={h0.tolist()} p1={h1.tolist()}: got {r4}"


@contract("clip")
def check_trivially_outside_rejected(variant: Variant):
    """Segments wholly beyond one edge, and ones crossing two outside regions without
    entering (Cohen-Sutherland's non-trivial reject), are rejected with NaN rows."""
    p0 = [[-3.0, 1.0], [1.0, 9.0], [11.0, -1.0], [-1.0, 5.0], [9.5, 9.0], [-1.0, 0.5]]
    p1 = [[-1.0, 7.0], [9.0, 12.0], [20.0, 4.0], [-1.0, -5.0], [12.0, 6.5], [0.5, -1.0]]
    p0, p1, res = _clip2(variant, p0, p1)
    assert not res.accepted.any(), f"outside segments p0={p0.tolist()} p1={p1.tolist()}: accepted={res.accepted.tolist()}"
    assert np.isnan(res.p0).all() and np.isnan(res.p1).all() and np.isnan(res.t0).all() and np.isnan(res.t1).all(), \
        f"outside segments: rejected rows must be NaN, got {res}"


@contract("clip")
def check_crossing_clipped_onto_boundary(variant: Variant):
    """Crossing segments end on the boundary, within the stated tolerance of the exact clip."""
    p0 = [[-5.0, 4.0], [5.0, -4.0], [-2.0, -2.0], [2.0, 12.0], [-10.0, 3.0], [5.0, 4.0], [0.1, -1.0]]
    p1 = [[15.0, 4.0], [5.0, 12.0], [12.0, 12.0], [12.0, -4.0], [20.0, 3.5], [30.0, 20.0], [9.7, 8.3]]
    p0, p1, res = _clip2(variant, p0, p1)
    _compare_exact(p0, p1, res, WIN, "crossing")
    on_edge = lambda x, y: abs(x) <= 1e-13 or abs(x - 10) <= 1e-13 or abs(y) <= 1e-13 or abs(y - 8) <= 1e-13
    for i in range(5):
        for q in (res.p0[i], res.p1[i]):
            assert on_edge(*q), f"crossing segment {p0[i].tolist()}->{p1[i].tolist()}: end {q.tolist()} not on the boundary"


@contract("clip")
def check_direction_kept(variant: Variant):
    """A clipped segment runs the same way as the input: t0 <= t1 and p1' - p0' parallel to p1 - p0."""
    rng = np.random.default_rng(11)
    p0, p1 = rng.uniform(-10, 20, (300, 2)), rng.uniform(-10, 20, (300, 2))
    p0 = np.concatenate([p0, p1])  # both orientations of every segment
    p1 = np.concatenate([p1, p0[:300]])
    p0, p1, res = _clip2(variant, p0, p1)
    acc = res.accepted
    dot = ((res.p1 - res.p0) * (p1 - p0)).sum(axis=1)
    bad = np.flatnonzero(acc & ((res.t0 > res.t1) | (dot < 0)))
    assert bad.size == 0, f"direction reversed for p0={p0[bad[0]].tolist()} p1={p1[bad[0]].tolist()}: {res.p0[bad[0]]} -> {res.p1[bad[0]]}"
    n = 300
    assert np.array_equal(acc[:n], acc[n:]), "p0->p1 and p1->p0 decided differently"
    a, b = res.p0[:n][acc[:n]], res.p1[n:][acc[n:]]
    tol = TOL_ULPS * EPS * 20
    assert np.allclose(a, b, atol=tol, rtol=0), "reversed segment does not give the same clipped segment, reversed"


@contract("clip")
def check_touching_corner_accepted_as_point(variant: Variant):
    """A segment touching the window only at a corner is accepted as that point (t0 == t1);
    touching an edge at one point too."""
    p0 = [[-1.0, 1.0], [9.0, -1.0], [12.0, 6.0], [-2.0, 6.0], [4.0, 12.0], [10.0, 8.0], [-3.0, 5.0]]
    p1 = [[1.0, -1.0], [11.0, 1.0], [8.0, 10.0], [2.0, 10.0], [4.0, 8.0], [12.0, 10.0], [0.0, 5.0]]
    p0, p1, res = _clip2(variant, p0, p1)
    exact = _compare_exact(p0, p1, res, WIN, "touching")
    for i, e in enumerate(exact):
        assert e.accepted and e.t0 == e.t1  # the inputs are chosen so
        assert res.t0[i] == res.t1[i] and np.array_equal(res.p0[i], res.p1[i]), \
            f"touching segment {p0[i].tolist()}->{p1[i].tolist()}: expected a point, got {res.p0[i]} -> {res.p1[i]}"
        assert np.array_equal(res.p0[i], [float(c) for c in e.p0]), \
            f"touching segment {p0[i].tolist()}->{p1[i].tolist()}: point {res.p0[i]}, exact {[float(c) for c in e.p0]}"


@contract("clip")
def check_along_edge_accepted(variant: Variant):
    """Segments lying on an edge line are accepted (clipped to the edge's extent)."""
    p0 = [[-5.0, 0.0], [10.0, -3.0], [2.0, 8.0], [0.0, 1.0], [-5.0, 8.0]]
    p1 = [[15.0, 0.0], [10.0, 20.0], [7.0, 8.0], [0.0, 1.0], [0.0, 8.0]]
    p0, p1, res = _clip2(variant, p0, p1)
    _compare_exact(p0, p1, res, WIN, "along an edge")


@contract("clip")
def check_zero_length(variant: Variant):
    """Zero-length segments are accepted (unchanged) iff their point is inside, boundary included."""
    pts = [[5.0, 5.0], [0.0, 0.0], [10.0, 3.0], [-1e-300, 4.0], [10.000000000000002, 4.0], [3.0, 9.0]]
    inside = [True, True, True, False, False, False]
    p, _, res = _clip2(variant, pts, pts)
    assert res.accepted.tolist() == inside, f"zero-length segments at {pts}: accepted={res.accepted.tolist()}, want {inside}"
    assert np.array_equal(res.p0[:3], p[:3]) and np.array_equal(res.p1[:3], p[:3]), f"zero-length inside changed: {res}"
    h = [[0.5, 0.5, 0.5, 1.0], [2.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, -1.0]]
    h, _, r4 = _clip4(variant, h, h)
    assert r4.accepted.tolist() == [True, False, False], f"zero-length homogeneous at {h.tolist()}: {r4.accepted.tolist()}"


@contract("clip")
def check_empty_batch(variant: Variant):
    """Empty batches give empty, well-formed results."""
    _clip2(variant, np.zeros((0, 2)), np.zeros((0, 2)))
    _clip4(variant, np.zeros((0, 4)), np.zeros((0, 4)))


@contract("clip")
def check_inverted_window_error(variant: Variant):
    """An inverted window is refused with an InputError naming ``window``; bad segments name the argument."""
    for win in ((10, 0, 0, 10), (0, 5, 10, 4)):
        try:
            clip_window(_impl(variant), [[0.0, 0.0]], [[1.0, 1.0]], win)
        except InputError as exc:
            assert exc.argument == "window", f"window={win}: error names {exc.argument!r}"
        else:
            raise AssertionError(f"window={win}: inverted window accepted")
    try:
        clip_window(_impl(variant), [[np.nan, 0.0]], [[1.0, 1.0]], WIN)
    except InputError as exc:
        assert "p0" in exc.argument, f"NaN in p0: error names {exc.argument!r}"
    else:
        raise AssertionError("NaN in p0 accepted")


@contract("clip")
def check_idempotent(variant: Variant):
    """Clipping a clipped result again accepts everything and changes nothing (4 ulp of M)."""
    rng = np.random.default_rng(3)
    p0, p1 = rng.uniform(-7, 17, (300, 2)), rng.uniform(-7, 17, (300, 2))
    _, _, res = _clip2(variant, p0, p1)
    a, b = res.p0[res.accepted], res.p1[res.accepted]
    _, _, again = _clip2(variant, a, b)
    tol = 4 * EPS * 17
    bad = np.flatnonzero(~again.accepted | (np.abs(again.p0 - a).max(axis=1, initial=0) > tol)
                         | (np.abs(again.p1 - b).max(axis=1, initial=0) > tol))
    assert bad.size == 0, f"re-clipping {a[bad[0]].tolist()}->{b[bad[0]].tolist()} gave {again.p0[bad[0]]}->{again.p1[bad[0]]}"
    h0, h1 = rng.uniform(-2, 2, (300, 4)), rng.uniform(-2, 2, (300, 4))
    _, _, r4 = _clip4(variant, h0, h1)
    a, b = r4.p0[r4.accepted], r4.p1[r4.accepted]
    _, _, again = _clip4(variant, a, b)
    tol = 4 * EPS * 2
    bad = np.flatnonzero(~again.accepted | (np.abs(again.p0 - a).max(axis=1, initial=0) > tol)
                         | (np.abs(again.p1 - b).max(axis=1, initial=0) > tol))
    assert bad.size == 0, f"re-clipping homogeneous {a[bad[0]].tolist()}->{b[bad[0]].tolist()} gave {again.p0[bad[0]]}->{again.p1[bad[0]]}"


@contract("clip")
def check_homogeneous_crossing_w0(variant: Variant):
    """Segments crossing w = 0 (one end behind the eye) are clipped before division, correctly."""
    h0 = [[0.0, 0.0, 0.0, -1.0], [0.5, 0.25, 0.0, 1.0], [-3.0, 0.0, 0.0, -1.0], [0.0, 0.0, -2.0, -0.5]]
    h1 = [[0.5, 0.5, 0.5, 1.0], [2.0, 1.0, 0.0, -1.0], [3.0, 0.0, 0.0, 3.0], [0.0, 0.0, 1.0, 1.5]]
    h0, h1, res = _clip4(variant, h0, h1)
    exact = _compare_exact(h0, h1, res, None, "crossing w=0")
    assert all(e.accepted for e in exact)
    assert (res.p0[:, 3] >= 0).all() and (res.p1[:, 3] >= 0).all(), f"clipped w must be >= 0: {res}"


@contract("clip")
def check_homogeneous_behind_rejected(variant: Variant):
    """Segments entirely behind the eye (w < 0), even with |x| <= |w|, are rejected; so are
    segments outside one plane."""
    h0 = [[0.0, 0.0, 0.0, -1.0], [0.5, 0.5, 0.5, -1.0], [2.0, 0.0, 0.0, 1.0]]
    h1 = [[0.1, -0.2, 0.3, -2.0], [-0.5, 0.0, 0.1, -0.5], [3.0, 0.5, 0.0, 1.0]]
    h0, h1, res = _clip4(variant, h0, h1)
    assert not res.accepted.any(), f"behind/outside homogeneous p0={h0.tolist()} p1={h1.tolist()}: {res.accepted.tolist()}"


@contract("clip")
def check_homogeneous_apex_only_rejected(variant: Variant):
    """A segment whose clipped part is only the apex (0, 0, 0, 0) is rejected (the
    documented decision); one that passes through the apex into the volume is accepted
    with the apex as its clipped end."""
    h0 = [[-2.0, 0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 0.0], [0.0, -2.0, 0.0, -1.0], [-1.0, 0.0, 0.0, -1.0]]
    h1 = [[2.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]]
    h0, h1, res = _clip4(variant, h0, h1)
    assert res.accepted.tolist() == [False, False, False, True], \
        f"apex cases p0={h0.tolist()} p1={h1.tolist()}: accepted={res.accepted.tolist()}, want [F, F, F, T]"
    assert np.array_equal(res.p0[3], [0.0, 0.0, 0.0, 0.0]) and np.array_equal(res.p1[3], h1[3]) \
        and res.t0[3] == 0.5 and res.t1[3] == 1.0, f"through the apex: got {res.p0[3]} -> {res.p1[3]}"
