"""Stage ``hsr``: hidden-surface removal (Angel & Shreiner 6.11).

Conventions (docs/conventions.md, "Hidden-surface removal"):

* Z-buffer: depth test ``less`` against a buffer cleared to 1.0, depth
  written at pixel centres with the precision of the :class:`DepthTest`
  (float32, 24-bit or 16-bit fixed point); ties keep the earlier primitive.
* Depth sort (painter's algorithm): an object-space ordering, back to
  front, then drawing in that order with no depth test (the last write
  wins).  The simple variant sorts by each polygon's farthest z; the full
  variant runs the textbook's tests (z-extent overlap, x and y extents,
  which side of each other's plane, projections overlap) and splits
  polygons to break cyclic overlap and penetration.
* Depth sort works on window-space triangles: the projective map from eye
  to window space has w > 0 inside the clip volume, so it preserves planes,
  sidedness and depth order, and sorting there is sorting in eye space.
  A piece of a split triangle is a new row with the same ``source``; its
  vertices' attributes are interpolated perspective-correctly (screen
  weights b_k scaled by inv_w_k, renormalised) and its ``inv_w`` linearly in
  screen space, so shading a piece equals shading its parent.

Protocol (``Variant.load()`` returns it):

``visible(tris: WindowTriangles, raster, scissor: Scissor, width, height,
depth: DepthTest) -> tuple[Visibility, WindowTriangles]``
    ``raster`` is the implementation of the ``raster`` stage (call it
    through :func:`workbench.stages.raster.resolve`).  Returns what each
    pixel shows, and the batch ``Visibility.tri`` indexes (the input
    itself for the z-buffer; the sorted, possibly split, batch for depth
    sort).  ``needs_depth_buffer`` (class attribute, bool) says whether
    the variant allocates a depth buffer.

Reference (:mod:`workbench.exact.visibility`): the nearest surface at each
pixel centre, exact (rationals), with the z-buffer's tie rule; the error
of a variant is the fraction of pixels whose visible *source* primitive
differs from it.
"""

from __future__ import annotations

from ..errors import InputError
from .raster import DepthTest, Scissor, Visibility, WindowTriangles


def visible(impl, tris: WindowTriangles, raster, scissor: Scissor, width: int, height: int,
            depth: DepthTest | None = None) -> tuple[Visibility, WindowTriangles]:
    """Stage boundary: validate once, then call the implementation."""
    if not isinstance(tris, WindowTriangles):
        raise InputError("triangles", f"must be WindowTriangles, got {type(tris).__name__}")
    if not isinstance(scissor, Scissor):
        raise InputError("scissor", f"must be a Scissor, got {type(scissor).__name__}")
    width, height = int(width), int(height)
    if width < 0 or height < 0:
        raise InputError("frame", f"size must be >= 0, got {width}x{height}")
    if scissor.x1 > width or scissor.y1 > height:
        raise InputError("scissor", f"{scissor} exceeds the {width}x{height} frame buffer")
    if depth is None:
        depth = DepthTest()
    if not isinstance(depth, DepthTest):
        raise InputError("depth", f"must be a DepthTest, got {type(depth).__name__}")
    tris.checked()
    vis, out = impl.visible(tris, raster, scissor, int(width), int(height), depth)
    return vis, out
