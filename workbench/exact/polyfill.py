"""Exact reference and error metrics for the ``polyfill`` stage.

The exact coverage of a polygon is defined on its **snapped** vertices
(docs/conventions.md, "Sampling rule"): every coordinate is rounded to the
fixed-point grid of 1/256 pixel, ties to even (``numpy.rint``).  Here the
snapping is recomputed independently of the variants, with Python's
``round`` on the exact rational value of the float (``round`` of a
:class:`~fractions.Fraction` rounds half to even, and ``x * 256`` is exact
in binary floating point), and the crossing test is evaluated literally in
:class:`~fractions.Fraction` arithmetic: the ray from the centre
(i + 1/2, j + 1/2) towards +x crosses the edge (x0, y0) -> (x1, y1) iff
``min(y0, y1) <= yc < max(y0, y1)`` and the crossing's x,
``x0 + (yc - y0)(x1 - x0) / (y1 - y0)``, is ``> xc``.  Odd-even: inside
iff the count is odd; nonzero: the sum of +1 (y1 > y0) and -1 (y1 < y0)
is not 0.  Slow on purpose: clarity and exactness first.

Snapping error
--------------
The snapped polygon is the one whose coverage every variant must reproduce
exactly; it differs from the float polygon by at most 1/512 pixel in each
coordinate of each vertex (half a fixed-point step; sqrt(2)/512 in
Euclidean distance), see :func:`snapping_error`.  A centre closer than that
to the float polygon's boundary may therefore be covered differently than
the float polygon would suggest; that is the convention, not an error.

Metrics (:func:`score`)
-----------------------
``polygons``
    number of polygons scored.
``pixels_differing``
    the symmetric difference between a variant's coverage and the exact
    mask, summed over polygons (pixels on the canvas).
``pixels_covered_exact``
    pixels covered by the exact masks, summed over polygons.
``error_fraction``
    ``pixels_differing / max(pixels_covered_exact, 1)``.

>>> from workbench.stages.polyfill import Polygons
>>> square = Polygons.from_contours([[[[0.5, 0.5], [2.5, 0.5], [2.5, 2.5], [0.5, 2.5]]]])
>>> exact_mask(square, 0, 4, 3).astype(int)[::-1]
array([[0, 0, 0, 0],
       [1, 1, 0, 0],
       [1, 1, 0, 0]])
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..stages import polyfill as stage
from ..stages.polyfill import EVEN_ODD, SUBPIXEL_SCALE, Polygons


def _snap(value: float) -> Fraction:
    """A coordinate on the fixed-point grid, as an exact rational (pixels)."""
    return Fraction(round(Fraction(float(value)) * SUBPIXEL_SCALE), SUBPIXEL_SCALE)


def exact_edges(polygons: Polygons, p: int) -> list[tuple[Fraction, Fraction, Fraction, Fraction]]:
    """The closed edges (x0, y0, x1, y1) of polygon ``p`` on the snapped grid.

    Contours of fewer than 3 vertices contribute no edge (they cover nothing).
    """
    edges = []
    for c in polygons.contours_of(p):
        pts = [(_snap(x), _snap(y)) for x, y in polygons.contour(c).tolist()]
        if len(pts) < 3:
            continue
        for a in range(len(pts)):
            (x0, y0), (x1, y1) = pts[a], pts[(a + 1) % len(pts)]
            edges.append((x0, y0, x1, y1))
    return edges


def _row_crossings(edges, yc: Fraction) -> list[tuple[Fraction, int]]:
    """(x, +-1) for every edge that the horizontal line at yc crosses (half-open in y)."""
    out = []
    for x0, y0, x1, y1 in edges:
        if min(y0, y1) <= yc < max(y0, y1):
            out.append((x0 + (yc - y0) * (x1 - x0) / (y1 - y0), 1 if y1 > y0 else -1))
    return out


def _inside(crossings, xc: Fraction, rule: int) -> bool:
    right = [w for x, w in crossings if x > xc]  # crossings the ray towards +x meets
    if rule == EVEN_ODD:
        return len(right) % 2 == 1
    return sum(right) != 0


def exact_inside(polygons: Polygons, p: int, i: int, j: int) -> bool:
    """Is the centre of pixel (i, j) inside polygon ``p`` (exact crossing test)?"""
    edges = exact_edges(polygons, p)
    return _inside(_row_crossings(edges, Fraction(2 * j + 1, 2)), Fraction(2 * i + 1, 2),
                   int(polygons.rule[p]))


def exact_mask(polygons: Polygons, p: int, width: int, height: int) -> np.ndarray:
    """Boolean (height, width) mask of the centres inside polygon ``p``, exactly.

    A polygon with no edge (contours of < 3 vertices) or of zero area gives an
    all-False mask; the canvas clips the coverage.
    """
    out = np.zeros((height, width), dtype=bool)
    edges = exact_edges(polygons, p)
    if not edges:
        return out
    rule = int(polygons.rule[p])
    ys = [y for e in edges for y in (e[1], e[3])]
    xs = [x for e in edges for x in (e[0], e[2])]
    # Rows and columns outside the vertices' range have no centre inside
    # (no crossing, or every crossing on one side); skip them for speed.
    j_lo, j_hi = max(0, int(np.floor(min(ys))) - 1), min(height, int(np.ceil(max(ys))) + 1)
    i_lo, i_hi = max(0, int(np.floor(min(xs))) - 1), min(width, int(np.ceil(max(xs))) + 1)
    for j in range(j_lo, j_hi):
        crossings = _row_crossings(edges, Fraction(2 * j + 1, 2))
        if not crossings:
            continue
        for i in range(i_lo, i_hi):
            out[j, i] = _inside(crossings, Fraction(2 * i + 1, 2), rule)
    return out


def exact_masks(polygons: Polygons, width: int, height: int) -> list[np.ndarray]:
    """:func:`exact_mask` of every polygon of the batch."""
    return [exact_mask(polygons, p, width, height) for p in range(polygons.n_polygons)]


def snapping_error(polygons: Polygons) -> float:
    """Largest |snapped - float| coordinate of the batch, in pixels (<= 1/512)."""
    if polygons.vertices.size == 0:
        return 0.0
    return float(np.abs(polygons.snapped() / SUBPIXEL_SCALE - polygons.vertices).max())


def score(impl, polygons: Polygons, width: int, height: int) -> dict:
    """Score a variant (a :class:`~workbench.registry.Variant` or an
    implementation object) against the exact masks; keys as in the module
    docstring."""
    if hasattr(impl, "implementation") and callable(impl.implementation):
        impl = impl.implementation()
    spans = stage.fill(impl, polygons, width, height)
    spans.check(polygons.n_polygons, width, height)
    differing = covered = 0
    for p in range(polygons.n_polygons):
        exact = exact_mask(polygons, p, width, height)
        got = spans.mask(width, height, p)
        differing += int((exact ^ got).sum())
        covered += int(exact.sum())
    return {
        "polygons": polygons.n_polygons,
        "pixels_differing": differing,
        "pixels_covered_exact": covered,
        "error_fraction": differing / max(covered, 1),
    }
