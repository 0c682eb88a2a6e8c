"""Parity of every OpenCL variant with its reference twin (hypothesis).

Parametrised over the registry (``variants(backend="opencl")``), so a new
OpenCL variant of these stages is tested without editing this file.
Integer outputs (fragments, frame buffers, spans) must be identical; the
clip outputs are floats whose stated tolerance is 0 ulp (``tolerance_ulp``
of the implementation), so they are compared bit for bit, NaNs included.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench import opencl as ocl
from workbench.registry import get_registry
from workbench.stages import line as line_stage
from workbench.stages import polyfill as poly_stage
from workbench.stages.clip import clip_homogeneous, clip_window
from workbench.testing.properties import (homogeneous_segments, make_polygons, polygon_batch,
                                          short_segments, windows_and_segments)

REG = get_registry()
_REASON = ocl.unavailable_reason() if any(v.available for v in REG.variants(backend="opencl")) else "no pyopencl"


def _params(stage):
    marks = (pytest.mark.skip(reason=f"OpenCL unavailable: {_REASON}"),) if _REASON else ()
    return [pytest.param(v, id=v.id, marks=marks) for v in REG.variants(stage=stage, backend="opencl")]


def _twin(variant):
    return REG.get(f"{variant.stage}/{variant.algorithm}@reference").implementation()


#: Long segments too (up to 600 steps), where a float DDA's rounding would show.
long_segments = st.lists(st.tuples(st.integers(-300, 300), st.integers(-300, 300),
                                   st.integers(-300, 300), st.integers(-300, 300)),
                         min_size=0, max_size=6).map(lambda r: np.array(r, dtype=np.int64).reshape(-1, 4))


@pytest.mark.parametrize("variant", _params("line"))
@given(segs=st.one_of(short_segments(), long_segments))
def test_line_rasterize_equals_reference(variant, segs):
    a = line_stage.rasterize(variant.implementation(), segs).check(segs.shape[0])
    b = line_stage.rasterize(_twin(variant), segs)
    for f in ("prim", "i", "j"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), (f, segs.tolist())


@pytest.mark.parametrize("variant", _params("line"))
@given(segs=st.one_of(short_segments(max_n=30, coord=st.integers(-60, 120), delta=st.integers(-90, 90)),
                      long_segments),
       h=st.integers(1, 70), w=st.integers(1, 70))
def test_line_draw_equals_reference(variant, segs, h, w):
    cols = (np.arange(segs.shape[0] * 3).reshape(-1, 3) % 251 + 1).astype(np.uint8)
    want = np.zeros((h, w, 3), np.uint8)
    line_stage.scatter(line_stage.rasterize(_twin(variant), segs), want, cols)
    got = np.zeros((h, w, 3), np.uint8)
    line_stage.draw(variant.implementation(), segs, got, cols)
    assert np.array_equal(got, want), segs.tolist()


def _bits_equal(a, b) -> bool:
    return (np.array_equal(a.accepted, b.accepted)
            and all(np.array_equal(getattr(a, f).view(np.int64), getattr(b, f).view(np.int64))
                    for f in ("p0", "p1", "t0", "t1")))


@pytest.mark.parametrize("variant", _params("clip"))
@given(case=st.one_of(windows_and_segments(), windows_and_segments(grid=True)), h=homogeneous_segments())
def test_clip_bit_identical_to_reference(variant, case, h):
    impl = variant.implementation()
    assert getattr(impl, "tolerance_ulp", 0) == 0
    window, p0, p1 = case
    assert _bits_equal(clip_window(impl, p0, p1, window), clip_window(_twin(variant), p0, p1, window)), \
        (window, p0.tolist(), p1.tolist())
    assert _bits_equal(clip_homogeneous(impl, *h), clip_homogeneous(_twin(variant), *h)), \
        (h[0].tolist(), h[1].tolist())


@pytest.mark.parametrize("variant", _params("polyfill"))
@given(batch=polygon_batch, size=st.tuples(st.integers(1, 20), st.integers(1, 16)))
def test_polyfill_equals_reference(variant, batch, size):
    polys = make_polygons(batch)
    w, h = size
    a = poly_stage.fill(variant.implementation(), polys, w, h).check(polys.n_polygons, w, h)
    for ref in (_twin(variant), REG.get("polyfill/crossing@reference").implementation()):
        b = poly_stage.fill(ref, polys, w, h)
        for f in ("prim", "j", "i0", "i1"):
            assert np.array_equal(getattr(a, f), getattr(b, f)), (f, batch)
    cols = (np.arange(polys.n_polygons * 3).reshape(-1, 3) % 251 + 1).astype(np.uint8)
    want = np.zeros((h, w, 3), np.uint8)
    poly_stage.paint_spans(a, want, cols)
    got = np.zeros((h, w, 3), np.uint8)
    poly_stage.draw(variant.implementation(), polys, got, cols)
    assert np.array_equal(got, want), batch
