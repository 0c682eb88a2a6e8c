"""Benchmarks of the ``region_fill`` stage: a maze flood-filled from its corner.

Workload: ``workbench.workloads.maze(2048)`` (full; ``maze(256)`` small), a
perfect maze of 3-pixel corridors, 4-connected fill of value 128 from (1, 1):
the region is every corridor (3.1 M pixels at full size) and the fill walks
the maze's whole length.  A fresh copy of the image is made in the untimed
setup of every round.

Rows (one group per size):

* ``test_flood_fill``: every variant through
  :func:`workbench.stages.region_fill.flood_fill` (validation, ``region``,
  then ``image[mask] = value``);
* ``test_fill_in_place``: variants that offer an in-place ``fill`` (the
  value written while filling, no mask);
* peers: ``cv2.floodFill`` single-threaded, with a zeroed (H+2, W+2) mask
  (flags 4, loDiff = upDiff = 0), and without a mask (OpenCV's simple path).
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.stages.region_fill import flood_fill
from workbench.workloads import maze

from conftest import variants_of

SIZES = {"small": 256, "full": 2048}
SEED = (1, 1)
VALUE = 128
ROUNDS = {"small": 50, "full": 15}


def _group(size: str) -> str:
    return f"region_fill maze({SIZES[size]}) from (1, 1), 4-connected [{size}]"


def _image(size: str) -> np.ndarray:
    return maze(SIZES[size])


def _warm(impl, fill: bool) -> None:
    img = maze(16)
    flood_fill(impl, img.copy(), SEED, VALUE, 4)
    if fill:
        impl.fill(img.copy(), 1, 1, 4, VALUE)


@pytest.mark.parametrize("variant, size", variants_of("region_fill"))
def test_flood_fill(benchmark, variant, size):
    impl = variant.implementation()
    _warm(impl, False)
    base = _image(size)
    benchmark.group = _group(size)
    benchmark.name = f"{variant.id} flood_fill"
    mask = benchmark.pedantic(flood_fill, setup=lambda: ((impl, base.copy(), SEED, VALUE, 4), {}),
                              rounds=ROUNDS[size] if variant.backend != "reference" else 3, warmup_rounds=1)
    assert mask.sum() == (base == 0).sum()


@pytest.mark.parametrize("variant, size", variants_of("region_fill"))
def test_fill_in_place(benchmark, variant, size):
    impl = variant.implementation()
    if not hasattr(impl, "fill"):
        pytest.skip(f"{variant.id} has no in-place fill")
    _warm(impl, True)
    base = _image(size)

    def run(img):
        flood_fill(impl, img, SEED, VALUE, 4, return_mask=False)  # the stage's in-place path
        return img

    benchmark.group = _group(size)
    benchmark.name = f"{variant.id} fill (in place)"
    out = benchmark.pedantic(run, setup=lambda: ((base.copy(),), {}),
                             rounds=ROUNDS[size] if variant.backend != "reference" else 3, warmup_rounds=1)
    assert (out == VALUE).sum() == (base == 0).sum()


@pytest.mark.parametrize("size", list(SIZES))
@pytest.mark.parametrize("with_mask", [True, False], ids=["mask", "no-mask"])
def test_peer_cv2_floodfill(benchmark, size, with_mask):
    cv2 = pytest.importorskip("cv2")
    cv2.setNumThreads(1)
    base = _image(size)
    h, w = base.shape

    def setup():
        mask = np.zeros((h + 2, w + 2), np.uint8) if with_mask else None
        return (base.copy(), mask), {}

    def run(img, mask):
        cv2.floodFill(img, mask, SEED, VALUE, 0, 0, 4)
        return img

    benchmark.group = _group(size)
    benchmark.name = f"peer cv2.floodFill ({'with' if with_mask else 'no'} mask)"
    out = benchmark.pedantic(run, setup=setup, rounds=ROUNDS[size], warmup_rounds=1)
    assert (out == VALUE).sum() == (base == 0).sum()
