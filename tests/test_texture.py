"""Texture stage: hard cases over every registered sampler, mip chains, the
texture sources (workbench.scene3d.textures) and the footprint reference
(workbench.exact.texture).  Properties are in test_texture_properties.py,
the contract checks in test_texture_contract.py."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.exact import texture as exact
from workbench.registry import get_registry
from workbench.scene3d import textures as src
from workbench.stages import texture as stage

VARIANTS = [pytest.param(v, id=v.id, marks=() if v.available else pytest.mark.skip(reason=v.unavailable_reason))
            for v in get_registry().variants(stage="texture")]
LINEAR = {"bilinear", "mipmap_nearest", "trilinear", "anisotropic"}


def run(variant, tex, s, t, derivs=None, wrap="repeat", dtype=np.float32):
    impl = variant.implementation()
    if derivs is None and impl.mipmapped:
        derivs = np.zeros(4)
    return stage.sample(impl, tex, np.asarray(s, np.float64), np.asarray(t, np.float64), derivs, wrap, dtype)


def rgba8(h, w, seed=0):
    return stage.Texture.from_array(np.random.default_rng(seed).integers(0, 256, (h, w, 4), dtype=np.uint8))


# -- mip chains -------------------------------------------------------------------------------
def test_mip_chain_7x5():
    base = np.random.default_rng(0).random((5, 7, 4)).astype(np.float32)
    tex = stage.Texture.from_array(base)
    assert [lv.shape for lv in tex.levels] == [(5, 7, 4), (2, 3, 4), (1, 1, 4)]
    b = base.astype(np.float64)
    for v in range(2):
        for u in range(3):  # the exact mean of a 2x2 block; row 4 and column 6 dropped
            assert np.allclose(tex.levels[1][v, u], b[2 * v:2 * v + 2, 2 * u:2 * u + 2].mean(axis=(0, 1)), atol=1e-7)
    assert np.allclose(tex.levels[2][0, 0], tex.levels[1][0:2, 0:2].astype(np.float64).mean(axis=(0, 1)), atol=1e-7)


def test_mip_chain_1x1_and_thin():
    assert stage.Texture.from_array(np.zeros((1, 1, 4), np.uint8)).n_levels == 1
    row = np.arange(9, dtype=np.float32).reshape(1, 9)
    tex = stage.Texture.from_array(row)
    assert [lv.shape[:2] for lv in tex.levels] == [(1, 9), (1, 4), (1, 2), (1, 1)]
    assert tex.levels[1][0, :, 0].tolist() == [0.5, 2.5, 4.5, 6.5]  # a side of 1 contributes its one texel


@pytest.mark.parametrize("shape", [(5, 7), (1, 1), (16, 16), (3, 1)])
def test_mip_levels_of_constant_texture_are_constant(shape):
    tex = stage.Texture.from_array(np.full(shape + (4,), 77, np.uint8))
    for lv in tex.levels[1:]:
        assert np.all(lv == np.float32(77 / 255))


# -- hard cases over the registry -------------------------------------------------------------
@pytest.mark.parametrize("wrap", stage.WRAP_MODES)
@pytest.mark.parametrize("variant", VARIANTS)
def test_edge_coordinates(variant, wrap):
    """s = 1.0, -0.0, 1e7 (texel edges) under each wrap mode."""
    tex = rgba8(5, 7, 1)
    T = tex.levels[0].astype(np.float64) / 255
    cs = np.array([1.0, -0.0, 1e7, 0.0, 0.5])
    got = run(variant, tex, cs, np.full(5, 0.5 / 5), wrap=wrap)
    for c, g in zip(cs, got):
        if variant.algorithm == "point":
            want = T[0, stage.wrap_index(np.floor(c * 7).astype(np.int64), 7, wrap)]
        else:
            x = c * 7 - 0.5
            i0 = int(np.floor(x))
            i = stage.wrap_index(np.array([i0, i0 + 1]), 7, wrap)
            want = (1 - (x - i0)) * T[0, i[0]] + (x - i0) * T[0, i[1]]
        assert np.allclose(g, want, atol=2e-5), (variant.id, wrap, c, g, want)
    if wrap == "repeat":
        assert np.allclose(got[0], got[3], atol=1e-6) and np.allclose(got[1], got[3], atol=1e-6)  # 1.0 and -0.0 are 0


@pytest.mark.parametrize("variant", VARIANTS)
def test_texel_centres_7x5_and_1x1(variant):
    for h, w in ((5, 7), (1, 1)):
        tex = rgba8(h, w, 2)
        u, v = np.meshgrid(np.arange(w), np.arange(h))
        got = run(variant, tex, ((u + 0.5) / w).ravel(), ((v + 0.5) / h).ravel(), dtype=np.uint8)
        assert np.array_equal(got, tex.levels[0].reshape(-1, 4)), variant.id
    one = rgba8(1, 1, 3)
    rng = np.random.default_rng(0)
    s = rng.uniform(-5, 5, 50)
    d = rng.normal(0, 3, (50, 4))
    for wrap in stage.WRAP_MODES:  # a 1 x 1 texture is its texel everywhere, at every lod
        got = run(variant, one, s, s[::-1], d if variant.algorithm in LINEAR - {"bilinear"} else None, wrap, np.uint8)
        assert np.all(got == one.levels[0][0, 0]), (variant.id, wrap)


def _levels_texture():
    levels = tuple(np.full((max(1, 8 >> k), 16 >> k, 4), float(k), np.float32) for k in range(5))
    return stage.Texture(levels, name="levels", scale=1.0)


def _derivs(lam):
    return np.array([2.0 ** lam / 16, 0.0, 0.0, 2.0 ** lam / 8])


def _tie_derivs(lam):
    """Derivatives whose lod is the tie ``lam`` = k + 1/2: exactly for k >= 1
    (log2(fl(2**(k + 1/2))) rounds to k + 1/2).  For k = 0 no float64 rho has
    log2(rho) == 0.5 (fl(sqrt 2) gives 0.5000000000000001, its predecessor
    0.49999999999999994), so the nearest float above is used: nearest_level
    still gives 0 there, because lambda + 1/2 rounds to 1.0."""
    return np.array([2.0 ** lam / 16, 0.0, 0.0, 2.0 ** lam / 8])  # isotropic: one anisotropic probe


@pytest.mark.parametrize("variant", VARIANTS)
def test_lambda_exactly_zero_and_half_integers(variant):
    impl = variant.implementation()
    if not impl.mipmapped:
        pytest.skip("not mipmapped")
    tex = _levels_texture()
    s, t = np.array([0.3, 0.8]), np.array([0.6, 0.1])
    assert stage.lod(tex, _derivs(0.0)[None])[0] == 0.0
    got0 = stage.sample(impl, tex, s, t, _derivs(0.0), "repeat")
    assert np.allclose(got0, 0.0), (variant.id, got0)  # lambda = 0 magnifies: level 0
    for k in range(4):
        d = _tie_derivs(k + 0.5)
        lam = stage.lod(tex, d[None])[0]
        assert lam == k + 0.5 or (k == 0 and lam == np.nextafter(0.5, 1)), "the test needs a tie"
        assert stage.nearest_level(lam, tex.n_levels) == k
        got = stage.sample(impl, tex, s, t, d, "repeat")[:, 0]
        if variant.algorithm == "mipmap_nearest":
            assert np.all(got == k), (variant.id, k, got)  # ties round down
        elif variant.algorithm in ("trilinear", "anisotropic"):
            assert np.allclose(got, k + 0.5, atol=1e-5), (variant.id, k, got)


@pytest.mark.parametrize("variant", VARIANTS)
def test_zero_derivatives_magnify(variant):
    impl = variant.implementation()
    if not impl.mipmapped:
        pytest.skip("not mipmapped")
    tex = rgba8(37, 50, 4)
    rng = np.random.default_rng(1)
    s, t = rng.uniform(-1, 2, 400), rng.uniform(-1, 2, 400)
    bil = get_registry().get("texture/bilinear@reference").implementation()
    want = stage.sample(bil, tex, s, t, None, "mirrored_repeat")
    for d in (np.zeros(4), np.zeros((400, 4)), np.float32([0, 0, 0, 0])):
        got = stage.sample(impl, tex, s, t, d, "mirrored_repeat")
        assert np.abs(got - want).max() <= stage.TOLERANCE, variant.id


@pytest.mark.parametrize("variant", VARIANTS)
def test_float32_coordinates(variant):
    tex = rgba8(8, 16, 5)
    rng = np.random.default_rng(2)
    s, t = rng.random(300, dtype=np.float32), rng.random(300, dtype=np.float32)
    impl = variant.implementation()
    d = np.float32([0.02, 0.01, -0.01, 0.03]) if impl.mipmapped else None
    a = stage.sample(impl, tex, s, t, d, "repeat")
    b = stage.sample(impl, tex, s.astype(np.float64), t.astype(np.float64), None if d is None else d.astype(np.float64),
                     "repeat")
    assert np.abs(a - b).max() <= stage.TOLERANCE, variant.id  # float32 input is exact in float64


@pytest.mark.parametrize("variant", VARIANTS)
def test_bad_input(variant):
    impl = variant.implementation()
    tex = rgba8(4, 4)
    d = np.zeros(4)
    with pytest.raises(InputError) as e:
        stage.sample(impl, tex, [np.nan], [0.0], d)
    assert e.value.argument == "s"
    with pytest.raises(InputError) as e:
        stage.sample(impl, tex, [0.0, 1.0], [0.0], d)
    assert e.value.argument == "t"
    with pytest.raises(InputError) as e:
        stage.sample(impl, tex, [0.0], [0.0], d, wrap="border")
    assert e.value.argument == "wrap"
    with pytest.raises(InputError) as e:
        stage.sample(impl, tex, [0.0], [0.0], d, dtype=np.float64)
    assert e.value.argument == "dtype"
    with pytest.raises(InputError) as e:
        stage.sample(impl, np.zeros((4, 4, 4)), [0.0], [0.0], d)
    assert e.value.argument == "texture"
    if impl.mipmapped:
        for bad in (None, np.zeros((2, 4)), [np.inf, 0, 0, 0]):
            with pytest.raises(InputError) as e:
                stage.sample(impl, tex, [0.0], [0.0], bad)
            assert e.value.argument == "derivs"


# -- texture sources --------------------------------------------------------------------------
def test_checkerboard_formats_and_squares():
    tex = src.checkerboard(8, 4, colours=([1, 0, 0], [0, 0, 1, 0.5]))
    T = tex.levels[0]
    assert T.dtype == np.uint8 and T.shape == (8, 8, 4)
    assert T[0, 0].tolist() == [255, 0, 0, 255] and T[0, 2].tolist() == [0, 0, 255, 128]
    assert T[2, 0].tolist() == [0, 0, 255, 128] and T[2, 2].tolist() == [255, 0, 0, 255]
    f = src.checkerboard([6, 4], [3, 2], format="float32")
    assert f.levels[0].dtype == np.float32 and f.levels[0].shape == (4, 6, 4)
    assert f.levels[0][:, :, 0].tolist() == [[1, 1, 0, 0, 1, 1]] * 2 + [[0, 0, 1, 1, 0, 0]] * 2


def test_gradient_is_reproduced_by_bilinear():
    tex = src.gradient(16, start=[0, 0, 0], end=[1, 0.5, 0.25], axis="s", format="float32")
    bil = get_registry().get("texture/bilinear@reference").implementation()
    s = np.linspace(0.5 / 16, 1 - 0.5 / 16, 101)
    got = stage.sample(bil, tex, s, np.full(101, 0.3), wrap="clamp_to_edge")
    assert np.allclose(got[:, :3], s[:, None] * [1, 0.5, 0.25], atol=1e-6)
    assert np.allclose(src.gradient(4, axis="t", format="float32").levels[0][:, 0, 0], [0.125, 0.375, 0.625, 0.875])


def test_value_noise_is_deterministic_and_tileable():
    a = src.value_noise(64, seed=3, octaves=3)
    b = src.value_noise(64, seed=3, octaves=3)
    c = src.value_noise(64, seed=4, octaves=3)
    assert np.array_equal(a.levels[0], b.levels[0]) and not np.array_equal(a.levels[0], c.levels[0])
    f = src.value_noise([32, 16], seed=1, format="float32").levels[0]
    assert f.shape == (16, 32, 4) and 0 <= f[..., 0].min() and f[..., 0].max() <= 1 and np.all(f[..., 3] == 1)
    # tileable: the jump across the wrap is no larger than between neighbours inside
    g = f[..., 0]
    assert np.abs(g[:, 0] - g[:, -1]).max() <= np.abs(np.diff(g, axis=1)).max() + 1e-6


def test_load_texture_row_order_and_modes(tmp_path):
    from PIL import Image

    from workbench.image import save_png

    fb = np.zeros((3, 4, 3), np.uint8)
    fb[0] = [255, 0, 0]  # row 0 = bottom of the upright picture
    save_png(fb, tmp_path / "a.png")
    tex = src.load_texture(tmp_path / "a.png")
    assert tex.levels[0].shape == (3, 4, 4) and tex.levels[0][0, 0].tolist() == [255, 0, 0, 255]
    assert tex.levels[0][2, 0].tolist() == [0, 0, 0, 255]
    top_red = np.zeros((2, 2), np.uint8)
    top_red[0] = 200  # row 0 of a file is its top
    Image.fromarray(top_red, "L").convert("LA").save(tmp_path / "la.png")
    Image.fromarray(top_red, "L").convert("P").save(tmp_path / "p.png")
    Image.fromarray(top_red.astype(np.uint16) * 257).save(tmp_path / "i16.png")
    for name in ("la.png", "p.png", "i16.png"):
        tex = src.load_texture(tmp_path / name)
        assert tex.levels[0][1, 0, :3].tolist() == [200] * 3 and tex.levels[0][0, 0, :3].tolist() == [0] * 3, name
    f = src.load_texture(tmp_path / "a.png", format="float32")
    assert f.levels[0].dtype == np.float32 and f.levels[0][0, 0, 0] == 1.0


def test_texture_sources_errors(tmp_path):
    (tmp_path / "junk.png").write_text("not a png")
    cases = [
        ({"checkerboard": {"size": 8, "checks": 0}}, "texture.checkerboard.checks"),
        ({"checkerboard": {"size": -1}}, "texture.checkerboard.size"),
        ({"checkerboard": {"colours": [[1, 1, 1]]}}, "texture.checkerboard.colours"),
        ({"checkerboard": {"colours": [[1, 1, 1], [2, 0, 0]]}}, "texture.checkerboard.colours[1]"),
        ({"checkerboard": {"format": "rgb16"}}, "texture.checkerboard.format"),
        ({"checkerboard": {"squares": 3}}, "texture.checkerboard.squares"),
        ({"gradient": {"axis": "x"}}, "texture.gradient.axis"),
        ({"noise": {"seed": -1}}, "texture.noise.seed"),
        ({"noise": {"octaves": 0}}, "texture.noise.octaves"),
        ({"noise": 3}, "texture.noise"),
        ({"file": "missing.png"}, "texture.file"),
        ({"file": "junk.png"}, "texture.file"),
        ({"file": "junk.png", "format": "f16"}, "texture.format"),
        ({}, "texture"),
        ({"file": "a.png", "noise": {}}, "texture"),
        ({"marble": {}}, "texture.marble"),
        (42, "texture"),
    ]
    for spec, key in cases:
        with pytest.raises(InputError) as e:
            src.texture_from_spec(spec, tmp_path)
        assert e.value.argument == key, (spec, e.value)
    assert "positive integer" in str(pytest.raises(InputError, src.texture_from_spec,
                                                   {"checkerboard": {"checks": 0}}).value)


def test_texture_from_spec_sources(tmp_path):
    from workbench.image import save_png

    save_png(np.full((2, 2, 3), 9, np.uint8), tmp_path / "wood.png")
    assert src.texture_from_spec({"file": "wood.png"}, tmp_path).levels[0][0, 0].tolist() == [9, 9, 9, 255]
    assert src.texture_from_spec("wood.png", tmp_path).width == 2
    assert src.texture_from_spec({"checkerboard": {"size": 256, "checks": 8}}).width == 256
    n = src.texture_from_spec({"noise": {"size": 32, "seed": 3}})
    assert np.array_equal(n.levels[0], src.value_noise(32, seed=3).levels[0])
    g = src.texture_from_spec({"gradient": {"size": [8, 2], "format": "float32"}})
    assert g.levels[0].dtype == np.float32 and g.height == 2


# -- the footprint reference ------------------------------------------------------------------
def test_footprint_reference_basics():
    tex = rgba8(5, 7, 6)
    rng = np.random.default_rng(3)
    s, t = rng.uniform(-1, 2, 50), rng.uniform(-1, 2, 50)
    bil = get_registry().get("texture/bilinear@reference").implementation()
    for wrap in stage.WRAP_MODES:  # a zero footprint is the bilinear sample
        assert np.allclose(exact.footprint_reference(tex, s, t, np.zeros(4), wrap, n=4),
                           stage.sample(bil, tex, s, t, None, wrap), atol=1e-6)
    const = stage.Texture.from_array(np.full((4, 4, 4), 0.25, np.float32))
    assert np.allclose(exact.footprint_reference(const, s, t, rng.normal(0, 2, (50, 4))), 0.25)
    assert exact.footprint_reference(tex, [], [], np.zeros(4)).shape == (0, 4)
    for bad, arg in (((tex, [0.0], [0.0], [1, 2, 3]), "derivs"), ((tex, [np.inf], [0.0], np.zeros(4)), "s"),
                     ((tex, [0.0], [0.0], np.zeros(4), "clamp"), "wrap")):
        with pytest.raises(InputError) as e:
            exact.footprint_reference(*bad)
        assert e.value.argument == arg


def test_minification_aliasing_ranks_samplers():
    """A fine checkerboard seen minified 8x: point aliases, mipmaps blur towards grey, the reference is grey."""
    tex = src.checkerboard(64, 32, format="float32")
    rng = np.random.default_rng(4)
    s, t = rng.random(400), rng.random(400)
    d = np.array([8 / 64, 0, 0, 8 / 64])
    reg = get_registry()
    score = {a: exact.score(reg.get(f"texture/{a}@reference"), tex, s, t, d, n=16)["rmse"]
             for a in ("point", "bilinear", "mipmap_nearest", "trilinear", "anisotropic")}
    assert score["point"] > 0.3 and score["bilinear"] > 0.2
    assert score["trilinear"] < 0.05 and score["mipmap_nearest"] < 0.05 and score["anisotropic"] < 0.05, score
    from workbench.exact import score as generic

    assert generic(reg.get("texture/trilinear@reference"), tex, s, t, d)["samples"] == 400


def test_anisotropic_beats_trilinear_on_oblique_footprint():
    tex = src.checkerboard(128, 32, format="float32")
    rng = np.random.default_rng(5)
    s, t = rng.random(300), rng.random(300)
    d = np.array([0.25 / 128, 0, 0, 12 / 128])  # 12:1 footprint, stretched along t
    reg = get_registry()
    tri = exact.score(reg.get("texture/trilinear@reference"), tex, s, t, d)["rmse"]
    ani = exact.score(reg.get("texture/anisotropic@reference"), tex, s, t, d)["rmse"]
    assert ani < tri, (ani, tri)


@pytest.mark.parametrize("shape", [(8, 8), (5, 7), (4, 16), (1, 1), (16, 1)])
def test_trilinear_uint8_fast_paths_within_one_level_of_the_reference(shape):
    """The Numba trilinear's uint8 fixed-point path (16-bit levels, 11-bit weights) and its
    power-of-two address path stay within one level of the reference on every wrap pair, with
    coordinates on texel edges and centres and a lambda from magnification to past the last level."""
    from workbench.registry import get_registry
    from workbench.stages.texture import WRAP_MODES, Texture, sample

    reg = get_registry()
    fast, ref = (reg.get(f"texture/trilinear@{b}") for b in ("numba", "reference"))
    if not fast.available:
        pytest.skip(fast.unavailable_reason)
    rng = np.random.default_rng(sum(shape))
    h, w = shape
    tex = Texture.from_array(rng.integers(0, 256, (h, w, 4), dtype=np.uint8))
    n = 600
    s = np.concatenate([rng.uniform(-3, 3, n), np.arange(-2 * w, 3 * w) / w, (np.arange(-w, 2 * w) + 0.5) / w])
    t = np.resize(np.concatenate([rng.uniform(-3, 3, n), np.arange(-2 * h, 3 * h) / h]), s.size)
    scale = 2.0 ** rng.uniform(-2, 6, s.size)
    ang = rng.uniform(0, np.pi, s.size)
    derivs = np.stack([scale * np.cos(ang) / w, scale * np.sin(ang) / h,
                       -scale * np.sin(ang) / w * 0.5, scale * np.cos(ang) / h * 0.5], axis=1)
    for ws in WRAP_MODES:
        for wt in WRAP_MODES:
            a = sample(fast.implementation(), tex, s, t, derivs, (ws, wt), np.uint8).astype(int)
            b = sample(ref.implementation(), tex, s, t, derivs, (ws, wt), np.uint8).astype(int)
            assert np.abs(a - b).max() <= 1, (shape, ws, wt, int(np.abs(a - b).argmax()))


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("where", ["s", "t", "derivs"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_deep_in_a_large_batch_is_named(variant, where, value):
    """A non-finite value past the first block and chunk of a kernel (samplers that
    check finiteness themselves, ``checks_finite``, must find it too): InputError
    naming the argument; float32 and float64 input, uint8 and float32 output."""
    impl = variant.implementation()
    if where == "derivs" and not impl.mipmapped:
        pytest.skip("not mipmapped: derivatives are ignored")
    tex = rgba8(16, 16, 3)
    rng = np.random.default_rng(4)
    P, at = 40_000, 33_333
    for dt in (np.float32, np.float64):
        s, t = rng.random(P).astype(dt), rng.random(P).astype(dt)
        d = np.tile(np.array([0.3, 0.0, 0.0, 0.3], dt), (P, 1)) if impl.mipmapped else None
        {"s": s, "t": t}.get(where, d[:, 0] if d is not None else s)[at] = value
        for out in (np.uint8, np.float32):
            with pytest.raises(InputError) as e:
                stage.sample(impl, tex, s, t, d, "clamp_to_edge", out)
            assert e.value.argument == where, (variant.id, dt, out)
