"""The third round of the renderer's speed work changes nothing (issue 3).

* ``sun_diffuse_kernel`` (one distant light, no specular part: Lambert)
  gives the bits of ``sun_lighting_kernel`` and of ``light_point``.
* ``all_finite`` agrees with ``np.isfinite(...).all()``.
* ``BufferPool`` keeps two arrays per name: a caller holding the previous
  frame still gets touched memory, never an array it holds.
* The immediate interpolated-colour loops that leave out the depth-range
  test and the colour clamp where a triangle allows it (``_paint_rows``,
  ``_depth_colour_rows``) give the bytes of the unfused chain, with colours
  inside and beyond [0, 1], with and without a depth buffer, and with depths
  near the range's ends; without a depth buffer the fused painter stores no
  depths and ``Visibility.z`` computes the unfused chain's bits; the
  eight-centre loops (``_rows8``: the painter's, and the z-tested one with each depth
  precision) give the unfused chain's bytes and depths on triangles of
  every size, up to the buffer's last pixel.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.render3d._kernels import all_finite
from workbench.render3d.buffers import BufferPool
from workbench.render3d.pipeline import Renderer
from workbench.scene3d.meshes import icosphere
from workbench.scene3d.model import Camera, Light, Material, Mesh, Object, Scene, Viewport
from workbench.stages.shade import Lights, Materials
from workbench_plugins.shade import _lighting_numba as L


def _materials(rng, n, specular=0.0):
    return Materials.from_list([dict(ambient=tuple(rng.uniform(0, 1, 3)), diffuse=tuple(rng.uniform(0, 1, 3)),
                                     specular=(specular,) * 3, emissive=tuple(rng.uniform(0, 0.2, 3)),
                                     shininess=16.0) for _ in range(n)])


@given(st.integers(0, 2**31 - 1), st.integers(1, 300))
def test_sun_diffuse_kernel_gives_the_bits_of_the_sun_kernel(seed, n):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3))
    pts[0] = 0.0  # a point at the eye
    nrm = rng.normal(size=(n, 3)) * rng.uniform(0.1, 3.0, (n, 1))  # not unit
    mats = _materials(rng, 3)
    mat = rng.integers(0, 3, n)
    lights = Lights.from_list([dict(kind="distant", direction=tuple(rng.normal(size=3)),
                                    ambient=(0.2, 0.1, 0.3), diffuse=(1.5, 0.7, 1.0), specular=(1.0, 1.0, 1.0))])
    arrays = L.lighting_arrays(mats, lights, "phong")
    power_n, sun = L.one_sun(arrays)
    assert power_n == 16
    a, b = np.empty((n, 3)), np.empty((n, 3))
    assert L.sun_diffuse_kernel(pts, nrm, mat, *arrays[:4], sun, a) == 0
    L.sun_lighting_kernel(pts, nrm, mat, *arrays[:4], power_n, sun, b)
    assert np.array_equal(a.view(np.int64), b.view(np.int64)), f"seed {seed} n {n}"
    one = np.array([L.light_point(*pts[p], *nrm[p], mat[p], *arrays) for p in range(n)])
    assert np.array_equal(a.view(np.int64), one.view(np.int64)), f"seed {seed} n {n}"


def test_lambert_takes_the_diffuse_kernel_only_without_a_specular_part(monkeypatch):
    rng = np.random.default_rng(1)
    pts, nrm, mat = rng.normal(size=(50, 3)), rng.normal(size=(50, 3)), np.zeros(50, np.int64)
    lights = Lights.from_list([dict(kind="distant", direction=(0.0, 0.0, -1.0), specular=(1.0, 1.0, 1.0))])
    calls = []
    monkeypatch.setattr(L, "sun_diffuse_kernel", lambda *a: calls.append(1) or a[-1].fill(7.0))
    out = L.numba_lighting(pts, nrm, mat, _materials(rng, 1, 0.0), lights, "phong")
    assert calls and np.all(out == 7.0)
    calls.clear()
    L.numba_lighting(pts, nrm, mat, _materials(rng, 1, 0.5), lights, "phong")
    assert not calls


@pytest.mark.parametrize("bad", [None, np.inf, -np.inf, np.nan])
def test_all_finite(bad):
    a = np.random.default_rng(2).normal(size=(1000, 4)) * 1e300
    a[3, 1] = np.finfo(np.float64).max
    if bad is not None:
        a[777, 2] = bad
    assert all_finite(a.reshape(-1).view(np.int64)) == bool(np.isfinite(a).all())
    assert all_finite(np.zeros(0, np.int64))


def test_buffer_pool_keeps_two_arrays_per_name():
    pool = BufferPool()
    a = pool.empty("x", (8, 3))
    b = pool.empty("x", (8, 3))  # a is held: the second array
    assert not np.shares_memory(a, b)
    seen = {a.__array_interface__["data"][0], b.__array_interface__["data"][0]}
    del a
    c = pool.empty("x", (8, 3))  # the caller keeps b (the previous frame): a's memory again
    assert c.__array_interface__["data"][0] in seen and not np.shares_memory(b, c)
    del b
    d = pool.empty("x", (4, 3))  # c held, b free
    assert d.__array_interface__["data"][0] in seen and not np.shares_memory(c, d)
    e, f = pool.empty("x", (8, 3)), pool.empty("x", (8, 3))  # c, d held: fresh arrays, never a held one
    for x in (e, f):
        assert not np.shares_memory(x, c) and not np.shares_memory(x, d)
    assert pool.empty("x", (8, 3), np.int32).dtype == np.int32


def _sphere_scene(cull, diffuse, near, far, eye=2.5, size=(48, 40), depth=2):
    m = icosphere(depth)
    pos, tri = np.asarray(m.positions), np.asarray(m.triangles)
    nrm = pos / np.linalg.norm(pos, axis=1, keepdims=True)
    t = 1 / np.tan(np.radians(50) / 2)
    a = size[0] / size[1]
    proj = np.array([[t / a, 0, 0, 0], [0, t, 0, 0],
                     [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)], [0, 0, -1, 0]])
    view = np.eye(4)
    view[2, 3] = -eye
    mat = Material(ambient=(0.3, 0.2, 0.1), diffuse=diffuse, specular=(0.0, 0.0, 0.0), shininess=8)
    obj = Object(Mesh(pos, tri, normals=nrm, convex=True), material=mat)
    return Scene(Camera(view, proj), Viewport(*size), [obj],
                 [Light(kind="distant", direction=(-1.0, -1.0, -1.0), diffuse=(1.0, 1.0, 1.0))],
                 shading="gouraud", cull=cull)


@pytest.mark.parametrize("cull", ["back", "off"])
@pytest.mark.parametrize("diffuse", [(0.8, 0.3, 0.2), (2.5, 1.2, 0.1)])  # colours inside [0, 1], and beyond
@pytest.mark.parametrize("near, far", [(0.1, 10.0), (1.5000001, 3.5000001)])  # the second: depths near 0 and 1
def test_immediate_colour_loops_give_the_bytes_of_the_unfused_chain(cull, diffuse, near, far):
    s = _sphere_scene(cull, diffuse, near, far)
    fast = Renderer(s, linear=False)
    fused = fast.render()
    ref = Renderer(s, linear=True).render()
    assert fused.visibility.tri.max() >= 0
    assert np.array_equal(fused.image, ref.image), f"{cull} {diffuse} {near} {far}"
    assert np.array_equal(fused.visibility.tri, ref.visibility.tri)
    # the culled convex sphere has no depth buffer: the fused painter leaves its raw depths to
    # Visibility.z, which computes the bits the unfused chain stored
    assert fused.visibility.has_z == (cull == "off") and ref.visibility.has_z
    assert np.array_equal(fused.visibility.z, ref.visibility.z)


@pytest.mark.parametrize("cull, precision", [("back", None), ("off", "fixed24"), ("off", "fixed16"),
                                              ("off", "float32"), ("off", "float64")])
@pytest.mark.parametrize("depth", [0, 1, 3])  # 20 big triangles (rows of many chunks) .. 1280 small ones
@pytest.mark.parametrize("eye, size", [(2.5, (48, 40)), (1.3, (37, 29)), (1.2, (64, 64)), (4.0, (5, 3))])
def test_eight_centre_loops_give_the_bytes_of_the_unfused_chain(depth, eye, size, cull, precision):
    # the culled convex sphere takes _rows8 (eight centres of a row per pass, masked stores) without a depth test, the
    # unculled one its depth-tested form (back faces drawn too, half of them failing the z-test):
    # spans across chunk boundaries, boxes ending inside a chunk, a sphere filling the whole buffer (rows
    # up to its last pixel, where a lane past the buffer would be out of bounds) and a tiny buffer
    s = _sphere_scene(cull, (0.8, 0.3, 0.2), 0.1, 10.0, eye=eye, size=size, depth=depth)
    if precision:
        s.depth_precision = precision
    fused = Renderer(s, linear=False).render()
    ref = Renderer(s, linear=True).render()
    assert fused.visibility.has_z == (cull == "off") and (fused.visibility.tri >= 0).any()
    if eye < 1.25:
        assert (fused.visibility.tri >= 0).all()  # the last pixel of the buffer is drawn too
    assert np.array_equal(fused.image, ref.image)
    assert np.array_equal(fused.visibility.tri, ref.visibility.tri)
    assert np.array_equal(fused.visibility.z, ref.visibility.z)


@pytest.mark.parametrize("precision", ["fixed24", "fixed16", "float32", "float64"])
def test_eight_centre_depth_loop_keeps_the_earlier_fragment_on_exact_ties(precision):
    # z-fighting: the same sphere twice, in another colour; every depth ties exactly, so the z-test
    # ("less") keeps the first object's fragments everywhere, as the unfused chain does
    s = _sphere_scene("off", (0.8, 0.3, 0.2), 0.1, 10.0, size=(40, 32), depth=1)
    first = s.objects[0]
    s.objects.append(dataclasses.replace(first, material=dataclasses.replace(first.material, diffuse=(0.1, 0.9, 0.4))))
    s.depth_precision = precision
    fused = Renderer(s, linear=False).render()
    ref = Renderer(s, linear=True).render()
    n_first = len(first.mesh.triangles)
    shown = np.asarray(fused.triangles.source)[fused.visibility.tri[fused.visibility.tri >= 0]]
    assert shown.size and (shown < n_first).all(), "a later coplanar fragment won a tie"
    assert np.array_equal(fused.image, ref.image) and np.array_equal(fused.visibility.tri, ref.visibility.tri)


@pytest.mark.parametrize("cull", ["back", "off"])
def test_fused_frames_do_not_depend_on_the_thread_count(cull):
    # the fused raster's bands are handed out from a shared counter (fetch_add): seven bands of 32 rows
    # drawn by one or two threads give the same bytes, ids and depths
    import numba

    s = _sphere_scene(cull, (0.8, 0.3, 0.2), 0.1, 10.0, eye=1.6, size=(96, 200), depth=3)
    old = numba.get_num_threads()
    frames = []
    try:
        for n in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
            numba.set_num_threads(n)
            frames.append(Renderer(s, linear=False).render())
    finally:
        numba.set_num_threads(old)
    a, b = frames[0], frames[-1]
    assert (a.visibility.tri >= 0).sum() > 5000
    assert np.array_equal(a.image, b.image) and np.array_equal(a.visibility.tri, b.visibility.tri)
    assert np.array_equal(a.visibility.z, b.visibility.z)


@pytest.mark.parametrize("specular", [0.0, 0.5])  # the diffuse-only kernel's own check, and first_bad_row's
@pytest.mark.parametrize("row, what, match", [(0, "point", "points"), (17, "point", "points"),
                                              (5, "normal", "normals"), (49, "normal", "normals"),
                                              (8, "material", "material"), (49, "negative", "material")])
def test_the_numba_lighting_reports_bad_rows_and_the_boundary_names_them(row, what, match, specular):
    """The Numba shade variants set ``checks_rows``: they check the rows in
    their own pass and return None; the boundary then raises the
    InputError naming the argument (and the row, for points and normals)."""
    from workbench.errors import InputError
    from workbench.stages import shade as shade_stage
    from workbench_plugins.shade.gouraud_numba import Numba

    rng = np.random.default_rng(3)
    pts, nrm, mat = rng.normal(size=(50, 3)), rng.normal(size=(50, 3)), np.zeros(50, np.int64)
    if what == "point":
        pts[row, 1] = np.nan
    elif what == "normal":
        nrm[row] = 0.0
    else:
        mat[row] = 1 if what == "material" else -3
    lights = Lights.from_list([dict(kind="distant", direction=(0.0, 0.0, -1.0))])
    mats = _materials(rng, 1, specular)
    assert L.numba_lighting(pts, nrm, mat, mats, lights, "phong") is None
    impl = Numba()
    assert impl.checks_rows
    with pytest.raises(InputError, match=f"{match}.*{row}" if what in ("point", "normal") else match) as exc:
        shade_stage.light(impl, pts, nrm, mat, mats, lights, "phong")
    assert exc.value.argument == match


class _FalseAlarm:
    """A checks_rows variant that reports a problem on every call."""

    frequency = "vertex"
    checks_rows = True

    def light(self, points, normals, material, materials, lights, reflection="phong"):
        return None


def test_a_checks_rows_variant_that_reports_still_gets_the_boundary_error():
    from workbench.errors import InputError
    from workbench.stages import shade as shade_stage

    rng = np.random.default_rng(4)
    pts, nrm, mat = rng.normal(size=(20, 3)), rng.normal(size=(20, 3)), np.zeros(20, np.int64)
    mats = _materials(rng, 1, 0.5)
    lights = Lights.from_list([dict(kind="distant", direction=(0.0, 0.0, -1.0), diffuse=(1, 1, 1))])
    for arg, mutate in (("points", lambda: pts.__setitem__((3, 0), np.inf)),
                        ("normals", lambda: nrm.__setitem__(7, 0.0)),
                        ("material", lambda: mat.__setitem__(2, 5))):
        p, n, m = pts.copy(), nrm.copy(), mat.copy()
        mutate()
        with pytest.raises(InputError) as exc:
            shade_stage.light(_FalseAlarm(), pts, nrm, mat, mats, lights, "phong")
        assert exc.value.argument == arg
        pts[:], nrm[:], mat[:] = p, n, m
    # a false alarm on valid rows: the readable equation answers
    got = shade_stage.light(_FalseAlarm(), pts, nrm, mat, mats, lights, "phong")
    want = shade_stage.lighting(pts, shade_stage.unit_normals(nrm), mat, mats, lights, "phong")
    assert np.array_equal(got, want)


@pytest.mark.parametrize("clipper", ["guard_band@numba", "guard_band@reference"])  # window pass, all_finite
def test_clip_coordinates_that_overflow_are_refused(clipper):
    from workbench.errors import InputError

    s = _sphere_scene("back", (0.8, 0.3, 0.2), 0.1, 10.0)
    big = np.asarray(s.objects[0].mesh.positions).copy()
    big[5] = (1e308, 1e308, 1e308)  # finite, but the projection overflows
    s.objects[0].mesh = Mesh(big, s.objects[0].mesh.triangles, normals=s.objects[0].mesh.normals)
    with pytest.raises(InputError) as exc:
        Renderer(s, {"tri_clip": clipper}, linear=False).render()
    assert exc.value.argument == "clip coordinates"


def test_the_renderers_cached_constant_arrays_are_read_only():
    r = Renderer(_sphere_scene("back", (0.8, 0.3, 0.2), 0.1, 10.0), linear=False)
    a = r._constant(10, 3, np.int64)
    assert a is r._constant(10, 3, np.int64) and not a.flags.writeable and np.all(a == 3)
    with pytest.raises(ValueError):
        a[0] = 1
    r.render()
    assert all(not c.flags.writeable for c in r._constants.values())


@given(st.integers(0, 2**31 - 1), st.integers(1, 6), st.integers(1, 6))
def test_vertex_window6_gives_the_bits_of_vertex_window(seed, n_reject, n_clip):
    from workbench.render3d._kernels import vertex_window, vertex_window6

    rng = np.random.default_rng(seed)
    v = 200
    clip = rng.normal(size=(v, 4)) * rng.choice([0.5, 2.0, 50.0], size=(v, 1))
    clip[:20, 3] = rng.choice([0.0, -1.0, 1e-310, 2.0 ** -1022], size=20)  # w at and below w_min
    clip[20, 1], clip[21, 3] = np.inf, np.nan
    planes = []
    for n in (n_clip, n_reject):
        planes += [rng.integers(0, 3, n).astype(np.int64), rng.choice([1.0, -1.0], n),
                   rng.choice([1.0, 1.5, 3.0], n) * rng.uniform(0.9, 1.1, n)]
    outs = []
    for kernel in (vertex_window, vertex_window6):
        o = (np.empty((v, 4)), np.empty((v, 2), np.int64), np.empty(v, np.uint8), np.empty(v, np.uint8))
        bad = kernel(clip, 3.0, 5.0, 512.0, 384.0, 256.0, 2.0 ** -1022, *planes, *o)
        outs.append((bad,) + o)
    assert outs[0][0] == outs[1][0] == 2
    for a, b in zip(outs[0][1:], outs[1][1:]):
        ok = np.isfinite(clip).all(axis=1)  # (rows with a non-finite coordinate are refused: not compared)
        assert np.array_equal(a[ok], b[ok])


def test_materials_and_lights_are_kept_while_unchanged():
    s = _sphere_scene("back", (0.8, 0.3, 0.2), 0.1, 10.0)
    r = Renderer(s, linear=False)
    a = r.render().image
    m, li = r.materials(), r.lights()
    assert r.materials() is m and r.lights() is li and not m.diffuse.flags.writeable
    s.objects[0].material.diffuse = (0.2, 0.9, 0.2)  # a changed material: made again
    b = r.render().image
    assert r.materials() is not m and not np.array_equal(a, b)
    assert np.array_equal(b, Renderer(s, linear=False).render().image)
    s.lights[0].direction = (1.0, -1.0, -1.0)  # a changed light
    c = r.render().image
    assert r.lights() is not li and np.array_equal(c, Renderer(s, linear=False).render().image)
    view = s.camera.view.copy()
    view[0, 3] = 0.3  # a moved camera moves the eye-space lights
    s.camera.view = view
    d = r.render().image
    assert not np.array_equal(c, d) and np.array_equal(d, Renderer(s, linear=False).render().image)
