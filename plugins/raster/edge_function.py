"""Triangle rasterization with integer edge functions (readable reference).

What it computes
----------------
The contract of :mod:`workbench.stages.raster`: every pixel centre a
window-space triangle covers, with its screen barycentrics and depth.  Per
triangle, as in Pineda's parallel algorithm and Angel & Shreiner 6.9-6.11:

1. **Snap** the vertices to the fixed-point grid of 1/256 pixel,
   ``X = rint(256 x)`` (ties to even), int64.
2. **Orient**: twice the signed area ``2A = (p1 - p0) x (p2 - p0)``; a
   zero-area triangle covers nothing; a clockwise one is rasterized as its
   counter-clockwise reordering.
3. **Edge functions** (:func:`edge_setup`): for each input vertex k the
   directed edge opposite it, taken counter-clockwise, a -> b with
   ``(dx, dy) = b - a``; at a centre p (``px = 256 i + 128``)
   ``E_k(p) = dx (py - ay) - dy (px - ax)``, positive inside, and
   ``E_k(p_k) = |2A|``.
4. **Bounding box** of the vertices, reduced to the centres it contains and
   intersected with the scissor.
5. **The half-open (tie) rule**: a centre is covered iff every ``E_k > 0``,
   where an edge with ``dy < 0`` (a *left* edge) or ``dy == 0, dx > 0``
   (a *bottom* edge) also admits ``E_k == 0``.
6. **Barycentrics** in the input vertex order, ``b_k = E_k * r`` with
   ``r = 1.0 / |2A|`` (both in float64: one reciprocal per triangle, one
   product per weight), and the screen-linear depth
   ``z = (b0 z0 + b1 z1) + b2 z2`` evaluated in that order.  Fragments with
   z outside [0, 1] are discarded.

Every backend of every raster variant in this package evaluates these same
floating-point expressions, so their outputs are identical bit for bit.

Conventions
-----------
Coverage is decided in int64 on the snapped vertices; with
``|x|, |y| <= MAX_WINDOW_COORD = 2**21`` every product stays below 2**61.
Fragments come in triangle order, within a triangle by row then column.
Degenerate input: zero-area triangles (on the snapped grid, needles and
points included) cover nothing; triangles outside the scissor give no
fragment; an empty batch gives empty fragments.

Complexity
----------
O(sum of the clipped bounding-box areas): every centre of every box is
tested (NumPy per triangle, Python loop over triangles).

References
----------
J. Pineda, "A parallel algorithm for polygon rasterization", SIGGRAPH 1988.
Angel & Shreiner, *Interactive Computer Graphics*, 6.9-6.11 (rasterization,
polygon rasterization, inside-outside testing); Direct3D's top-left rule,
here bottom-left because window y grows upward.

Examples
--------
Two triangles sharing the diagonal of a 4 x 4 square whose edges pass
through pixel centres: each centre is covered by exactly one of them (the
diagonal's centres go to ``a``, for which it is a left edge), and the
square's right and top edges are out.

>>> from workbench.stages.raster import Scissor, WindowTriangles, rasterize
>>> t = WindowTriangles.from_arrays([[[0.5, 0.5], [4.5, 0.5], [4.5, 4.5]],
...                                  [[0.5, 0.5], [4.5, 4.5], [0.5, 4.5]]])
>>> f = rasterize(Reference(), t, Scissor(0, 0, 6, 5))
>>> grid = np.full((5, 6), "-")
>>> grid[f.j, f.i] = np.where(f.tri == 0, "a", "b")
>>> print("\\n".join("".join(row) for row in grid[::-1]))
------
bbba--
bbaa--
baaa--
aaaa--
>>> f.b[0].tolist(), float(f.z[0])
([1.0, 0.0, 0.0], 0.5)
"""

from __future__ import annotations

import numpy as np

from workbench.stages.raster import SUBPIXEL_SCALE, Fragments3D, Scissor, WindowTriangles

HALF = SUBPIXEL_SCALE // 2


def edge_setup(p: np.ndarray):
    """The three edge functions of one snapped triangle ``p`` (int64 (3, 2)).

    Returns ``(area2, ax, ay, dx, dy, inclusive)`` where ``area2 = |2A|``
    and, for each input vertex k, the arrays (3,) describe the
    counter-clockwise edge opposite it: start ``(ax, ay)``, direction
    ``(dx, dy)``, and whether a centre exactly on it is covered (a left or
    bottom edge).  ``area2 == 0`` (a degenerate triangle: the other values
    are then meaningless) means it covers nothing.
    """
    a2 = int((p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[1, 1] - p[0, 1]) * (p[2, 0] - p[0, 0]))
    k = np.arange(3)
    if a2 >= 0:  # counter-clockwise: edge opposite k runs p[k+1] -> p[k+2]
        a, b = p[(k + 1) % 3], p[(k + 2) % 3]
    else:        # clockwise: the reordering p0, p2, p1 is counter-clockwise
        a, b = p[(k + 2) % 3], p[(k + 1) % 3]
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    inclusive = (dy < 0) | ((dy == 0) & (dx > 0))
    return abs(a2), a[:, 0], a[:, 1], dx, dy, inclusive


def centre_box(p: np.ndarray, scissor: Scissor) -> tuple[int, int, int, int]:
    """Pixels ``[i0, i1) x [j0, j1)`` whose centres lie in the bounding box of
    the snapped triangle ``p``, intersected with the scissor (may be empty)."""
    lo, hi = p.min(axis=0), p.max(axis=0)
    # first centre at or right of lo: ceil((lo - 128) / 256); last at or left of hi
    i0 = max(int(-((HALF - lo[0]) // SUBPIXEL_SCALE)), scissor.x0)
    j0 = max(int(-((HALF - lo[1]) // SUBPIXEL_SCALE)), scissor.y0)
    i1 = min(int((hi[0] - HALF) // SUBPIXEL_SCALE) + 1, scissor.x1)
    j1 = min(int((hi[1] - HALF) // SUBPIXEL_SCALE) + 1, scissor.y1)
    return i0, i1, j0, j1


def weights_and_depth(e: np.ndarray, area2: int, z: np.ndarray):
    """Barycentrics ``b = E * (1 / |2A|)`` (rows of ``e`` (n, 3) int64, input
    vertex order) and depth ``(b0 z0 + b1 z1) + b2 z2``: the one expression
    every backend evaluates."""
    r = 1.0 / float(area2)
    b = e.astype(np.float64) * r
    depth = b[:, 0] * z[0] + b[:, 1] * z[1] + b[:, 2] * z[2]
    return b, depth


def rasterize_triangle(p: np.ndarray, z: np.ndarray, scissor: Scissor):
    """Covered centres of one snapped triangle: ``(i, j, b, z)`` arrays, by
    row then column, or None when it covers nothing (zero area, outside the
    scissor, or every depth outside [0, 1])."""
    area2, ax, ay, dx, dy, inclusive = edge_setup(p)
    if area2 == 0:
        return None
    i0, i1, j0, j1 = centre_box(p, scissor)
    if i0 >= i1 or j0 >= j1:
        return None
    jj, ii = np.mgrid[j0:j1, i0:i1]
    ii, jj = ii.ravel(), jj.ravel()
    px = ii * SUBPIXEL_SCALE + HALF
    py = jj * SUBPIXEL_SCALE + HALF
    # E_k at every centre of the box, one column per input vertex
    e = dx * (py[:, None] - ay) - dy * (px[:, None] - ax)
    inside = np.all((e > 0) | ((e == 0) & inclusive), axis=1)
    if not inside.any():
        return None
    b, depth = weights_and_depth(e[inside], area2, z)
    ok = (depth >= 0.0) & (depth <= 1.0)  # the depth range [0, 1]
    return ii[inside][ok], jj[inside][ok], b[ok], depth[ok]


class Reference:
    """``raster/edge_function@reference``: Python loop over triangles, NumPy
    over each triangle's bounding box."""

    def rasterize(self, tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
        snapped = tris.snapped()
        parts = []
        for t in range(tris.n):
            got = rasterize_triangle(snapped[t], tris.z[t], scissor)
            if got is not None and got[0].size:
                parts.append((np.full(got[0].size, t, np.int64),) + got)
        if not parts:
            return Fragments3D.empty()
        tri, i, j, b, z = (np.concatenate([p[k] for p in parts]) for k in range(5))
        return Fragments3D(tri, i.astype(np.int64), j.astype(np.int64), b, z)
