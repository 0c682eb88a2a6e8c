"""Polygon fill by the per-pixel crossing test, Numba backend.

The same test as :mod:`.crossing`, bit for bit, in one kernel over the
batch: for every pixel of each polygon's bounding box (clipped to the
canvas), count the edges whose ``y`` range holds the centre
(``ya <= yc < yb``, edge oriented upward) and whose crossing lies strictly
right of it,

    (xa - xc)(yb - ya) + (yc - ya)(xb - xa) > 0        (int64, exact),

adding +1 (upward edge) or -1 (downward edge).  Odd-even: inside iff the
count is odd; nonzero: iff the winding number is not 0.  The ``y`` half of
the test is hoisted out of the pixel loop (the edges meeting a row are
gathered once per row); the ``x`` half runs per pixel and edge.  Runs of
inside pixels are emitted as spans while each row is scanned, so they come
out sorted and maximal, into arrays preallocated from an upper bound (half
the edge-rows crossed; if that bound is capped and exceeded, the kernel
counts and runs again).  ``draw`` paints the spans with a small kernel.

Degenerate input: contours of fewer than 3 vertices and zero-area polygons
cover nothing; an empty batch gives empty spans.

Complexity: O(B A) per polygon, B pixels of its clipped bounding box and A
edges meeting a row: slow for big polygons, on purpose (it is the test,
not the scan conversion).

References: Angel & Shreiner 6.10 (inside-outside testing); E. Haines,
"Point in Polygon Strategies", Graphics Gems IV (1994).
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.polyfill import Polygons, Spans

from ._fixed import snapped_xy, span_bound

#: Spans preallocated at most before counting (more only when a batch needs them).
MAX_PREALLOCATED = 1 << 22


@numba.njit(cache=True, nogil=True, inline="always")
def _first_centre(num):
    """Smallest i with 256 i + 128 >= num."""
    return -((128 - num) // 256)


@numba.njit(cache=True, nogil=True)
def _crossing_kernel(X, Y, cs, ps, rule, width, height, o_p, o_j, o_a, o_b):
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
    e_xa = np.empty(max_edges, np.int64)
    e_ya = np.empty(max_edges, np.int64)
    e_xb = np.empty(max_edges, np.int64)
    e_yb = np.empty(max_edges, np.int64)
    e_w = np.empty(max_edges, np.int64)
    row = np.empty(max_edges, np.int64)  # edges meeting the current row
    cap = o_p.shape[0]
    n_out = 0
    for p in range(n_poly):
        ne = 0
        xmin = np.iinfo(np.int64).max
        xmax = np.iinfo(np.int64).min
        ymin = xmin
        ymax = xmax
        for c in range(ps[p], ps[p + 1]):
            s = cs[c]
            e = cs[c + 1]
            if e - s < 3:
                continue
            for v in range(s, e):
                u = v + 1 if v + 1 < e else s
                xmin = min(xmin, X[v]); xmax = max(xmax, X[v])
                ymin = min(ymin, Y[v]); ymax = max(ymax, Y[v])
                if Y[v] == Y[u]:
                    continue  # horizontal edges never meet a ray
                if Y[v] < Y[u]:
                    e_xa[ne] = X[v]; e_ya[ne] = Y[v]; e_xb[ne] = X[u]; e_yb[ne] = Y[u]; e_w[ne] = 1
                else:
                    e_xa[ne] = X[u]; e_ya[ne] = Y[u]; e_xb[ne] = X[v]; e_yb[ne] = Y[v]; e_w[ne] = -1
                ne += 1
        if ne == 0:
            continue
        i_lo = max(_first_centre(xmin), 0)
        i_hi = min(_first_centre(xmax), width)
        j_lo = max(_first_centre(ymin), 0)
        j_hi = min(_first_centre(ymax), height)
        even_odd = rule[p] == 0
        for j in range(j_lo, j_hi):
            yc = 256 * j + 128
            nr = 0
            for t in range(ne):
                if e_ya[t] <= yc and yc < e_yb[t]:
                    row[nr] = t
                    nr += 1
            inside = False
            start = 0
            for i in range(i_lo, i_hi + 1):
                now = False
                if i < i_hi:
                    xc = 256 * i + 128
                    count = 0
                    for a in range(nr):
                        t = row[a]
                        if (e_xa[t] - xc) * (e_yb[t] - e_ya[t]) + (yc - e_ya[t]) * (e_xb[t] - e_xa[t]) > 0:
                            count += e_w[t]
                    now = ((count & 1) == 1) if even_odd else count != 0
                if now and not inside:
                    start = i
                elif inside and not now:
                    if n_out < cap:
                        o_p[n_out] = p
                        o_j[n_out] = j
                        o_a[n_out] = start
                        o_b[n_out] = i
                    n_out += 1
                inside = now
    return n_out


@numba.njit(cache=True, nogil=True)
def _paint_kernel(prim, j, i0, i1, fb, colours):
    for s in range(prim.shape[0]):
        p = prim[s]
        for i in range(i0[s], i1[s]):
            for ch in range(fb.shape[2]):
                fb[j[s], i, ch] = colours[p, ch]


class Numba:
    """The crossing test per pixel in a Numba kernel."""

    def fill(self, polygons: Polygons, width: int, height: int) -> Spans:
        """Spans covered by each polygon; empty spans for an empty batch."""
        X, Y = snapped_xy(polygons)
        cap = min(span_bound(polygons, Y, height), MAX_PREALLOCATED)
        while True:
            out = [np.empty(cap, np.int64) for _ in range(4)]
            n = _crossing_kernel(X, Y, polygons.contour_start, polygons.polygon_start,
                                 polygons.rule, width, height, *out)
            if n <= cap:
                return Spans(*(a[:n].copy() if n < cap else a for a in out))
            cap = n  # the bound was capped: run again with room for every span

    def draw(self, polygons: Polygons, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """Paint fill()'s spans in order (later polygons on top)."""
        fb = framebuffer if framebuffer.ndim == 3 else framebuffer[:, :, None]
        cols = colours if colours.ndim == 2 else colours[:, None]
        s = self.fill(polygons, fb.shape[1], fb.shape[0])
        _paint_kernel(s.prim, s.j, s.i0, s.i1, fb, cols)
