"""Bump mapping (Blinn 1978; Angel & Shreiner 7.10): tangent frames,
perturbed normals against the exact normal of a displaced plane, the sign
convention, degenerate frames and bad input.

Samplers: every available ``texture`` variant of the registry (zero
derivatives: level 0) plus the test-only NumPy bilinear of test_envmap.
Ramp tests need a filtering sampler (a point sampler's central differences
are steps), so they run on bilinear-type samplers only.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.registry import get_registry
from workbench.render3d import bump
from workbench.stages.texture import Texture

from test_envmap import NumpyBilinear


def _samplers(filtering_only=False):
    out = [pytest.param(NumpyBilinear(), id="numpy-bilinear")]
    for v in get_registry().variants(stage="texture"):
        if filtering_only and v.algorithm in ("point", "nearest"):
            continue
        out.append(pytest.param(v, id=v.id, marks=[] if v.available else
                                [pytest.mark.skip(reason=v.unavailable_reason)]))
    return out


def _impl(s):
    return s.implementation() if hasattr(s, "implementation") else s


N = 32


def _ramp(a=0.0, b=0.0, c=0.25, n=N, flip_u=False):
    """Red = c + a s + b t at texel centres (float32), exactly bilinear inside."""
    v, u = np.mgrid[0:n, 0:n]
    s, t = (u + 0.5) / n, (v + 0.5) / n
    if flip_u:
        s = 1.0 - s
    red = c + a * s + b * t
    return Texture.from_array(np.stack([red, red, red], -1).astype(np.float32))


vec = st.tuples(*[st.floats(-3, 3, allow_nan=False)] * 3)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def test_tangent_frames_recover_the_affine_map():
    rng = np.random.default_rng(1)
    A, B, p0 = rng.normal(size=(3, 3))
    uv = rng.uniform(size=(3, 2))
    tri = p0 + uv[:, :1] * A + uv[:, 1:] * B
    pu, pv = bump.tangent_frames(tri[None], uv[None])
    np.testing.assert_allclose(pu[0], A, atol=1e-9)
    np.testing.assert_allclose(pv[0], B, atol=1e-9)


def test_tangent_frames_degenerate_uv_is_zero():
    tri = np.array([[[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]] * 3)
    uv = np.array([[[0.5, 0.5]] * 3, [[0, 0], [1, 1], [2, 2]], [[0, 0], [1, 0], [0, 1]]], float)
    pu, pv = bump.tangent_frames(tri, uv)
    assert np.all(pu[:2] == 0) and np.all(pv[:2] == 0)
    assert pu[2].tolist() == [1, 0, 0] and pv[2].tolist() == [0, 1, 0]
    e = bump.tangent_frames(np.zeros((0, 3, 3)), np.zeros((0, 3, 2)))
    assert e[0].shape == (0, 3) and e[1].shape == (0, 3)


@pytest.mark.parametrize("sampler", _samplers())
@given(n=vec, A=vec, B=vec, uv=st.tuples(st.floats(0, 1), st.floats(0, 1)), c=st.floats(0, 1),
       scale=st.floats(-10, 10))
def test_flat_height_leaves_normals_unchanged_exactly(sampler, n, A, B, uv, c, scale):
    if np.linalg.norm(n) < 1e-3:
        return
    nrm = _unit(n)[None]
    flat = Texture.from_array(np.full((8, 8, 3), c, np.float32))
    out = bump.perturb_normals(nrm, np.array([A]), np.array([B]), np.array([uv]), flat, scale, "repeat",
                               _impl(sampler))
    assert np.array_equal(out, nrm), (out, nrm)


def _displaced_normal(A, B, n, du, dv):
    return _unit(np.cross(A + du * n, B + dv * n))


@pytest.mark.parametrize("sampler", _samplers(True))
@given(A=vec, B=vec, a=st.floats(-1, 1), b=st.floats(-1, 1), scale=st.floats(0.01, 2),
       s=st.floats(2.0 / N, 1 - 2.0 / N), t=st.floats(2.0 / N, 1 - 2.0 / N))
def test_linear_ramp_matches_the_displaced_plane(sampler, A, B, a, b, scale, s, t):
    """The tolerance follows the frame's conditioning: an error e in the height's
    derivatives tilts the normal by about e (|n x A| + |n x B|) / |A x B|, and the texels
    are float32 (e up to a few 2**-24 per sample, times N / 2 from the central
    difference): with |B| = 1/32 against |A| = 1 an exact float32 ramp already leaves
    2.4e-5 (hypothesis, 'dev' profile).  Frames conditioned worse than 100 are skipped."""
    A, B = np.array(A), np.array(B)
    N_ = np.cross(A, B)
    if np.linalg.norm(N_) < 1e-2 or max(np.linalg.norm(A), np.linalg.norm(B)) > 1e3:
        return
    n = _unit(N_)
    cond = (np.linalg.norm(np.cross(n, A)) + np.linalg.norm(np.cross(n, B))) / np.linalg.norm(N_)
    if cond > 100:
        return
    # red = 0.5 + 0.25 a (s - 1/2) + 0.25 b (t - 1/2): inside [0, 1], in a float32 texture
    tex = _ramp(0.25 * a, 0.25 * b, 0.5 - 0.125 * (a + b))
    got = bump.perturb_normals(n[None], A[None], B[None], np.array([[s, t]]), tex, scale, "clamp_to_edge",
                               _impl(sampler))[0]
    want = _displaced_normal(A, B, n, scale * 0.25 * a, scale * 0.25 * b)
    np.testing.assert_allclose(got, want, atol=2e-5 + 4 * 2.0 ** -24 * N * max(scale, 1.0) * cond)


@pytest.mark.parametrize("sampler", _samplers(True))
def test_ramp_tilts_by_the_analytic_angle_and_downhill(sampler):
    L, a, scale = 2.0, 0.8, 0.5
    tex = _ramp(a, 0.0, 0.1)
    n = np.array([[0.0, 0.0, 1.0]])
    pu, pv = np.array([[L, 0.0, 0.0]]), np.array([[0.0, L, 0.0]])
    out = bump.perturb_normals(n, pu, pv, np.array([[0.5, 0.5]]), tex, scale, "repeat", _impl(sampler))[0]
    # the displaced surface z = scale a x / L has slope scale a / L
    assert math.isclose(math.degrees(math.acos(out[2])), math.degrees(math.atan(scale * a / L)), abs_tol=1e-3)
    assert out[0] < 0 and abs(out[1]) < 1e-7   # bumps raise towards +n: the normal leans away from uphill
    assert abs(np.linalg.norm(out) - 1) < 1e-12


@pytest.mark.parametrize("sampler", _samplers(True))
def test_mirrored_uv_mapping_gives_the_same_surface(sampler):
    """u -> 1 - u flips p_u (N now points against n) and the height map with
    it: the displaced surface, hence the normal, is the same."""
    impl = _impl(sampler)
    n = np.array([[0.0, 0.0, 1.0]])
    pu, pv = np.array([[1.5, 0.2, 0.0]]), np.array([[0.1, 1.0, 0.0]])
    uv = np.array([[0.3, 0.6]])
    one = bump.perturb_normals(n, pu, pv, uv, _ramp(0.6, 0.3, 0.05), 0.4, "clamp_to_edge", impl)
    uv_m = np.array([[1.0 - uv[0, 0], uv[0, 1]]])
    mirrored = bump.perturb_normals(n, -pu, pv, uv_m, _ramp(0.6, 0.3, 0.05, flip_u=True), 0.4, "clamp_to_edge",
                                    impl)
    np.testing.assert_allclose(one, mirrored, atol=1e-5)
    assert not np.allclose(one, n)


@pytest.mark.parametrize("sampler", _samplers())
@given(n=vec, A=vec, B=vec, a=st.floats(-1, 1), scale=st.floats(-5, 5))
def test_perturbation_is_orthogonal_to_n(sampler, n, A, B, a, scale):
    """n' - (n'.n) n is the tangential part; n' = (n + D)/|n + D| with D . n = 0,
    so n'.n = 1/|n + D| > 0: the bumped normal stays in n's hemisphere."""
    if np.linalg.norm(n) < 1e-3:
        return
    nu = _unit(n)
    out = bump.perturb_normals(nu[None], np.array([A]), np.array([B]), np.array([[0.5, 0.5]]),
                               _ramp(0.5 * a, 0.0, 0.5 - 0.25 * a), scale, "repeat", _impl(sampler))[0]
    d = out / float(out @ nu) - nu     # recovers D
    assert float(out @ nu) > 0
    assert abs(float(d @ nu)) < 1e-9 * max(1.0, float(np.linalg.norm(d)))


def test_degenerate_frames_leave_normals_unchanged():
    impl = NumpyBilinear()
    tex = _ramp(0.9, 0.4, 0.0)
    n = np.array([[0.0, 0.6, 0.8], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    pu = np.array([[0.0, 0, 0], [0, 1, 0], [1.0, 0, 0]])
    pv = np.array([[0.0, 0, 0], [0, 2, 0], [2.0, 0, 0]])   # zero, and parallel (|p_u x p_v| = 0)
    out = bump.perturb_normals(n, pu, pv, np.full((3, 2), 0.5), tex, 1.0, "repeat", impl)
    assert np.array_equal(out, n)
    tri = np.array([[[0.0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]])
    uvs = np.array([[[0.0, 0], [1, 0], [0, 1]], [[0.2, 0.2]] * 3])
    out = bump.bump_normals(n[:2], np.full((2, 2), 0.5), tri, uvs, np.array([0, 1]), tex, 1.0, "repeat", impl)
    assert np.array_equal(out, n[:2])   # zero-area triangle; all-equal uvs
    assert bump.perturb_normals(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 2)), tex,
                                1.0, "repeat", impl).shape == (0, 3)


def test_bump_normals_indexes_triangle_frames():
    impl = NumpyBilinear()
    tex = _ramp(0.8, 0.0, 0.1)
    tri = np.array([[[0.0, 0, -2], [2, 0, -2], [0, 2, -2]], [[0.0, 0, -2], [0, 2, -2], [2, 0, -2]]])
    uvs = np.array([[[0.0, 0], [1, 0], [0, 1]], [[0.0, 0], [1, 0], [0, 1]]])
    n = np.array([[0.0, 0, 1]] * 3)
    out = bump.bump_normals(n, np.full((3, 2), 0.5), tri, uvs, np.array([0, 1, 0]), tex, 0.5, "repeat", impl)
    pu, pv = bump.tangent_frames(tri, uvs)
    want = bump.perturb_normals(n, pu[[0, 1, 0]], pv[[0, 1, 0]], np.full((3, 2), 0.5), tex, 0.5, "repeat", impl)
    assert np.array_equal(out, want)
    assert out[0, 0] < 0 and out[1, 1] < 0     # frame 1 maps u along +y


def test_bad_input():
    impl = NumpyBilinear()
    tex = _ramp(0.5)
    ok = dict(nrm=np.array([[0.0, 0, 1]]), dpdu=np.array([[1.0, 0, 0]]), dpdv=np.array([[0.0, 1, 0]]),
              uv=np.array([[0.5, 0.5]]), height=tex, scale=1.0, wrap="repeat", sampler_impl=impl)
    for key, bad, match in (("nrm", np.zeros((1, 3)), "nrm"), ("nrm", np.array([[np.nan, 0, 1]]), "nrm"),
                            ("dpdu", np.zeros((2, 3)), "dpdu"), ("uv", np.zeros((1, 3)), "uv"),
                            ("uv", np.array([[np.inf, 0]]), "uv"), ("height", np.zeros((4, 4)), "height"),
                            ("scale", float("nan"), "scale"), ("wrap", "wrapped", "wrap")):
        with pytest.raises(InputError, match=match):
            bump.perturb_normals(**(ok | {key: bad}))
    with pytest.raises(InputError, match="tri_uv"):
        bump.tangent_frames(np.zeros((2, 3, 3)), np.zeros((1, 3, 2)))
    with pytest.raises(InputError, match="tri_eye"):
        bump.tangent_frames(np.zeros((2, 3)), np.zeros((2, 3, 2)))
    with pytest.raises(InputError, match="tri_index"):
        bump.bump_normals(ok["nrm"], ok["uv"], np.zeros((1, 3, 3)), np.zeros((1, 3, 2)), np.array([1]), tex, 1.0,
                          "repeat", impl)


def _has_texture_stage():
    return any(v.available for v in get_registry().variants(stage="texture"))


@pytest.mark.skipif(not _has_texture_stage(), reason="no texture sampler registered (the renderer plans one for "
                    "bump-mapped materials)")
def test_recipe_for_the_renderers_fragment_path():
    """The wiring of docs/envmap.md: frames from the shown batch's eye and uv
    attributes, indexed by the visible triangle; a flat map changes nothing,
    a ramp tilts every normal of a plane facing the eye by the same angle."""
    from dataclasses import replace

    from workbench.render3d.pipeline import Renderer
    from workbench.scene3d.camera import look_at, perspective
    from workbench.scene3d.meshes import plane
    from workbench.scene3d.model import Camera, Light, Material, Object, Scene, Viewport
    from workbench.scene3d.transforms import rotate_x
    from workbench.stages import interp as interp_stage

    L, a, scale = 2.0, 0.8, 0.5
    cam = Camera(look_at([0, 0, 3], [0, 0, 0], [0, 1, 0]), perspective(60, 1, 0.5, 10), np.array([0, 0, 3.0]))
    mat = Material(bump=_ramp(a, 0.0, 0.1, n=64), bump_scale=scale)
    tile = Object(plane(L), model=rotate_x(90), material=mat)     # facing +z, u along +x, t along +y
    scene = Scene(cam, Viewport(48, 48), [tile], lights=[Light("point", position=(0, 0, 5))], shading="phong")
    r = Renderer(scene)
    f = r.render()
    names = [n for n, _ in r.plan.attributes]
    off = np.cumsum([0] + [w for _, w in r.plan.attributes])
    sl = {n: slice(off[k], off[k + 1]) for k, n in enumerate(names)}
    pix = np.flatnonzero(f.source.ravel() >= 0)
    shown = f.triangles
    at = lambda n: interp_stage.interpolate_at(r.impl["interp"], f.visibility, pix, shown.inv_w,  # noqa: E731
                                               shown.attrs[:, :, sl[n]])
    nrm, uv = at("normal"), at("uv")
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    tri = f.visibility.tri.ravel()[pix]
    inner = np.all((uv > 2.0 / 64) & (uv < 1 - 2.0 / 64), axis=1)
    impl = get_registry().resolve("texture", "bilinear").implementation()
    out = bump.bump_normals(nrm, uv, shown.attrs[:, :, sl["eye"]], shown.attrs[:, :, sl["uv"]], tri,
                            mat.bump, scale, mat.texture_wrap, impl)
    tilt = np.degrees(np.arccos(np.clip(np.sum(out * nrm, axis=1), -1, 1)))[inner]
    assert inner.sum() > 500
    np.testing.assert_allclose(tilt, math.degrees(math.atan(scale * a / L)), atol=1e-3)
    assert np.all(out[inner, 0] < 0)    # uphill along +x (u): the normals lean towards -x
    flat = replace(mat, bump=Texture.from_array(np.full((8, 8), 0.3, np.float32)))
    same = bump.bump_normals(nrm, uv, shown.attrs[:, :, sl["eye"]], shown.attrs[:, :, sl["uv"]], tri,
                             flat.bump, scale, flat.texture_wrap, impl)
    assert np.array_equal(same, nrm)
