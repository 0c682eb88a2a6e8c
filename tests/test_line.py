"""Properties of every stage ``line`` variant (parametrised over the registry).

Hypothesis properties: geometry contract, exactness of ``exact``-tagged
variants, backends of one algorithm bit-identical, translation invariance,
reversal symmetry of ``symmetric``-tagged variants, float64 DDA within half
a pixel up to 2**16-pixel lines.  Named cases: ties, slope 1, axes, negative
and extreme coordinates, the fragment guard, long and nearly flat lines,
bad input, and the float32 DDA's first failure.
"""

from __future__ import annotations

import numpy as np

from workbench.testing.properties import LINE_COORD, LINE_DELTA, short_segments  # noqa: E402
import pytest
from hypothesis import given, strategies as st

from workbench.errors import InputError
from workbench.exact.line import _ideal_minor, ideal_pixels, is_x_major, score
from workbench.registry import get_registry
from workbench.stages import line as stage
from workbench.testing import line as checks

LINE = get_registry().variants(stage="line")


def _params(variants):
    return [pytest.param(v, id=v.id, marks=() if v.available else
                         (pytest.mark.skip(reason=v.unavailable_reason),)) for v in variants]


ALL = _params(LINE)
EXACT = _params([v for v in LINE if "exact" in v.tags])
SYMMETRIC = _params([v for v in LINE if "symmetric" in v.tags])
PRECISE = _params([v for v in LINE if "float32" not in v.tags])
DDA = _params([v for v in LINE if v.algorithm == "dda"])


def _pairs():
    """(reference-backend variant, other backend variant) for each algorithm."""
    out = []
    for v in LINE:
        if v.backend == "reference":
            continue
        refs = [r for r in LINE if r.algorithm == v.algorithm and r.backend == "reference"]
        if refs:
            marks = () if (v.available and refs[0].available) else (pytest.mark.skip(reason="unavailable"),)
            out.append(pytest.param(refs[0], v, id=v.id, marks=marks))
    return out


# ``short_segments`` is the public strategy of workbench.testing.properties.
coord = LINE_COORD
delta = LINE_DELTA


@st.composite
def long_segment(draw):
    """One segment of up to 2**16 major steps, any octant, |start| <= 2**16."""
    big_a = draw(st.integers(1, 2 ** 16))
    small_b = draw(st.integers(0, big_a))
    sa, sb = draw(st.sampled_from([-1, 1])), draw(st.sampled_from([-1, 1]))
    i0, j0 = draw(st.integers(-2 ** 16, 2 ** 16)), draw(st.integers(-2 ** 16, 2 ** 16))
    di, dj = sa * big_a, sb * small_b
    if draw(st.booleans()):
        di, dj = dj, di
    return np.array([[i0, j0, i0 + di, j0 + dj]], dtype=np.int64)


def _frag_list(variant, segs):
    segs = stage.Segments.from_array(segs) if not isinstance(segs, stage.Segments) else segs
    f = stage.rasterize(variant.implementation(), segs).check(segs.n)
    return f, list(zip(f.prim.tolist(), f.i.tolist(), f.j.tolist()))


# -- hypothesis properties ----------------------------------------------------------

@pytest.mark.parametrize("variant", ALL)
@given(segs=short_segments())
def test_geometry_contract(variant, segs):
    """Endpoints, one pixel per major step, p0 -> p1 order, 8-connected (all variants);
    within 0.5 of the ideal line for every variant not tagged float32."""
    checks._geometry_of(variant, segs, deviation="float32" not in variant.tags)


@pytest.mark.parametrize("variant", EXACT)
@given(segs=short_segments())
def test_exact_variants_equal_ideal_set(variant, segs):
    r = score(variant, segs)
    assert r["pixels_differing"] == 0 and r["max_deviation"] <= 0.5, (segs.tolist(), r)
    assert r["disconnected"] == r["endpoints_missing"] == 0, (segs.tolist(), r)


@pytest.mark.parametrize("reference, other", _pairs())
@given(segs=short_segments(max_n=20))
def test_backends_bit_identical(reference, other, segs):
    a = stage.rasterize(reference.implementation(), segs)
    b = stage.rasterize(other.implementation(), segs)
    for name in ("prim", "i", "j"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), (name, segs.tolist())


@pytest.mark.parametrize("variant", ALL)
@given(segs=short_segments(), shift=st.tuples(st.integers(-3000, 3000), st.integers(-3000, 3000)))
def test_translation_invariance(variant, segs, shift):
    """Translating the endpoints by an integer vector translates the pixels.  Exactly for
    ``exact`` variants; for the others up to ties, where the rounding of the accumulated
    float may go either way (both pixels admissible); for ``float32`` variants also where
    the exact minor coordinate lies within the float32 DDA's error bound of a tie
    (:func:`_float32_near_tie`: float32 spacing grows with the coordinates, so a
    translation moves the rounding, e.g. segment (0, 0) -> (73, -4) moved by (0, -2048):
    test_float32_translation_moves_a_near_tie_pixel)."""
    di, dj = shift
    moved = segs + np.array([di, dj, di, dj])
    a = stage.rasterize(variant.implementation(), segs)
    b = stage.rasterize(variant.implementation(), moved)
    assert np.array_equal(a.prim, b.prim)
    same = (a.i + di == b.i) & (a.j + dj == b.j)
    if "exact" in variant.tags:
        assert same.all(), (segs.tolist(), shift)
        return
    for q in np.flatnonzero(~same):
        seg = segs[a.prim[q]]
        ideal = ideal_pixels(*seg)
        m = a.i[q] if is_x_major(*seg) else a.j[q]
        if len(ideal[int(m)]) == 2:
            continue
        assert "float32" in variant.tags and _float32_near_tie(seg, moved[a.prim[q]], int(m)), (
            f"{variant.id}: translation by {shift} changed a non-tie pixel of segment {seg.tolist()}")


def _float32_near_tie(seg, moved, major) -> bool:
    """Whether the exact minor coordinate of ``seg`` at major coordinate ``major`` lies
    within the float32 DDA's error bound (plugins/line/dda.py: after t steps at most
    t (|m - fl(m)| + ulp(y_max) / 2) + ulp(y_max) / 2, the last term the + 0.5) of a
    half-integer, for ``seg`` or its translate ``moved`` (whichever bound is larger):
    only there can either run leave the ideal pixel."""
    i0, j0, i1, j1 = (int(v) for v in seg)
    x_major = is_x_major(i0, j0, i1, j1)
    steps, d_minor = (abs(i1 - i0), j1 - j0) if x_major else (abs(j1 - j0), i1 - i0)
    t = abs(major - (i0 if x_major else j0))
    exact = (j0 if x_major else i0) + t * d_minor / max(steps, 1)
    slope_error = abs(d_minor / max(steps, 1) - float(np.float32(d_minor) / np.float32(max(steps, 1))))

    def bound(s):
        y_max = float(max(abs(int(s[1])), abs(int(s[3])))) if x_major else float(max(abs(int(s[0])), abs(int(s[2]))))
        ulp = float(np.spacing(np.float32(y_max + 1.0)))
        return t * (slope_error + ulp / 2) + ulp / 2

    return abs(exact - np.floor(exact) - 0.5) <= max(bound(seg), bound(moved))


@pytest.mark.parametrize("variant", [v for v in ALL if "float32" in v.values[0].tags])
def test_float32_translation_moves_a_near_tie_pixel(variant):
    """The hard case hypothesis found (README's test command, 'dev' profile): the float32
    DDA is not translation-invariant.  (0, 0) -> (73, -4) moved by (0, -2048) changes the
    pixel at x = 64, whose exact y = -256/73 = -3.5068... is 0.0068 from a tie, within the
    float32 bound there: ulp(2053) = 2**-12 in float32, so 64 (|m - fl(m)| + 2**-13) + 2**-13 = 0.0079."""
    seg, shift = np.array([[0, 0, 73, -4]]), (0, -2048)
    moved = seg + np.array([shift[0], shift[1], shift[0], shift[1]])
    a = stage.rasterize(variant.implementation(), seg)
    b = stage.rasterize(variant.implementation(), moved)
    changed = np.flatnonzero((a.i + shift[0] != b.i) | (a.j + shift[1] != b.j))
    assert all(_float32_near_tie(seg[0], moved[0], int(x)) for x in a.i[changed]), a.i[changed].tolist()
    if variant.algorithm == "dda_float32":  # (another float32 method may round differently)
        assert a.i[changed].tolist() == [64], (a.i[changed].tolist(), a.j[changed].tolist(), b.j[changed].tolist())
    assert not _float32_near_tie(seg[0], moved[0], 63)  # the bound is not a blanket licence


@pytest.mark.parametrize("variant", SYMMETRIC)
@given(segs=short_segments())
def test_reversal_symmetry(variant, segs):
    """p1 -> p0 draws the same pixels, i.e. the p0 -> p1 sequence reversed."""
    f, fwd = _frag_list(variant, segs)
    r, rev = _frag_list(variant, stage.Segments.from_array(segs).reversed())
    for k in range(len(segs)):
        a = [(i, j) for p, i, j in fwd if p == k]
        b = [(i, j) for p, i, j in rev if p == k]
        assert a == b[::-1], (segs[k].tolist(), a, b)


@pytest.mark.parametrize("variant", DDA)
@given(seg=long_segment())
def test_dda_float64_within_half_pixel_up_to_2_16(variant, seg):
    """float64 DDA equals the ideal set up to ties (deviation <= 0.5) for lines up to 2**16."""
    r = score(variant, seg)
    assert r["pixels_differing"] == 0 and r["max_deviation"] <= 0.5, (seg.tolist(), r)


# -- named hard cases --------------------------------------------------------------

def test_tie_rule_bresenham():
    """(0,0)->(2,1): the tie at i=1 goes to the smaller j, both directions (Bresenham)."""
    for v in get_registry().variants(stage="line", available=True):
        if v.algorithm != "bresenham":
            continue
        _, fwd = _frag_list(v, np.array([[0, 0, 2, 1]]))
        _, rev = _frag_list(v, np.array([[2, 1, 0, 0]]))
        assert fwd == [(0, 0, 0), (0, 1, 0), (0, 2, 1)], (v.id, fwd)
        assert rev == fwd[::-1], (v.id, rev)
        _, down = _frag_list(v, np.array([[0, 1, 2, 0], [0, 0, 1, 2]]))
        assert down == [(0, 0, 1), (0, 1, 0), (0, 2, 0), (1, 0, 0), (1, 0, 1), (1, 1, 2)], (v.id, down)


@pytest.mark.parametrize("variant", ALL)
def test_axes_diagonals_negative(variant):
    """Slopes of exactly +-1, horizontal, vertical lines, negative coordinates: exact for all."""
    segs = np.array([[-5, -5, 5, 5], [5, -5, -5, 5], [-7, 3, 9, 3], [2, -9, 2, 4], [-3, -1, -3, -1],
                     [-100, -50, -40, -50], [-1, -1, -9, -9]])
    f = stage.rasterize(variant.implementation(), segs)
    assert np.array_equal(f.of(0).i, np.arange(-5, 6)) and np.array_equal(f.of(0).j, np.arange(-5, 6))
    assert np.array_equal(f.of(1).j, np.arange(-5, 6)) and np.array_equal(f.of(1).i, np.arange(5, -6, -1))
    assert (f.of(2).j == 3).all() and np.array_equal(f.of(2).i, np.arange(-7, 10))
    assert (f.of(3).i == 2).all() and np.array_equal(f.of(3).j, np.arange(-9, 5))
    assert f.of(4).n == 1
    r = score(variant, segs)
    assert r["pixels_differing"] == 0 and r["max_deviation"] == 0.0, r


@pytest.mark.parametrize("variant", PRECISE)
def test_max_coord_extremes(variant):
    """Short segments at the corners of the coordinate range (|c| = 2**24) are exact."""
    m = stage.MAX_COORD
    segs = np.array([[m, m, m - 7, m - 3], [-m, -m, -m + 5, -m + 2], [m, -m, m - 3, -m + 7],
                     [-m, m, -m + 2, m - 9], [m, m, m, m], [-m, 0, -m + 4, 2]])
    r = score(variant, segs)
    assert r["pixels_differing"] == 0 and r["endpoints_missing"] == 0 and r["disconnected"] == 0, r


@pytest.mark.parametrize("variant", ALL)
def test_fragment_guard(variant):
    """A batch that would exceed MAX_FRAGMENTS is refused before any allocation."""
    m = stage.MAX_COORD
    segs = np.array([[-m, 0, m, 0]] * 9)       # 9 * (2**25 + 1) > 2**28 fragments
    with pytest.raises(InputError) as exc:
        stage.rasterize(variant.implementation(), segs)
    assert exc.value.argument == "segments"


@pytest.mark.parametrize("variant", ALL)
def test_very_long_line(variant):
    """A 2**16-pixel line: exact set for all but float32, which drifts by ~21 pixels
    and misses both far endpoints (recorded here)."""
    segs = np.array([[0, 0, 2 ** 16, 12345], [-300, 2 ** 16 - 1, -300 + 23456, -1]])
    r = score(variant, segs)
    assert r["disconnected"] == 0, r
    if "float32" in variant.tags:
        assert r["max_deviation"] > 20 and r["endpoints_missing"] == 2, r
    else:
        assert r["pixels_differing"] == 0 and r["max_deviation"] <= 0.5, r
        assert r["endpoints_missing"] == 0, r


@pytest.mark.parametrize("variant", ALL)
def test_nearly_flat_line(variant):
    """(0,0)->(2**20, 1), slope ~1e-6: j = 0 before the tie at i = 2**19, 1 after."""
    f = stage.rasterize(variant.implementation(), np.array([[0, 0, 2 ** 20, 1]]))
    half = 2 ** 19
    assert f.n == 2 ** 20 + 1 and np.array_equal(f.i, np.arange(2 ** 20 + 1))
    assert (f.j[:half] == 0).all() and (f.j[half + 1:] == 1).all() and f.j[half] in (0, 1)


@pytest.mark.parametrize("bad", [
    [[0.5, 0, 3, 3]], [[np.nan, 0, 1, 1]], [[0, np.inf, 1, 1]], [[0, 0, 1]], [[[0, 0, 1, 1]]],
    np.array([[0, 0, 1, 1]], dtype=object), np.array([["0", "0", "1", "1"]]), np.array([[True, False, True, True]]),
    [[0, 0, 2 ** 24 + 1, 0]], [[0, 0, 1e15, 1]], [[1e300, 0, 0, 0]], [[-1e300, 1e300, 0, 0]]])
def test_bad_segments(bad):
    impl = get_registry().get("line/bresenham@reference").implementation()
    with pytest.raises(InputError) as exc:
        stage.rasterize(impl, bad)
    assert exc.value.argument == "segments"


@pytest.mark.parametrize("variant", ALL)
def test_bad_colours(variant):
    fb = np.zeros((4, 4, 3), dtype=np.uint8)
    for cols in (np.zeros((3, 3)), np.zeros((2, 4)), np.zeros((2, 3), dtype=object), [[np.nan] * 3] * 2):
        with pytest.raises(InputError) as exc:
            stage.draw(variant.implementation(), [[0, 0, 3, 3], [0, 3, 3, 0]], fb.astype(float), cols)
        assert exc.value.argument == "colours"


# -- float32 DDA -------------------------------------------------------------------

#: The shortest line from the origin (first octant, exhaustive over 0 <= dj <= di < 353)
#: on which float32 DDA leaves the ideal set: at i = 342 the exact y = 326.4986 (not a
#: tie), float32 accumulation reaches >= 326.5 and draws j = 327 (deviation 0.5014).
FLOAT32_FIRST_FAILURE = (0, 0, 353, 337)
#: Away from the origin float32 fails far sooner: at j0 = 2**23 (float32 spacing 1 there)
#: even the diagonal (0, 2**23) -> (1, 2**23 + 1) is wrong: y + 0.5 = 2**23 + 1.5 rounds
#: to 2**23 + 2, so the endpoint p1 is missed.
FLOAT32_OFFSET_FAILURE = (0, 2 ** 23, 1, 2 ** 23 + 1)


def test_float32_dda_first_failure():
    reg = get_registry()
    f32 = [v for v in reg.variants(stage="line", tag="float32", available=True)]
    assert f32, "no float32 DDA variant registered"
    for v in f32:
        r = score(v, [FLOAT32_FIRST_FAILURE])
        assert r["pixels_differing"] > 0 and r["max_deviation"] > 0.5, (v.id, r)
        f = stage.rasterize(v.implementation(), [FLOAT32_FIRST_FAILURE])
        assert f.j[342] == 327
        r = score(v, [FLOAT32_OFFSET_FAILURE])
        assert r["endpoints_missing"] == 1 and r["max_deviation"] == 1.0, (v.id, r)
    # every shorter first-octant line from the origin is still right (compiled backend only)
    fast = [v for v in f32 if v.backend != "reference"]
    if fast:
        rows = np.array([(0, 0, a, b) for a in range(1, 353) for b in range(a + 1)]
                        + [(0, 0, 353, b) for b in range(337)], dtype=np.int64)
        segs = stage.Segments.from_array(rows)
        f = stage.rasterize(fast[0].implementation(), segs)
        a, b = segs.i1[f.prim], segs.j1[f.prim]
        lo, hi = _ideal_minor(b, a, f.i)        # x-major from the origin: t = i
        assert ((f.j == lo) | (f.j == hi)).all()
    dda64 = [v for v in reg.variants(stage="line", available=True) if v.algorithm == "dda"]
    for v in dda64:
        r = score(v, [FLOAT32_FIRST_FAILURE, FLOAT32_OFFSET_FAILURE])
        assert r["pixels_differing"] == 0 and r["endpoints_missing"] == 0, (v.id, r)


# -- the contract checks can fail ---------------------------------------------------

class _Broken:
    """A DDA without the + 0.5 (truncation): wrong pixels and missed endpoints."""

    def rasterize(self, segments):
        prim, ii, jj = [], [], []
        for k, (i0, j0, i1, j1) in enumerate(segments.as_array().tolist()):
            a = max(abs(i1 - i0), 1)
            for t in range(max(abs(i1 - i0), abs(j1 - j0)) + 1):
                prim.append(k)
                ii.append(i0 + (t if i1 >= i0 else -t))
                jj.append(j0 + int(np.floor((j1 - j0) * t / a)))
        return stage.Fragments(np.array(prim, dtype=np.int64), np.array(ii, dtype=np.int64),
                               np.array(jj, dtype=np.int64))


class _FakeVariant:
    id = "line/broken@test"
    tags = frozenset({"exact"})

    def implementation(self):
        return _Broken()


@pytest.mark.parametrize("check", [checks.check_all_octants, checks.check_random_short_lines,
                                   checks.check_exact_variants_are_ideal])
def test_checks_catch_a_broken_variant(check):
    with pytest.raises(AssertionError):
        check(_FakeVariant())


@pytest.mark.parametrize("variant", ALL)
@given(segs=short_segments(max_n=8), w=st.integers(1, 40), h=st.integers(1, 40),
       shift=st.integers(-1000, 1000))
def test_draw_equals_scatter(variant, segs, w, h, shift):
    """draw() equals scatter(rasterize()) on a small buffer the lines mostly leave."""
    segs = segs // 20 + shift // 50          # lines of up to ~8 px around the buffer, some far off
    impl = variant.implementation()
    rng = np.random.default_rng(len(segs))
    cols = rng.integers(1, 255, (len(segs), 3)).astype(np.uint8)
    fb = np.zeros((h, w, 3), dtype=np.uint8)
    want = fb.copy()
    s = stage.Segments.from_array(segs)
    stage.scatter(stage.rasterize(impl, s), want, cols)
    stage.draw(impl, s, fb, cols)
    assert np.array_equal(fb, want), segs.tolist()


@pytest.mark.parametrize("variant", ALL)
@given(seg=long_segment(), w=st.integers(1, 300), h=st.integers(1, 300))
def test_draw_long_lines_clipped(variant, seg, w, h):
    """Long lines crossing a small buffer: draw() equals scatter(rasterize())."""
    seg = seg // 256                          # up to 256 px long, within +-256 of the buffer
    impl = variant.implementation()
    s = stage.Segments.from_array(seg)
    fb = np.zeros((h, w, 3), dtype=np.uint8)
    want = fb.copy()
    stage.scatter(stage.rasterize(impl, s), want, np.array([[9, 8, 7]], dtype=np.uint8))
    stage.draw(impl, s, fb, [9, 8, 7])
    assert np.array_equal(fb, want), seg.tolist()
