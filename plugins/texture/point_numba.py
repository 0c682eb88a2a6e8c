"""Point sampling on Numba (see :mod:`.point` for the mathematics): one
parallel pass over the samples; an RGBA8 texel is one 32-bit load and, for
uint8 output, one 32-bit store of the texel itself.  The texel indices
equal the reference's (same float64 floor and integer wrap), so the float32
output is bit-identical to the reference's and the uint8 output of an
RGBA8 texture is its texels exactly.  O(P)."""

from . import _kernels_numba as K


class Numba(K.NumbaSampler):
    mipmapped = False

    def run(self, texture, lay, s, t, derivs, wrap, outs):
        if K.nonfinite(s, t):
            return True
        K.point_kernel(s, t, *lay, *wrap, *outs)
        return False
