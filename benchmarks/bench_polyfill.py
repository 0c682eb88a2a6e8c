"""Benchmarks of the polyfill stage: drawing triangles and stars into an RGB frame buffer.

Workloads (``workbench.workloads``), each at two sizes:

* ``triangles``: ``random_triangles(10_000, 1024)`` (small: 100), one colour
  per triangle, drawn into a 1024 x 1024 x 3 uint8 frame buffer (~300 px each).
* ``stars``: ``random_stars(1_000, 20, 1024)`` ({20/7} stars, nonzero rule;
  small: 10), one colour per star.

Rows of one group (``polyfill-<workload>-<size>``): every registered variant
through :func:`workbench.stages.polyfill.draw` (references at the small size
only), and the peers:

* ``cv2.fillConvexPoly`` in a Python loop over the triangles, with int32
  vertices in 8-bit fixed point (``shift=8``): the same snapped coordinates
  as ours, moved by half a pixel (OpenCV puts pixel centres on integers).
  OpenCV's edge rule differs from the half-open rule (it also paints the
  outline's pixels): on this workload it covers a superset of our pixels,
  16.8 % more (measured on 500 of the triangles).
* ``cv2.fillPoly`` on the stars, in a Python loop (one call per star, as each
  has its own colour), and in one call for all stars with a single colour
  (OpenCV fills by parity, even across the polygons of one call, so the
  stars' cores and overlaps differ from our nonzero coverage: per star it
  misses 15 % of our pixels and adds 5 %; the one-call row is for scale).
* pycairo (``cairo``), if importable: one path per polygon, antialiasing off,
  the nonzero (winding) rule; skipped when the module is missing.

A second pair of groups (``polyfill-spans-...``) times ``fill`` (the spans,
no frame buffer) for our variants alone.  Run with
``pytest benchmarks/bench_polyfill.py --benchmark-group-by=group``.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from workbench.stages import polyfill as stage
from workbench.stages.polyfill import Polygons
from workbench.workloads import random_stars, random_triangles

from conftest import variants_of

SIZE = 1024
COUNTS = {"triangles": {"full": 10_000, "small": 100}, "stars": {"full": 1_000, "small": 10}}


@functools.lru_cache(maxsize=None)
def workload(name: str, size: str) -> tuple[Polygons, np.ndarray]:
    n = COUNTS[name][size]
    polys = random_triangles(n, SIZE) if name == "triangles" else random_stars(n, 20, SIZE)
    colours = np.random.default_rng(7).integers(0, 256, (n, 3)).astype(np.uint8)
    return polys, colours


def _rounds(variant, size):
    if size == "small":
        return 5 if variant.backend == "reference" else 20
    return 5 if variant.algorithm == "crossing" else 20


def _warm(impl):
    """Compile (or load from the cache) the JIT kernels outside the timing."""
    tiny = random_triangles(2, 16, radius=4.0)
    stage.draw(impl, tiny, np.zeros((16, 16, 3), np.uint8), np.uint8([1, 2, 3]))
    stage.fill(impl, random_stars(1, 20, 128, radius=16.0), 64, 64)


def _framebuffer():
    return np.zeros((SIZE, SIZE, 3), np.uint8)


@pytest.mark.parametrize("workload_name", ["triangles", "stars"])
@pytest.mark.parametrize("variant, size", variants_of("polyfill"))
def test_draw(benchmark, variant, size, workload_name):
    impl = variant.implementation()
    _warm(impl)
    polys, colours = workload(workload_name, size)
    benchmark.group = f"polyfill-{workload_name}-{size}"
    fb = _framebuffer()
    benchmark.pedantic(stage.draw, args=(impl, polys, fb, colours), rounds=_rounds(variant, size),
                       warmup_rounds=1)


@pytest.mark.parametrize("workload_name", ["triangles", "stars"])
@pytest.mark.parametrize("variant, size", variants_of("polyfill"))
def test_fill_spans(benchmark, variant, size, workload_name):
    impl = variant.implementation()
    _warm(impl)
    polys, _ = workload(workload_name, size)
    benchmark.group = f"polyfill-spans-{workload_name}-{size}"
    benchmark.pedantic(stage.fill, args=(impl, polys, SIZE, SIZE), rounds=_rounds(variant, size),
                       warmup_rounds=1)


# -- peers --------------------------------------------------------------------

def _cv2_points(polys: Polygons) -> list[np.ndarray]:
    """Each polygon's snapped vertices as int32 fixed point (shift=8), OpenCV's
    pixel centres being on integers: x_cv = X - 128."""
    fixed = (polys.snapped() - 128).astype(np.int32)
    cs = polys.contour_start
    return [np.ascontiguousarray(fixed[cs[c]:cs[c + 1]]) for c in range(polys.n_contours)]


@pytest.mark.parametrize("size", ["small", "full"])
def test_peer_cv2_fillconvexpoly_triangles(benchmark, size):
    cv2 = pytest.importorskip("cv2")
    cv2.setNumThreads(1)
    polys, colours = workload("triangles", size)
    pts = _cv2_points(polys)
    cols = [tuple(int(v) for v in c) for c in colours]
    fb = _framebuffer()

    def run():
        for p, c in zip(pts, cols):
            cv2.fillConvexPoly(fb, p, c, cv2.LINE_8, 8)

    benchmark.group = f"polyfill-triangles-{size}"
    benchmark.pedantic(run, rounds=20, warmup_rounds=1)


@pytest.mark.parametrize("size", ["small", "full"])
def test_peer_cv2_fillpoly_stars_loop(benchmark, size):
    cv2 = pytest.importorskip("cv2")
    cv2.setNumThreads(1)
    polys, colours = workload("stars", size)
    pts = _cv2_points(polys)
    cols = [tuple(int(v) for v in c) for c in colours]
    fb = _framebuffer()

    def run():
        for p, c in zip(pts, cols):
            cv2.fillPoly(fb, [p], c, cv2.LINE_8, 8)

    benchmark.group = f"polyfill-stars-{size}"
    benchmark.pedantic(run, rounds=20, warmup_rounds=1)


@pytest.mark.parametrize("size", ["small", "full"])
def test_peer_cv2_fillpoly_stars_one_call(benchmark, size):
    cv2 = pytest.importorskip("cv2")
    cv2.setNumThreads(1)
    polys, _ = workload("stars", size)
    pts = _cv2_points(polys)
    fb = _framebuffer()
    benchmark.group = f"polyfill-stars-{size}"
    benchmark.pedantic(cv2.fillPoly, args=(fb, pts, (200, 100, 50), cv2.LINE_8, 8), rounds=20, warmup_rounds=1)


@pytest.mark.parametrize("workload_name", ["triangles", "stars"])
@pytest.mark.parametrize("size", ["small", "full"])
def test_peer_pycairo(benchmark, size, workload_name):
    cairo = pytest.importorskip("cairo")
    polys, colours = workload(workload_name, size)
    surface = cairo.ImageSurface(cairo.FORMAT_RGB24, SIZE, SIZE)
    ctx = cairo.Context(surface)
    ctx.set_antialias(cairo.ANTIALIAS_NONE)
    ctx.set_fill_rule(cairo.FILL_RULE_WINDING)
    contours = [polys.contour(c).tolist() for c in range(polys.n_contours)]
    cols = (colours / 255.0).tolist()

    def run():
        for pts, (r, g, b) in zip(contours, cols):
            ctx.move_to(*pts[0])
            for x, y in pts[1:]:
                ctx.line_to(x, y)
            ctx.close_path()
            ctx.set_source_rgb(r, g, b)
            ctx.fill()
        surface.flush()

    benchmark.group = f"polyfill-{workload_name}-{size}"
    benchmark.pedantic(run, rounds=10, warmup_rounds=1)
