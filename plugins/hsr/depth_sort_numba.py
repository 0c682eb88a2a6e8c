"""Depth sort, the simple painter's algorithm, Numba backend (Angel & Shreiner 6.11).

Computes exactly what :mod:`.depth_sort` computes, bit for bit: the order
is descending farthest z with ties painted later-input first (a stable
merge sort on the key inside one kernel), then painting back to front with
the last write winning: the raster stage's fused ``resolve(..., None)``
when it has one, else one Numba kernel over the fragments in order (a
plain store per fragment, no test).

Degenerate input: an empty batch gives an empty visibility; zero-area
triangles paint nothing.  Complexity: O(M log M + F).
References: Newell, Newell and Sancha 1972; Angel & Shreiner 6.11.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.raster import DepthTest, Scissor, Visibility, WindowTriangles

from ._common import check_frame
from .zbuffer_numba import resolve


@numba.njit(cache=True, nogil=True)
def _back_to_front(z):
    """Indices by descending max(z) per row; ties: later row first (stable sort of the reversed rows)."""
    m = z.shape[0]
    key = np.empty(m)
    for t in range(m):
        # reversed rows, so the stable sort puts the later input first among ties
        r = m - 1 - t
        key[t] = -max(z[r, 0], max(z[r, 1], z[r, 2]))
    o = np.argsort(key, kind="mergesort")
    out = np.empty(m, np.int64)
    for k in range(m):
        out[k] = m - 1 - o[k]
    return out


def paint(raster, tris: WindowTriangles, scissor: Scissor, width: int, height: int) -> Visibility:
    """Paint ``tris`` in order, last write wins: the fused resolve or the Numba kernel
    (:func:`.zbuffer_numba.resolve` without a depth test)."""
    return resolve(raster, tris, scissor, width, height, None)


class Numba:
    """Painter's algorithm with a Numba sort and a Numba painting kernel."""

    needs_depth_buffer = False

    def visible(self, tris: WindowTriangles, raster, scissor: Scissor, width: int, height: int,
                depth: DepthTest) -> tuple[Visibility, WindowTriangles]:
        check_frame(scissor, width, height)
        ordered = tris.take(_back_to_front(np.ascontiguousarray(tris.z)))
        return paint(raster, ordered, scissor, width, height), ordered
