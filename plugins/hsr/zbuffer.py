"""The z-buffer (depth buffer) algorithm, readable reference (Angel & Shreiner 6.11).

What it computes
----------------
Which triangle each pixel shows: rasterize the batch (the ``raster``
stage), then, fragment by fragment in triangle order, the textbook's
z-buffer loop::

    for each fragment (i, j, z) of each polygon, in order:
        z_q = quantize(z)                      # the buffer's precision
        if z_q < depth[j, i]:                  # depth test "less"
            depth[j, i] = z_q                  # keep the nearer surface
            shown[j, i] = the fragment         # ... and what it shows

Conventions: the depth buffer is cleared to 1.0 (quantised), so a fragment
exactly on the far plane is never drawn; the comparison is strict, so of
two fragments with equal stored depth the earlier one stays (ties keep the
earlier primitive).  The precision is the :class:`DepthTest`'s:
``float32`` (depth rounded to float32), ``fixed24`` / ``fixed16``
(``rint(clamp(z, 0, 1) (2^b - 1))``, OpenGL's unsigned normalised fixed
point) or ``float64``.  ``Visibility.z`` holds the stored (quantised)
values, fixed-point ones as integers in float64, exactly as
:func:`workbench.stages.raster.resolve_fragments`, which this loop equals
bit for bit (tested).  Returns the input batch itself: ``Visibility.tri``
indexes it.

Degenerate input: an empty batch, an empty scissor or zero-area triangles
give no fragments and an empty (all -1) visibility.

Complexity: O(F) for F fragments after rasterization, plus an (H, W)
buffer; a Python loop per fragment (reference speed).

References: Catmull, *A subdivision algorithm for computer display of
curved surfaces*, 1974 (the z-buffer); Angel & Shreiner 6.11 (z-buffer
algorithm); OpenGL 4.6 2.3.5.1 (fixed-point depth), 17.3.4 (depth test).

Examples
--------
Two overlapping triangles, the later one nearer: it wins where they overlap.

>>> from workbench.exact.visibility import ExactRaster
>>> from workbench.stages.hsr import visible
>>> from workbench.stages.raster import DepthTest, Scissor, WindowTriangles
>>> t = WindowTriangles.from_arrays([[[0, 0], [6, 0], [0, 4]], [[1, 0], [6, 0], [6, 4]]],
...                                 z=[[0.6] * 3, [0.3] * 3])
>>> vis, shown = visible(ZBuffer(), t, ExactRaster(), Scissor(0, 0, 6, 4), 6, 4, DepthTest("fixed24"))
>>> vis.tri[::-1]
array([[ 0, -1, -1, -1, -1,  1],
       [ 0,  0, -1, -1,  1,  1],
       [ 0,  0,  0,  1,  1,  1],
       [ 0,  0,  1,  1,  1,  1]])
"""

from __future__ import annotations

from workbench.stages import raster as raster_stage
from workbench.stages.raster import (DepthTest, Scissor, Visibility, WindowTriangles, depth_clear_value,
                                     quantize_depth)

from ._common import check_frame


class ZBuffer:
    """The z-buffer: rasterize, then a per-fragment compare-and-store loop."""

    needs_depth_buffer = True

    def visible(self, tris: WindowTriangles, raster, scissor: Scissor, width: int, height: int,
                depth: DepthTest) -> tuple[Visibility, WindowTriangles]:
        check_frame(scissor, width, height)
        frags = raster_stage.rasterize(raster, tris, scissor)
        code = depth.code
        # Clear the depth buffer to the far plane, the colour ("shown") buffer to nothing.
        vis = Visibility.empty(width, height, depth_clear_value(code))
        z_stored = quantize_depth(frags.z, code)
        for f in range(frags.n):
            i, j = frags.i[f], frags.j[f]
            if z_stored[f] < vis.z[j, i]:  # nearer than what the pixel shows: keep it
                vis.z[j, i] = z_stored[f]
                vis.tri[j, i] = frags.tri[f]
                vis.b[j, i] = frags.b[f]
        return vis, tris
