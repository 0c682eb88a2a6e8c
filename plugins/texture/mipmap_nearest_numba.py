"""Nearest-level mipmapped sampling on Numba (see :mod:`.mipmap_nearest`):
lambda per sample in float64 with the reference's formula (``hypot``,
``log2``) so the chosen level agrees, then the blocked float32 bilinear
blend in that level (``mip_kernel``).  Within 1e-5 of the reference (1 level on uint8).
O(P), one parallel pass."""

import numpy as np

from workbench.stages.texture import lod

from . import _kernels_numba as K


class Numba(K.NumbaSampler):
    mipmapped = True

    def run(self, texture, lay, s, t, derivs, wrap, outs):
        if K.nonfinite(s, t, derivs):
            return True
        lam1 = float(lod(texture, derivs[:1])[0])
        K.mip_kernel(True, s, t, np.ascontiguousarray(derivs), lam1, *lay, *wrap, *outs)
        return False
