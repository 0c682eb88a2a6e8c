"""The core's vectorised painting helpers equal painting one write at a time."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from workbench.stages import polyfill
from workbench.stages.line import Fragments, last_writes, occurrence_rank, scatter
from workbench.stages.polyfill import Spans


def _spans(draw_ints, n, h, w):
    prim, j, i0, i1 = [], [], [], []
    for _ in range(n):
        a, b = sorted(draw_ints(0, w, 2))
        if a == b:
            continue
        prim.append(len(prim)), j.append(draw_ints(0, h - 1, 1)[0]), i0.append(a), i1.append(b)
    return Spans(*(np.array(x, dtype=np.int64) for x in (prim, j, i0, i1)))


@given(seed=st.integers(0, 2 ** 32 - 1), chunk=st.sampled_from([1, 3, 17, 1 << 24]))
def test_paint_spans_equals_the_loop(seed, chunk):
    rng = np.random.default_rng(seed)
    h, w = 7, 11
    spans = _spans(lambda lo, hi, k: rng.integers(lo, hi + 1, k).tolist(), 30, h, w)
    colours = rng.integers(1, 255, (max(spans.n, 1), 3)).astype(np.uint8)
    want = np.zeros((h, w, 3), np.uint8)
    for p, j, a, b in zip(spans.prim.tolist(), spans.j.tolist(), spans.i0.tolist(), spans.i1.tolist()):
        want[j, a:b] = colours[p]
    got = np.zeros_like(want)
    saved, polyfill.PAINT_CHUNK = polyfill.PAINT_CHUNK, chunk   # small chunks cross span boundaries
    try:
        polyfill.paint_spans(spans, got, colours)
    finally:
        polyfill.PAINT_CHUNK = saved
    assert (got == want).all()
    assert (spans.mask(w, h) == want.any(axis=-1)).all()


@given(seed=st.integers(0, 2 ** 32 - 1), coverage=st.booleans(), channels=st.sampled_from([0, 3]))
def test_scatter_equals_the_loop(seed, coverage, channels):
    rng = np.random.default_rng(seed)
    k, h, w = 60, 5, 6
    prim = np.sort(rng.integers(0, 8, k)).astype(np.int64)
    i = rng.integers(-1, w + 1, k).astype(np.int64)
    j = rng.integers(-1, h + 1, k).astype(np.int64)
    cov = rng.uniform(0.01, 1.0, k) if coverage else None
    shape = (h, w, channels) if channels else (h, w)
    colours = rng.integers(0, 255, (8,) + shape[2:]).astype(np.uint8)
    fb = rng.integers(0, 255, shape).astype(np.uint8)
    want = fb.copy()
    for n in range(k):
        if 0 <= i[n] < w and 0 <= j[n] < h:
            if cov is None:
                want[j[n], i[n]] = colours[prim[n]]
            else:
                val = cov[n] * colours[prim[n]].astype(np.float64) + (1 - cov[n]) * want[j[n], i[n]].astype(np.float64)
                want[j[n], i[n]] = np.rint(val)
    scatter(Fragments(prim, i, j, cov), fb, colours)
    assert (fb == want).all()


def test_last_writes_and_rank():
    flat = np.array([5, 3, 5, 5, 3, 9])
    assert sorted(last_writes(flat).tolist()) == [3, 4, 5]
    assert occurrence_rank(flat).tolist() == [0, 0, 1, 2, 1, 0]
    assert last_writes(np.zeros(0, np.int64)).size == 0 and occurrence_rank(np.zeros(0, np.int64)).size == 0
