"""Benchmark configuration shared by every suite in benchmarks/.

Conventions for every ``bench_*.py`` (see docs/benchmarks.md):

* Parametrised over the registry (``variants_of(stage)``), so a new variant,
  a third-party one included, is benchmarked without editing this folder.
* Two workload sizes: ``full`` (the issue's workload) runs every
  non-reference variant and the peers; ``small`` (about 1/100 of the work)
  runs every variant, the readable references included, so the reference is
  always the first row of a group.
* JIT compilation and program builds are kept out of the timing: each
  benchmark calls the variant once on a tiny input before timing
  (``warm(...)``), and ``benchmark.pedantic`` runs untimed setup.
* Our Numba variants run on one thread (``numba.set_num_threads(1)``), and
  OpenCV on one thread (``cv2.setNumThreads(1)``), so ratios compare like
  with like.  Ratios are read from one run: ``pytest benchmarks
  --benchmark-group-by=group``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os

# OpenMP worker threads sleep instead of spinning while they wait: on a shared 2-core machine the
# spin-wait made two-thread Numba frames 2.5-3x slower.  Set before Numba starts its threads.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import sys
from pathlib import Path

import pytest

_EXAMPLE = Path(__file__).resolve().parent.parent / "tests" / "example_plugin"
if _EXAMPLE.is_dir() and "wb_example_plugin" not in os.environ.get("WORKBENCH_PLUGINS", ""):
    sys.path.insert(0, str(_EXAMPLE))
    os.environ["WORKBENCH_PLUGINS"] = ",".join(
        [n for n in os.environ.get("WORKBENCH_PLUGINS", "").split(",") if n] + ["wb_example_plugin"])


def has_module(name: str) -> bool:
    return importlib.util.find_spec(name) is not None


def opencl_pairs(stage: str):
    """``pytest.param(variant)`` for the Numba and OpenCL backends of every
    algorithm of ``stage`` that has an OpenCL backend (the OpenCL suites'
    rows, each beside its twin); unavailable ones skipped with the reason."""
    from workbench.registry import get_registry

    reg = get_registry()
    algos = {v.algorithm for v in reg.variants(stage=stage, backend="opencl")}
    out = []
    for v in reg.variants(stage=stage):
        if v.algorithm in algos and v.backend in ("numba", "opencl"):
            marks = [] if v.available else [pytest.mark.skip(reason=v.unavailable_reason)]
            out.append(pytest.param(v, id=v.id, marks=marks))
    return out


@contextlib.contextmanager
def numba_threads(n: int):
    """Run the body with Numba's parallel kernels on ``n`` threads (at most
    NUMBA_NUM_THREADS), restoring the count after; nothing without Numba."""
    if not has_module("numba"):
        yield
        return
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    try:
        yield
    finally:
        numba.set_num_threads(before)


def opencl_costs(benchmark, variant, tiny_call, kernels_of=lambda impl: impl.kernels) -> None:
    """For an OpenCL variant, the costs the OpenCL benchmarks report apart, into
    ``benchmark.extra_info``: the program built from source into an empty
    binary cache (``build_source_s``), loaded from that cache as a later process
    does (``build_binary_s``), and the first call on a tiny input
    (``tiny_call(impl)``) after the source build (``first_call_s``).  Other
    backends: nothing.  ``kernels_of(impl)`` is the variant's program handle."""
    if variant.backend != "opencl":
        return
    import tempfile

    from workbench import opencl as ocl

    saved = os.environ.get(ocl.ENV_CACHE)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ[ocl.ENV_CACHE] = tmp
        try:
            figures = {}
            for label in ("source", "binary"):
                ocl.clear_memory_caches()
                ocl.reset_counters()
                impl = type(variant.implementation())()
                kernels_of(impl)._current()  # the build alone
                figures[f"build_{label}_s"] = ocl.COUNTERS.build_seconds
                tiny_call(impl)
                if label == "source":
                    figures["first_call_s"] = next(iter(ocl.COUNTERS.first_calls.values()), float("nan"))
                    assert ocl.COUNTERS.source_builds >= 1
                else:
                    assert ocl.COUNTERS.binary_loads >= 1
        finally:
            if saved is None:
                os.environ.pop(ocl.ENV_CACHE, None)
            else:
                os.environ[ocl.ENV_CACHE] = saved
    benchmark.extra_info.update(figures, device=ocl.select_device().describe(),
                                pocl_threads=os.environ.get("POCL_MAX_PTHREAD_COUNT"))


def paired_rounds(benchmark, ours, peer, rounds: int, warmup: int = 1) -> dict:
    """Time ``ours()`` and ``peer()`` alternately, one pair per round (the
    order swapped every round, ABBA, so neither side always runs first),
    under ``benchmark.pedantic`` (the row's own statistics are of the pair).
    On a shared, noisy machine two rows timed one after the other can meet
    different load; a pair meets the same, so the ratio of each round,
    ``peer / ours`` (above 1: ours is faster), is the side-by-side figure.
    Stores and returns ``ours_median_ms``, ``peer_median_ms``,
    ``ratio_of_medians``, ``paired_ratio_median`` (the median of the
    per-round ratios), ``paired_ratio_min`` / ``_max`` and ``rounds_won``
    (the fraction of rounds with a ratio of at least 1).  ``rounds`` >= 1;
    the warm-up pairs are not counted."""
    import statistics
    import time

    times: dict[str, list[float]] = {"ours": [], "peer": []}
    state = {"round": 0}

    def pair():
        order = [("ours", ours), ("peer", peer)]
        if state["round"] % 2:
            order.reverse()
        state["round"] += 1
        for side, fn in order:
            t0 = time.perf_counter()
            fn()
            times[side].append(time.perf_counter() - t0)

    benchmark.pedantic(pair, rounds=rounds, warmup_rounds=warmup)
    ours_t, peer_t = times["ours"][warmup:], times["peer"][warmup:]
    ratios = [p / max(o, 1e-12) for o, p in zip(ours_t, peer_t)]
    stats = dict(ours_median_ms=1e3 * statistics.median(ours_t), peer_median_ms=1e3 * statistics.median(peer_t),
                 paired_ratio_median=statistics.median(ratios), paired_ratio_min=min(ratios),
                 paired_ratio_max=max(ratios), rounds_won=sum(r >= 1.0 for r in ratios) / len(ratios))
    stats["ratio_of_medians"] = stats["peer_median_ms"] / stats["ours_median_ms"]
    benchmark.extra_info.update(stats)
    return stats


def variants_of(stage: str, sizes=("small", "full")):
    """``pytest.param((variant, size))`` for every variant of ``stage`` and size;
    unavailable variants are skipped with their reason, references run at
    the small size only."""
    from workbench.registry import get_registry

    params = []
    for v in get_registry().variants(stage=stage):
        for size in sizes:
            marks = []
            if not v.available:
                marks.append(pytest.mark.skip(reason=v.unavailable_reason))
            if size == "full" and v.backend == "reference":
                continue
            params.append(pytest.param(v, size, id=f"{size}-{v.id}", marks=marks))
    return params


@pytest.fixture(autouse=True, scope="session")
def one_thread():
    """Pin Numba and OpenCV to one thread for the whole benchmark session."""
    if has_module("numba"):
        import numba

        numba.set_num_threads(1)
    if has_module("cv2"):
        import cv2

        cv2.setNumThreads(1)
    yield
