"""The composed 3D pipeline (workbench.render3d): what it allocates, and
properties of whole renders across the registry's variants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.registry import get_registry
from workbench.render3d.pipeline import Renderer, to_window
from workbench.render3d.plan import explain, plan
from workbench.scene3d.model import Camera, Light, Material, Mesh, Object, Scene, Viewport
from workbench.stages.tri_clip import ClipTriangles

REG = get_registry()


def ortho(l, r, b, t, n, f):
    m = np.eye(4)
    m[0, 0], m[1, 1], m[2, 2] = 2 / (r - l), 2 / (t - b), -2 / (f - n)
    m[:3, 3] = -(r + l) / (r - l), -(t + b) / (t - b), -(f + n) / (f - n)
    return m


def persp(fovy, aspect, n, f):
    t = 1 / np.tan(np.radians(fovy) / 2)
    return np.array([[t / aspect, 0, 0, 0], [0, t, 0, 0], [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                     [0, 0, -1, 0]])


def pixel_camera(w, h):
    """Orthographic camera whose world x, y are window pixels (z in [-10, 10] -> depth)."""
    return Camera(np.eye(4), ortho(0, w, 0, h, -10, 10), orthographic=True)


def octahedron(r=1.0):
    p = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]]) * r
    t = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return Mesh(p, t, normals=p / r, exact_normal=("sphere", (0, 0, 0), r), convex=True, name="octahedron")


def lit_scene(mesh, shading="gouraud", size=48, cull="back", **kw):
    view = np.eye(4)
    view[2, 3] = -3
    mat = Material(ambient=(0.08, 0.03, 0.02), diffuse=(0.8, 0.3, 0.2), specular=(0.5, 0.5, 0.5), shininess=20)
    return Scene(Camera(view, persp(40, 1, 0.1, 10)), Viewport(size, size), [Object(mesh, material=mat)],
                 [Light(kind="point", position=(-3, 3, 3), ambient=(1, 1, 1))], shading=shading, cull=cull, **kw)


def flat_quads(n=6, seed=0, w=40, h=30, z=0.0):
    """n random axis-aligned-ish triangles in pixel coordinates at one depth (a 2D scene)."""
    rng = np.random.default_rng(seed)
    pos = np.concatenate([rng.uniform(0, w, (3 * n, 1)), rng.uniform(0, h, (3 * n, 1)), np.full((3 * n, 1), z)], 1)
    tris = np.arange(3 * n).reshape(n, 3)
    cols = rng.uniform(0, 1, (3 * n, 3))
    return Mesh(pos, tris, colours=cols)


def variants(stage):
    return [v for v in REG.variants(stage=stage) if v.available]


# -- model only what the scene needs ------------------------------------------------------------

def test_a_2d_scene_allocates_no_depth_buffer_and_no_normals():
    s = Scene(pixel_camera(40, 30), Viewport(40, 30), [Object(flat_quads())], cull="off")
    p = plan(s)
    assert p.depth is None and "flat scene" in p.depth_reason
    assert not p.needs_normals and p.attributes == [("colour", 3)]
    text = explain(p)
    assert "no depth buffer" in text and "depth buffer (fixed" not in text and "depth buffer (float" not in text


def test_one_convex_culled_object_needs_no_depth_buffer_but_culling_off_does():
    assert plan(lit_scene(octahedron())).depth is None
    p = plan(lit_scene(octahedron(), cull="off"))
    assert p.depth is not None and p.depth.precision == "fixed24"
    assert "depth buffer (fixed24" in explain(p)


def test_attributes_follow_the_shading_frequency():
    assert plan(lit_scene(octahedron(), "flat")).attributes == []
    assert plan(lit_scene(octahedron(), "gouraud")).attributes == [("colour", 3)]
    assert plan(lit_scene(octahedron(), "phong")).attributes == [("eye", 3), ("normal", 3)]
    unlit = lit_scene(octahedron())
    unlit.lights = []
    p = plan(unlit)
    assert p.attributes == [] and not p.needs_normals and p.frequency == "unlit"


def test_unknown_stage_or_variant_in_use_is_an_error():
    s = lit_scene(octahedron())
    with pytest.raises(InputError, match="unknown stage"):
        plan(s, {"rasterise": "edge_function"})
    with pytest.raises(Exception, match="nope"):
        plan(s, {"raster": "nope"})


# -- renders ---------------------------------------------------------------------------------

def test_shading_error_orders_flat_gouraud_phong_on_the_sphere():
    from workbench.scene3d.meshes import sphere

    errs = {}
    for sh in ("flat", "gouraud", "phong"):
        r = Renderer(lit_scene(sphere(2, base="octahedron"), sh, size=64))
        f, g = r.render(), r.render(exact_shading=True)
        cov = f.source >= 0
        errs[sh] = float(np.sqrt(np.mean((f.colour - g.colour)[cov] ** 2)))
    assert errs["flat"] > errs["gouraud"] > errs["phong"], errs


@pytest.mark.parametrize("raster", [v.id.split("/", 1)[1] for v in variants("raster")])
@pytest.mark.parametrize("clip", [v.id.split("/", 1)[1] for v in variants("tri_clip")])
def test_every_raster_and_clip_variant_renders_the_same_sphere(raster, clip):
    from workbench.scene3d.meshes import sphere

    s = lit_scene(sphere(2, base="octahedron"), "gouraud", size=40, cull="off")
    want = Renderer(s).render()
    got = Renderer(s, {"raster": raster, "tri_clip": clip}).render()
    assert np.array_equal(got.source, want.source)
    assert np.abs(got.colour - want.colour).max() < 1e-9


@given(dx=st.integers(-5, 5), dy=st.integers(-5, 5), seed=st.integers(0, 50))
def test_translating_a_scene_by_whole_pixels_translates_the_image(dx, dy, seed):
    mesh = flat_quads(5, seed)
    s = Scene(pixel_camera(64, 64), Viewport(64, 64), [Object(mesh)], cull="off")
    moved = Mesh(mesh.positions + [16 + dx, 16 + dy, 0], mesh.triangles, colours=mesh.colours)
    base = Mesh(mesh.positions + [16, 16, 0], mesh.triangles, colours=mesh.colours)
    a = Renderer(Scene(s.camera, s.viewport, [Object(base)], cull="off")).render()
    b = Renderer(Scene(s.camera, s.viewport, [Object(moved)], cull="off")).render()
    assert np.array_equal(np.roll(a.source, (dy, dx), axis=(0, 1)), b.source)
    assert np.allclose(np.roll(a.colour, (dy, dx), axis=(0, 1)), b.colour, atol=1e-9)


def test_culling_removes_exactly_the_back_faces():
    from workbench.scene3d.meshes import sphere

    mesh = sphere(2, base="octahedron")
    s = lit_scene(mesh, "flat", size=64, cull="off")
    r = Renderer(s)
    clip = ClipTriangles.from_arrays(
        np.concatenate([mesh.positions, np.ones((len(mesh.positions), 1))], 1)[mesh.triangles]
        @ (s.camera.projection @ s.camera.view).T)
    wt = to_window(clip, r.plan.viewport)
    from workbench.stages.raster import signed_area2

    a2 = signed_area2(wt)
    for mode, keep in (("back", a2 > 0), ("front", a2 < 0)):
        s.cull = mode
        f = Renderer(s).render()
        shown = set(np.unique(f.source[f.source >= 0]).tolist())
        assert shown <= set(np.flatnonzero(keep).tolist()), mode


def test_a_triangle_crossing_w_zero_renders_its_visible_part():
    # One vertex behind the eye: clipping before division keeps the visible part.
    mesh = Mesh(np.array([[-1.0, -1, -2], [1, -1, -2], [0, 0.5, 5.0]]), np.array([[0, 1, 2]]))
    view = np.eye(4)
    s = Scene(Camera(view, persp(90, 1, 0.1, 10)), Viewport(32, 32), [Object(mesh)], cull="off")
    f = Renderer(s).render()
    assert (f.source >= 0).sum() > 0
    ref = Renderer(s, {"tri_clip": "sutherland_hodgman@reference"}).render()
    assert np.array_equal(f.source >= 0, ref.source >= 0)


def test_zero_length_normal_is_an_error():
    m = octahedron()
    m.normals = m.normals.copy()
    m.normals[0] = 0
    with pytest.raises(InputError, match="normal"):
        Renderer(lit_scene(m, "gouraud")).render()


def test_lines_and_points_are_depth_tested():
    # A red line behind a square is hidden, in front of it is visible.
    sq = Mesh(np.array([[4.0, 4, 0], [28, 4, 0], [28, 28, 0], [4, 28, 0]]), np.array([[0, 1, 2], [0, 2, 3]]))
    back = Mesh(np.array([[0.5, 16.5, -5], [31.5, 16.5, -5]]), lines=np.array([[0, 1]]))
    front = Mesh(np.array([[0.5, 10.5, 5], [31.5, 10.5, 5]]), lines=np.array([[0, 1]]), points=np.array([0]))
    red = Material(diffuse=(1, 0, 0))
    s = Scene(pixel_camera(32, 32), Viewport(32, 32),
              [Object(sq), Object(back, material=red), Object(front, material=red)], cull="off")
    f = Renderer(s).render()
    assert f.colour[16, 16, 1] > 0.5  # the hidden line does not show over the square
    assert f.colour[10, 16, 0] == 1 and f.colour[10, 16, 1] == 0  # the front line does
    assert f.colour[16, 1, 0] == 1  # outside the square the back line shows


def test_animation_frames_differ_and_frame_zero_is_the_scene():
    from workbench.scene3d.model import Animation

    s = lit_scene(octahedron(), "flat", size=32)
    s.animation = Animation((0, 1, 0), 20)
    r = Renderer(s)
    f0, f1 = r.render(0), r.render(1)
    assert not np.array_equal(f0.image, f1.image)
    assert np.array_equal(Renderer(lit_scene(octahedron(), "flat", size=32)).render().image, f0.image)


def test_glue_kernels_equal_the_readable_numpy():
    from workbench.render3d.pipeline import _ndc_to_window, to_image, to_image_reference
    from workbench.stages.raster import WindowTriangles, cull

    rng = np.random.default_rng(5)
    colour = rng.uniform(-0.5, 1.5, (17, 23, 3))
    colour[0, 0] = [0.5 / 255, 1.5 / 255, 254.5 / 255]  # ties of the rounding
    assert np.array_equal(to_image(colour), to_image_reference(colour))
    xyzw = rng.uniform(-1, 1, (500, 3, 4))
    xyzw[:, :, 3] = rng.uniform(0.5, 2, (500, 3))
    tris = ClipTriangles.from_arrays(xyzw, rng.normal(size=(500, 3, 2)))
    vp = (3.0, 5.0, 200.0, 150.0)
    win = _ndc_to_window(xyzw.reshape(-1, 4), vp).reshape(-1, 3, 3)
    plain = WindowTriangles(win[:, :, :2].copy(), win[:, :, 2].copy(), 1 / xyzw[:, :, 3], tris.source, tris.attrs)
    for mode in ("off", "back", "front"):
        got, want = to_window(tris, vp, mode), cull(plain, mode)
        for name in ("xy", "z", "inv_w", "source", "attrs"):
            assert np.array_equal(getattr(got, name), getattr(want, name)), (mode, name)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_the_8_bit_fast_path_gives_the_same_image(shading):
    from workbench.scene3d.meshes import sphere

    s = lit_scene(sphere(2, base="octahedron"), shading, size=48, cull="off")
    for scene in (s, lit_scene(octahedron(), shading, size=40)):
        a = Renderer(scene).render()
        b = Renderer(scene, linear=False).render()
        assert b.colour is None and np.array_equal(a.image, b.image)
    unlit = Scene(pixel_camera(40, 30), Viewport(40, 30), [Object(flat_quads())], cull="off")
    assert np.array_equal(Renderer(unlit).render().image, Renderer(unlit, linear=False).render().image)


EXAMPLES = sorted((__import__("pathlib").Path(__file__).parent.parent / "examples" / "3d").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_every_example_renders(path):
    from workbench.scene3d.loader import load_scene

    scene = load_scene(path)
    f = Renderer(scene, size=(64, 48)).render()
    assert f.image.shape == (48, 64, 3)
    drawn = (f.source != -1).sum()
    assert drawn > 20, f"{path.name}: only {drawn} pixels drawn"


def test_polygon_modes_cull_like_fill():
    from workbench.scene3d.meshes import sphere

    def drawn(mode, cull):
        s = lit_scene(sphere(2, base="octahedron"), "flat", size=64, cull=cull)
        s.objects[0].polygon_mode = mode
        s.lights = []
        f = Renderer(s).render()
        return int(f.overlay.sum()) if f.overlay is not None else 0

    for mode in ("line", "point"):
        front, both = drawn(mode, "back"), drawn(mode, "off")
        assert 0 < front < both, (mode, front, both)


@pytest.mark.parametrize("name", ["terrain", "sphere", "gasket", "shadow"])
@pytest.mark.parametrize("cull", ["back", "front"])
def test_early_cull_changes_nothing(monkeypatch, name, cull):
    from workbench.render3d import pipeline
    from workbench.scene3d.loader import load_scene

    scene = load_scene(__import__("pathlib").Path(__file__).parent.parent / "examples" / "3d" / f"{name}.toml")
    scene.cull = cull
    a = Renderer(scene, size=(96, 64)).render()
    monkeypatch.setattr(pipeline, "_early_cull", lambda clip, tris, p, indices=True: np.arange(tris.shape[0]))
    b = Renderer(scene, size=(96, 64)).render()
    assert b.stats["after_early_cull"] == b.stats["triangles"]
    assert np.array_equal(a.source, b.source) and np.array_equal(a.image, b.image)
    if name == "sphere" and cull == "back":
        assert a.stats["after_early_cull"] < a.stats["triangles"]


def test_visible_pixels_split_equals_numpy():
    from workbench.render3d._kernels import visible_pixels

    rng = np.random.default_rng(2)
    tri = rng.integers(-1, 50, (37, 53))
    src = rng.integers(0, 20, 50)
    const = rng.random(20) < 0.3
    vp, vt, vs, cp, cs = visible_pixels(tri, src, const)
    flat = tri.ravel()
    on = np.flatnonzero(flat >= 0)
    c = const[src[flat[on]]]
    assert np.array_equal(vp, on[~c]) and np.array_equal(vt, flat[on[~c]]) and np.array_equal(vs, src[flat[on[~c]]])
    assert np.array_equal(cp, on[c]) and np.array_equal(cs, src[flat[on[c]]])
