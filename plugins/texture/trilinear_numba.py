"""Trilinear sampling on Numba (see :mod:`.trilinear` for the mathematics).

Three paths, chosen per call: with one derivative row (one lambda for all
samples) magnification of an RGBA8 texture is the bilinear hot path
(``bilinear_u8_kernel``), and two float32 levels are blended by the blocked
``two_levels_kernel``; otherwise (per-sample derivatives, or level 0 of an
RGBA8 texture blended with level 1) the blocked ``mip_kernel`` computes
lambda per sample as ``0.5 log2(rho^2)``.  The result is continuous in
lambda, so every path agrees with the reference within 1e-5 (1 level on
uint8).  uint8 output of an RGBA8 texture under minification (or with
per-sample derivatives) takes ``trilinear8_kernel`` instead: every level
as RGBA8 words (``prepare_u8_levels``, built once per texture; levels >= 1
rounded to the nearest level), float32 lambda, addresses and blends,
within 0.51 level of the exact value before rounding.  The two RGBA8
kernels check finiteness themselves (``checks_finite``).  O(P), parallel
over chunks of samples."""

import numpy as np

from workbench.stages.texture import lod

from . import _kernels_numba as K


class Numba(K.NumbaSampler):
    mipmapped = True

    def run(self, texture, lay, s, t, derivs, wrap, outs):
        lam1 = float(lod(texture, derivs[:1])[0])  # derivs has one row or P; the boundary checked a single row
        u8out, out_f, out_u = outs
        small = int(lay[5][0]) * int(lay[6][0]) < 2 ** 31  # int32 texel addresses in the fast paths
        if u8out and lay[1] and small and not (derivs.shape[0] == 1 and not lam1 > 0):
            q = K.prepare_u8_levels(texture)
            if q is not None:  # RGBA8 to uint8, minification: every level as RGBA8 words
                t32, is_u8, scale, pyr, off, lw, lh, lmask = lay
                return K.trilinear8_kernel(s, t, np.ascontiguousarray(derivs), lam1, q[0], q[1], lw, lh, lmask,
                                           wrap[0], wrap[1], out_u.view(np.int32)) > 0
        if derivs.shape[0] == 1:  # one lambda for every sample: the level(s) are known here
            t32, is_u8, scale, pyr, off, lw, lh, lmask = lay
            last = len(lw) - 1
            if not lam1 > 0 or last == 0:
                if is_u8 and int(lw[0]) * int(lh[0]) < 2 ** 31:  # magnification of RGBA8: the bilinear hot path
                    return K.bilinear_u8(texture, lay, s, t, wrap, outs) > 0
                k0, k1, f = 0, 0, 0.0
            elif np.floor(lam1) >= last:
                k0, k1, f = last, last, 0.0
            else:
                k0 = int(np.floor(lam1))
                k1, f = k0 + 1, lam1 - k0
            if not (k0 == 0 and is_u8) and int(lw[k0]) * int(lh[k0]) < 2 ** 31:
                if K.nonfinite(s, t):
                    return True
                K.two_levels_kernel(s, t, pyr, off[k0], lw[k0], lh[k0], lmask[k0, 0], lmask[k0, 1],
                                    off[k1], lw[k1], lh[k1], lmask[k1, 0], lmask[k1, 1], np.float32(f),
                                    wrap[0], wrap[1], *outs)
                return False
        if K.nonfinite(s, t, derivs):
            return True
        K.mip_kernel(False, s, t, np.ascontiguousarray(derivs), lam1, *lay, *wrap, *outs)
        return False
