"""Trilinear (linear-between-mipmaps) texture sampling, OpenCL backend
(Angel & Shreiner 7.5.4; OpenGL 4.6 8.14, GL_LINEAR_MIPMAP_LINEAR).

Computes what :mod:`workbench_plugins.texture.trilinear` computes: the
level of detail ``lambda = log2(max(|d(u,v)/dx|, |d(u,v)/dy|))`` (level-0
texel units, Euclidean lengths) from the derivatives ``ds/dx, dt/dx,
ds/dy, dt/dy``; ``lambda <= 0`` (zero derivatives: ``-inf``) magnifies with
the bilinear sample of level 0; otherwise the bilinear samples of levels
``d = floor(lambda)`` and ``d + 1`` (clamped to the last level) are blended
as ``lo + f (hi - lo)`` with ``f = frac(lambda)`` in float32; at or beyond
the last level its bilinear sample alone.  Kernels ``trilinear_*`` of
``sample.cl``; host side :mod:`._opencl`.

Conventions: one row of derivatives for every sample (``(1, 4)``) has its
lambda computed once on the host by :func:`workbench.stages.texture.lod`
(float64), and the host picks the kernel: one level (the staged RGBA8
bilinear kernel for level 0, else ``level_*``) or two (``blend_*``);
per-sample derivatives are turned into lambda in the kernel in double as ``1/2 log2(max(|.|^2, |.|^2))`` (the same value up to an ulp of
lambda, which moves the continuous blend by about 1e-16; PoCL's double
``hypot`` was 80 % of the kernel's time) and the kernel always takes two
bilinear samples (the second level equal to the first, f = 0, where one
level is meant: ``lo + 0 (lo - lo)`` is ``lo`` exactly).  Tolerance
against the reference and Numba backends: the stage's ``TOLERANCE``
(absolute) on float32 output for texel values of magnitude up to 1, one
level on uint8 output.  An RGBA8 texture sampled to uint8 output takes the
staged ``trilinear_rgba8_*`` kernel instead (every level as RGBA8, levels
>= 1 rounded to the nearest level, float32 lambda from a series log2 and
float32 blends, the Numba twin's arithmetic: see ``sample.cl``), within one
level of the reference.

Degenerate input: zero derivatives magnify (level 0); a texture without
mipmaps or of 1 x 1 texels uses level 0 at every lambda; derivatives so
large that their squares overflow give lambda = inf, the last level.

Complexity: O(P) work items, four or eight texel reads each.

References: L. Williams, "Pyramidal parametrics", SIGGRAPH 1983; Angel &
Shreiner 7.5.4; OpenGL 4.6 core specification 8.14.1-8.14.3.
"""

from __future__ import annotations

from ._opencl import Sampler


class OpenCL(Sampler):
    """Trilinear mipmapped sampling on OpenCL (needs derivatives)."""

    kind = "trilinear"
    mipmapped = True
    name = "texture/trilinear@opencl"
