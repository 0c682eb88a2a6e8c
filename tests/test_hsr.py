"""Tests of the hsr stage, over every registered variant (and every raster variant).

Properties (hypothesis): the z-buffer reference equals
:func:`~workbench.stages.raster.resolve_fragments` bit for bit; every
backend equals its algorithm's reference; on scenes without cycles or
penetration (triangles in distinct planes z = const) the z-buffer, both
depth sorts and the exact reference agree; all precisions agree when
depths are far apart; the full depth sort equals the exact reference on
random tilted (penetrating, cyclic) scenes up to the pixels next to its
split lines; :func:`~workbench.exact.visibility.exact_visible` equals a
brute-force Fraction reference.  Named hard cases: the cyclic pinwheel and
the penetrating quads (the simple depth sort fails, the full one repairs
it), z-fighting, the split bound, bad input.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.exact.visibility import (ExactRaster, _exact_depths, exact_visible, visibility_error,
                                        visible_source)
from workbench.registry import get_registry
from workbench.stages import hsr as stage
from workbench.stages import raster as raster_stage
from workbench.stages.raster import (SUBPIXEL_SCALE, DepthTest, Scissor, WindowTriangles,
                                     rasterize_reference_free, resolve_fragments)
from workbench.testing.hsr import (PRECISIONS, SPLIT_LINE_PIXELS, constant_depth_stack, cyclic_scene,
                                   penetrating_scene, three_bar_cycle)

REGISTRY = get_registry()
VARIANTS = REGISTRY.variants(stage="hsr")
W, H = 16, 12


def _param(v):
    marks = () if v.available else (pytest.mark.skip(reason=v.unavailable_reason),)
    return pytest.param(v, id=v.id, marks=marks)


ALL = [_param(v) for v in VARIANTS]
ZBUFFERS = [_param(v) for v in VARIANTS if "depth_buffer" in v.tags]
PAINTERS = [_param(v) for v in VARIANTS if "painter" in v.tags]
SPLITTERS = [_param(v) for v in VARIANTS if "splits" in v.tags]
BACKEND_PAIRS = [
    pytest.param(v, REGISTRY.get(f"hsr/{v.algorithm}@reference"), id=v.id,
                 marks=() if v.available else (pytest.mark.skip(reason=v.unavailable_reason),))
    for v in VARIANTS if v.backend != "reference"
    and any(w.id == f"hsr/{v.algorithm}@reference" for w in VARIANTS)]
# the exact NumPy rasterizer, and every available raster variant
RASTERS = [pytest.param(ExactRaster(), id="exact-raster")] + [
    pytest.param(v, id=v.id, marks=() if v.available else (pytest.mark.skip(reason=v.unavailable_reason),))
    for v in REGISTRY.variants(stage="raster")]


def _raster(r):
    return r.implementation() if hasattr(r, "implementation") else r


def run(variant, tris, depth=None, raster=None, w=W, h=H):
    impl = variant.implementation() if hasattr(variant, "implementation") else variant
    return stage.visible(impl, tris, raster or ExactRaster(), Scissor.full(w, h), w, h, depth)


def src(variant, tris, depth=None, raster=None, w=W, h=H):
    return visible_source(*run(variant, tris, depth, raster, w, h))


# -- strategies ----------------------------------------------------------------

coord = st.one_of(st.floats(-3, W + 3, allow_nan=False), st.integers(-2, 4 * W + 8).map(lambda k: k / 4))


@st.composite
def scenes(draw, max_n=6, depth="any"):
    """Small batches of triangles; depth 'any' (random per vertex), 'const' (distinct
    planes z = const), or 'far' (constant, at least 1e-3 apart)."""
    n = draw(st.integers(0, max_n))
    xy = np.array(draw(st.lists(st.tuples(*[st.tuples(coord, coord)] * 3), min_size=n, max_size=n)),
                  float).reshape(n, 3, 2)
    if depth == "any":
        z = np.array(draw(st.lists(st.floats(0, 1), min_size=3 * n, max_size=3 * n))).reshape(n, 3)
    else:
        levels = draw(st.lists(st.integers(1, 999), min_size=n, max_size=n, unique=True))
        z = np.repeat(np.array(levels, float)[:, None] / 1000.0, 3, axis=1)
        if depth == "const":  # still distinct; not all round numbers
            z += np.array(draw(st.lists(st.sampled_from([0.0, 1e-9, -1e-12]), min_size=n, max_size=n)))[:, None]
    attrs = np.arange(n * 6, dtype=float).reshape(n, 3, 2)
    return WindowTriangles.from_arrays(xy, z, attrs=attrs)


# -- the z-buffer ----------------------------------------------------------------

@pytest.mark.parametrize("raster", RASTERS)
@pytest.mark.parametrize("variant", ZBUFFERS)
@given(tris=scenes(), precision=st.sampled_from(PRECISIONS))
def test_zbuffer_equals_resolve_fragments(variant, raster, tris, precision):
    r = _raster(raster)
    depth = DepthTest(precision)
    vis, shown = run(variant, tris, depth, r)
    want = resolve_fragments(raster_stage.rasterize(r, tris, Scissor.full(W, H)), W, H, depth)
    assert shown is tris
    assert np.array_equal(vis.tri, want.tri) and np.array_equal(vis.z, want.z)
    assert np.array_equal(vis.b, want.b)


@pytest.mark.parametrize("variant, reference", BACKEND_PAIRS)
@given(tris=scenes(), precision=st.sampled_from(PRECISIONS))
def test_backend_equals_reference(variant, reference, tris, precision):
    for raster in [ExactRaster()] + [v.implementation() for v in REGISTRY.variants(stage="raster", available=True)]:
        a, sa = run(variant, tris, DepthTest(precision), raster)
        b, sb = run(reference, tris, DepthTest(precision), raster)
        assert np.array_equal(a.tri, b.tri) and np.array_equal(a.z, b.z) and np.array_equal(a.b, b.b)
        for f in ("xy", "z", "inv_w", "source", "attrs"):
            assert np.array_equal(getattr(sa, f), getattr(sb, f)), f


@pytest.mark.parametrize("variant", ALL)
@given(tris=scenes(depth="const"))
def test_zbuffer_equals_depth_sort_without_cycles(variant, tris):
    """Triangles in distinct planes z = const (no cycles, no penetration): every
    variant -- z-buffer or depth sort -- shows exactly the exact reference."""
    zb = "depth_buffer" in variant.tags
    got = src(variant, tris, DepthTest("float64") if zb else None)
    assert np.array_equal(got, exact_visible(tris, None, W, H)), (tris.xy.tolist(), tris.z.tolist())


@pytest.mark.parametrize("variant", ZBUFFERS)
@given(tris=scenes(depth="far"))
def test_precisions_agree_when_far_apart(variant, tris):
    """Depths at least 1e-3 apart: every precision gives the same, exact picture."""
    ref = exact_visible(tris, None, W, H)
    for p in PRECISIONS:
        assert np.array_equal(src(variant, tris, DepthTest(p)), ref), p


def test_zfighting_hard_case():
    """A decal 2e-6 (window depth) in front of a tilted wall, drawn after it: 16-bit
    depth (step 1.5e-5) shows the wall on about 1 - 2e-6 / 1.5e-5 = 87 % of the
    pixels (where both round to one value, the earlier wall stays); 24-bit,
    float32 and float64 on none."""
    zb = REGISTRY.get("hsr/zbuffer@reference")
    xy = np.array([[[0, 0], [32, 0], [32, 32]], [[0, 0], [32, 32], [0, 32]]], float)
    z_wall = 0.6 + xy[:, :, 0] * 0.01
    tris = WindowTriangles.from_arrays(np.concatenate([xy, xy]), np.concatenate([z_wall, z_wall - 2e-6]),
                                       source=[0, 0, 1, 1])
    ref = exact_visible(tris, None, 32, 32)
    assert (ref == 1).all()
    err = {p: visibility_error(src(zb, tris, DepthTest(p), w=32, h=32), ref)["wrong_fraction"] for p in PRECISIONS}
    assert 0.8 < err["fixed16"] < 0.95 and err["fixed24"] == 0 and err["float32"] == 0 and err["float64"] == 0, err


# -- depth sort --------------------------------------------------------------------

@pytest.mark.parametrize("name, scene, simple_min", [("cyclic", cyclic_scene, 0.15),
                                                     ("three-bar", three_bar_cycle, 0.05),
                                                     ("penetrating", penetrating_scene, 0.3)])
def test_simple_depth_sort_fails_full_repairs(name, scene, simple_min):
    tris = scene()
    ref = exact_visible(tris, None, 64, 64)
    for v in VARIANTS:
        if not v.available or "painter" not in v.tags:
            continue
        err = visibility_error(src(v, tris, w=64, h=64), ref)
        if "splits" in v.tags:
            assert err["wrong_pixels"] <= SPLIT_LINE_PIXELS, (v.id, err)
            assert v.implementation().last_stats["splits"] > 0
        else:
            assert err["wrong_fraction"] > simple_min, (v.id, err)


def _centre_depths(tris, w=W, h=H) -> dict:
    """(j, i) -> [(exact depth, source), ...] of every triangle covering the centre."""
    flat = WindowTriangles(tris.xy, np.full_like(tris.z, 0.5), tris.inv_w, tris.source, tris.attrs)
    f = rasterize_reference_free(flat, Scissor.full(w, h))
    out: dict = {}
    for t, i, j, z in zip(f.tri.tolist(), f.i.tolist(), f.j.tolist(), _exact_depths(tris, f.tri, f.i, f.j)):
        out.setdefault((j, i), []).append((z, int(tris.source[t])))
    return out


def exact_tie_pixels(tris, w=W, h=H, within: Fraction = Fraction(0)) -> np.ndarray:
    """Pixels where two different sources are nearest at exactly the same depth (or,
    with ``within`` > 0, at exact depths at most that far apart)."""
    tie = np.zeros((h, w), bool)
    for (j, i), c in _centre_depths(tris, w, h).items():
        c = [(z, sid) for z, sid in c if 0 <= z < 1]
        if c:
            zmin = min(z for z, _ in c)
            tie[j, i] = len({sid for z, sid in c if z - zmin <= within}) > 1
    return tie


def edge_pixels(tris, w=W, h=H) -> np.ndarray:
    """Pixels whose centre lies exactly on the boundary of a triangle (an edge function
    of the snapped vertices is 0 there and the others are not negative)."""
    s = tris.snapped().reshape(-1, 3, 2)
    px = (np.arange(w) * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2)[None, :]
    py = (np.arange(h) * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2)[:, None]
    on = np.zeros((h, w), bool)
    for p in s.tolist():
        e = [(p[(k + 2) % 3][0] - p[(k + 1) % 3][0]) * (py - p[(k + 1) % 3][1])
             - (p[(k + 2) % 3][1] - p[(k + 1) % 3][1]) * (px - p[(k + 1) % 3][0]) for k in range(3)]
        if (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) == (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]):
            continue  # zero area: covers nothing
        for sign in (1, -1):
            inside = (sign * e[0] >= 0) & (sign * e[1] >= 0) & (sign * e[2] >= 0)
            on |= inside & ((e[0] == 0) | (e[1] == 0) | (e[2] == 0))
    return on


def far_plane_pixels(tris, w=W, h=H) -> np.ndarray:
    """Pixels some triangle covers at exact depth 1: depth sorts paint those fragments,
    the z-buffer (and the exact reference) does not (docs/conventions.md)."""
    far = np.zeros((h, w), bool)
    for (j, i), c in _centre_depths(tris, w, h).items():
        far[j, i] = any(z == 1 for z, _ in c)
    return far


#: Exact depths this close at a centre count as a tie for the depth sorts (window depths lie in
#: [0, 1]; DepthSortFull's side tests use a relative tolerance of 1e-12).
NEAR_TIE = Fraction(1, 10 ** 9)


@pytest.mark.parametrize("variant", SPLITTERS)
@given(tris=scenes(max_n=5))
def test_full_depth_sort_random_tilted(variant, tris):
    """Random tilted triangles (penetrating and cyclic ones included): the full
    depth sort equals the exact reference except (a) at centres next to a split
    line (pieces' new vertices are snapped): at most 2 per split, and (b) at
    centres where two non-coplanar triangles are nearest at exactly the same depth
    (touching, or an intersection line through the centre), where no painting
    order can honour the z-buffer's tie rule, or at depths within NEAR_TIE of each
    other: a sort's side-of-plane tests are relative to the triangle's size, so a
    vertex 1e-305 off a plane is on it (hypothesis, 'dev' profile: a triangle tilted
    by 5e-305 in depth, whose intersection line with another runs through a centre
    where the exact depths differ by 1.3e-305); and (c) at centres covered at depth
    exactly 1, which depth sorts paint and the reference does not (a vertex at z = 1
    on a centre, found by the 'thorough' profile); and (d) when something was split,
    at centres exactly on a triangle's edge: a cut's new vertex on that edge is
    snapped, which tilts the piece's edge by under 1/256 pixel and flips the tie
    rule at every centre on the edge (test_full_depth_sort_split_edge_through_centres).
    Never a fallback."""
    impl = variant.implementation()
    vis, shown = run(impl, tris)
    got, ref = visible_source(vis, shown), exact_visible(tris, None, W, H)
    wrong = (got != ref) & ~exact_tie_pixels(tris, within=NEAR_TIE) & ~far_plane_pixels(tris)
    if impl.last_stats["splits"]:
        wrong &= ~edge_pixels(tris)
    assert impl.last_stats["fallbacks"] == 0
    assert wrong.sum() <= 2 * impl.last_stats["splits"], (int(wrong.sum()), impl.last_stats, tris.xy.tolist(),
                                                          tris.z.tolist())


@pytest.mark.parametrize("variant", SPLITTERS)
def test_full_depth_sort_near_tie_on_an_intersection_line(variant):
    """Found by hypothesis: a triangle tilted by 5e-305 in depth crosses z = x - y along
    x = y, through the centre of pixel (0, 0), where the exact depths are 1.3e-305 apart.
    The sort calls the tilted one's vertices on the other's plane (no split) and may
    show either there: a near tie (NEAR_TIE), not an exact one; nowhere else wrong."""
    tris = WindowTriangles.from_arrays([[[0, 0], [0, 1], [2, 0]], [[1, 0], [0, 0], [1, 1]]],
                                       [[0.0, 0.0, 5.109969445056715e-305], [1.0, 0.0, 0.0]])
    impl = variant.implementation()
    vis, shown = run(impl, tris)
    wrong = visible_source(vis, shown) != exact_visible(tris, None, W, H)
    assert impl.last_stats["fallbacks"] == 0
    near = exact_tie_pixels(tris, within=NEAR_TIE)
    assert not exact_tie_pixels(tris)[0, 0] and near[0, 0]
    assert not (wrong & ~near).any(), np.argwhere(wrong).tolist()


@pytest.mark.parametrize("variant", SPLITTERS)
def test_full_depth_sort_split_edge_through_centres(variant):
    """Found by hypothesis ('dev' profile): the big triangle's right edge (11, 0) ->
    (6.5, 13.5), x = 11 - y / 3, runs exactly through four centres, which the tie rule
    leaves out.  Splitting it against the small tilted triangle puts a snapped vertex on
    that edge, and the pieces cover those centres: the only wrong pixels, all on it."""
    xy = [[[0, 0], [6.5, 13.5], [11, 0]], [[0, 0], [0, 1], [1, 0]]]
    tris = WindowTriangles.from_arrays(xy, [[0, 1, 0], [0, 0, 0.03125]])
    impl = variant.implementation()
    vis, shown = run(impl, tris)
    wrong = visible_source(vis, shown) != exact_visible(tris, None, W, H)
    assert impl.last_stats["splits"] >= 1 and impl.last_stats["fallbacks"] == 0, impl.last_stats
    assert not (wrong & ~edge_pixels(tris)).any(), np.argwhere(wrong).tolist()
    assert edge_pixels(tris)[[1, 4, 7, 10], [10, 9, 8, 7]].all()


@pytest.mark.parametrize("variant", SPLITTERS)
def test_full_depth_sort_tiny_depth_offsets(variant):
    """Found by hypothesis: a triangle tilted by 2.5e-278 in depth against a steep one.
    Side tests are relative to the triangle's size (the tilt is 'on the plane'), and a
    cut point that rounds onto a vertex is replanned, so no split loops until the bound."""
    xy = [[[1, 0], [0, 0], [0, 1]]] * 2
    tris = WindowTriangles.from_arrays(xy, [[2.48311901e-278, 0, 0], [0, 0, 1]])
    impl = variant.implementation()
    src(impl, tris)
    assert impl.last_stats["fallbacks"] == 0 and impl.last_stats["splits"] == 0, impl.last_stats
    # the same with a vertex far from the origin: a cut point can round onto it
    big = WindowTriangles.from_arrays(np.array(xy, float) * 4 + 2e6, [[1e-9, 0.5, 0.5], [0.5, 0.5, 0.9]])
    run(impl, big, w=8, h=8)
    assert impl.last_stats["fallbacks"] == 0, impl.last_stats


def test_split_bound_falls_back():
    """With no splits allowed, the cycle is broken by painting as is, and counted."""
    from workbench_plugins.hsr.depth_sort_full import DepthSortFull

    impl = DepthSortFull(max_splits=0)
    tris = cyclic_scene()
    err = visibility_error(src(impl, tris, w=64, h=64), exact_visible(tris, None, 64, 64))
    assert impl.last_stats["splits"] == 0 and impl.last_stats["fallbacks"] > 0 and err["wrong_pixels"] > 0


def test_full_numba_capacity_doubling():
    """The Numba ordering reruns with doubled rows when splits exhaust them: same result."""
    pytest.importorskip("numba")
    from workbench_plugins.hsr.depth_sort_full_numba import order_back_to_front

    tris = cyclic_scene()
    a = order_back_to_front(tris)
    b = order_back_to_front(tris, capacity=1)
    assert a[4] == b[4] and a[4]["splits"] > 2
    assert all(np.array_equal(x, y) for x, y in zip(a[:4], b[:4]))


@pytest.mark.parametrize("variant", PAINTERS)
def test_depth_sort_order_and_ties(variant):
    """Back to front by farthest z; equal farthest z: the earlier input ends on top."""
    tris = constant_depth_stack(5, seed=2)
    dup0 = tris.take([0])
    dup0 = WindowTriangles(dup0.xy, dup0.z, dup0.inv_w, np.array([5]), dup0.attrs)
    tris = WindowTriangles.concatenate([tris, dup0])  # a duplicate of row 0 last, source 5
    vis, shown = run(variant, tris, w=32, h=32)
    zf = shown.z.max(axis=1)
    assert np.all(np.diff(zf) <= 0)
    dup = np.nonzero(shown.z.max(axis=1) == tris.z[0].max())[0]
    assert shown.source[dup].tolist() == [5, 0]


@pytest.mark.parametrize("raster", RASTERS)
@pytest.mark.parametrize("variant", ALL)
def test_named_scenes_with_every_raster(variant, raster):
    """Each variant gives the same picture whichever (exact) raster variant it drives."""
    r = _raster(raster)
    for tris in (cyclic_scene(), penetrating_scene(), constant_depth_stack(8, 64)):
        d = DepthTest("fixed24") if "depth_buffer" in variant.tags else None
        assert np.array_equal(src(variant, tris, d, r, 64, 64), src(variant, tris, d, ExactRaster(), 64, 64))


# -- bad input -------------------------------------------------------------------

@pytest.mark.parametrize("variant", ALL)
def test_bad_input(variant):
    impl = variant.implementation()
    tris = cyclic_scene()
    with pytest.raises(InputError, match="^triangles"):
        stage.visible(impl, np.zeros((1, 3, 2)), ExactRaster(), Scissor.full(8, 8), 8, 8)
    with pytest.raises(InputError, match="^depth"):
        stage.visible(impl, tris, ExactRaster(), Scissor.full(8, 8), 8, 8, "fixed24")
    with pytest.raises(InputError, match="^scissor"):
        stage.visible(impl, tris, ExactRaster(), (0, 0, 8, 8), 8, 8)
    with pytest.raises(InputError, match="^scissor"):
        stage.visible(impl, tris, ExactRaster(), Scissor.full(9, 8), 8, 8)


# -- the exact reference -----------------------------------------------------------

@given(tris=scenes(max_n=4))
def test_exact_visible_equals_brute_force(tris):
    """Every fragment's depth as a Fraction, nearest wins, ties to the earlier."""
    flat = WindowTriangles(tris.xy, np.full_like(tris.z, 0.5), tris.inv_w, tris.source, tris.attrs)
    f = rasterize_reference_free(flat, Scissor.full(W, H))
    want = np.full((H, W), -1, np.int64)
    best = {}
    for t, i, j, z in zip(f.tri.tolist(), f.i.tolist(), f.j.tolist(), _exact_depths(tris, f.tri, f.i, f.j)):
        if 0 <= z < 1 and ((j, i) not in best or z < best[(j, i)][0]):
            best[(j, i)] = (z, t)
    for (j, i), (_, t) in best.items():
        want[j, i] = tris.source[t]
    assert np.array_equal(exact_visible(tris, None, W, H), want)


def test_exact_visible_decides_near_ties_exactly():
    """Depths 1e-15 apart (inside the float band) and exactly equal ones."""
    xy = [[[0, 0], [8, 0], [0, 8]]] * 3
    z = [[0.5 + 1e-15] * 3, [0.5] * 3, [0.5] * 3]  # the second is nearest; the third ties it
    assert set(exact_visible(WindowTriangles.from_arrays(xy, z), None, 8, 8).ravel().tolist()) == {-1, 1}
    # a far-plane fragment (z = 1) is not visible; z = 0 is
    t = WindowTriangles.from_arrays([[[0, 0], [8, 0], [0, 8]], [[0, 0], [8, 0], [8, 8]]], [[1.0] * 3, [0.0] * 3])
    assert set(exact_visible(t, None, 8, 8).ravel().tolist()) == {-1, 1}
    # exact plane depth: z = x/8 on a triangle, compared with z = 0.5 at x = 4 exactly
    a = WindowTriangles.from_arrays([[[0, 0], [8, 0], [8, 8]], [[0, 0], [8, 0], [8, 8]]],
                                    [[0.5] * 3, [0.0, 1.0, 1.0]])
    d = _exact_depths(a, np.array([1]), np.array([3]), np.array([0]))[0]
    assert d == Fraction(7, 16)


def test_visibility_error_counts_either_covered():
    e = visibility_error(np.array([[0, -1, 2, -1]]), np.array([[0, 1, -1, -1]]))
    assert e == {"wrong_fraction": 2 / 3, "wrong_pixels": 2, "pixels": 3}
    assert visibility_error(np.full((2, 2), -1), np.full((2, 2), -1))["wrong_fraction"] == 0.0
    with pytest.raises(InputError):
        visibility_error(np.zeros((2, 2)), np.zeros((2, 3)))


@pytest.mark.parametrize("variant", ALL)
def test_public_property(variant):
    """The property check the conformance suite can register (hsr_matches_exact), run
    under the loaded hypothesis profile."""
    from hypothesis import settings

    from workbench.testing.hsr import hsr_matches_exact

    hsr_matches_exact(variant, settings())
