"""Exact reference and error metrics for the ``raster`` stage.

A triangle's exact coverage is the polyfill stage's exact coverage of the
same snapped triangle (docs/conventions.md, "Sampling rule"): the crossing
test of :mod:`workbench.exact.polyfill`, evaluated in
:class:`~fractions.Fraction` arithmetic on vertices snapped independently
of the variants (Python's ``round`` of the exact rational ``256 x``, ties to
even).  For a triangle the odd-even and nonzero rules agree (its boundary
winds once around every inside point), and the crossing test's ties are the
half-open rule, so the edge-function and scan-line rasterizers must equal
it pixel for pixel; zero-area triangles cover nothing.  The scissor clips
the coverage.  Depth outside [0, 1] is discarded by the rasterizers (the
depth-range part of clipping), so the exact coverage here also drops the
centres whose exact depth ``sum b_k z_k`` (rational barycentrics from the
snapped vertices, the float z_k taken exactly) is outside [0, 1]; a centre
whose computed depth differs from the exact one only by rounding across 0
or 1 is not counted as an error (``depth_ties``).

Metrics (:func:`score`)
-----------------------
``triangles``
    number of triangles scored.
``pixels_differing``
    the symmetric difference between a variant's fragments and the exact
    coverage, summed over triangles (pixels inside the scissor).
``pixels_covered_exact``
    pixels of the exact coverage, summed over triangles.
``error_fraction``
    ``pixels_differing / max(pixels_covered_exact, 1)``.
``max_weight_error``
    the largest |b_k - exact b_k| over the variant's fragments (exact
    rational barycentrics of the centre in the snapped triangle); the
    contract's rounding allows a few ulp.
``depth_ties``
    centres left out of ``pixels_differing`` because their exact depth is
    within 1e-12 of 0 or 1.

Slow on purpose (Python loops over the centres of each bounding box).

>>> from workbench.stages.raster import Scissor, WindowTriangles
>>> t = WindowTriangles.from_arrays([[[0.5, 0.5], [3.5, 0.5], [0.5, 3.5]]])
>>> exact_coverage(t, 0, Scissor(0, 0, 4, 4)).astype(int)[::-1]
array([[0, 0, 0, 0],
       [1, 0, 0, 0],
       [1, 1, 0, 0],
       [1, 1, 1, 0]])
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..stages import raster as stage
from ..stages.polyfill import Polygons
from ..stages.raster import Scissor, WindowTriangles
from .polyfill import exact_inside, exact_mask


def _polygon(tris: WindowTriangles, t: int) -> Polygons:
    return Polygons.from_triangles(tris.xy[t:t + 1])


def exact_barycentrics(tris: WindowTriangles, t: int, i: int, j: int) -> tuple[Fraction, Fraction, Fraction] | None:
    """Exact screen barycentrics (input vertex order) of the centre of pixel
    (i, j) in the snapped triangle ``t``; None for a zero-area triangle."""
    s = [(Fraction(round(Fraction(float(x)) * 256), 256), Fraction(round(Fraction(float(y)) * 256), 256))
         for x, y in tris.xy[t].tolist()]
    (x0, y0), (x1, y1), (x2, y2) = s
    area2 = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    if area2 == 0:
        return None
    px, py = Fraction(2 * i + 1, 2), Fraction(2 * j + 1, 2)

    def e(ax, ay, bx, by):  # positive on the left of a -> b, as the signed area
        return (bx - ax) * (py - ay) - (by - ay) * (px - ax)

    return (e(x1, y1, x2, y2) / area2, e(x2, y2, x0, y0) / area2, e(x0, y0, x1, y1) / area2)


def exact_depth(tris: WindowTriangles, t: int, i: int, j: int) -> Fraction | None:
    """Exact screen-linear depth at the centre of pixel (i, j) in triangle t."""
    b = exact_barycentrics(tris, t, i, j)
    if b is None:
        return None
    return sum(bk * Fraction(float(zk)) for bk, zk in zip(b, tris.z[t].tolist()))


def exact_coverage(tris: WindowTriangles, t: int, scissor: Scissor, depth_range: bool = True) -> np.ndarray:
    """Boolean (scissor.y1, scissor.x1) mask of the centres triangle ``t``
    covers, exactly (the polyfill crossing test), inside the scissor and, with
    ``depth_range``, with exact depth in [0, 1].  Zero area: all False."""
    mask = exact_mask(_polygon(tris, t), 0, scissor.x1, scissor.y1)
    mask[:scissor.y0] = False
    mask[:, :scissor.x0] = False
    if depth_range and mask.any():
        for j, i in zip(*np.nonzero(mask)):
            zt = exact_depth(tris, t, int(i), int(j))
            if zt < 0 or zt > 1:
                mask[j, i] = False
    return mask


def exact_covers(tris: WindowTriangles, t: int, i: int, j: int) -> bool:
    """Does triangle ``t`` cover the centre of pixel (i, j) (crossing test,
    no scissor, no depth range)?  For a few centres of huge triangles."""
    return exact_inside(_polygon(tris, t), 0, i, j)


def score(impl, tris: WindowTriangles, scissor: Scissor) -> dict:
    """Score a variant (a :class:`~workbench.registry.Variant` or an
    implementation object) on ``tris`` inside ``scissor``; keys as in the
    module docstring."""
    if hasattr(impl, "implementation") and callable(impl.implementation):
        impl = impl.implementation()
    frags = stage.rasterize(impl, tris, scissor)
    frags.check(tris, scissor)
    differing = covered = ties = 0
    max_w = 0.0
    for t in range(tris.n):
        exact = exact_coverage(tris, t, scissor)
        sel = frags.tri == t
        got = np.zeros_like(exact)
        got[frags.j[sel], frags.i[sel]] = True
        for j, i in zip(*np.nonzero(exact ^ got)):
            zt = exact_depth(tris, t, int(i), int(j))
            if zt is not None and exact_covers(tris, t, int(i), int(j)) and \
                    (abs(zt) < Fraction(1, 10 ** 12) or abs(zt - 1) < Fraction(1, 10 ** 12)):
                ties += 1
            else:
                differing += 1
        covered += int(exact.sum())
        for k in np.nonzero(sel)[0]:
            b = exact_barycentrics(tris, t, int(frags.i[k]), int(frags.j[k]))
            max_w = max(max_w, max(abs(float(Fraction(float(frags.b[k, q])) - b[q])) for q in range(3)))
    return {
        "triangles": tris.n,
        "pixels_differing": differing,
        "pixels_covered_exact": covered,
        "error_fraction": differing / max(covered, 1),
        "max_weight_error": max_w,
        "depth_ties": ties,
    }
