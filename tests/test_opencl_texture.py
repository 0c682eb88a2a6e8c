"""Parity of the OpenCL texture samplers (``texture/*@opencl``) with their twins.

Parametrised over the registry: every ``texture`` variant of backend
``opencl`` is compared with the ``reference`` (and, where registered, the
``numba``) variant of its algorithm, through the stage boundary
:func:`workbench.stages.texture.sample`; where no reference is registered
(a third-party OpenCL sampler of a new algorithm, say), with the NumPy
transcription of the contract below, if it knows the algorithm.
Tolerances are the variants' stated ones: ``TOLERANCE`` (absolute) on
float32 output, one level on uint8 output.

Inputs: random coordinates (hypothesis, and seeded arrays), every wrap
mode on each axis, RGBA8 and float32 textures of 7 x 5, 1 x 1, 1 x 9 and
8 x 8 texels, float32 / float64 / mixed coordinates and derivatives, and
the hard cases of issue 4: coordinates on texel edges and centres,
s = 1.0, -0.0, 1e7 (and 1e300, checked against exact integer wrapping),
lambda exactly 0 and exactly k + 1/2, zero derivatives.  Also the upload
cache: a second call with the same texture does not upload again.
Skipped cleanly when OpenCL (pyopencl, a platform, a device) is unavailable.
"""

from __future__ import annotations

import gc
import importlib.util
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench import opencl as ocl
from workbench.errors import UnknownVariantError
from workbench.registry import get_registry
from workbench.stages.texture import TOLERANCE, WRAP_MODES, Texture, lod, sample, to_u8, wrap_index

REG = get_registry()
VARIANTS = REG.variants(stage="texture", backend="opencl")
_REASON = ocl.unavailable_reason() if any(v.available for v in VARIANTS) else "no pyopencl"
MARKS = (pytest.mark.skip(reason=f"OpenCL unavailable: {_REASON}"),) if _REASON else ()
PARAMS = [pytest.param(v, id=v.id, marks=MARKS) for v in VARIANTS]
WRAPS = [(a, b) for a in WRAP_MODES for b in WRAP_MODES]


# -- the contract, transcribed (used only where no reference is registered) ----

def _bilinear_level(tex, k, s, t, wrap):
    lv = tex.levels[k].astype(np.float64) * (tex.scale if tex.levels[k].dtype == np.uint8 else 1.0)
    h, w = lv.shape[:2]
    out = []
    for c, n, mode in ((s, w, wrap[0]), (t, h, wrap[1])):
        x = np.asarray(c, np.float64) * n - 0.5
        fl = np.floor(x)
        i0 = np.clip(fl, -1, n) if mode == "clamp_to_edge" else np.fmod(fl, 2.0 * n)
        out.append((wrap_index(i0.astype(np.int64), n, mode), wrap_index(i0.astype(np.int64) + 1, n, mode),
                    (x - fl)[:, None]))
    (i0, i1, a), (j0, j1, b) = out
    return (1 - a) * (1 - b) * lv[j0, i0] + a * (1 - b) * lv[j0, i1] + (1 - a) * b * lv[j1, i0] + a * b * lv[j1, i1]


class _Transcription:
    """The contract's math in float64 NumPy (point, bilinear, trilinear)."""

    def __init__(self, algorithm):
        self.algorithm = algorithm
        self.mipmapped = algorithm == "trilinear"

    def sample(self, tex, s, t, derivs, wrap, out):
        if self.algorithm == "point":
            lv = tex.levels[0].astype(np.float64) * tex.scale
            h, w = lv.shape[:2]
            fl = [np.floor(np.asarray(c, np.float64) * n) for c, n in ((s, w), (t, h))]
            u = [wrap_index((np.clip(f, -1, n) if m == "clamp_to_edge" else np.fmod(f, 2.0 * n)).astype(np.int64),
                            n, m) for f, n, m in zip(fl, (w, h), wrap)]
            v = lv[u[1], u[0]]
        elif self.algorithm == "bilinear":
            v = _bilinear_level(tex, 0, s, t, wrap)
        else:
            lam = np.broadcast_to(lod(tex, derivs), s.shape)
            v = _bilinear_level(tex, 0, s, t, wrap)
            last = tex.n_levels - 1
            for p in np.nonzero(lam > 0)[0]:
                d = math.floor(lam[p]) if np.isfinite(lam[p]) else last
                k0, k1 = min(d, last), min(d + 1, last)
                f = lam[p] - d if d < last else 0.0
                sp, tp = s[p:p + 1], t[p:p + 1]
                v[p] = (1 - f) * _bilinear_level(tex, k0, sp, tp, wrap)[0] + f * _bilinear_level(tex, k1, sp, tp, wrap)[0]
        v32 = v.astype(np.float32)
        out[...] = to_u8(v32) if out.dtype == np.uint8 else v32


def twins(variant):
    """The reference (else the transcription) and the Numba twin of ``variant``'s algorithm."""
    out = []
    for backend in ("reference", "numba"):
        try:
            v = REG.get(f"texture/{variant.algorithm}@{backend}")
        except UnknownVariantError:
            continue
        if backend == "numba" and importlib.util.find_spec(v.load.partition(":")[0]) is None:
            continue  # registered, module not written yet: the reference is the yardstick
        if v.available:
            out.append((v.id, v.implementation()))
    if not any(name.endswith("@reference") for name, _ in out):
        if variant.algorithm not in ("point", "bilinear", "trilinear"):
            pytest.skip(f"no reference for {variant.algorithm}")
        out.insert(0, ("contract transcription", _Transcription(variant.algorithm)))
    return out


# -- textures and inputs -------------------------------------------------------

def _texture(w, h, dtype, seed=0):
    rng = np.random.default_rng(seed + 31 * w + h)
    img = rng.integers(0, 256, (h, w, 4)).astype(np.uint8) if dtype == "u8" else \
        rng.random((h, w, 4)).astype(np.float32)
    return Texture.from_array(img, name=f"random {w}x{h} {dtype}")


TEXTURES = {(w, h, d): _texture(w, h, d) for w, h in ((7, 5), (1, 1), (1, 9), (8, 8)) for d in ("u8", "f32")}


def _derivs_for(impl, tex, lam):
    """One row of derivatives per lambda: ds/dx = 2^lam / w (lambda = -inf: zeros)."""
    lam = np.asarray(lam, np.float64)
    d = np.zeros((lam.shape[0], 4))
    finite = np.isfinite(lam)
    d[finite, 0] = np.exp2(lam[finite]) / tex.width
    return d


def check_parity(variant, tex, s, t, wrap, derivs=None, what=""):
    impl = variant.implementation()
    for dtype in (np.float32, np.uint8):
        got = sample(impl, tex, s, t, derivs=derivs, wrap=wrap, dtype=dtype)
        for name, twin in twins(variant):
            want = sample(twin, tex, s, t, derivs=derivs, wrap=wrap, dtype=dtype)
            if dtype == np.uint8:
                err = np.abs(got.astype(np.int64) - want.astype(np.int64))
                bad = np.nonzero(err.max(axis=1) > 1)[0]
            else:
                err = np.abs(got.astype(np.float64) - want.astype(np.float64))
                bad = np.nonzero(err.max(axis=1) > TOLERANCE)[0]
            if bad.size:
                p = bad[0]
                dp = None if derivs is None else np.asarray(derivs).reshape(-1, 4)[min(p, len(derivs) - 1)]
                raise AssertionError(
                    f"{variant.id} vs {name} {what} on {tex.name} wrap={wrap} out={np.dtype(dtype).name}: "
                    f"{bad.size} samples differ, first s={s[p]!r} t={t[p]!r} derivs={dp} "
                    f"got {got[p].tolist()} want {want[p].tolist()}")


# -- parity --------------------------------------------------------------------

@pytest.mark.parametrize("variant", PARAMS)
@pytest.mark.parametrize("key", list(TEXTURES), ids=lambda k: f"{k[0]}x{k[1]}-{k[2]}")
def test_random_coordinates_every_wrap_mode(variant, key):
    tex = TEXTURES[key]
    rng = np.random.default_rng(7)
    n = 400
    s, t = rng.uniform(-2.5, 3.5, n), rng.uniform(-2.5, 3.5, n)
    lam = rng.uniform(-2.0, tex.n_levels + 1.0, n)
    for wrap in WRAPS:
        check_parity(variant, tex, s, t, wrap, _derivs_for(variant, tex, lam), "random float64")
    s32, t32 = s.astype(np.float32), t.astype(np.float32)
    for wrap in (("repeat", "mirrored_repeat"), ("clamp_to_edge", "repeat")):
        check_parity(variant, tex, s32, t32, wrap, _derivs_for(variant, tex, lam).astype(np.float32),
                     "random float32")
        check_parity(variant, tex, s32, t, wrap, _derivs_for(variant, tex, lam), "mixed float32/float64")


@pytest.mark.parametrize("variant", PARAMS)
@given(data=st.data())
def test_random_samples_hypothesis(variant, data):
    key = data.draw(st.sampled_from(list(TEXTURES)), label="texture")
    tex = TEXTURES[key]
    wrap = data.draw(st.sampled_from(WRAPS), label="wrap")
    coord = st.one_of(st.floats(-4, 4, width=32), st.integers(-16, 16).map(lambda k: k / 16),
                      st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e7, -1e7, 0.5]))
    n = data.draw(st.integers(1, 12), label="n")
    s = np.array(data.draw(st.lists(coord, min_size=n, max_size=n), label="s"), np.float64)
    t = np.array(data.draw(st.lists(coord, min_size=n, max_size=n), label="t"), np.float64)
    deriv = st.one_of(st.just(0.0), st.floats(-4, 4, width=32), st.floats(-1e-3, 1e-3))
    d = np.array(data.draw(st.lists(st.tuples(deriv, deriv, deriv, deriv), min_size=n, max_size=n),
                           label="derivs"), np.float64).reshape(n, 4)
    check_parity(variant, tex, s, t, wrap, d, "hypothesis")


def _edges_and_centres(n):
    k = np.arange(-n, 2 * n + 1, dtype=np.float64)
    return np.concatenate([k / n, (k + 0.5) / n])


@pytest.mark.parametrize("variant", PARAMS)
@pytest.mark.parametrize("dtype", ["u8", "f32"])
def test_hard_coordinates(variant, dtype):
    """Texel edges and centres, s = 1.0, -0.0, 1e7 on every wrap mode, both coordinate dtypes."""
    specials = np.array([1.0, -0.0, 0.0, 1e7, -1e7, 1e7 + 0.5, np.nextafter(1.0, 0.0), 2.0 ** -30])
    for (w, h) in ((7, 5), (1, 1), (8, 8)):
        tex = TEXTURES[(w, h, dtype)]
        s = np.concatenate([_edges_and_centres(w), specials])
        s, t = np.meshgrid(s, np.concatenate([_edges_and_centres(h), specials]))
        s, t = s.ravel(), t.ravel()
        d = np.array([[0.0, 0.0, 0.0, 0.0]])
        for wrap in WRAPS:
            check_parity(variant, tex, s, t, wrap, d, "edges, centres and specials")
            check_parity(variant, tex, s.astype(np.float32), t.astype(np.float32), wrap, d,
                         "edges, centres and specials (float32)")


def _lambda_derivs(tex, lam):
    """Rows of derivatives (1, 4) whose lod() is exactly ``lam``, found among the
    floats next to ds/dx = 2^lam / w; where none is exact (lambda = 1/2: no float64
    rho has log2(rho) == 0.5), the nearest below and above it."""
    x = 2.0 ** lam / tex.width
    xs = [x]
    for direction in (np.inf, -np.inf):
        y = x
        for _ in range(24):
            y = np.nextafter(y, direction)
            xs.append(y)
    rows = [np.array([[v, 0.0, 0.0, 0.0]]) for v in xs]
    lams = np.array([lod(tex, r)[0] for r in rows])
    exact = [r for r, l in zip(rows, lams) if l == lam]
    if exact:
        return exact[:1]
    assert lam == 0.5, f"no derivatives give lambda = {lam} exactly on {tex.name}"
    below, above = np.where(lams < lam, lams, -np.inf).argmax(), np.where(lams > lam, lams, np.inf).argmin()
    return [rows[below], rows[above]]


@pytest.mark.parametrize("variant", PARAMS)
def test_hard_lambdas(variant):
    """lambda exactly 0 and exactly k + 1/2, zero derivatives, per-sample and shared rows."""
    if not variant.implementation().mipmapped:
        pytest.skip("not mipmapped: derivatives are ignored")
    rng = np.random.default_rng(3)
    s, t = rng.uniform(-1, 2, 64), rng.uniform(-1, 2, 64)
    for dtype in ("u8", "f32"):
        for (w, h) in ((7, 5), (8, 8), (1, 1)):
            tex = TEXTURES[(w, h, dtype)]
            rows = [np.zeros((1, 4))]
            for lam in [0.0] + [k + 0.5 for k in range(tex.n_levels + 1)] + [1.0, 2.0]:
                rows += _lambda_derivs(tex, lam)
            for d in rows:
                for wrap in (("repeat", "repeat"), ("clamp_to_edge", "mirrored_repeat")):
                    check_parity(variant, tex, s, t, wrap, d[0], f"lambda {lod(tex, d)[0]} shared")
                    check_parity(variant, tex, s, t, wrap, np.repeat(d, s.shape[0], axis=0),
                                 f"lambda {lod(tex, d)[0]} per sample")
            huge = np.array([1e300, 0.0, 0.0, 0.0])  # its square overflows: lambda = inf, the last level
            check_parity(variant, tex, s, t, ("repeat", "repeat"), huge, "huge derivatives")


def _exact_wrap(c: float, n: int, mode: str) -> int:
    """floor(c n) wrapped, in exact integer arithmetic."""
    i = math.floor(Fraction(c * n))  # the float64 product s w (rounded), then floor exactly
    if mode == "repeat":
        return i % n
    if mode == "clamp_to_edge":
        return min(max(i, 0), n - 1)
    a = i % (2 * n) - n
    return (n - 1) - (a if a >= 0 else -(1 + a))


@pytest.mark.parametrize("variant", [p for p in PARAMS if p.values[0].algorithm == "point"])
def test_huge_coordinates_wrap_exactly(variant):
    """Point sampling at |s| up to 1e300 picks the texel exact integer wrapping picks
    (the index is reduced exactly before wrapping, never overflowed)."""
    tex = Texture.from_array(np.arange(7, dtype=np.float32).reshape(1, 7), mipmaps=False)
    s = np.array([1e300, -1e300, 2.0 ** 62 + 2.0 ** 11, -(2.0 ** 63), 1e17 + 8, 123456789.123, -1e19])
    for mode in WRAP_MODES:
        got = sample(variant.implementation(), tex, s, np.zeros_like(s), wrap=mode)[:, 0]
        want = [_exact_wrap(float(c), 7, mode) for c in s]
        assert got.tolist() == want, (mode, s.tolist(), got.tolist(), want)


def fixed_point_u8(variant, tex, dtype) -> bool:
    """Bilinear of an RGBA8 texture to uint8: the Numba twin's 16-bit fixed-point blend."""
    return variant.algorithm == "bilinear" and tex.levels[0].dtype == np.uint8 and np.dtype(dtype) == np.uint8


@pytest.mark.parametrize("variant", [p for p in PARAMS if p.values[0].algorithm in ("bilinear", "trilinear")])
def test_staged_kernel_checks_each_block(variant):
    """The staged RGBA8 kernel checks its own blocks (no host pass over s and t):
    a block with a coordinate beyond 2^22 texels takes the double address path,
    one beyond EXACT_FROM makes the host run the call again with the exactly
    reducing build, the rest the float32 path; every sample as the Numba twin's
    (float32 output bit-identical, uint8 within one level) and the reference's.
    Trilinear with zero derivatives (lambda = -inf: level 0) takes the same
    kernel; it is held to the tolerance."""
    import re

    from workbench_plugins.texture import _opencl as O

    cl_limit = re.search(r"#define EXACT_FROM_CL (\S+)", O.CL_FILE.read_text()).group(1)
    assert float.fromhex(cl_limit) == O.EXACT_FROM  # the kernel's check and the host's choice agree
    algo = variant.algorithm
    try:
        twin = REG.get(f"texture/{algo}@numba").implementation()
    except UnknownVariantError:
        pytest.skip("no Numba twin")
    ref = REG.get(f"texture/{algo}@reference").implementation()
    impl = variant.implementation()
    d = np.zeros(4) if algo == "trilinear" else None
    tex = TEXTURES[(8, 8, "u8")]
    rng = np.random.default_rng(3)
    P = 5 * O.STAGE + 17
    for dt in (np.float32, np.float64):
        base_s, base_t = rng.uniform(-2, 3, P).astype(dt), rng.uniform(-2, 3, P).astype(dt)
        for bump in (None, 2.0 ** 23 / 8 + 0.3, 2.0 ** 30 / 8 + 0.7, -(2.0 ** 40)):
            s, t = base_s.copy(), base_t.copy()
            if bump is not None:
                s[O.STAGE + 5] = dt(bump)          # block 1 only
                t[3 * O.STAGE + 1] = dt(-bump)     # block 3 only
            for wrap in (("repeat", "repeat"), ("clamp_to_edge", "repeat"), ("mirrored_repeat", "clamp_to_edge")):
                a = sample(impl, tex, s, t, d, wrap=wrap, dtype=np.float32)
                b = sample(twin, tex, s, t, d, wrap=wrap, dtype=np.float32)
                c = sample(ref, tex, s, t, d, wrap=wrap, dtype=np.float32)
                assert algo != "bilinear" or np.array_equal(a.view(np.int32), b.view(np.int32)), (dt, bump, wrap)
                assert np.abs(a - c).max() <= TOLERANCE and np.abs(b - c).max() <= TOLERANCE, (dt, bump, wrap)
                a8 = sample(impl, tex, s, t, d, wrap=wrap, dtype=np.uint8).astype(int)
                b8 = sample(twin, tex, s, t, d, wrap=wrap, dtype=np.uint8).astype(int)
                assert np.abs(a8 - b8).max() <= 1 and np.abs(a8 - to_u8(c)).max() <= 1, (dt, bump, wrap)


@pytest.mark.parametrize("variant", PARAMS)
def test_bit_identical_to_numba_twin(variant):
    """Point and bilinear restate the Numba twins' arithmetic (float64 coordinates,
    float32 lerps, RGBA8 blended in texel units, the same uint8 rounding): identical
    bits, except bilinear RGBA8 to uint8, which the Numba twin blends in 16-bit
    fixed point (within one level, on a few channels in a hundred).  Trilinear is
    held to the stated tolerance only (check_parity): its Numba twin reorganises
    the two-level blend for speed, and per-sample lambdas go through the device's
    log2 / hypot."""
    if variant.algorithm not in ("point", "bilinear"):
        pytest.skip("held to the stated tolerance (see test_random_coordinates_every_wrap_mode)")
    try:
        twin = REG.get(f"texture/{variant.algorithm}@numba")
    except UnknownVariantError:
        pytest.skip("no Numba twin")
    if not twin.available or importlib.util.find_spec(twin.load.partition(":")[0]) is None:
        pytest.skip("Numba twin unavailable")
    impl, nb = variant.implementation(), twin.implementation()
    rng = np.random.default_rng(11)
    s, t = rng.uniform(-2, 3, 3000), rng.uniform(-2, 3, 3000)
    for key in ((7, 5, "u8"), (8, 8, "f32"), (1, 9, "u8")):
        tex = TEXTURES[key]
        for d in (np.array([0.3, 0.1, -0.05, 0.2]), np.array([0.01, 0.0, 0.0, 0.02]), np.zeros(4)):
            for wrap in WRAPS[::4]:
                for dtype in (np.float32, np.uint8):
                    for coords in ((s, t), (s.astype(np.float32), t.astype(np.float32))):
                        a = sample(impl, tex, *coords, derivs=d, wrap=wrap, dtype=dtype)
                        b = sample(nb, tex, *coords, derivs=d, wrap=wrap, dtype=dtype)
                        if fixed_point_u8(variant, tex, dtype):
                            # the Numba twin blends RGBA8 to uint8 in 16-bit fixed point, this one in
                            # float32: one level apart at most, on a few channels in a hundred
                            diff = np.abs(a.astype(np.int16) - b.astype(np.int16))
                            assert diff.max() <= 1 and (diff > 0).mean() < 0.05, (
                                f"{variant.id} vs {twin.id} on {tex.name} wrap={wrap}: max {diff.max()}, "
                                f"{(diff > 0).mean():.3f} of the channels differ")
                            continue
                        bad = np.nonzero((a.view(np.uint8) != b.view(np.uint8)).reshape(len(s), -1).any(axis=1))[0]
                        assert bad.size == 0, (f"{variant.id} vs {twin.id} on {tex.name} wrap={wrap} "
                                               f"derivs={d.tolist()} out={np.dtype(dtype).name}: first "
                                               f"s={coords[0][bad[0]]!r} t={coords[1][bad[0]]!r} "
                                               f"{a[bad[0]].tolist()} != {b[bad[0]].tolist()}")


# -- the upload cache ----------------------------------------------------------

@pytest.mark.parametrize("variant", PARAMS)
def test_texture_uploaded_once(variant):
    from workbench_plugins.texture import _opencl as host

    impl = variant.implementation()
    if not hasattr(impl, "kernels"):
        pytest.skip("not the workbench's OpenCL sampler host")
    host.clear_cache()
    before = host.UPLOADS.uploads
    tex = _texture(9, 6, "u8", seed=5)
    s = np.linspace(-1, 2, 50)
    d = np.array([0.3, 0.0, 0.0, 0.2])
    first = sample(impl, tex, s, s[::-1], derivs=d)
    assert host.UPLOADS.uploads == before + 1
    assert impl.last_timings["upload_s"] > 0
    hits = host.UPLOADS.hits
    second = sample(impl, tex, s, s[::-1], derivs=d, dtype=np.uint8)
    third = sample(impl, tex, s[:7], s[:7], derivs=d)
    assert host.UPLOADS.uploads == before + 1, "the same texture was uploaded again"
    assert host.UPLOADS.hits == hits + 2 and impl.last_timings["upload_s"] == 0.0
    assert np.array_equal(second, to_u8(first)) or np.abs(second.astype(int) - to_u8(first)).max() <= 1
    assert third.shape == (7, 4)
    other = _texture(9, 6, "u8", seed=6)  # same shape, another texture: uploaded
    sample(impl, other, s, s, derivs=d)
    assert host.UPLOADS.uploads == before + 2
    n_entries = len(host._CACHE)
    del tex, other
    gc.collect()
    assert len(host._CACHE) == n_entries - 2, "entries of collected textures must be dropped"


@pytest.mark.parametrize("variant", PARAMS)
def test_empty_batch_touches_nothing(variant):
    tex = TEXTURES[(7, 5, "u8")]
    out = sample(variant.implementation(), tex, np.zeros(0), np.zeros(0), derivs=np.zeros(4))
    assert out.shape == (0, 4)
