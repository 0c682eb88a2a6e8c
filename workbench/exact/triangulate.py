"""Exact reference for the ``triangulate`` stage: areas and pixel coverage.

A triangulation of a simple polygon is right when its triangles tile the
polygon: their areas sum to the polygon's area and, sampled at pixel
centres with the half-open crossing rule of docs/conventions.md, every
centre inside the polygon is covered by exactly one triangle and no centre
outside it by any.  Both are decided exactly, in integers on the snapped
(8 sub-pixel bit) vertices, independently of every variant (no polyfill
variant is used: the crossing test is written out here).

:func:`score` returns ``{"triangles", "area_error", "uncovered_pixels",
"doubly_covered_pixels", "outside_pixels"}``: ``area_error`` is
|sum of triangle areas - polygon area| / polygon area summed over the batch
(relative; absolute, in pixels^2, when the polygons have zero area), the
pixel counts are over the centres of each polygon's bounding box.

>>> from workbench.stages.polyfill import Polygons
>>> from workbench.stages.triangulate import Triangulation
>>> import numpy as np
>>> sq = Polygons.from_contours([[[[0, 0], [4, 0], [4, 4], [0, 4]]]])
>>> class Fan:
...     def triangulate(self, polygons):
...         return Triangulation(np.array([[0, 1, 2], [0, 2, 3]]), np.array([0, 0]))
>>> score(Fan(), sq)
{'triangles': 2, 'area_error': 0.0, 'uncovered_pixels': 0, 'doubly_covered_pixels': 0, 'outside_pixels': 0}
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..stages.polyfill import SUBPIXEL_BITS, SUBPIXEL_SCALE, Polygons
from ..stages.triangulate import triangulate


def twice_area(points: np.ndarray) -> int:
    """Twice the signed (shoelace) area of a contour of integer points, as a Python int."""
    pts = [tuple(p) for p in np.asarray(points).tolist()]
    n = len(pts)
    return sum(pts[k][0] * pts[(k + 1) % n][1] - pts[(k + 1) % n][0] * pts[k][1] for k in range(n))


def crossing_count(points: np.ndarray, xc: np.ndarray, yc: np.ndarray) -> np.ndarray:
    """Crossings of the rays from (xc, yc) towards +x with the closed contour
    ``points`` (int64 fixed point), per the half-open rule: edge (x0, y0) ->
    (x1, y1) counts iff min(y0, y1) <= yc < max(y0, y1) and its crossing's x > xc.
    Decided exactly in int64."""
    count = np.zeros(np.broadcast(xc, yc).shape, dtype=np.int64)
    n = len(points)
    for k in range(n):
        x0, y0 = (int(v) for v in points[k])
        x1, y1 = (int(v) for v in points[(k + 1) % n])
        if y0 == y1:
            continue
        if y0 > y1:
            x0, y0, x1, y1 = x1, y1, x0, y0
        # crossing x > xc  <=>  (x0 - xc) * (y1 - y0) + (yc - y0) * (x1 - x0) > 0   (y1 > y0)
        hit = (y0 <= yc) & (yc < y1) & ((x0 - xc) * (y1 - y0) + (yc - y0) * (x1 - x0) > 0)
        count += hit
    return count


def coverage(polygons: Polygons, tri: np.ndarray, prim: np.ndarray) -> dict:
    """Pixel-centre coverage counts of the triangles against their polygons."""
    snapped = polygons.snapped()
    uncovered = doubly = outside = 0
    for p in range(polygons.n_polygons):
        cs = list(polygons.contours_of(p))
        if not cs:
            continue
        v0, v1 = int(polygons.contour_start[cs[0]]), int(polygons.contour_start[cs[-1] + 1])
        pts = snapped[v0:v1]
        if len(pts) == 0:
            continue
        lo = np.floor(pts.min(axis=0) / SUBPIXEL_SCALE).astype(np.int64) - 1
        hi = np.ceil(pts.max(axis=0) / SUBPIXEL_SCALE).astype(np.int64) + 1
        jj, ii = np.mgrid[lo[1]:hi[1], lo[0]:hi[0]]
        xc = (ii << SUBPIXEL_BITS) + SUBPIXEL_SCALE // 2
        yc = (jj << SUBPIXEL_BITS) + SUBPIXEL_SCALE // 2
        inside = np.zeros(xc.shape, dtype=bool)
        for c in cs:
            a, b = int(polygons.contour_start[c]), int(polygons.contour_start[c + 1])
            if b - a >= 3:
                inside ^= crossing_count(snapped[a:b], xc, yc) % 2 == 1
        hits = np.zeros(xc.shape, dtype=np.int64)
        for t in np.nonzero(prim == p)[0].tolist():
            hits += crossing_count(snapped[tri[t]], xc, yc) % 2
        uncovered += int((inside & (hits == 0)).sum())
        doubly += int((hits >= 2).sum())
        outside += int((~inside & (hits >= 1)).sum())
    return {"uncovered_pixels": uncovered, "doubly_covered_pixels": doubly, "outside_pixels": outside}


def score(impl, polygons: Polygons) -> dict:
    """Triangulate with ``impl`` (a variant or implementation) and measure it exactly."""
    if hasattr(impl, "implementation"):
        impl = impl.implementation()
    t = triangulate(impl, polygons)
    snapped = polygons.snapped()
    poly_area = 0
    err = Fraction(0)
    for p in range(polygons.n_polygons):
        want = 0
        for c in polygons.contours_of(p):
            a, b = int(polygons.contour_start[c]), int(polygons.contour_start[c + 1])
            want += abs(twice_area(snapped[a:b])) if b - a >= 3 else 0
        got = sum(twice_area(snapped[t.tri[k]]) for k in np.nonzero(t.prim == p)[0].tolist())
        poly_area += want
        err += abs(got - want)
    area_error = float(err / poly_area) if poly_area else float(err / (2 * SUBPIXEL_SCALE ** 2))
    out = {"triangles": t.n, "area_error": area_error}
    out.update(coverage(polygons, t.tri, t.prim))
    return out
