"""Tests of stage ``clip`` over every registered variant.

Tolerance decisions (see workbench.exact.clip.expected_decisions):

* Accept / reject must equal the exact (rational) clip except for
  near-degenerate segments: delta = 64 ulp of M (64 * 2**-52 * M, M the
  largest coordinate magnitude involved).  A segment that the exact clip
  accepts against the window shrunk by delta must be accepted; one that it
  rejects against the window grown by delta must be rejected; in between
  (touching within delta, e.g. through a corner with an inexact
  parameter) either answer is allowed.  Float algorithms carry a few ulp
  of M of rounding in their decision quantities, so this is what they can
  guarantee, with a wide safety factor.
* An accepted t0 must lie in [t0(grown), t0(shrunk)] and t1 in
  [t1(shrunk), t1(grown)]: the float result is the exact clip of a window
  perturbed by at most delta (backward stability); the endpoint must lie
  within |P(t0 shrunk) - P(t0 grown)| + delta of the exact endpoint.  For a
  well-conditioned crossing that is a few ulp; for grazing segments (slope
  1e-12) it is as large as the problem's conditioning makes it.
* Numba backends equal their algorithm's reference bit for bit.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from workbench.testing.properties import homogeneous_segments, windows_and_segments  # noqa: E402
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.exact.clip import (EPS, exact_clip_homogeneous, exact_clip_window, expected_decisions,
                                  score, segment_scale)
from workbench.registry import get_registry
from workbench.stages.clip import ClipResult, Window, clip_homogeneous, clip_window
from workbench.workloads import random_clip_segments, random_homogeneous_segments

REG = get_registry()
VARIANTS = [pytest.param(v, id=v.id, marks=() if v.available else pytest.mark.skip(reason=v.unavailable_reason))
            for v in REG.variants(stage="clip")]
BACKENDS = [pytest.param(v, id=v.id, marks=() if v.available else pytest.mark.skip(reason=v.unavailable_reason))
            for v in REG.variants(stage="clip") if v.backend != "reference"
            and f"clip/{v.algorithm}@reference" in {r.id for r in REG.variants(stage="clip")}]
ULPS = 64
INF = float("inf")


# --------------------------------------------------------------------------- strategies
# The strategies are public in workbench.testing.properties (the conformance suite).


def _f(v):
    return Fraction(float(v))


def _dist(a, b):
    return max(abs(_f(x) - y) for x, y in zip(a, b))


def assert_matches_exact(res: ClipResult, p0, p1, window=None, label=""):
    """Assert the tolerance rules of the module docstring; return per-segment
    endpoint tolerances (None where undecided or rejected)."""
    decisions, grown, shrunk = expected_decisions(p0, p1, window, ULPS)
    scale = segment_scale(p0, p1, window)
    slack = Fraction(2) ** -50
    tols = []
    for i, want in enumerate(decisions):
        ctx = f"{label} segment {i}: p0={p0[i].tolist()} p1={p1[i].tolist()} window={window}"
        got = bool(res.accepted[i])
        if want is not None:
            assert got == want, f"{ctx}: accepted={got}, exact (with {ULPS} ulp margin) says {want}"
        tols.append(None)
        if not (got and grown[i].accepted and shrunk[i].accepted):
            continue
        g, s = grown[i], shrunk[i]
        t0, t1 = _f(res.t0[i]), _f(res.t1[i])
        if not g.zero_length:
            assert g.t0 - slack <= t0 <= s.t0 + slack, f"{ctx}: t0={float(t0)!r} outside [{float(g.t0)}, {float(s.t0)}]"
            assert s.t1 - slack <= t1 <= g.t1 + slack, f"{ctx}: t1={float(t1)!r} outside [{float(s.t1)}, {float(g.t1)}]"
        exact = (exact_clip_window(p0[i:i + 1], p1[i:i + 1], window) if window is not None
                 else exact_clip_homogeneous(p0[i:i + 1], p1[i:i + 1]))[0]
        delta = ULPS * EPS * Fraction(float(scale[i]))
        tol = []
        for name, q, e, a, b in (("p0", res.p0[i], exact.p0, g.p0, s.p0), ("p1", res.p1[i], exact.p1, g.p1, s.p1)):
            t = max(abs(x - y) for x, y in zip(a, b)) + delta
            err = _dist(q, e)
            assert err <= t, f"{ctx}: {name}={q.tolist()}, exact {[float(c) for c in e]}, error {float(err)} > {float(t)}"
            tol.append(t)
        tols[-1] = max(tol)
    return decisions, tols


def run2(variant, p0, p1, window):
    res = clip_window(variant.implementation(), p0, p1, window)
    return res.check(len(p0), 2)


def run4(variant, p0, p1):
    res = clip_homogeneous(variant.implementation(), p0, p1)
    return res.check(len(p0), 4)


def bits_equal(a: ClipResult, b: ClipResult) -> bool:
    return (np.array_equal(a.accepted, b.accepted)
            and all(np.array_equal(getattr(a, f).view(np.int64), getattr(b, f).view(np.int64))
                    for f in ("p0", "p1", "t0", "t1")))


# --------------------------------------------------------------------------- properties
@pytest.mark.parametrize("variant", VARIANTS)
@given(case=windows_and_segments())
def test_window_agrees_with_exact(variant, case):
    window, p0, p1 = case
    assert_matches_exact(run2(variant, p0, p1, window), p0, p1, window, variant.id)


@pytest.mark.parametrize("variant", VARIANTS)
@given(case=homogeneous_segments())
def test_homogeneous_agrees_with_exact(variant, case):
    p0, p1 = case
    res = run4(variant, p0, p1)
    assert_matches_exact(res, p0, p1, None, variant.id)
    assert (res.p0[res.accepted, 3] >= 0).all() and (res.p1[res.accepted, 3] >= 0).all()


@pytest.mark.parametrize("variant", VARIANTS)
@given(case=windows_and_segments(), h=homogeneous_segments())
def test_variants_agree_with_the_stage_reference(variant, case, h):
    ref = REG.get(REG.stage("clip").reference)
    window, p0, p1 = case
    for a, b, args, win in ((run2(variant, p0, p1, window), run2(ref, p0, p1, window), (p0, p1), window),
                            (run4(variant, *h), run4(ref, *h), h, None)):
        decisions, tols = assert_matches_exact(b, *args, win, ref.id)
        for i, d in enumerate(decisions):
            if d is not None:
                assert a.accepted[i] == b.accepted[i], f"{variant.id} vs {ref.id}: segment {args[0][i]}->{args[1][i]}"
            if tols[i] is not None and a.accepted[i]:
                err = max(_dist(a.p0[i], [_f(c) for c in b.p0[i]]), _dist(a.p1[i], [_f(c) for c in b.p1[i]]))
                assert err <= 2 * tols[i], f"{variant.id} vs {ref.id}: segment {args[0][i]}->{args[1][i]}"


@pytest.mark.parametrize("variant", VARIANTS)
@given(case=windows_and_segments(), h=homogeneous_segments())
def test_clipping_twice_changes_nothing(variant, case, h):
    window, p0, p1 = case
    r = run2(variant, p0, p1, window)
    a, b = r.p0[r.accepted], r.p1[r.accepted]
    again = run2(variant, a, b, window)
    m = segment_scale(a, b, window)[:, None] if len(a) else 0.0
    assert again.accepted.all(), f"re-clipping {a[~again.accepted]}->{b[~again.accepted]} rejected ({window})"
    assert (np.abs(again.p0 - a) <= 4 * EPS * m).all() and (np.abs(again.p1 - b) <= 4 * EPS * m).all()
    r4 = run4(variant, *h)
    a, b = r4.p0[r4.accepted], r4.p1[r4.accepted]
    again = run4(variant, a, b)
    m = segment_scale(a, b)[:, None] if len(a) else 0.0
    assert again.accepted.all(), f"re-clipping homogeneous {a[~again.accepted]}->{b[~again.accepted]} rejected"
    assert (np.abs(again.p0 - a) <= 4 * EPS * m).all() and (np.abs(again.p1 - b) <= 4 * EPS * m).all()


@pytest.mark.parametrize("variant", VARIANTS)
@given(case=windows_and_segments(grid=True), kx=st.integers(-1000, 1000), ky=st.integers(-1000, 1000))
def test_translation_gives_translated_results(variant, case, kx, ky):
    window, p0, p1 = case  # multiples of 1/8 below 2**6: translation by integers is exact
    k = np.array([kx, ky], dtype=float)
    moved = Window(window.xmin + kx, window.ymin + ky, window.xmax + kx, window.ymax + ky)
    q0, q1 = p0 + k, p1 + k
    assert np.array_equal(q0 - k, p0) and np.array_equal(q1 - k, p1)
    a = run2(variant, p0, p1, window)
    b = run2(variant, q0, q1, moved)
    da, ta = assert_matches_exact(a, p0, p1, window)
    db, tb = assert_matches_exact(b, q0, q1, moved)
    for i in range(len(p0)):
        if da[i] is not None and db[i] is not None:
            assert a.accepted[i] == b.accepted[i]
        if ta[i] is not None and tb[i] is not None and a.accepted[i] and b.accepted[i]:
            tol = float(ta[i] + tb[i])
            assert np.abs(b.p0[i] - k - a.p0[i]).max() <= tol and np.abs(b.p1[i] - k - a.p1[i]).max() <= tol, \
                f"segment {p0[i]}->{p1[i]} moved by {k}: {a.p0[i]}->{a.p1[i]} vs {b.p0[i] - k}->{b.p1[i] - k}"


@pytest.mark.parametrize("variant", BACKENDS)
@given(case=windows_and_segments(max_n=30), h=homogeneous_segments(max_n=30))
def test_backend_equals_its_reference_bit_for_bit(variant, case, h):
    ref = REG.get(f"clip/{variant.algorithm}@reference")
    window, p0, p1 = case
    assert bits_equal(run2(variant, p0, p1, window), run2(ref, p0, p1, window))
    assert bits_equal(run4(variant, *h), run4(ref, *h))


@pytest.mark.parametrize("variant", BACKENDS)
def test_backend_equals_its_reference_on_workloads(variant):
    ref = REG.get(f"clip/{variant.algorithm}@reference")
    p0, p1 = random_clip_segments(20_000, seed=5)
    assert bits_equal(run2(variant, p0, p1, (256, 256, 768, 768)), run2(ref, p0, p1, (256, 256, 768, 768)))
    h0, h1 = random_homogeneous_segments(20_000, seed=5)
    assert bits_equal(run4(variant, h0, h1), run4(ref, h0, h1))
    p0, p1 = HARD2  # the named hard cases too
    assert bits_equal(run2(variant, p0, p1, HARD_WINDOW), run2(ref, p0, p1, HARD_WINDOW))
    # a coarse grid with signed zeros, ties, zero-width and subnormal-width windows
    rng = np.random.default_rng(0)
    vals = np.array([-0.0, 0.0, 1.0, -1.0, 2.0, 0.5, 3.0, np.nextafter(2.0, 3), 5e-324, -2.0, 1e-300, 4.0])
    for win in [(0, 0, 2, 2), (-0.0, 0.0, 0.0, 2.0), (1, 1, 1, 1), (0.5, -1, 3, 4), (0, 0, 5e-324, 2)]:
        p0, p1 = rng.choice(vals, (5000, 2)), rng.choice(vals, (5000, 2))
        assert bits_equal(run2(variant, p0, p1, win), run2(ref, p0, p1, win)), win
    h0, h1 = rng.choice(vals, (5000, 4)), rng.choice(vals, (5000, 4))
    assert bits_equal(run4(variant, h0, h1), run4(ref, h0, h1))


# --------------------------------------------------------------------------- named hard cases
HARD_WINDOW = Window(0.0, 0.0, 10.0, 8.0)
_up = np.nextafter(8.0, INF)
_left = np.nextafter(0.0, -INF)
HARD_CASES = {
    # name: (p0, p1, accepted, exact endpoints or None)
    "corner_to_corner": ((0, 0), (10, 8), True, ((0, 0), (10, 8))),
    "endpoint_on_edge_inside": ((5, 8), (5, 4), True, ((5, 8), (5, 4))),
    "endpoint_on_corner_outward": ((10, 8), (20, 18), True, ((10, 8), (10, 8))),
    "through_corner_touching": ((-1, 7), (1, 9), True, ((0, 8), (0, 8))),
    "along_bottom_edge": ((-5, 0), (15, 0), True, ((0, 0), (10, 0))),
    "along_left_edge_reversed": ((0, 20), (0, -20), True, ((0, 8), (0, 0))),
    "parallel_1ulp_above_top": ((-5, _up), (15, _up), False, None),
    "parallel_1ulp_left_of_left": ((_left, -3), (_left, 30), False, None),
    "on_top_edge_exactly": ((-5, 8.0), (15, 8.0), True, ((0, 8), (10, 8))),
    "zero_length_inside": ((3, 3), (3, 3), True, ((3, 3), (3, 3))),
    "zero_length_on_corner": ((10, 0), (10, 0), True, ((10, 0), (10, 0))),
    "zero_length_outside_1ulp": ((_left, 3), (_left, 3), False, None),
    "huge_1e15_crossing": ((-1e15, 4), (1e15, 4), True, ((0, 4), (10, 4))),
    "huge_1e15_diagonal": ((-1e15, -1e15), (1e15, 1e15), True, None),
    "huge_1e15_outside": ((-1e15, 9), (1e15, 9), False, None),
    "huge_1e300_crossing": ((-1e300, 4), (1e300, 4), True, ((0, 4), (10, 4))),
    "huge_1e300_outside": ((-1e300, -1e300), (1e300, -1e300 * 0.5), False, None),
    "huge_1e300_diagonal": ((-1e300, -1e300 * 0.8), (1e300, 1e300 * 0.8), True, None),
    "slope_1e-12_crossing": ((-100, 4), (100, 4 + 2e-10), True, None),
    "slope_1e-12_grazing_outside": ((-100, 8 + 1e-9), (100, 8 + 1e-9 + 2e-10), False, None),
    "slope_1e-12_entering_top": ((-1000, 8 + 1e-9), (1000, 8 - 1e-9), True, None),
}
HARD2 = (np.array([c[0] for c in HARD_CASES.values()], dtype=float),
         np.array([c[1] for c in HARD_CASES.values()], dtype=float))


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("name", list(HARD_CASES))
def test_hard_case(variant, name):
    a, b, accepted, ends = HARD_CASES[name]
    p0, p1 = np.array([a], dtype=float), np.array([b], dtype=float)
    res = run2(variant, p0, p1, HARD_WINDOW)
    assert bool(res.accepted[0]) == accepted
    assert exact_clip_window(p0, p1, HARD_WINDOW)[0].accepted == accepted  # the case is what its name says
    if accepted:
        assert np.isfinite(res.p0).all() and np.isfinite(res.p1).all()
        assert_matches_exact(res, p0, p1, HARD_WINDOW, name)
    if ends is not None:
        assert np.array_equal(res.p0[0], ends[0]) and np.array_equal(res.p1[0], ends[1]), (res.p0, res.p1)


@pytest.mark.parametrize("variant", VARIANTS)
def test_zero_width_window(variant):
    win = Window(2.0, 0.0, 2.0, 8.0)
    p0 = np.array([[2.0, -1.0], [0.0, 0.0], [0.0, 4.0], [2.5, 1.0], [0.0, 2.0]])
    p1 = np.array([[2.0, 9.0], [4.0, 8.0], [1.0, 4.0], [2.5, 5.0], [4.0, 2.0]])
    res = run2(variant, p0, p1, win)
    assert res.accepted.tolist() == [True, True, False, False, True]
    assert np.array_equal(res.p0[0], [2, 0]) and np.array_equal(res.p1[0], [2, 8])
    assert np.array_equal(res.p0[1], [2, 4]) and np.array_equal(res.p1[1], [2, 4]) and res.t0[1] == res.t1[1] == 0.5
    point = Window(1.0, 1.0, 1.0, 1.0)
    res = run2(variant, [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0]], [[2.0, 2.0], [2.0, 1.5], [1.0, 1.0]], point)
    assert res.accepted.tolist() == [True, False, True]
    assert np.array_equal(res.p0[0], [1, 1]) and np.array_equal(res.p1[0], [1, 1])
    s = score(variant, [[0.0, 0.0]], [[2.0, 2.0]], point)
    assert s["endpoint_error_units"] == "absolute" and s["max_endpoint_error"] <= s["endpoint_tolerance"]


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("bad, argument", [
    (([[np.nan, 0.0]], [[1.0, 1.0]]), "segments.p0"),
    (([[0.0, 0.0]], [[1.0, np.inf]]), "segments.p1"),
    (([[-1e308, 0.0]], [[1e308, 0.0]]), "segments"),
    (([[0.0, 0.0, 0.0]], [[1.0, 1.0, 1.0]]), "segments.p0"),
    (([0.0, 0.0], [1.0, 1.0]), "segments.p0"),
    (([[0.0, 0.0]], [[1.0, 1.0], [2.0, 2.0]]), "segments"),
    (([["a", "b"]], [[1.0, 1.0]]), "segments.p0"),
    (([[True, False]], [[1.0, 1.0]]), "segments.p0"),
    (([[0.0, 0.0]], [[1, 2 + 3j]]), "segments.p1"),
])
def test_bad_segments_raise_input_error(variant, bad, argument):
    with pytest.raises(InputError) as info:
        clip_window(variant.implementation(), *bad, HARD_WINDOW)
    assert info.value.argument == argument


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("window", [(10, 0, 0, 8), (0, 8, 10, 0), (0, 0, np.nan, 8), (0, 0, 10), "abcd", (0, 0, np.inf, 1)])
def test_bad_window_raises_input_error(variant, window):
    with pytest.raises(InputError) as info:
        clip_window(variant.implementation(), [[0.0, 0.0]], [[1.0, 1.0]], window)
    assert info.value.argument == "window"


@pytest.mark.parametrize("variant", VARIANTS)
def test_bad_homogeneous_input(variant):
    impl = variant.implementation()
    with pytest.raises(InputError, match="shape"):
        clip_homogeneous(impl, [[0.0, 0.0]], [[1.0, 1.0]])
    with pytest.raises(InputError) as info:
        clip_homogeneous(impl, [[0.0, 0.0, 0.0, np.nan]], [[1.0, 1.0, 1.0, 1.0]])
    assert info.value.argument == "segments.p0"
    with pytest.raises(InputError):
        clip_homogeneous(impl, [[0.0, 0.0, 0.0, -1e308]], [[0.0, 0.0, 0.0, 1e308]])


HARD4 = {
    "w_1e-300_inside": ((0, 0, 0, 1e-300), (0.5, 0, 0, 1), True),
    "w_1e-300_to_behind": ((0, 0, 0, 1e-300), (0, 0, 0, -1), True),
    "tiny_all_1e-300": ((1e-300, -1e-300, 0, 2e-300), (3e-300, 0, 0, 1e-300), True),
    "tiny_1e-300_outside": ((3e-300, 0, 0, 2e-300), (2e-300, 5e-300, 0, 1e-300), False),
    "through_apex_into_volume": ((-1, -1, 0, -2), (1, 1, 0, 2), True),
    "through_apex_only": ((-3, 0, 0, -1), (3, 0, 0, 1), False),
    "on_w0_plane_through_apex": ((1, 0, 0, 0), (-1, 0, 0, 0), False),
    "from_apex_outward_on_w0": ((0, 0, 0, 0), (1, 0, 0, 0), False),
    "from_apex_into_volume": ((0, 0, 0, 0), (0, 0, 0, 1), True),
    "on_w0_plane_off_apex": ((1, 1, 0, 0), (2, 3, 0, 0), False),
    "zero_length_apex": ((0, 0, 0, 0), (0, 0, 0, 0), False),
    "huge_above_2_1021_inside": ((8e307, 0, 0, 1e308), (-8e307, 0, 0, 1e308), True),
    "huge_1e300_crossing_w0": ((0, 0, 0, -1e300), (0, 1e300, 0, 2e300), True),
    "edge_of_volume": ((1, 1, 1, 1), (1, -1, 1, 1), True),
    "1ulp_outside_plane": ((float(np.nextafter(1.0, INF)), 0, 0, 1), (float(np.nextafter(1.0, INF)), 1, 0, 1), False),
}


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("name", list(HARD4))
def test_hard_homogeneous_case(variant, name):
    a, b, accepted = HARD4[name]
    p0, p1 = np.array([a], dtype=float), np.array([b], dtype=float)
    assert exact_clip_homogeneous(p0, p1)[0].accepted == accepted
    res = run4(variant, p0, p1)
    assert bool(res.accepted[0]) == accepted
    if accepted:
        assert np.isfinite(res.p0).all() and np.isfinite(res.p1).all()
        assert_matches_exact(res, p0, p1, None, name)


# --------------------------------------------------------------------------- metrics and checks
@pytest.mark.parametrize("variant", VARIANTS)
def test_score_on_workloads(variant):
    p0, p1 = random_clip_segments(300, seed=2)
    s = score(variant, p0, p1, (256, 256, 768, 768))
    assert s["segments"] == 300 and s["accept_disagreements"] == 0
    assert s["max_endpoint_error"] < 1e-14 and s["max_t_error"] < 1e-14
    h0, h1 = random_homogeneous_segments(300, seed=2)
    s4 = score(variant.implementation(), h0, h1)
    assert s4["accept_disagreements"] == 0 and s4["max_endpoint_error"] < 1e-13
    assert s4["endpoint_error_units"] == "NDC / 2"


def test_score_sees_a_bad_clipper():
    class Sloppy:  # accepts everything unchanged
        def clip_window(self, p0, p1, window):
            n = len(p0)
            return ClipResult(np.ones(n, dtype=bool), p0.copy(), p1.copy(), np.zeros(n), np.ones(n))

    p0, p1 = random_clip_segments(100, seed=1)
    s = score(Sloppy(), p0, p1, (256, 256, 768, 768))
    assert s["accept_disagreements"] > 0 and s["max_endpoint_error"] > 0.1


def test_contract_checks_catch_broken_clippers():
    """The contract checks can fail: an open-window clipper (drops touching
    segments) and one that reverses direction are caught."""
    from workbench.testing import checks_for

    lb = REG.get("clip/liang_barsky@reference")
    good = lb.implementation()

    class Open:
        def clip_window(self, p0, p1, window):
            r = good.clip_window(p0, p1, window)
            point = r.accepted & (r.t0 == r.t1)
            r.accepted[point] = False
            for a in (r.p0, r.p1):
                a[point] = np.nan
            r.t0[point] = r.t1[point] = np.nan
            return r

        def clip_homogeneous(self, p0, p1):
            return good.clip_homogeneous(p0, p1)

    class Reversed(Open):
        def clip_window(self, p0, p1, window):
            r = good.clip_window(p0, p1, window)
            return ClipResult(r.accepted, r.p1, r.p0, r.t0, r.t1)

    class Fake:
        def __init__(self, impl):
            self.impl, self.stage, self.id = impl, "clip", "clip/fake@test"

        def implementation(self):
            return self.impl

    for impl, must_fail in ((Open(), "check_touching_corner_accepted_as_point"),
                            (Reversed(), "check_direction_kept")):
        failed = []
        for chk in checks_for(lb):
            try:
                chk(Fake(impl))
            except AssertionError:
                failed.append(chk.__name__)
        assert must_fail in failed, (type(impl).__name__, failed)
