"""Tests of the polyfill stage, over every registered variant.

Properties (hypothesis): every variant equals the exact reference on random
multi-contour, self-intersecting polygons (vertices on a quarter-pixel grid
to provoke ties, or random floats); odd-even equals nonzero on simple
polygons; every variant equals the stage's reference variant and every
backend its algorithm's reference backend, bit for bit; translation by whole
pixels translates the spans; reversing every contour changes nothing; a
jittered grid mesh and a fan cover each inside centre exactly once.
Named hard cases: edges and vertices on centres, horizontal edges at centre
height, huge and non-finite coordinates, nearly horizontal edges, huge
canvases, vertices at +-MAX_COORD, degenerate, pentagram and nested contours.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from workbench.testing.properties import (  # noqa: E402
    POLY_H, POLY_W, coordinate, fill_rule, make_polygons, polygon_batch)
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.exact.polyfill import exact_inside, exact_mask, exact_masks, score, snapping_error
from workbench.registry import get_registry
from workbench.stages import polyfill as stage
from workbench.stages.polyfill import MAX_COORD, Polygons, Spans
from workbench.testing import polyfill as checks
from workbench.workloads import random_stars, random_triangles

REGISTRY = get_registry()
VARIANTS = REGISTRY.variants(stage="polyfill")
REFERENCE_ID = REGISTRY.stage("polyfill").reference


def _param(v):
    marks = () if v.available else (pytest.mark.skip(reason=v.unavailable_reason),)
    return pytest.param(v, id=v.id, marks=marks)


ALL = [_param(v) for v in VARIANTS]
EXACT = [_param(v) for v in VARIANTS if "exact" in v.tags]
# every non-reference backend against its algorithm's reference backend
BACKEND_PAIRS = [
    pytest.param(v, REGISTRY.get(f"polyfill/{v.algorithm}@reference"), id=v.id,
                 marks=() if v.available else (pytest.mark.skip(reason=v.unavailable_reason),))
    for v in VARIANTS if v.backend != "reference" and any(
        w.id == f"polyfill/{v.algorithm}@reference" for w in VARIANTS)
]

W, H = POLY_W, POLY_H


def fill(variant, polygons, width=W, height=H) -> Spans:
    spans = stage.fill(variant.implementation(), polygons, width, height)
    spans.check(polygons.n_polygons, width, height)
    return spans


def same_spans(a: Spans, b: Spans) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("prim", "j", "i0", "i1"))


def show(mask) -> str:
    return "\n".join("".join("#" if c else "." for c in row) for row in mask[::-1])


def assert_exact(variant, polygons, width=W, height=H, masks=None):
    spans = fill(variant, polygons, width, height)
    masks = exact_masks(polygons, width, height) if masks is None else masks
    for p in range(polygons.n_polygons):
        got = spans.mask(width, height, p)
        assert np.array_equal(got, masks[p]), (
            f"{variant.id}: polygon {p} {[polygons.contour(c).tolist() for c in polygons.contours_of(p)]} "
            f"rule {polygons.rule[p]}\ngot:\n{show(got)}\nexact:\n{show(masks[p])}")


# -- strategies -------------------------------------------------------------

# The strategies are the public ones of the conformance suite (same 16 x 12 canvas).
rule = fill_rule
make = make_polygons



@st.composite
def star_shaped(draw):
    """A star-shaped simple polygon on the 1/256 grid (no snapping change) and
    its kernel point: distinct whole-degree angles sorted counter-clockwise
    around the point, every angular gap < 170 degrees, radii >= 1 pixel."""
    angles = sorted(draw(st.sets(st.integers(0, 359), min_size=3, max_size=12)))
    gaps = np.diff(angles + [angles[0] + 360])
    assume(gaps.max() < 170)
    cx = draw(st.integers(2 * 256, (W - 2) * 256)) / 256
    cy = draw(st.integers(2 * 256, (H - 2) * 256)) / 256
    radii = draw(st.lists(st.floats(1.0, 8.0), min_size=len(angles), max_size=len(angles)))
    pts = [[round((cx + r * math.cos(math.radians(a))) * 256) / 256,
            round((cy + r * math.sin(math.radians(a))) * 256) / 256] for a, r in zip(angles, radii)]
    return pts, [cx, cy]


@st.composite
def simple_polygon(draw):
    pts, _ = draw(star_shaped())
    return pts if draw(st.booleans()) else pts[::-1]


# -- properties ---------------------------------------------------------------

@pytest.mark.parametrize("variant", EXACT)
@given(batch=polygon_batch)
def test_equals_exact_on_random_polygons(variant, batch):
    assert_exact(variant, make(batch))


@pytest.mark.parametrize("variant", EXACT)
@given(pts=st.lists(st.tuples(st.sampled_from([-MAX_COORD, -MAX_COORD + 0.5, MAX_COORD, MAX_COORD - 1 / 256]),
                              st.sampled_from([-MAX_COORD, MAX_COORD, -MAX_COORD + 3.0]))
                    | st.tuples(coordinate(W), coordinate(H)), min_size=3, max_size=6),
       rule=rule)
def test_equals_exact_with_extreme_vertices(variant, pts, rule):
    """Vertices mixing +-MAX_COORD with canvas points: int64 products near 2**62."""
    assert_exact(variant, Polygons.from_contours([[pts]], rule))


@pytest.mark.parametrize("variant", ALL)
@given(pts=simple_polygon())
def test_odd_even_equals_nonzero_on_simple_polygons(variant, pts):
    eo = fill(variant, Polygons.from_contours([[pts]], "even-odd"))
    nz = fill(variant, Polygons.from_contours([[pts]], "nonzero"))
    assert same_spans(eo, nz), f"{variant.id}: simple polygon {pts}"


@pytest.mark.parametrize("variant", ALL)
@given(batch=st.lists(st.tuples(st.lists(st.lists(st.tuples(coordinate(64), coordinate(48)), max_size=9),
                                         min_size=1, max_size=3), rule), min_size=1, max_size=4))
def test_equals_stage_reference(variant, batch):
    """Scan conversion equals the crossing test (the stage's reference), bit for bit."""
    polys = make(batch)
    ref = REGISTRY.get(REFERENCE_ID)
    assert same_spans(fill(variant, polys, 64, 48), fill(ref, polys, 64, 48))


@pytest.mark.parametrize("variant, reference", BACKEND_PAIRS)
@given(batch=polygon_batch)
def test_backend_equals_its_reference(variant, reference, batch):
    polys = make(batch)
    assert same_spans(fill(variant, polys), fill(reference, polys))


@pytest.mark.parametrize("variant", ALL)
def test_workloads_equal_stage_reference(variant):
    ref = REGISTRY.get(REFERENCE_ID)
    for polys in (random_triangles(300, 128, radius=12.0, seed=3),
                  random_stars(12, 20, 128, radius=24.0, seed=4),
                  random_stars(12, 7, 128, radius=24.0, seed=5, rule="even-odd"),
                  random_stars(3, 101, 128, radius=60.0, seed=6),  # > 32 edges: sorted edge table
                  random_stars(3, 101, 128, radius=60.0, seed=6, rule="even-odd")):
        a, b = fill(variant, polys, 128, 112), fill(ref, polys, 128, 112)
        assert same_spans(a, b), f"{variant.id} differs from {REFERENCE_ID} on a workload"


@pytest.mark.parametrize("variant", ALL)
def test_fill_when_preallocation_is_capped(variant, monkeypatch):
    """Backends that preallocate their output from a capped bound count the
    spans and run again when the cap is too small."""
    impl = variant.implementation()
    module = sys.modules[type(impl).__module__]
    if not hasattr(module, "MAX_PREALLOCATED"):
        pytest.skip("no preallocation cap")
    polys = random_stars(5, 20, 64, radius=20.0, seed=8)
    want = fill(REGISTRY.get(REFERENCE_ID), polys, 64, 64)
    monkeypatch.setattr(module, "MAX_PREALLOCATED", 3)
    assert same_spans(fill(variant, polys, 64, 64), want)


@pytest.mark.parametrize("variant", ALL)
@given(pts=st.lists(st.tuples(st.integers(0, 16 * 64).map(lambda k: k / 64),
                              st.integers(0, 16 * 64).map(lambda k: k / 64)), min_size=3, max_size=7),
       dx=st.integers(-12, 20), dy=st.integers(-12, 20), rule=rule)
def test_translation_by_whole_pixels(variant, pts, dx, dy, rule):
    """Moving by whole pixels moves the spans (vertices on a grid: exact in float)."""
    polys = Polygons.from_contours([[pts]], rule)
    big = 64  # room for the polygon (<= 16 px) at offsets 4 .. 36
    base = fill(variant, polys.translated(16, 16), big, big)
    moved = fill(variant, polys.translated(16 + dx, 16 + dy), big, big)
    assert np.array_equal(moved.j, base.j + dy) and np.array_equal(moved.i0, base.i0 + dx) \
        and np.array_equal(moved.i1, base.i1 + dx), f"{variant.id}: {pts} moved by ({dx}, {dy})"


@pytest.mark.parametrize("variant", ALL)
@given(batch=polygon_batch)
def test_reversing_orientation_changes_nothing(variant, batch):
    polys = make(batch)
    reversed_batch = [([c[::-1] for c in contours], r) for contours, r in batch]
    assert same_spans(fill(variant, polys), fill(variant, make(reversed_batch)))


def _area2(p, q, r) -> float:
    """Twice the signed area of triangle pqr (positive: counter-clockwise)."""
    return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])


@pytest.mark.parametrize("variant", ALL)
@given(nx=st.integers(1, 4), ny=st.integers(1, 4), data=st.data())
def test_grid_mesh_is_watertight(variant, nx, ny, data):
    """A grid of jittered vertices cut into triangles (random diagonals) covers
    each centre of its rectangle exactly once; border vertices slide along the border."""
    cell = 3.0
    x0, y0 = 0.5, 0.5  # a corner on a pixel centre: border edges through centres
    jitter = st.integers(-4, 4).map(lambda k: k / 4)  # up to 1/3 of a cell, quarter pixels
    pts = np.zeros((ny + 1, nx + 1, 2))
    for a in range(ny + 1):
        for b in range(nx + 1):
            jx = data.draw(jitter) if 0 < b < nx else 0.0
            jy = data.draw(jitter) if 0 < a < ny else 0.0
            pts[a, b] = [x0 + b * cell + jx, y0 + a * cell + jy]
    tris = []
    for a in range(ny):
        for b in range(nx):
            p00, p10, p01, p11 = pts[a, b], pts[a, b + 1], pts[a + 1, b], pts[a + 1, b + 1]
            splits = [[[p00, p10, p11], [p00, p11, p01]], [[p00, p10, p01], [p10, p11, p01]]]
            if data.draw(st.booleans()):
                splits.reverse()
            # a jittered quad may be concave: only its inner diagonal gives two
            # counter-clockwise triangles
            good = [sp for sp in splits if all(_area2(*t) > 0 for t in sp)]
            assume(good)
            tris += good[0]
    polys = Polygons.from_triangles(np.array(tris))
    spans = fill(variant, polys)
    hits = np.zeros((H, W), dtype=np.int64)
    for p in range(polys.n_polygons):
        hits += spans.mask(W, H, p)
    want = np.zeros((H, W), dtype=np.int64)
    want[0:3 * ny, 0:3 * nx] = 1  # centres 0.5 <= c < 0.5 + 3 n
    want = want[:H, :W]
    assert np.array_equal(hits, want), f"{variant.id}: grid mesh {tris}"


@pytest.mark.parametrize("variant", ALL)
@given(shape=star_shaped())
def test_fan_is_watertight(variant, shape):
    """A star-shaped polygon fanned from its kernel point (every gap < 180
    degrees, so each triangle is counter-clockwise) is covered once per centre
    inside the polygon: winding numbers add and shared edges cancel exactly."""
    ring, c = shape
    tris = np.array([[c, ring[k], ring[(k + 1) % len(ring)]] for k in range(len(ring))])
    spans = fill(variant, Polygons.from_triangles(tris))
    hits = sum(spans.mask(W, H, p).astype(np.int64) for p in range(len(tris)))
    whole = fill(variant, Polygons.from_contours([[ring]])).mask(W, H, 0)
    assert np.array_equal(hits, whole.astype(np.int64)), f"{variant.id}: fan of {ring} about {c}"


# -- named hard cases ---------------------------------------------------------

NAMED = checks.named_cases()
DEGENERATE = checks.degenerate_cases()


@pytest.mark.parametrize("variant", EXACT)
@pytest.mark.parametrize("name, polys", NAMED, ids=[n for n, _ in NAMED])
def test_named_cases(variant, name, polys):
    assert_exact(variant, polys, checks.W, checks.H)


@pytest.mark.parametrize("variant", ALL)
@pytest.mark.parametrize("name, polys", DEGENERATE, ids=[n for n, _ in DEGENERATE])
def test_degenerate_cover_nothing(variant, name, polys):
    assert fill(variant, polys, checks.W, checks.H).n == 0


@pytest.mark.parametrize("variant", EXACT)
def test_tie_cases_explicit(variant):
    """Hand-checked ties: a vertex on a centre, a horizontal edge at centre height."""
    # triangle with a vertex exactly on the centre (4.5, 4.5): it is the top vertex -> out
    tri = Polygons.from_contours([[[[1.5, 1.5], [7.5, 1.5], [4.5, 4.5]]]])
    m = fill(variant, tri, 9, 6).mask(9, 6, 0)
    assert not m[4, 4] and m[1:3].sum() > 0 and m[1, 1] and not m[1, 6 + 1]
    assert m[1].tolist() == [False] + [True] * 6 + [False, False]  # bottom row: x in [1.5, 7.5)
    # a horizontal top edge at centre height is out, a bottom one in
    quad = Polygons.from_contours([[[[1.0, 2.5], [6.0, 2.5], [9.0, 5.5], [3.0, 5.5]]]])
    m = fill(variant, quad, 10, 8).mask(10, 8, 0)
    assert m[2].any() and not m[5].any()
    # a vertex on a centre with edges going up on both sides (a V): the centre is out
    # (the two crossings coincide) and the one just right of the V's bottom too
    vee = Polygons.from_contours([[[[4.5, 1.5], [8.5, 5.5], [0.5, 5.5]]]])
    m = fill(variant, vee, 9, 7).mask(9, 7, 0)
    assert not m[1].any() and m[2, 3:5].all() and not m[2, 2] and not m[2, 5]


@pytest.mark.parametrize("variant", EXACT)
def test_nearly_horizontal_edges(variant):
    """Slopes of 1e-12 snap to horizontal; a 1/256-pixel rise over 4e6 pixels is
    decided exactly."""
    flat = Polygons.from_contours([[[[-1e6, 2.5], [1e6, 2.5 + 2e-6], [3.0, 6.0]]]])
    assert flat.snapped()[0, 1] == flat.snapped()[1, 1]
    assert_exact(variant, flat, 24, 8)
    rise = Polygons.from_contours([[[[0.0, 2.5], [4e6, 2.5 + 1 / 256], [0.0, 5.0]],
                                    [[20.5, 0.5], [-4e6, 0.5 + 1 / 256], [-4e6, 0.5 + 2 / 256]]]],
                                  "nonzero")
    assert_exact(variant, rise, 48, 8)


@pytest.mark.parametrize("variant", ALL)
def test_huge_canvas(variant):
    """A 32768-wide canvas: spans start and end exactly where the crossing test says."""
    w, h = 32768, 3
    polys = Polygons.from_contours([[[[-1e6, 0.5], [1e6, 0.5], [1e6, 1.5], [-1e6, 1.5]]],
                                    [[[0.5, 0.25], [32767.3, 1.75], [0.5, 2.9]]],
                                    [[[12345.5, -3.0], [12346.5, 3e6], [12345.4, 3e6]]]])
    spans = fill(variant, polys, w, h)
    assert spans.prim.tolist()[:1] == [0] and (spans.i0[spans.prim == 0] == 0).all() \
        and (spans.i1[spans.prim == 0] == w).all() and spans.j[spans.prim == 0].tolist() == [0]
    for s in range(spans.n):
        p, j, a, b = (int(spans.prim[s]), int(spans.j[s]), int(spans.i0[s]), int(spans.i1[s]))
        assert exact_inside(polys, p, a, j) and exact_inside(polys, p, b - 1, j)
        assert a == 0 or not exact_inside(polys, p, a - 1, j)
        assert b == w or not exact_inside(polys, p, b, j)
    assert (spans.prim == 1).sum() == 3 and (spans.prim == 2).sum() == 3
    assert (spans.i1 - spans.i0)[spans.prim == 2].tolist() == [1, 1, 1]  # the sliver's one centre per row


@pytest.mark.parametrize("variant", ALL)
@pytest.mark.parametrize("size", [(1, 1), (300, 7), (5, 200)])
def test_whole_canvas_at_max_coord(variant, size):
    m = float(MAX_COORD)
    w, h = size
    polys = Polygons.from_contours([[[[-m, -m], [m, -m], [m, m], [-m, m]]], [[[m, m], [-m, -m], [m, -m]]]],
                                   ["nonzero", "even-odd"])
    spans = fill(variant, polys, w, h)
    full = spans.prim == 0
    assert full.sum() == h and (spans.i0[full] == 0).all() and (spans.i1[full] == w).all()
    if w * h <= 2000:
        assert_exact(variant, polys.polygon(1), w, h)  # the diagonal y = x through centres


@pytest.mark.parametrize("bad", [1e15, -1e300, 1e300, MAX_COORD * 1.0000001])
def test_out_of_range_coordinates_are_refused(bad):
    for build, argument in ((lambda: Polygons.from_contours([[[[0, 0], [bad, 1], [2, 3]]]]), "polygons.vertices"),
                            (lambda: Polygons.from_triangles([[[0, 0], [bad, 1], [2, 3]]]), "triangles.vertices"),
                            (lambda: Polygons.from_arrays([[0, 0], [1, bad], [2, 3]], [0, 3], [0, 1]),
                             "polygons.vertices")):
        with pytest.raises(InputError) as err:
            build()
        assert err.value.argument == argument and "fixed-point range" in str(err.value)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_coordinates_are_refused(bad):
    with pytest.raises(InputError, match="finite"):
        Polygons.from_contours([[[[0, 0], [bad, 1], [2, 3]]]])
    with pytest.raises(InputError, match="finite"):
        Polygons.from_arrays([[0, 0], [1, bad], [2, 3]], [0, 3], [0, 1])


@pytest.mark.parametrize("variant", ALL)
def test_bad_canvas_and_batch_are_refused(variant):
    impl = variant.implementation()
    tri = Polygons.from_contours([[[[0, 0], [4, 0], [0, 4]]]])
    for w, h in ((0, 5), (5, -1), (2.5, 4), (40000, 4)):
        with pytest.raises(InputError):
            stage.fill(impl, tri, w, h)
    with pytest.raises(InputError, match="polygons"):
        stage.fill(impl, [[[0, 0], [4, 0], [0, 4]]], 5, 5)
    with pytest.raises(InputError, match="colours"):
        stage.draw(impl, tri, np.zeros((4, 4, 3), np.uint8), np.zeros((2, 3)))


@pytest.mark.parametrize("variant", ALL)
def test_draw_on_many_dtypes(variant):
    impl = variant.implementation()
    polys = random_triangles(40, 32, radius=6.0, seed=9)
    spans = fill(variant, polys, 32, 24)
    for shape, dtype in (((24, 32, 3), np.uint8), ((24, 32), np.float32), ((24, 32, 2), np.uint16)):
        cols = (np.arange(40 * int(np.prod(shape[2:]))).reshape((40,) + shape[2:]) % 250 + 1).astype(dtype)
        got = np.zeros(shape, dtype)
        stage.draw(impl, polys, got, cols)
        want = np.zeros(shape, dtype)
        stage.paint_spans(spans, want, cols)
        assert np.array_equal(got, want), f"{variant.id}: draw into {dtype.__name__}{shape}"
    # a non-contiguous frame buffer (a view) works too
    big = np.zeros((24, 64, 3), np.uint8)
    view = big[:, ::2]
    stage.draw(impl, polys, view, np.uint8([9, 8, 7]))
    want = np.zeros((24, 32, 3), np.uint8)
    stage.paint_spans(spans, want, np.broadcast_to(np.uint8([9, 8, 7]), (40, 3)))
    assert np.array_equal(view, want) and not big[:, 1::2].any()


# -- the exact module -----------------------------------------------------------

def test_exact_reference_basics():
    sq = Polygons.from_contours([[[[0.5, 0.5], [2.5, 0.5], [2.5, 2.5], [0.5, 2.5]]]])
    assert exact_mask(sq, 0, 4, 3).sum() == 4
    assert exact_inside(sq, 0, 0, 0) and not exact_inside(sq, 0, 2, 0) and not exact_inside(sq, 0, 0, 2)
    pts = Polygons.from_contours([[[[0.1, 0.3], [1 / 512, 5.0], [3 / 512, 2.7]]]])
    assert snapping_error(pts) <= 1 / 512
    # ties to even: 1/512 -> 0, 3/512 -> 2/256
    assert pts.snapped()[1, 0] == 0 and pts.snapped()[2, 0] == 2


@pytest.mark.parametrize("variant", ALL)
def test_score(variant):
    polys = random_triangles(6, 24, radius=5.0, seed=2)
    for arg in (variant, variant.implementation()):
        s = score(arg, polys, 24, 20)
        assert set(s) == {"polygons", "pixels_differing", "pixels_covered_exact", "error_fraction"}
        assert s["polygons"] == 6 and s["pixels_covered_exact"] > 0
        if "exact" in variant.tags:
            assert s["pixels_differing"] == 0 and s["error_fraction"] == 0.0


class _Shifted:
    """A broken implementation: spans one pixel too long (right edges in)."""

    def __init__(self, inner):
        self.inner = inner

    def fill(self, polygons, width, height):
        s = self.inner.fill(polygons, width, height)
        return Spans(s.prim, s.j, s.i0, np.minimum(s.i1 + 1, width))


class _Fake:
    def __init__(self, impl, id="polyfill/broken@test"):
        self.impl, self.id = impl, id

    def implementation(self):
        return self.impl


def test_score_counts_errors():
    polys = random_triangles(6, 24, radius=5.0, seed=2)
    s = score(_Shifted(REGISTRY.get(REFERENCE_ID).implementation()), polys, 24, 20)
    assert s["pixels_differing"] > 0 and 0 < s["error_fraction"] < 1


def test_contract_checks_catch_broken_variants():
    """The checks are meaningful: a right-edge-inclusive variant and a draw()
    that paints in the wrong order both fail."""
    ref = REGISTRY.get(REFERENCE_ID).implementation()
    broken = _Fake(_Shifted(ref))
    with pytest.raises(AssertionError, match="rectangle"):
        checks.check_half_open_rectangle(broken)
    with pytest.raises(AssertionError):
        checks.check_watertight_shared_edge(broken)

    class Reversed:
        def fill(self, polygons, width, height):
            return ref.fill(polygons, width, height)

        def draw(self, polygons, fb, colours):
            s = ref.fill(polygons, fb.shape[1], fb.shape[0])
            for k in range(s.n - 1, -1, -1):
                fb[s.j[k], s.i0[k]:s.i1[k]] = colours[s.prim[k]]

    with pytest.raises(AssertionError, match="draw"):
        checks.check_draw_matches_fill(_Fake(Reversed()))
