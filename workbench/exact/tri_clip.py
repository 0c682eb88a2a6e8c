"""Exact reference and error metrics for stage ``tri_clip`` (docs/conventions.md, "Clipping").

The exact clip is Sutherland-Hodgman (Sutherland & Hodgman 1974; Angel &
Shreiner 6.5) in rational arithmetic (:class:`fractions.Fraction`) on the
float inputs (``Fraction(float)`` is exact): each triangle is clipped
against the six closed half-spaces w + z, w - z, w + x, w - x, w + y,
w - y >= 0 in that order; an edge P -> Q emits P when d(P) >= 0 and the
intersection I + t (O - I), t = d(I) / (d(I) - d(O)), when d(P), d(Q) have
strictly opposite signs.  Consecutive equal vertices are merged
(cyclically); a polygon of fewer than 3 vertices is empty, and so is one
with a vertex at the apex (w = 0; such a polygon lies in a plane through
the eye and has zero area after division).  Every kept vertex has w > 0.

Metrics of :func:`score` (keys):

``triangles``, ``pieces``
    M inputs; the variant's output triangles.
``accept_disagreements``
    inputs whose exact polygon is empty while the variant shows something
    of them, or the reverse.  "Shows something": for a full clipper, at
    least one output piece; for a variant tagged ``guard_band`` (which
    passes geometry outside the viewport to the scissor), at least one
    piece whose exact clip to the real volume is non-empty.
``area_rel_error``
    the visible area: per input, the signed area in NDC (after perspective
    division, x/w and y/w) of the variant's pieces *clipped exactly to the
    real volume* (so guard-band output is compared on the part the
    scissor and depth test keep), against the exact polygon's; the sum over
    inputs of |difference| over the sum of |exact area| (0 when both are 0).
``max_area_rel_error``, ``max_area_abs_error``
    the largest per-input |difference| relative to |exact area| (inputs of
    non-zero exact area), and absolute (NDC units; a face of the cube has
    area 4).
``max_vertex_error``
    full clippers only (None for ``guard_band``): the largest distance, in
    NDC (x, y, z after division) divided by 2 (the volume's span, as for
    line clipping), from an output vertex to the nearest vertex of its
    input's exact polygon.
``outside_vertices``
    output vertices outside the volume the variant promises, decided
    exactly: the closed clip volume for full clippers; for guard-band
    ones, z >= -w, |x| <= gx w, |y| <= gy w with the band of the call.
``w_nonpositive``
    output vertices with w <= 0 (the rasterizer refuses them): must be 0.
``orientation_flips``
    pieces of non-zero NDC area whose orientation differs from their input
    triangle's (the sign of det[x y w] of its vertices).

They are slow on purpose (rationals): keep batches to a few hundred
triangles.

>>> import numpy as np
>>> from fractions import Fraction
>>> poly = clip_exact([[[0, 0, 0, 1], [3, 0, 0, 1], [0, 0.5, 0, 1]]])[0]
>>> [tuple(str(c) for c in v[:2]) for v in poly]
[('0', '0'), ('1', '0'), ('1', '1/3'), ('0', '1/2')]
>>> ndc_area(poly)
Fraction(5, 12)
>>> clip_exact([[[0, 0, 0, 0], [1, 0, 0, 1], [0, 1, 0, 1]]])  # through the eye: edge-on, empty
[[]]
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from ..stages.tri_clip import ClipTriangles, GuardBand, clip

#: The clip volume's planes in clipping order: (axis, sign) of d = w + sign * c[axis].
PLANES = ((2, 1), (2, -1), (0, 1), (0, -1), (1, 1), (1, -1))

Vertex = tuple  # (x, y, z, w) of Fractions


def _as_triangles(tris) -> ClipTriangles:
    return tris if isinstance(tris, ClipTriangles) else ClipTriangles.from_arrays(tris)


def _distance(v, plane):
    axis, sign = plane
    return v[3] + sign * v[axis]


def clip_polygon_exact(polygon: list, plane) -> list:
    """One exact Sutherland-Hodgman pass against ``plane`` = (axis, sign)."""
    d = [_distance(v, plane) for v in polygon]
    out = []
    n = len(polygon)
    for i in range(n):
        j = (i + 1) % n
        if d[i] >= 0:
            out.append(polygon[i])
        if (d[i] > 0 > d[j]) or (d[i] < 0 < d[j]):
            a, da, b, db = (polygon[i], d[i], polygon[j], d[j]) if d[i] > 0 else (polygon[j], d[j], polygon[i], d[i])
            t = da / (da - db)
            out.append(tuple(ac + t * (bc - ac) for ac, bc in zip(a, b)))
    return out


def clip_triangle_exact(vertices) -> list:
    """The exact clipped polygon (list of (x, y, z, w) Fractions) of one
    triangle given as three 4-sequences of numbers; [] when empty,
    degenerate (< 3 distinct vertices) or through the apex."""
    polygon = [tuple(Fraction(c) for c in v) for v in vertices]
    for plane in PLANES:
        polygon = clip_polygon_exact(polygon, plane)
        if not polygon:
            return []
    merged = []
    for v in polygon:
        if not merged or v != merged[-1]:
            merged.append(v)
    while len(merged) > 1 and merged[-1] == merged[0]:
        merged.pop()
    if len(merged) < 3 or any(v[3] == 0 for v in merged):
        return []
    return merged


def clip_exact(tris) -> list[list[Vertex]]:
    """The exact clipped polygon of every input triangle (a ClipTriangles or
    an (M, 3, 4) array, validated as by the stage), in input order."""
    t = _as_triangles(tris)
    return [clip_triangle_exact(tri) for tri in t.xyzw.tolist()]


def ndc_area(polygon) -> Fraction:
    """Signed area of a polygon with w > 0 after perspective division (x/w,
    y/w), positive for counter-clockwise; 0 for an empty polygon."""
    pts = [(v[0] / v[3], v[1] / v[3]) for v in polygon]
    n = len(pts)
    s = Fraction(0)
    for i in range(n):
        (x0, y0), (x1, y1) = pts[i], pts[(i + 1) % n]
        s += x0 * y1 - x1 * y0
    return s / 2


def orientation(vertices) -> int:
    """Sign of det[x y w] of a triangle's three vertices (exact): the sign of
    its NDC area wherever it is visible (w > 0)."""
    (x0, y0, _, w0), (x1, y1, _, w1), (x2, y2, _, w2) = [[Fraction(c) for c in v] for v in vertices]
    det = x0 * (y1 * w2 - y2 * w1) - y0 * (x1 * w2 - x2 * w1) + w0 * (x1 * y2 - x2 * y1)
    return (det > 0) - (det < 0)


def _ndc(v):
    return tuple(c / v[3] for c in v[:3])


def _dist(a, b) -> float:
    return math.sqrt(float(sum((x - y) ** 2 for x, y in zip(a, b))))


def _inside(v, guard: GuardBand | None) -> bool:
    x, y, z, w = v
    if guard is None:
        return -w <= x <= w and -w <= y <= w and -w <= z <= w
    # the band as the variants compute it: the rounded products gx w, gy w
    gxw, gyw = Fraction(guard.gx * float(w)), Fraction(guard.gy * float(w))
    return -gxw <= x <= gxw and -gyw <= y <= gyw and z >= -w


def score(variant, tris, guard: GuardBand | None = None) -> dict:
    """Score a variant (a :class:`~workbench.registry.Variant`, or an
    implementation object, then treated as a full clipper) against the
    exact clip of ``tris`` (ClipTriangles or (M, 3, 4) array) with
    ``guard`` (default GuardBand(4, 4)).  Keys: see the module docstring."""
    guard = GuardBand(4.0, 4.0) if guard is None else guard
    banded = "guard_band" in getattr(variant, "tags", ())
    impl = variant.implementation() if hasattr(variant, "implementation") else variant
    t = _as_triangles(tris)
    # Number the inputs 0..M-1 so every piece names its input row.
    t = ClipTriangles(t.xyzw, t.attrs, np.arange(t.n, dtype=np.int64))
    out = clip(impl, t, guard)
    exact = clip_exact(t)
    pieces_of = {row: [] for row in range(t.n)}
    for p, row in enumerate(out.source.tolist()):
        pieces_of.setdefault(int(row), []).append(p)
    disagreements = flips = outside = nonpos = 0
    sum_diff = Fraction(0)
    sum_exact = Fraction(0)
    max_rel = 0.0
    max_abs = 0.0
    max_vert = 0.0
    for row in range(t.n):
        want = exact[row]
        a_exact = ndc_area(want) if want else Fraction(0)
        a_got = Fraction(0)
        shows = False
        sign = orientation(t.xyzw[row].tolist())
        for p in pieces_of[row]:
            verts = [tuple(Fraction(c) for c in v) for v in out.xyzw[p].tolist()]
            for v in verts:
                if v[3] <= 0:
                    nonpos += 1
                if not _inside(v, guard if banded else None):
                    outside += 1
            visible = clip_triangle_exact(verts)
            if visible:
                a_got += ndc_area(visible)
                shows = True
            elif not banded:
                shows = True
            if all(v[3] > 0 for v in verts):
                a_piece = ndc_area(verts)
                if a_piece != 0 and sign != 0 and (a_piece > 0) != (sign > 0):
                    flips += 1
                if not banded and want:
                    targets = [_ndc(u) for u in want]
                    for v in verts:
                        nv = _ndc(v)
                        max_vert = max(max_vert, min(_dist(nv, u) for u in targets) / 2.0)
        if shows != bool(want):
            disagreements += 1
        diff = abs(a_got - a_exact)
        sum_diff += diff
        sum_exact += abs(a_exact)
        max_abs = max(max_abs, float(diff))
        if a_exact != 0:
            max_rel = max(max_rel, float(diff / abs(a_exact)))
    return {
        "triangles": t.n,
        "pieces": out.n,
        "accept_disagreements": disagreements,
        "area_rel_error": float(sum_diff / sum_exact) if sum_exact else (0.0 if sum_diff == 0 else math.inf),
        "max_area_rel_error": max_rel,
        "max_area_abs_error": max_abs,
        "max_vertex_error": None if banded else max_vert,
        "vertex_error_units": "NDC / 2",
        "outside_vertices": outside,
        "w_nonpositive": nonpos,
        "orientation_flips": flips,
    }
