"""Polygon fill by scan conversion with an edge table and an active edge list (reference).

What it computes
----------------
Exactly what the crossing test computes (see :mod:`.crossing`), one scan
line at a time, as in Angel & Shreiner 6.10 ("we replace rays through points
with scan-lines, and we count the crossing of polygon edges"):

1. **Edge table.**  Each non-horizontal edge, oriented upward
   (``ya < yb``), crosses the scan lines whose centre height satisfies
   ``ya <= yc < yb``: rows ``first_centre(ya) <= j < first_centre(yb)``.
   It is bucketed by its first row.  Horizontal edges, and edges that cross
   no centre, are dropped.
2. **Active edge list.**  Moving up the canvas row by row, the edges of the
   row's bucket are added and those past their top removed; the list is kept
   sorted by crossing x.
3. **Spans.**  A crossing's x is the rational
   ``xa + (yc - ya)(xb - xa) / (yb - ya)``; the ray from a centre xc meets it
   iff ``x > xc``, i.e. iff ``i < k`` with ``k = first_centre(x)``, the first
   pixel whose centre is at or right of the crossing (an exact integer
   ceiling division).  Sorting by ``k`` orders the crossings by ``x``
   (``x <= x'`` implies ``k <= k'``).  Walking the sorted crossings left to
   right, the centres between two consecutive distinct ``k`` values have the
   same count of crossings on their right; since every closed contour
   crosses a row as often upward as downward, that count is inside iff the
   count *on the left* (parity for odd-even, the sum of +-1 for nonzero) is
   inside.  Ties follow the crossing test exactly: a centre on a left edge
   has ``i == k`` of that crossing (in), on a right edge too (out).

Conventions
-----------
Integers throughout (Python ints here, so nothing can overflow) on the
snapped vertices; spans are clipped to the canvas and come out sorted by
(polygon, row, column), maximal (disjoint and non-adjacent).
Degenerate input: contours of fewer than 3 vertices and zero-area polygons
cover nothing; an empty batch gives empty spans.

Complexity
----------
O(E log E + R (A log A)) per polygon: R scan lines of its (clipped) extent,
A active edges per line; independent of the polygon's area.

References
----------
Angel & Shreiner, *Interactive Computer Graphics*, 6.10 (scan-line
polygon fill, odd-even and winding tests).
Foley, van Dam, Feiner, Hughes, *Computer Graphics: Principles and
Practice*, 2nd ed., 3.6 (edge table and active edge table).

Examples
--------
>>> from workbench.stages.polyfill import Polygons, fill
>>> star = Polygons.from_contours([[[[6.5, 12.6], [2.7, 1.0], [12.6, 8.2], [0.4, 8.2], [10.3, 1.0]]]])
>>> for rule in ("even-odd", "nonzero"):
...     m = fill(Reference(), star.with_rule(rule), 13, 12).mask(13, 12)
...     print("\\n".join("".join("#" if c else "-" for c in row) for row in m[::-1]), end="\\n\\n")
------#------
------#------
-----###-----
-----###-----
-####---####-
---##---##---
-------------
----#---#----
----##-##----
---##---##---
-------------
-------------
<BLANKLINE>
------#------
------#------
-----###-----
-----###-----
-###########-
---#######---
----#####----
----#####----
----##-##----
---##---##---
-------------
-------------
<BLANKLINE>

The pentagram's centre is outside for odd-even and inside for nonzero; the
empty odd-even row holds two slivers narrower than a pixel, between no centres.
"""

from __future__ import annotations

import numpy as np

from workbench.stages.polyfill import EVEN_ODD, SUBPIXEL_SCALE, Polygons, Spans

from ._fixed import HALF, first_centre, snapped_xy


class _Edge:
    """One edge-table entry: an upward edge and the rows it crosses."""

    __slots__ = ("xa", "ya", "dx", "dy", "winding", "j_top", "k")

    def __init__(self, xa, ya, xb, yb, winding, j_top):
        self.xa, self.ya, self.dx, self.dy = xa, ya, xb - xa, yb - ya
        self.winding = winding  # +1 for an upward edge, -1 for a downward one
        self.j_top = j_top      # first row the edge no longer crosses
        self.k = 0              # first pixel at or right of the crossing on the current row

    def crossing_pixel(self, yc: int) -> int:
        """``first_centre`` of the exact crossing x = xa + (yc - ya) dx / dy."""
        return first_centre(self.xa * self.dy + (yc - self.ya) * self.dx, self.dy)


class Reference:
    """Scan conversion with an edge table and an active edge list, in Python ints."""

    def fill(self, polygons: Polygons, width: int, height: int) -> Spans:
        """Spans covered by each polygon (see the module docstring)."""
        X, Y = snapped_xy(polygons)
        X, Y = X.tolist(), Y.tolist()
        prim, rows, i0s, i1s = [], [], [], []
        for p in range(polygons.n_polygons):
            edge_table = self._edge_table(polygons, p, X, Y, height)
            if not edge_table:
                continue
            even_odd = int(polygons.rule[p]) == EVEN_ODD
            j_end = max(e.j_top for bucket in edge_table.values() for e in bucket)
            active: list[_Edge] = []
            for j in range(min(edge_table), j_end):
                active = [e for e in active if e.j_top > j] + edge_table.get(j, [])
                if not active:
                    continue
                yc = SUBPIXEL_SCALE * j + HALF
                for e in active:
                    e.k = e.crossing_pixel(yc)
                active.sort(key=lambda e: e.k)  # sorted by crossing x
                for a, b in self._row_spans(active, even_odd, width):
                    prim.append(p); rows.append(j); i0s.append(a); i1s.append(b)
        if not prim:
            return Spans.empty()
        return Spans(*(np.array(v, dtype=np.int64) for v in (prim, rows, i0s, i1s)))

    @staticmethod
    def _edge_table(polygons, p, X, Y, height) -> dict[int, list[_Edge]]:
        """Bucket the non-horizontal edges of polygon p by their first row on the canvas."""
        table: dict[int, list[_Edge]] = {}
        for c in polygons.contours_of(p):
            s, e = int(polygons.contour_start[c]), int(polygons.contour_start[c + 1])
            if e - s < 3:
                continue  # a contour of fewer than 3 vertices covers nothing
            for v in range(s, e):
                w = v + 1 if v + 1 < e else s
                if Y[v] == Y[w]:
                    continue  # horizontal edges are dropped
                if Y[v] < Y[w]:
                    xa, ya, xb, yb, winding = X[v], Y[v], X[w], Y[w], 1
                else:
                    xa, ya, xb, yb, winding = X[w], Y[w], X[v], Y[v], -1
                j_bottom = max(first_centre(ya, 1), 0)
                j_top = min(first_centre(yb, 1), height)
                if j_bottom < j_top:
                    table.setdefault(j_bottom, []).append(_Edge(xa, ya, xb, yb, winding, j_top))
        return table

    @staticmethod
    def _row_spans(active: list[_Edge], even_odd: bool, width: int):
        """Walk the sorted crossings; yield maximal clipped spans (i0, i1)."""
        count = 0
        inside = False
        start = 0
        t = 0
        while t < len(active):
            k = active[t].k
            while t < len(active) and active[t].k == k:  # crossings at one pixel boundary
                count += active[t].winding
                t += 1
            now = (count % 2 == 1) if even_odd else count != 0
            if now and not inside:
                start = k
            elif inside and not now:
                a, b = max(start, 0), min(k, width)
                if a < b:
                    yield a, b
            inside = now
