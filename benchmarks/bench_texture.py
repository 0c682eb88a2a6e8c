"""Texture-sampling benchmarks (issue 4, "Benchmarks"; Angel & Shreiner 7.4-7.5).

The workload is :mod:`workbench.workloads_texture`: a 1024^2 RGBA8
value-noise texture with its mip chain and 2048^2 = 4,194,304 samples in
three coordinate sets, ``uniform`` (random s, t, per-quad derivatives,
repeat), ``magnify`` (affine, 2.7x magnification, clamp to edge) and
``rotate_minify`` (30-degree rotation, 4x minification, repeat).  The
``small`` size is the same sets on a 204^2 grid (1/100 of the samples).

Groups (``--benchmark-group-by=group``):

==================================== =========================================================
``texture-<set>-<N>t``               full size, N = 1 or 2 threads: every non-reference
                                     ``texture`` variant of the registry with uint8 output
                                     (``-u8`` rows: what cv2 and llvmpipe output) and float32
                                     output (``-f32``, Numba at 1 thread only, to keep the
                                     run short); cv2.remap INTER_NEAREST and
                                     INTER_LINEAR (float32 maps, and INTER_LINEAR on maps
                                     pre-converted by cv2.convertMaps to fixed point, outside
                                     the timing); llvmpipe GL_NEAREST, GL_LINEAR,
                                     GL_LINEAR_MIPMAP_NEAREST, GL_LINEAR_MIPMAP_LINEAR
                                     (the mipmapped ones twice: textureGrad with our
                                     derivatives, and ``-implicit``: texture() with GL's)
``texture-<set>-small-1t``           the small size, one thread: the readable references
                                     first, then the rest as above
``texture-paired-<N>t``              the targets in paired rounds (``conftest.paired_rounds``):
                                     every non-reference bilinear variant against cv2.remap
                                     INTER_LINEAR, every trilinear one against llvmpipe
                                     GL_LINEAR_MIPMAP_LINEAR (textureGrad), uint8, each set;
                                     the per-round ratios in ``extra_info``
==================================== =========================================================

Threads: our Numba variants run with ``numba.set_num_threads(N)`` (a kernel
without ``prange`` runs on one thread whatever N is), OpenCV with
``cv2.setNumThreads(N)``, llvmpipe with ``LP_NUM_THREADS = N`` (one child
process per N, see :mod:`workbench.experiment.peers_gltex`).  OpenCL
variants (PoCL uses every core) appear in the 2-thread groups only, which
on this 2-core machine is every core.

What one timed round is:

* ours: ``workbench.stages.texture.sample(impl, texture, s, t, derivs,
  wrap, dtype)``: the stage boundary (validation included, as for a user)
  and a freshly allocated (P, 4) output; the mip chain is built outside;
  JIT compilation is kept out (a call on a 2x2 grid of the same types,
  then an untimed full call);
* cv2: ``cv2.remap(level0, map_x, map_y, interpolation, borderMode)`` with
  the workload's maps (``remap_maps``: ``s w - 0.5``, float32), a fresh
  output; the ``-fixedmaps`` row is given the maps already converted;
* llvmpipe: one ``frame`` request: the draw between two ``ctx.finish()``
  in the child, plus the pipe's round trip (tens of microseconds); the
  child's own median is in ``extra_info["child_median_ms"]``.

The number of rounds adapts to the row's speed (about 0.4 s of timed work,
3 to 10 rounds; one untimed call sizes it and, for rows slower than 0.2 s,
is the warm-up round) so the full run stays within a few minutes.
"""

from __future__ import annotations

import functools
import statistics
import time

import numpy as np
import pytest

from workbench import workloads_texture as wt

from conftest import has_module, paired_rounds, variants_of

SETS = list(wt.SETS)
THREADS = [1, 2]
DTYPES = {"u8": np.uint8, "f32": np.float32}
GRIDS = {"small": wt.SMALL_GRID, "full": wt.GRID}
#: (GL filter, derivatives): the mipmapped filters with our derivatives (textureGrad) and GL's own (texture())
GL_ROWS = [("nearest", None), ("linear", None), ("linear_mipmap_nearest", "grad"),
           ("linear_mipmap_linear", "grad"), ("linear_mipmap_nearest", "implicit"),
           ("linear_mipmap_linear", "implicit")]


@functools.lru_cache(maxsize=None)
def texture():
    return wt.bench_texture()


@functools.lru_cache(maxsize=6)
def coords(name: str, size: str) -> wt.CoordinateSet:
    return wt.coordinate_set(name, GRIDS[size])


@functools.lru_cache(maxsize=6)
def maps(name: str, size: str):
    return wt.remap_maps(coords(name, size))


def _group(name: str, size: str, threads: int) -> str:
    return f"texture-{name}-{threads}t" if size == "full" else f"texture-{name}-small-{threads}t"


def _rounds(fn, target: float = 0.4) -> tuple[int, int]:
    """(rounds, warmup_rounds) for ``fn``: one untimed call (after the JIT
    warm-up, so it measures the steady state) sizes the run to about
    ``target`` seconds, 3 to 10 rounds; rows slower than 0.2 s count that
    call as their warm-up round."""
    t0 = time.perf_counter()
    fn()
    dt = max(time.perf_counter() - t0, 1e-6)
    return int(min(10, max(3, target / dt))), (0 if dt > 0.2 else 1)


@pytest.fixture
def set_threads():
    """``set_threads(N)``: Numba and OpenCV at N threads for this test (restored after)."""
    saved = []

    def set_(n: int):
        if has_module("numba"):
            import numba

            if n > numba.config.NUMBA_NUM_THREADS:
                pytest.skip(f"Numba has {numba.config.NUMBA_NUM_THREADS} thread(s)")
            saved.append(("numba", numba.get_num_threads()))
            numba.set_num_threads(n)
        if has_module("cv2"):
            import cv2

            saved.append(("cv2", cv2.getNumThreads()))
            cv2.setNumThreads(n)

    yield set_
    for what, n in saved:
        if what == "numba":
            import numba

            numba.set_num_threads(n)
        else:
            import cv2

            cv2.setNumThreads(n)


def _our_params():
    out = []
    for p in variants_of("texture"):
        v, size = p.values
        for threads in THREADS:
            if size == "small" and threads != 1:
                continue
            if v.backend == "opencl" and threads != 2:
                continue
            if v.backend in ("reference",) and threads != 1:
                continue
            for dtype in DTYPES:
                if dtype == "f32" and threads != 1 and v.backend != "opencl":
                    continue                  # float32 rows of the Numba variants: one thread (a short run)
                out.append(pytest.param(v, size, threads, dtype, id=f"{p.id}-{threads}t-{dtype}", marks=p.marks))
    return out


@pytest.mark.parametrize("variant, size, threads, dtype", _our_params())
@pytest.mark.parametrize("name", SETS)
def test_sample(benchmark, set_threads, name, variant, size, threads, dtype):
    from workbench.stages.texture import sample

    set_threads(threads)
    impl = variant.implementation()
    tex, cs = texture(), coords(name, size)
    tiny = wt.coordinate_set(name, 2)
    sample(impl, tex, tiny.s, tiny.t, tiny.derivs, tiny.wrap, DTYPES[dtype])        # compile / warm

    def run():
        return sample(impl, tex, cs.s, cs.t, cs.derivs, cs.wrap, DTYPES[dtype])

    benchmark.group = _group(name, size, threads)
    benchmark.extra_info.update(samples=cs.n, grid=cs.grid, dtype=dtype, threads=threads, wrap=list(cs.wrap),
                                variant=variant.id, row=f"{variant.id}-{dtype}")
    rounds, warmup = _rounds(run)
    out = benchmark.pedantic(run, rounds=rounds, warmup_rounds=warmup)
    assert out.shape == (cs.n, 4)


@pytest.mark.parametrize("row", ["nearest", "linear", "linear-fixedmaps"])
@pytest.mark.parametrize("size, threads", [("small", 1), ("full", 1), ("full", 2)],
                         ids=["small-1t", "full-1t", "full-2t"])
@pytest.mark.parametrize("name", SETS)
def test_cv2_remap(benchmark, set_threads, name, size, threads, row):
    cv2 = pytest.importorskip("cv2")
    set_threads(threads)
    src = texture().levels[0]
    mx, my, border = maps(name, size)
    interp = cv2.INTER_NEAREST if row == "nearest" else cv2.INTER_LINEAR
    bmode = getattr(cv2, border)
    if row.endswith("fixedmaps"):
        mx, my = cv2.convertMaps(mx, my, cv2.CV_16SC2)

    def run():
        return cv2.remap(src, mx, my, interp, borderMode=bmode)

    run()
    benchmark.group = _group(name, size, threads)
    benchmark.extra_info.update(peer="cv2", opencv=cv2.__version__, samples=int(mx.shape[0] * mx.shape[1]),
                                interpolation=row, border=border, threads=threads, row=f"cv2-remap-{row}")
    rounds, warmup = _rounds(run)
    out = benchmark.pedantic(run, rounds=rounds, warmup_rounds=warmup)
    assert out.shape[:2] == (coords(name, size).grid,) * 2


@pytest.fixture(scope="module")
def gl_servers():
    """One llvmpipe texture child per LP_NUM_THREADS, each holding the last
    coordinate set loaded; closed at the end of the module."""
    from workbench.experiment import peers_gltex as g

    reason = g.unavailable_reason()
    if reason:
        pytest.skip(f"llvmpipe unavailable: {reason}")
    made: dict = {}

    def get(lp_threads: int, name: str, size: str):
        srv = made.get(lp_threads)
        if srv is None:
            srv = made[lp_threads] = g.LlvmpipeTextureServer(lp_threads)
            srv.loaded = None
        if srv.loaded != (name, size):
            srv.load(g.GLTextureJob.from_set(texture(), coords(name, size)))
            srv.loaded = (name, size)
        return srv

    yield get
    for s in made.values():
        s.close()


@pytest.mark.parametrize("gl_filter, derivatives", GL_ROWS,
                         ids=[f + (f"-{d}" if d else "") for f, d in GL_ROWS])
@pytest.mark.parametrize("size, threads", [("small", 1), ("full", 1), ("full", 2)],
                         ids=["small-1t", "full-1t", "full-2t"])
@pytest.mark.parametrize("name", SETS)
def test_llvmpipe(benchmark, gl_servers, name, size, threads, gl_filter, derivatives):
    srv = gl_servers(threads, name, size)
    srv.frame(gl_filter, derivatives)                 # llvmpipe compiles the shader variant on the first draw
    child, cpu = [], []

    def run():
        child.append(srv.frame(gl_filter, derivatives))
        cpu.append(srv.last["cpu"])

    benchmark.group = _group(name, size, threads)
    rounds, warmup = _rounds(run)
    benchmark.pedantic(run, rounds=rounds, warmup_rounds=warmup)
    child[:] = child[-rounds:]
    cpu[:] = cpu[-rounds:]
    ipc = statistics.median(srv.noop() for _ in range(20))
    benchmark.extra_info.update(peer="llvmpipe", renderer=srv.info.get("renderer", ""),
                                gl_version=srv.info.get("version", ""), lp_num_threads=threads,
                                filter=gl_filter, derivatives={"grad": "textureGrad (ours)", "implicit":
                                                               "texture() (GL's per-quad)"}.get(derivatives,
                                                                                               "none (textureLod 0)"),
                                samples=coords(name, size).n,
                                child_median_ms=1e3 * statistics.median(child),
                                cpu_per_frame_ms=1e3 * statistics.median(cpu), ipc_round_trip_ms=1e3 * ipc,
                                row=f"llvmpipe-{gl_filter}" + ("-implicit" if derivatives == "implicit" else ""))


#: The issue's targets as pairs: our algorithm -> its peer row (docs/benchmarks.md, "Paired rounds")
PAIRS = {"bilinear": ("cv2", "linear"), "trilinear": ("llvmpipe", "linear_mipmap_linear")}


def _paired_params():
    out = []
    for p in variants_of("texture", sizes=("full",)):
        v = p.values[0]
        if v.algorithm not in PAIRS or v.backend == "reference":
            continue
        for threads in ([2] if v.backend == "opencl" else THREADS):
            out.append(pytest.param(v, threads, id=f"{v.id}-vs-{'-'.join(PAIRS[v.algorithm])}-{threads}t",
                                    marks=p.marks))
    return out


@pytest.mark.parametrize("variant, threads", _paired_params())
@pytest.mark.parametrize("name", SETS)
def test_paired(benchmark, request, set_threads, name, variant, threads):
    """The targets side by side (``paired_rounds``): our uint8 bilinear against
    cv2.remap INTER_LINEAR, our uint8 trilinear against llvmpipe's
    GL_LINEAR_MIPMAP_LINEAR with our derivatives (textureGrad), a round of
    each in turn; the per-round ratios are in ``extra_info``."""
    from workbench.stages.texture import sample

    set_threads(threads)
    impl = variant.implementation()
    tex, cs = texture(), coords(name, "full")
    tiny = wt.coordinate_set(name, 2)
    sample(impl, tex, tiny.s, tiny.t, tiny.derivs, tiny.wrap, np.uint8)

    def ours():
        return sample(impl, tex, cs.s, cs.t, cs.derivs, cs.wrap, np.uint8)

    peer_name, peer_row = PAIRS[variant.algorithm]
    if peer_name == "cv2":
        cv2 = pytest.importorskip("cv2")
        src = tex.levels[0]
        mx, my, border = maps(name, "full")
        bmode = getattr(cv2, border)

        def peer():
            return cv2.remap(src, mx, my, cv2.INTER_LINEAR, borderMode=bmode)
    else:
        srv = request.getfixturevalue("gl_servers")(threads, name, "full")  # skips without llvmpipe
        srv.frame(peer_row, "grad")

        def peer():
            return srv.frame(peer_row, "grad")

    ours(), peer()
    t0 = time.perf_counter()
    ours(), peer()
    rounds = int(min(21, max(7, 1.2 / max(time.perf_counter() - t0, 1e-6))))  # about 1.2 s of pairs
    benchmark.group = f"texture-paired-{threads}t"
    benchmark.extra_info.update(set=name, threads=threads, variant=variant.id, peer=f"{peer_name}-{peer_row}",
                                samples=cs.n, row=f"{variant.id}-vs-{peer_name}-{peer_row}")
    paired_rounds(benchmark, ours, peer, rounds=rounds, warmup=1)
