"""Bilinear texture sampling, OpenCL backend (Angel & Shreiner 7.5.3;
OpenGL 4.6 8.14, GL_LINEAR).

Computes what :mod:`workbench_plugins.texture.bilinear` computes on level
0: ``x = s w - 1/2``, ``i0 = floor(x)``, ``a = frac(x)`` (likewise ``y``,
``j0``, ``b``), the four texels ``i0, i0 + 1`` x ``j0, j0 + 1``, each
index wrapped by its axis's wrap mode, weighted ``(1 - a)(1 - b), a (1 -
b), (1 - a) b, a b``.  Kernels ``bilinear_rgba8_*`` (RGBA8 textures: a
staged kernel, 256 samples per work item, whose address, gather and blend
loops vectorise) and ``bilinear_*`` (float textures) of ``sample.cl``;
host side :mod:`._opencl`.

Conventions: ``x`` is formed in double and the weights rounded to float32;
the blend is the Numba twin's lerp form ``top = T00 + a (T10 - T00)``, ...,
``top + b (bottom - top)`` in float32, RGBA8 texels blended in texel
units with each lerp one fused multiply-add (then x float32(1/255), or
rounded straight to uint8), float textures without fused multiply-add, as
the Numba twin does, so the output is bit-identical to the Numba twin's
(tested), except RGBA8 to uint8, which the Numba twin blends in 16-bit
fixed point (``_kernels_numba._blend8_fixed``; PoCL compiled that
arithmetic to 32-bit lanes, slower than these float32 lerps): within one
level, on under 1% of channels.
Tolerance against the float64 reference: the stage's ``TOLERANCE``
(absolute) on float32 output for texel values of magnitude up to 1, one
level on uint8 output.

Degenerate input: a 1 x 1 texture gives its texel for every coordinate
(all four taps wrap to it); any finite coordinate is valid.

Complexity: O(P) work items, four texel reads each.

References: Angel & Shreiner 7.4-7.5; OpenGL 4.6 core specification 8.14.2.
"""

from __future__ import annotations

from ._opencl import Sampler


class OpenCL(Sampler):
    """Bilinear sampling of level 0 on OpenCL (not mipmapped)."""

    kind = "bilinear"
    mipmapped = False
    name = "texture/bilinear@opencl"
