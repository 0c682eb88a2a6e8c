"""Triangle rasterization by scan lines (readable reference).

What it computes
----------------
Exactly the fragments of :mod:`.edge_function` (the contract of
:mod:`workbench.stages.raster`), found one scan line at a time as in
Angel & Shreiner 6.10: for each scan line through the centres of row j
(``yc = j + 1/2``) the triangle covers the span ``[x_left, x_right)`` of
pixel columns, computed exactly from the snapped integer edges.

With the triangle taken counter-clockwise and ``E(p) = C - dy px`` the edge
function of edge a -> b along the scan line (``C = dx (py - ay) + dy ax``,
fixed point, ``px = 256 i + 128``):

* a **left** edge (``dy < 0``, the interior to its right) admits the centres
  with ``E >= 0`` (on the edge: in), i.e. ``i >= ceil((-C - 128 m) / (256 m))``
  with ``m = -dy``: it raises ``x_left``;
* a **right** edge (``dy > 0``) admits ``E > 0`` (on the edge: out), i.e.
  ``i < ceil((C - 128 dy) / (256 dy))``: it lowers ``x_right``;
* a **horizontal** edge admits the whole row or none of it: a bottom edge
  (``dx > 0``) iff ``C >= 0``, a top edge (``dx < 0``) iff ``C > 0``.

The ceilings are exact integer divisions, so the spans are exactly the
centres the three edge functions cover under the half-open rule, and the
span's pixels get the very barycentrics and depth the edge-function variant
computes (:func:`.edge_function.weights_and_depth` on the same integer
``E_k``): the two algorithms' fragments are identical bit for bit.

Conventions
-----------
As :mod:`.edge_function`: snapped vertices, int64 decisions (Python ints
here), fragments by triangle, then row, then column; depth outside [0, 1]
discarded.  Degenerate input: zero-area triangles cover nothing; an empty
batch gives empty fragments.

Complexity
----------
O(rows + covered pixels) per triangle (three divisions per row), against
O(bounding-box area) for the edge functions; independent of how thin the
triangle is.

References
----------
Angel & Shreiner, *Interactive Computer Graphics*, 6.10 (scan-line fill,
"we replace rays through points with scan lines"), 6.11.
Foley, van Dam, Feiner, Hughes, *Computer Graphics: Principles and
Practice*, 2nd ed., 3.6 (spans between left and right edges, the rule for
edges through pixel centres).

Examples
--------
A triangle with its vertices on pixel centres; the hypotenuse and the top
vertex's row lie on right / top edges and are out, the left and bottom edges in:

>>> from workbench.stages.raster import Scissor, WindowTriangles, rasterize
>>> t = WindowTriangles.from_arrays([[[0.5, 0.5], [5.5, 0.5], [0.5, 3.5]]])
>>> spans(t.snapped()[0], Scissor(0, 0, 8, 5))
[(0, 0, 5), (1, 0, 4), (2, 0, 2)]
>>> f = rasterize(Reference(), t, Scissor(0, 0, 8, 5))
>>> grid = np.full((5, 8), "-")
>>> grid[f.j, f.i] = "#"
>>> print("\\n".join("".join(row) for row in grid[::-1]))
--------
--------
##------
####----
#####---
"""

from __future__ import annotations

import numpy as np

from workbench.stages.raster import SUBPIXEL_SCALE, Fragments3D, Scissor, WindowTriangles

from .edge_function import HALF, centre_box, edge_setup, weights_and_depth


def _ceil_div(a: int, b: int) -> int:
    """ceil(a / b) for b > 0, exactly."""
    return -((-a) // b)


def spans(p: np.ndarray, scissor: Scissor) -> list[tuple[int, int, int]]:
    """The non-empty spans ``(j, x_left, x_right)`` (pixels x_left <= i <
    x_right of row j) of one snapped triangle ``p``, bottom to top, clipped to
    the scissor.  A zero-area triangle has none."""
    area2, ax, ay, dx, dy, _ = edge_setup(p)
    if area2 == 0:
        return []
    i0, i1, j0, j1 = centre_box(p, scissor)
    out = []
    for j in range(j0, j1):
        py = j * SUBPIXEL_SCALE + HALF
        x_left, x_right = i0, i1
        for k in range(3):
            kdx, kdy = int(dx[k]), int(dy[k])
            c = kdx * (py - int(ay[k])) + kdy * int(ax[k])  # E = c - dy px along the row
            if kdy < 0:    # left edge: on it is in
                m = -kdy
                x_left = max(x_left, _ceil_div(-c - HALF * m, SUBPIXEL_SCALE * m))
            elif kdy > 0:  # right edge: on it is out
                x_right = min(x_right, _ceil_div(c - HALF * kdy, SUBPIXEL_SCALE * kdy))
            elif (c < 0) if kdx > 0 else (c <= 0):  # bottom edge in, top edge out
                x_right = x_left
        if x_left < x_right:
            out.append((j, x_left, x_right))
    return out


class Reference:
    """``raster/scanline@reference``: Python loops over triangles and rows,
    NumPy over each span."""

    def rasterize(self, tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
        snapped = tris.snapped()
        parts = []
        for t in range(tris.n):
            p = snapped[t]
            area2, ax, ay, dx, dy, _ = edge_setup(p)
            for j, x_left, x_right in spans(p, scissor):
                ii = np.arange(x_left, x_right, dtype=np.int64)
                px = ii * SUBPIXEL_SCALE + HALF
                py = j * SUBPIXEL_SCALE + HALF
                e = dx * (py - ay) - dy * (px[:, None] - ax)  # E_k along the span
                b, z = weights_and_depth(e, area2, tris.z[t])
                ok = (z >= 0.0) & (z <= 1.0)
                n = int(ok.sum())
                if n:
                    parts.append((np.full(n, t, np.int64), ii[ok], np.full(n, j, np.int64), b[ok], z[ok]))
        if not parts:
            return Fragments3D.empty()
        return Fragments3D(*(np.concatenate([p[k] for p in parts]) for k in range(5)))
