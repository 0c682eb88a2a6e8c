"""Depth sort, the simple painter's algorithm: sort by farthest z, paint back to front (reference).

What it computes
----------------
The painter's algorithm of Angel & Shreiner 6.11 without its harder tests:

1. For each triangle its farthest depth ``z_far = max(z_0, z_1, z_2)``
   (window depth grows away from the viewer).
2. Order the triangles back to front: descending ``z_far``.  **Ties**: of
   two triangles with equal ``z_far`` the one later in the input is painted
   first, so the earlier one ends on top -- the z-buffer's and the exact
   reference's tie rule, which makes a stack of coplanar equal-depth
   triangles come out as the z-buffer draws it.
3. Paint in that order with no depth test, the last write winning
   (:func:`workbench.stages.raster.resolve` with ``depth=None``).

The order is right whenever the z-extents of overlapping triangles do not
overlap (e.g. triangles in distinct planes ``z = const``); it fails where
they do and one is not behind the other everywhere (cyclic overlap,
penetration, a long triangle under a short one) -- measured against the
exact reference (:mod:`workbench.exact.visibility`).

Sorting happens in window space, which preserves depth order (the map from
eye space has w > 0 inside the clip volume).  Returns the sorted batch:
``Visibility.tri`` indexes it, ``source`` keeps the scene primitive.
``Visibility.z`` is the interpolated (unquantised) depth of the shown
fragment; no depth buffer is allocated (``needs_depth_buffer = False``) and
the :class:`DepthTest` argument is ignored.  A fragment on the far plane
(z = 1) is painted, unlike with the z-buffer.

Degenerate input: an empty batch gives an empty visibility; zero-area
triangles are sorted like any other and paint nothing.

Complexity: O(M log M) to sort M triangles, then O(F) to paint F fragments.

References: Newell, Newell and Sancha, *A solution to the hidden surface
problem*, ACM 1972; Angel & Shreiner 6.11 (depth sort, painter's algorithm).

Examples
--------
A big far triangle and a small near one on top of it, given front first:

>>> from workbench.exact.visibility import ExactRaster, visible_source
>>> from workbench.stages.hsr import visible
>>> from workbench.stages.raster import Scissor, WindowTriangles
>>> t = WindowTriangles.from_arrays([[[1, 1], [4, 1], [1, 4]], [[0, 0], [6, 0], [0, 6]]],
...                                 z=[[0.2] * 3, [0.7] * 3], source=[10, 11])
>>> vis, shown = visible(DepthSort(), t, ExactRaster(), Scissor(0, 0, 6, 5), 6, 5)
>>> shown.source.tolist()                      # painted in this order
[11, 10]
>>> visible_source(vis, shown)[::-1]
array([[11, -1, -1, -1, -1, -1],
       [11, 11, -1, -1, -1, -1],
       [11, 10, 11, -1, -1, -1],
       [11, 10, 10, 11, -1, -1],
       [11, 11, 11, 11, 11, -1]])
"""

from __future__ import annotations

import numpy as np

from workbench.stages import raster as raster_stage
from workbench.stages.raster import DepthTest, Scissor, Visibility, WindowTriangles

from ._common import check_frame


def back_to_front(tris: WindowTriangles) -> np.ndarray:
    """The painting order: indices by descending farthest z, ties later-input first."""
    z_far = tris.z.max(axis=1)
    index = np.arange(tris.n)
    # lexsort: last key is primary -> -z_far ascending, then -index ascending.
    return np.lexsort((-index, -z_far))


class DepthSort:
    """Painter's algorithm: sort by farthest z, paint back to front, last write wins."""

    needs_depth_buffer = False

    def visible(self, tris: WindowTriangles, raster, scissor: Scissor, width: int, height: int,
                depth: DepthTest) -> tuple[Visibility, WindowTriangles]:
        check_frame(scissor, width, height)
        ordered = tris.take(back_to_front(tris))
        return raster_stage.resolve(raster, ordered, scissor, width, height, None), ordered
