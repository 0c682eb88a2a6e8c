"""The Numba texture kernels' float32 address path (``_addresses32_levels``: power-of-two
sides, repeat or clamp) against the float64 path that follows the reference
(``_general_addresses``): the same texel indices and the same float32 weights,
bit for bit, on named hard cases (texel edges and centres, s = 1.0, -0.0, values
just below and above 0 and 1/2 texel, subnormals, the +-2**22 texel limit) and
on random float32 coordinates across many binades.  Also: a coordinate past the
limit or non-finite sends the block to the general path."""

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
