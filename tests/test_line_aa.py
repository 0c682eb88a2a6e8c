"""Properties of every stage ``line_aa`` variant (antialiased lines), over the registry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, strategies as st

from workbench.exact.line import exact_wu, score_aa
from workbench.registry import get_registry
from workbench.stages import line_aa as stage
from workbench.testing import line_aa as aa_checks

from test_line import _params, long_segment, short_segments

AA = get_registry().variants(stage="line_aa")
ALL = _params(AA)
TOL = aa_checks.TOLERANCE


def _pairs():
    out = []
    for v in AA:
        refs = [r for r in AA if r.algorithm == v.algorithm and r.backend == "reference"]
        if v.backend != "reference" and refs:
            marks = () if (v.available and refs[0].available) else (pytest.mark.skip(reason="unavailable"),)
            out.append(pytest.param(refs[0], v, id=v.id, marks=marks))
    return out


def _as_dict(frags, k):
    f = frags.of(k)
    out = {}
    for i, j, c in zip(f.i.tolist(), f.j.tolist(), f.coverage.tolist()):
        out[(i, j)] = out.get((i, j), 0.0) + c
    return out


@pytest.mark.parametrize("variant", ALL)
@given(segs=short_segments())
def test_matches_exact_wu(variant, segs):
    """Same pixels as the exact definition, coverage within 1e-6."""
    r = score_aa(variant, segs)
    assert r["pixels_differing"] == 0 and r["max_coverage_error"] <= TOL, (segs.tolist(), r)


@pytest.mark.parametrize("variant", ALL)
@given(segs=short_segments())
def test_coverage_properties(variant, segs):
    """Coverage in (0, 1], endpoints 1, per major step the coverage sums to 1."""
    f = stage.rasterize(variant.implementation(), segs).check(len(segs))
    assert f.coverage is not None and ((f.coverage > 0) & (f.coverage <= 1)).all()
    for k, (i0, j0, i1, j1) in enumerate(segs.tolist()):
        d = _as_dict(f, k)
        assert abs(d[(i0, j0)] - 1) <= TOL and abs(d[(i1, j1)] - 1) <= TOL, (segs[k].tolist(), d)
        xm = abs(i1 - i0) >= abs(j1 - j0)
        sums: dict = {}
        for (i, j), c in d.items():
            m = i if xm else j
            sums[m] = sums.get(m, 0.0) + c
        assert len(sums) == max(abs(i1 - i0), abs(j1 - j0)) + 1
        assert max(abs(s - 1) for s in sums.values()) <= TOL, (segs[k].tolist(), sums)


@pytest.mark.parametrize("reference, other", _pairs())
@given(segs=short_segments(max_n=20))
def test_backends_bit_identical(reference, other, segs):
    a = stage.rasterize(reference.implementation(), segs)
    b = stage.rasterize(other.implementation(), segs)
    for name in ("prim", "i", "j", "coverage"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), (name, segs.tolist())


@pytest.mark.parametrize("variant", ALL)
@given(segs=short_segments(), shift=st.tuples(st.integers(-3000, 3000), st.integers(-3000, 3000)))
def test_translation_invariance(variant, segs, shift):
    di, dj = shift
    a = stage.rasterize(variant.implementation(), segs)
    b = stage.rasterize(variant.implementation(), segs + np.array([di, dj, di, dj]))
    for k in range(len(segs)):
        da = {(i + di, j + dj): c for (i, j), c in _as_dict(a, k).items()}
        db = _as_dict(b, k)
        assert set(da) == set(db), (segs[k].tolist(), shift)
        assert max(abs(da[p] - db[p]) for p in da) <= TOL


@pytest.mark.parametrize("variant", ALL)
@given(segs=short_segments())
def test_reversal_symmetry(variant, segs):
    a = stage.rasterize(variant.implementation(), segs)
    b = stage.rasterize(variant.implementation(), stage.Segments.from_array(segs).reversed())
    for k in range(len(segs)):
        da, db = _as_dict(a, k), _as_dict(b, k)
        assert set(da) == set(db) and max(abs(da[p] - db[p]) for p in da) <= TOL, segs[k].tolist()


@pytest.mark.parametrize("variant", ALL)
@given(seg=long_segment())
def test_long_lines_coverage_sums(variant, seg):
    """Up to 2**16 steps: coverage per step sums to 1, endpoints 1 (vectorised check)."""
    f = stage.rasterize(variant.implementation(), seg).check(1)
    i0, j0, i1, j1 = seg[0].tolist()
    xm = abs(i1 - i0) >= abs(j1 - j0)
    major = f.i if xm else f.j
    m0, m1 = (i0, i1) if xm else (j0, j1)
    t = (major - m0) * (1 if m1 >= m0 else -1)
    sums = np.bincount(t, weights=f.coverage)
    assert sums.shape[0] == abs(m1 - m0) + 1 and np.abs(sums - 1).max() <= TOL
    assert (f.i[0], f.j[0], f.coverage[0]) == (i0, j0, 1.0)
    assert (f.i[-1], f.j[-1], f.coverage[-1]) == (i1, j1, 1.0)


def test_named_cases():
    """Ties, slope 1, axes, negative coordinates, the nearly flat 2**20 line."""
    for v in get_registry().variants(stage="line_aa", available=True):
        impl = v.implementation()
        f = stage.rasterize(impl, [[0, 0, 2, 1], [-5, -5, 5, 5], [3, -9, 3, 4], [-7, 2, 9, 2], [1, 1, 1, 1]])
        assert _as_dict(f, 0) == {(0, 0): 1.0, (1, 0): 0.5, (1, 1): 0.5, (2, 1): 1.0}
        for k in (1, 2, 3, 4):
            assert (f.of(k).coverage == 1).all()
        n = 2 ** 20
        f = stage.rasterize(impl, [[0, 0, n, 1]])
        assert f.n == 2 * n + 1 - 1
        assert abs(f.coverage[1] - (1 - 1 / n)) < 1e-15 and f.j[2] == 1
        r = score_aa(v, [[-3000, 2 ** 16 - 1, -3000 + 2 ** 16, 7]])
        assert r["pixels_differing"] == 0 and r["max_coverage_error"] <= TOL, (v.id, r)
        assert exact_wu((0, 0, 2, 1))[(1, 1)] == 0.5


@pytest.mark.parametrize("variant", ALL)
def test_bad_input(variant):
    from workbench.errors import InputError

    for bad in ([[0.5, 0, 3, 3]], [[np.nan, 0, 1, 1]], [[0, 0, 1]]):
        with pytest.raises(InputError) as exc:
            stage.rasterize(variant.implementation(), bad)
        assert exc.value.argument == "segments"
    with pytest.raises(InputError) as exc:
        stage.draw(variant.implementation(), [[0, 0, 3, 3]], np.zeros((4, 4, 3)), np.zeros((2, 3)))
    assert exc.value.argument == "colours"
