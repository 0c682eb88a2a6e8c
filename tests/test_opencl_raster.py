"""The OpenCL triangle path (issue 5): raster, z-buffer and shading parity with the Numba twins.

Parametrised over the registry: every ``raster``, ``hsr`` and ``shade``
variant of backend ``opencl`` is compared with its ``numba`` twin (and the
reference) on the same inputs.  Integer outputs (fragments, triangle ids)
and the raster's floats (barycentrics, depths) must be identical; lighting
within the variant's stated ``tolerance``.  Covered beyond the contract
checks (tests/test_*_contract.py run those on these variants too):

* random batches, fragments and the fused resolve at every depth precision
  and in painter's order (also a hypothesis property);
* heavy overdraw: 2,000 triangles all covering one 64 x 64 region, at random
  and at equal depths, through both race-free formulations (the fused
  resolve's tiles, and the atomic fragment z-buffer of ``hsr/zbuffer@opencl``
  with its packed word and its two-pass float64 path): exactly the
  reference's triangle ids and depths, no lost or torn write;
* hard cases: vertices on pixel centres, zero area, coordinates near
  MAX_WINDOW_COORD, empty batches and scissors;
* the whole pipeline: ``Renderer`` with the OpenCL raster, hsr and shade
  variants on examples/3d gives the Numba chain's Frame.source and colours
  within tolerance.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench import opencl as ocl
from workbench.errors import InputError
from workbench.exact.visibility import ExactRaster
from workbench.registry import get_registry
from workbench.stages import hsr as hsr_stage
from workbench.stages import raster as stage
from workbench.stages import shade as shade_stage
from workbench.stages.raster import (DEPTH_PRECISIONS, MAX_WINDOW_COORD, DepthTest, Scissor, WindowTriangles,
                                     resolve_fragments)
from workbench.stages.shade import Lights, Materials, lighting

REG = get_registry()
ROOT = Path(__file__).resolve().parent.parent
DEPTHS = [None] + [DepthTest(p) for p in DEPTH_PRECISIONS]

pytestmark = pytest.mark.skipif(bool(ocl.unavailable_reason()),
                                reason=f"OpenCL unavailable: {ocl.unavailable_reason()}")


def _params(stage_name: str):
    out = []
    for v in REG.variants(stage=stage_name, backend="opencl"):
        twin = REG.get(f"{v.stage}/{v.algorithm}@numba")
        marks = [] if (v.available and twin.available) else [pytest.mark.skip(reason="variant unavailable")]
        out.append(pytest.param(v, twin, id=v.id, marks=marks))
    return out


def _available(params):
    """The OpenCL variants of ``params`` that can run."""
    return [p.values[0] for p in params if not p.marks]


RASTER = _params("raster")
HSR = _params("hsr")
SHADE = _params("shade")


class FragmentsOnly:
    """A raster implementation without a fused resolve (forces the fragment path)."""

    def __init__(self, impl):
        self.impl = impl

    def rasterize(self, tris, scissor):
        return self.impl.rasterize(tris, scissor)


def _random(n: int, seed: int, size: int = 48, z_lo=-0.2, z_hi=1.2, grid=0.0) -> WindowTriangles:
    rng = np.random.default_rng(seed)
    c = rng.uniform(-4, size + 4, (n, 1, 2))
    xy = c + rng.normal(0, rng.uniform(0.5, 12, (n, 1, 1)), (n, 3, 2))
    if grid:
        xy = np.round(xy / grid) * grid
    z = rng.uniform(z_lo, z_hi, (n, 3))
    z[::5] = np.round(z[::5] * 4) / 4  # exact ties at every precision
    return WindowTriangles.from_arrays(xy, z)


def _same_fragments(a, b, what: str) -> None:
    for f in ("tri", "i", "j", "b", "z"):
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and np.array_equal(x, y), f"{what}: fragments differ in {f}"


def _same_visibility(a, b, what: str, fields=("tri", "z", "b")) -> None:
    for f in fields:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape and x.dtype == y.dtype, f"{what}: {f} shape/dtype {x.shape} {y.shape}"
        if not np.array_equal(x, y):
            bad = np.argwhere((x != y).reshape(x.shape[0], x.shape[1], -1).any(-1))
            raise AssertionError(f"{what}: {f} differs at {len(bad)} pixels, first (j, i) {bad[0].tolist()}")


# -- raster ------------------------------------------------------------------

@pytest.mark.parametrize("variant, twin", RASTER)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_raster_matches_numba_twin(variant, twin, seed):
    """Random batches (quarter-pixel grid for ties on even seeds) with a scissor
    inside a larger buffer: fragments equal the reference's and the twin's, every
    resolve the twin's, bit for bit."""
    tris = _random(300, seed, grid=0.25 if seed % 2 == 0 else 0.0)
    impl, ref = variant.implementation(), twin.implementation()
    reference = REG.get(f"raster/{variant.algorithm}@reference").implementation()
    for sc, w, h in ((Scissor.full(48, 40), 48, 40), (Scissor(5, 3, 41, 29), 50, 33)):
        got = stage.rasterize(impl, tris, sc)
        _same_fragments(got, stage.rasterize(ref, tris, sc), f"seed {seed} {sc} (twin)")
        _same_fragments(got, stage.rasterize(reference, tris, sc), f"seed {seed} {sc} (reference)")
        for d in DEPTHS:
            _same_visibility(stage.resolve(impl, tris, sc, w, h, d), stage.resolve(ref, tris, sc, w, h, d),
                             f"resolve seed {seed} {sc} depth {d}")


@pytest.mark.parametrize("variant, twin", RASTER)
@given(coords=st.lists(st.integers(-40, 300), min_size=6, max_size=60),
       zs=st.lists(st.integers(-2, 10), min_size=3, max_size=30))
def test_raster_property_matches_numba(variant, twin, coords, zs):
    """Vertices on an eighth-pixel grid (ties on edges and centres), depths on a
    coarse grid (ties in depth): fragments and fixed16 / float64 resolves agree."""
    n = min(len(coords) // 6, len(zs) // 3)
    if n == 0:
        return
    xy = np.array(coords[:6 * n], float).reshape(n, 3, 2) / 8.0
    z = np.array(zs[:3 * n], float).reshape(n, 3) / 8.0
    tris = WindowTriangles.from_arrays(xy, z)
    impl, ref = variant.implementation(), twin.implementation()
    sc = Scissor.full(32, 24)
    _same_fragments(stage.rasterize(impl, tris, sc), stage.rasterize(ref, tris, sc), "property")
    for d in (None, DepthTest("fixed16"), DepthTest("float64")):
        _same_visibility(stage.resolve(impl, tris, sc, 32, 24, d), stage.resolve(ref, tris, sc, 32, 24, d),
                         f"property depth {d}")


@pytest.mark.parametrize("variant, twin", RASTER)
def test_resolve_independent_of_tile_shape(variant, twin):
    """Square and narrow tiles (several per row) give the full-width bands' result."""
    impl = variant.implementation()
    kind = type(impl)
    try:
        shaped = [kind(shift_x=sx, shift_y=sy) for sx, sy in ((3, 3), (5, 2), (4, 6))]
    except TypeError:
        pytest.skip(f"{variant.id} has no tile-shape parameters")
    tris = _random(200, 9, size=60)
    sc = Scissor(1, 2, 57, 49)
    for d in DEPTHS:
        want = stage.resolve(impl, tris, sc, 61, 50, d)
        for other in shaped:
            _same_visibility(stage.resolve(other, tris, sc, 61, 50, d), want,
                             f"tiles {other.shift_x}x{other.shift_y} depth {d}")


def _hard_cases():
    big = float(MAX_WINDOW_COORD)
    return [
        ("vertices on centres", [[[2.5, 1.5], [30.5, 1.5], [2.5, 20.5]], [[30.5, 20.5], [2.5, 20.5], [30.5, 1.5]]]),
        ("zero area", [[[1, 1], [5, 5], [9, 9]], [[3.5, 3.5]] * 3, [[1, 1], [9, 1], [5, 1.001]]]),
        ("huge", [[[-big, -big], [big, big], [-big, big]], [[-big, -big], [big, -big], [big, big]],
                  [[-big, 7.5], [big, 7.5 + 1e-3], [-big, 9.5]], [[11.5, -big], [12.5, big], [11.5, big]]]),
        ("huge with a small one on top", [[[-big, -big], [big, -big], [0, big]], [[3, 3], [20, 4], [8, 18]]]),
    ]


@pytest.mark.parametrize("variant, twin", RASTER)
@pytest.mark.parametrize("name, xy", _hard_cases(), ids=[c[0] for c in _hard_cases()])
def test_raster_hard_cases(variant, twin, name, xy):
    n = len(xy)
    tris = WindowTriangles.from_arrays(np.array(xy, float), np.linspace(0.2, 0.8, 3 * n).reshape(n, 3))
    impl, ref = variant.implementation(), twin.implementation()
    for sc in (Scissor.full(32, 24), Scissor(3, 2, 17, 11)):
        _same_fragments(stage.rasterize(impl, tris, sc), stage.rasterize(ref, tris, sc), f"{name} {sc}")
        for d in DEPTHS:
            _same_visibility(stage.resolve(impl, tris, sc, 32, 24, d), stage.resolve(ref, tris, sc, 32, 24, d),
                             f"{name} {sc} depth {d}")


@pytest.mark.parametrize("variant, twin", RASTER)
def test_raster_empty(variant, twin):
    impl = variant.implementation()
    tris = _random(10, 3)
    assert stage.rasterize(impl, WindowTriangles.empty(), Scissor.full(8, 8)).n == 0
    assert stage.rasterize(impl, tris, Scissor(4, 4, 4, 9)).n == 0
    for d in (None, DepthTest()):
        v = stage.resolve(impl, tris, Scissor(4, 4, 4, 9), 12, 10, d)
        assert not v.covered().any()
        v = stage.resolve(impl, WindowTriangles.empty(), Scissor.full(12, 10), 12, 10, d)
        assert not v.covered().any()


# -- heavy overdraw: both race-free formulations -----------------------------

def _overdraw(equal: bool, n: int = 2000, seed: int = 7) -> WindowTriangles:
    """n triangles all covering the 64 x 64 region [8, 72)^2 (each contains it,
    vertices jittered around a larger triangle), at random depths or all at
    one depth (every pixel a 2,000-way tie: the first triangle must win)."""
    rng = np.random.default_rng(seed)
    base = np.array([[0.0, 0.0], [160.0, 0.0], [0.0, 160.0]])
    xy = base + rng.uniform(-6, 0, (n, 3, 2)) * np.array([[1, 1], [-1, 1], [1, -1]])
    xy[1::2] = xy[1::2, ::-1]  # half of them clockwise
    z = np.full((n, 3), 0.375) if equal else rng.uniform(0.05, 0.95, (n, 3))
    return WindowTriangles.from_arrays(xy + 8.0, z)


OVERDRAW_SCISSOR = Scissor(8, 8, 72, 72)


@functools.lru_cache(maxsize=1)
def _overdraw_case(equal: bool):
    """(triangles, fragments, {precision: (tri, z) expected}) of an overdraw batch.

    Every triangle covers every centre of the 64 x 64 scissor and fragments
    come by triangle, then row, then column, so the quantised depths reshape
    to (triangles, pixels); the sequential less-test keeps, per pixel, the
    first triangle of least stored depth: ``argmin`` along the triangles
    (NumPy returns the first minimum).  Painter's order keeps the last one."""
    tris = _overdraw(equal)
    frags = stage.rasterize(REG.get("raster/edge_function@numba").implementation(), tris, OVERDRAW_SCISSOR)
    # every triangle covers every centre of the scissor: the fragments are (triangle, row, column)
    jj, ii = np.mgrid[8:72, 8:72]
    assert np.array_equal(frags.i.reshape(tris.n, -1), np.broadcast_to(ii.ravel(), (tris.n, 4096)))
    assert np.array_equal(frags.j.reshape(tris.n, -1), np.broadcast_to(jj.ravel(), (tris.n, 4096)))
    n = tris.n
    assert frags.n == n * 64 * 64
    expected = {}
    for d in DEPTHS:
        tri = np.full((80, 80), -1, np.int64)
        z = np.full((80, 80), 1.0 if d is None else d.quantize(1.0))
        zq = (frags.z if d is None else d.quantize(frags.z)).reshape(n, 64, 64)
        assert d is None or np.all(zq < z[0, 0])
        win = np.full((64, 64), n - 1) if d is None else np.argmin(zq, axis=0)
        tri[8:72, 8:72] = win
        z[8:72, 8:72] = np.take_along_axis(zq, win[None], axis=0)[0]
        expected[None if d is None else d.precision] = (tri, z)
    return tris, frags, expected


def _same_ids_depths(vis, want, what):
    tri, z = want
    assert np.array_equal(vis.tri, tri), f"{what}: {int((vis.tri != tri).sum())} pixels show another triangle"
    assert np.array_equal(vis.z, z), f"{what}: {int((vis.z != z).sum())} stored depths differ"


class CachedFragments:
    """A raster implementation returning given fragments (no fused resolve)."""

    def __init__(self, frags):
        self.frags = frags

    def rasterize(self, tris, scissor):
        return self.frags


@pytest.mark.parametrize("equal", [False, True], ids=["random-depths", "equal-depths"])
def test_overdraw_both_formulations(equal):
    """2,000 triangles over one 64 x 64 region, every precision and painter's order:
    the fused resolve's tiles (every OpenCL raster variant) and the atomic
    fragment z-buffer (every OpenCL hsr variant: packed word, two passes for
    float64 and, forced, for the others) keep exactly the sequential loop's
    triangle, stored depth and barycentrics at every pixel.  With equal depths
    every pixel is a 2,000-way tie that the first triangle must win (float64:
    the interpolated depths differ by rounding, the oracle decides)."""
    tris, frags, expected = _overdraw_case(equal)
    sc = OVERDRAW_SCISSOR
    for v in _available(RASTER):
        impl = v.implementation()
        for d in DEPTHS:
            want = expected[None if d is None else d.precision]
            got = stage.resolve(impl, tris, sc, 80, 80, d)
            _same_ids_depths(got, want, f"{v.id} overdraw equal={equal} depth {d}")
            if equal and d is not None and d.precision != "float64":
                assert np.all(got.tri[8:72, 8:72] == 0), "a tie must keep the first triangle"
            if d is None:
                assert np.all(got.tri[8:72, 8:72] == tris.n - 1), "painter's order: the last one shows"
    jj, ii = np.mgrid[0:64, 0:64]
    for v in _available(HSR):
        impl = v.implementation()
        for d in DEPTHS[1:]:
            want = expected[d.precision]
            vis, shown = hsr_stage.visible(impl, tris, CachedFragments(frags), sc, 80, 80, d)
            assert shown is tris
            _same_ids_depths(vis, want, f"{v.id} atomic overdraw equal={equal} depth {d}")
            f = vis.tri[8:72, 8:72] * 4096 + jj * 64 + ii  # the winner's fragment index
            assert np.array_equal(vis.b[8:72, 8:72], frags.b[f]), f"{v.id}: barycentrics of the winners"
            if equal and d.precision != "float64":
                assert np.all(vis.tri[8:72, 8:72] == 0), "a tie must keep the first triangle"
            if hasattr(impl, "fragments") and d.precision in ("float32", "fixed16"):
                forced = impl.fragments.resolve(frags, 80, 80, d, force_two_pass=True)
                _same_ids_depths(forced, want, f"{v.id} two-pass overdraw equal={equal} depth {d}")
        if hasattr(impl, "fragments"):  # painter's order through the fragment path
            _same_ids_depths(impl.fragments.resolve(frags, 80, 80, None), expected[None],
                             f"{v.id} atomic last write")
            cas = type(impl.fragments)(force_cas=True)  # the compare-and-swap fallback
            for d in (DEPTHS[0], DEPTHS[2], DEPTHS[4]):
                _same_ids_depths(cas.resolve(frags, 80, 80, d), expected[None if d is None else d.precision],
                                 f"{v.id} compare-and-swap depth {d}")


@pytest.mark.parametrize("variant, twin", HSR)
@given(coords=st.lists(st.integers(-16, 150), min_size=6, max_size=72),
       zs=st.lists(st.integers(-1, 9), min_size=3, max_size=36))
def test_atomic_zbuffer_property(variant, twin, coords, zs):
    """The fragment path on random overlapping triangles with depths on a coarse
    grid (ties at every precision): resolve_fragments exactly, packed and two-pass."""
    n = min(len(coords) // 6, len(zs) // 3)
    if n == 0:
        return
    xy = np.array(coords[:6 * n], float).reshape(n, 3, 2) / 6.0
    tris = WindowTriangles.from_arrays(xy, np.array(zs[:3 * n], float).reshape(n, 3) / 8.0)
    frags = stage.rasterize(REG.get("raster/edge_function@reference").implementation(), tris, Scissor.full(24, 20))
    impl = variant.implementation()
    for d in DEPTHS[1:]:
        want = resolve_fragments(frags, 24, 20, d)
        vis, _ = hsr_stage.visible(impl, tris, CachedFragments(frags), Scissor.full(24, 20), 24, 20, d)
        _same_visibility(vis, want, f"atomic depth {d}")
        if hasattr(impl, "fragments"):
            _same_visibility(impl.fragments.resolve(frags, 24, 20, d, force_two_pass=True), want,
                             f"two-pass depth {d}")


@pytest.mark.parametrize("variant, twin", HSR)
def test_hsr_matches_numba_twin(variant, twin):
    """Every precision, with the fused OpenCL raster, the exact rasterizer (no
    fused path) and a scissor: the Numba twin's visibility exactly."""
    tris = _random(400, 11, size=40)
    impl, ref = variant.implementation(), twin.implementation()
    rasters = [ExactRaster(), FragmentsOnly(REG.get("raster/edge_function@numba").implementation())]
    rasters += [v.implementation() for v in _available(RASTER)]
    for raster in rasters:
        for sc in (Scissor.full(40, 40), Scissor(3, 5, 30, 37)):
            for d in DEPTHS[1:]:
                a, _ = hsr_stage.visible(impl, tris, raster, sc, 44, 40, d)
                b, _ = hsr_stage.visible(ref, tris, raster, sc, 44, 40, d)
                _same_visibility(a, b, f"{type(raster).__name__} {sc} depth {d}")


@pytest.mark.parametrize("variant, twin", HSR)
def test_hsr_empty(variant, twin):
    impl = variant.implementation()
    for tris in (WindowTriangles.empty(), WindowTriangles.from_arrays([[[1, 1], [5, 5], [9, 9]]])):
        vis, _ = hsr_stage.visible(impl, tris, ExactRaster(), Scissor.full(12, 9), 12, 9, DepthTest())
        assert (vis.tri == -1).all() and (vis.z == DepthTest().quantize(1.0)).all()
    vis, _ = hsr_stage.visible(impl, _random(5, 1), ExactRaster(), Scissor.full(0, 0), 0, 0, DepthTest())
    assert vis.tri.shape == (0, 0)


# -- shading -----------------------------------------------------------------

def _lights(rng):
    return Lights.from_list([
        dict(kind="ambient", ambient=(0.2, 0.1, 0.05)),
        dict(kind="point", position=tuple(rng.uniform(-3, 3, 3)), diffuse=(0.9, 0.8, 0.7),
             specular=(1, 1, 1), attenuation=(1.0, 0.3, 0.05)),
        dict(kind="spot", position=(0, 0, 2), direction=(0, 0, -1), cutoff=35.0, exponent=3.5,
             diffuse=(0.5, 0.6, 0.9), specular=(0.4, 0.4, 0.4), ambient=(0.05, 0.05, 0.05)),
        dict(kind="spot", position=(1, 1, 1), direction=(-1, -1, -1.5), cutoff=90.0, exponent=0.0,
             diffuse=(0.3, 0.3, 0.3)),
        dict(kind="spot", position=(-1, 2, 0), cutoff=180.0, diffuse=(0.2, 0.2, 0.2), specular=(0.5, 0.5, 0.5)),
        dict(kind="distant", direction=(0.3, -1, -0.5), diffuse=(0.4, 0.4, 0.4), specular=(0.6, 0.6, 0.6)),
    ])


def _shade_inputs(n: int, seed: int):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-2, 2, (n, 3)) - [0, 0, 3]
    nrm = rng.normal(size=(n, 3)) * rng.uniform(0.1, 10, (n, 1))  # not unit: the variant normalises
    pts[0] = [0, 0, 0]          # at the eye: no specular term
    pts[1] = [0, 0, 2]          # at the spot light
    nrm[2] = [0, 0, 1e-150]     # tiny but non-zero
    mats = Materials.from_list([
        dict(ambient=(0.2, 0.1, 0.1), diffuse=(0.7, 0.2, 0.2), specular=(0.6, 0.6, 0.6), shininess=40.0),
        dict(ambient=(0.1, 0.2, 0.1), diffuse=(0.2, 0.7, 0.2), specular=(0.3, 0.3, 0.3), shininess=0.0,
             emissive=(0.05, 0.0, 0.1)),
        dict(diffuse=(0.5, 0.5, 0.5), specular=(1, 1, 1), shininess=0.5),
    ])
    return pts, nrm, rng.integers(0, 3, n), mats, _lights(rng)


@pytest.mark.parametrize("variant, twin", SHADE)
@pytest.mark.parametrize("reflection", ["phong", "blinn"])
def test_shade_matches_reference_and_twin(variant, twin, reflection):
    impl, ref = variant.implementation(), twin.implementation()
    assert impl.frequency == ref.frequency
    tol = impl.tolerance
    assert 0 < tol <= 1e-12
    pts, nrm, mat, mats, lights = _shade_inputs(5000, 4)
    got = shade_stage.light(impl, pts, nrm, mat, mats, lights, reflection)
    unit = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    want = lighting(pts, unit, mat, mats, lights, reflection)
    twin_out = shade_stage.light(ref, pts, nrm, mat, mats, lights, reflection)
    for name, w in (("reference", want), ("numba twin", twin_out)):
        err = np.abs(got - w) / np.maximum(1.0, np.abs(w))
        assert err.max() <= tol, f"{variant.id} vs {name} ({reflection}): {err.max():.3g} > {tol}"
    assert np.array_equal(got[0], want[0]) or np.abs(got[0] - want[0]).max() <= tol


@pytest.mark.parametrize("variant, twin", SHADE)
def test_shade_bad_input_and_empty(variant, twin):
    impl = variant.implementation()
    pts, nrm, mat, mats, lights = _shade_inputs(50, 5)
    assert shade_stage.light(impl, pts[:0], nrm[:0], mat[:0], mats, lights).shape == (0, 3)
    none = shade_stage.light(impl, pts, nrm, mat, mats, Lights.from_list([]))
    assert np.array_equal(none, mats.emissive[mat])
    for arg, mutate in (("points", lambda p, n, m: p.__setitem__((7, 1), np.inf)),
                        ("normals", lambda p, n, m: n.__setitem__(9, 0.0)),
                        ("normals", lambda p, n, m: n.__setitem__((9, 2), np.nan)),
                        ("material", lambda p, n, m: m.__setitem__(11, mats.n)),
                        ("material", lambda p, n, m: m.__setitem__(12, -1))):
        p, n, m = pts.copy(), nrm.copy(), mat.copy()
        mutate(p, n, m)
        if getattr(impl, "checks_rows", False):  # the kernel's own check reports the row...
            assert impl.light(p, n, m, mats, lights, "phong") is None
        with pytest.raises(InputError) as exc:  # ...and the boundary names the argument
            shade_stage.light(impl, p, n, m, mats, lights, "phong")
        assert exc.value.argument == arg


# -- the whole pipeline ------------------------------------------------------

OPENCL_CHAIN = {"raster": "edge_function@opencl", "hsr": "zbuffer@opencl", "shade": "phong@opencl"}


@pytest.mark.parametrize("scene_file, shading", [("sphere.toml", "phong"), ("sphere.toml", "gouraud"),
                                                 ("sphere.toml", "flat"), ("overlap.toml", "phong")])
def test_renderer_opencl_chain(scene_file, shading):
    """The OpenCL chain renders the Numba chain's picture: the same Frame.source,
    colours within the shading tolerance (and 8-bit images within one step)."""
    from workbench.render3d.pipeline import Renderer
    from workbench.scene3d.loader import load_scene

    for part in ("raster/edge_function@opencl", "hsr/zbuffer@opencl", f"shade/{shading}@opencl"):
        if not REG.get(part).available:
            pytest.skip(f"{part} unavailable")
    scene = load_scene(ROOT / "examples" / "3d" / scene_file)
    use_cl = dict(OPENCL_CHAIN, shade=f"{shading}@opencl")
    use_nb = {k: v.replace("@opencl", "@numba") for k, v in use_cl.items()}
    a = Renderer(scene, use=use_cl).render()
    b = Renderer(scene, use=use_nb).render()
    assert np.array_equal(a.source, b.source)
    assert (a.source >= 0).sum() > 1000
    err = np.abs(a.colour - b.colour) / np.maximum(1.0, np.abs(b.colour))
    assert err.max() <= 1e-12, err.max()
    assert np.abs(a.image.astype(int) - b.image.astype(int)).max() <= 1
