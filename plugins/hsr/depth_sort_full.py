"""Depth sort with the textbook's tests and polygon splitting (Newell-Newell-Sancha), reference.

What it computes
----------------
A back-to-front painting order of the triangles, splitting triangles where
no order exists (cyclic overlap, penetration), then painting in that order
with no depth test (:func:`workbench.stages.raster.resolve`, ``depth=None``).
The steps are those of Angel & Shreiner 6.11 (depth sort) and Newell,
Newell and Sancha (1972):

1. Sort by farthest depth ``z_far`` (descending; ties: later input first,
   as in :mod:`.depth_sort`).  The candidate P is the farthest triangle
   still unpainted (or the one a swap made the candidate).
2. Against every unpainted Q whose z-extent overlaps P's (``Q.z_far >
   P.z_near``), P may be painted before Q iff one of the increasingly
   expensive tests holds:

   (1) the x-extents are disjoint; (2) the y-extents are disjoint;
   (3) P is entirely on the far side of Q's plane; (4) Q is entirely on
   the near side of P's plane; (5) the projections are disjoint (an exact
   separating-axis test in integers on the snapped vertices).

   Coplanar P and Q (each within the other's plane) are ordered by input
   position instead, the earlier painted last, as the z-buffer breaks ties.
3. If every Q passes, P is painted (appended to the order).  If some Q
   fails all tests and Q is behind P by the reversed tests (Q entirely on
   the far side of P's plane, or P entirely on the near side of Q's), Q
   becomes the candidate and is *marked* (pushed on the chain of waiting
   candidates).
4. **Splitting.**  If neither is behind the other (they penetrate, or each
   straddles the other's plane), P is split by Q's plane -- along their
   line of intersection when they penetrate.  If Q is already marked (a
   cycle: the second swap of Q), the triangle of the pair that straddles
   the other's plane is split by it; when neither does, any member of the
   cycle that straddles another member's plane is.  A polygon set without
   any such straddling has a valid order (a BSP tree of it needs no
   splits), so a true cycle always has one.  After a split the marks are
   cleared and sorting resumes.

Planes and sides
----------------
Everything happens in window space: the projective map from eye space
(w > 0) preserves planes, sidedness and depth order, so the ordering is
the eye-space one.  A triangle's plane passes through its snapped vertices
``(X/256, Y/256, z)`` (the plane the rasterizer interpolates); its normal
``n = (q1 - q0) x (q2 - q0)`` is oriented with ``n_z > 0`` (away from the
viewer), so a point v lies on the far side iff ``n . (v - q0) > 0``.  A
value within ``1e-12`` of the largest sum of the magnitudes of the three
terms over the triangle's vertices (rounding is ~1e-16 of it) counts as
*on* the plane, which satisfies both sides.  A split whose cut point
rounds onto a vertex is replanned with that vertex on the plane, so every
split makes progress.

Pieces
------
A split cuts a triangle into a triangle and a quadrilateral (fanned into
two triangles), or into two triangles when the plane passes through a
vertex.  A new vertex on the edge a -> b at ``t = d_a / (d_a - d_b)`` is
``a + t (b - a)`` in (x, y, z) -- depth is affine along an edge in window
space -- and its screen barycentrics relative to the original triangle
are interpolated the same way.  A piece is a new row with the parent's
``source``; its vertices' ``inv_w`` are screen-linear
(``sum b_k inv_w_k``) and their attributes perspective-correct
(``sum b_k inv_w_k a_k / sum b_k inv_w_k``), so shading a piece equals
shading its parent; original vertices are copied unchanged.  New vertices
are snapped by the rasterizer like any other, so a piece's edges may move
by up to 1/512 pixel: only pixel centres that close to a split line can be
covered differently from the parent.  Pieces of one triangle never overlap.

Limits
------
Where two non-coplanar triangles are nearest at *exactly* the same depth at
a pixel centre (one touches the other's plane there, or their line of
intersection passes through the centre), the later-painted one shows; the
z-buffer's rule (the earlier primitive) cannot be honoured by any painting
order there.  Fragments exactly on the far plane (z = 1) are painted
(there is no depth test).  Both are measured as error against the exact
reference; on random scenes they are rare (tested with hypothesis).

Termination
-----------
Each step paints a triangle, pushes an unmarked one (at most the batch
size in a row), or splits.  Splits are bounded by ``max_splits`` (default
``8 M + 64``); beyond it a cycle is broken by painting the candidate as
it is, counted in ``last_stats["fallbacks"]``.  ``last_stats`` also gives
``splits`` and ``pieces`` of the last call.

Degenerate input: an empty batch gives an empty visibility; zero-area
triangles (on the snapped grid) paint nothing and are put first.

Complexity: O((M + s)^2) pair tests in the worst case for M triangles and
s splits (every candidate against every overlapping one, with rescans
after swaps); near O(M log M) when z-extents of overlapping triangles
rarely overlap.  Reference speed: the tests run in Python per pair after a
vectorised extent filter.

References: Newell, Newell and Sancha, *A solution to the hidden surface
problem*, Proc. ACM National Conference 1972; Angel & Shreiner 6.11 (depth
sort); Foley, van Dam, Feiner and Hughes, *Computer Graphics: Principles
and Practice*, 2nd ed., 15.5.1 (the tests, marking, splitting).

Examples
--------
Two triangles piercing each other along x = 4 (each nearer on one side):
the simple sort shows one of them in the whole overlap, the full one
splits along the intersection and equals the exact reference.

>>> from workbench.exact.visibility import ExactRaster, exact_visible, visible_source
>>> from workbench.stages.hsr import visible
>>> from workbench.stages.raster import Scissor, WindowTriangles
>>> t = WindowTriangles.from_arrays([[[0, 0], [8, 0], [8, 4]], [[0, 0], [8, 0], [0, 4]]],
...                                 z=[[0.2, 0.8, 0.8], [0.8, 0.2, 0.8]])
>>> impl = DepthSortFull()
>>> vis, shown = visible(impl, t, ExactRaster(), Scissor(0, 0, 8, 4), 8, 4)
>>> impl.last_stats
{'triangles': 2, 'pieces': 4, 'splits': 1, 'fallbacks': 0}
>>> visible_source(vis, shown)[::-1]
array([[ 1, -1, -1, -1, -1, -1, -1,  0],
       [ 1,  1,  1, -1, -1,  0,  0,  0],
       [ 1,  1,  1,  0,  1,  0,  0,  0],
       [ 1,  0,  0,  0,  1,  1,  1,  0]])
>>> bool((visible_source(vis, shown) == exact_visible(t, None, 8, 4)).all())
True
"""

from __future__ import annotations

import bisect

import numpy as np

from workbench.stages import raster as raster_stage
from workbench.stages.raster import SUBPIXEL_SCALE, DepthTest, Scissor, Visibility, WindowTriangles

from ._common import check_frame

#: Relative tolerance of the side-of-plane tests (see "Planes and sides").
SIDE_TOLERANCE = 1e-12


class _Pieces:
    """The growing set of triangles (originals and pieces), struct of arrays."""

    def __init__(self, tris: WindowTriangles):
        m = tris.n
        s = tris.snapped()
        self.snapped = [s[k] for k in range(m)]                       # int64 (3, 2), for 2D tests
        xyz = np.concatenate([s / SUBPIXEL_SCALE, tris.z[:, :, None]], axis=2)
        self.xyz = [xyz[k] for k in range(m)]                          # float (3, 3), for plane tests
        self.root = list(range(m))
        self.bary = [np.eye(3) for _ in range(m)]                      # screen weights w.r.t. the root
        self.orig = [np.arange(3) for _ in range(m)]                   # root vertex index, -1 if new
        self.plane = [_plane(xyz[k]) for k in range(m)]                # root plane: (n, q0)
        self.ext = np.zeros((max(m, 1) * 2, 6))                       # xmin, xmax, ymin, ymax, zmin, zmax
        for k in range(m):
            self._set_ext(k)

    def _set_ext(self, k: int) -> None:
        if k >= self.ext.shape[0]:
            self.ext = np.concatenate([self.ext, np.zeros_like(self.ext)])
        s, z = self.snapped[k], self.xyz[k][:, 2]
        self.ext[k] = (s[:, 0].min(), s[:, 0].max(), s[:, 1].min(), s[:, 1].max(), z.min(), z.max())

    def add(self, parent: int, xyz, bary, orig) -> int:
        k = len(self.root)
        self.xyz.append(np.array(xyz))
        self.snapped.append(np.rint(self.xyz[k][:, :2] * SUBPIXEL_SCALE).astype(np.int64))
        self.root.append(self.root[parent])
        self.bary.append(np.array(bary))
        self.orig.append(np.array(orig))
        self.plane.append(self.plane[parent])
        self._set_ext(k)
        return k

    def area2(self, k: int) -> int:
        p = self.snapped[k].tolist()
        return (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0])


def _plane(xyz: np.ndarray):
    """Normal (oriented away from the viewer, n_z >= 0) and a point of the plane through 3 points."""
    u, v = xyz[1] - xyz[0], xyz[2] - xyz[0]
    n = np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])
    return (-n if n[2] < 0 else n), xyz[0]


def _sides(xyz: np.ndarray, plane) -> tuple[np.ndarray, list[int]]:
    """Signed values n . (v - q0) of the three points and their sides: +1 far, -1 near, 0 on
    (within SIDE_TOLERANCE of the largest sum of term magnitudes over the three points:
    the rounding scale of the computation, at the size of the triangle tested)."""
    n, q0 = plane
    terms = n * (xyz - q0)                                   # (3 points, 3 terms), summed left to right
    d = (terms[:, 0] + terms[:, 1]) + terms[:, 2]
    a = np.abs(terms)
    mag = (a[:, 0] + a[:, 1]) + a[:, 2]
    tol = SIDE_TOLERANCE * max(mag[0], mag[1], mag[2])
    return d, [1 if d[k] > tol else (-1 if d[k] < -tol else 0) for k in range(3)]


def _separated(a: np.ndarray, b: np.ndarray) -> bool:
    """Test (5): do the snapped triangles' interiors not overlap?  Exact (Python ints):
    some edge of one, oriented counter-clockwise, has the other entirely on its outside."""
    for p, q in ((a.tolist(), b.tolist()), (b.tolist(), a.tolist())):
        ccw = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]) > 0
        for k in range(3):
            u, v = (p[k], p[(k + 1) % 3]) if ccw else (p[(k + 1) % 3], p[k])
            if all((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]) <= 0 for w in q):
                return True
    return False


def _split(pcs: _Pieces, k: int, plane) -> list[int] | None:
    """Split piece k by ``plane``: the new pieces' ids, or None when k does not straddle it.

    A cut point that rounds onto an end of its edge makes no progress: that
    vertex is then taken as on the plane and the cut planned again (at most
    three times), so every split strictly separates the two sides."""
    d, side = _sides(pcs.xyz[k], plane)
    xyz, bary, orig = pcs.xyz[k], pcs.bary[k], pcs.orig[k]

    def cut(a: int, b: int):  # the point of edge a -> b on the plane
        t = d[a] / (d[a] - d[b])
        return xyz[a] + t * (xyz[b] - xyz[a]), bary[a] + t * (bary[b] - bary[a])

    def same(p, q) -> bool:
        return bool(np.array_equal(p, q))

    while True:
        if not (1 in side and -1 in side):
            return None
        if 0 in side:  # through vertex a: two triangles
            a = side.index(0)
            b, c = (a + 1) % 3, (a + 2) % 3
            m, bm = cut(b, c)
            if same(m, xyz[b]) or same(m, xyz[c]):
                side[b if same(m, xyz[b]) else c] = 0
                continue
            parts = [([xyz[a], xyz[b], m], [bary[a], bary[b], bm], [orig[a], orig[b], -1]),
                     ([xyz[a], m, xyz[c]], [bary[a], bm, bary[c]], [orig[a], -1, orig[c]])]
        else:  # vertex a alone on its side: a triangle and a quadrilateral (fanned)
            a = next(v for v in range(3) if side.count(side[v]) == 1)
            b, c = (a + 1) % 3, (a + 2) % 3
            mb, bb = cut(a, b)
            mc, bc = cut(a, c)
            stuck = [v for v, pt in ((a, mb), (b, mb), (a, mc), (c, mc)) if same(pt, xyz[v])]
            if stuck:
                side[stuck[0]] = 0
                continue
            parts = [([xyz[a], mb, mc], [bary[a], bb, bc], [orig[a], -1, -1]),
                     ([mb, xyz[b], xyz[c]], [bb, bary[b], bary[c]], [-1, orig[b], orig[c]]),
                     ([mb, xyz[c], mc], [bb, bary[c], bc], [-1, orig[c], -1])]
        return [pcs.add(k, *p) for p in parts]


class _Order:
    """The unpainted triangles, sorted back to front by (−z_far, −root, id)."""

    def __init__(self, pcs: _Pieces, ids):
        self.pcs = pcs
        self.items = sorted(self.key(k) for k in ids)

    def key(self, k: int):
        return (-self.pcs.ext[k, 5], -self.pcs.root[k], k)

    def insert(self, k: int) -> None:
        bisect.insort(self.items, self.key(k))

    def remove(self, k: int) -> None:
        del self.items[bisect.bisect_left(self.items, self.key(k))]

    def overlapping_depth(self, k: int) -> list[int]:
        """Unpainted triangles (other than k) with z_far > k's z_near: a prefix of the order."""
        end = bisect.bisect_left(self.items, (-self.pcs.ext[k, 4],))
        return [it[2] for it in self.items[:end] if it[2] != k]


def order_back_to_front(tris: WindowTriangles, max_splits: int | None = None):
    """The Newell-Newell-Sancha order: (pieces store, painting order of piece ids, stats)."""
    pcs = _Pieces(tris)
    max_splits = 8 * tris.n + 64 if max_splits is None else int(max_splits)
    painted = [k for k in range(tris.n) if pcs.area2(k) == 0]   # cover nothing: paint first
    order = _Order(pcs, [k for k in range(tris.n) if pcs.area2(k) != 0])
    chain: list[int] = []                                       # marked (swapped) candidates
    splits = fallbacks = 0

    def may_obscure(p: int, q: int):
        """None if P may be painted before Q, else whether Q is behind P (reversed tests)."""
        ep, eq = pcs.ext[p], pcs.ext[q]
        if eq[0] >= ep[1] or ep[0] >= eq[1]:                   # (1) x-extents disjoint
            return None
        if eq[2] >= ep[3] or ep[2] >= eq[3]:                   # (2) y-extents disjoint
            return None
        _, p_vs_q = _sides(pcs.xyz[p], pcs.plane[q])
        _, q_vs_p = _sides(pcs.xyz[q], pcs.plane[p])
        if not any(p_vs_q) and not any(q_vs_p):                # coplanar: the earlier on top
            if pcs.root[p] > pcs.root[q] or _separated(pcs.snapped[p], pcs.snapped[q]):
                return None
            return True
        if min(p_vs_q) >= 0:                                   # (3) P beyond Q's plane
            return None
        if max(q_vs_p) <= 0:                                   # (4) Q in front of P's plane
            return None
        if _separated(pcs.snapped[p], pcs.snapped[q]):         # (5) projections disjoint
            return None
        return min(q_vs_p) >= 0 or max(p_vs_q) <= 0            # (3'), (4'): Q behind P

    def split_one(p: int, q: int) -> bool:
        """Split P by Q's plane, or Q by P's, or two members of the cycle; False if none straddles."""
        candidates = [(p, q), (q, p)]
        if q in chain:
            cycle = chain[chain.index(q):] + ([p] if p not in chain else [])
            candidates += [(a, b) for a in cycle for b in cycle if a != b]
        for victim, cutter in candidates:
            if pcs.root[victim] == pcs.root[cutter]:
                continue
            pieces = _split(pcs, victim, pcs.plane[cutter])
            if pieces is not None:
                order.remove(victim)
                for k in pieces:
                    if pcs.area2(k) == 0:
                        painted.append(k)                       # a sliver: covers nothing
                    else:
                        order.insert(k)
                return True
        return False

    while order.items:
        p = chain[-1] if chain else order.items[0][2]
        ids = order.overlapping_depth(p)
        if ids:  # vectorised pre-filter: tests (1) and (2) on the extents
            e, ep = pcs.ext[ids], pcs.ext[p]
            hit = ~((e[:, 0] >= ep[1]) | (ep[0] >= e[:, 1]) | (e[:, 2] >= ep[3]) | (ep[2] >= e[:, 3]))
            ids = [k for k, h in zip(ids, hit.tolist()) if h and pcs.root[k] != pcs.root[p]]
        blocker = behind = None
        for q in ids:
            behind = may_obscure(p, q)
            if behind is not None:
                blocker = q
                break
        if blocker is None:                                     # P obscures nothing left: paint it
            painted.append(p)
            order.remove(p)
            if chain:
                chain.pop()
            continue
        if behind and blocker not in chain:                     # swap: Q is painted first; mark it
            if not chain:
                chain.append(p)
            chain.append(blocker)
            continue
        if splits < max_splits and split_one(p, blocker):      # penetration or a cycle
            splits += 1
            chain.clear()
            continue
        fallbacks += 1                                          # no split possible: paint P as it is
        painted.append(p)
        order.remove(p)
        if chain:
            chain.pop()
    stats = {"triangles": tris.n, "pieces": len(painted), "splits": splits, "fallbacks": fallbacks}
    return pcs, painted, stats


def assemble(tris: WindowTriangles, root, orig, bary, xyz) -> WindowTriangles:
    """The painted pieces as a batch, given per piece its root triangle (n,), root vertex
    indices (n, 3; -1 for new vertices), screen weights w.r.t. the root (n, 3, 3) and
    vertices (n, 3, 3): original vertices copied, new ones interpolated from the root."""
    n = root.shape[0]
    inv_w_root = tris.inv_w[root]                                  # (n, 3)
    # per new vertex: screen-linear 1/w, perspective-correct attributes
    inv_w = np.einsum("nvk,nk->nv", bary, inv_w_root)
    pw = bary * inv_w_root[:, None, :]
    attrs = np.einsum("nvk,nka->nva", pw, tris.attrs[root]) / pw.sum(axis=2)[:, :, None]
    xy, z = xyz[:, :, :2].copy(), xyz[:, :, 2].copy()
    old = orig >= 0
    rr = np.broadcast_to(root[:, None], orig.shape)
    xy[old] = tris.xy[rr[old], orig[old]]
    z[old] = tris.z[rr[old], orig[old]]
    inv_w[old] = tris.inv_w[rr[old], orig[old]]
    attrs[old] = tris.attrs[rr[old], orig[old]]
    return WindowTriangles(xy.reshape(n, 3, 2), z.reshape(n, 3), inv_w.reshape(n, 3), tris.source[root],
                           attrs.reshape(n, 3, tris.n_attrs))


class DepthSortFull:
    """Newell-Newell-Sancha depth sort: the textbook's tests, swaps, marks and splitting."""

    needs_depth_buffer = False

    def __init__(self, max_splits: int | None = None):
        self.max_splits = max_splits
        self.last_stats: dict = {}

    def order(self, tris: WindowTriangles) -> WindowTriangles:
        """The painting order as a batch (split triangles replaced by their pieces)."""
        pcs, painted, self.last_stats = order_back_to_front(tris, self.max_splits)
        n = len(painted)
        return assemble(tris, np.array([pcs.root[k] for k in painted], np.int64).reshape(n),
                        np.array([pcs.orig[k] for k in painted], np.int64).reshape(n, 3),
                        np.array([pcs.bary[k] for k in painted], np.float64).reshape(n, 3, 3),
                        np.array([pcs.xyz[k] for k in painted], np.float64).reshape(n, 3, 3))

    def visible(self, tris: WindowTriangles, raster, scissor: Scissor, width: int, height: int,
                depth: DepthTest) -> tuple[Visibility, WindowTriangles]:
        check_frame(scissor, width, height)
        ordered = self.order(tris)
        return raster_stage.resolve(raster, ordered, scissor, width, height, None), ordered
