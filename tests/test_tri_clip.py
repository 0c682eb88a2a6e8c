"""Tests of stage ``tri_clip`` over every registered variant.

Properties (hypothesis; random triangles in a cube around the clip volume,
w near 0 and negative included, with exact coordinates such as 0, +-1 and
+-w mixed in so vertices land exactly on planes):

* outputs lie in the variant's volume (closed clip volume, or the guard
  band for variants tagged ``guard_band``) within 16 ulp of the triangle's
  largest coordinate, with w > 0 and 1/w finite;
* the visible area is kept: per input, the NDC area of the output clipped
  exactly to the real volume equals the exact clip's within 1e-9
  relative (absolute below area 1); for full clippers the output's own
  area too, without re-clipping (on well-scaled triangles: see
  ``test_visible_area_kept``);
* Numba == reference bit for bit (positions, attributes, sources);
* full clippers are idempotent: clipping the output again changes nothing.

Named hard cases: a vertex exactly on a plane, an edge on a plane, a
triangle lying in a plane, all vertices at w = 0, w = 1e-300, edge-on
triangles, a shared edge crossing a plane (no cracks), guard-band
window coordinates within MAX_WINDOW_COORD.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.exact.tri_clip import clip_exact, ndc_area, score
from workbench.registry import get_registry
from workbench.stages.raster import MAX_WINDOW_COORD
from workbench.stages.tri_clip import ClipTriangles, GuardBand, clip
from workbench.testing.tri_clip import GUARD, assert_area_kept, assert_in_volume, banded, run

REG = get_registry()


def _param(v):
    return pytest.param(v, id=v.id, marks=() if v.available else pytest.mark.skip(reason=v.unavailable_reason))


VARIANTS = [_param(v) for v in REG.variants(stage="tri_clip")]
_REF_IDS = {v.id for v in REG.variants(stage="tri_clip", backend="reference")}
BACKENDS = [_param(v) for v in REG.variants(stage="tri_clip")
            if v.backend != "reference" and f"tri_clip/{v.algorithm}@reference" in _REF_IDS]
FULL = [_param(v) for v in REG.variants(stage="tri_clip") if "guard_band" not in v.tags]


def reference_of(variant):
    return REG.get(f"tri_clip/{variant.algorithm}@reference")


def bits_equal(a: ClipTriangles, b: ClipTriangles) -> bool:
    return (a.xyzw.shape == b.xyzw.shape and a.attrs.shape == b.attrs.shape
            and np.array_equal(a.xyzw.view(np.int64), b.xyzw.view(np.int64))
            and np.array_equal(a.attrs.view(np.int64), b.attrs.view(np.int64))
            and np.array_equal(a.source, b.source))


# --------------------------------------------------------------------------- strategies
# No subnormal coordinates: a clipped vertex of subnormal w has no finite 1/w, and
# the variants drop such polygons by design (test_w_near_zero covers it).
_coord = st.one_of(st.floats(-3, 3, allow_nan=False, allow_infinity=False, allow_subnormal=False),
                   st.sampled_from([0.0, 0.5, -0.5, 1.0, -1.0, 2.0, -2.0]))
_w = st.one_of(st.floats(-1.5, 3, allow_nan=False, allow_infinity=False, allow_subnormal=False),
               st.sampled_from([0.0, 1.0, 1e-300, -1e-300, 1e-9, -1e-9, 0.5, 2.0]))


@st.composite
def vertex(draw):
    w = draw(_w)
    xyz = [draw(st.one_of(_coord, st.sampled_from([w, -w]))) for _ in range(3)]  # on a plane now and then
    return xyz + [w]


@st.composite
def triangles(draw, max_n=5, well_scaled=False):
    """1..max_n triangles.  ``well_scaled``: within each triangle, coordinates below
    2**-40 of its largest |coordinate| are set to 0 (see ``test_visible_area_kept``)."""
    n = draw(st.integers(1, max_n))
    xyzw = np.array([[draw(vertex()) for _ in range(3)] for _ in range(n)], dtype=np.float64)
    if well_scaled:
        m = np.abs(xyzw).max(axis=(1, 2), keepdims=True)
        xyzw[np.abs(xyzw) < 2.0 ** -40 * m] = 0.0
    return xyzw


def _with_attrs(xyzw):
    """Attributes: the position and an affine function of it."""
    aff = 3 * xyzw[..., 0] - 2 * xyzw[..., 1] + xyzw[..., 2] + 0.5 * xyzw[..., 3] + 1.0
    return np.concatenate([xyzw, aff[..., None]], axis=2)


# --------------------------------------------------------------------------- properties
@pytest.mark.parametrize("variant", VARIANTS)
@given(xyzw=triangles())
def test_outputs_inside(variant, xyzw):
    tris, out = run(variant, xyzw, _with_attrs(xyzw))
    assert_in_volume(variant, tris, out, where=variant.id)


# Why well-scaled inputs for the area properties: a triangle whose coordinates span more
# than 2**40 (e.g. a vertex at infinity, w = 0, with x = 1e-300, or w = 1e-45 next to
# x = 1) can have its whole visible part within rounding distance of the eye (the apex),
# or within 1e-45 of a plane; after division those few ulp are magnified without bound,
# so no float clipper determines the visible area (hypothesis's 'thorough' profile finds
# such cases: visible area 1.0 where the exact one is 2.0).  Vertices of w below 2**-1022
# (1/w overflows) are dropped by design, which also loses such inputs' area.  Outputs stay
# inside, with w > 0, for every input (test_outputs_inside).
@pytest.mark.parametrize("variant", VARIANTS)
@given(xyzw=triangles(well_scaled=True))
def test_visible_area_kept(variant, xyzw):
    tris, out = run(variant, xyzw, _with_attrs(xyzw))
    assert_area_kept(tris, out, where=variant.id)


@pytest.mark.parametrize("variant", FULL)
@given(xyzw=triangles(well_scaled=True))
def test_full_clip_area_without_reclipping(variant, xyzw):
    """A full clipper's pieces are the clipped polygon: their own NDC area is the exact one."""
    tris, out = run(variant, xyzw)
    for row, want in enumerate(clip_exact(tris)):
        got = sum((ndc_area([[Fraction(c) for c in v] for v in out.xyzw[p].tolist()])
                   for p in np.flatnonzero(out.source == row)), Fraction(0))
        a = ndc_area(want) if want else Fraction(0)
        assert abs(got - a) <= Fraction(1e-9) * max(abs(a), Fraction(1)), \
            f"input {xyzw[row].tolist()}: NDC area {float(got)!r}, exact {float(a)!r}"


@pytest.mark.parametrize("variant", BACKENDS)
@given(xyzw=triangles(max_n=8))
def test_backend_equals_reference(variant, xyzw):
    g = GuardBand(1.5, 2.5)
    ref = clip(reference_of(variant).implementation(), ClipTriangles.from_arrays(xyzw, _with_attrs(xyzw)), g)
    got = clip(variant.implementation(), ClipTriangles.from_arrays(xyzw, _with_attrs(xyzw)), g)
    assert bits_equal(got, ref), f"{variant.id} differs from its reference on {xyzw.tolist()}"


@pytest.mark.parametrize("variant", FULL)
@given(xyzw=triangles())
def test_full_clip_idempotent(variant, xyzw):
    _, out = run(variant, xyzw, _with_attrs(xyzw))
    _, again = run(variant, out.xyzw, out.attrs, out.source)
    assert bits_equal(again, out), f"re-clipping the clip of {xyzw.tolist()} changed it"


# --------------------------------------------------------------------------- named hard cases
@pytest.mark.parametrize("variant", BACKENDS)
def test_backend_equals_reference_large_batch(variant):
    rng = np.random.default_rng(21)
    xyzw = rng.uniform(-2, 2, (3000, 3, 4))
    xyzw[:1000, :, 3] = rng.uniform(0.2, 2, (1000, 3))
    attrs = rng.normal(size=(3000, 3, 3))
    for g in (GuardBand(1.0, 1.0), GuardBand(1.25, 4.0)):
        t = ClipTriangles.from_arrays(xyzw, attrs)
        assert bits_equal(clip(variant.implementation(), t, g), clip(reference_of(variant).implementation(), t, g))


@pytest.mark.parametrize("variant", BACKENDS)
def test_backend_output_growth(variant):
    """Big triangles around the volume give several pieces each (more than the
    backends' first output allocation): still equal to the reference."""
    rng = np.random.default_rng(13)
    n = 400
    ang = rng.uniform(0, 2 * np.pi, (n, 1)) + np.array([0, 2 * np.pi / 3, 4 * np.pi / 3])
    r = rng.uniform(2.5, 4, (n, 1))
    xyzw = np.stack([r * np.cos(ang), r * np.sin(ang), rng.uniform(-2.5, 2.5, (n, 3)), np.ones((n, 3))], axis=-1)
    t = ClipTriangles.from_arrays(xyzw, rng.normal(size=(n, 3, 2)))
    g = GuardBand(1.0, 1.0)
    got = clip(variant.implementation(), t, g)
    assert got.n > 2 * n
    assert bits_equal(got, clip(reference_of(variant).implementation(), t, g))


def _no_consecutive_duplicates(out):
    for v in out.xyzw:
        for a in range(3):
            assert not np.array_equal(v[a], v[(a + 1) % 3]), f"piece with a repeated vertex: {v.tolist()}"


@pytest.mark.parametrize("variant", VARIANTS)
def test_vertex_exactly_on_a_plane(variant):
    """A vertex on the near plane z = -w is kept once (not again as an intersection); a
    triangle touching the volume only at that vertex, or only along an edge, is dropped
    (fewer than 3 vertices).  Every variant clips the near plane."""
    xyzw = [[[0, 0, -1, 1], [0, 0.5, 0, 1], [0.5, 0.5, -3, 1]],     # on, inside, outside -> 3 vertices
            [[0, 0, -1, 1], [0.5, 0.5, -3, 1], [-0.5, 0.5, -2, 1]],  # touches at one vertex
            [[0, 0, -1, 1], [0.5, 0, -1, 1], [0.2, 0.5, -2, 1]],     # touches along an edge
            [[0, -0.5, -1, 1], [0, 0.5, -1, 1], [0.5, 0, 0, 1]]]     # edge on the plane, inside
    tris, out = run(variant, xyzw)
    pieces = np.bincount(out.source, minlength=4).tolist()
    assert pieces == [1, 0, 0, 1], f"{variant.id}: pieces per input {pieces}"
    _no_consecutive_duplicates(out)
    assert np.array_equal(out.xyzw[0, 0], [0, 0, -1, 1]) and np.array_equal(out.xyzw[0, 1], [0, 0.5, 0, 1])
    assert np.array_equal(out.xyzw[1], tris.xyzw[3])
    assert_area_kept(tris, out, where=variant.id)


@pytest.mark.parametrize("variant", VARIANTS)
def test_triangle_in_a_plane(variant):
    """A triangle lying in x = w is kept where it is inside the closed volume, clipped elsewhere."""
    xyzw = [[[1, -0.5, 0, 1], [2, 1, 0.5, 2], [1, 0.5, -0.5, 1]],   # inside, in the plane
            [[1, -3, 0, 1], [1, 3, 0, 1], [1, 0, 0.5, 1]]]          # in the plane, crosses y = +-w
    tris, out = run(variant, xyzw)
    assert np.array_equal(out.xyzw[out.source == 0], tris.xyzw[:1])
    assert (out.source == 1).any()
    assert_in_volume(variant, tris, out)
    assert_area_kept(tris, out)


@pytest.mark.parametrize("variant", VARIANTS)
def test_all_vertices_at_w0(variant):
    xyzw = [[[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
            [[0, 0, 1, 0], [0, 0, 2, 0], [0, 0, 3, 0]],
            [[1, 0, 0, 0], [0, 1, 0, 0], [-1, -1, 1, 0]]]
    _, out = run(variant, xyzw)
    assert out.n == 0, f"{variant.id}: w = 0 triangles gave {out.xyzw.tolist()}"


@pytest.mark.parametrize("variant", VARIANTS)
def test_w_near_zero(variant):
    """Triangles scaled to w ~ 1e-300 (normal floats) behave as the unscaled ones;
    1e-310 (subnormal w: 1/w would overflow) is dropped, never output with infinite 1/w."""
    base = np.array([[[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]],
                     [[0, 0, 0.5, 1], [3, 0, 0.5, 1], [0, 0.5, -2, -1]]])
    _, one = run(variant, base)
    tris, tiny = run(variant, base * 1e-300)
    assert tiny.n == one.n and np.array_equal(tiny.source, one.source)
    assert_in_volume(variant, tris, tiny)
    assert_area_kept(tris, tiny)
    _, sub = run(variant, base * 1e-310)
    assert sub.n == 0 or np.isfinite(1.0 / sub.xyzw[..., 3]).all()


@pytest.mark.parametrize("variant", VARIANTS)
def test_edge_on_triangles(variant):
    """Triangles seen edge-on (in a plane through the eye: zero area after division) give
    zero-area pieces or none, never NaN or w <= 0."""
    xyzw = [[[0, 0, 0, 1], [0, 1, 0.5, 2], [0, -1, 0.2, 3]],       # plane x = 0
            [[0.5, 0.5, 0, 1], [1, 1, 0.5, 2], [-1.5, -1.5, 0, 3]],  # plane x = y
            [[0, 0, 0, 1], [0, 2, 0, 1], [0, 0, 0, -1]]]             # x = 0, crossing w = 0
    tris, out = run(variant, xyzw)
    assert_in_volume(variant, tris, out)
    assert_area_kept(tris, out)


@pytest.mark.parametrize("variant", VARIANTS)
def test_shared_edge_clips_to_the_same_point(variant):
    """Two triangles sharing an edge that crosses planes (listed in opposite directions)
    clip it to bit-identical points, so the rasterized mesh has no crack."""
    a, b = [-2.0, 0.3, 0.1, 1.0], [0.4, -0.1, -3.0, 1.5]
    xyzw = [[a, b, [0.2, 0.7, 0.0, 1.0]], [b, a, [0.1, -0.8, 0.3, 1.0]]]
    tris, out = run(variant, xyzw)
    sets = [{tuple(v) for v in out.xyzw[out.source == s].reshape(-1, 4).tolist()} for s in (0, 1)]
    shared = sets[0] & sets[1]
    assert len(shared) >= 2, f"{variant.id}: the clipped shared edge's ends differ: {sets}"


@pytest.mark.parametrize("variant", [v for v in VARIANTS if "guard_band" in v.values[0].tags])
def test_guard_band_window_range(variant):
    """With GuardBand.for_viewport, huge triangles come out with window coordinates within
    MAX_WINDOW_COORD; triangles beyond the viewport but inside the band pass unclipped."""
    width, height = 1024, 768
    g = GuardBand.for_viewport(width, height)
    xyzw = [[[-1e6, -1e6, 0, 1], [1e6, -1e6, 0, 1], [0, 1e6, 0, 1]],
            [[-1e12, 0, 0.5, 1], [1e12, 3e12, 0.5, 1], [0, -1e12, 0.5, 1]],
            [[0.5, 0.5, 0, 1], [3, 0.5, 0, 1], [0.5, 4, 0, 1]]]
    tris, out = run(variant, xyzw, guard=g)
    ndc = out.xyzw[..., :2] / out.xyzw[..., 3:4]
    win = (ndc + 1) * np.array([width, height]) / 2
    assert np.abs(win).max() <= MAX_WINDOW_COORD
    assert np.array_equal(out.xyzw[out.source == 2], tris.xyzw[2:3])
    assert_area_kept(tris, out)


def test_band_of_one_is_sutherland_hodgman_without_far():
    """Guard band (1, 1) on triangles inside the far plane is the Sutherland-Hodgman clip."""
    rng = np.random.default_rng(4)
    xyzw = rng.uniform(-2, 2, (400, 3, 4))
    xyzw[..., 3] = rng.uniform(0.3, 2, (400, 3))
    xyzw[..., 2] = np.minimum(xyzw[..., 2], xyzw[..., 3])
    t = ClipTriangles.from_arrays(xyzw)
    sh = clip(REG.get("tri_clip/sutherland_hodgman@reference").implementation(), t, GuardBand(1, 1))
    gb = clip(REG.get("tri_clip/guard_band@reference").implementation(), t, GuardBand(1, 1))
    assert bits_equal(sh, gb)


@pytest.mark.parametrize("variant", VARIANTS)
def test_score(variant):
    rng = np.random.default_rng(2)
    xyzw = rng.uniform(-2, 2, (120, 3, 4))
    s = score(variant, xyzw, GUARD)
    assert s["triangles"] == 120 and s["accept_disagreements"] == 0
    assert s["area_rel_error"] < 1e-12 and s["max_area_abs_error"] < 1e-12
    assert s["outside_vertices"] == 0 and s["w_nonpositive"] == 0 and s["orientation_flips"] == 0
    if banded(variant):
        assert s["max_vertex_error"] is None
    else:
        assert s["max_vertex_error"] < 1e-12
