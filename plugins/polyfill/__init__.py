"""Plugin polyfill: polygon fill by the crossing test and by scan conversion.

Two algorithms (Angel & Shreiner 6.10), each on a readable NumPy/Python
reference backend and a Numba backend; all four are exact and produce
identical spans (coverage decided in integers on the snapped vertices, the
half-open bottom-left rule, odd-even or nonzero per polygon):

* ``polyfill/crossing@reference``, ``@numba``: the inside-outside (crossing
  / winding) test at every pixel centre of each polygon's bounding box.
* ``polyfill/scanline@reference``, ``@numba``: scan conversion with an edge
  table and an active edge list sorted by crossing x; the Numba one steps
  edges with an exact integer DDA and draws spans straight into the frame
  buffer (the fast path).

Registering imports nothing heavy: implementations load on first use.
"""

from workbench.hookspecs import hookimpl
from workbench.registry import Variant


@hookimpl
def workbench_variants():
    return [
        Variant(stage="polyfill", algorithm="crossing", backend="reference",
                name="Crossing test (reference)",
                load="workbench_plugins.polyfill.crossing:Reference", tags={"exact"},
                description="The crossing / winding-number test at every pixel centre of each "
                            "polygon's bounding box, exact in int64, vectorised over pixels with "
                            "NumPy, edges looped in Python. O(edges x bounding-box pixels)."),
        Variant(stage="polyfill", algorithm="crossing", backend="numba",
                name="Crossing test (Numba)",
                load="workbench_plugins.polyfill.crossing_numba:Numba", requires=("numba",),
                tags={"exact"},
                description="The same per-pixel crossing test in one Numba kernel over the batch "
                            "(edges meeting a row gathered once per row)."),
        Variant(stage="polyfill", algorithm="scanline", backend="reference",
                name="Scan conversion (reference)",
                load="workbench_plugins.polyfill.scanline:Reference", tags={"exact"},
                description="Edge table and active edge list, in Python ints: per scan line the "
                            "exact crossings (integer ceiling division) give odd-even or nonzero "
                            "spans. O(rows x active edges), independent of area."),
        Variant(stage="polyfill", algorithm="scanline", backend="numba",
                name="Scan conversion (Numba)",
                load="workbench_plugins.polyfill.scanline_numba:Numba", requires=("numba",),
                tags={"exact"},
                description="Edge table and active edge list in one Numba kernel; edges step from "
                            "row to row with an exact integer DDA (no division per row) and "
                            "draw() writes spans straight into the frame buffer."),
    ]


@hookimpl(specname="workbench_variants")
def workbench_opencl_variants():
    """The OpenCL backend (issue 5): scan conversion, identical spans, built on first use."""
    return [
        Variant(stage="polyfill", algorithm="scanline", backend="opencl",
                name="Scan conversion (OpenCL)",
                load="workbench_plugins.polyfill.scanline_opencl:OpenCL", requires=("pyopencl",), check="workbench.opencl:variant_unavailable_reason",
                tags={"exact"},
                description="The Numba scan conversion (edge table, active edge list, exact integer "
                            "edge DDA) in OpenCL C: fill() one work item per polygon in two passes "
                            "(count, then write at the prefix-sum offsets); draw() one work item "
                            "per band of rows, polygons in order (race-free plain stores)."),
    ]
