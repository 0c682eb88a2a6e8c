"""Plugin clip: line-segment clipping against a 2D window or the homogeneous
clip volume (Angel & Shreiner 6.3-6.4; contract: workbench.stages.clip).

Two algorithms, each on a readable Python reference and a Numba backend
that compiles the reference's own per-segment functions (bit-identical):

* ``clip/liang_barsky``: the parametric algorithm (Liang & Barsky 1984),
  the stage's reference; in 4D on the Blinn-Newell boundary coordinates.
* ``clip/cohen_sutherland``: outcodes, trivial accept / reject and bounded
  subdivision (Cohen & Sutherland 1967; Blinn & Newell 1978 in 4D).

Registering imports nothing heavy: implementations load on first use.
"""

from workbench.hookspecs import hookimpl
from workbench.registry import Variant


@hookimpl
def workbench_variants():
    return [
        Variant(stage="clip", algorithm="liang_barsky", backend="reference",
                name="Liang-Barsky (reference)",
                load="workbench_plugins.clip.liang_barsky:Reference",
                description="Parametric clipping: each boundary is p_k t <= q_k; t0 = max over "
                            "entering edges, t1 = min over leaving ones (Liang & Barsky 1984; textbook "
                            "6.4). 4D on the six boundary coordinates w +- x, w +- y, w +- z. One "
                            "segment at a time in Python: the readable baseline."),
        Variant(stage="clip", algorithm="liang_barsky", backend="numba",
                name="Liang-Barsky (Numba)",
                load="workbench_plugins.clip.liang_barsky_numba:Numba", requires=("numba",),
                description="The reference's per-segment functions compiled with Numba inside one "
                            "prange kernel over the batch; bit-identical to the reference."),
        Variant(stage="clip", algorithm="cohen_sutherland", backend="reference",
                name="Cohen-Sutherland (reference)",
                load="workbench_plugins.clip.cohen_sutherland:Reference",
                description="Outcodes, trivial accept / reject, then subdivision against one violated "
                            "boundary at a time, intersections from the original parameterisation, "
                            "each endpoint handling each boundary at most once (textbook 6.4; "
                            "Blinn & Newell 1978 in 4D). Python, one segment at a time."),
        Variant(stage="clip", algorithm="cohen_sutherland", backend="numba",
                name="Cohen-Sutherland (Numba)",
                load="workbench_plugins.clip.cohen_sutherland_numba:Numba", requires=("numba",),
                description="The reference's per-segment functions compiled with Numba inside one "
                            "prange kernel over the batch; bit-identical to the reference."),
    ]


@hookimpl(specname="workbench_variants")
def workbench_opencl_variants():
    """The OpenCL backends (issue 5): same algorithms, bit-identical, one work item per segment."""
    return [
        Variant(stage="clip", algorithm="liang_barsky", backend="opencl",
                name="Liang-Barsky (OpenCL)",
                load="workbench_plugins.clip.liang_barsky_opencl:OpenCL", requires=("pyopencl",), check="workbench.opencl:variant_unavailable_reason",
                description="The Numba kernel's branch-free Liang-Barsky as an OpenCL kernel, one "
                            "work item per segment, float64 without contraction; bit-identical to "
                            "the reference (tolerance 0)."),
        Variant(stage="clip", algorithm="cohen_sutherland", backend="opencl",
                name="Cohen-Sutherland (OpenCL)",
                load="workbench_plugins.clip.cohen_sutherland_opencl:OpenCL", requires=("pyopencl",), check="workbench.opencl:variant_unavailable_reason",
                description="The reference's outcode subdivision as an OpenCL kernel, one work item "
                            "per segment; bit-identical to the reference (tolerance 0)."),
    ]
