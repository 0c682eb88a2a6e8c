"""Contract checks for the ``region_fill`` stage (see :mod:`workbench.stages.region_fill`).

Each check runs a variant through the stage boundary
(:func:`workbench.stages.region_fill.region`) on a small named image and
compares the mask with :func:`workbench.exact.region_fill.exact_region`.
The image generators (:func:`checkerboard`, :func:`spiral`,
:func:`serpentine`) are public so that tests and benchmarks reuse them.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..exact.region_fill import exact_region
from ..registry import Variant
from ..stages.region_fill import flood_fill, region
from ..workloads import maze
from . import contract


# -- named images ------------------------------------------------------------
def checkerboard(h: int, w: int) -> np.ndarray:
    """uint8 (h, w): 1 where i + j is odd."""
    j, i = np.mgrid[0:h, 0:w]
    return ((i + j) % 2).astype(np.uint8)


def spiral(n: int) -> np.ndarray:
    """uint8 (n, n): a 1-pixel-wide corridor (0) winding inwards from the
    corner (0, 0) as a square spiral, between walls (1) one pixel thick."""
    img = np.ones((n, n), dtype=np.uint8)
    x = y = 0
    img[0, 0] = 0
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    d = 0

    def free(px, py):
        return 0 <= px < n and 0 <= py < n and img[py, px] == 1

    def can_step(dx, dy):
        nx, ny = x + dx, y + dy
        fx, fy = x + 2 * dx, y + 2 * dy
        return free(nx, ny) and (not (0 <= fx < n and 0 <= fy < n) or img[fy, fx] == 1)

    while True:
        if not can_step(*dirs[d]):
            d = (d + 1) % 4
            if not can_step(*dirs[d]):
                break
        x, y = x + dirs[d][0], y + dirs[d][1]
        img[y, x] = 0
    return img


def serpentine(h: int, w: int) -> np.ndarray:
    """uint8 (h, w): a 1-pixel-wide corridor (0) running back and forth
    along the even rows, joined alternately at the right and left ends;
    the odd rows are walls (1)."""
    img = np.zeros((h, w), dtype=np.uint8)
    for j in range(1, h, 2):
        img[j, :] = 1
        img[j, w - 1 if j % 4 == 1 else 0] = 0
    return img


def _check_mask(variant: Variant, image, seed, connectivity, what: str) -> np.ndarray:
    impl = variant.implementation()
    got = region(impl, image, seed, connectivity)
    h, w = image.shape[:2]
    assert isinstance(got, np.ndarray) and got.dtype == np.bool_ and got.shape == (h, w), (
        f"{variant.id}: {what}: mask must be bool ({h}, {w}), got "
        f"{getattr(got, 'dtype', type(got))} {getattr(got, 'shape', '')}")
    assert got[seed[1], seed[0]], f"{variant.id}: {what}: the region must contain the seed {seed}"
    want = exact_region(image, seed, connectivity)
    if not (got == want).all():
        bad = np.argwhere(got != want)[:5].tolist()
        raise AssertionError(
            f"{variant.id}: {what} (seed {seed}, {connectivity}-connected): "
            f"{int((got != want).sum())} pixels differ from the exact region, e.g. [j, i] {bad}; "
            f"image {image.shape} {image.dtype}" + (f":\n{image}" if image.size <= 64 else ""))
    return got


# -- checks ------------------------------------------------------------------
@contract("region_fill")
def check_uniform_image_fills_everything(variant: Variant) -> None:
    img = np.full((17, 23), 5, dtype=np.uint8)
    for conn in (4, 8):
        got = _check_mask(variant, img, (7, 3), conn, "uniform image")
        assert got.all(), f"{variant.id}: a uniform image must be filled whole"


@contract("region_fill")
def check_one_pixel_image(variant: Variant) -> None:
    for img in (np.zeros((1, 1), dtype=np.int32), np.ones((1, 1, 3), dtype=np.float32)):
        for conn in (4, 8):
            _check_mask(variant, img, (0, 0), conn, f"1x1 image {img.dtype}")


@contract("region_fill")
def check_checkerboard_4_vs_8(variant: Variant) -> None:
    img = checkerboard(9, 12)
    got4 = _check_mask(variant, img, (3, 4), 4, "checkerboard")
    assert got4.sum() == 1, f"{variant.id}: 4-connected region on a checkerboard is the seed alone"
    got8 = _check_mask(variant, img, (3, 4), 8, "checkerboard")
    assert (got8 == (img == img[4, 3])).all(), f"{variant.id}: 8-connected checkerboard region is its colour"


@contract("region_fill")
def check_maze_from_corner(variant: Variant) -> None:
    img = maze(64)
    got = _check_mask(variant, img, (1, 1), 4, "maze(64) from (1, 1)")
    assert (got == (img == 0)).all(), f"{variant.id}: every corridor of the perfect maze is connected to (1, 1)"
    _check_mask(variant, img, (1, 1), 8, "maze(64) from (1, 1)")


@contract("region_fill")
def check_spiral_and_serpentine(variant: Variant) -> None:
    img = spiral(31)
    got = _check_mask(variant, img, (0, 0), 4, "spiral(31)")
    assert (got == (img == 0)).all(), f"{variant.id}: the spiral's corridor is one region"
    _check_mask(variant, img, (15, 15), 8, "spiral(31), seed in the middle")
    s = serpentine(21, 13)
    got = _check_mask(variant, s, (12, 20), 4, "serpentine(21, 13) from its far end")
    assert (got == (s == 0)).all(), f"{variant.id}: the serpentine corridor is one region"


@contract("region_fill")
def check_seed_on_boundary(variant: Variant) -> None:
    """A seed on a wall fills the wall's own region (the boundary), not the inside."""
    img = np.zeros((12, 12), dtype=np.uint8)
    img[2, 2:10] = img[9, 2:10] = img[2:10, 2] = img[2:10, 9] = 200   # a square outline
    got = _check_mask(variant, img, (2, 5), 4, "square outline, seed on the outline")
    assert (got == (img == 200)).all(), f"{variant.id}: the outline must be filled, nothing else"
    _check_mask(variant, img, (0, 0), 4, "square outline, seed outside it")
    _check_mask(variant, img, (11, 11), 8, "square outline, seed in a corner")
    _check_mask(variant, img, (5, 5), 8, "square outline, seed inside")


@contract("region_fill")
def check_multichannel_equality(variant: Variant) -> None:
    """Pixels that differ in one channel only are different."""
    for dtype in (np.uint8, np.int16, np.float64):
        for c in (2, 3, 4):
            img = np.zeros((10, 10, c), dtype=dtype)
            img[:, 5, c - 1] = 1                      # a wall in the last channel only
            img[3, :, 0] = 7                          # and one in the first channel only
            for conn in (4, 8):
                got = _check_mask(variant, img, (1, 1), conn, f"{c}-channel {np.dtype(dtype)} walls")
                assert got.sum() == 15, f"{variant.id}: one-channel walls must bound the region"


@contract("region_fill")
def check_bool_and_float_images(variant: Variant) -> None:
    rng = np.random.default_rng(5)
    b = rng.random((15, 16)) < 0.4
    for conn in (4, 8):
        _check_mask(variant, b, (0, 0), conn, "random bool image")
        _check_mask(variant, b, (15, 14), conn, "random bool image")
    f = rng.integers(0, 2, (15, 16)).astype(np.float32) * 0.5
    f[0, :] = -0.0
    f[1, :] = 0.0                                     # -0.0 equals 0.0
    f[7, :] = np.nan
    f[8, ::2] = np.nan                                # NaN equals NaN
    for conn in (4, 8):
        _check_mask(variant, f, (3, 0), conn, "float image with -0.0")
        got = _check_mask(variant, f, (4, 7), conn, "float image, NaN seed")
        assert got[7].all(), f"{variant.id}: NaN equals NaN: a NaN row is one region"


@contract("region_fill")
def check_bad_input(variant: Variant) -> None:
    impl = variant.implementation()
    img = np.zeros((5, 6), dtype=np.uint8)
    for seed in ((6, 0), (0, 5), (-1, 2), (1.5, 2), None):
        try:
            region(impl, img, seed, 4)
        except InputError as exc:
            assert exc.argument == "seed", f"{variant.id}: seed {seed!r} refused naming {exc.argument!r}"
        else:
            raise AssertionError(f"{variant.id}: seed {seed!r} outside a 6x5 image must raise InputError")
    for conn in (6, 0, True, "4"):
        try:
            region(impl, img, (0, 0), conn)
        except InputError as exc:
            assert exc.argument == "connectivity", f"{variant.id}: connectivity {conn!r} -> {exc.argument!r}"
        else:
            raise AssertionError(f"{variant.id}: connectivity {conn!r} must raise InputError")


@contract("region_fill")
def check_fill_in_place(variant: Variant) -> None:
    """flood_fill and (if provided) the in-place ``fill`` write the value into the region only."""
    impl = variant.implementation()
    img = maze(32)
    for conn in (4, 8):
        want = exact_region(img, (1, 1), conn)
        a = img.copy()
        mask = flood_fill(impl, a, (1, 1), 9, conn)
        assert (mask == want).all() and (a == np.where(want, 9, img)).all(), \
            f"{variant.id}: flood_fill of maze(32) from (1, 1) wrote outside/inside wrongly"
        if hasattr(impl, "fill"):
            for arr in (img.copy(), img.astype(bool), np.dstack([img, img, img])):
                value = 1 if arr.dtype == bool else 9
                exp = arr.copy()
                exp[exact_region(arr, (1, 1), conn)] = value
                impl.fill(arr, 1, 1, conn, value)
                assert (arr == exp).all(), f"{variant.id}: fill() of maze(32) {arr.dtype} {arr.shape} differs"
            same = img.copy()
            impl.fill(same, 1, 1, conn, 0)        # the seed's own value: nothing changes
            assert (same == img).all(), f"{variant.id}: fill() with the seed's own value must change nothing"
