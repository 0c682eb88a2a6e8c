"""Benchmarks of stage ``clip`` (line-segment clipping, Angel & Shreiner 6.4).

Workloads (``workbench.workloads``):

* ``clip-window-<size>``: ``random_clip_segments(n)`` (endpoints uniform in
  [0, 1024]^2: about 6 % inside, 75 % crossing, the rest rejected) against
  the window (256, 256, 768, 768); full = 1,000,000 segments, small = 10,000.
* ``clip-homogeneous-<size>``: ``random_homogeneous_segments(n)`` (w in
  [-0.5, 2], so some cross w = 0) against -w <= x, y, z <= w.

Every row times the public stage call (``workbench.stages.clip.clip_window``
/ ``clip_homogeneous``: validation once, then the variant), Numba pinned to
one thread by benchmarks/conftest.py.  JIT compilation happens in an
untimed warm-up call.

Peer rows (full size, in the ``clip-window-full`` group):

* ``cv2.clipLine`` in a Python loop, OpenCV on one thread.  It takes an
  integer rectangle (x, y, width, height) and integer points and clips to
  x in [x, x + width - 1]: the inputs are rounded to the nearest integer and
  the rectangle is (256, 256, 513, 513) so that its closed integer window
  is [256, 768]^2 as ours; its results are integer points (a semantic
  difference: it does not compute the float clip, and it reports no t).
  To keep the run short the loop is timed on a 100,000-segment slice; its
  time x 10 stands for the full million (``extra_info["scale_to_full"]``).
* ``shapely.clip_by_rect`` (shapely 2 ufunc) on a prebuilt array of
  LineStrings (building them is untimed setup).  GEOS' rectangle clipping
  drops segments that only touch the window (ours accept them as a point)
  and returns geometries, not parameters.

Ratio reported by the issue: per-segment throughput of our Numba clippers
over cv2.clipLine's loop, one thread each (target >= 15x).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from conftest import variants_of
from workbench.stages.clip import Window, clip_homogeneous, clip_window
from workbench.workloads import random_clip_segments, random_homogeneous_segments

WINDOW = Window(256.0, 256.0, 768.0, 768.0)
SIZES = {"small": 10_000, "full": 1_000_000}
CV2_SLICE = 100_000


@functools.lru_cache(maxsize=4)
def window_workload(size: str):
    return random_clip_segments(SIZES[size])


@functools.lru_cache(maxsize=4)
def homogeneous_workload(size: str):
    return random_homogeneous_segments(SIZES[size])


def _rounds(variant, size):
    return 3 if variant.backend == "reference" else (7 if size == "full" else 20)


@pytest.mark.parametrize("variant, size", variants_of("clip"))
def test_clip_window(benchmark, variant, size):
    impl = variant.implementation()
    p0, p1 = window_workload(size)
    clip_window(impl, p0[:16], p1[:16], WINDOW)  # compile / warm up, untimed
    benchmark.group = f"clip-window-{size}"
    benchmark.extra_info["segments"] = len(p0)
    res = benchmark.pedantic(clip_window, args=(impl, p0, p1, WINDOW),
                             rounds=_rounds(variant, size), warmup_rounds=1)
    assert res.accepted.any()


@pytest.mark.parametrize("variant, size", variants_of("clip"))
def test_clip_homogeneous(benchmark, variant, size):
    impl = variant.implementation()
    p0, p1 = homogeneous_workload(size)
    clip_homogeneous(impl, p0[:16], p1[:16])
    benchmark.group = f"clip-homogeneous-{size}"
    benchmark.extra_info["segments"] = len(p0)
    res = benchmark.pedantic(clip_homogeneous, args=(impl, p0, p1),
                             rounds=_rounds(variant, size), warmup_rounds=1)
    assert res.accepted.any()


def test_peer_cv2_clipline_loop(benchmark):
    """cv2.clipLine per segment in a Python loop, on a 100,000 slice (x 10 = full)."""
    cv2 = pytest.importorskip("cv2")
    p0, p1 = window_workload("full")
    a = [tuple(p) for p in np.rint(p0[:CV2_SLICE]).astype(int).tolist()]
    b = [tuple(p) for p in np.rint(p1[:CV2_SLICE]).astype(int).tolist()]
    rect = (256, 256, 513, 513)  # closed integer window [256, 768]^2

    def loop():
        clip = cv2.clipLine
        return [clip(rect, u, v) for u, v in zip(a, b)]

    benchmark.group = "clip-window-full"
    benchmark.extra_info.update(segments=CV2_SLICE, scale_to_full=SIZES["full"] // CV2_SLICE)
    out = benchmark.pedantic(loop, rounds=3, warmup_rounds=1)
    assert any(ok for ok, _, _ in out)


def test_peer_shapely_clip_by_rect(benchmark):
    """shapely.clip_by_rect over an array of LineStrings (GEOS; drops touching-only segments)."""
    shapely = pytest.importorskip("shapely")
    p0, p1 = window_workload("full")
    geoms = shapely.linestrings(np.stack([p0, p1], axis=1))
    benchmark.group = "clip-window-full"
    benchmark.extra_info["segments"] = len(p0)
    out = benchmark.pedantic(shapely.clip_by_rect, args=(geoms, *WINDOW.as_tuple()), rounds=3, warmup_rounds=1)
    assert (~shapely.is_empty(out)).any()
