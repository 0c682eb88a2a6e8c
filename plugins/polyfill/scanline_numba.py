"""Polygon fill by scan conversion, Numba backend (the fast path).

Computes exactly what :mod:`.scanline` (and the crossing test) computes, bit
for bit, with one kernel over the whole batch:

* **Edge table**: per polygon, the non-horizontal edges oriented upward,
  with their first row ``j0 = first_centre(ya)`` and end row
  ``j1 = first_centre(yb)`` clipped to the canvas, sorted by ``j0``.
* **Active edge list**: a struct of arrays of edge records, kept sorted by
  crossing x.  Edges are inserted in order when the scan line reaches
  ``j0``; one pass per row steps every edge to the next row, drops those
  past their top (``j1``) and re-inserts each stepped edge in order (an
  insertion sort: crossings change order only where edges intersect, so
  this is linear in the common case).
* **Triangle fast path**: a polygon that is one 3-vertex contour needs no
  edge table: with its vertices sorted by y, each row meets the long edge
  and one of the two short ones, and the span lies between their crossings
  for both rules (identical spans to the general path).
* **Edge coherence, exactly**: for each active edge the kernel keeps
  ``k = first_centre(x)`` (the first pixel at or right of the crossing) and
  the remainder ``r`` of the exact ceiling division
  ``k = ceil(N / M)``, ``N = (xa - 128)(yb - ya) + (yc - ya)(xb - xa)``,
  ``M = 256 (yb - ya)``, ``r = k M - N`` in ``[0, M)``.  Moving up one row
  adds ``256 (xb - xa)`` to ``N``, which is a fixed quotient and remainder
  step: no division per row (a Bresenham-style integer DDA).
* Spans follow from the sorted ``k`` values exactly as in the reference
  (parity or sum of +-1 of the crossings to the left); ``fill`` writes them
  into arrays preallocated from an upper bound (half the edge-rows crossed;
  if that bound is capped and exceeded, the kernel counts and runs again),
  ``draw`` writes them straight into the frame buffer.

Overflow: with ``|X|, |Y| <= 2**30`` every term above is below 3 * 2**61,
inside int64.  Degenerate input: contours of fewer than 3 vertices and
zero-area polygons cover nothing; an empty batch gives empty spans and
leaves the frame buffer untouched.

Complexity: O(E log E + R A) per polygon (R rows, A active edges), plus the
pixels written by ``draw``.  Implementation note: span emission is written
out inline (twice) rather than in a helper, because a Numba helper that
takes arrays costs reference counting on every call (3x slower here).

References: Angel & Shreiner 6.10; Foley et al., *Computer Graphics:
Principles and Practice*, 2nd ed., 3.6 (edge table, active edge table).
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.polyfill import Polygons, Spans

from ._fixed import snapped_xy, span_bound

#: Spans preallocated at most before counting (more only when a batch needs them).
MAX_PREALLOCATED = 1 << 22

_DUMMY_FB = np.zeros((1, 1, 1), dtype=np.uint8)
_DUMMY_COLOURS = np.zeros((1, 1), dtype=np.uint8)


@numba.njit(cache=True, nogil=True, inline="always")
def _first_centre(num, den):
    """Smallest i with 256 i + 128 >= num / den (den > 0), exactly."""
    return -((128 * den - num) // (256 * den))


@numba.njit(cache=True, nogil=True, inline="always")
def _edge_start(xa, ya, xb, yb, j):
    """Exact DDA state of the upward edge (xa, ya) -> (xb, yb) on row j.

    Returns ``(k, r, q, s, m)``: ``k = first_centre(x)`` of the crossing on
    row j, ``r = k m - N`` in ``[0, m)`` with ``N = (xa - 128) dy + (yc - ya) dx``,
    ``m = 256 dy``, and the per-row step ``256 dx = q m + s``, ``0 <= s < m``.
    """
    dy = yb - ya
    dx = xb - xa
    m = 256 * dy
    num = (xa - 128) * dy + (256 * j + 128 - ya) * dx
    k = -((-num) // m)  # ceil(num / m)
    q = dx // dy
    return k, k * m - num, q, 256 * (dx - q * dy), m


@numba.njit(cache=True, nogil=True)
def _scan_kernel(X, Y, cs, ps, rule, width, height, paint, fb, colours, o_p, o_j, o_a, o_b):
    """Scan-convert every polygon; returns the number of spans (written while room)."""
    n_poly = ps.shape[0] - 1
    max_edges = 0
    for p in range(n_poly):
        ne = 0
        for c in range(ps[p], ps[p + 1]):
            nv = cs[c + 1] - cs[c]
            if nv >= 3:
                ne += nv
        if ne > max_edges:
            max_edges = ne
    # Edge records (struct of arrays), reused for every polygon.
    e_j0 = np.empty(max_edges, np.int64)   # first row crossed
    e_j1 = np.empty(max_edges, np.int64)   # one past the last row crossed
    e_w = np.empty(max_edges, np.int64)    # +1 upward, -1 downward
    e_k = np.empty(max_edges, np.int64)    # first pixel at/right of the crossing
    e_r = np.empty(max_edges, np.int64)    # remainder of the ceiling division
    e_m = np.empty(max_edges, np.int64)    # modulus m = 256 dy
    e_q = np.empty(max_edges, np.int64)    # per-row quotient step
    e_s = np.empty(max_edges, np.int64)    # per-row remainder step
    order = np.empty(max_edges, np.int64)  # edge table: edges by first row
    # the active edge list: records sorted by k
    a_k = np.empty(max_edges, np.int64)
    a_r = np.empty(max_edges, np.int64)
    a_q = np.empty(max_edges, np.int64)
    a_s = np.empty(max_edges, np.int64)
    a_m = np.empty(max_edges, np.int64)
    a_w = np.empty(max_edges, np.int64)
    a_j1 = np.empty(max_edges, np.int64)
    n_ch = fb.shape[2]
    cap = o_p.shape[0]
    c0 = c1 = c2 = colours[0, 0] if colours.shape[0] > 0 else fb[0, 0, 0]
    n_out = 0

    for p in range(n_poly):
        if paint and n_ch == 3:
            c0 = colours[p, 0]
            c1 = colours[p, 1]
            c2 = colours[p, 2]
        if ps[p + 1] - ps[p] == 1 and cs[ps[p] + 1] - cs[ps[p]] == 3:
            # -- fast path: one 3-vertex contour ---------------------------
            # With the vertices sorted by y, every row the triangle crosses
            # meets exactly two edges: the long edge v0 -> v2, and v0 -> v1
            # below v1's row, v1 -> v2 from it on.  Between the two crossings
            # the count is 1 (winding +-1): the span is [min k, max k) for
            # both rules, exactly the general path's span (empty when the
            # triangle has zero area).  Inlined by hand, like the span
            # emission, because helper calls taking arrays cost refcounts.
            v = cs[ps[p]]
            x0 = X[v]; y0 = Y[v]; x1 = X[v + 1]; y1 = Y[v + 1]; x2 = X[v + 2]; y2 = Y[v + 2]
            if y1 < y0:
                x0, y0, x1, y1 = x1, y1, x0, y0
            if y2 < y1:
                x1, y1, x2, y2 = x2, y2, x1, y1
                if y1 < y0:
                    x0, y0, x1, y1 = x1, y1, x0, y0
            j0 = max(_first_centre(y0, 1), 0)
            j2 = min(_first_centre(y2, 1), height)
            if j0 >= j2:
                continue
            jm = _first_centre(y1, 1)
            kl, rl, ql, sl, ml = _edge_start(x0, y0, x2, y2, j0)
            for half in range(2):
                if half == 0:
                    ja = j0
                    jb = min(jm, j2)
                    if ja >= jb:
                        continue
                    ks, rs, qs, ss, ms = _edge_start(x0, y0, x1, y1, ja)
                else:
                    ja = max(jm, j0)
                    jb = j2
                    if ja >= jb:
                        continue
                    ks, rs, qs, ss, ms = _edge_start(x1, y1, x2, y2, ja)
                for j in range(ja, jb):
                    a = max(min(kl, ks), 0)
                    b = min(max(kl, ks), width)
                    if a < b:  # emit span [a, b) of row j (painted, or stored while room)
                        if paint:
                            if n_ch == 3:
                                for i in range(a, b):
                                    fb[j, i, 0] = c0
                                    fb[j, i, 1] = c1
                                    fb[j, i, 2] = c2
                            else:
                                for i in range(a, b):
                                    for ch in range(n_ch):
                                        fb[j, i, ch] = colours[p, ch]
                        else:
                            if n_out < cap:
                                o_p[n_out] = p
                                o_j[n_out] = j
                                o_a[n_out] = a
                                o_b[n_out] = b
                            n_out += 1
                    kl += ql
                    rl -= sl
                    if rl < 0:
                        kl += 1
                        rl += ml
                    ks += qs
                    rs -= ss
                    if rs < 0:
                        ks += 1
                        rs += ms
            continue
        # -- edge table ----------------------------------------------------
        ne = 0
        for c in range(ps[p], ps[p + 1]):
            s = cs[c]
            e = cs[c + 1]
            if e - s < 3:
                continue  # a contour of fewer than 3 vertices covers nothing
            for v in range(s, e):
                u = v + 1 if v + 1 < e else s
                if Y[v] == Y[u]:
                    continue  # horizontal: dropped
                if Y[v] < Y[u]:
                    xa = X[v]; ya = Y[v]; xb = X[u]; yb = Y[u]; w = 1
                else:
                    xa = X[u]; ya = Y[u]; xb = X[v]; yb = Y[v]; w = -1
                j0 = max(_first_centre(ya, 1), 0)
                j1 = min(_first_centre(yb, 1), height)
                if j0 >= j1:
                    continue  # crosses no row of the canvas
                k, r, q, st, m = _edge_start(xa, ya, xb, yb, j0)
                e_j0[ne] = j0
                e_j1[ne] = j1
                e_w[ne] = w
                e_k[ne] = k
                e_r[ne] = r
                e_q[ne] = q
                e_s[ne] = st
                e_m[ne] = m
                ne += 1
        if ne == 0:
            continue
        # order by first row (insertion sort; argsort for big polygons)
        if ne <= 32:
            for a in range(ne):
                order[a] = a
            for a in range(1, ne):
                t = order[a]
                key = e_j0[t]
                b = a - 1
                while b >= 0 and e_j0[order[b]] > key:
                    order[b + 1] = order[b]
                    b -= 1
                order[b + 1] = t
        else:
            srt = np.argsort(e_j0[:ne], kind="mergesort")
            for a in range(ne):
                order[a] = srt[a]
        # -- scan lines upward with the active edge list -------------------
        # The list is a struct of arrays of records (k, r, q, s, m, w, j1),
        # kept sorted by k: new edges are inserted in order, and the pass
        # that steps the edges to the next row also drops the finished ones
        # and re-inserts each stepped edge in order (crossings swap places
        # where edges intersect).
        even_odd = rule[p] == 0
        nxt = 0
        na = 0
        j = e_j0[order[0]]
        while nxt < ne or na > 0:
            if na == 0 and e_j0[order[nxt]] > j:
                j = e_j0[order[nxt]]  # skip rows with no active edge
            while nxt < ne and e_j0[order[nxt]] == j:
                t = order[nxt]
                nxt += 1
                key = e_k[t]
                b = na - 1
                while b >= 0 and a_k[b] > key:
                    a_k[b + 1] = a_k[b]; a_r[b + 1] = a_r[b]; a_q[b + 1] = a_q[b]; a_s[b + 1] = a_s[b]
                    a_m[b + 1] = a_m[b]; a_w[b + 1] = a_w[b]; a_j1[b + 1] = a_j1[b]
                    b -= 1
                b += 1
                a_k[b] = key; a_r[b] = e_r[t]; a_q[b] = e_q[t]; a_s[b] = e_s[t]
                a_m[b] = e_m[t]; a_w[b] = e_w[t]; a_j1[b] = e_j1[t]
                na += 1
            # walk the crossings: spans where the count on the left is inside
            count = 0
            inside = False
            start = 0
            t = 0
            while t < na:
                k = a_k[t]
                while t < na and a_k[t] == k:
                    count += a_w[t]
                    t += 1
                now = ((count & 1) == 1) if even_odd else count != 0
                if now and not inside:
                    start = k
                elif inside and not now:
                    a = max(start, 0)
                    b = min(k, width)
                    if a < b:  # emit span [a, b) of row j (painted, or stored while room)
                        if paint:
                            if n_ch == 3:
                                for i in range(a, b):
                                    fb[j, i, 0] = c0
                                    fb[j, i, 1] = c1
                                    fb[j, i, 2] = c2
                            else:
                                for i in range(a, b):
                                    for ch in range(n_ch):
                                        fb[j, i, ch] = colours[p, ch]
                        else:
                            if n_out < cap:
                                o_p[n_out] = p
                                o_j[n_out] = j
                                o_a[n_out] = a
                                o_b[n_out] = b
                            n_out += 1
                inside = now
            # next row: drop edges past their top, step the rest exactly, keep sorted
            kept = 0
            for t in range(na):
                j1 = a_j1[t]
                if j1 <= j + 1:
                    continue
                q = a_q[t]
                st = a_s[t]
                m = a_m[t]
                w = a_w[t]
                k = a_k[t] + q
                r = a_r[t] - st
                if r < 0:
                    k += 1
                    r += m
                b = kept - 1
                while b >= 0 and a_k[b] > k:
                    a_k[b + 1] = a_k[b]; a_r[b + 1] = a_r[b]; a_q[b + 1] = a_q[b]; a_s[b + 1] = a_s[b]
                    a_m[b + 1] = a_m[b]; a_w[b + 1] = a_w[b]; a_j1[b + 1] = a_j1[b]
                    b -= 1
                b += 1
                a_k[b] = k; a_r[b] = r; a_q[b] = q; a_s[b] = st; a_m[b] = m; a_w[b] = w; a_j1[b] = j1
                kept += 1
            na = kept
            j += 1
    return n_out


def _arrays(polygons: Polygons):
    X, Y = snapped_xy(polygons)
    return X, Y, polygons.contour_start, polygons.polygon_start, polygons.rule


class Numba:
    """Scan conversion with an exact integer edge DDA, one Numba kernel per batch."""

    def fill(self, polygons: Polygons, width: int, height: int) -> Spans:
        """Spans covered by each polygon; empty spans for an empty batch."""
        X, Y, cs, ps, rule = _arrays(polygons)
        cap = min(span_bound(polygons, Y, height), MAX_PREALLOCATED)
        while True:
            out = [np.empty(cap, np.int64) for _ in range(4)]
            n = _scan_kernel(X, Y, cs, ps, rule, width, height, False, _DUMMY_FB, _DUMMY_COLOURS, *out)
            if n <= cap:
                return Spans(*(a[:n].copy() if n < cap else a for a in out))
            cap = n  # the bound was capped: run again with room for every span

    def draw(self, polygons: Polygons, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """Paint polygon p with colours[p], in order, straight into ``framebuffer``
        ((H, W) or (H, W, C); colours (P,) or (P, C) in its dtype)."""
        fb = framebuffer if framebuffer.ndim == 3 else framebuffer[:, :, None]
        cols = colours if colours.ndim == 2 else colours[:, None]
        h, w = fb.shape[:2]
        X, Y, cs, ps, rule = _arrays(polygons)
        none = np.empty(0, np.int64)
        _scan_kernel(X, Y, cs, ps, rule, w, h, True, fb, cols, none, none, none, none)
