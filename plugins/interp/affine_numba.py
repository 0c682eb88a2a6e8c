"""Affine attribute interpolation on Numba (see :mod:`workbench_plugins.interp.affine`
for the mathematics): weights and weighted sum fused in one parallel pass
over the pixels, and the gather-free paths that evaluate the barycentrics
from the snapped vertices (:mod:`._kernels_numba`).  Agrees with the
reference within 1e-12 relative (summation order).  O(P K)."""

from ._kernels_numba import NumbaInterp


class Numba(NumbaInterp):
    perspective = False
