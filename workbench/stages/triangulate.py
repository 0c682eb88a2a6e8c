"""Stage ``triangulate``: simple polygons to triangles (textbook 2.4.4, "Triangulation").

The 3D pipeline renders triangles only, so general polygons are split first.

* Input: a :class:`workbench.stages.polyfill.Polygons` batch whose polygons
  each have exactly one contour that is simple (no self-intersection; it may
  be concave; either orientation; repeated and collinear vertices allowed).
  A polygon with several contours raises :class:`InputError`; a contour
  that an implementation finds not simple (no ear can be cut) raises
  :class:`InputError` naming the polygon.
* Output: :class:`Triangulation`: ``tri`` int64 (T, 3) indices into
  ``polygons.vertices``, each triangle counter-clockwise (positive signed
  area, or zero area for collinear vertices), and ``prim`` int64 (T,) the
  polygon it came from, non-decreasing.  A simple polygon of n >= 3
  vertices gives n - 2 triangles whose union is the polygon and whose
  areas sum to its area (zero-area triangles may occur at collinear
  vertices); contours of fewer than 3 vertices give none.

Protocol: ``triangulate(polygons) -> Triangulation``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .polyfill import Polygons


@dataclass(frozen=True)
class Triangulation:
    tri: np.ndarray
    prim: np.ndarray

    @property
    def n(self) -> int:
        return int(self.tri.shape[0])

    def triangles(self, polygons: Polygons) -> np.ndarray:
        """Vertex coordinates (T, 3, 2)."""
        return polygons.vertices[self.tri]

    def check(self, polygons: Polygons, argument: str = "triangulation") -> "Triangulation":
        if not isinstance(self.tri, np.ndarray) or self.tri.dtype != np.int64 or self.tri.ndim != 2 or self.tri.shape[1:] != (3,):
            raise InputError(argument, "tri must be int64 of shape (T, 3)")
        if not isinstance(self.prim, np.ndarray) or self.prim.dtype != np.int64 or self.prim.shape != (self.n,):
            raise InputError(argument, "prim must be int64 of shape (T,)")
        if self.n:
            if self.tri.min() < 0 or self.tri.max() >= polygons.vertices.shape[0]:
                raise InputError(argument, "vertex index out of range")
            if (np.diff(self.prim) < 0).any():
                raise InputError(argument, "prim must be non-decreasing")
        return self


def check_simple_batch(polygons: Polygons) -> None:
    """Refuse multi-contour polygons (holes need bridging, not supported)."""
    if not isinstance(polygons, Polygons):
        raise InputError("polygons", f"must be a Polygons batch, got {type(polygons).__name__}")
    counts = np.diff(polygons.polygon_start)
    if (counts > 1).any():
        p = int(np.argmax(counts > 1))
        raise InputError("polygons", f"polygon {p} has {int(counts[p])} contours; triangulation takes one simple contour per polygon")


def triangulate(impl, polygons: Polygons) -> Triangulation:
    """Validate once (single contours, the fixed-point range) and triangulate."""
    check_simple_batch(polygons)
    return impl.triangulate(polygons.checked())
