"""Polygon fill by the per-pixel crossing test (readable NumPy reference).

What it computes
----------------
For every polygon of a :class:`~workbench.stages.polyfill.Polygons` batch,
the pixels (i, j) of the canvas whose centre (i + 1/2, j + 1/2) is inside,
as :class:`~workbench.stages.polyfill.Spans`.  Inside-outside testing as in
Angel & Shreiner 6.10: the ray from the centre towards +x crosses an edge
(x0, y0) -> (x1, y1) iff ``min(y0, y1) <= yc < max(y0, y1)`` and the
crossing lies strictly right of the centre.  Odd-even: inside iff the number
of crossings is odd.  Nonzero: each crossing adds +1 for an upward edge and
-1 for a downward one; inside iff the winding number is not 0.

Conventions
-----------
Decided exactly in int64 on the snapped vertices ``X = rint(256 x)``, with
centres at ``(256 i + 128, 256 j + 128)``.  With the edge oriented upward
(``ya < yb``, lower endpoint ``(xa, ya)``), the crossing at height ``yc`` is
``x = xa + (yc - ya)(xb - xa) / (yb - ya)``, and multiplying ``x > xc`` by
``yb - ya > 0`` gives the integer test

    (xa - xc)(yb - ya) + (yc - ya)(xb - xa) > 0.

Both products are below 2**62 in magnitude (``|X| <= 2**30``, the centre is
on the canvas, ``0 <= yc - ya < yb - ya``), so the test never overflows.
Horizontal edges fail the ``y`` test for every centre: they never count.
This is the half-open (bottom-left) rule: a centre on a left or bottom edge
is in, on a right or top edge out.

Degenerate input: contours of fewer than 3 vertices and zero-area polygons
(collinear or repeated vertices) cover nothing; an empty batch, or polygons
entirely off the canvas, give empty spans.  Coverage is clipped to the canvas.

Complexity
----------
O(E * B) per polygon, E its edges and B the pixels of its bounding box
(clipped to the canvas): the test runs vectorised over the box (in blocks of
at most about a million pixels), edges are looped in Python.

References
----------
Angel & Shreiner, *Interactive Computer Graphics*, 6.10 (inside-outside
testing, the crossing/odd-even test and the winding test).
E. Haines, "Point in Polygon Strategies", Graphics Gems IV (1994).

Examples
--------
>>> from workbench.stages.polyfill import Polygons, fill
>>> tri = Polygons.from_contours([[[[0.5, 0.5], [6.5, 0.5], [0.5, 4.5]]]])
>>> spans = fill(Reference(), tri, 8, 5)
>>> print("\\n".join("".join("#" if c else "-" for c in row) for row in spans.mask(8, 5)[::-1]))
--------
##------
###-----
#####---
######--
"""

from __future__ import annotations

import numpy as np

from workbench.stages.polyfill import EVEN_ODD, SUBPIXEL_SCALE, Polygons, Spans

from ._fixed import HALF, concat_spans, first_centre, mask_runs, polygon_edges, snapped_xy

#: Pixels of the bounding box tested at once (bounds the temporary arrays).
BLOCK_PIXELS = 1 << 20


class Reference:
    """The crossing test at every pixel centre of each polygon's bounding box."""

    def fill(self, polygons: Polygons, width: int, height: int) -> Spans:
        """Spans covered by each polygon (see the module docstring).

        Returns empty spans for an empty batch; degenerate polygons add none.
        """
        X, Y = snapped_xy(polygons)
        out = ([], [], [], [])
        for p in range(polygons.n_polygons):
            x0, y0, x1, y1 = polygon_edges(polygons, p, X, Y)
            if x0.size == 0:
                continue
            # Bounding box: only centres with min X <= xc < max X and
            # min Y <= yc < max Y can be inside.
            i_lo = max(first_centre(int(min(x0.min(), x1.min())), 1), 0)
            i_hi = min(first_centre(int(max(x0.max(), x1.max())), 1), width)
            j_lo = max(first_centre(int(min(y0.min(), y1.min())), 1), 0)
            j_hi = min(first_centre(int(max(y0.max(), y1.max())), 1), height)
            if i_lo >= i_hi or j_lo >= j_hi:
                continue
            xc = SUBPIXEL_SCALE * np.arange(i_lo, i_hi, dtype=np.int64) + HALF
            rows_per_block = max(1, BLOCK_PIXELS // (i_hi - i_lo))
            for jb in range(j_lo, j_hi, rows_per_block):
                je = min(jb + rows_per_block, j_hi)
                yc = SUBPIXEL_SCALE * np.arange(jb, je, dtype=np.int64) + HALF
                inside = self._inside(x0, y0, x1, y1, xc, yc, int(polygons.rule[p]))
                rows, starts, ends = mask_runs(inside)
                out[0].append(np.full(rows.shape[0], p, dtype=np.int64))
                out[1].append(rows + jb)
                out[2].append(starts + i_lo)
                out[3].append(ends + i_lo)
        return concat_spans(*out)

    @staticmethod
    def _inside(x0, y0, x1, y1, xc, yc, rule) -> np.ndarray:
        """Boolean (len(yc), len(xc)) block: is each centre inside?"""
        winding = np.zeros((yc.shape[0], xc.shape[0]), dtype=np.int64)
        for xs, ys, xe, ye in zip(x0.tolist(), y0.tolist(), x1.tolist(), y1.tolist()):
            if ys == ye:
                continue  # a horizontal edge never meets a ray: min(y) <= yc < max(y) fails
            # Orient the edge upward: (xa, ya) is the lower endpoint.
            up = ye > ys
            xa, ya, xb, yb = (xs, ys, xe, ye) if up else (xe, ye, xs, ys)
            in_band = (ya <= yc) & (yc < yb)  # the ray's height is within the edge
            if not in_band.any():
                continue
            # crossing x > xc, multiplied through by (yb - ya) > 0
            right = (xa - xc)[None, :] * (yb - ya) + (yc - ya)[:, None] * (xb - xa) > 0
            crosses = in_band[:, None] & right
            winding += crosses if up else -crosses.astype(np.int64)
        if rule == EVEN_ODD:
            return (winding & 1) == 1  # the crossing count's parity: sum of +-1 has the same parity
        return winding != 0
