"""Benchmarks of the hsr stage: z-buffer and depth sorts on a random scene and a sphere.

Workloads (window-space triangles, built here with NumPy), each at two sizes:

* ``random``: ``random_scene(10_000, 512)`` (small: 100 triangles at 512 x
  512): triangles of radius 16 px (~75 px each, depth complexity ~3) with a
  uniform base depth and +-0.01 of tilt per vertex, so z-extents rarely
  overlap but some neighbours do penetrate (the full depth sort splits them).
* ``sphere``: a UV sphere of 64 x 32 quads (4,032 triangles, front and back
  faces, no culling: depth complexity 2) in perspective filling a 512 x 512
  frame (small: 8 x 4 quads, 48 triangles, at 64 x 64).

Rows of one group (``hsr-<workload>-<size>``): every registered hsr variant
through :func:`workbench.stages.hsr.visible` (references at the small size
only), z-buffers with the default ``fixed24`` depth, all driving the same
raster implementation: ``raster/edge_function@numba`` when available (its
fused resolve is then the z-buffer's fast path), else the exact NumPy
rasterizer.  Peer row: ``numpy-resolve`` -- the same raster's fragments
resolved by :func:`workbench.stages.raster.resolve_fragments` (a vectorised
NumPy lexsort), the baseline a Numba kernel must beat; and
``zbuffer@numba-unfused``: the same fragments through this plugin's own
Numba z-buffer kernel (the path taken when a raster variant has no fused
resolve).

Run with ``pytest benchmarks/bench_hsr.py --benchmark-group-by=group``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from workbench.exact.visibility import ExactRaster
from workbench.registry import get_registry
from workbench.stages import hsr as stage
from workbench.stages import raster as raster_stage
from workbench.stages.raster import DepthTest, Scissor, WindowTriangles

from conftest import variants_of

SIZES = {"random": {"full": (10_000, 512), "small": (100, 512)},
         "sphere": {"full": ((64, 32), 512), "small": ((8, 4), 64)}}


def random_scene(n: int, size: int = 512, radius: float = 16.0, seed: int = 0) -> WindowTriangles:
    """``n`` small triangles, base depth uniform in [0.05, 0.95], vertices +-0.01 around it."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(0, size, (n, 1, 2))
    xy = c + rng.uniform(-radius, radius, (n, 3, 2))
    z = rng.uniform(0.05, 0.95, (n, 1)) + rng.uniform(-0.01, 0.01, (n, 3))
    return WindowTriangles.from_arrays(xy, z, attrs=rng.uniform(0, 1, (n, 3, 3)))


def sphere_scene(segments: tuple[int, int], size: int) -> WindowTriangles:
    """A UV sphere (radius 1, 3 units in front of the eye, 45 degree field of view)
    as window triangles, both hemispheres (front and back faces)."""
    nu, nv = segments
    u = np.linspace(0, 2 * np.pi, nu + 1)
    v = np.linspace(0, np.pi, nv + 1)
    uu, vv = np.meshgrid(u, v)  # (nv + 1, nu + 1)
    p = np.stack([np.sin(vv) * np.cos(uu), np.cos(vv), np.sin(vv) * np.sin(uu)], -1) + [0, 0, -3.0]
    quads = []
    for a, b, c_, d in (((0, 0), (0, 1), (1, 1), (1, 0)),):
        quads.append(np.stack([p[a[0]:nv + a[0], a[1]:nu + a[1]], p[b[0]:nv + b[0], b[1]:nu + b[1]],
                               p[c_[0]:nv + c_[0], c_[1]:nu + c_[1]], p[d[0]:nv + d[0], d[1]:nu + d[1]]], 2))
    q = quads[0].reshape(-1, 4, 3)
    tris = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    n, f, t = 1.0, 10.0, 1.0 / math.tan(math.radians(22.5))
    w = -tris[..., 2]
    x_ndc, y_ndc = t * tris[..., 0] / w, t * tris[..., 1] / w
    z_ndc = ((f + n) / (n - f) * tris[..., 2] + 2 * f * n / (n - f)) / w
    xy = (np.stack([x_ndc, y_ndc], -1) + 1) * 0.5 * size
    return WindowTriangles.from_arrays(xy, (z_ndc + 1) * 0.5, 1.0 / w)


@functools.lru_cache(maxsize=None)
def workload(name: str, size: str) -> tuple[WindowTriangles, int]:
    arg, px = SIZES[name][size]
    return (random_scene(arg, px) if name == "random" else sphere_scene(arg, px)), px


@functools.lru_cache(maxsize=1)
def raster_impl():
    for vid in ("raster/edge_function@numba",):
        try:
            v = get_registry().get(vid)
        except KeyError:
            continue
        if v.available:
            return v.implementation()
    return ExactRaster()


def _depth(variant):
    return DepthTest("fixed24") if "depth_buffer" in variant.tags else None


def _warm(impl, raster):
    tiny = random_scene(4, 16, 4.0)
    stage.visible(impl, tiny, raster, Scissor.full(16, 16), 16, 16, DepthTest("fixed24"))


def _rounds(variant, size):
    if variant.backend == "reference" or variant.algorithm == "depth_sort_full":
        return 3
    return 10


@pytest.mark.parametrize("workload_name", ["random", "sphere"])
@pytest.mark.parametrize("variant, size", variants_of("hsr"))
def test_visible(benchmark, variant, size, workload_name):
    impl = variant.implementation()
    raster = raster_impl()
    _warm(impl, raster)
    tris, px = workload(workload_name, size)
    benchmark.group = f"hsr-{workload_name}-{size}"
    benchmark.extra_info["raster"] = type(raster).__module__
    benchmark.pedantic(stage.visible, args=(impl, tris, raster, Scissor.full(px, px), px, px, _depth(variant)),
                       rounds=_rounds(variant, size), warmup_rounds=1)
    if hasattr(impl, "last_stats"):
        benchmark.extra_info.update(impl.last_stats)


@pytest.mark.parametrize("workload_name", ["random", "sphere"])
@pytest.mark.parametrize("size", ["small", "full"])
def test_peer_numpy_resolve(benchmark, size, workload_name):
    """The raster's fragments resolved by the core's vectorised NumPy lexsort."""
    raster = raster_impl()
    tris, px = workload(workload_name, size)
    sc = Scissor.full(px, px)
    _warm(get_registry().get("hsr/zbuffer@reference").implementation(), raster)

    def run():
        return raster_stage.resolve_fragments(raster_stage.rasterize(raster, tris, sc), px, px, DepthTest("fixed24"))

    benchmark.group = f"hsr-{workload_name}-{size}"
    benchmark.pedantic(run, rounds=5, warmup_rounds=1)


class _Unfused:
    """The raster implementation without its fused ``resolve``."""

    def __init__(self, raster):
        self.rasterize = raster.rasterize


@pytest.mark.parametrize("workload_name", ["random", "sphere"])
@pytest.mark.parametrize("size", ["small", "full"])
def test_zbuffer_numba_unfused(benchmark, size, workload_name):
    """hsr/zbuffer@numba's own kernel: rasterize, then the Numba compare-and-store loop."""
    v = get_registry().get("hsr/zbuffer@numba")
    if not v.available:
        pytest.skip(v.unavailable_reason)
    impl, raster = v.implementation(), _Unfused(raster_impl())
    _warm(impl, raster)
    tris, px = workload(workload_name, size)
    benchmark.group = f"hsr-{workload_name}-{size}"
    benchmark.pedantic(stage.visible, args=(impl, tris, raster, Scissor.full(px, px), px, px, DepthTest("fixed24")),
                       rounds=10, warmup_rounds=1)
