"""Perspective attribute interpolation on Numba (see :mod:`workbench_plugins.interp.perspective`
for the mathematics): weights and weighted sum fused in one parallel pass
over the pixels.  Agrees with the reference within 1e-12 relative (summation
order).  O(P K)."""

from ._kernels_numba import interpolate_visible, run_interpolate, run_interpolate_indexed, run_weights


class Numba:
    def weights(self, b, inv_w):
        return run_weights(b, inv_w, True)

    def interpolate(self, b, inv_w, attrs):
        return run_interpolate(b, inv_w, attrs, True)

    def interpolate_indexed(self, tri, b, inv_w, attrs):
        return run_interpolate_indexed(tri, b, inv_w, attrs, True)

    def interpolate_visible(self, tri, b, inv_w, attrs, out):
        if tri.size:
            interpolate_visible(tri, b, inv_w, attrs, True, out)
