"""The z-buffer algorithm, Numba backend (Angel & Shreiner 6.11).

Computes exactly what :mod:`.zbuffer` computes, bit for bit:

* When the raster implementation has a fused ``resolve`` (rasterize and
  depth-test in one pass, e.g. ``raster/edge_function@numba``), it is used
  through :func:`workbench.stages.raster.resolve`; the raster stage's
  contract requires it to equal rasterize + resolve_fragments exactly.
* Otherwise the fragments are rasterized and resolved by one Numba kernel,
  a single pass in fragment order: per fragment, compare the quantised
  depth with the stored one (``less``) and store on success, so ties keep
  the earlier fragment, which is the earlier triangle (fragments come in
  triangle order).  Depths are quantised once, vectorised, by
  :func:`workbench.stages.raster.quantize_depth` (the very function the
  reference uses), so stored values are identical.

Degenerate input: empty batches and scissors give an empty visibility.
Complexity: O(F) for F fragments, an (H, W) buffer; no Python loop over
fragments or triangles.  References: Catmull 1974; Angel & Shreiner 6.11.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages import raster as raster_stage
from workbench.stages.raster import (DepthTest, Scissor, Visibility, WindowTriangles, depth_clear_value,
                                     quantize_depth)

from ._common import check_frame


@numba.njit(cache=True, nogil=True)
def _zbuffer(tri, ii, jj, b, zq, out_tri, out_b, out_z):
    """The z-buffer loop over fragments in order: compare (less) and store."""
    for f in range(tri.shape[0]):
        i, j = ii[f], jj[f]
        if zq[f] < out_z[j, i]:
            out_z[j, i] = zq[f]
            out_tri[j, i] = tri[f]
            out_b[j, i, 0] = b[f, 0]
            out_b[j, i, 1] = b[f, 1]
            out_b[j, i, 2] = b[f, 2]


def resolve_depth(frags, width: int, height: int, depth: DepthTest) -> Visibility:
    """The z-buffer over a fragment batch (Numba kernel); equals resolve_fragments."""
    code = depth.code
    vis = Visibility.empty(width, height, depth_clear_value(code))
    if frags.n:
        _zbuffer(frags.tri, frags.i, frags.j, np.ascontiguousarray(frags.b),
                 quantize_depth(frags.z, code), vis.tri, vis.b, vis.z)
    return vis


class Numba:
    """The z-buffer: the raster stage's fused resolve, else a Numba resolve kernel."""

    needs_depth_buffer = True

    def visible(self, tris: WindowTriangles, raster, scissor: Scissor, width: int, height: int,
                depth: DepthTest) -> tuple[Visibility, WindowTriangles]:
        check_frame(scissor, width, height)
        if getattr(raster, "resolve", None) is not None:
            return raster_stage.resolve(raster, tris, scissor, width, height, depth), tris
        frags = raster_stage.rasterize(raster, tris, scissor)
        return resolve_depth(frags, width, height, depth), tris
