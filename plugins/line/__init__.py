"""Plugin ``line``: line rasterizers (stage ``line``) and Wu's antialiased line (stage ``line_aa``).

Algorithms, one module each with its backends beside it:

* ``bresenham`` (:mod:`.bresenham`, :mod:`.bresenham_numba`): integer
  decision variable, all octants, ties to the smaller minor coordinate, so
  exact and reversal symmetric (Angel & Shreiner 6.9).
* ``dda`` and ``dda_float32`` (:mod:`.dda`, :mod:`.dda_numba`): the
  textbook DDA, y accumulated by repeated addition of the slope, rounded
  with floor(y + 0.5), in float64 or float32 (Angel & Shreiner 6.8).
* ``wu`` (:mod:`.wu`, :mod:`.wu_numba`): Xiaolin Wu's antialiased line
  with an integer fractional accumulator (Wu 1991; textbook 6.12).

Registering imports nothing heavy: implementations load from the strings below.
"""

from workbench.hookspecs import hookimpl
from workbench.registry import Variant

_P = "workbench_plugins.line."


@hookimpl
def workbench_variants():
    return [
        Variant(stage="line", algorithm="bresenham", backend="reference",
                name="Bresenham (reference)", load=_P + "bresenham:Reference",
                tags={"exact", "symmetric"},
                description="Bresenham's integer decision-variable algorithm in plain Python; "
                            "ties go to the smaller minor coordinate (reversal symmetric)."),
        Variant(stage="line", algorithm="bresenham", backend="numba",
                name="Bresenham (Numba)", load=_P + "bresenham_numba:Numba",
                requires=("numba",), tags={"exact", "symmetric"},
                description="Bresenham compiled with Numba; draw() writes the frame buffer "
                            "directly, clipped to its major extent."),
        Variant(stage="line", algorithm="dda", backend="reference",
                name="DDA float64 (reference)", load=_P + "dda:Reference",
                description="Textbook DDA: y += m in float64, pixel floor(y + 0.5); equals the "
                            "ideal set up to ties for lines up to 2**16 pixels."),
        Variant(stage="line", algorithm="dda", backend="numba",
                name="DDA float64 (Numba)", load=_P + "dda_numba:Numba", requires=("numba",),
                description="The float64 DDA compiled with Numba."),
        Variant(stage="line", algorithm="dda_float32", backend="reference",
                name="DDA float32 (reference)", load=_P + "dda:Float32Reference",
                tags={"float32"},
                description="The DDA accumulating in float32, to show where float32 fails."),
        Variant(stage="line", algorithm="dda_float32", backend="numba",
                name="DDA float32 (Numba)", load=_P + "dda_numba:Float32Numba",
                requires=("numba",), tags={"float32"},
                description="The float32 DDA compiled with Numba."),
        Variant(stage="line_aa", algorithm="wu", backend="reference",
                name="Wu antialiased (reference)", load=_P + "wu:Reference",
                tags={"antialiased", "symmetric"},
                description="Xiaolin Wu's antialiased line, integer fractional accumulator, "
                            "coverage within half an ulp of exact."),
        Variant(stage="line_aa", algorithm="wu", backend="numba",
                name="Wu antialiased (Numba)", load=_P + "wu_numba:Numba",
                requires=("numba",), tags={"antialiased", "symmetric"},
                description="Wu's line compiled with Numba; draw() blends into the frame buffer."),
    ]


@hookimpl(specname="workbench_variants")
def workbench_opencl_variants():
    """The OpenCL backends (issue 5): same algorithms and pixels, built on first use."""
    return [
        Variant(stage="line", algorithm="bresenham", backend="opencl",
                name="Bresenham (OpenCL)", load=_P + "bresenham_opencl:OpenCL",
                requires=("pyopencl",), check="workbench.opencl:variant_unavailable_reason", tags={"exact", "symmetric"},
                description="Bresenham on OpenCL: rasterize with one work item per segment; draw() "
                            "with one work item per band of rows, segments in order, the decision "
                            "variable started in closed form at the band (race-free plain stores)."),
        Variant(stage="line", algorithm="dda", backend="opencl",
                name="DDA float64 (OpenCL)", load=_P + "dda_opencl:OpenCL", requires=("pyopencl",), check="workbench.opencl:variant_unavailable_reason",
                description="The float64 DDA on OpenCL (cl_khr_fp64, no contraction); draw() by "
                            "bands, each re-running the accumulation from the segment's start."),
        Variant(stage="line", algorithm="dda_float32", backend="opencl",
                name="DDA float32 (OpenCL)", load=_P + "dda_opencl:Float32OpenCL",
                requires=("pyopencl",), check="workbench.opencl:variant_unavailable_reason", tags={"float32"},
                description="The float32 DDA on OpenCL, bit-identical to the float32 reference."),
    ]
