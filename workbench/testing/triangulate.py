"""Contract checks for the ``triangulate`` stage (see :mod:`workbench.stages.triangulate`).

Every check triangulates a small named polygon through the stage boundary
(:func:`workbench.stages.triangulate.triangulate`) and verifies the
contract: n - 2 counter-clockwise triangles per simple polygon, indices in
the polygon's own vertex range, ``prim`` non-decreasing, areas summing to
the polygon's area exactly (integers on the snapped vertices) and, through
:func:`workbench.exact.triangulate.coverage`, every pixel centre inside
covered once.  The polygon generators are public for tests and benchmarks.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..exact.triangulate import coverage, twice_area
from ..registry import Variant
from ..stages.polyfill import Polygons
from ..stages.triangulate import Triangulation, triangulate
from . import contract


# -- named polygons ------------------------------------------------------------
def regular(n: int, cx: float = 20.0, cy: float = 20.0, r: float = 15.0, phase: float = 0.1) -> np.ndarray:
    """A convex regular n-gon, counter-clockwise."""
    a = phase + 2 * np.pi * np.arange(n) / n
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1)


def comb(teeth: int, width: float = 2.0, depth: float = 10.0) -> np.ndarray:
    """A comb: a base bar with ``teeth`` rectangular teeth pointing up (concave, orthogonal)."""
    pts = [(0.0, 0.0), (2 * width * teeth - width, 0.0)]
    for k in range(teeth - 1, -1, -1):
        x0 = 2 * width * k
        pts += [(x0 + width, 2.0 + depth), (x0, 2.0 + depth)]
        if k:
            pts += [(x0, 2.0), (x0 - width, 2.0)]
    return np.array(pts, dtype=float)


def zigzag(n: int, width: float = 40.0, height: float = 6.0) -> np.ndarray:
    """A zigzag band: a saw-tooth top over a flat bottom (n teeth, concave)."""
    top = [(width * (k / n), height + (3.0 if k % 2 else 0.0)) for k in range(n + 1)]
    return np.array([(0.0, 0.0), (width, 0.0)] + top[::-1], dtype=float)


def spiral_polygon(turns: int = 3, step: float = 4.0, thickness: float = 1.5) -> np.ndarray:
    """A thick square spiral (a strip of width ``thickness``): strongly concave, simple."""
    centre, dirs = [0.0, 0.0], [(1, 0), (0, 1), (-1, 0), (0, -1)]
    path = [tuple(centre)]
    length = step
    for seg in range(4 * turns):
        d = dirs[seg % 4]
        centre = [centre[0] + d[0] * length, centre[1] + d[1] * length]
        path.append(tuple(centre))
        if seg % 2 == 1:
            length += step
    path = np.array(path)
    # offset the polyline to both sides (mitred corners of a right-angled path)
    left, right = [], []
    for k, p in enumerate(path):
        din = path[k] - path[k - 1] if k else path[1] - path[0]
        dout = path[k + 1] - path[k] if k + 1 < len(path) else din
        nin = np.array([-din[1], din[0]]) / np.hypot(*din)
        nout = np.array([-dout[1], dout[0]]) / np.hypot(*dout)
        off = (nin + nout) / (1 + nin @ nout) * thickness / 2
        left.append(p + off)
        right.append(p - off)
    return np.array(right + left[::-1]) + 60.0


def _one(contour) -> Polygons:
    return Polygons.from_contours([[np.asarray(contour, dtype=float)]])


def check_triangulation(variant_id: str, polygons: Polygons, t: Triangulation, what: str) -> None:
    """Structure, orientation, exact area and exact coverage of ``t`` (AssertionError if wrong)."""
    t.check(polygons)
    snapped = polygons.snapped()
    expected = []
    for p in range(polygons.n_polygons):
        n = sum(int(polygons.contour_start[c + 1] - polygons.contour_start[c]) for c in polygons.contours_of(p))
        expected += [p] * max(n - 2, 0)
    assert t.prim.tolist() == expected, (
        f"{variant_id}: {what}: prim must list n - 2 triangles per polygon in order; got {t.prim.tolist()}")
    for k in range(t.n):
        p = int(t.prim[k])
        c = polygons.polygon_start[p]
        lo, hi = int(polygons.contour_start[c]), int(polygons.contour_start[c + 1])
        assert all(lo <= int(v) < hi for v in t.tri[k]), (
            f"{variant_id}: {what}: triangle {k} {t.tri[k].tolist()} uses vertices outside polygon {p}'s [{lo}, {hi})")
        assert twice_area(snapped[t.tri[k]]) >= 0, (
            f"{variant_id}: {what}: triangle {k} {t.tri[k].tolist()} is clockwise")
    for p in range(polygons.n_polygons):
        want = sum(abs(twice_area(snapped[polygons.contour_start[c]:polygons.contour_start[c + 1]]))
                   for c in polygons.contours_of(p))
        got = sum(twice_area(snapped[t.tri[k]]) for k in np.nonzero(t.prim == p)[0].tolist())
        assert got == want, f"{variant_id}: {what}: polygon {p}: triangle areas sum to {got}/2, polygon {want}/2 (fixed point)"
    cov = coverage(polygons, t.tri, t.prim)
    assert not any(cov.values()), f"{variant_id}: {what}: pixel coverage is wrong: {cov}"


def _check(variant: Variant, contour_or_polygons, what: str) -> Triangulation:
    polys = contour_or_polygons if isinstance(contour_or_polygons, Polygons) else _one(contour_or_polygons)
    t = triangulate(variant.implementation(), polys)
    check_triangulation(variant.id, polys, t, what)
    return t


def _refused(variant: Variant, polys: Polygons, what: str, polygon: int) -> None:
    try:
        triangulate(variant.implementation(), polys)
    except InputError as exc:
        assert exc.argument == "polygons" and f"polygon {polygon}" in str(exc), (
            f"{variant.id}: {what}: the error must name argument 'polygons' and 'polygon {polygon}', got {exc}")
    else:
        raise AssertionError(f"{variant.id}: {what} must raise InputError")


# -- checks ------------------------------------------------------------------
@contract("triangulate")
def check_convex_and_triangle(variant: Variant) -> None:
    _check(variant, regular(12), "convex 12-gon")
    _check(variant, regular(3), "triangle")
    _check(variant, regular(40, r=30.0), "convex 40-gon")


@contract("triangulate")
def check_concave(variant: Variant) -> None:
    _check(variant, comb(6, 2.0, 10.0), "comb of 6 teeth")
    _check(variant, zigzag(9), "zigzag of 9 teeth")
    _check(variant, spiral_polygon(3), "square spiral strip")
    _check(variant, [[0, 0], [0, 2], [1, 2], [1, 1], [2, 1], [2, 0]], "L shape")


@contract("triangulate")
def check_clockwise_input(variant: Variant) -> None:
    for what, c in (("clockwise 12-gon", regular(12)[::-1]), ("clockwise comb", comb(5, 2.0, 8.0)[::-1]),
                    ("clockwise spiral", spiral_polygon(2)[::-1])):
        _check(variant, c.copy(), what)


@contract("triangulate")
def check_collinear_and_repeated_vertices(variant: Variant) -> None:
    square_mid = [[0, 0], [2, 0], [4, 0], [4, 2], [4, 4], [2, 4], [0, 4], [0, 2]]
    _check(variant, square_mid, "square with edge midpoints")
    _check(variant, [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [2, 3]], "triangle with 3 points on its base")
    _check(variant, [[0, 0], [4, 0], [4, 0], [4, 4], [0, 4], [0, 4], [0, 0]], "square with repeated vertices")
    _check(variant, [[0, 0], [4, 0], [8, 0], [8, 4], [8, 8], [4, 8], [4, 4], [0, 4]],
           "L with collinear vertices")
    t = _check(variant, [[0, 0], [1, 1], [2, 2], [3, 3]], "flat (collinear) contour")
    assert t.n == 2, f"{variant.id}: a flat 4-gon gives 2 zero-area triangles, got {t.n}"


@contract("triangulate")
def check_batches_and_tiny_contours(variant: Variant) -> None:
    polys = Polygons.from_contours([[regular(5)], [[[0, 0], [1, 1]]], [], [comb(3, 2.0, 5.0)],
                                    [[[3, 3]]], [regular(4)[::-1]]])
    _check(variant, polys, "batch with 2-vertex, 1-vertex and empty polygons")
    empty = Polygons.from_contours([])
    t = triangulate(variant.implementation(), empty)
    assert t.n == 0 and t.tri.shape == (0, 3) and t.tri.dtype == np.int64 and t.prim.dtype == np.int64, \
        f"{variant.id}: an empty batch gives an empty int64 (0, 3) triangulation"


@contract("triangulate")
def check_refuses_non_simple(variant: Variant) -> None:
    ok = regular(6)
    bow = [[0, 0], [2, 2], [2, 0], [0, 2]]
    _refused(variant, Polygons.from_contours([[ok], [bow]]), "a bow-tie (polygon 1)", 1)
    _refused(variant, Polygons.from_contours([[ok], [ok], [regular(5, phase=0.0)[[0, 2, 4, 1, 3]]]]),
             "a pentagram (polygon 2)", 2)
    _refused(variant, Polygons.from_contours([[[[0, 0], [4, 0], [4, 4], [2, 4], [2, -1], [0, 4]]]]),
             "a contour crossing itself (polygon 0)", 0)
    _refused(variant, Polygons.from_contours([[[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0], [4, 4]]]]),
             "a contour through one point twice", 0)
    _refused(variant, Polygons.from_contours([[ok], [ok + 30, ok + 60]]), "two contours (polygon 1)", 1)
