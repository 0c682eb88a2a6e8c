"""The DDA (digital differential analyser) line, readable reference (Angel & Shreiner 6.8).

For each segment (i0, j0) -> (i1, j1): along the major axis (x-major when
|di| >= |dj|, else y-major) take A = max(|di|, |dj|) unit steps; the minor
coordinate starts at the endpoint's value and is advanced by repeated
addition of the slope ``m = d_minor / A`` (the textbook's ``y += m``), in
floating point.  Each step writes the pixel ``(major, floor(y + 0.5))``.

Rounding: ``floor(y + 0.5)`` is round half up in the computed y.  Where the
ideal line is exactly halfway between two centres (a tie) either pixel may
come out, depending on the accumulated rounding, so DDA is neither
reversal- nor translation-symmetric on ties.  Expected error: after t steps
the computed y differs from the exact j0 + t * d_minor / A by at most about
t * (|m - fl(m)| + ulp(max |y|) / 2); a wrong pixel (minor-axis deviation
above 0.5) needs that error to exceed the distance of the exact y from the
nearest half-integer, which is a multiple of 1 / (2A) when not zero.

* float64 (:class:`Reference`): the error stays far below 1 / (2A) for lines
  up to 2**16 pixels with |coordinates| <= 2**16, so the pixel set equals
  the ideal set up to ties (deviation <= 0.5), checked in tests/test_line.py.
* float32 (:class:`Float32Reference`): the same loop in float32 (slope
  ``float32(d_minor) / float32(A)``, start ``float32(j0)``, ``+ float32(0.5)``);
  it leaves the ideal set on surprisingly short lines, and near
  |coordinate| = 2**22..2**24, where float32 spacing is 0.5..2, even y += m
  itself stalls.  See tests/test_line.py::test_float32_dda_first_failure.
  Nor is it translation-invariant off exact ties: the spacing grows with the
  coordinates, so translating a segment moves a pixel whose exact y lies
  within the bound above of a tie ((0, 0) -> (73, -4) moved by (0, -2048):
  x = 64, 0.0068 from a tie;
  tests/test_line.py::test_float32_translation_moves_a_near_tie_pixel).

Degenerate input: a zero-length segment draws its one pixel (A = 0, m = 0);
an empty batch gives empty Fragments.  Complexity: O(A + 1) per segment.

References
----------
Angel & Shreiner, Interactive Computer Graphics, 6.8 (the DDA algorithm).

Examples
--------
>>> from workbench.stages.line import Segments
>>> from workbench_plugins.line._common import as_grid
>>> f = Reference().rasterize(Segments.from_array([[0, 0, 6, 2], [0, 4, 2, 3]]))
>>> print(as_grid(f, 7, 5))
##.....
..#....
.....##
..###..
##.....
>>> f.of(1).j.tolist()   # (0,4)->(2,3): y = 3.5 at i=1 rounds half up
[4, 4, 3]
"""

from __future__ import annotations

import numpy as np

from workbench.stages.line import Fragments, Segments


def dda_parameters(segments: Segments, dtype) -> tuple:
    """Per segment: x_major (bool), A (steps), major start and step, minor
    start and slope m, the latter two in ``dtype``.  Computed once for the
    batch; both backends use exactly these values (so they agree bit for bit).

    m = dtype(d_minor) / dtype(max(A, 1)): a zero-length segment gets m = 0.
    """
    di = segments.i1 - segments.i0
    dj = segments.j1 - segments.j0
    x_major = np.abs(di) >= np.abs(dj)
    big_a = np.where(x_major, np.abs(di), np.abs(dj))
    d_major = np.where(x_major, di, dj)
    d_minor = np.where(x_major, dj, di)
    s_major = np.where(d_major >= 0, 1, -1).astype(np.int64)
    major0 = np.where(x_major, segments.i0, segments.j0)
    minor0 = np.where(x_major, segments.j0, segments.i0).astype(dtype)
    slope = d_minor.astype(dtype) / np.maximum(big_a, 1).astype(dtype)
    return x_major, big_a, major0, s_major, minor0, slope.astype(dtype)


class Reference:
    """Textbook DDA in float64, plain Python loop per pixel."""

    dtype = np.float64

    def rasterize(self, segments: Segments) -> Fragments:
        """Fragments of every segment, in segment order, p0 -> p1 within one."""
        x_major, big_a, major0, s_major, minor0, slope = dda_parameters(segments, self.dtype)
        half = self.dtype(0.5)
        prim, ii, jj = [], [], []
        for k in range(segments.n):
            y = minor0[k]            # a numpy scalar of self.dtype: arithmetic stays in it
            m = slope[k]
            x = int(major0[k])
            for _ in range(int(big_a[k]) + 1):
                minor = int(np.floor(y + half))
                prim.append(k)
                if x_major[k]:
                    ii.append(x)
                    jj.append(minor)
                else:
                    ii.append(minor)
                    jj.append(x)
                y = y + m            # y += m, the textbook's accumulation
                x += int(s_major[k])
        return Fragments(np.array(prim, dtype=np.int64), np.array(ii, dtype=np.int64),
                         np.array(jj, dtype=np.int64))


class Float32Reference(Reference):
    """The same DDA accumulating in float32 (to show where float32 fails)."""

    dtype = np.float32
