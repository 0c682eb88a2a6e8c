"""Cohen-Sutherland outcode line clipping, OpenCL backend (Angel & Shreiner 6.4).

Computes exactly what :mod:`workbench_plugins.clip.cohen_sutherland`
computes, bit for bit: ``cohen_sutherland.cl`` restates its per-segment
functions statement for statement (outcodes top / bottom / right / left,
trivial accept and reject, at most 8 (4D: 12) subdivisions, every
intersection from the original segment, each endpoint handling each
boundary at most once), one work item per segment, and finishes the
endpoints with Liang-Barsky's snap-and-clamp (``clip_common.cl``).

Floating point as in :mod:`.liang_barsky_opencl` (float64, no contraction,
no fast math): stated tolerance 0 (bit-identical; tested).  The outcode
loop is branchy, so work items of one SIMD bundle diverge; PoCL runs them
as scalar loops on the CPU.

Degenerate input: empty batches return empty results without touching
OpenCL; zero-length segments are accepted iff inside.  Complexity: O(N).

References: Cohen and Sutherland (1967) in Newman and Sproull, Principles
of Interactive Computer Graphics, 1973; J. F. Blinn and M. E. Newell,
SIGGRAPH 1978; Angel & Shreiner 6.4.
"""

from __future__ import annotations

from .liang_barsky_opencl import OpenCLClipper


class OpenCL(OpenCLClipper):
    """Cohen-Sutherland on OpenCL, bit-identical to the reference."""

    cl_file = "cohen_sutherland.cl"
    name = "clip/cohen_sutherland@opencl"
