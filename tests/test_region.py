"""Property tests and hard cases for every region_fill variant (parametrised over the registry)."""

from __future__ import annotations

import numpy as np

from workbench.testing.properties import images  # noqa: E402
import pytest
from hypothesis import given, strategies as st

from workbench.exact.region_fill import exact_region
from workbench.registry import get_registry
from workbench.stages.region_fill import flood_fill, region
from workbench.testing.region_fill import serpentine, spiral

VARIANTS = get_registry().variants(stage="region_fill")
IDS = [v.id for v in VARIANTS]


def _params(variants):
    return [pytest.param(v, id=v.id, marks=() if v.available else
                         pytest.mark.skip(reason=v.unavailable_reason)) for v in variants]


ALL = _params(VARIANTS)
NUMBA = _params([v for v in VARIANTS if v.backend != "reference"])
REFERENCE_IMPLS = {v.algorithm: v for v in VARIANTS if v.backend == "reference"}


# ``images`` is public in workbench.testing.properties (the conformance suite).


@pytest.mark.parametrize("variant", ALL)
@given(case=images(), conn=st.sampled_from([4, 8]))
def test_equals_exact_region(variant, case, conn):
    img, seed = case
    got = region(variant.implementation(), img, seed, conn)
    want = exact_region(img, seed, conn)
    assert got.dtype == bool and (got == want).all(), (img, seed, conn)


@pytest.mark.parametrize("variant", ALL)
@given(case=images())
def test_region_properties(variant, case):
    """8-connected contains 4-connected; the mask is closed (no neighbour outside it has
    the seed's value); everything in it has the seed's value."""
    img, (si, sj) = case
    impl = variant.implementation()
    m4 = region(impl, img, (si, sj), 4)
    m8 = region(impl, img, (si, sj), 8)
    assert (m8 | ~m4).all()
    key = img.reshape(img.shape[0], img.shape[1], -1)
    same = np.all((key == key[sj, si]) | (np.isnan(key) & np.isnan(key[sj, si]))
                  if img.dtype.kind == "f" else key == key[sj, si], axis=2)
    assert (same | ~m8).all()
    for mask, steps in ((m4, [(0, 1), (1, 0)]), (m8, [(0, 1), (1, 0), (1, 1), (1, -1)])):
        padded = np.zeros((mask.shape[0] + 2, mask.shape[1] + 2), bool)
        padded[1:-1, 1:-1] = mask
        spad = np.zeros_like(padded)
        spad[1:-1, 1:-1] = same
        for dj, di in steps:
            for s in (1, -1):
                nb = np.roll(np.roll(padded, s * dj, 0), s * di, 1)   # a neighbour is in the mask
                leak = nb & spad & ~padded
                assert not leak.any(), (img, (si, sj), mask)


@given(case=images(), conn=st.sampled_from([4, 8]))
def test_all_variants_agree_bit_for_bit(case, conn):
    """flood equals span, numba equals reference."""
    img, seed = case
    masks = [(v.id, region(v.implementation(), img, seed, conn)) for v in VARIANTS if v.available]
    for vid, m in masks[1:]:
        assert (m == masks[0][1]).all(), (vid, masks[0][0], img, seed, conn)


@pytest.mark.parametrize("variant", ALL)
@given(case=images(), conn=st.sampled_from([4, 8]), value=st.integers(0, 1))
def test_fill_in_place_matches_mask(variant, case, conn, value):
    img, (si, sj) = case
    impl = variant.implementation()
    want = img.copy()
    want[exact_region(img, (si, sj), conn)] = value
    a = img.copy()
    flood_fill(impl, a, (si, sj), value, conn)
    np.testing.assert_array_equal(a, want)
    if hasattr(impl, "fill"):
        b = img.copy()
        impl.fill(b, si, sj, conn, value)
        np.testing.assert_array_equal(b, want)


@pytest.mark.parametrize("variant", ALL)
@pytest.mark.parametrize("corner", [(0, 0), (39, 0), (0, 29), (39, 29), (20, 0), (0, 15), (39, 15), (20, 29)])
def test_seeds_on_borders_and_corners(variant, corner):
    rng = np.random.default_rng(3)
    img = (rng.random((30, 40)) < 0.35).astype(np.uint8)
    for conn in (4, 8):
        assert (region(variant.implementation(), img, corner, conn) == exact_region(img, corner, conn)).all()


@pytest.mark.parametrize("variant", ALL)
def test_serpentine_and_spiral_corridors(variant):
    """1-pixel-wide corridors: the worst case for span fill's window bookkeeping."""
    impl = variant.implementation()
    for img, seed in ((serpentine(61, 47), (0, 0)), (serpentine(60, 47), (46, 58)),
                      (serpentine(47, 60).T.copy(), (0, 0)), (spiral(63), (0, 0)), (spiral(64), (31, 31))):
        for conn in (4, 8):
            got = region(impl, img, seed, conn)
            assert (got == exact_region(img, seed, conn)).all(), (variant.id, img.shape, seed, conn)
        assert (region(impl, img, (0, 0) if img[0, 0] == 0 else seed, 4) == (img == 0)).all()


@pytest.mark.parametrize("variant", NUMBA)
def test_4096_uniform_region(variant):
    """A 4096 x 4096 region: no recursion, no stack overflow."""
    impl = variant.implementation()
    img = np.zeros((4096, 4096), dtype=np.uint8)
    m = region(impl, img, (4095, 17), 4)
    assert m.all()
    img[:, 2048] = 1                       # a wall: the other half stays out
    m = region(impl, img, (0, 4095), 8)
    assert m[:, :2048].all() and not m[:, 2048:].any()
    flood_fill(impl, img, (0, 0), 7, 4)
    assert (img[:, :2048] == 7).all() and (img[:, 2049:] == 0).all()


@pytest.mark.parametrize("variant", NUMBA)
def test_4096_serpentine(variant):
    """A long 1-pixel serpentine (8 million pixels of corridor path) on 4096 x 4096."""
    img = serpentine(4096, 4096)
    m = region(variant.implementation(), img, (0, 0), 4)
    assert (m == (img == 0)).all()


@pytest.mark.parametrize("variant", _params([v for v in VARIANTS if v.backend == "reference"]))
def test_1024_reference(variant):
    """The readable references on a 1024 x 1024 serpentine of 2-pixel corridors (~0.5 M pixels)."""
    img = np.zeros((1024, 1024), dtype=np.uint8)
    img[::4, 1:] = 1
    img[2::4, :-1] = 1
    m = region(variant.implementation(), img, (0, 1), 4)
    assert (m == (img == 0)).all()


def test_span_stack_growth():
    """The span kernels start from a tiny stack and must grow it without losing windows."""
    pytest.importorskip("numba")
    from workbench_plugins.region.span_numba import span_fill_kernel, span_region_kernel

    rng = np.random.default_rng(11)
    for trial in range(20):
        img = (rng.random((50, 60)) < 0.45).astype(np.uint8)
        si, sj = int(rng.integers(0, 60)), int(rng.integers(0, 50))
        for conn in (4, 8):
            want = exact_region(img, (si, sj), conn)
            mask = np.zeros(img.shape, np.uint8)
            span_region_kernel(img, si, sj, conn, mask, 1)
            assert (mask.view(bool) == want).all()
            a = img.copy()
            span_fill_kernel(a, si, sj, conn, np.uint8(9), 1)
            assert ((a == 9) == want).all()
