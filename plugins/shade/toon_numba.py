"""Toon shading, Numba backend: the shared lighting kernel (``_lighting_numba``)
in its toon mode, per fragment (Angel & Shreiner 5.10; Lake et al., NPAR 2000).

The diffuse factor l.n is quantised to ``min(ceil(B l.n), B) / B`` (B = 4
bands: thresholds 0, 1/4, 1/2, 3/4) and the specular term is on where it
reaches 1/2, exactly as :func:`.toon.toon_lighting`, which it matches within
``TOLERANCE`` (1e-12 relative; the bands are decided on the same bits).
O(F L).  Degenerate input: zero-length normals and non-finite points are an
``InputError``; an empty batch gives (0, 3).
"""

import functools

from ._lighting_numba import NumbaLighting
from .toon import BANDS, THRESHOLD


class Numba(NumbaLighting):
    """Toon shading (frequency "fragment") on the Numba lighting kernel."""

    frequency = "fragment"
    bands = BANDS
    threshold = THRESHOLD

    @property
    def reference_lighting(self):
        from .toon import toon_lighting

        return functools.partial(toon_lighting, bands=self.bands, threshold=self.threshold)
