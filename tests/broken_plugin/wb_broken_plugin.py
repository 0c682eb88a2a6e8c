"""A deliberately broken third-party workbench plugin, for the tests of ``workbench check-plugin``.

It is *not* on the test suite's plugin path (tests/conftest.py loads only
tests/example_plugin), so the normal registry never sees it; the tests of
tests/test_checkplugin.py point ``check-plugin`` at this file or module.
Its two variants break documented conventions (docs/conventions.md) in
ways the conformance suite must catch, with a small failing input:

* ``line/truncating@numpy`` (tagged ``exact``): pixel k of a segment of n
  steps is at ``i0 + trunc(di k / n)``, truncating towards zero instead of
  rounding to the nearest pixel (Angel & Shreiner 6.8), so (0, 0) -> (3, 1)
  draws (2, 0) where the ideal line passes (2, 2/3): one pixel is 2/3 away.
* ``polyfill/closed_right@numpy``: the crossing test (6.10) with ``>=``
  where the half-open rule has ``>``: a centre exactly on an edge counts
  the crossing, so centres on right edges are covered and those on left
  edges are not (the bottom-left rule turned into a right rule).

Both are vectorised NumPy over all pixels; the polygon fill loops over
edges in Python (O(E W H)), which is fine for a test fixture.

>>> from workbench.stages.line import Segments
>>> f = Truncating().rasterize(Segments.from_array([[0, 0, 3, 1]]))
>>> list(zip(f.i.tolist(), f.j.tolist()))
[(0, 0), (1, 0), (2, 0), (3, 1)]
"""

import numpy as np

from workbench.hookspecs import hookimpl
from workbench.registry import Variant
from workbench.stages.line import Fragments
from workbench.stages.polyfill import NONZERO, SUBPIXEL_SCALE, Spans


class Truncating:
    """``line`` protocol: pixel k at p0 + trunc(d k / n) (wrong: the contract rounds)."""

    def rasterize(self, segments):
        di = segments.i1 - segments.i0
        dj = segments.j1 - segments.j0
        n = np.maximum(np.abs(di), np.abs(dj))
        counts = n + 1
        starts = np.cumsum(counts) - counts
        prim = np.repeat(np.arange(segments.n, dtype=np.int64), counts)
        k = np.arange(int(counts.sum()), dtype=np.int64) - np.repeat(starts, counts)
        nn = np.repeat(np.maximum(n, 1), counts)

        def offset(d):  # truncation towards zero: the bug
            q = np.repeat(d, counts) * k
            return np.sign(q) * (np.abs(q) // nn)

        i = np.repeat(segments.i0, counts) + offset(di)
        j = np.repeat(segments.j0, counts) + offset(dj)
        return Fragments(prim, i.astype(np.int64), j.astype(np.int64))


class ClosedRight:
    """``polyfill`` protocol: the crossing test counting crossings at x >= xc (wrong: > xc)."""

    def fill(self, polygons, width, height):
        xy = np.rint(polygons.vertices * SUBPIXEL_SCALE).astype(np.int64)
        yc, xc = np.mgrid[0:height, 0:width] * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
        masks = []
        for p in range(polygons.n_polygons):
            winding = np.zeros((height, width), dtype=np.int64)
            for c in polygons.contours_of(p):
                pts = xy[polygons.contour_start[c]:polygons.contour_start[c + 1]]
                if pts.shape[0] < 3:
                    continue
                for (x0, y0), (x1, y1) in zip(pts.tolist(), np.roll(pts, -1, axis=0).tolist()):
                    if y0 == y1:
                        continue
                    up = y1 > y0
                    xa, ya, xb, yb = (x0, y0, x1, y1) if up else (x1, y1, x0, y0)
                    spans_y = (ya <= yc) & (yc < yb)
                    right = (xa - xc) * (yb - ya) + (yc - ya) * (xb - xa) >= 0   # the bug: >= not >
                    winding += np.where(spans_y & right, 1 if up else -1, 0)
            inside = winding != 0 if polygons.rule[p] == NONZERO else (winding % 2) == 1
            masks.append(inside)
        return Spans.from_masks(masks)


@hookimpl
def workbench_variants():
    return [
        Variant(stage="line", algorithm="truncating", backend="numpy",
                name="Truncating lines (broken on purpose)", load="wb_broken_plugin:Truncating",
                tags={"exact"}, description="Truncates d k / n instead of rounding it: wrong by design."),
        Variant(stage="polyfill", algorithm="closed_right", backend="numpy",
                name="Crossing test covering right edges (broken on purpose)", load="wb_broken_plugin:ClosedRight",
                tags={"exact"}, description="Counts a crossing exactly at the centre: covers right edges."),
    ]
