"""The built-in stages of the 2D half of the pipeline, registered as a plugin.

Like pytest's built-in plugins, the core's stage definitions are registered
through the same hook (:func:`workbench.hookspecs.workbench_stages`) that a
third-party plugin would use to add a stage.  Each stage's contract lives in
its own module: data types (struct-of-arrays batches), the implementation
protocol, and the single validation entry point that checks inputs once.
"""

from ..hookspecs import hookimpl
from ..registry import StageSpec


@hookimpl
def workbench_stages():
    return [
        StageSpec("line", "Line rasterization",
                  "Integer pixel endpoints to the pixels of the line, one per major-axis step "
                  "(Angel & Shreiner 6.8-6.9).",
                  "workbench.stages.line", reference="line/bresenham@reference"),
        StageSpec("line_aa", "Antialiased line rasterization",
                  "Integer pixel endpoints to pixels with coverage in (0, 1] (Wu 1991; textbook 6.12).",
                  "workbench.stages.line_aa", reference="line_aa/wu@reference"),
        StageSpec("clip", "Line clipping",
                  "Segments against a 2D window or the homogeneous clip volume (textbook 6.3-6.4).",
                  "workbench.stages.clip", reference="clip/liang_barsky@reference"),
        StageSpec("polyfill", "Polygon fill",
                  "Polygons of several contours to covered pixel spans, odd-even or nonzero rule, "
                  "decided exactly at pixel centres (textbook 6.10).",
                  "workbench.stages.polyfill", reference="polyfill/crossing@reference", default="scanline"),
        StageSpec("triangulate", "Polygon triangulation",
                  "Simple (possibly concave) polygons to triangles (textbook 2.4.4).",
                  "workbench.stages.triangulate", reference="triangulate/ear_clipping@reference"),
        StageSpec("region_fill", "Region (seed) fill",
                  "The connected region of the seed's value, from a seed pixel (textbook 6.10).",
                  "workbench.stages.region_fill", reference="region_fill/flood@reference", default="span"),
    ]
