"""Exact reference for the ``region_fill`` stage: breadth-first search.

:func:`exact_region` finds the seed's region independently of every variant:
a breadth-first search (``collections.deque``, first in first out) over
pixels, comparing each pixel's value with the seed's as a tuple of Python
scalars (every channel; NaN equals NaN, -0.0 equals 0.0, as the stage's
convention says).  It is slow on purpose (Python per pixel): use it on
images up to a few hundred thousand pixels.

:func:`score` runs a variant through the stage boundary and counts the
pixels where its mask differs from the exact region.

>>> import numpy as np
>>> img = np.array([[0, 1], [0, 0]], dtype=np.uint8)
>>> exact_region(img, (1, 1), 4).astype(int)
array([[1, 0],
       [1, 1]])
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from ..stages.region_fill import check_seed_image, region


def _pixel_key(value) -> tuple:
    """A hashable value with the stage's equality (NaN == NaN, -0.0 == 0.0)."""
    out = []
    for x in np.atleast_1d(value).tolist():
        if isinstance(x, float) and math.isnan(x):
            out.append("nan")
        else:
            out.append(x + 0 if isinstance(x, float) else x)
    return tuple(out)


def exact_region(image, seed, connectivity: int = 4) -> np.ndarray:
    """Bool (H, W) mask of the seed's region, by breadth-first search.

    ``seed`` is the pixel (i, j); bad input raises InputError as the stage does.
    """
    img, si, sj, conn = check_seed_image(image, seed, connectivity)
    h, w = img.shape[:2]
    rows = img.tolist()                                   # Python scalars, fast to index
    want = _pixel_key(img[sj, si])
    steps = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    if conn == 8:
        steps += [(1, 1), (1, -1), (-1, 1), (-1, -1)]
    seen = [[False] * w for _ in range(h)]
    seen[sj][si] = True
    queue = deque([(si, sj)])
    while queue:
        i, j = queue.popleft()
        for di, dj in steps:
            ni, nj = i + di, j + dj
            if 0 <= ni < w and 0 <= nj < h and not seen[nj][ni] and _pixel_key(rows[nj][ni]) == want:
                seen[nj][ni] = True
                queue.append((ni, nj))
    return np.array(seen, dtype=bool).reshape(h, w)


def score(impl, image, seed, connectivity: int = 4) -> dict:
    """Compare a variant (or implementation) with :func:`exact_region`.

    Returns ``{"pixels_differing": int, "region_size": int}`` (the size of
    the exact region).
    """
    if hasattr(impl, "implementation"):
        impl = impl.implementation()
    exact = exact_region(image, seed, connectivity)
    got = np.asarray(region(impl, image, seed, connectivity), dtype=bool)
    if got.shape != exact.shape:
        return {"pixels_differing": int(exact.size), "region_size": int(exact.sum())}
    return {"pixels_differing": int((got != exact).sum()), "region_size": int(exact.sum())}
