"""Phong shading, Numba backend: the shared lighting kernel (``_lighting_numba``)
run once per fragment on interpolated, renormalised normals (Angel & Shreiner 5.5, 5.10).

Same results as :mod:`.phong` within ``TOLERANCE`` (1e-12 relative, see
``_lighting_numba``); O(F L) in one parallel kernel over the fragments, the
normalisation of the interpolated normal fused into it.  Degenerate input:
zero-length normals and non-finite points are an ``InputError``; an empty
batch gives (0, 3).
"""

from ._lighting_numba import NumbaLighting


class Numba(NumbaLighting):
    """Phong shading (frequency "fragment") on the Numba lighting kernel."""

    frequency = "fragment"
