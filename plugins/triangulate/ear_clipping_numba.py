"""Ear clipping: the Numba backend (Angel & Shreiner 2.4.4; Meisters 1975).

The algorithm of :mod:`workbench_plugins.triangulate.ear_clipping`, step for
step (the same exact integer tests on ``Polygons.snapped()``, the same
search order, the same zero-area fallback), in one kernel that loops over
the whole batch, so both backends return identical triangles and raise the
same errors.

Integers: snapped coordinates are at most 2**30 in magnitude, so each
coordinate difference fits in 31 bits and each ``orient`` (a difference of
two products) is exact in int64: its true value, twice a triangle's area
inside the polygon's bounding box, fits, and int64 arithmetic wraps
modulo 2**64, so intermediate overflow cannot change it.  The shoelace sum
is exact unless a polygon fills its whole (+-2**22 pixel) bounding box.

Output size is known in advance (n - 2 triangles per contour of n >= 3
vertices), so one pass fills preallocated arrays; a polygon that is not
simple stops the kernel with a status that becomes the same
``InputError`` as the reference's.

Complexity: O(n^2) per polygon (as the reference), O(max n) scratch memory.
Degenerate input: as the reference.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.triangulate import Triangulation

from .ear_clipping import EDGES_INTERSECT, NO_EAR, OK, SPIKE, not_simple_error


@numba.njit(cache=True, nogil=True, inline="always")
def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


_INT64_MIN = np.iinfo(np.int64).min


@numba.njit(cache=True, nogil=True)
def _extreme_turn(x, y, n):
    """The orientation sign of a simple contour from its lowest-leftmost vertex.

    Twice a simple polygon's area lies in [-2**63, 2**63] (it is at most twice
    its bounding box, whose sides are at most 2**31 fixed-point units), so the
    int64 shoelace sum, exact modulo 2**64, is ambiguous only when it wraps to
    -2**63: the polygon is then its whole bounding box at the coordinate limit.
    The turn at the lowest-leftmost vertex (neighbours that repeat it skipped)
    has the polygon's orientation.  Returns +1 or -1."""
    m = 0
    for k in range(1, n):
        if y[k] < y[m] or (y[k] == y[m] and x[k] < x[m]):
            m = k
    a = (m - 1) % n
    while a != m and x[a] == x[m] and y[a] == y[m]:
        a = (a - 1) % n
    b = (m + 1) % n
    while b != m and x[b] == x[m] and y[b] == y[m]:
        b = (b + 1) % n
    t = _orient(x[a], y[a], x[m], y[m], x[b], y[b])
    return 1 if t >= 0 else -1


@numba.njit(cache=True, nogil=True, inline="always")
def _in_box(ax, ay, bx, by, rx, ry):
    return min(ax, bx) <= rx <= max(ax, bx) and min(ay, by) <= ry <= max(ay, by)


@numba.njit(cache=True, nogil=True)
def _segments_meet(ax, ay, bx, by, cx, cy, dx, dy):
    d1 = _orient(cx, cy, dx, dy, ax, ay)
    d2 = _orient(cx, cy, dx, dy, bx, by)
    d3 = _orient(ax, ay, bx, by, cx, cy)
    d4 = _orient(ax, ay, bx, by, dx, dy)
    if ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)) and ((d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)):
        return True
    return ((d1 == 0 and _in_box(cx, cy, dx, dy, ax, ay)) or (d2 == 0 and _in_box(cx, cy, dx, dy, bx, by))
            or (d3 == 0 and _in_box(ax, ay, bx, by, cx, cy)) or (d4 == 0 and _in_box(ax, ay, bx, by, dx, dy)))


@numba.njit(cache=True, nogil=True)
def _is_flat(x, y, n):
    k = 1
    while k < n and x[k] == x[0] and y[k] == y[0]:
        k += 1
    if k == n:
        return True
    for r in range(n):
        if _orient(x[0], y[0], x[k], y[k], x[r], y[r]) != 0:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def _simplicity(x, y, n, u, out):
    """out[:] = (code, a, b) as the reference's simplicity_violation."""
    m = 0
    for k in range(n):
        km = k - 1 if k > 0 else n - 1
        if x[k] != x[km] or y[k] != y[km]:
            u[m] = k
            m += 1
    for t in range(m):
        a = u[t - 1] if t > 0 else u[m - 1]
        b = u[t]
        c = u[(t + 1) % m]
        if _orient(x[a], y[a], x[b], y[b], x[c], y[c]) == 0 and \
                (x[b] - x[a]) * (x[c] - x[b]) + (y[b] - y[a]) * (y[c] - y[b]) < 0:
            out[0], out[1], out[2] = SPIKE, b, -1
            return
    for t in range(m):
        a0 = u[t]
        a1 = u[(t + 1) % m]
        for s in range(t + 2, m):
            if t == 0 and s == m - 1:
                continue
            b0 = u[s]
            b1 = u[(s + 1) % m]
            # bounding boxes apart: the closed segments cannot meet (a shortcut only)
            if max(x[a0], x[a1]) < min(x[b0], x[b1]) or max(x[b0], x[b1]) < min(x[a0], x[a1]) or \
                    max(y[a0], y[a1]) < min(y[b0], y[b1]) or max(y[b0], y[b1]) < min(y[a0], y[a1]):
                continue
            if _segments_meet(x[a0], y[a0], x[a1], y[a1], x[b0], y[b0], x[b1], y[b1]):
                out[0], out[1], out[2] = EDGES_INTERSECT, a0, b0
                return
    out[0], out[1], out[2] = OK, -1, -1


@numba.njit(cache=True, nogil=True)
def _is_ear(k, X, Y, prv, nxt, turn):
    if turn[k] <= 0:
        return False
    a = prv[k]
    c = nxt[k]
    ax, ay, bx, by, cx, cy = X[a], Y[a], X[k], Y[k], X[c], Y[c]
    r = nxt[c]
    while r != a:
        if turn[r] <= 0:
            rx, ry = X[r], Y[r]
            if _orient(ax, ay, bx, by, rx, ry) >= 0 and _orient(bx, by, cx, cy, rx, ry) >= 0 \
                    and _orient(cx, cy, ax, ay, rx, ry) >= 0:
                return False
        r = nxt[r]
    return True


@numba.njit(cache=True, nogil=True)
def ear_clip_kernel(xy, contour_start, polygon_start, tri_start, tri, prim, status):
    """Triangulate every polygon into tri[tri_start[c]:...]; on a non-simple
    polygon p, status = (p, code, a, b) and return."""
    n_max = 3
    for c in range(contour_start.shape[0] - 1):
        n_max = max(n_max, contour_start[c + 1] - contour_start[c])
    x = np.empty(n_max, np.int64)
    y = np.empty(n_max, np.int64)
    X = np.empty(n_max, np.int64)
    Y = np.empty(n_max, np.int64)
    order = np.empty(n_max, np.int64)
    prv = np.empty(n_max, np.int64)
    nxt = np.empty(n_max, np.int64)
    turn = np.empty(n_max, np.int64)
    flag = np.empty(n_max, np.bool_)
    u = np.empty(n_max, np.int64)
    why = np.empty(3, np.int64)
    for p in range(polygon_start.shape[0] - 1):
        for c in range(polygon_start[p], polygon_start[p + 1]):
            v0 = contour_start[c]
            n = contour_start[c + 1] - v0
            if n < 3:
                continue
            for k in range(n):
                x[k] = xy[v0 + k, 0]
                y[k] = xy[v0 + k, 1]
            if not _is_flat(x, y, n):
                _simplicity(x, y, n, u, why)
                if why[0] != OK:
                    status[0], status[1], status[2], status[3] = p, why[0], why[1], why[2]
                    return
            twice_area = 0
            for k in range(1, n - 1):
                twice_area += _orient(x[0], y[0], x[k], y[k], x[k + 1], y[k + 1])
            if twice_area == _INT64_MIN:
                twice_area = _extreme_turn(x, y, n)
            for k in range(n):
                order[k] = k if twice_area >= 0 else n - 1 - k
                X[k] = x[order[k]]
                Y[k] = y[order[k]]
                nxt[k] = (k + 1) % n
                prv[k] = (k - 1) % n
            for k in range(n):
                turn[k] = _orient(X[prv[k]], Y[prv[k]], X[k], Y[k], X[nxt[k]], Y[nxt[k]])
            for k in range(n):
                flag[k] = _is_ear(k, X, Y, prv, nxt, turn)
            out = tri_start[c]
            m = n
            cur = 0
            while m > 3:
                ear = -1
                k = cur
                for _ in range(m):
                    if flag[k]:
                        if _is_ear(k, X, Y, prv, nxt, turn):
                            ear = k
                            break
                        flag[k] = False
                    k = nxt[k]
                if ear < 0:
                    k = cur
                    for _ in range(m):
                        flag[k] = _is_ear(k, X, Y, prv, nxt, turn)
                        if flag[k] and ear < 0:
                            ear = k
                        k = nxt[k]
                if ear < 0:
                    k = cur
                    for _ in range(m):
                        if turn[k] == 0:
                            ear = k
                            break
                        k = nxt[k]
                if ear < 0:
                    status[0], status[1], status[2], status[3] = p, NO_EAR, -1, -1
                    return
                a = prv[ear]
                b = nxt[ear]
                tri[out, 0] = v0 + order[a]
                tri[out, 1] = v0 + order[ear]
                tri[out, 2] = v0 + order[b]
                prim[out] = p
                out += 1
                nxt[a] = b
                prv[b] = a
                m -= 1
                turn[a] = _orient(X[prv[a]], Y[prv[a]], X[a], Y[a], X[b], Y[b])
                turn[b] = _orient(X[a], Y[a], X[b], Y[b], X[nxt[b]], Y[nxt[b]])
                flag[a] = _is_ear(a, X, Y, prv, nxt, turn)
                flag[b] = _is_ear(b, X, Y, prv, nxt, turn)
                cur = b
            a = prv[cur]
            b = nxt[cur]
            if _orient(X[a], Y[a], X[cur], Y[cur], X[b], Y[b]) < 0:
                status[0], status[1], status[2], status[3] = p, NO_EAR, -1, -1
                return
            tri[out, 0] = v0 + order[a]
            tri[out, 1] = v0 + order[cur]
            tri[out, 2] = v0 + order[b]
            prim[out] = p


class Numba:
    """Ear clipping in exact int64 arithmetic (Numba backend)."""

    def triangulate(self, polygons) -> Triangulation:
        """Triangulate every polygon; see the reference module for the rules."""
        cs = polygons.contour_start
        counts = np.maximum(np.diff(cs) - 2, 0)
        tri_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        total = int(tri_start[-1])
        tri = np.empty((total, 3), dtype=np.int64)
        prim = np.empty(total, dtype=np.int64)
        status = np.full(4, -1, dtype=np.int64)
        status[1] = OK
        ear_clip_kernel(polygons.snapped(), cs, polygons.polygon_start, tri_start, tri, prim, status)
        if status[1] != OK:
            raise not_simple_error(int(status[0]), int(status[1]), int(status[2]), int(status[3]))
        return Triangulation(tri, prim)
