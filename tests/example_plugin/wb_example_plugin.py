"""An example third-party workbench plugin: exact-rounding lines in vectorised NumPy.

For a segment of n = max(|di|, |dj|) steps, pixel k (k = 0..n) of the ideal
line (docs/conventions.md, "Lines") lies at

    i = i0 + round(di * k / n),   j = j0 + round(dj * k / n),

rounding exact halves upwards: floor((2 d k + n) / (2 n)) in integers.  Along
the major axis this is exactly i0 + k (or j0 + k); along the minor axis it is
the row nearest the ideal line, so the result is the ideal set with ties
admitted.  Every pixel of every segment is computed at once with NumPy
integer arithmetic: no Python loop over pixels or segments.

>>> from workbench.stages.line import Segments
>>> f = ExactRounding().rasterize(Segments.from_array([[0, 0, 4, 2]]))
>>> list(zip(f.i.tolist(), f.j.tolist()))
[(0, 0), (1, 1), (2, 1), (3, 2), (4, 2)]
"""

import numpy as np

from workbench.hookspecs import hookimpl
from workbench.registry import Variant
from workbench.stages.line import Fragments


class ExactRounding:
    """Implements the ``line`` stage protocol: ``rasterize(segments) -> Fragments``."""

    def rasterize(self, segments):
        di = segments.i1 - segments.i0
        dj = segments.j1 - segments.j0
        n = np.maximum(np.abs(di), np.abs(dj))          # steps per segment
        counts = n + 1                                   # both endpoints drawn
        starts = np.cumsum(counts) - counts
        prim = np.repeat(np.arange(segments.n, dtype=np.int64), counts)
        k = np.arange(int(counts.sum()), dtype=np.int64) - np.repeat(starts, counts)
        nn = np.repeat(np.maximum(n, 1), counts)         # a zero-length segment has k = 0

        def offset(d):  # round(d k / n), halves upwards, in exact integers
            return (2 * np.repeat(d, counts) * k + nn) // (2 * nn)

        i = np.repeat(segments.i0, counts) + offset(di)
        j = np.repeat(segments.j0, counts) + offset(dj)
        return Fragments(prim, i, j)


@hookimpl
def workbench_variants():
    return [
        Variant(stage="line", algorithm="exact_rounding", backend="numpy",
                name="Exact rounding (vectorised NumPy, example plugin)",
                load="wb_example_plugin:ExactRounding", tags={"exact"},
                description="Rounds the ideal line at every step in integer arithmetic; "
                            "vectorised over all pixels of all segments."),
    ]
