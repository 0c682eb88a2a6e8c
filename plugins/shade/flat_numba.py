"""Flat shading, Numba backend: the shared lighting kernel (``_lighting_numba``)
run once per polygon, at its centroid with its face normal (Angel & Shreiner 5.5).

Same results as :mod:`.flat` within ``TOLERANCE`` (1e-12 relative, see
``_lighting_numba``); O(P L) in one parallel kernel over the polygons.
Degenerate input: zero-length normals and non-finite points are an
``InputError``; an empty batch gives (0, 3).
"""

from ._lighting_numba import NumbaLighting


class Numba(NumbaLighting):
    """Flat shading (frequency "primitive") on the Numba lighting kernel."""

    frequency = "primitive"
