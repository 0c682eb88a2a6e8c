"""Plugin ``region``: seeded region fill (stage ``region_fill``, Angel & Shreiner 6.10).

Two algorithms, each on the reference (NumPy/Python) and Numba backends:

* ``flood``: pixel-at-a-time flood fill with an explicit stack (the
  textbook's recursion removed; pixels marked when pushed);
* ``span``: scan-line (span) seed fill after Smith's tint fill and
  Heckbert's seed fill (a run at a time, seeds pushed for the rows above
  and below).

All four give the identical mask.  Registering imports nothing heavy.
"""

from workbench.hookspecs import hookimpl
from workbench.registry import Variant


@hookimpl
def workbench_variants():
    return [
        Variant(stage="region_fill", algorithm="flood", backend="reference",
                name="Flood fill, explicit stack (reference)",
                load="workbench_plugins.region.flood:Reference", tags={"exact"},
                description="Pixel-at-a-time flood fill with a Python list as the stack; "
                            "pixels are marked when pushed, so the stack holds at most H*W pixels."),
        Variant(stage="region_fill", algorithm="flood", backend="numba",
                name="Flood fill, explicit stack (Numba)",
                load="workbench_plugins.region.flood_numba:Numba", requires=("numba",), tags={"exact"},
                description="The flood fill in one Numba kernel with a preallocated H*W stack of "
                            "flat pixel indices; in-place fill for 2D integer images."),
        Variant(stage="region_fill", algorithm="span", backend="reference",
                name="Scan-line seed fill (reference)",
                load="workbench_plugins.region.span:Reference", tags={"exact"},
                description="Smith/Heckbert span fill: fill a run, push windows for the rows "
                            "above and below (diagonal extension for 8-connectivity)."),
        Variant(stage="region_fill", algorithm="span", backend="numba",
                name="Scan-line seed fill (Numba)",
                load="workbench_plugins.region.span_numba:Numba", requires=("numba",), tags={"exact"},
                description="The span fill in one Numba kernel with a doubling window stack; "
                            "in-place fill for 2D integer images."),
    ]
