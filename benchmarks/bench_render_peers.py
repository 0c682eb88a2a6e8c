"""Mesa llvmpipe rows of the 3D rendering benchmarks (issue 3).

The scenes (``workbench.experiment.peers_gl3d.bench_scene``, 1024 x 1024,
camera :data:`~workbench.experiment.peers_gl3d.BENCH_CAMERA`, one distant
light along (-1, -1, -1), kd = ka = (0.8, 0.3, 0.2), depth test LESS into a
24-bit depth buffer):

==================================== ========================================================
group                                scene
==================================== ========================================================
``render-icosphere-gouraud-cull-Nt``  icosphere, 81,920 triangles, Gouraud Lambert, back faces culled
``render-icosphere-gouraud-nocull-Nt`` the same, no culling
``render-icosphere-phong-cull-Nt``    Phong shading (per fragment, r.v, ks 0.5, shininess 32), culled
``render-terrain-1M-Nt``              height field 708 x 708 (999,698 triangles), Gouraud, culled
==================================== ========================================================

``render-paired-Nt`` holds the target in paired rounds
(``conftest.paired_rounds``): for every scene and non-reference raster
variant, a frame of ours and a frame of llvmpipe's in turn, the per-round
ratios (llvmpipe time / ours) in ``extra_info``.

N is the thread count, 1 or 2: llvmpipe's ``LP_NUM_THREADS`` (one child
process per count, as the variable is read when the context is created).
Our pipeline's rows (``benchmarks/bench_render.py``) join the same groups,
so ``pytest benchmarks/bench_render*.py --benchmark-group-by=group`` gives
the ratios side by side from one run.

A timed round is one :meth:`LlvmpipeServer.frame`: the child clears,
draws, calls ``ctx.finish()`` and reads the RGB frame back, then answers
over a pipe.  The pipe's round trip (a no-op request, typically tens of
microseconds) is included; it is measured apart in the group
``render-llvmpipe-ipc`` and stored with every row (``extra_info``:
``ipc_round_trip_ms``, ``child_median_ms`` the child's own time,
``cpu_per_frame_ms`` the child's CPU time over all its threads).  Mesh
upload, program build and llvmpipe's shader JIT (on the first draw) are
outside the timing.  In the 1-thread groups an extra row runs with
``LP_NUM_THREADS=0`` (no rasterizer thread: everything on the calling
thread), because with ``LP_NUM_THREADS=1`` vertex shading and binning run
on the main thread beside the one rasterizer thread.
"""

from __future__ import annotations

import functools
import statistics

import pytest

from bench_render import RASTERS, bench_scene
from conftest import paired_rounds
from workbench.experiment import peers_gl3d as g

SCENES = list(g.BENCH_SCENES)
#: (LP_NUM_THREADS, the group's thread count, row id)
CONFIGS = [(1, 1, "llvmpipe-1t"), (0, 1, "llvmpipe-lp0"), (2, 2, "llvmpipe-2t")]


def _rounds(scene: str) -> int:
    return 5 if scene.startswith("terrain") else 15


@functools.lru_cache(maxsize=None)
def _mesh(scene: str) -> g.GLMesh:
    return g.bench_mesh(scene)


@pytest.fixture(scope="module")
def servers():
    """One llvmpipe child per LP_NUM_THREADS, created on first use, closed at the end."""
    reason = g.unavailable_reason()
    if reason:
        pytest.skip(f"llvmpipe unavailable: {reason}")
    made: dict[int, g.LlvmpipeServer] = {}

    def get(lp_threads: int) -> g.LlvmpipeServer:
        if lp_threads not in made:
            made[lp_threads] = g.LlvmpipeServer(lp_threads, timeout=120)
        return made[lp_threads]

    yield get
    for s in made.values():
        s.close()


def _ipc_ms(server: g.LlvmpipeServer, n: int = 50) -> float:
    return 1e3 * statistics.median(server.noop() for _ in range(n))


@pytest.mark.parametrize("lp_threads, threads, row", CONFIGS, ids=[c[2] for c in CONFIGS])
@pytest.mark.parametrize("scene", SCENES)
def test_llvmpipe_frame(benchmark, servers, scene, lp_threads, threads, row):
    server = servers(lp_threads)
    info = server.load(_mesh(scene))
    server.frame()                                 # llvmpipe compiles its shaders on the first draw
    child, cpu = [], []

    def one_frame():
        child.append(server.frame())
        cpu.append(server.last["cpu"])

    benchmark.group = f"render-{scene}-{threads}t"
    benchmark.pedantic(one_frame, rounds=_rounds(scene), warmup_rounds=1)
    benchmark.extra_info.update(
        peer="llvmpipe", lp_num_threads=lp_threads, renderer=server.info.get("renderer", ""),
        triangles=info["triangles"], width=info["width"], height=info["height"],
        depth_bits=info["depth_bits"], child_median_ms=1e3 * statistics.median(child),
        cpu_per_frame_ms=1e3 * statistics.median(cpu), ipc_round_trip_ms=_ipc_ms(server))


@pytest.mark.parametrize("lp_threads", [1, 2])
def test_llvmpipe_ipc_round_trip(benchmark, servers, lp_threads):
    """The pipe's round trip alone (a no-op request), included in every frame row."""
    server = servers(lp_threads)
    benchmark.group = "render-llvmpipe-ipc"
    benchmark.pedantic(server.noop, rounds=200, warmup_rounds=5)


#: (raster variant, threads): OpenCL (PoCL runs on every core) in the 2-thread group only
PAIRED = [pytest.param(v, n, id=f"{v.id}-{n}t") for v in RASTERS for n in ([2] if v.backend == "opencl" else [1, 2])]


@pytest.mark.parametrize("raster, threads", PAIRED)
@pytest.mark.parametrize("scene", SCENES)
def test_paired_frame(benchmark, servers, scene, raster, threads):
    """The issue's target side by side (``paired_rounds``): one frame of our
    pipeline (as ``bench_render.py``'s rows, Numba on ``threads`` threads),
    then one of llvmpipe with ``LP_NUM_THREADS = threads``, in turn; the
    per-round ratios (llvmpipe time / ours) are in ``extra_info``."""
    import numba

    from workbench.render3d.pipeline import Renderer

    if not raster.available:
        pytest.skip(raster.unavailable_reason)
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip(f"Numba has {numba.config.NUMBA_NUM_THREADS} thread(s)")
    server = servers(threads)
    server.load(_mesh(scene))
    server.frame()
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        r = Renderer(bench_scene(scene), {"raster": raster.id.split("/", 1)[1]}, linear=False)
        r.render()
        benchmark.group = f"render-paired-{threads}t"
        benchmark.extra_info.update(scene=scene, threads=threads, lp_num_threads=threads, variant=raster.id,
                                    row=f"{raster.id}-vs-llvmpipe")
        paired_rounds(benchmark, r.render, server.frame, rounds=_rounds(scene) + 2, warmup=1)
    finally:
        numba.set_num_threads(before)
