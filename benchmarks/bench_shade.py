"""Benchmarks of the shade stage: the lighting equation on a million points.

Workloads (eye-space points in front of the eye, random unit normals, one
material with a highlight), at two sizes: ``full`` 1,000,000 points,
``small`` 10,000:

* ``1light``: an ambient light and one point light with attenuation, with
  Phong (r.v) and with Blinn-Phong (n.h) specular (groups
  ``shade-1light-phong-<size>``, ``shade-1light-blinn-<size>``);
* ``4lights``: an ambient light and four lights (two point, a spot and a
  distant one), Phong specular (``shade-4lights-phong-<size>``).

Rows: every registered variant through :func:`workbench.stages.shade.light`
(references at the small size only, as the baseline row).  The Numba
variants run on one thread and, at the full size, on two as well (the
``threads`` parameter; their kernel is bit-identical on any number of
threads; batches under ``workbench.render3d._kernels.PARALLEL_MIN`` =
16,384 points run on one thread anyway, so the small size has no two-thread
row).  Flat, Gouraud and Phong
share one kernel, so their rows measure the same work; toon adds the
quantisation.  There is no peer row: no library we use lights points with
the fixed-function Phong model.

Run with ``pytest benchmarks/bench_shade.py --benchmark-group-by=group``.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from workbench.stages import shade as stage
from workbench.stages.shade import Lights, Materials

from conftest import has_module, variants_of

COUNTS = {"full": 1_000_000, "small": 10_000}
WORKLOADS = [("1light", "phong"), ("1light", "blinn"), ("4lights", "phong")]


@functools.lru_cache(maxsize=None)
def workload(size: str):
    n = COUNTS[size]
    rng = np.random.default_rng(3)
    points = rng.uniform([-4, -4, -12], [4, 4, -2], (n, 3))
    normals = rng.normal(size=(n, 3))
    normals[:, 2] = np.abs(normals[:, 2])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    material = np.zeros(n, np.int64)
    return points, normals, material


MATERIALS = Materials.single(ambient=(0.1, 0.1, 0.1), diffuse=(0.7, 0.5, 0.3), specular=0.6, shininess=40)
LIGHTS = {
    "1light": Lights.from_list([dict(kind="ambient", ambient=0.3),
                                dict(kind="point", position=(3, 4, 2), diffuse=1, specular=1,
                                     attenuation=(1, 0.05, 0.01))]),
    "4lights": Lights.from_list([dict(kind="ambient", ambient=0.3),
                                 dict(kind="point", position=(3, 4, 2), diffuse=1, specular=1,
                                      attenuation=(1, 0.05, 0.01)),
                                 dict(kind="point", position=(-5, 1, -3), diffuse=(0.3, 0.3, 1), specular=0.5),
                                 dict(kind="spot", position=(0, 0, 1), direction=(0, 0, -1), cutoff=25,
                                      exponent=4, diffuse=1, specular=1),
                                 dict(kind="distant", direction=(-1, -1, -1), diffuse=0.4, specular=0.4)]),
}


def _warm(impl):
    """Compile (or load from the cache) the JIT kernel outside the timing."""
    p, n, m = workload("small")
    for reflection in stage.REFLECTIONS:
        stage.light(impl, p[:8], n[:8], m[:8], MATERIALS, LIGHTS["4lights"], reflection)


def _params():
    out = []
    for p in variants_of("shade"):
        v, size = p.values
        for threads in (1, 2):
            if threads == 2 and (v.backend != "numba" or size != "full"):
                continue
            out.append(pytest.param(v, size, threads, id=f"{p.id}-{threads}thread", marks=p.marks))
    return out


@pytest.mark.parametrize("lights_name, reflection", WORKLOADS, ids=[f"{a}-{b}" for a, b in WORKLOADS])
@pytest.mark.parametrize("variant, size, threads", _params())
def test_light(benchmark, variant, size, threads, lights_name, reflection):
    impl = variant.implementation()
    _warm(impl)
    points, normals, material = workload(size)
    benchmark.group = f"shade-{lights_name}-{reflection}-{size}"
    benchmark.extra_info.update(points=len(points), threads=threads)
    numba = None
    if variant.backend == "numba" and has_module("numba"):
        import numba

        if threads > numba.config.NUMBA_NUM_THREADS:
            pytest.skip(f"only {numba.config.NUMBA_NUM_THREADS} Numba threads")
        numba.set_num_threads(threads)
    try:
        benchmark.pedantic(stage.light, args=(impl, points, normals, material, MATERIALS, LIGHTS[lights_name],
                                              reflection), rounds=5, warmup_rounds=1)
    finally:
        if numba is not None:
            numba.set_num_threads(1)
