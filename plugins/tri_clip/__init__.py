"""Plugin tri_clip: triangle clipping in homogeneous clip space (Angel &
Shreiner 6.3-6.5; contract: workbench.stages.tri_clip).

Two algorithms, each on a readable Python reference and a Numba backend
that performs the same float operations (bit-identical output):

* ``tri_clip/sutherland_hodgman``: each triangle clipped as a polygon
  against the six planes of -w <= x, y, z <= w in turn (Sutherland &
  Hodgman 1974), re-fanned; the stage's reference.
* ``tri_clip/guard_band``: only the near plane and a guard band around
  the viewport are clipped, the rest is left to the rasterizer's scissor
  and depth-range test; trivial reject on the real planes.  The default
  for rendering: most triangles pass through with a few comparisons.

Registering imports nothing heavy: implementations load on first use.
"""

from workbench.hookspecs import hookimpl
from workbench.registry import Variant


@hookimpl
def workbench_variants():
    return [
        Variant(stage="tri_clip", algorithm="sutherland_hodgman", backend="reference",
                name="Sutherland-Hodgman (reference)",
                load="workbench_plugins.tri_clip.sutherland_hodgman:Reference",
                description="Each triangle clipped as a polygon against near, far, left, right, bottom, "
                            "top in turn (closed half-spaces, intersections from the end nearer the plane, "
                            "attributes with the position's t, snapped onto the plane), re-fanned from "
                            "its first vertex (Sutherland & Hodgman 1974; textbook 6.5). Python, one "
                            "triangle at a time: the readable baseline."),
        Variant(stage="tri_clip", algorithm="sutherland_hodgman", backend="numba",
                name="Sutherland-Hodgman (Numba)",
                load="workbench_plugins.tri_clip.sutherland_hodgman_numba:Numba", requires=("numba",),
                description="The same clipping in one Numba kernel over the batch, with trivial accept "
                            "(copy) and trivial reject paths; bit-identical to the reference."),
        Variant(stage="tri_clip", algorithm="guard_band", backend="reference",
                name="Guard band (reference)",
                load="workbench_plugins.tri_clip.guard_band:Reference", tags={"guard_band"},
                description="Trivial reject on the six real planes; otherwise clip only against the "
                            "near plane and the guard band |x| <= gx w, |y| <= gy w (which keeps window "
                            "coordinates within MAX_WINDOW_COORD); the rasterizer scissors the rest. "
                            "Python, one triangle at a time."),
        Variant(stage="tri_clip", algorithm="guard_band", backend="numba",
                name="Guard band (Numba)",
                load="workbench_plugins.tri_clip.guard_band_numba:Numba", requires=("numba",),
                tags={"guard_band"},
                description="The guard-band clip in the Sutherland-Hodgman Numba kernel: most "
                            "triangles take the trivial-accept path (outcode tests and a copy); "
                            "bit-identical to the reference."),
    ]
