"""Ear clipping: simple polygons to triangles, the readable reference (Angel & Shreiner 2.4.4).

What it computes
----------------
For each polygon of a :class:`~workbench.stages.polyfill.Polygons` batch (one
contour each) of n >= 3 vertices, n - 2 counter-clockwise triangles whose
union is the polygon, as indices into ``polygons.vertices``.

The algorithm
-------------
Meisters' two-ears theorem (1975): every simple polygon of n >= 4 vertices
has two non-overlapping *ears*, vertices i whose triangle (prev, i, next)
lies inside the polygon.  Cutting an ear leaves a simple polygon of n - 1
vertices, so cutting ears until a triangle remains gives n - 2 triangles.

1. Exact arithmetic: all tests use the vertices snapped to the fixed-point
   grid (``Polygons.snapped()``, 8 sub-pixel bits), in integers, so the
   Numba backend decides every test identically and returns the identical
   triangles.  ``orient(a, b, c)``, twice the signed area of abc, is > 0 for a
   left (counter-clockwise) turn.
2. Orientation from the shoelace sum (twice the signed area); a clockwise
   contour is walked backwards, so every ear is a left turn and every
   triangle is emitted counter-clockwise.
3. Simplicity test, O(n^2): after dropping consecutive repeated vertices,
   no two non-adjacent edges may share a point and no vertex may double
   back on its incoming edge (a spike).  A contour whose vertices are all
   collinear (zero area, "flat") skips this test: it is a degenerate
   polygon, not an error, and gives n - 2 zero-area triangles.
4. Ear test (the standard reflex-vertex test): vertex i is an ear when it is
   strictly convex (orient(prev, i, next) > 0) and no other remaining vertex
   that is not strictly convex (reflex or collinear, orient <= 0) lies in
   the *closed* triangle.  Ear flags are computed once, O(n^2), and after
   each cut recomputed for the two neighbours only; a flagged vertex is
   re-verified before it is cut, and when no flag survives all flags are
   recomputed once.  The search starts where the last cut was and walks
   forwards, so the typical cost is O(n^2).
5. Degenerate vertices: when no proper ear exists (repeated vertices or
   collinear runs block every candidate), a *zero-area ear*, a vertex with
   orient(prev, i, next) == 0, is cut instead; removing it changes neither
   the polygon's area nor its pixels, and the zero-area triangle covers no
   pixel centre.  No proper ear and no zero-area vertex: the contour is not
   simple, ``InputError("polygons", "polygon P is not simple: ...")``.

Conventions
-----------
Triangles ``(a, b, c)`` have orient >= 0 (zero only at collinear or repeated
vertices); ``prim`` is the polygon index, non-decreasing; triangles of one
polygon come in the order they were cut.  A polygon whose snapped vertices
self-intersect is refused even if its float vertices did not (features
below 1/256 pixel do not survive snapping).

Degenerate input: contours of fewer than 3 vertices and polygons without a
contour give no triangles; zero-area (flat) contours give n - 2 zero-area
triangles; several contours in a polygon are refused by the stage boundary.

Complexity: O(n^2) per contour of n vertices (simplicity test and ear
search; O(n^3) worst case for the ear search on adversarial inputs).

References
----------
G. H. Meisters, "Polygons have ears", Amer. Math. Monthly 82 (1975) 648-651.
D. Eberly, "Triangulation by Ear Clipping" (Geometric Tools, 2002).
Angel & Shreiner, *Interactive Computer Graphics*, 2.4.4 (triangulation).

Examples
--------
An L-shaped hexagon (concave at vertex 3), given clockwise:

>>> from workbench.stages.polyfill import Polygons
>>> L = [[0, 0], [0, 2], [1, 2], [1, 1], [2, 1], [2, 0]]
>>> t = Reference().triangulate(Polygons.from_contours([[L]]))
>>> t.tri.tolist()
[[0, 5, 4], [0, 4, 3], [0, 3, 2], [0, 2, 1]]
>>> t.prim.tolist()
[0, 0, 0, 0]
"""

from __future__ import annotations

import numpy as np

from workbench.errors import InputError
from workbench.stages.triangulate import Triangulation

#: Status codes shared with the Numba backend (see :func:`not_simple_error`).
OK, EDGES_INTERSECT, SPIKE, NO_EAR = 0, 1, 2, 3


def not_simple_error(polygon: int, code: int, a: int, b: int) -> InputError:
    """The error for polygon ``polygon``: ``a``, ``b`` are contour vertex numbers."""
    if code == EDGES_INTERSECT:
        why = f"the edges leaving contour vertices {a} and {b} intersect"
    elif code == SPIKE:
        why = f"its contour doubles back on itself at vertex {a}"
    else:
        why = "no ear can be cut"
    return InputError("polygons", f"polygon {polygon} is not simple: {why} "
                                  "(on the fixed-point grid; triangulation needs one simple contour)")


def orient(a, b, c) -> int:
    """Twice the signed area of triangle abc: > 0 when a -> b -> c turns left."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _in_box(a, b, r) -> bool:
    """r (collinear with ab) lies on the closed segment ab."""
    return min(a[0], b[0]) <= r[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= r[1] <= max(a[1], b[1])


def segments_meet(a, b, c, d) -> bool:
    """The closed segments ab and cd share at least one point."""
    d1, d2, d3, d4 = orient(c, d, a), orient(c, d, b), orient(a, b, c), orient(a, b, d)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    return ((d1 == 0 and _in_box(c, d, a)) or (d2 == 0 and _in_box(c, d, b))
            or (d3 == 0 and _in_box(a, b, c)) or (d4 == 0 and _in_box(a, b, d)))


def is_flat(pts) -> bool:
    """All vertices on one line (or one point): a zero-area, degenerate contour."""
    first = pts[0]
    other = next((p for p in pts if p != first), None)
    return other is None or all(orient(first, other, p) == 0 for p in pts)


def simplicity_violation(pts) -> tuple[int, int, int]:
    """``(code, a, b)``: why the contour is not simple, or ``(OK, -1, -1)``.

    Consecutive repeated vertices are dropped first (zero-length edges).
    """
    n = len(pts)
    u = [k for k in range(n) if pts[k] != pts[k - 1]]   # k - 1 wraps to n - 1 for k = 0
    m = len(u)
    for t in range(m):                                   # a vertex doubling back (spike)
        a, b, c = pts[u[t - 1]], pts[u[t]], pts[u[(t + 1) % m]]
        if orient(a, b, c) == 0 and (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) < 0:
            return SPIKE, u[t], -1
    for t in range(m):                                   # non-adjacent edges meeting
        for s in range(t + 2, m):
            if t == 0 and s == m - 1:
                continue                                 # adjacent through the wrap
            if segments_meet(pts[u[t]], pts[u[(t + 1) % m]], pts[u[s]], pts[u[(s + 1) % m]]):
                return EDGES_INTERSECT, u[t], u[s]
    return OK, -1, -1


def ear_clip(pts) -> tuple[list[tuple[int, int, int]], tuple[int, int, int]]:
    """Triangulate one contour given as a list of integer (x, y) tuples.

    Returns ``(triangles, status)``: triangles as local vertex numbers
    (counter-clockwise), status ``(code, a, b)`` as :func:`simplicity_violation`.
    """
    n = len(pts)
    if n < 3:
        return [], (OK, -1, -1)
    if not is_flat(pts):
        status = simplicity_violation(pts)
        if status[0] != OK:
            return [], status
    twice_area = sum(orient(pts[0], pts[k], pts[k + 1]) for k in range(1, n - 1))   # shoelace
    order = list(range(n)) if twice_area >= 0 else list(range(n - 1, -1, -1))
    P = [pts[k] for k in order]                      # counter-clockwise from here on
    nxt = [(k + 1) % n for k in range(n)]
    prv = [(k - 1) % n for k in range(n)]
    turn = [orient(P[prv[k]], P[k], P[nxt[k]]) for k in range(n)]

    def is_ear(k: int) -> bool:
        if turn[k] <= 0:
            return False
        a, b, c = P[prv[k]], P[k], P[nxt[k]]
        r = nxt[nxt[k]]
        while r != prv[k]:                            # every other remaining vertex
            if turn[r] <= 0 and orient(a, b, P[r]) >= 0 and orient(b, c, P[r]) >= 0 \
                    and orient(c, a, P[r]) >= 0:
                return False                          # a reflex vertex in the closed triangle
            r = nxt[r]
        return True

    flag = [is_ear(k) for k in range(n)]
    triangles = []
    m, cur = n, 0
    while m > 3:
        ear, k = -1, cur
        for _ in range(m):                            # the next flagged ear, re-verified
            if flag[k]:
                if is_ear(k):
                    ear = k
                    break
                flag[k] = False
            k = nxt[k]
        if ear < 0:                                   # refresh every flag once
            k = cur
            for _ in range(m):
                flag[k] = is_ear(k)
                if flag[k] and ear < 0:
                    ear = k
                k = nxt[k]
        if ear < 0:                                   # a zero-area ear
            k = cur
            for _ in range(m):
                if turn[k] == 0:
                    ear = k
                    break
                k = nxt[k]
        if ear < 0:
            return [], (NO_EAR, -1, -1)
        a, c = prv[ear], nxt[ear]
        triangles.append((order[a], order[ear], order[c]))
        nxt[a], prv[c] = c, a                         # cut the ear
        m -= 1
        turn[a] = orient(P[prv[a]], P[a], P[c])
        turn[c] = orient(P[a], P[c], P[nxt[c]])
        flag[a], flag[c] = is_ear(a), is_ear(c)
        cur = c
    a, c = prv[cur], nxt[cur]
    if orient(P[a], P[cur], P[c]) < 0:
        return [], (NO_EAR, -1, -1)
    triangles.append((order[a], order[cur], order[c]))
    return triangles, (OK, -1, -1)


class Reference:
    """Ear clipping in exact integer arithmetic (reference backend)."""

    def triangulate(self, polygons) -> Triangulation:
        """Triangulate every polygon; see the module docstring for the rules."""
        snapped = polygons.snapped().tolist()
        tris, prims = [], []
        for p in range(polygons.n_polygons):
            for c in polygons.contours_of(p):
                v0, v1 = int(polygons.contour_start[c]), int(polygons.contour_start[c + 1])
                local, (code, a, b) = ear_clip([tuple(q) for q in snapped[v0:v1]])
                if code != OK:
                    raise not_simple_error(p, code, a, b)
                tris += [(v0 + x, v0 + y, v0 + z) for x, y, z in local]
                prims += [p] * len(local)
        tri = np.array(tris, dtype=np.int64).reshape(-1, 3)
        return Triangulation(tri, np.array(prims, dtype=np.int64))
