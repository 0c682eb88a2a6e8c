"""Bilinear sampling on Numba (see :mod:`.bilinear` for the mathematics).

RGBA8 textures take the hot path ``bilinear_u8_kernel``: positions,
weights and texel addresses in float32 / int32 on power-of-two sides
(exact there, see ``_addresses32``; float64 otherwise), a row's two texels
one 64-bit load there (``prepare_pairs``, ``_pair_addresses32``; else a
texel is one 32-bit load), 16-lane vectors (``_wide``); to uint8 the four
channels are blended in 16-bit fixed point, 32 lanes (``_blend8_fixed``:
within 0.03 level of the exact blend, then ``floor(v + 1/2)``, one 32-byte
store per 8 samples), to float32 in float32 in texel units (0..255, lerp
form); ``repeat`` on a power-of-two side is a bit mask.
The kernel counts non-finite coordinates itself (``checks_finite``).
Float textures go through the shared ``bilinear_kernel``.  Indices and
weights come from the same float64 ``x = s n - 1/2`` as the reference,
so the texels are the same; the values agree within 1e-5 (float32
blending), uint8 within 1 level.  O(P), one parallel pass.
"""

from . import _kernels_numba as K


class Numba(K.NumbaSampler):
    mipmapped = False

    def run(self, texture, lay, s, t, derivs, wrap, outs):
        t32, is_u8, scale, pyr, off, lw, lh, lmask = lay
        if is_u8 and int(lw[0]) * int(lh[0]) < 2 ** 31:  # int32 texel addresses; the kernel checks finiteness
            return K.bilinear_u8(texture, lay, s, t, wrap, outs) > 0
        if K.nonfinite(s, t):
            return True
        K.bilinear_kernel(s, t, *lay, *wrap, *outs)
        return False
