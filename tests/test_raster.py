"""Tests of the raster stage, over every registered variant.

Properties (hypothesis): fans around a point and jittered grids sharing
edges cover every centre inside their union exactly once (the union's
coverage taken from the polyfill stage); translating a batch by whole pixels
translates its fragments bit for bit; reversing the vertex order keeps the
coverage and reverses the barycentrics; every variant equals the stage's
reference variant bit for bit (fragments, order, barycentrics, depth); the
fused ``resolve`` equals ``rasterize`` + ``resolve_fragments``; coverage
equals the polyfill stage's on the same triangles.  Named cases: bad input,
vertices on centres, zero area, the JIT cache.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.registry import get_registry
from workbench.stages import polyfill as pstage
from workbench.stages import raster as stage
from workbench.stages.polyfill import Polygons
from workbench.stages.raster import (DEPTH_PRECISIONS, MAX_WINDOW_COORD, DepthTest, Scissor,
                                     WindowTriangles, resolve_fragments, signed_area2)

REGISTRY = get_registry()
VARIANTS = REGISTRY.variants(stage="raster")
REFERENCE = REGISTRY.get(REGISTRY.stage("raster").reference)
W, H = 24, 20


def _param(v):
    marks = () if v.available else (pytest.mark.skip(reason=v.unavailable_reason),)
    return pytest.param(v, id=v.id, marks=marks)


ALL = [_param(v) for v in VARIANTS]
OTHERS = [_param(v) for v in VARIANTS if v.id != REFERENCE.id]


def raster(variant, tris, scissor=Scissor.full(W, H)):
    return stage.rasterize(variant.implementation(), tris, scissor).check(tris, scissor)


def coverage_count(frags, width=W, height=H):
    count = np.zeros((height, width), int)
    np.add.at(count, (frags.j, frags.i), 1)
    return count


def polyfill_mask(xy, width=W, height=H, p=0):
    impl = REGISTRY.default("polyfill").implementation()
    polys = Polygons.from_contours([[np.asarray(c).tolist()] for c in xy], "nonzero")
    return pstage.fill(impl, polys, width, height).mask(width, height, p)


# -- strategies ----------------------------------------------------------------
def grid_coord(lo, hi, den=16):
    """Floats on a 1/den pixel grid (exact under translation, many centre ties)."""
    return st.integers(int(lo * den), int(hi * den)).map(lambda k: k / den)


@st.composite
def triangle_batch(draw, max_n=8, den=16):
    n = draw(st.integers(1, max_n))
    xy = draw(st.lists(st.tuples(*[grid_coord(-3, W + 3, den)] * 6), min_size=n, max_size=n))
    z = draw(st.lists(st.tuples(*[grid_coord(-0.25, 1.25, 64)] * 3), min_size=n, max_size=n))
    return WindowTriangles.from_arrays(np.array(xy).reshape(n, 3, 2), np.array(z))


@st.composite
def fan(draw):
    """A fan around an interior point: star-shaped ring, its triangles CCW."""
    k = draw(st.integers(3, 12))
    cx, cy = draw(grid_coord(8, 16)), draw(grid_coord(7, 13))
    gaps = np.array(draw(st.lists(st.floats(0.3, 1.0), min_size=k, max_size=k)))
    ang = np.cumsum(gaps) / gaps.sum() * 2 * np.pi + draw(st.floats(0, 6.3))
    rad = np.array(draw(st.lists(st.floats(3, 9), min_size=k, max_size=k)))
    ring = np.round(np.stack([cx + rad * np.cos(ang), cy + rad * np.sin(ang)], 1) * 16) / 16
    tris = np.stack([np.broadcast_to([cx, cy], (k, 2)), ring, np.roll(ring, -1, 0)], 1)
    return tris, ring


@st.composite
def grid_mesh(draw):
    """A jittered nx x ny grid of quads split along either diagonal."""
    nx, ny = draw(st.integers(2, 5)), draw(st.integers(2, 5))
    sx, sy = (W - 2) / nx, (H - 2) / ny
    jit = np.array(draw(st.lists(grid_coord(-0.3, 0.3), min_size=2 * (nx + 1) * (ny + 1),
                                 max_size=2 * (nx + 1) * (ny + 1)))).reshape(ny + 1, nx + 1, 2)
    gx, gy = np.meshgrid(1 + sx * np.arange(nx + 1), 1 + sy * np.arange(ny + 1))
    pts = np.stack([gx, gy], -1) + jit * np.array([sx, sy])
    pts = np.round(pts * 16) / 16
    flips = draw(st.lists(st.booleans(), min_size=nx * ny, max_size=nx * ny))
    tris = []
    for a in range(ny):
        for b in range(nx):
            p00, p10, p01, p11 = pts[a, b], pts[a, b + 1], pts[a + 1, b], pts[a + 1, b + 1]
            tris += ([[p00, p10, p11], [p00, p11, p01]] if flips[a * nx + b]
                     else [[p00, p10, p01], [p10, p11, p01]])
    boundary = np.concatenate([pts[0, :], pts[1:, -1], pts[-1, -2::-1], pts[-2:0:-1, 0]])
    return np.array(tris), boundary


# -- watertightness ------------------------------------------------------------
@pytest.mark.parametrize("variant", ALL)
@given(case=fan())
def test_fan_covers_each_inside_centre_once(variant, case):
    tris, ring = case
    wt = WindowTriangles.from_arrays(tris)
    assume(np.all(signed_area2(wt) > 0))
    count = coverage_count(raster(variant, wt))
    assert count.max() <= 1
    np.testing.assert_array_equal(count == 1, polyfill_mask([ring]))


@pytest.mark.parametrize("variant", ALL)
@given(case=grid_mesh())
def test_grid_covers_each_inside_centre_once(variant, case):
    tris, boundary = case
    wt = WindowTriangles.from_arrays(tris)
    assume(np.all(signed_area2(wt) > 0))
    count = coverage_count(raster(variant, wt))
    assert count.max() <= 1
    np.testing.assert_array_equal(count == 1, polyfill_mask([boundary]))


# -- invariances ---------------------------------------------------------------
@pytest.mark.parametrize("variant", ALL)
@given(tris=triangle_batch(), di=st.integers(-40, 40), dj=st.integers(-40, 40))
def test_translation_by_whole_pixels(variant, tris, di, dj):
    base = 40  # keep both scissors at non-negative pixels
    a = raster(variant, WindowTriangles.from_arrays(tris.xy + base, tris.z),
               Scissor(base, base, W + base, H + base))
    b = raster(variant, WindowTriangles.from_arrays(tris.xy + [base + di, base + dj], tris.z),
               Scissor(base + di, base + dj, W + base + di, H + base + dj))
    np.testing.assert_array_equal(a.tri, b.tri)
    np.testing.assert_array_equal(a.i + di, b.i)
    np.testing.assert_array_equal(a.j + dj, b.j)
    np.testing.assert_array_equal(a.b, b.b)
    np.testing.assert_array_equal(a.z, b.z)


@pytest.mark.parametrize("variant", ALL)
@given(tris=triangle_batch())
def test_reversal_keeps_coverage(variant, tris):
    rev = WindowTriangles.from_arrays(tris.xy[:, ::-1], tris.z[:, ::-1])
    a, b = raster(variant, tris), raster(variant, rev)
    # the depth may round differently (summed in the other order) at z = 0 or 1
    keep_a = np.isin(np.arange(a.n), np.nonzero((a.z > 1e-12) & (a.z < 1 - 1e-12))[0])
    keys = lambda f: f.tri * (1 << 40) + f.j * (1 << 20) + f.i  # noqa: E731
    inner = keys(a)[keep_a]
    assert np.isin(inner, keys(b)).all()
    sel = np.isin(keys(b), inner)
    np.testing.assert_array_equal(a.b[keep_a], b.b[sel][:, ::-1])
    np.testing.assert_allclose(a.z[keep_a], b.z[sel], rtol=0, atol=1e-15)


# -- backends and variants agree -----------------------------------------------
@pytest.mark.parametrize("variant", OTHERS)
@given(tris=triangle_batch(max_n=12, den=4))
def test_equals_reference_bit_for_bit(variant, tris):
    want, got = raster(REFERENCE, tris), raster(variant, tris)
    for name in ("tri", "i", "j", "b", "z"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)


@pytest.mark.parametrize("variant", ALL)
@given(tris=triangle_batch(max_n=12, den=4), precision=st.sampled_from((None,) + DEPTH_PRECISIONS),
       inset=st.integers(0, 4))
def test_fused_resolve_equals_rasterize_then_resolve(variant, tris, precision, inset):
    depth = None if precision is None else DepthTest(precision)
    sc = Scissor(inset, inset // 2, W - inset, H)
    frags = raster(variant, tris, sc)
    want = resolve_fragments(frags, W, H + 3, depth)
    got = stage.resolve(variant.implementation(), tris, sc, W, H + 3, depth)
    for name in ("tri", "b", "z"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)


@pytest.mark.parametrize("variant", ALL)
@given(tris=triangle_batch(max_n=6))
def test_equals_polyfill_stage(variant, tris):
    flat = WindowTriangles.from_arrays(tris.xy)  # z = 0.5: nothing discarded by depth
    frags = raster(variant, flat)
    for t in range(flat.n):
        got = np.zeros((H, W), bool)
        sel = frags.tri == t
        got[frags.j[sel], frags.i[sel]] = True
        np.testing.assert_array_equal(got, polyfill_mask([flat.xy[t]]), err_msg=str(flat.xy[t].tolist()))


# -- named cases ---------------------------------------------------------------
@pytest.mark.parametrize("variant", ALL)
def test_vertices_on_centres_and_zero_area(variant):
    tris = WindowTriangles.from_arrays([[[0.5, 0.5], [3.5, 0.5], [0.5, 3.5]],
                                        [[3.5, 0.5], [3.5, 3.5], [0.5, 3.5]],
                                        [[0.5, 0.5], [2.5, 2.5], [4.5, 4.5]]])
    f = raster(variant, tris, Scissor(0, 0, 5, 5))
    got = sorted(zip(f.tri.tolist(), f.j.tolist(), f.i.tolist()))
    assert got == [(0, 0, 0), (0, 0, 1), (0, 0, 2), (0, 1, 0), (0, 1, 1), (0, 2, 0),
                   (1, 1, 2), (1, 2, 1), (1, 2, 2)]
    assert f.b[0].tolist() == [1.0, 0.0, 0.0]


@pytest.mark.parametrize("variant", ALL)
def test_bad_input(variant):
    impl = variant.implementation()
    ok = WindowTriangles.from_arrays([[[0, 0], [4, 0], [0, 4]]])
    with pytest.raises(InputError, match="triangles.xy"):
        WindowTriangles.from_arrays([[[0, 0], [np.nan, 0], [0, 4]]])
    with pytest.raises(InputError, match="triangles.xy"):
        WindowTriangles.from_arrays([[[0, 0], [2.0 * MAX_WINDOW_COORD, 0], [0, 4]]])
    with pytest.raises(InputError, match="inv_w"):
        WindowTriangles.from_arrays([[[0, 0], [4, 0], [0, 4]]], inv_w=[[1, 0, 1]])
    with pytest.raises(InputError, match="scissor"):
        stage.resolve(impl, ok, Scissor(0, 0, 8, 8), 4, 4, None)
    with pytest.raises(InputError, match="depth"):
        stage.resolve(impl, ok, Scissor(0, 0, 4, 4), 4, 4, "less")
    with pytest.raises(InputError, match="triangles"):
        stage.rasterize(impl, ok.xy, Scissor(0, 0, 4, 4))
    assert stage.rasterize(impl, ok, Scissor(0, 0, 0, 4)).n == 0


def test_numba_kernels_are_cached():
    """cache=True leaves index files beside the modules (a second process loads them)."""
    pytest.importorskip("numba")
    from pathlib import Path

    import workbench_plugins.raster as pkg

    for v in VARIANTS:
        if v.backend == "numba":
            stage.resolve(v.implementation(), WindowTriangles.from_arrays([[[0, 0], [4, 0], [0, 4]]]),
                          Scissor(0, 0, 4, 4), 4, 4, DepthTest())
    names = [p.name for p in (Path(pkg.__file__).parent / "__pycache__").glob("*.nbi")]
    assert any(n.startswith("edge_function_numba") for n in names), names
    assert any(n.startswith("scanline_numba") for n in names), names


NUMBA_EF = [_param(v) for v in VARIANTS if v.id == "raster/edge_function@numba"]


@pytest.mark.parametrize("variant", NUMBA_EF)
@given(tris=triangle_batch(max_n=12, den=4), precision=st.sampled_from((None, "fixed24", "float32")),
       shifts=st.sampled_from([(2, 2), (3, 1), (4, 4), (5, 5), (None, 0), (None, 3)]))
def test_tile_shape_and_threads_do_not_change_resolve(variant, tris, precision, shifts):
    """The fused resolve is the same for any tile shape and thread count."""
    import numba

    impl = variant.implementation()
    depth = None if precision is None else DepthTest(precision)
    sc = Scissor(1, 0, W - 1, H)
    want = stage.resolve(impl, tris, sc, W, H, depth)
    other = type(impl)(*shifts)
    old = numba.get_num_threads()
    try:
        for n in {1, min(2, numba.config.NUMBA_NUM_THREADS)}:
            numba.set_num_threads(n)
            got = stage.resolve(other, tris, sc, W, H, depth)
            for name in ("tri", "b", "z"):
                np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    finally:
        numba.set_num_threads(old)
