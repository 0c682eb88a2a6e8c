"""The llvmpipe 3D peer (:mod:`workbench.experiment.peers_gl3d`): a small
icosphere drawn by Mesa's llvmpipe in a child process.

Skipped where moderngl or an EGL llvmpipe context is unavailable (the 2D
peer's probe).  The checks: the image is a lit sphere, 1 and 2 rasterizer
threads give identical images, the primitive-id pass matches the geometry,
the depth buffer is 24-bit, passthrough mode differs from the project's
exact rasterization rule only on edge-rule pixels, and timeouts, crashes
and bad input give clear errors instead of hangs.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.experiment import peers_gl3d as g
from workbench.experiment.peers_gl3d import GLMesh, LlvmpipeError, LlvmpipeServer, compare_images

REASON = g.unavailable_reason()
needs_gl = pytest.mark.skipif(bool(REASON), reason=f"llvmpipe unavailable: {REASON}")

SIZE = 128
SUB = 3  # 1,280 triangles


@pytest.fixture(scope="module")
def server():
    if REASON:
        pytest.skip(f"llvmpipe unavailable: {REASON}")
    with LlvmpipeServer(threads=1, timeout=60) as s:
        yield s


def _render(server, mesh, ids=True):
    server.load(mesh)
    server.frame()
    return server.image(ids=ids)


def _sphere(**kw):
    return g.bench_mesh(kw.pop("name", "icosphere-gouraud-cull"), size=SIZE, subdivisions=SUB, **kw)


# -- pure helpers (no GL) ---------------------------------------------------------------

def test_icosphere_is_closed_outward_and_unit():
    pos, tri = g.icosphere(2)
    assert tri.shape == (320, 3) and pos.shape == (162, 3)
    assert np.allclose(np.linalg.norm(pos, axis=1), 1.0)
    a, b, c = pos[tri[:, 0]], pos[tri[:, 1]], pos[tri[:, 2]]
    assert np.all(np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0)   # CCW seen from outside
    edges = np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)                                                      # closed, manifold
    assert g.icosphere(g.BENCH_SUBDIVISIONS)[1].shape[0] == 81_920


def test_bench_terrain_counts_orientation_and_seed():
    pos, nrm, tri = g.bench_terrain(16)
    assert pos.shape == (256, 3) and tri.shape == (2 * 15 ** 2, 3)
    a, b, c = pos[tri[:, 0]], pos[tri[:, 1]], pos[tri[:, 2]]
    assert np.all(np.cross(b - a, c - a)[:, 1] > 0)            # CCW seen from above
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1) and np.all(nrm[:, 1] > 0)
    assert np.array_equal(g.bench_terrain(16)[0], pos)          # seeded
    assert 2 * (g.BENCH_TERRAIN_SIDE - 1) ** 2 == 999_698


def test_camera_matrices_follow_the_textbook():
    view, proj = g.camera_matrices(g.BENCH_CAMERA)
    assert np.allclose(view @ [0, 0, 0, 1], [0, 0, -3, 1])      # the origin is 3 in front of the eye
    clip = proj @ [0, 0, -0.1, 1]
    assert np.isclose(clip[2] / clip[3], -1)                    # near plane -> NDC z = -1
    clip = proj @ [0, np.tan(np.radians(20)) * 5, -5, 1]
    assert np.isclose(clip[1] / clip[3], 1)                     # fovy 40: the top edge at 20 degrees
    with pytest.raises(InputError):
        g.look_at((0, 0, 1), (0, 0, 1), (0, 1, 0))
    with pytest.raises(InputError):
        g.perspective(40, 1, 0, 10)


def test_compare_images_identical_inputs_give_zeros():
    rng = np.random.default_rng(0)
    ids = rng.integers(-1, 5, (16, 16))
    rgb = rng.integers(0, 256, (16, 16, 3)).astype(np.uint8)
    xy = rng.uniform(0, 16, (5, 3, 2))
    r = compare_images(ids, ids.copy(), rgb, rgb.copy(), xy)
    for k in ("coverage_diff_pixels", "id_diff_pixels", "edge_rule_pixels", "unexplained_pixels",
              "colour_max_abs_diff_8bit", "colour_diff_pixels", "background_diff_pixels"):
        assert r[k] == 0, (k, r)
    assert r["same_pixels"] == int((ids >= 0).sum())


def test_compare_images_classifies_differences():
    ids = np.full((8, 8), -1)
    xy = np.array([[[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]], [[4, 4], [8, 4], [4, 8.0]]])
    rgb = np.zeros((8, 8, 3), np.uint8)
    gl_ids, gl_rgb = ids.copy(), rgb.copy()
    gl_ids[1, 1] = 0          # centre (1.5, 1.5): inside triangle 0, far from its edges -> unexplained
    gl_ids[4, 4] = 1          # centre (4.5, 4.5): 0.5 px from its edges -> unexplained
    ids[3, 0] = 0             # centre (0.5, 3.5): on the hypotenuse x + y = 4 -> edge rule
    gl_rgb[0, 0] = 3          # both background, different colour
    r = compare_images(ids, gl_ids, rgb, gl_rgb, xy)
    assert (r["coverage_diff_pixels"], r["edge_rule_pixels"], r["unexplained_pixels"]) == (3, 1, 2), r
    assert r["background_diff_pixels"] == 1
    assert compare_images(ids, gl_ids, rgb, gl_rgb)["edge_rule_pixels"] is None
    with pytest.raises(InputError, match="gl_rgb"):
        compare_images(ids, gl_ids, rgb, gl_rgb[:4])


def test_glmesh_refuses_bad_input():
    pos, tri = g.icosphere(0)
    view, proj = g.camera_matrices(g.BENCH_CAMERA)
    kw = dict(view=view, projection=proj, light=g.BENCH_LIGHT, material=g.BENCH_MATERIAL, width=8, height=8)
    with pytest.raises(InputError, match="triangles"):
        GLMesh.lit(pos, pos, tri + 100, **kw)
    with pytest.raises(InputError, match="normals"):
        GLMesh.lit(pos, np.zeros_like(pos), tri, **kw)
    with pytest.raises(InputError, match="positions"):
        GLMesh.lit(np.full_like(pos, np.nan), pos, tri, **kw)
    with pytest.raises(InputError, match="shading"):
        GLMesh.lit(pos, pos, tri, shading="toon", **kw)
    with pytest.raises(InputError, match="light.kind"):
        GLMesh.lit(pos, pos, tri, **dict(kw, light=dict(kind="spot", direction=(0, 0, -1))))
    with pytest.raises(InputError, match="width"):
        GLMesh.lit(pos, pos, tri, **dict(kw, width=0))
    with pytest.raises(InputError, match="colours"):
        GLMesh.passthrough(np.ones((3, 4)), np.ones((2, 3)), [[0, 1, 2]], width=8, height=8)
    with pytest.raises(InputError, match="threads"):
        LlvmpipeServer(threads=-1)


# -- rendering -----------------------------------------------------------------------------

@needs_gl
def test_sphere_image_is_a_lit_sphere(server):
    assert server.load(_sphere())["depth_bits"] == 24            # DEPTH_COMPONENT24, as asked
    rgb, ids = _render(server, _sphere())
    assert rgb.shape == (SIZE, SIZE, 3) and rgb.dtype == np.uint8 and ids.shape == (SIZE, SIZE)
    cov = ids >= 0
    assert 0.6 < cov.mean() < 0.8                                 # radius ~0.97 of the half-height
    assert not rgb[~cov].any()                                    # black background
    lum = rgb.astype(float).sum(axis=2)
    # The light travels along (-1, -1, -1): the upper right (row 0 at the bottom) is lit,
    # the lower left is darker and its unlit part shows the ambient term alone
    # (ka La = 0.1 * (0.8, 0.3, 0.2) -> (20, 8, 5) in 8 bits).
    assert lum[96, 96] > 2 * lum[32, 32]
    assert np.array_equal(rgb[cov].min(axis=0), [20, 8, 5])
    # Lambert at the centre: n = (0, 0, 1), l.n = 1/sqrt(3); colour = kd (0.1 + 0.577).
    want = np.rint(np.array([0.8, 0.3, 0.2]) * (0.1 + 1 / np.sqrt(3)) * 255)
    assert np.abs(rgb[SIZE // 2, SIZE // 2].astype(int) - want).max() <= 3


@needs_gl
def test_id_pass_shows_front_faces_and_culling_changes_nothing(server):
    rgb_c, ids_c = _render(server, _sphere())
    rgb_n, ids_n = _render(server, _sphere(name="icosphere-gouraud-nocull"))
    assert np.array_equal(ids_c, ids_n) and np.array_equal(rgb_c, rgb_n)   # depth hides the back faces
    pos, tri = g.icosphere(SUB)
    a, b, c = pos[tri[:, 0]], pos[tri[:, 1]], pos[tri[:, 2]]
    facing = np.einsum("ij,ij->i", np.cross(b - a, c - a), np.array([0, 0, 3.0]) - a) > 0
    shown = np.unique(ids_c[ids_c >= 0])
    assert facing[shown].all()                                    # every visible triangle faces the eye
    centre = ids_c[SIZE // 2, SIZE // 2]
    assert centre >= 0 and (a[centre] + b[centre] + c[centre])[2] > 2.8   # the one nearest the eye
    assert ids_c.max() < tri.shape[0]


@needs_gl
def test_phong_has_a_highlight_gouraud_lambert_has_none(server):
    rgb_g = _render(server, _sphere(), ids=False)
    rgb_p = _render(server, _sphere(name="icosphere-phong-cull"), ids=False)
    assert rgb_p.max() > rgb_g.max() + 20
    # Phong's peak lies between the centre and the light (upper right), on the lit half.
    j, i = np.unravel_index(np.argmax(rgb_p.astype(int).sum(axis=2)), rgb_p.shape[:2])
    assert i > SIZE // 2 and j > SIZE // 2


@needs_gl
def test_threads_one_and_two_give_identical_images(server):
    mesh = _sphere(name="icosphere-phong-cull")
    rgb1, ids1 = _render(server, mesh)
    with LlvmpipeServer(threads=2) as s2:
        assert s2.info["lp_num_threads"] == "2"
        rgb2, ids2 = _render(s2, mesh)
    assert np.array_equal(rgb1, rgb2) and np.array_equal(ids1, ids2)


@needs_gl
def test_empty_mesh_draws_the_background(server):
    mesh = GLMesh.passthrough(np.zeros((0, 4)), np.zeros((0, 3)), np.zeros((0, 3), np.int64),
                              width=8, height=4, background=(0, 1, 0))
    rgb, ids = _render(server, mesh)
    assert rgb.shape == (4, 8, 3) and (rgb == [0, 255, 0]).all() and (ids == -1).all()


def _our_visibility(clip, colours, tri, size, cull):
    """Our exact rule (the raster stage's readable rasterizer, z-buffer fixed24)
    and perspective-correct Gouraud colours, for the same clip-space vertices."""
    from workbench.stages import raster
    from workbench.stages.interp import perspective_weights

    xy = g.window_coordinates(clip, size, size)
    z = 0.5 * (clip[:, 2] / clip[:, 3] + 1.0)
    t = raster.WindowTriangles.from_arrays(xy[tri], z[tri], 1.0 / clip[:, 3][tri], attrs=colours[tri])
    t = raster.cull(t, cull)
    frags = raster.rasterize_reference_free(t, raster.Scissor.full(size, size))
    vis = raster.resolve_fragments(frags, size, size, raster.DepthTest("fixed24"))
    ids = np.where(vis.tri >= 0, t.source[np.maximum(vis.tri, 0)], -1)
    rgb = np.zeros((size, size, 3), np.uint8)
    m = vis.tri >= 0
    k = vis.tri[m]
    lam = perspective_weights(vis.b[m], t.inv_w[k])
    rgb[m] = np.rint(np.clip(np.einsum("pk,pkc->pc", lam, t.attrs[k]), 0, 1) * 255).astype(np.uint8)
    return ids, rgb, xy[tri]


@needs_gl
@pytest.mark.parametrize("cull", ["back", "off"])
def test_passthrough_differs_from_the_exact_rule_only_on_edges(server, cull):
    """GL's rasterization of our clip-space vertices against our exact
    rule: every differing pixel's centre lies within 1/256 px of an edge."""
    d = g.bench_scene("icosphere-gouraud-cull", size=SIZE, subdivisions=SUB)
    pos, tri = d["positions"], d["triangles"]
    clip = np.c_[pos, np.ones(len(pos))] @ (d["projection"] @ d["view"]).T
    colours = np.random.default_rng(1).uniform(0, 1, (len(pos), 3))
    gl_rgb, gl_ids = _render(server, GLMesh.passthrough(clip, colours, tri, width=SIZE, height=SIZE, cull=cull))
    ids, rgb, xy = _our_visibility(clip, colours, tri, SIZE, cull)
    r = compare_images(ids, gl_ids, rgb, gl_rgb, xy)
    assert r["unexplained_pixels"] == 0, r
    assert r["covered_ours"] > 0.6 * SIZE * SIZE
    assert r["coverage_diff_pixels"] + r["id_diff_pixels"] <= 0.01 * r["covered_ours"], r
    assert r["colour_max_abs_diff_8bit"] <= 2, r
    assert g.compare_with_llvmpipe(clip, colours, tri, ids, rgb, cull=cull, server=server) == r


# -- failures ------------------------------------------------------------------------------

@needs_gl
def test_ipc_round_trip_and_frame_times_are_reported(server):
    server.load(_sphere())
    t = server.frame()
    assert 0 < t < 10 and server.last["cpu"] >= 0
    rtt = min(server.noop() for _ in range(5))
    assert 0 < rtt < 0.5


@needs_gl
def test_timeout_kills_the_child_with_a_clear_error():
    with LlvmpipeServer(threads=1) as s:
        t0 = time.perf_counter()
        with pytest.raises(LlvmpipeError, match="did not answer 'sleep' within 0.5 s"):
            s.request("sleep 30", timeout=0.5)
        assert time.perf_counter() - t0 < 10 and not s.alive
        with pytest.raises(LlvmpipeError, match="not running"):
            s.frame()


@needs_gl
def test_child_crash_and_error_answers_are_clear():
    with LlvmpipeServer(threads=1) as s:
        with pytest.raises(LlvmpipeError, match="no mesh loaded"):
            s.frame()                                   # an error answer; the child lives on
        with pytest.raises(LlvmpipeError, match="unknown command"):
            s.request("bogus")
        assert s.noop() > 0
        with pytest.raises(LlvmpipeError, match="exited with status 3"):
            s.request("exit 3", timeout=10)
        assert not s.alive


def _exact_sphere_colours(d, size):
    """Per-pixel lighting of the exact unit sphere (ray cast through each
    pixel centre, the true normal p - c) by the project's float64 lighting
    equation, 8-bit; and the mask of pixels whose ray meets it head-on enough."""
    from workbench.stages.shade import Lights, Materials, lighting

    t = np.tan(np.radians(d["camera"]["fovy"]) / 2)
    jj, ii = np.mgrid[0:size, 0:size]
    ray = np.stack([(2 * (ii + 0.5) / size - 1) * t, (2 * (jj + 0.5) / size - 1) * t, -np.ones((size, size))], -1)
    ray /= np.linalg.norm(ray, axis=-1, keepdims=True)
    c = (d["view"] @ [0, 0, 0, 1.0])[:3]
    b = ray @ c
    disc = b * b - (c @ c - 1.0)
    hit = disc > 0
    s = b - np.sqrt(np.where(hit, disc, 0))
    p = ray * s[..., None]
    n = p - c
    head_on = hit & (np.einsum("hwk,hwk->hw", -ray, n) > 0.3)
    out = lighting(p.reshape(-1, 3), n.reshape(-1, 3), np.zeros(size * size, np.int64),
                   Materials.from_list([d["material"]]), Lights.from_list([d["light"]]).transformed(d["view"]),
                   d["reflection"])
    return np.rint(np.clip(out, 0, 1) * 255).reshape(size, size, 3), head_on


@needs_gl
@pytest.mark.parametrize("reflection", ["phong", "blinn"])
def test_phong_shader_matches_the_projects_lighting_equation(server, reflection):
    """Per-fragment lighting of a fine icosphere against the exact sphere lit
    by workbench.stages.shade.lighting: the shader is the same equation
    (measured: at most 1/255 apart, on 1 % of the pixels)."""
    d = g.bench_scene("icosphere-phong-cull", size=SIZE, subdivisions=5)
    d["reflection"] = reflection
    mesh = GLMesh.lit(d["positions"], d["normals"], d["triangles"], view=d["view"], projection=d["projection"],
                      light=d["light"], material=d["material"], width=SIZE, height=SIZE, shading="phong",
                      reflection=reflection)
    rgb, ids = _render(server, mesh)
    want, head_on = _exact_sphere_colours(d, SIZE)
    m = head_on & (ids >= 0)
    assert m.sum() > 0.5 * SIZE * SIZE
    err = np.abs(rgb[m].astype(int) - want[m])
    assert rgb.max() == 255 and err.max() <= 2 and err.mean() < 0.05, (err.max(), err.mean())


def test_glmesh_takes_scene_model_lights_and_materials():
    from workbench.scene3d.model import Light, Material

    pos, tri = g.icosphere(0)
    view, proj = g.camera_matrices(g.BENCH_CAMERA)
    a = GLMesh.lit(pos, pos, tri, view=view, projection=proj, width=8, height=8,
                   light=Light(**g.BENCH_LIGHT), material=Material(**g.BENCH_MATERIAL))
    b = GLMesh.lit(pos, pos, tri, view=view, projection=proj, width=8, height=8,
                   light=g.BENCH_LIGHT, material=g.BENCH_MATERIAL)
    assert a.uniforms.keys() == b.uniforms.keys()
    assert all(np.array_equal(a.uniforms[k], b.uniforms[k]) for k in a.uniforms)
    # Eye space: the distant light's travel direction (-1, -1, -1)/sqrt(3) is unchanged by this view.
    assert np.allclose(a.uniforms["u_light_dir"], -np.ones(3) / np.sqrt(3), atol=1e-6)
    with pytest.raises(InputError, match="light"):
        GLMesh.lit(pos, pos, tri, view=view, projection=proj, width=8, height=8, light=3, material=g.BENCH_MATERIAL)


@needs_gl
@pytest.mark.parametrize("cull", ["back", "off"])
def test_our_pipeline_differs_from_llvmpipe_only_on_edge_rule_pixels(cull):
    """The issue's image check with the real chain (default variants): llvmpipe draws our
    clip-space vertices and Gouraud colours; every pixel showing another triangle is an
    edge-rule pixel and colours agree within 1/255."""
    from workbench.render3d.pipeline import Renderer
    from workbench.scene3d.model import Camera, Light, Material, Mesh, Object, Scene, Viewport
    from workbench.stages import shade as S
    from workbench.stages import vertex as V

    d = g.bench_scene("icosphere-gouraud-cull", size=160, subdivisions=4)
    mesh = Mesh(d["positions"], d["triangles"], normals=d["normals"], convex=True)
    m = d["material"]
    scene = Scene(Camera(d["view"], d["projection"]), Viewport(160, 160),
                  [Object(mesh, material=Material(ambient=m["ambient"], diffuse=m["diffuse"]))],
                  [Light(**d["light"])], shading="gouraud", cull=cull)
    r = Renderer(scene)
    f = r.render()
    out = V.transform(r.impl["vertex"], mesh.positions, scene.camera.view, scene.camera.projection, mesh.normals)
    cols = S.light(r.impl["shade"], out.eye, out.normals, np.zeros(len(mesh.positions), np.int64), r.materials(),
                   r.lights(), scene.reflection)
    res = g.compare_with_llvmpipe(out.clip, cols, mesh.triangles, f.source, f.image, cull=cull)
    assert res["coverage_diff_pixels"] == 0 and res["unexplained_pixels"] == 0, res
    assert res["colour_max_abs_diff_8bit"] <= 1, res
