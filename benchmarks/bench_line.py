"""Benchmarks for stages ``line`` and ``line_aa`` (every registered variant, plus peers).

Workload: ``random_segments(100_000, 300, 1024, seed=0)`` (full, ~27 M
pixels) or its first 1,000 segments (small), drawn into a 1024 x 1024 x 3
uint8 frame buffer with one colour per segment.

Groups (``benchmark.group``):

* ``line-draw-<size>``: ``workbench.stages.line.draw`` with each variant
  (draw() when the variant has one, else rasterize-then-scatter).  Peers at
  full size: ``cv2.polylines`` on all segments in one call (pts a list of
  (2, 1, 2) int32 arrays, isClosed=False, LINE_8; cv2.polylines takes one
  colour per call, so that row draws a single colour: a lighter job than
  ours), ``cv2.line`` in a Python loop with the per-segment colour, and
  pycairo when importable (skipped otherwise).
* ``line-rasterize-<size>``: ``rasterize`` to index arrays (Fragments).
* ``line_aa-draw-<size>``: Wu's antialiased lines blended into the buffer;
  peer ``cv2.polylines`` with LINE_AA (one colour).

OpenCV and Numba run on one thread (benchmarks/conftest.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import variants_of
from workbench.stages import line as stage
from workbench.workloads import random_segments

SIZES = {"full": 100_000, "small": 1_000}
_CACHE: dict = {}


def workload(size: str):
    if size not in _CACHE:
        segs = random_segments(100_000, 300, 1024, seed=0)
        n = SIZES[size]
        segs = stage.Segments.from_array(segs.as_array()[:n])
        cols = np.random.default_rng(0).integers(0, 256, (n, 3)).astype(np.uint8)
        _CACHE[size] = (segs, cols)
    return _CACHE[size]


def _fb():
    return (np.zeros((1024, 1024, 3), dtype=np.uint8),), {}


def _warm(fn, impl):
    tiny = stage.Segments.from_array([[0, 0, 5, 3], [2, 9, 1, 1]])
    fn(impl, tiny, np.zeros((16, 16, 3), dtype=np.uint8), np.ones((2, 3), dtype=np.uint8))


def _rounds(variant, size):
    return 3 if (variant.backend == "reference" or size == "full") else 10


@pytest.mark.parametrize("variant, size", variants_of("line"))
def test_line_draw(benchmark, variant, size):
    impl = variant.implementation()
    segs, cols = workload(size)
    _warm(stage.draw, impl)
    benchmark.group = f"line-draw-{size}"
    benchmark.pedantic(lambda fb: stage.draw(impl, segs, fb, cols), setup=_fb,
                       rounds=_rounds(variant, size), warmup_rounds=1)


@pytest.mark.parametrize("variant, size", variants_of("line"))
def test_line_rasterize(benchmark, variant, size):
    impl = variant.implementation()
    segs, _ = workload(size)
    stage.rasterize(impl, stage.Segments.from_array([[0, 0, 5, 3]]))
    benchmark.group = f"line-rasterize-{size}"
    benchmark.pedantic(stage.rasterize, args=(impl, segs), rounds=_rounds(variant, size), warmup_rounds=1)


@pytest.mark.parametrize("variant, size", variants_of("line_aa"))
def test_line_aa_draw(benchmark, variant, size):
    impl = variant.implementation()
    segs, cols = workload(size)
    _warm(stage.draw, impl)
    benchmark.group = f"line_aa-draw-{size}"
    benchmark.pedantic(lambda fb: stage.draw(impl, segs, fb, cols), setup=_fb,
                       rounds=_rounds(variant, size), warmup_rounds=1)


def _cv2_pts(segs):
    a = segs.as_array().astype(np.int32)
    return [a[k].reshape(2, 1, 2) for k in range(a.shape[0])]


def test_peer_cv2_polylines(benchmark):
    """OpenCV: all segments in one cv2.polylines call, LINE_8, one colour (its API's limit)."""
    cv2 = pytest.importorskip("cv2")
    segs, _ = workload("full")
    pts = _cv2_pts(segs)
    benchmark.group = "line-draw-full"
    benchmark.pedantic(lambda fb: cv2.polylines(fb, pts, False, (255, 128, 0), 1, cv2.LINE_8),
                       setup=_fb, rounds=5, warmup_rounds=1)


def test_peer_cv2_line_loop(benchmark):
    """OpenCV: cv2.line per segment in a Python loop, with the per-segment colour."""
    cv2 = pytest.importorskip("cv2")
    segs, cols = workload("full")
    a = segs.as_array().tolist()
    c = cols.tolist()

    def run(fb):
        line = cv2.line
        for (i0, j0, i1, j1), col in zip(a, c):
            line(fb, (i0, j0), (i1, j1), col, 1, cv2.LINE_8)

    benchmark.group = "line-draw-full"
    benchmark.pedantic(run, setup=_fb, rounds=3, warmup_rounds=1)


def test_peer_pycairo(benchmark):
    """pycairo: one path of 100k move_to/line_to, stroked at width 1 (antialias none)."""
    cairo = pytest.importorskip("cairo")
    segs, _ = workload("full")
    a = segs.as_array().tolist()

    def run():
        surf = cairo.ImageSurface(cairo.FORMAT_RGB24, 1024, 1024)
        ctx = cairo.Context(surf)
        ctx.set_antialias(cairo.ANTIALIAS_NONE)
        ctx.set_line_width(1.0)
        for i0, j0, i1, j1 in a:
            ctx.move_to(i0 + 0.5, j0 + 0.5)
            ctx.line_to(i1 + 0.5, j1 + 0.5)
        ctx.stroke()

    benchmark.group = "line-draw-full"
    benchmark.pedantic(run, rounds=3, warmup_rounds=1)


def test_peer_cv2_polylines_aa(benchmark):
    """OpenCV antialiased lines: cv2.polylines with LINE_AA, one colour."""
    cv2 = pytest.importorskip("cv2")
    segs, _ = workload("full")
    pts = _cv2_pts(segs)
    benchmark.group = "line_aa-draw-full"
    benchmark.pedantic(lambda fb: cv2.polylines(fb, pts, False, (255, 128, 0), 1, cv2.LINE_AA),
                       setup=_fb, rounds=3, warmup_rounds=1)
