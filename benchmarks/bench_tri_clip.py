"""Benchmarks of stage ``tri_clip`` (triangle clipping in clip space, Angel & Shreiner 6.3-6.5).

Workloads (generated here, seeded):

* ``tri_clip-icosphere-<size>``: the icosphere of depth 6 (81,920
  triangles, ``workbench.scene3d.meshes.icosphere``), radius 1, seen from
  distance 3 with fovy 40 degrees (near 0.1, far 10), the camera moved 0.2
  to the right so the sphere touches the left side of the view: about
  91.6 % of the triangles are inside, 7.9 % wholly outside one plane and
  0.5 % cross the left plane; attributes are the 3 normal components.
  Small: the first 819 triangles of the same batch (1/100).
* ``tri_clip-crossing-<size>``: 100,000 random triangles in clip space
  (centre w uniform in [-0.2, 2.5], x, y, z uniform in +-1.05 |w|, vertex
  offsets normal with a scale uniform in [0.05, 0.45]) so that about half
  straddle a plane: 35 % inside, 12 % wholly outside one plane, 53 %
  crossing, among them 19 % (of all) crossing the near plane and 8 %
  crossing w = 0; 3 random
  attributes.  Small: 1,000 triangles.

Both run with the guard band of a 1024 x 1024 viewport
(``GuardBand.for_viewport(1024, 1024)``, gx = gy ~ 2047), so the
guard-band variant clips only the near plane in practice.  Every row
times the public stage call (``workbench.stages.tri_clip.clip``:
validation once, then the variant), Numba pinned to one thread by
benchmarks/conftest.py; JIT compilation happens in an untimed warm-up.

Peer row (icosphere, full size): ``shapely.clip_by_rect`` on the
triangles after perspective division (valid here: every vertex has
w > 0), GEOS' 2D rectangle clip of prebuilt Polygons.  It is not the same
computation (2D, no depth planes, no attributes, no w = 0 handling).

Ratio reported by the issue: Sutherland-Hodgman over guard band (Numba
backends, full size) on both workloads.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from conftest import variants_of
from workbench.stages.tri_clip import ClipTriangles, GuardBand, clip

GUARD = GuardBand.for_viewport(1024, 1024)


def _rounds(variant, size):
    return 3 if variant.backend == "reference" else (9 if size == "full" else 30)


def icosphere_batch() -> ClipTriangles:
    """The icosphere workload at full size (see the module docstring)."""
    from workbench.workloads3d import icosphere_clip

    return icosphere_clip(6, eye=(0.2, 0.0, 3.0), at=(0.2, 0.0, 0.0))


def crossing_triangles(n: int, seed: int = 0) -> ClipTriangles:
    from workbench.workloads3d import crossing_clip_triangles

    return crossing_clip_triangles(n, seed)


@functools.lru_cache(maxsize=4)
def workload(name: str, size: str) -> ClipTriangles:
    if name == "icosphere":
        full = icosphere_batch()
        return full if size == "full" else full.take(slice(0, full.n // 100))
    return crossing_triangles(100_000 if size == "full" else 1_000)


def _classify(tris: ClipTriangles) -> dict:
    x, y, z, w = (tris.xyzw[..., k] for k in range(4))
    d = np.stack([w + z, w - z, w + x, w - x, w + y, w - y], axis=-1)
    inside = (d >= 0).all(axis=(1, 2))
    rejected = (d < 0).all(axis=1).any(axis=1)
    return {"triangles": tris.n, "inside": float(inside.mean()), "rejected": float(rejected.mean()),
            "crossing": float(1 - inside.mean() - rejected.mean())}


def _bench(benchmark, variant, size, name):
    impl = variant.implementation()
    tris = workload(name, size)
    clip(impl, tris.take(slice(0, 64)), GUARD)  # compile / warm up, untimed
    benchmark.group = f"tri_clip-{name}-{size}"
    benchmark.extra_info.update(_classify(tris))
    out = benchmark.pedantic(clip, args=(impl, tris, GUARD), rounds=_rounds(variant, size), warmup_rounds=1)
    benchmark.extra_info["pieces"] = out.n
    assert out.n > 0


@pytest.mark.parametrize("variant, size", variants_of("tri_clip"))
def test_tri_clip_icosphere(benchmark, variant, size):
    _bench(benchmark, variant, size, "icosphere")


@pytest.mark.parametrize("variant, size", variants_of("tri_clip"))
def test_tri_clip_crossing(benchmark, variant, size):
    _bench(benchmark, variant, size, "crossing")


def test_peer_shapely_clip_by_rect_icosphere(benchmark):
    """shapely.clip_by_rect of the divided (NDC) triangles against [-1, 1]^2 (2D only)."""
    shapely = pytest.importorskip("shapely")
    tris = workload("icosphere", "full")
    ndc = tris.xyzw[..., :2] / tris.xyzw[..., 3:4]
    geoms = shapely.polygons(ndc)
    benchmark.group = "tri_clip-icosphere-full"
    benchmark.extra_info["triangles"] = tris.n
    out = benchmark.pedantic(shapely.clip_by_rect, args=(geoms, -1.0, -1.0, 1.0, 1.0), rounds=3, warmup_rounds=1)
    assert (~shapely.is_empty(out)).any()
