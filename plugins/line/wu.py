"""Xiaolin Wu's antialiased line, readable reference (Wu 1991; Angel & Shreiner 6.12).

Definition (:mod:`workbench.stages.line_aa`): for an x-major segment
(|di| >= |dj|), at each column of the major range the ideal line between
the endpoint centres has minor coordinate y = j0 + dj * t / A (t = 0..A,
A = |di|, pixel-centre units).  Pixels floor(y) and floor(y) + 1 get
coverage 1 - frac(y) and frac(y); a pixel of zero coverage is not emitted.
y-major segments swap the roles.

Arithmetic: as in Wu's paper, the fractional part is carried as an
integer accumulator instead of a float: y = f + n / A with 0 <= n < A, and
each major step adds d_minor to n, carrying into f (one carry at most,
since |d_minor| <= A).  The coverages are then the correctly rounded
float64 quotients (A - n) / A and n / A: within half an ulp (< 1.2e-16) of
the exact rational definition, exactly 1 at both endpoints (n = 0), exactly
zero-free (n = 0 emits one pixel), exactly reversal symmetric and
translation invariant.

Order: columns from p0 to p1; within a column, floor(y) first, then
floor(y) + 1.  Degenerate input: a zero-length segment gives its pixel with
coverage 1; an empty batch gives empty Fragments (with an empty coverage
array).  Complexity: O(A + 1) per segment, at most 2A + 1 fragments
(exactly 2A + 1 - gcd(|d_minor|, A)).

References
----------
X. Wu, "An efficient antialiasing technique", SIGGRAPH 1991 (Computer
Graphics 25(4)).  Angel & Shreiner, Interactive Computer Graphics, 6.12.

Examples
--------
>>> from workbench.stages.line import Segments
>>> from workbench_plugins.line._common import as_grid
>>> f = Reference().rasterize(Segments.from_array([[0, 0, 4, 1]]))
>>> print(as_grid(f, 5, 2))
.258#
#852.
>>> f.coverage.tolist()[:5]
[1.0, 0.75, 0.25, 0.5, 0.5]
"""

from __future__ import annotations

import numpy as np

from workbench.stages.line import Fragments, Segments


def wu_fragments(i0: int, j0: int, i1: int, j1: int) -> list[tuple[int, int, float]]:
    """``(i, j, coverage)`` of one segment, p0 -> p1.  A zero-length segment
    gives ``[(i0, j0, 1.0)]``."""
    di, dj = i1 - i0, j1 - j0
    x_major = abs(di) >= abs(dj)
    if x_major:
        big_a, d_minor, s_major, major, floor_y = abs(di), dj, (1 if di >= 0 else -1), i0, j0
    else:
        big_a, d_minor, s_major, major, floor_y = abs(dj), di, (1 if dj >= 0 else -1), j0, i0
    if big_a == 0:
        return [(i0, j0, 1.0)]
    out = []
    n = 0                                  # y = floor_y + n / A, 0 <= n < A
    for _ in range(big_a + 1):
        pair = [(floor_y, (big_a - n) / big_a)]
        if n:
            pair.append((floor_y + 1, n / big_a))
        for minor, c in pair:
            out.append((major, minor, c) if x_major else (minor, major, c))
        n += d_minor                       # the intercept advances by the gradient
        if n >= big_a:
            n -= big_a
            floor_y += 1
        elif n < 0:
            n += big_a
            floor_y -= 1
        major += s_major
    return out


class Reference:
    """Wu's antialiased line in plain Python (one loop per column)."""

    def rasterize(self, segments: Segments) -> Fragments:
        """Fragments with coverage, in segment order, p0 -> p1 within one."""
        prim, ii, jj, cc = [], [], [], []
        for k in range(segments.n):
            for i, j, c in wu_fragments(int(segments.i0[k]), int(segments.j0[k]),
                                        int(segments.i1[k]), int(segments.j1[k])):
                prim.append(k)
                ii.append(i)
                jj.append(j)
                cc.append(c)
        return Fragments(np.array(prim, dtype=np.int64), np.array(ii, dtype=np.int64),
                         np.array(jj, dtype=np.int64), np.array(cc, dtype=np.float64))
