"""Sutherland-Hodgman triangle clipping in homogeneous clip space (readable reference).

What it computes
----------------
Each triangle is clipped, as a polygon, against the six planes of the clip
volume -w <= x, y, z <= w (Angel & Shreiner 6.3), one plane after the
other (Sutherland & Hodgman 1974; textbook 6.5), before perspective
division, so a triangle crossing w = 0 (partly behind the eye) comes out
right.  A plane is the half-space ``d(v) = s w + sign c >= 0`` of one
coordinate c in {x, y, z}; for the clip volume s = 1, so the distances are
Blinn & Newell's boundary coordinates w + z, w - z, w + x, w - x, w + y,
w - y.  The guard-band variant (:mod:`.guard_band`) runs this same polygon
clipper with fewer, wider planes.

A triangle whose three vertices lie strictly outside one plane is rejected
at once (trivial reject; the clip would leave at most a rounding-level
sliver of it).  Otherwise, per plane, each polygon edge P -> Q
(cyclically, from the first vertex) emits

* P, if d(P) >= 0 (the half-space is *closed*: a vertex on the plane is kept);
* the intersection, if d(P) and d(Q) have *strictly* opposite signs.

So a vertex exactly on a plane is emitted once, as itself, and never again
as an intersection (no duplicate vertices from touching).  The
intersection is interpolated from the end A *nearer the plane* (the
smaller |d|; the inside end on a tie) towards the other end B:
``t = d(A) / (d(A) - d(B))``, in (0, 1/2], and ``V = A + t (B - A)`` for
every component, the position and the attributes alike (attributes
interpolated linearly in clip space with the position's parameter).  The
choice of end depends only on the edge, not on its direction, so two
triangles sharing an edge clip it to the same point, bit for bit (no
cracks); and V's rounding error is of the order of an ulp of |A| + |V - A|,
not of |B|: an edge from a point near the eye to a far one (|d| of 1e-17
against 1) gets a clipped vertex of the right tiny w, where interpolating
from the inside end rounds t to 1 and w to 0.  The clipped coordinate is
then set exactly onto the plane (c = -s w or s w, as the line clipper
does), so a vertex clipped by the near plane has depth exactly 0.

Conventions (decisions; docs/conventions.md "Clipping")
-------------------------------------------------------
* **Plane order**: near (w + z), far (w - z), left (w + x), right (w - x),
  bottom (w + y), top (w - y).  Near first: the guard-band variant clips
  the near plane first too, so both agree bit for bit on a triangle that
  only crosses the near plane.
* **Finishing**: every output vertex is clamped into the closed volume
  (w >= 0, then each coordinate into [-s w, s w]): a no-op for a vertex
  that passed every plane test, a rounding-level move for a clipped one
  (which rounding left an ulp outside an *earlier* plane).  So outputs are
  exactly inside, and clipping them again changes nothing.
* **Degenerate pieces**: consecutive equal vertices (equal x, y, z, w;
  cyclically) are merged into the first; a polygon left with fewer than 3
  vertices is dropped (a zero-area polygon of 3 or more distinct vertices is
  kept: it covers nothing).  An input triangle with two equal vertices is
  therefore dropped.
* **w = 0**: the six planes imply w >= 0, with w = 0 only at the apex
  (0, 0, 0, 0).  A polygon with a vertex at the apex lies in a plane
  through the eye, so it is edge-on: zero area after division.  Such a
  polygon is dropped, and so is one with a vertex of w < ``W_MIN`` =
  2**-1022 (float64's smallest normal number), so 1 / w is finite for every
  output vertex (the rasterizer refuses inv_w <= 0 and non-finite data).
* **Fan**: the polygon v0 .. v(n-1) becomes the triangles (v0, vk, vk+1),
  k = 1 .. n - 2, which keep the input's orientation; pieces come in input
  order and carry the input's ``source``.
* No NaN and no overflow: the stage limits coordinates to 2**500, the
  denominator d(A) - d(B) is never 0 and t lies in (0, 1/2], so every
  value is finite.
* **Precision**: a triangle whose coordinates span more than ~2**40 (a
  vertex at infinity, w = 0, next to w = 1e-45 or x = 1e-300 ...) can have
  its whole visible part within rounding distance of the eye or of a
  plane; no float clipper determines its visible area (the tests hold
  such inputs to the volume and w > 0 only; docs in tests/test_tri_clip.py).

Complexity: O(planes x vertices) per triangle (at most 9 vertices and 7
triangles in exact arithmetic: each plane adds at most one vertex to a
convex polygon), O(M) per batch; Python loops here, one triangle at a time.
The Numba backend performs the same float operations in the same order
and agrees bit for bit.

References
----------
I. E. Sutherland and G. W. Hodgman, "Reentrant polygon clipping", CACM
17(1), 1974.  J. F. Blinn and M. E. Newell, "Clipping using homogeneous
coordinates", SIGGRAPH 1978.  Angel & Shreiner, *Interactive Computer
Graphics*, 6.3 (the clip volume), 6.4-6.5 (line and polygon clipping).

Examples
--------
A triangle poking out of the right face (x = w) loses its tip: the
clipped quadrilateral is fanned into two triangles.

>>> from workbench.stages.tri_clip import ClipTriangles, GuardBand, clip
>>> t = ClipTriangles.from_arrays([[[0, 0, 0, 1], [3, 0, 0, 1], [0, 0.5, 0, 1]]])
>>> out = clip(Reference(), t, GuardBand(1, 1))
>>> out.n, out.source.tolist()
(2, [0, 0])
>>> out.xyzw[:, :, :2].tolist()  # (x, y) of each piece, w = 1
[[[0.0, 0.0], [1.0, 0.0], [1.0, 0.33333333333333337]], [[0.0, 0.0], [1.0, 0.33333333333333337], [0.0, 0.5]]]
"""

from __future__ import annotations

import numpy as np

from workbench.stages.tri_clip import ClipTriangles, GuardBand

#: Output vertices need w >= W_MIN (float64's smallest normal), so 1 / w is finite.
W_MIN = 2.0 ** -1022

#: The clip volume's planes in clipping order: (name, axis, sign, scale) for
#: d = scale * w + sign * coordinate[axis] >= 0.
FRUSTUM_PLANES = (
    ("near", 2, 1.0, 1.0),
    ("far", 2, -1.0, 1.0),
    ("left", 0, 1.0, 1.0),
    ("right", 0, -1.0, 1.0),
    ("bottom", 1, 1.0, 1.0),
    ("top", 1, -1.0, 1.0),
)


def plane_distance(v, plane) -> float:
    """The signed distance ``s w + sign c`` of vertex ``v`` (x, y, z, w, attrs...)
    from ``plane`` (>= 0 inside).  Its sign is exact for s = 1 (one IEEE
    addition); for a guard-band scale s the plane is the one the rounded
    product s w defines."""
    _, axis, sign, scale = plane
    return scale * v[3] + sign * v[axis]


def snap_onto(v, plane) -> None:
    """Set ``v``'s plane coordinate exactly onto ``plane``: c = -s w (sign +1) or s w."""
    _, axis, sign, scale = plane
    b = scale * v[3]
    v[axis] = -b if sign > 0.0 else b


def intersect(p, dp, q, dq, plane) -> list:
    """The point where edge p -> q crosses ``plane`` (dp, dq of strictly
    opposite signs), interpolated from the end A nearer the plane (smaller
    |d|; the inside end on a tie) towards the other end B, every component
    (position and attributes) with the same t = dA / (dA - dB) <= 1/2."""
    if abs(dp) < abs(dq) or (abs(dp) == abs(dq) and dp > 0.0):
        a, da, b, db = p, dp, q, dq
    else:
        a, da, b, db = q, dq, p, dp
    t = da / (da - db)
    v = [ai + t * (bi - ai) for ai, bi in zip(a, b)]
    snap_onto(v, plane)
    return v


def clip_polygon(polygon: list, plane) -> list:
    """One Sutherland-Hodgman pass: the part of ``polygon`` (a list of
    vertex lists) in the closed half-space of ``plane``.  Degenerate input:
    an empty polygon stays empty; a polygon wholly outside becomes empty."""
    d = [plane_distance(v, plane) for v in polygon]
    out = []
    n = len(polygon)
    for i in range(n):
        j = (i + 1) % n
        if d[i] >= 0.0:
            out.append(polygon[i])
        if (d[i] > 0.0 and d[j] < 0.0) or (d[i] < 0.0 and d[j] > 0.0):
            out.append(intersect(polygon[i], d[i], polygon[j], d[j], plane))
    return out


def clamp_into(v, planes) -> list:
    """``v`` with w >= 0 and each plane's coordinate clamped onto the plane
    where the vertex is outside it (a copy; inside vertices are returned as is)."""
    if v[3] >= 0.0 and all(plane_distance(v, p) >= 0.0 for p in planes):
        return v
    v = list(v)
    if v[3] < 0.0:
        v[3] = 0.0
    for p in planes:
        if plane_distance(v, p) < 0.0:
            snap_onto(v, p)
    return v


def finish(polygon: list, planes) -> list:
    """Clamp, merge consecutive equal positions (cyclically), and drop the
    polygon (return []) if fewer than 3 vertices remain or a vertex has
    w < W_MIN (the apex: an edge-on piece)."""
    polygon = [clamp_into(v, planes) for v in polygon]
    merged = []
    for v in polygon:
        if not merged or v[:4] != merged[-1][:4]:
            merged.append(v)
    while len(merged) > 1 and merged[-1][:4] == merged[0][:4]:
        merged.pop()
    if len(merged) < 3 or any(v[3] < W_MIN for v in merged):
        return []
    return merged


def clip_triangle(vertices: list, planes) -> list:
    """The finished clipped polygon of one triangle (three vertex lists)
    against ``planes`` in order; [] when nothing (or only a degenerate
    piece) is left."""
    polygon = vertices
    for plane in planes:
        polygon = clip_polygon(polygon, plane)
        if not polygon:
            return []
    return finish(polygon, planes)


def outside_one_plane(vertices: list, planes) -> bool:
    """Trivial reject: all three vertices strictly outside one of ``planes``."""
    return any(all(plane_distance(v, p) < 0.0 for v in vertices) for p in planes)


def clip_batch(tris: ClipTriangles, planes, reject_planes=()) -> ClipTriangles:
    """Clip every triangle against ``planes`` (after trivially rejecting those
    wholly outside one of ``reject_planes``) and fan the pieces from their
    first vertex, in input order.  An empty batch gives an empty result."""
    k = tris.n_attrs
    xyzw, attrs, src = [], [], []
    rows = np.concatenate([tris.xyzw, tris.attrs], axis=2).tolist()
    for i, tri in enumerate(rows):
        if outside_one_plane(tri, reject_planes):
            continue
        polygon = clip_triangle(tri, planes)
        for j in range(1, len(polygon) - 1):
            piece = (polygon[0], polygon[j], polygon[j + 1])
            xyzw.append([v[:4] for v in piece])
            attrs.append([v[4:] for v in piece])
            src.append(int(tris.source[i]))
    if not src:
        return ClipTriangles.empty(k)
    return ClipTriangles(np.array(xyzw, dtype=np.float64).reshape(len(src), 3, 4),
                         np.array(attrs, dtype=np.float64).reshape(len(src), 3, k),
                         np.array(src, dtype=np.int64))


class Reference:
    """Sutherland-Hodgman against the six planes, one triangle at a time in Python."""

    def clip(self, tris: ClipTriangles, guard: GuardBand) -> ClipTriangles:
        """Clip a validated batch to the clip volume (``guard`` is ignored)."""
        return clip_batch(tris, FRUSTUM_PLANES, reject_planes=FRUSTUM_PLANES)
