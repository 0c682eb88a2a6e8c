"""Flood fill with an explicit stack: the readable reference (Angel & Shreiner 6.10).

What it computes
----------------
The seed's region: every pixel whose value equals the seed pixel's value in
every channel and that is connected to the seed through such pixels,
4-connected (edge neighbours) or 8-connected (edge and corner neighbours).

Conventions
-----------
* Images are (H, W) or (H, W, C) arrays indexed ``[j, i]``; the seed is the
  pixel (i, j).  "Equal" is numpy's ``==`` in every channel, with one
  addition for float images: NaN equals NaN (so a NaN seed fills its NaN
  region instead of an empty one); -0.0 equals +0.0, as with ``==``.
* The textbook's recursive ``flood_fill(x, y)`` becomes a loop over an
  explicit stack of pixels (no recursion on the Python or native stack, so a
  4096 x 4096 region works).  A pixel is marked when it is *pushed*, never
  pushed twice, so the stack never holds more than H * W entries.

Complexity
----------
O(H * W) time and memory in the worst case (every pixel in the region);
each region pixel is pushed and popped once and tests its 4 or 8 neighbours.

Degenerate input
----------------
A 1 x 1 image gives a mask with its one pixel; a uniform image gives the
whole image.  Bad seeds and connectivities are refused by the stage boundary
(:func:`workbench.stages.region_fill.region`).

References
----------
Angel & Shreiner, *Interactive Computer Graphics*, 6.10 ("Flood fill").
A. R. Smith, "Tint Fill", SIGGRAPH 1979 (the recursive and stack forms).

Examples
--------
>>> import numpy as np
>>> img = np.array([[0, 0, 1, 0],
...                 [1, 0, 1, 0],
...                 [0, 1, 0, 0]], dtype=np.uint8)
>>> Reference().region(img, 0, 0, 4).astype(int)
array([[1, 1, 0, 0],
       [0, 1, 0, 0],
       [0, 0, 0, 0]])
>>> Reference().region(img, 0, 0, 8).astype(int)
array([[1, 1, 0, 1],
       [0, 1, 0, 1],
       [1, 0, 1, 1]])
"""

from __future__ import annotations

import numpy as np

#: Neighbour offsets (di, dj): the 4 edge neighbours, then the 4 corners.
NEIGHBOURS_4 = ((1, 0), (-1, 0), (0, 1), (0, -1))
NEIGHBOURS_8 = NEIGHBOURS_4 + ((1, 1), (-1, 1), (1, -1), (-1, -1))


def interior(image: np.ndarray, seed_i: int, seed_j: int) -> np.ndarray:
    """The interior test of every pixel at once: a bool (H, W) array that is
    True where the pixel equals the seed's value in every channel.

    NaN equals NaN in float images; -0.0 equals 0.0.  A (H, W, 0) image has
    no channels to differ, so every pixel is interior.
    """
    seed = image[seed_j, seed_i]
    same = image == seed
    if image.dtype.kind == "f":
        same |= np.isnan(image) & np.isnan(seed)
    if same.ndim == 3:
        same = same.all(axis=2)
    return same


class Reference:
    """Stack-based flood fill (reference backend)."""

    def region(self, image, seed_i, seed_j, connectivity=4) -> np.ndarray:
        """Bool (H, W) mask of the seed's ``connectivity``-connected region."""
        inside = interior(image, seed_i, seed_j)
        h, w = inside.shape
        steps = NEIGHBOURS_4 if connectivity == 4 else NEIGHBOURS_8
        mask = np.zeros((h, w), dtype=bool)
        mask[seed_j, seed_i] = True            # mark when pushed
        stack = [(seed_i, seed_j)]
        while stack:
            i, j = stack.pop()
            for di, dj in steps:
                ni, nj = i + di, j + dj
                if 0 <= ni < w and 0 <= nj < h and inside[nj, ni] and not mask[nj, ni]:
                    mask[nj, ni] = True
                    stack.append((ni, nj))
        return mask

    def fill(self, image, seed_i, seed_j, connectivity, value) -> None:
        """Write ``value`` into the seed's region of ``image``, in place."""
        image[self.region(image, seed_i, seed_j, connectivity)] = value
