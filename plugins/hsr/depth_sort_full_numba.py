"""Depth sort with the textbook's tests and splitting (Newell-Newell-Sancha), Numba backend.

The reference's algorithm (:mod:`.depth_sort_full`: sort by farthest z,
the five tests, swaps with marks, splitting by planes for penetration and
cycles, the same split bound and fallback) in one Numba kernel over struct
of arrays, operation for operation the same floating-point arithmetic, so
the painted batch -- order, pieces, their vertices -- is bit-identical to
the reference's (tested), and so is the visibility.  Then painting (last
write wins) by the kernel of :mod:`.depth_sort_numba` or the raster
stage's fused ``resolve(..., None)``.

Layout: pieces are rows of preallocated arrays (snapped vertices, window
vertices, root triangle, screen weights w.r.t. the root, root vertex
indices, extents); the unpainted rows are an id array kept sorted by
(-z_far, -root, id), descending so the farthest is last (painting removes
from the end), with binary-search insertion; the marks are a chain
array.  Two-pass allocation: when the rows run out the kernel stops and
is rerun with twice the capacity (the result is deterministic).

Degenerate input, termination bound and ``last_stats``: as the reference.
Complexity: O((M + s)^2) pair tests worst case, O(M + s) memory.
References: Newell, Newell and Sancha 1972; Angel & Shreiner 6.11; Foley
et al. 15.5.1.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.raster import SUBPIXEL_SCALE, DepthTest, Scissor, Visibility, WindowTriangles

from ._common import check_frame
from .depth_sort_full import SIDE_TOLERANCE, DepthSortFull, assemble
from .depth_sort_numba import paint


@numba.njit(cache=True, nogil=True)
def _area2(S, k):
    return ((S[k, 1, 0] - S[k, 0, 0]) * (S[k, 2, 1] - S[k, 0, 1])
            - (S[k, 1, 1] - S[k, 0, 1]) * (S[k, 2, 0] - S[k, 0, 0]))


@numba.njit(cache=True, nogil=True)
def _set_ext(S, X, E, k):
    E[k, 0] = min(S[k, 0, 0], min(S[k, 1, 0], S[k, 2, 0]))
    E[k, 1] = max(S[k, 0, 0], max(S[k, 1, 0], S[k, 2, 0]))
    E[k, 2] = min(S[k, 0, 1], min(S[k, 1, 1], S[k, 2, 1]))
    E[k, 3] = max(S[k, 0, 1], max(S[k, 1, 1], S[k, 2, 1]))
    E[k, 4] = min(X[k, 0, 2], min(X[k, 1, 2], X[k, 2, 2]))
    E[k, 5] = max(X[k, 0, 2], max(X[k, 1, 2], X[k, 2, 2]))


@numba.njit(cache=True, nogil=True)
def _sides(X, k, N, Q0, r, d, side):
    """n . (v - q0) of piece k's vertices against root r's plane, and their sides
    (tolerance: SIDE_TOLERANCE times the largest sum of term magnitudes)."""
    big = 0.0
    for v in range(3):
        t0 = N[r, 0] * (X[k, v, 0] - Q0[r, 0])
        t1 = N[r, 1] * (X[k, v, 1] - Q0[r, 1])
        t2 = N[r, 2] * (X[k, v, 2] - Q0[r, 2])
        d[v] = (t0 + t1) + t2
        mag = (abs(t0) + abs(t1)) + abs(t2)
        if v == 0 or mag > big:
            big = mag
    tol = SIDE_TOLERANCE * big
    for v in range(3):
        side[v] = 1 if d[v] > tol else (-1 if d[v] < -tol else 0)


@numba.njit(cache=True, nogil=True)
def _same(vx, i, j):
    return vx[i, 0] == vx[j, 0] and vx[i, 1] == vx[j, 1] and vx[i, 2] == vx[j, 2]


@numba.njit(cache=True, nogil=True)
def _separated(S, a, b):
    """Exact separating-axis test on the snapped triangles a and b (interiors disjoint)."""
    for rep in range(2):
        p, q = (a, b) if rep == 0 else (b, a)
        ccw = _area2(S, p) > 0
        for k in range(3):
            k1 = (k + 1) % 3
            u, w = (k, k1) if ccw else (k1, k)
            out = True
            for m in range(3):
                e = ((S[p, w, 0] - S[p, u, 0]) * (S[q, m, 1] - S[p, u, 1])
                     - (S[p, w, 1] - S[p, u, 1]) * (S[q, m, 0] - S[p, u, 0]))
                if e > 0:
                    out = False
                    break
            if out:
                return True
    return False


@numba.njit(cache=True, nogil=True)
def _key_less(E, R, a, b):
    """(-z_far, -root, id) of a < that of b."""
    if -E[a, 5] != -E[b, 5]:
        return -E[a, 5] < -E[b, 5]
    if R[a] != R[b]:
        return -R[a] < -R[b]
    return a < b


@numba.njit(cache=True, nogil=True)
def _insert(lst, n, E, R, k):
    """Insert k into lst[:n], kept in *descending* key order (the farthest last)."""
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if _key_less(E, R, k, lst[mid]):
            lo = mid + 1
        else:
            hi = mid
    for m in range(n, lo, -1):
        lst[m] = lst[m - 1]
    lst[lo] = k
    return n + 1


@numba.njit(cache=True, nogil=True)
def _remove(lst, n, k):
    m = n - 1
    while lst[m] != k:  # searched from the far end, where painting happens
        m -= 1
    for x in range(m, n - 1):
        lst[x] = lst[x + 1]
    return n - 1


@numba.njit(cache=True, nogil=True)
def _split(S, X, R, B, O, E, N, Q0, cnt, k, r, out):
    """Split piece k by root r's plane; writes the new ids to ``out``, returns their count (0: none).

    Candidate vertices are rows 0..2 (the piece's) and 3, 4 (the cut points);
    ``parts`` lists each new triangle's rows, in the reference's order."""
    d = np.empty(3)
    side = np.empty(3, np.int64)
    _sides(X, k, N, Q0, r, d, side)
    vx = np.empty((5, 3))
    vb = np.empty((5, 3))
    vo = np.full(5, -1, np.int64)
    for v in range(3):
        for c in range(3):
            vx[v, c] = X[k, v, c]
            vb[v, c] = B[k, v, c]
        vo[v] = O[k, v]
    parts = np.empty((3, 3), np.int64)
    n_new = 0
    for attempt in range(4):  # a cut point on a vertex: that vertex is on the plane, plan again
        has_pos = side[0] == 1 or side[1] == 1 or side[2] == 1
        has_neg = side[0] == -1 or side[1] == -1 or side[2] == -1
        if not (has_pos and has_neg):
            return 0
        zero = -1
        for v in range(3):
            if side[v] == 0:
                zero = v
                break
        if zero >= 0:  # through vertex a: two triangles (a, b, m), (a, m, c); m on b -> c
            a = zero
            b, c = (a + 1) % 3, (a + 2) % 3
            t = d[b] / (d[b] - d[c])
            for m in range(3):
                vx[3, m] = vx[b, m] + t * (vx[c, m] - vx[b, m])
                vb[3, m] = vb[b, m] + t * (vb[c, m] - vb[b, m])
            if _same(vx, 3, b):
                side[b] = 0
                continue
            if _same(vx, 3, c):
                side[c] = 0
                continue
            parts[0, 0], parts[0, 1], parts[0, 2] = a, b, 3
            parts[1, 0], parts[1, 1], parts[1, 2] = a, 3, c
            n_new = 2
        else:  # a alone: (a, mb, mc), (mb, b, c), (mb, c, mc)
            a = 0
            for v in range(3):
                if side[v] != side[(v + 1) % 3] and side[v] != side[(v + 2) % 3]:
                    a = v
                    break
            b, c = (a + 1) % 3, (a + 2) % 3
            for j in range(3, 5):
                e = b if j == 3 else c
                t = d[a] / (d[a] - d[e])
                for m in range(3):
                    vx[j, m] = vx[a, m] + t * (vx[e, m] - vx[a, m])
                    vb[j, m] = vb[a, m] + t * (vb[e, m] - vb[a, m])
            if _same(vx, 3, a):
                side[a] = 0
                continue
            if _same(vx, 3, b):
                side[b] = 0
                continue
            if _same(vx, 4, a):
                side[a] = 0
                continue
            if _same(vx, 4, c):
                side[c] = 0
                continue
            parts[0, 0], parts[0, 1], parts[0, 2] = a, 3, 4
            parts[1, 0], parts[1, 1], parts[1, 2] = 3, b, c
            parts[2, 0], parts[2, 1], parts[2, 2] = 3, c, 4
            n_new = 3
        break
    if n_new == 0:
        return 0
    for p in range(n_new):
        q = cnt + p
        for v in range(3):
            s = parts[p, v]
            for c in range(3):
                X[q, v, c] = vx[s, c]
                B[q, v, c] = vb[s, c]
            O[q, v] = vo[s]
            S[q, v, 0] = np.int64(np.rint(X[q, v, 0] * SUBPIXEL_SCALE))
            S[q, v, 1] = np.int64(np.rint(X[q, v, 1] * SUBPIXEL_SCALE))
        R[q] = R[k]
        _set_ext(S, X, E, q)
        out[p] = q
    return n_new


@numba.njit(cache=True, nogil=True)
def _may_obscure(S, X, R, E, N, Q0, p, q, d, pq, qp):
    """0: P may be painted before Q; 1: P may obscure Q and Q is behind P; 2: neither behind.
    ``d``, ``pq``, ``qp``: scratch arrays of 3."""
    if E[q, 0] >= E[p, 1] or E[p, 0] >= E[q, 1]:                   # (1) x-extents disjoint
        return 0
    if E[q, 2] >= E[p, 3] or E[p, 2] >= E[q, 3]:                   # (2) y-extents disjoint
        return 0
    _sides(X, p, N, Q0, R[q], d, pq)
    _sides(X, q, N, Q0, R[p], d, qp)
    if pq.min() == 0 and pq.max() == 0 and qp.min() == 0 and qp.max() == 0:   # coplanar
        if R[p] > R[q] or _separated(S, p, q):
            return 0
        return 1
    if pq.min() >= 0:                                              # (3) P beyond Q's plane
        return 0
    if qp.max() <= 0:                                              # (4) Q in front of P's plane
        return 0
    if _separated(S, p, q):                                        # (5) projections disjoint
        return 0
    return 1 if (qp.min() >= 0 or pq.max() <= 0) else 2            # (3'), (4')


@numba.njit(cache=True, nogil=True)
def _order(S, X, R, B, O, E, N, Q0, m, max_splits, painted, lst, chain, in_chain, stats):
    """The Newell-Newell-Sancha loop.  Returns the number painted, or -1 when out of rows."""
    cap = R.shape[0]
    cnt = m
    npaint = m - m   # int64 zeros (a literal 0 would give the helpers a second signature)
    nl = m - m
    for k in range(m):
        if _area2(S, k) == 0:
            painted[npaint] = k
            npaint += 1
        else:
            nl = _insert(lst, nl, E, R, k)
    nch = m - m
    splits = m - m
    fallbacks = m - m
    out = np.empty(3, np.int64)
    d = np.empty(3)
    pq = np.empty(3, np.int64)
    qp = np.empty(3, np.int64)
    while nl > 0:
        p = chain[nch - 1] if nch > 0 else lst[nl - 1]
        blocker = -1
        behind = 0
        x = nl - 1
        while x >= 0 and E[lst[x], 5] > E[p, 4]:                  # farthest first
            q = lst[x]
            x -= 1
            if q == p or R[q] == R[p]:
                continue
            if (E[q, 0] >= E[p, 1]) or (E[p, 0] >= E[q, 1]) or (E[q, 2] >= E[p, 3]) or (E[p, 2] >= E[q, 3]):
                continue
            rel = _may_obscure(S, X, R, E, N, Q0, p, q, d, pq, qp)
            if rel != 0:
                blocker = q
                behind = rel
                break
        if blocker < 0:                                            # paint P
            painted[npaint] = p
            npaint += 1
            nl = _remove(lst, nl, p)
            if nch > 0:
                nch -= 1
                in_chain[chain[nch]] = False
            continue
        if behind == 1 and not in_chain[blocker]:                  # swap, mark Q
            if nch == 0:
                chain[0] = p
                in_chain[p] = True
                nch = 1
            chain[nch] = blocker
            in_chain[blocker] = True
            nch += 1
            continue
        done = False
        if splits < max_splits:
            if cnt + 3 > cap:
                return -1
            # candidate pairs: (P, Q), (Q, P), then every ordered pair of the cycle
            start = nch
            if in_chain[blocker]:
                start = 0
                while chain[start] != blocker:
                    start += 1
            ncyc = nch - start
            cyc = np.empty(ncyc + 1, np.int64)
            for c in range(ncyc):
                cyc[c] = chain[start + c]
            if ncyc > 0 and not in_chain[p]:
                cyc[ncyc] = p
                ncyc += 1
            npairs = 2 + ncyc * ncyc
            for t in range(npairs):
                if t == 0:
                    victim, cutter = p, blocker
                elif t == 1:
                    victim, cutter = blocker, p
                else:
                    victim, cutter = cyc[(t - 2) // ncyc], cyc[(t - 2) % ncyc]
                    if victim == cutter:
                        continue
                if R[victim] == R[cutter]:
                    continue
                n_new = _split(S, X, R, B, O, E, N, Q0, cnt, victim, R[cutter], out)
                if n_new > 0:
                    nl = _remove(lst, nl, victim)
                    for c in range(n_new):
                        k = out[c]
                        if _area2(S, k) == 0:
                            painted[npaint] = k
                            npaint += 1
                        else:
                            nl = _insert(lst, nl, E, R, k)
                    cnt += n_new
                    done = True
                    break
        if done:
            splits += 1
            for c in range(nch):
                in_chain[chain[c]] = False
            nch = 0
            continue
        fallbacks += 1                                             # paint P as it is
        painted[npaint] = p
        npaint += 1
        nl = _remove(lst, nl, p)
        if nch > 0:
            nch -= 1
            in_chain[chain[nch]] = False
    stats[0] = splits
    stats[1] = fallbacks
    return npaint


@numba.njit(cache=True, nogil=True)
def _planes(X, m, N, Q0):
    """Each triangle's plane: n = (q1 - q0) x (q2 - q0) oriented with n_z >= 0, and q0."""
    for k in range(m):
        u0, u1, u2 = X[k, 1, 0] - X[k, 0, 0], X[k, 1, 1] - X[k, 0, 1], X[k, 1, 2] - X[k, 0, 2]
        v0, v1, v2 = X[k, 2, 0] - X[k, 0, 0], X[k, 2, 1] - X[k, 0, 1], X[k, 2, 2] - X[k, 0, 2]
        n0, n1, n2 = u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0
        if n2 < 0:
            n0, n1, n2 = -n0, -n1, -n2
        N[k, 0], N[k, 1], N[k, 2] = n0, n1, n2
        Q0[k] = X[k, 0]


def order_back_to_front(tris: WindowTriangles, max_splits: int | None = None, capacity: int | None = None):
    """Painted pieces as (root, orig, bary, xyz) arrays, and the stats (see the reference).
    ``capacity``: rows preallocated at first (default 2 M + 64), doubled until enough."""
    m = tris.n
    max_splits = 8 * m + 64 if max_splits is None else int(max_splits)
    s0 = tris.snapped()
    x0 = np.concatenate([s0 / SUBPIXEL_SCALE, tris.z[:, :, None]], axis=2)
    N, Q0 = np.empty((m, 3)), np.empty((m, 3))
    _planes(x0, m, N, Q0)
    cap = max(2 * m + 64 if capacity is None else int(capacity), m + 3)
    while True:
        S = np.zeros((cap, 3, 2), np.int64)
        X = np.zeros((cap, 3, 3))
        B = np.zeros((cap, 3, 3))
        O = np.full((cap, 3), -1, np.int64)
        R = np.zeros(cap, np.int64)
        E = np.zeros((cap, 6))
        S[:m], X[:m], R[:m] = s0, x0, np.arange(m)
        B[:m] = np.eye(3)
        O[:m] = np.arange(3)
        E[:m] = np.stack([s0[:, :, 0].min(1), s0[:, :, 0].max(1), s0[:, :, 1].min(1), s0[:, :, 1].max(1),
                          x0[:, :, 2].min(1), x0[:, :, 2].max(1)], 1)
        painted = np.zeros(cap, np.int64)
        stats = np.zeros(2, np.int64)
        n = _order(S, X, R, B, O, E, N, Q0, m, max_splits, painted, np.zeros(cap, np.int64),
                   np.zeros(cap, np.int64), np.zeros(cap, np.bool_), stats)
        if n >= 0:
            break
        cap *= 2
    k = painted[:n]
    return (R[k], O[k], B[k], X[k],
            {"triangles": m, "pieces": int(n), "splits": int(stats[0]), "fallbacks": int(stats[1])})


class Numba(DepthSortFull):
    """Newell-Newell-Sancha order in one Numba kernel, painted by a Numba kernel."""

    def order(self, tris: WindowTriangles) -> WindowTriangles:
        root, orig, bary, xyz, self.last_stats = order_back_to_front(tris, self.max_splits)
        return assemble(tris, root, orig, bary, xyz)

    def visible(self, tris: WindowTriangles, raster, scissor: Scissor, width: int, height: int,
                depth: DepthTest) -> tuple[Visibility, WindowTriangles]:
        check_frame(scissor, width, height)
        ordered = self.order(tris)
        return paint(raster, ordered, scissor, width, height), ordered
