"""Anisotropic sampling on Numba (see :mod:`.anisotropic` for the EXT
formula): per sample the footprint lengths, the probe count N and the
probes' lambda in float64 with the reference's operations (``hypot``,
``ceil``, ``log2``), so N agrees; N trilinear probes (the shared kernel
helpers) averaged in float32.  Within 1e-5 of the reference (1 level on
uint8).  O(P N), N <= 16, one parallel pass."""

import numpy as np

from . import _kernels_numba as K


class Numba(K.NumbaSampler):
    mipmapped = True

    def run(self, texture, lay, s, t, derivs, wrap, outs):
        if K.nonfinite(s, t, derivs):
            return True
        K.anisotropic_kernel(s, t, np.ascontiguousarray(derivs), *lay, *wrap, *outs)
        return False
