"""The renderer's fast paths change nothing (issue 3's speed work).

* The direct path: triangles a clipper would copy unchanged (its
  ``bypass_planes``) bypass it and are windowed straight from the
  per-vertex arrays (``pipeline._direct_split`` / ``_merge_direct``); the
  batch, visibility, image and statistics equal those of the full path
  through the clipper.
* The fused path: rasterization, hidden-surface removal and the 8-bit
  frame buffer's write in one pass per tile (``resolve_image`` of the
  raster variant, ``visible_image`` of the z-buffer); its bytes equal the
  unfused chain's (the linear path, converted at the end).
* ``BufferPool`` never hands out an array something else still references.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.registry import get_registry
from workbench.render3d.buffers import BufferPool
from workbench.render3d.pipeline import Renderer
from workbench.scene3d.model import Camera, Light, Material, Mesh, Object, Scene, Viewport

REG = get_registry()
CLIPPERS = REG.variants(stage="tri_clip")
EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples" / "3d").glob("*.toml"))


def persp(fovy, aspect, n, f):
    t = 1 / np.tan(np.radians(fovy) / 2)
    return np.array([[t / aspect, 0, 0, 0], [0, t, 0, 0], [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                     [0, 0, -1, 0]])


def soup(seed: int, n: int, shading: str, cull: str, size=(40, 32), spread=1.6) -> Scene:
    """n random triangles around the view direction, some crossing the frustum's sides and the near
    plane, some sharing vertices (duplicates and zero-area ones included), two materials."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-spread, spread, (2 * n, 3))
    pos[:, 2] = rng.uniform(-4.5, 0.5, 2 * n)  # a few behind the eye (z > 0 in eye space)
    tris = rng.integers(0, 2 * n, (n, 3))
    tris[: n // 8, 1] = tris[: n // 8, 0]  # repeated vertices: zero area
    nrm = rng.normal(size=(2 * n, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    half = n // 2
    mats = [Material(ambient=(0.1, 0.05, 0.02), diffuse=(0.8, 0.3, 0.2), specular=(0.5, 0.5, 0.5), shininess=20),
            Material(ambient=(0.02, 0.05, 0.1), diffuse=(0.2, 0.3, 0.8), specular=(0.0, 0.0, 0.0), shininess=8)]
    objs = [Object(Mesh(pos, tris[:half], normals=nrm), material=mats[0]),
            Object(Mesh(pos, tris[half:], normals=nrm), material=mats[1])]
    view = np.eye(4)
    view[2, 3] = -0.5
    return Scene(Camera(view, persp(60, size[0] / size[1], 0.1, 10)), Viewport(*size), objs,
                 [Light(kind="point", position=(-3, 3, 3)), Light(kind="distant", direction=(0, 0, -1))],
                 shading=shading, cull=cull)


def assert_same_frames(a, b, what, lit=False):
    """Frames a and b equal: images, visibility, the batch, the counts.  ``lit``
    (a Phong frame, fused against unfused): the fused kernel's normal and view
    vector are normalised by one reciprocal each and the normal only once
    (edge_function_numba._shade_rows), so they may differ from the unfused
    chain's in the last bit; a colour can then round to the other byte where it
    lies within an ulp of a rounding boundary: at most one level, at most one
    pixel in 1,000."""
    if lit:
        d = np.abs(a.image.astype(np.int16) - b.image.astype(np.int16))
        off = int((d.max(axis=2) > 0).sum())
        assert d.max() <= 1 and off <= max(1, a.image.shape[0] * a.image.shape[1] // 1000), \
            f"{what}: images differ at {np.argwhere(d.any(2))[:5]} (max {d.max()}, {off} pixels)"
    else:
        assert np.array_equal(a.image, b.image), \
            f"{what}: images differ at {np.argwhere((a.image != b.image).any(2))[:5]}"
    assert np.array_equal(a.visibility.tri, b.visibility.tri), f"{what}: visibility differs"
    assert np.array_equal(a.visibility.z, b.visibility.z), f"{what}: depths differ"
    for name in ("xy", "z", "inv_w", "source", "attrs"):
        assert np.array_equal(getattr(a.triangles, name), getattr(b.triangles, name)), f"{what}: batch {name}"
    # the direct path culls early every triangle the clipper would copy unchanged (the full path only
    # those inside the clip volume), so only what reaches the rasterizer must agree
    assert a.stats["triangles"] == b.stats["triangles"] and a.stats["rasterized"] == b.stats["rasterized"], \
        f"{what}: {a.stats} != {b.stats}"
    assert a.stats["after_early_cull"] <= b.stats["after_early_cull"], f"{what}: {a.stats} vs {b.stats}"


def full_path(scene, **kw) -> Renderer:
    """A renderer whose clipper sees every triangle (no direct path)."""
    r = Renderer(scene, **kw)
    r.impl["tri_clip"] = type(r.impl["tri_clip"])()
    r.impl["tri_clip"].bypass_planes = None
    return r


@pytest.mark.parametrize("clipper", CLIPPERS, ids=[v.id for v in CLIPPERS])
@pytest.mark.parametrize("cull", ["off", "back", "front"])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 60), shading=st.sampled_from(["flat", "gouraud", "phong"]))
def test_direct_path_equals_the_full_clipper_path(clipper, cull, seed, n, shading):
    if getattr(clipper.implementation(), "bypass_planes", None) is None:
        pytest.skip(f"{clipper.id} does not let triangles bypass it")
    scene = soup(seed, n, shading, cull)
    use = {"tri_clip": clipper.id.split("/", 1)[1]}
    a = Renderer(scene, use=use, linear=False).render()
    b = full_path(scene, use=use, linear=False).render()
    assert_same_frames(a, b, f"seed={seed} n={n} {shading} cull={cull}")


@pytest.mark.parametrize("cull", ["off", "back"])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 60), shading=st.sampled_from(["flat", "gouraud", "phong"]),
       interp=st.sampled_from(["perspective", "affine"]))
def test_fused_path_gives_the_bytes_of_the_unfused_chain(cull, seed, n, shading, interp):
    scene = soup(seed, n, shading, cull)
    use = {"interp": interp}
    a = Renderer(scene, use=use, linear=False).render()  # fused where the chain allows
    b = Renderer(scene, use=use, linear=True).render()  # float64 frame, converted at the end
    assert a.colour is None
    assert_same_frames(a, b, f"seed={seed} n={n} {shading} cull={cull} {interp}", lit=shading == "phong")


@pytest.mark.parametrize("shininess", [(32.0, 32.0), (5.0, 5.0), (0.0, 0.0), (32.0, 8.0), (2.5, 2.5)])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 60), interp=st.sampled_from(["perspective", "affine"]))
def test_fused_phong_with_one_distant_light_gives_the_bytes_of_the_unfused_chain(shininess, seed, n, interp):
    # one distant light and one integer shininess: the fused kernel's branch-free lighting passes
    # (edge_function_numba._shade_rows with one_sun); other shininess sets take light_point per pixel
    from workbench.scene3d.model import Light

    scene = soup(seed, n, "phong", "back")
    scene.lights = [Light(kind="distant", direction=(1.0, -1.0, -1.0), ambient=(0.2, 0.1, 0.05))]
    for o, sh in zip(scene.objects, shininess):
        o.material.shininess = sh
    a = Renderer(scene, use={"interp": interp}, linear=False).render()
    b = Renderer(scene, use={"interp": interp}, linear=True).render()
    assert_same_frames(a, b, f"seed={seed} n={n} shininess={shininess} {interp}", lit=True)


def test_one_sun_takes_the_branch_free_lighting_only_where_it_applies():
    from workbench.stages.shade import Lights, Materials
    from workbench_plugins.raster.edge_function_numba import one_sun
    from workbench_plugins.shade._lighting_numba import lighting_arrays

    sun = Lights.from_list([dict(kind="distant", direction=(0.0, 0.0, -1.0), diffuse=(0.5, 0.5, 0.5))])
    mats = Materials.from_list([dict(shininess=32.0), dict(shininess=32.0)])
    n, v = one_sun(lighting_arrays(mats, sun, "phong"))
    assert n == 32 and np.array_equal(v[:3], [0.0, 0.0, 1.0]) and np.array_equal(v[6:9], [0.5, 0.5, 0.5])
    assert one_sun(lighting_arrays(mats, sun, "blinn"))[0] == -1
    assert one_sun(lighting_arrays(mats, sun, "phong", bands=3))[0] == -1
    assert one_sun(lighting_arrays(Materials.from_list([dict(shininess=32.0), dict(shininess=8.0)]), sun,
                                   "phong"))[0] == -1
    assert one_sun(lighting_arrays(mats, Lights.from_list([dict(kind="point")]), "phong"))[0] == -1


@pytest.mark.parametrize("n", [1, 5, 1024, 2500])
@pytest.mark.parametrize("shininess", [0.0, 1.0, 32.0, 77.0])
@pytest.mark.parametrize("which", ["both", "specular", "lambert"])
def test_sun_lighting_kernel_gives_the_bits_of_light_point(n, shininess, which):
    # the branch-free one-distant-light passes against the per-point lighting_kernel: back-facing
    # normals, a point at the eye, a material without specular, normals of any length; with one
    # material (``which`` not "both") sun_lighting's pass with the material's terms taken out of it
    from workbench.stages.shade import Lights, Materials
    from workbench_plugins.shade._lighting_numba import (lighting_arrays, lighting_kernel, one_sun,
                                                          sun_lighting_kernel)

    rng = np.random.default_rng(n + int(shininess))
    pts = rng.normal(size=(n, 3))
    nrm = rng.normal(size=(n, 3)) * rng.uniform(0.1, 3.0, (n, 1))
    pts[0] = 0.0
    mat = rng.integers(0, 2, n)
    mats = Materials.from_list([dict(ambient=(0.1, 0.2, 0.3), diffuse=(0.8, 0.3, 0.2), specular=(0.5, 0.4, 0.3),
                                     emissive=(0.01, 0.0, 0.02), shininess=shininess),
                                dict(diffuse=(0.2, 0.3, 0.8), specular=(0.0, 0.0, 0.0), shininess=shininess)])
    if which != "both":
        k = 0 if which == "specular" else 1
        mats = Materials(*(a[k:k + 1] for a in (mats.ambient, mats.diffuse, mats.specular, mats.emissive,
                                                mats.shininess)))
        mat = np.zeros(n, np.int64)
    sun = Lights.from_list([dict(kind="distant", direction=(0.3, -1.0, -0.5), ambient=(0.2, 0.2, 0.1))])
    arrays = lighting_arrays(mats, sun, "phong")
    power_n, v = one_sun(arrays)
    assert power_n == int(shininess)
    a, b = np.empty((n, 3)), np.empty((n, 3))
    lighting_kernel(pts, nrm, mat, *arrays, a)
    sun_lighting_kernel(pts, nrm, mat, *arrays[:4], power_n, v, b)
    assert np.array_equal(a, b), f"n={n} shininess={shininess}: rows {np.argwhere((a != b).any(1))[:5].ravel()}"


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_render_the_same_through_every_path(path):
    from workbench.scene3d.loader import load_scene

    try:
        scene = load_scene(path)
    except ModuleNotFoundError as e:  # an example of a feature still being written
        pytest.skip(str(e))
    for cull in ("off", "back", "front"):
        scene.cull = cull
        fast = Renderer(scene, size=(80, 60), linear=False).render()
        slow = full_path(scene, size=(80, 60), linear=True).render()
        assert_same_frames(fast, slow, f"{path.name} cull={cull}", lit=scene.shading == "phong")


def test_the_fused_path_is_taken_for_the_benchmark_chains():
    from workbench.render3d import pipeline

    calls = []
    real = pipeline._fused_shading

    def spy(*a, **k):
        out = real(*a, **k)
        calls.append(out is not None)
        return out

    for shading, cull in (("gouraud", "back"), ("gouraud", "off"), ("phong", "back"), ("flat", "off")):
        pipeline._fused_shading = spy
        try:
            Renderer(soup(3, 40, shading, cull), linear=False).render()
        finally:
            pipeline._fused_shading = real
    assert calls == [True] * 4


@pytest.mark.parametrize("linear", [False, True])
def test_frames_kept_by_the_caller_are_never_overwritten(linear):
    # the image (and, linear, the float colour buffer) come from the renderer's pool too
    r = Renderer(soup(5, 50, "gouraud", "off"), linear=linear)
    f1 = r.render()
    keep = (f1.image.copy(), f1.visibility.tri.copy(), f1.triangles.xy.copy(),
            None if f1.colour is None else f1.colour.copy())
    r.plan.scene.objects[0].model = np.diag([0.5, 0.5, 0.5, 1.0])  # a different frame into the same renderer
    f2 = r.render()
    assert not np.array_equal(f2.visibility.tri, keep[1]) and not np.array_equal(f2.image, keep[0])
    assert np.array_equal(f1.image, keep[0]) and np.array_equal(f1.visibility.tri, keep[1])
    assert np.array_equal(f1.triangles.xy, keep[2])
    if linear:
        assert np.array_equal(f1.colour, keep[3]) and not np.shares_memory(f1.colour, f2.colour)


def test_buffer_pool_reuses_only_unreferenced_arrays():
    pool = BufferPool()
    a = pool.empty("x", (4, 3))
    a[:] = 1.0
    b = pool.empty("x", (4, 3))  # a is still held: a fresh array
    assert not np.shares_memory(a, b)
    view = b[1:]
    del a, b
    c = pool.empty("x", (2, 3))  # b's memory is still referenced through the view
    assert not np.shares_memory(c, view)
    address = c.__array_interface__["data"][0]
    del c
    d = pool.empty("x", (2, 3))  # nothing holds c: reused
    assert d.__array_interface__["data"][0] == address and d.shape == (2, 3) and d.flags.c_contiguous
    assert pool.empty("y", (0,), np.int32).shape == (0,)
    assert pool.empty("x", (5, 3), np.int8).dtype == np.int8
