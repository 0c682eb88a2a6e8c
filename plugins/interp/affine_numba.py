"""Affine attribute interpolation on Numba (see :mod:`workbench_plugins.interp.affine`
for the mathematics): weights and weighted sum fused in one parallel pass
over the pixels.  Agrees with the reference within 1e-12 relative (summation
order).  O(P K)."""

import numpy as np

from ._kernels_numba import (interpolate_pixels_edges, interpolate_visible, interpolate_visible_edges,
                             interpolate_visible_image,
                             run_interpolate, run_interpolate_indexed, run_weights)


class Numba:
    def weights(self, b, inv_w):
        return run_weights(b, inv_w, False)

    def interpolate(self, b, inv_w, attrs):
        return run_interpolate(b, inv_w, attrs, False)

    def interpolate_indexed(self, tri, b, inv_w, attrs):
        return run_interpolate_indexed(tri, b, inv_w, attrs, False)

    def interpolate_visible(self, tri, b, inv_w, attrs, out):
        if tri.size:
            interpolate_visible(tri, b, inv_w, attrs, False, out)

    def interpolate_visible_edges(self, tri, S, rs, inv_w, attrs, out):
        if tri.size:
            interpolate_visible_edges(tri, S, rs, inv_w, attrs, False, out)

    def interpolate_pixels_edges(self, pixels, tri, S, rs, width, inv_w, attrs):
        out = np.empty((pixels.shape[0], attrs.shape[2]))
        if pixels.size:
            interpolate_pixels_edges(pixels, tri, S, rs, width, inv_w, attrs, False, out)
        return out

    def interpolate_visible_image(self, tri, S, rs, inv_w, attrs, background, out):
        if tri.size:
            interpolate_visible_image(tri, S, rs, inv_w, attrs, False, background, out)
