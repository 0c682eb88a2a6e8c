"""Our pipeline's rows of the 3D rendering benchmarks (issue 3).

The scenes are :func:`workbench.experiment.peers_gl3d.bench_scene` (the
same data llvmpipe draws in ``bench_render_peers.py``, so the two files'
rows share groups): an icosphere of 81,920 triangles at 1024 x 1024, eye at
distance 3, fovy 40 degrees, one distant light, Gouraud Lambert with and
without back-face culling, the same with Phong shading, and a height field
of 999,698 triangles.

One timed round is :meth:`workbench.render3d.pipeline.Renderer.render`: the
whole chain from object-space vertices to the 8-bit frame buffer in memory
(vertex processing, lighting, assembly, clipping, division, culling,
rasterization, depth test, interpolation, shading, conversion), every
frame from scratch.  The scene is resolved (``plan``) and the kernels
compiled outside the timing.  Rows are parametrised over the registry's
non-reference ``raster`` variants (the rest of the chain is the default),
at 1 and 2 Numba threads (``-1t`` / ``-2t`` groups, matching llvmpipe's
``LP_NUM_THREADS``).
"""

from __future__ import annotations

import functools

import numba
import numpy as np
import pytest

from workbench.experiment import peers_gl3d as g
from workbench.registry import get_registry

SCENES = list(g.BENCH_SCENES)
RASTERS = [v for v in get_registry().variants(stage="raster") if v.backend != "reference"]


@functools.lru_cache(maxsize=None)
def bench_scene(name: str, size: int = g.BENCH_SIZE):
    """Our :class:`~workbench.scene3d.model.Scene` of benchmark scene ``name``."""
    from workbench.scene3d.model import Camera, Light, Material, Mesh, Object, Scene, Viewport

    d = g.bench_scene(name, size=size)
    exact = ("sphere", (0.0, 0.0, 0.0), 1.0) if name.startswith("icosphere") else None
    mesh = Mesh(d["positions"], d["triangles"], normals=d["normals"], exact_normal=exact,
                convex=name.startswith("icosphere"), name=name)
    m = d["material"]
    mat = Material(ambient=m["ambient"], diffuse=m["diffuse"], specular=m["specular"],
                   emissive=m["emissive"], shininess=m["shininess"])
    light = Light(**{k: v for k, v in d["light"].items()})
    cam = Camera(d["view"], d["projection"], eye=np.asarray(d["camera"]["eye"], dtype=np.float64))
    return Scene(cam, Viewport(d["width"], d["height"]), [Object(mesh, model=d["model"], material=mat)], [light],
                 background=d["background"], shading=d["shading"], reflection=d["reflection"], cull=d["cull"],
                 name=name)


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("raster", RASTERS, ids=[v.id for v in RASTERS])
@pytest.mark.parametrize("scene", SCENES)
def test_render(benchmark, scene, raster, threads):
    from workbench.render3d.pipeline import Renderer

    if not raster.available:
        pytest.skip(raster.unavailable_reason)
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip(f"Numba has {numba.config.NUMBA_NUM_THREADS} thread(s)")
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        # linear=False: the 8-bit frame buffer only, as `workbench render` does.
        r = Renderer(bench_scene(scene), {"raster": raster.id.split("/", 1)[1]}, linear=False)
        r.render()  # compile / warm
        benchmark.group = f"render-{scene}-{threads}t"
        benchmark.extra_info.update(threads=threads, chain={k: v.id for k, v in r.plan.variants.items()},
                                    depth=r.plan.depth.precision if r.plan.depth else None)
        frame = benchmark.pedantic(r.render, rounds=5 if scene.startswith("terrain") else 15, warmup_rounds=1)
        benchmark.extra_info["steps_ms"] = {k: round(v * 1e3, 3) for k, v in frame.timings.items()}
        assert (frame.source >= 0).sum() > 0
    finally:
        numba.set_num_threads(before)
