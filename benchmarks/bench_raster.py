"""Benchmarks of the raster stage: an icosphere and a terrain at 1024 x 1024.

Workloads, built here in window space with NumPy (no dependency on the
scene module):

* ``sphere``: an icosphere of 81,920 triangles (icosahedron subdivided 6
  times, radius 1), eye at distance 3, fovy 40 degrees, near 1, far 10,
  1024 x 1024: it covers ~777k pixels.  ``sphere-cull``: after back-face
  culling (``workbench.stages.raster.cull``, not timed): 27,224 front faces
  (from a finite eye only a third of a sphere faces it), ~28.5 px each;
  ``sphere-nocull``: all 81,920, the back faces rasterized too (depth
  complexity 2).  Small size: 1,280 triangles (3 subdivisions) in a
  128 x 128 window (428 front faces).
* ``terrain``: a 708 x 708 height field (999,698 triangles) seen from above
  at 50 degrees, fovy 60, 1024 x 1024: it covers ~521k pixels, about half
  a pixel per triangle (most triangles contain one centre or none); small:
  71 x 71 (9,800 triangles) at 128 x 128.

Rows of one group (``raster-<path>-<workload>-<size>``, path ``resolve`` =
the fused path into a Visibility with a fixed24 depth test, ``rasterize`` =
the fragments): every registered variant (references at the small size
only) through the stage boundary functions, at 1 thread and at 2 threads
(``numba.set_num_threads`` inside the test, restored after; the conftest
pins 1).  ``raster-cull-...`` times the culling itself.  Run with
``pytest benchmarks/bench_raster.py --benchmark-group-by=group``.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from workbench.stages import raster as stage
from workbench.stages.raster import DepthTest, Scissor, WindowTriangles, cull

from conftest import has_module, variants_of

SIZES = {"full": 1024, "small": 128}


def to_window(eye: np.ndarray, size: int, fovy: float, near: float = 1.0, far: float = 10.0) -> WindowTriangles:
    """Perspective projection (OpenGL) of eye-space triangles (M, 3, 3) into a size x size window."""
    f = 1 / np.tan(np.radians(fovy) / 2)
    w = -eye[..., 2]
    zc = (far + near) / (near - far) * eye[..., 2] + 2 * far * near / (near - far)
    xy = np.stack([(f * eye[..., 0] / w + 1) * size / 2, (f * eye[..., 1] / w + 1) * size / 2], -1)
    return WindowTriangles.from_arrays(xy, (zc / w + 1) / 2, 1 / w)


@functools.lru_cache(maxsize=None)
def sphere(size: str) -> WindowTriangles:
    """The issue's icosphere (workbench.workloads3d), 6 subdivisions at 1024^2 or 3 at 128^2."""
    from workbench.workloads3d import icosphere_window

    return icosphere_window(6 if size == "full" else 3, SIZES[size])


@functools.lru_cache(maxsize=None)
def terrain(size: str) -> WindowTriangles:
    n = 708 if size == "full" else 71
    u = np.linspace(-1, 1, n)
    x, y = np.meshgrid(u, u)
    h = 0.08 * np.sin(5 * x) * np.cos(4 * y) + 0.03 * np.sin(17 * x + 11 * y)
    p = np.stack([x, y, h], -1)
    a, b, c, d = p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]
    tris = np.concatenate([np.stack([a, b, d], -2), np.stack([a, d, c], -2)], 0).reshape(-1, 3, 3)
    ang = np.radians(50)  # tilt the height field towards the eye
    rot = np.array([[1, 0, 0], [0, np.cos(ang), -np.sin(ang)], [0, np.sin(ang), np.cos(ang)]])
    eye = tris @ rot.T - [0, 0, 2.2]
    return to_window(eye, SIZES[size], 60.0)


WORKLOADS = {
    "sphere-cull": lambda size: cull(sphere(size), "back"),
    "sphere-nocull": sphere,
    "terrain": terrain,
}


@functools.lru_cache(maxsize=None)
def workload(name: str, size: str) -> WindowTriangles:
    return WORKLOADS[name](size)


def _threads(n: int):
    """Context: run Numba with n threads, restoring the previous count."""
    import contextlib

    @contextlib.contextmanager
    def ctx():
        if not has_module("numba"):
            yield
            return
        import numba

        old = numba.get_num_threads()
        numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
        try:
            yield
        finally:
            numba.set_num_threads(old)
    return ctx()


def _rounds(variant, size, path):
    if variant.backend == "reference":
        return 3
    return 15 if size == "full" else 30


def _warm(impl):
    tiny = WindowTriangles.from_arrays([[[0, 0], [8, 0], [0, 8]], [[1, 1], [1, 7], [7, 1]]])
    stage.rasterize(impl, tiny, Scissor(0, 0, 8, 8))
    for depth in (None, DepthTest("fixed24")):
        stage.resolve(impl, tiny, Scissor(0, 0, 8, 8), 8, 8, depth)


def _params():
    out = []
    for p in variants_of("raster"):
        variant, size = p.values
        for threads in ((1,) if variant.backend == "reference" else (1, 2)):
            out.append(pytest.param(variant, size, threads, id=f"{p.id}-{threads}t", marks=p.marks))
    return out


@pytest.mark.parametrize("workload_name", list(WORKLOADS))
@pytest.mark.parametrize("variant, size, threads", _params())
def test_resolve(benchmark, variant, size, threads, workload_name):
    impl = variant.implementation()
    tris = workload(workload_name, size)
    n = SIZES[size]
    sc, depth = Scissor.full(n, n), DepthTest("fixed24")
    benchmark.group = f"raster-resolve-{workload_name}-{size}"
    benchmark.extra_info.update(triangles=tris.n, threads=threads)
    with _threads(threads):
        _warm(impl)
        stage.resolve(impl, tris, sc, n, n, depth)
        vis = benchmark.pedantic(stage.resolve, args=(impl, tris, sc, n, n, depth),
                                 rounds=_rounds(variant, size, "resolve"), warmup_rounds=1)
    benchmark.extra_info["pixels"] = int(vis.covered().sum())


@pytest.mark.parametrize("workload_name", list(WORKLOADS))
@pytest.mark.parametrize("variant, size, threads", _params())
def test_rasterize(benchmark, variant, size, threads, workload_name):
    impl = variant.implementation()
    tris = workload(workload_name, size)
    n = SIZES[size]
    sc = Scissor.full(n, n)
    benchmark.group = f"raster-rasterize-{workload_name}-{size}"
    benchmark.extra_info.update(triangles=tris.n, threads=threads)
    with _threads(threads):
        _warm(impl)
        frags = benchmark.pedantic(stage.rasterize, args=(impl, tris, sc),
                                   rounds=max(3, _rounds(variant, size, "rasterize") // 3), warmup_rounds=1)
    benchmark.extra_info["fragments"] = frags.n


@pytest.mark.parametrize("size", ["small", "full"])
def test_cull(benchmark, size):
    """Back-face culling (the stage's vectorised NumPy ``cull``), for scale."""
    tris = sphere(size)
    benchmark.group = f"raster-cull-sphere-{size}"
    benchmark.pedantic(cull, args=(tris, "back"), rounds=15, warmup_rounds=1)
