"""Scan-line (span) seed fill: the readable reference (Angel & Shreiner 6.10).

What it computes
----------------
Exactly the region of :mod:`workbench_plugins.region.flood` (same interior
test: equal in every channel, NaN equals NaN), but a horizontal *span* at a
time, as in Smith's tint fill and Heckbert's seed fill: fill the whole run
of interior pixels through a seed, then look for seeds in the rows above
and below, and only there.

The stack holds *windows* ``(y, a, b, dy)``: "scan row y over columns
a..b for interior pixels not yet filled; the row y - dy (the parent) is
already filled over columns a + e .. b - e", where e = 0 for 4-connectivity
and e = 1 for 8-connectivity (a span's 8-neighbours in the next row reach
one pixel further on each side: the diagonal extension).  Processing a
window finds each new span [l, r] of row y that touches it and

1. fills it,
2. pushes ``(y + dy, l - e, r + e, dy)``: carry on in the same direction,
3. pushes back into the parent row the parts of [l - e, r + e] that lie
   outside the parent's known-filled columns [a + e, b - e] (the span
   overhangs its parent: Heckbert's "leak" windows, direction -dy).

Filled spans are always maximal runs of interior pixels, so the test
"interior and not yet filled" is all the bookkeeping needed.

Stack bound
-----------
Each filled span pushes at most 3 windows, the seed span 2, and a row of
width W has at most ceil(W / 2) maximal runs, so the stack never holds more
than 2 + 3 * H * ceil(W / 2) windows (in practice a few times the region's
height: a window is popped soon after it is pushed).

Complexity
----------
O(H * W): every region pixel is filled once and every pixel read a bounded
number of times (by its own span and by windows from the rows beside it).

Degenerate input
----------------
A 1 x 1 image gives its one pixel; a uniform image gives the whole image.
Bad seeds and connectivities are refused by the stage boundary.

References
----------
A. R. Smith, "Tint Fill", SIGGRAPH 1979.
P. S. Heckbert, "A Seed Fill Algorithm", Graphics Gems I (1990), 275-277.
Angel & Shreiner, *Interactive Computer Graphics*, 6.10 ("scan-line fill").

Examples
--------
>>> import numpy as np
>>> img = np.array([[0, 0, 1, 0],
...                 [1, 0, 1, 0],
...                 [0, 0, 0, 0]], dtype=np.uint8)
>>> Reference().region(img, 0, 0, 4).astype(int)
array([[1, 1, 0, 1],
       [0, 1, 0, 1],
       [1, 1, 1, 1]])
>>> img[2, 1] = 1
>>> Reference().region(img, 0, 0, 4).astype(int)
array([[1, 1, 0, 0],
       [0, 1, 0, 0],
       [0, 0, 0, 0]])
"""

from __future__ import annotations

import numpy as np

from .flood import interior


class Reference:
    """Span (scan-line) seed fill (reference backend)."""

    def region(self, image, seed_i, seed_j, connectivity=4) -> np.ndarray:
        """Bool (H, W) mask of the seed's ``connectivity``-connected region."""
        inside = interior(image, seed_i, seed_j)
        h, w = inside.shape
        e = 0 if connectivity == 4 else 1
        mask = np.zeros((h, w), dtype=bool)

        def free(x, y):                       # interior and not yet filled
            return inside[y, x] and not mask[y, x]

        def fill_span(x, y):
            """Fill the maximal run of free pixels through (x, y); return its ends."""
            left = x
            while left > 0 and free(left - 1, y):
                left -= 1
            right = x
            while right < w - 1 and free(right + 1, y):
                right += 1
            mask[y, left:right + 1] = True
            return left, right

        l, r = fill_span(seed_i, seed_j)
        stack = [(seed_j + 1, l - e, r + e, 1), (seed_j - 1, l - e, r + e, -1)]
        while stack:
            y, a, b, dy = stack.pop()
            if not 0 <= y < h:
                continue
            x = max(a, 0)
            while x <= min(b, w - 1):
                if not free(x, y):
                    x += 1
                    continue
                l, r = fill_span(x, y)
                stack.append((y + dy, l - e, r + e, dy))
                if l - e < a + e:                       # overhang on the left
                    stack.append((y - dy, l - e, min(r + e, a + e - 1), -dy))
                if r + e > b - e:                       # overhang on the right
                    stack.append((y - dy, max(l - e, b - e + 1), r + e, -dy))
                x = r + 2                               # r + 1 is not free
        return mask

    def fill(self, image, seed_i, seed_j, connectivity, value) -> None:
        """Write ``value`` into the seed's region of ``image``, in place."""
        image[self.region(image, seed_i, seed_j, connectivity)] = value
