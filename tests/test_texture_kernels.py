"""The Numba texture kernels' float32 address path (``_addresses32_levels``: power-of-two
sides, repeat or clamp) against the float64 path that follows the reference
(``_general_addresses``): the same texel indices and the same float32 weights,
bit for bit, on named hard cases (texel edges and centres, s = 1.0, -0.0, values
just below and above 0 and 1/2 texel, subnormals, the +-2**22 texel limit) and
on random float32 coordinates across many binades.  Also: a coordinate past the
limit or non-finite sends the block to the general path.  And the bilinear RGBA8
kernel's texel-pair path (``_pair_addresses32``: two 64-bit loads per sample from
the layout of ``prepare_pairs``, clamped edge columns by a weight of 0 or 1)
against its four-load path: the same output bits, uint8 and float32."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

K = pytest.importorskip("workbench_plugins.texture._kernels_numba")
numba = pytest.importorskip("numba")

B = K._BLOCK


@numba.njit(cache=True)
def _both(s, t, w, h, ms, mt):
    n = s.shape[0]
    A = np.zeros((2, n), np.float32)
    Bw = np.zeros((2, n), np.float32)
    I = np.zeros((2, 4, n), np.int32)
    ok = True
    for a in range(0, n, B):  # blocks of at most _BLOCK samples, as in the kernels
        b = min(n, a + B)
        ok &= K._level_addresses32(s[a:b], t[a:b], None, b - a, w, h, w, h, ms, mt, A[0, a:b], Bw[0, a:b],
                                   I[0, :, a:b])
    K._general_addresses(s, t, n, w, h, ms, mt, w - 1, h - 1, A[1], Bw[1], I[1])
    return ok, A, Bw, I


def check(s, w=1024, h=512):
    s = np.asarray(s, np.float32)
    for ms in (0, 1):
        ok, A, Bw, I = _both(s, s[::-1].copy(), w, h, ms, ms)
        lim = np.abs(s.astype(np.float64)) * max(w, h) < 2.0 ** 22
        if not ok:
            assert not lim.all() or not np.isfinite(s).all()
            continue
        assert lim.all()
        assert np.array_equal(I[0], I[1]), (ms, s[np.nonzero((I[0] != I[1]).any(axis=0))[0][:5]])
        assert np.array_equal(A[0].view(np.int32), A[1].view(np.int32)), (ms, s[A[0] != A[1]][:5])
        assert np.array_equal(Bw[0].view(np.int32), Bw[1].view(np.int32)), ms


def hard_cases(w=1024):
    e = np.float32(2.0 ** -30)
    k = np.arange(-3 * w, 3 * w, 97, dtype=np.float64)
    vals = [0.0, -0.0, 1.0, -1.0, 0.5, 1.0 / w, 0.5 / w, 1.5 / w, np.float32(1.0) - np.float32(2 ** -24),
            2.0 ** -149, -(2.0 ** -149), 2.0 ** -126, 1e-30, -1e-30, e, -e, 2.0 ** -25 / w, 2.0 ** -26 / w,
            (2.0 ** 22 - 1) / w, -(2.0 ** 22 - 1) / w, 4095.0, -4095.0]
    near = []
    for x in np.concatenate([k / w, (k + 0.5) / w]):  # texel edges and centres, and their float32 neighbours
        x32 = np.float32(x)
        near += [np.nextafter(x32, np.float32(-np.inf)), x32, np.nextafter(x32, np.float32(np.inf))]
    return np.array(vals + near, np.float32)


def test_hard_cases_bit_identical():
    check(hard_cases())


@pytest.mark.parametrize("w, h", [(1, 1), (1, 8), (2, 4), (4096, 2)])
def test_small_and_thin_sides(w, h):
    check(hard_cases(w), w, h)


@given(st.lists(st.floats(-4096.0, 4096.0, width=32), min_size=1, max_size=2 * B + 3),
       st.integers(-40, 12))
def test_random_coordinates_bit_identical(xs, e):
    """Random float32 coordinates scaled into binade e (tiny to +-2**12), so both the
    sub-texel range near 0 and the large-coordinate range are covered."""
    s = np.asarray(xs, np.float32) * np.float32(2.0 ** e)
    check(s[np.abs(s.astype(np.float64)) * 1024 < 2.0 ** 22])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 2.0 ** 13, -(2.0 ** 13)])
def test_out_of_range_or_non_finite_leaves_the_fast_path(bad):
    s = np.full(7, 0.25, np.float32)
    s[3] = bad
    ok, *_ = _both(s, s.copy(), 1024, 1024, 0, 0)
    assert not ok


@numba.njit(cache=True)
def _log2_all(R):
    out = np.empty_like(R)
    B = K._BLOCK
    for start in range(0, R.shape[0], B):
        n = min(B, R.shape[0] - start)
        K._log2_block32(R[start:start + n], out[start:start + n], n)
    return out


def test_log2_block32_accuracy_and_special_values():
    """The float32 series log2 behind trilinear's lambda: within 4e-7 of the exact
    log2 plus one float32 rounding of the result (2**-23 |log2 R|) over the
    normal range (every binade, both sides of sqrt 2 and of the powers of two);
    0 and subnormals give -inf, inf gives inf."""
    rng = np.random.default_rng(7)
    e = rng.integers(-126, 128, 200_000)
    m = rng.uniform(1.0, 2.0, e.size)
    R = np.concatenate([np.ldexp(m, e), 2.0 ** np.arange(-126, 128), np.sqrt(2.0) * 2.0 ** np.arange(-126, 127)])
    R = R[np.isfinite(R.astype(np.float32))].astype(np.float32)
    R = np.concatenate([R, np.nextafter(R, np.float32(0)), np.nextafter(R, np.float32(np.inf))])
    R = R[(R >= np.float32(2.0 ** -126)) & np.isfinite(R)]
    got = _log2_all(R).astype(np.float64)
    want = np.log2(R.astype(np.float64))
    assert (np.abs(got - want) <= 4e-7 + 2.0 ** -23 * np.abs(want)).all()
    special = np.array([0.0, 2.0 ** -130, 2.0 ** -149, np.inf, 1.0], np.float32)
    assert _log2_all(special).tolist() == [-np.inf, -np.inf, -np.inf, np.inf, 0.0]


# -- the texel-pair path of the bilinear RGBA8 kernel ---------------------------

def _rgba8(w, h, seed):
    from workbench.stages.texture import Texture

    rng = np.random.default_rng(seed)
    return Texture.from_array(rng.integers(0, 256, (h, w, 4), dtype=np.uint8), mipmaps=False)


def _bilinear_both(tex, s, t, wrap):
    """(pair path, four-load path) outputs of bilinear_u8_kernel, uint8 and float32."""
    lay = K.prepare(tex)
    t32, _, scale, _, _, lw, lh, lmask = lay
    pairs, stride = K.prepare_pairs(tex)
    assert stride == int(lw[0]) + 1
    ms, mt = K.modes(wrap)
    res = []
    for pr, st_ in ((pairs, stride), (K._NO_PAIRS, 0)):
        u = np.empty(s.shape[0], np.int32)
        f = np.empty((s.shape[0], 4), np.float32)
        flat = t32.view(np.int32).reshape(-1)
        args = (s, t, flat, pr, st_, int(lw[0]), int(lh[0]), scale, ms, mt, lmask[0, 0], lmask[0, 1])
        assert K.bilinear_u8_kernel(*args, True, np.zeros((1, 4), np.float32), u) == 0
        assert K.bilinear_u8_kernel(*args, False, f, np.zeros(1, np.int32)) == 0
        res.append((u, f))
    return res


def check_pairs(s, t, w, h, seed=0):
    tex = _rgba8(w, h, seed)
    for wrap in (("repeat", "repeat"), ("clamp_to_edge", "clamp_to_edge"), ("repeat", "clamp_to_edge"),
                 ("clamp_to_edge", "repeat")):
        (u0, f0), (u1, f1) = _bilinear_both(tex, s, t, wrap)
        bad = np.nonzero((u0 != u1) | (f0.view(np.int32) != f1.view(np.int32)).any(axis=1))[0]
        assert bad.size == 0, (w, h, wrap, s[bad[:3]].tolist(), t[bad[:3]].tolist())


@pytest.mark.parametrize("w, h", [(1, 1), (1, 8), (2, 2), (2, 4), (8, 1), (64, 32), (1024, 16)])
def test_pair_path_bit_identical_on_edges(w, h):
    """Columns -1, 0, w - 2, w - 1, w and beyond (where clamping puts both texels on
    one edge and repeat wraps w - 1 to 0), texel centres and edges with their
    float32 neighbours, in blocks that also hold huge coordinates (those blocks
    take the four-load path: their output must not change either)."""
    s = hard_cases(w)
    s = s[np.abs(s.astype(np.float64)) * w < 2.0 ** 22]
    t = np.roll(s, 7).copy()
    check_pairs(s, t, w, h)
    huge = s.copy()
    huge[::300] = np.float32(3e6)  # beyond 2**22 texels: that block takes the four-load path
    check_pairs(huge, t, w, h)


@given(st.lists(st.floats(-3.0, 3.0, width=32), min_size=1, max_size=2 * B + 3), st.integers(0, 10),
       st.integers(0, 10), st.integers(0, 2 ** 16))
def test_pair_path_bit_identical_random(xs, lw, lh, seed):
    s = np.asarray(xs, np.float32)
    check_pairs(s, s[::-1].copy(), 2 ** lw, 2 ** lh, seed)


def test_pairs_layout_not_built_where_it_does_not_apply():
    from workbench.stages.texture import Texture

    assert K.prepare_pairs(_rgba8(6, 4, 1))[1] == 0  # a side not a power of two
    assert K.prepare_pairs(Texture.from_array(np.zeros((4, 4, 4), np.float32), mipmaps=False))[1] == 0
    tex = _rgba8(8, 4, 2)
    words, stride = K.prepare_pairs(tex)
    assert stride == 9 and words.size == 4 * 9
    grid = words.view(np.uint32).reshape(4, 9)
    assert np.array_equal(grid[:, :8], tex.levels[0].view(np.uint32).reshape(4, 8))
    assert np.array_equal(grid[:, 8], grid[:, 0])
    assert K.prepare_pairs(tex)[0] is words  # cached


# -- the 16-bit fixed-point RGBA8 blend (uint8 output) -------------------------------------------------

def _fixed(Q8, A, Bw):
    """``_blend_fixed_block`` on the whole batch (vector groups of 8, then the scalar remainder)."""
    n = A.shape[0]
    out = np.zeros(4 * n, np.uint8)
    K._blend_fixed_block(Q8, A, Bw, n, np.zeros(n, np.int16), np.zeros(n, np.int16), out)
    return out.reshape(n, 4)


def _exact(Q8, A, Bw):
    """floor(v + 1/2) of the exact float64 bilinear blend of the pairs in Q8."""
    n = A.shape[0]
    c = Q8[:, : 8 * n].reshape(2, n, 8).astype(np.float64)
    a, b = A.astype(np.float64)[:, None], Bw.astype(np.float64)[:, None]
    v = (c[0, :, :4] * (1 - a) + c[0, :, 4:] * a) * (1 - b) + (c[1, :, :4] * (1 - a) + c[1, :, 4:] * a) * b
    return np.floor(v + 0.5)


@given(st.integers(1, 3 * B), st.integers(0, 2 ** 32 - 1))
def test_fixed_point_blend_within_one_level_and_vector_equals_scalar(n, seed):
    """Random texels and weights: within one level of the correctly rounded exact
    blend everywhere, and equal to it but on a rare channel: at most the rate
    measured on 800,000 random channels (0.76%) plus six binomial standard
    deviations and 6 (a fixed 2% bound failed on 8 of 384 channels, a tail the
    'dev' profile drew); the vector groups give the scalar code's bits (every n,
    so every remainder)."""
    rng = np.random.default_rng(seed)
    Q8 = rng.integers(0, 256, (2, 8 * n), dtype=np.uint8)
    A, Bw = rng.random(n, dtype=np.float32), rng.random(n, dtype=np.float32)
    got, want = _fixed(Q8, A, Bw), _exact(Q8, A, Bw)
    assert np.abs(got - want).max() <= 1
    expect = 0.0076 * got.size
    assert (got != want).sum() <= expect + 6 * np.sqrt(expect) + 6, ((got != want).sum(), got.size)
    # the same samples one at a time: the scalar remainder alone
    one = np.concatenate([_fixed(Q8[:, 8 * k: 8 * k + 8], A[k: k + 1], Bw[k: k + 1]) for k in range(min(n, 40))])
    assert np.array_equal(one, got[: min(n, 40)])


def test_fixed_point_blend_exact_at_weights_0_and_1_and_equal_texels():
    """a or b of 0 or 1 give the texels exactly (what the texel-pair path's clamp
    trick relies on), equal texels give themselves whatever the weights, and a
    constant texture samples constant."""
    rng = np.random.default_rng(5)
    n = 8 * 40 + 3
    Q8 = rng.integers(0, 256, (2, 8 * n), dtype=np.uint8)
    c = Q8.reshape(2, n, 8)
    for a, b in ((0, 0), (1, 0), (0, 1), (1, 1)):
        A, Bw = np.full(n, a, np.float32), np.full(n, b, np.float32)
        assert np.array_equal(_fixed(Q8, A, Bw), c[b, :, 4 * a: 4 * a + 4]), (a, b)
    same = np.repeat(c[:1, :, :4], 2, axis=0)
    same = np.concatenate([same, same], axis=2).reshape(2, 8 * n)  # every texel of a sample equal
    A, Bw = rng.random(n, dtype=np.float32), rng.random(n, dtype=np.float32)
    assert np.array_equal(_fixed(np.ascontiguousarray(same), A, Bw), c[0, :, :4])
    for v in (0, 1, 127, 128, 254, 255):
        assert (_fixed(np.full((2, 8 * n), v, np.uint8), A, Bw) == v).all()


@pytest.mark.parametrize("workers", [1, 2, 3, 64])
def test_bilinear_chunk_counter_covers_every_chunk_once(workers):
    # the RGBA8 kernel's threads take 16384-sample chunks from a shared counter (fetch_add): with any
    # worker count (more than the chunks too) every chunk is sampled exactly once, with the same bytes
    import numba

    tex = _rgba8(64, 32, 3)
    rng = np.random.default_rng(7)
    n = 5 * 16384 + 123  # six chunks, the last one short
    s, t = rng.uniform(-0.5, 1.5, n).astype(np.float32), rng.uniform(-0.5, 1.5, n).astype(np.float32)
    lay = K.prepare(tex)
    t32, _, scale, _, _, lw, lh, lmask = lay
    pairs, stride = K.prepare_pairs(tex)
    ms, mt = K.modes(("repeat", "clamp_to_edge"))
    args = (s, t, t32.view(np.int32).reshape(-1), pairs, stride, int(lw[0]), int(lh[0]), scale, ms, mt,
            lmask[0, 0], lmask[0, 1], True, np.zeros((1, 4), np.float32))
    want = np.empty(n, np.int32)
    assert K.bilinear_u8_kernel(*args, want, 1) == 0
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        got = np.full(n, -7, np.int32)  # a chunk left out would keep this marker
        assert K.bilinear_u8_kernel(*args, got, workers) == 0
    finally:
        numba.set_num_threads(old)
    np.testing.assert_array_equal(got, want)
