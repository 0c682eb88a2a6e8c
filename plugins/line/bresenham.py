"""Bresenham's line algorithm, readable reference (Angel & Shreiner 6.9).

Computes, for each segment (i0, j0) -> (i1, j1) between integer pixels, one
pixel per step along the major axis (x-major when |di| >= |dj|, else
y-major), the one whose centre is nearest the ideal line between the two
endpoint centres, using only integer additions and a sign test.

Decision variable.  Let A = |major delta|, B = |minor delta| (A >= B) and
let k be the number of minor steps taken by major step t.  Before the pixel
of step t + 1 is chosen, ``D = 2 B (t + 1) - (2 k + 1) A`` is the signed
distance (scaled by 2A) of the ideal line above the midpoint between the two
candidate pixels.  D > 0: take the minor step (D -= 2A); then D += 2B.
It starts at D = 2B - A.  |D| <= 2A, so D fits easily in int64
(|coordinates| <= 2**24).

Tie rule (D == 0, the ideal line exactly halfway between two centres): the
pixel with the **smaller minor coordinate** wins (round half down, in
absolute coordinates).  Because the rule does not depend on the direction
of travel, p0 -> p1 and p1 -> p0 draw the same pixel set (reversal
symmetry), and translating the endpoints translates the pixels.  The
algorithm runs from p0 to p1, so fragments come out in p0 -> p1 order.

Degenerate input: a zero-length segment draws its one pixel; an empty batch
gives empty Fragments.  Complexity: O(max(|di|, |dj|) + 1) per segment.

References
----------
J. E. Bresenham, "Algorithm for computer control of a digital plotter",
IBM Systems Journal 4(1), 1965.  Angel & Shreiner, Interactive Computer
Graphics, 6.9.

Examples
--------
>>> from workbench.stages.line import Segments
>>> from workbench_plugins.line._common import as_grid
>>> f = Reference().rasterize(Segments.from_array([[0, 0, 6, 2], [0, 4, 2, 3]]))
>>> print(as_grid(f, 7, 5))
#......
.##....
.....##
..###..
##.....
>>> f.of(1).j.tolist()   # (0,4)->(2,3): the tie at i=1 goes to the lower row
[4, 3, 3]
"""

from __future__ import annotations

import numpy as np

from workbench.stages.line import Fragments, Segments


def bresenham_pixels(i0: int, j0: int, i1: int, j1: int) -> list[tuple[int, int]]:
    """The pixels of one segment, from (i0, j0) to (i1, j1) inclusive.

    A zero-length segment gives its one pixel.
    """
    di, dj = i1 - i0, j1 - j0
    si = 1 if di >= 0 else -1
    sj = 1 if dj >= 0 else -1
    x_major = abs(di) >= abs(dj)
    if x_major:
        a_major, b_minor, s_minor = abs(di), abs(dj), sj
    else:
        a_major, b_minor, s_minor = abs(dj), abs(di), si
    # On a tie (D == 0) step only when the step goes to the smaller minor coordinate.
    threshold = 0 if s_minor > 0 else -1
    i, j = i0, j0
    d = 2 * b_minor - a_major
    pixels = []
    for _ in range(a_major + 1):
        pixels.append((i, j))
        if d > threshold:          # the ideal line passed the midpoint: minor step
            if x_major:
                j += sj
            else:
                i += si
            d -= 2 * a_major
        d += 2 * b_minor
        if x_major:                # one major step
            i += si
        else:
            j += sj
    return pixels


class Reference:
    """Bresenham's algorithm in plain Python (one loop per pixel)."""

    def rasterize(self, segments: Segments) -> Fragments:
        """Fragments of every segment, in segment order, p0 -> p1 within one."""
        prim, ii, jj = [], [], []
        for k in range(segments.n):
            pix = bresenham_pixels(int(segments.i0[k]), int(segments.j0[k]),
                                   int(segments.i1[k]), int(segments.j1[k]))
            prim.extend([k] * len(pix))
            ii.extend(p[0] for p in pix)
            jj.extend(p[1] for p in pix)
        return Fragments(np.array(prim, dtype=np.int64), np.array(ii, dtype=np.int64),
                         np.array(jj, dtype=np.int64))
