"""Guard-band triangle clipping: near plane and guard band only (readable reference).

What it computes
----------------
Most triangles that cross the sides of the view volume need no clipping:
the rasterizer scissors them to the viewport and discards fragments whose
depth lies outside [0, 1] (workbench.stages.raster).  Only two things must
be clipped geometrically:

* the **near plane** w + z >= 0: in front of it w > 0 for a perspective
  projection, so nothing behind the eye (w <= 0) reaches the division;
* the **guard band** |x| <= gx w, |y| <= gy w (``GuardBand``, NDC
  half-widths >= 1, chosen so that window coordinates stay within
  ``MAX_WINDOW_COORD``, where the rasterizer's fixed-point arithmetic is
  exact).  Together they imply w >= 0.

So each triangle is

1. **trivially rejected** when its three vertices lie strictly outside one
   of the six *real* clip planes (near, far, left, right, bottom, top: the
   triangle cannot be visible; this also drops triangles wholly beyond the
   far plane or wholly outside the viewport yet inside the band);
2. **trivially accepted** (passed through unchanged) when all three lie
   inside the near plane and the guard band: the common case;
3. otherwise clipped by Sutherland-Hodgman (Sutherland & Hodgman 1974)
   against the planes near (w + z), left (gx w + x), right (gx w - x),
   bottom (gy w + y), top (gy w - y), in that order, with exactly the
   polygon clipper, intersection rule (from the end nearer the plane,
   t = d(A) / (d(A) - d(B)), attributes interpolated with the position's t), snapping,
   clamping, merging and fanning of :mod:`.sutherland_hodgman`.  With
   gx = gy = 1 the band planes are the side planes, so the result is the
   Sutherland-Hodgman clip without the far plane.

The far plane is never clipped (the rasterizer's depth-range test does its
work); outputs satisfy z >= -w, |x| <= gx w, |y| <= gy w (with the rounded
products gx w, gy w) and **w >= 2**-1022 > 0**: a polygon with a vertex of
smaller w (which the band allows only at x = y = 0, a point whose
projection makes the piece edge-on) is dropped, so the rasterizer never
sees inv_w <= 0 or an infinite 1 / w.

Degenerate input: as for Sutherland-Hodgman (consecutive equal vertices
merged, fewer than 3 left: dropped; zero-area pieces of distinct vertices
kept); an empty batch gives an empty result.  A ``GuardBand`` with a
half-width that is not finite or below 1 is refused (``InputError``
naming ``guard``).

Complexity: O(1) per trivially accepted or rejected triangle (33 plane
tests at most), O(planes x vertices) per clipped one (at most 8 vertices,
6 triangles in exact arithmetic); Python loops here.

References
----------
Sutherland & Hodgman, CACM 17(1), 1974; Blinn & Newell, SIGGRAPH 1978;
Angel & Shreiner 6.3-6.5; the guard band as in hardware rasterizers (e.g.
Microsoft Direct3D's "guard band" clipping caps).

Examples
--------
A triangle crossing the right side is passed through unclipped (the
rasterizer scissors it); one straddling the near plane is clipped there.

>>> from workbench.stages.tri_clip import ClipTriangles, GuardBand, clip
>>> t = ClipTriangles.from_arrays([[[0, 0, 0, 1], [3, 0, 0, 1], [0, 0.5, 0, 1]],
...                                [[0, 0, -3, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]]])
>>> out = clip(Reference(), t, GuardBand(8, 8))
>>> out.source.tolist()
[0, 1, 1]
>>> out.xyzw[1:, :, 2].tolist()  # z of the near-clipped pieces: z = -w = -1 on the plane
[[-1.0, 0.0, 0.0], [-1.0, 0.0, -1.0]]
"""

from __future__ import annotations

import math

from workbench.errors import InputError
from workbench.stages.tri_clip import ClipTriangles, GuardBand

from .sutherland_hodgman import FRUSTUM_PLANES, clip_batch


def check_guard(guard: GuardBand) -> tuple[float, float]:
    """(gx, gy) as floats; refuse non-finite half-widths or ones below 1."""
    try:
        gx, gy = float(guard.gx), float(guard.gy)
    except (TypeError, ValueError):
        raise InputError("guard", f"half-widths must be numbers, got {guard!r}") from None
    for name, g in (("gx", gx), ("gy", gy)):
        if not math.isfinite(g) or g < 1.0:
            raise InputError("guard", f"{name} must be finite and >= 1, got {g!r}")
        if g > 2.0 ** 64:
            raise InputError("guard", f"{name} = {g:g} is too large (limit 2**64)")
    return gx, gy


def guard_band_planes(gx: float, gy: float) -> tuple:
    """The planes clipped against, in order: near, then the band's four sides."""
    return (("near", 2, 1.0, 1.0),
            ("guard left", 0, 1.0, gx), ("guard right", 0, -1.0, gx),
            ("guard bottom", 1, 1.0, gy), ("guard top", 1, -1.0, gy))


class Reference:
    """Guard-band clipping (near plane + band), one triangle at a time in Python."""

    def clip(self, tris: ClipTriangles, guard: GuardBand) -> ClipTriangles:
        """Clip a validated batch: trivial reject on the six real planes, then
        Sutherland-Hodgman against the near plane and the guard band."""
        gx, gy = check_guard(guard)
        return clip_batch(tris, guard_band_planes(gx, gy), reject_planes=FRUSTUM_PLANES)
