"""Plugin ``triangulate``: simple polygons to triangles by ear clipping (textbook 2.4.4).

One algorithm, ``ear_clipping`` (Meisters' two ears; exact integer tests on
the fixed-point vertices), on the reference and Numba backends, which
return identical triangles.  Registering imports nothing heavy.
"""

from workbench.hookspecs import hookimpl
from workbench.registry import Variant


@hookimpl
def workbench_variants():
    return [
        Variant(stage="triangulate", algorithm="ear_clipping", backend="reference",
                name="Ear clipping (reference)",
                load="workbench_plugins.triangulate.ear_clipping:Reference", tags={"exact"},
                description="Meisters' ear clipping with the reflex-vertex ear test, O(n^2) per "
                            "polygon, in Python integers on the snapped vertices; zero-area ears "
                            "are cut only where no proper ear exists."),
        Variant(stage="triangulate", algorithm="ear_clipping", backend="numba",
                name="Ear clipping (Numba)",
                load="workbench_plugins.triangulate.ear_clipping_numba:Numba", requires=("numba",),
                tags={"exact"},
                description="The same ear clipping in one Numba kernel over the whole batch "
                            "(int64 on the snapped vertices); identical triangles."),
    ]
