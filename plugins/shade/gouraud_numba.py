"""Gouraud shading, Numba backend: the shared lighting kernel (``_lighting_numba``)
run once per vertex; the pipeline interpolates the colours (Angel & Shreiner 5.5).

Same results as :mod:`.gouraud` within ``TOLERANCE`` (1e-12 relative, see
``_lighting_numba``); O(V L) in one parallel kernel over the vertices.
Degenerate input: zero-length normals and non-finite points are an
``InputError``; an empty batch gives (0, 3).
"""

from ._lighting_numba import NumbaLighting


class Numba(NumbaLighting):
    """Gouraud shading (frequency "vertex") on the Numba lighting kernel."""

    frequency = "vertex"
