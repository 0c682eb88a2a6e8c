"""Fixed-point helpers shared by the polygon-fill references (pure NumPy / Python ints).

Every decision of the stage is made on the snapped vertices
``X = rint(x * 256)``, ``Y = rint(y * 256)`` (8 sub-pixel bits,
:data:`workbench.stages.polyfill.SUBPIXEL_BITS`).  In these units the centre
of pixel (i, j) is ``(256 i + 128, 256 j + 128)``.

The one integer formula every variant relies on: for a crossing (or a
vertex coordinate) at the rational position ``num / den`` (``den > 0``), the
first pixel whose centre lies at or beyond it is

    first_centre(num, den) = min { i : 256 i + 128 >= num / den }
                           = ceil((num - 128 den) / (256 den))
                           = -((128 den - num) // (256 den))

(exact floor division).  Hence the scan lines an upward edge ``ya < yb``
crosses (``ya <= yc < yb``) are ``first_centre(ya, 1) <= j <
first_centre(yb, 1)``, and the pixel centres strictly left of a crossing at
``x`` (those whose ray still meets it) are ``i < first_centre(x)``.

Ranges: ``|X|, |Y| <= 2**30`` (``MAX_COORD = 2**22`` pixels), so every
product of two coordinate differences is below ``2**62`` and the numerators
below stay inside int64 (the Numba backends rely on this).

>>> first_centre(128, 1), first_centre(129, 1), first_centre(384, 1), first_centre(-1, 1)
(0, 1, 1, 0)
>>> first_centre(-129, 1)
-1
"""

from __future__ import annotations

import numpy as np

from workbench.stages.polyfill import SUBPIXEL_SCALE, Polygons, Spans

HALF = SUBPIXEL_SCALE // 2  # 128: a pixel centre's offset in fixed point


def first_centre(num, den):
    """Smallest integer i with ``256 i + 128 >= num / den`` (``den > 0``).

    Works on Python ints (exact, unbounded) and on int64 NumPy arrays (exact
    while ``|num| + 128 den < 2**63``).
    """
    return -((HALF * den - num) // (SUBPIXEL_SCALE * den))


def snapped_xy(polygons: Polygons) -> tuple[np.ndarray, np.ndarray]:
    """The snapped vertices as two int64 arrays ``(X, Y)``."""
    s = polygons.snapped()
    return np.ascontiguousarray(s[:, 0]), np.ascontiguousarray(s[:, 1])


def polygon_edges(polygons: Polygons, p: int, X: np.ndarray, Y: np.ndarray):
    """The edges of polygon ``p`` as four int64 arrays ``x0, y0, x1, y1``.

    Each contour is closed (its last vertex joined to its first).  Contours of
    fewer than 3 vertices are dropped (they cover nothing; their edges would
    cancel anyway).  Degenerate edges are kept; callers drop the horizontal ones.
    """
    xs0, ys0, xs1, ys1 = [], [], [], []
    for c in polygons.contours_of(p):
        s, e = int(polygons.contour_start[c]), int(polygons.contour_start[c + 1])
        if e - s < 3:
            continue
        idx = np.arange(s, e)
        nxt = np.roll(idx, -1)
        xs0.append(X[idx]); ys0.append(Y[idx]); xs1.append(X[nxt]); ys1.append(Y[nxt])
    if not xs0:
        z = np.zeros(0, dtype=np.int64)
        return z, z, z, z
    return tuple(np.concatenate(a) for a in (xs0, ys0, xs1, ys1))


def concat_spans(prims, js, i0s, i1s) -> Spans:
    """Spans from lists of int64 arrays (pieces already in (prim, j, i0) order)."""
    if not prims:
        return Spans.empty()
    return Spans(*(np.ascontiguousarray(np.concatenate(a), dtype=np.int64) for a in (prims, js, i0s, i1s)))


def mask_runs(mask: np.ndarray):
    """Runs of True in each row of a boolean block: ``(row, start, end)`` int64
    arrays in row-major order, each run maximal (so disjoint and non-adjacent)."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    d = np.diff(padded, axis=1)
    rows, starts = np.nonzero(d == 1)
    _, ends = np.nonzero(d == -1)
    return rows.astype(np.int64), starts.astype(np.int64), ends.astype(np.int64)


def span_bound(polygons: Polygons, Y: np.ndarray, height: int) -> int:
    """An upper bound on the number of spans of the batch (for preallocation).

    A span needs two crossings of its row (where it starts and ends), so a
    row crossed by ``n`` edges holds at most ``n // 2`` spans; summing every
    edge's rows on the canvas and halving bounds the whole batch.
    """
    V = Y.shape[0]
    if V == 0:
        return 0
    cs = polygons.contour_start
    nxt = np.arange(1, V + 1)
    nonempty = cs[1:] > cs[:-1]
    nxt[cs[1:][nonempty] - 1] = cs[:-1][nonempty]  # close every contour
    y1 = Y[nxt]
    lo = np.clip(first_centre(np.minimum(Y, y1), 1), 0, height)
    hi = np.clip(first_centre(np.maximum(Y, y1), 1), 0, height)
    return int((hi - lo).sum()) // 2
