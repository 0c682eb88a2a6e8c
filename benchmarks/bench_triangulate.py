"""Benchmarks of the ``triangulate`` stage: star-shaped simple polygons.

Workload: 1,000 (full) or 10 (small) simple polygons of 50 vertices each,
star-shaped about a random centre (angles increasing with jitter, radii
uniform in [0.3 R, R], R = 40 px, so about half the vertices are reflex),
seeded and deterministic; see :func:`star_shaped_polygons`.

Rows: every variant through :func:`workbench.stages.triangulate.triangulate`;
optional peer ``shapely.constrained_delaunay_triangles`` (GEOS, a different
algorithm: constrained Delaunay, not ear clipping) on the same polygons
built as shapely geometries in untimed setup.
"""

from __future__ import annotations

import pytest

from workbench import workloads
from workbench.stages.polyfill import Polygons
from workbench.stages.triangulate import triangulate

from conftest import variants_of

SIZES = {"small": 10, "full": 1000}
VERTICES = 50
ROUNDS = {"small": 50, "full": 10}


def star_shaped_polygons(n: int, seed: int = 0) -> Polygons:
    """The shared workload :func:`workbench.workloads.star_shaped_polygons`, ``VERTICES`` each."""
    return workloads.star_shaped_polygons(n, VERTICES, 1024.0, 40.0, seed)


def _group(size: str) -> str:
    return f"triangulate {SIZES[size]} star-shaped polygons x {VERTICES} vertices [{size}]"


@pytest.mark.parametrize("variant, size", variants_of("triangulate"))
def test_triangulate(benchmark, variant, size):
    impl = variant.implementation()
    triangulate(impl, star_shaped_polygons(2, seed=1))          # warm the JIT
    polys = star_shaped_polygons(SIZES[size])
    benchmark.group = _group(size)
    benchmark.name = variant.id
    t = benchmark.pedantic(triangulate, args=(impl, polys),
                           rounds=ROUNDS[size] if variant.backend != "reference" else 3, warmup_rounds=1)
    assert t.n == SIZES[size] * (VERTICES - 2)


@pytest.mark.parametrize("size", list(SIZES))
def test_peer_shapely_constrained_delaunay(benchmark, size):
    shapely = pytest.importorskip("shapely")
    if not hasattr(shapely, "constrained_delaunay_triangles"):
        pytest.skip("shapely has no constrained_delaunay_triangles (needs shapely >= 2.1)")
    polys = star_shaped_polygons(SIZES[size])
    geoms = shapely.polygons(polys.vertices.reshape(SIZES[size], VERTICES, 2))
    benchmark.group = _group(size)
    benchmark.name = "peer shapely.constrained_delaunay_triangles (GEOS CDT)"
    out = benchmark.pedantic(shapely.constrained_delaunay_triangles, args=(geoms,),
                             rounds=ROUNDS[size], warmup_rounds=1)
    assert int(shapely.get_num_geometries(out).sum()) == SIZES[size] * (VERTICES - 2)
