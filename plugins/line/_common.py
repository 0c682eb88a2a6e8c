"""Plumbing shared by the line plugins (no algorithm lives here).

* :func:`offsets` turns per-segment fragment counts into output offsets for
  the two-pass (count, then fill) pattern of the Numba backends.
* :func:`framebuffer_views` gives every frame buffer the one shape the Numba
  draw kernels take: a C-contiguous (H, W, C) array and (N, C) colours.
* :func:`blend_kind` tells a kernel how ``scatter`` writes a blended value
  back (float as is, integers rounded to nearest-even, booleans as != 0).
* :func:`as_grid` prints fragments as a tiny grid, top row first (y up), for
  the doctests of the reference modules.

Everything is O(N) NumPy over the batch; nothing imports numba.
"""

from __future__ import annotations

import numpy as np

from workbench.stages.line import Fragments


def empty_fragments(coverage: bool = False) -> Fragments:
    """An empty Fragments (with an empty coverage array when ``coverage``)."""
    z = np.zeros(0, dtype=np.int64)
    return Fragments(z, z.copy(), z.copy(), np.zeros(0, dtype=np.float64) if coverage else None)


def offsets(counts: np.ndarray) -> tuple[np.ndarray, int]:
    """Exclusive prefix sum of ``counts`` (int64) and the total.

    An empty ``counts`` gives an empty offsets array and total 0.
    """
    counts = np.asarray(counts, dtype=np.int64)
    offs = np.zeros(counts.shape[0], dtype=np.int64)
    if counts.shape[0] > 1:
        np.cumsum(counts[:-1], out=offs[1:])
    total = int(offs[-1] + counts[-1]) if counts.shape[0] else 0
    return offs, total


def framebuffer_views(framebuffer: np.ndarray, colours: np.ndarray):
    """``(fb3, cols2, writeback)``: a C-contiguous (H, W, C) array to draw
    into, the colours as (N, C), and a function that copies ``fb3`` back into
    ``framebuffer`` (a no-op when ``fb3`` is a view of it).

    A (H, W) buffer is seen as (H, W, 1); a non-contiguous buffer is drawn
    into a contiguous copy that is written back afterwards.
    """
    fb3 = framebuffer if framebuffer.ndim == 3 else framebuffer[:, :, None]
    cols2 = np.ascontiguousarray(colours).reshape(colours.shape[0], fb3.shape[2])
    if fb3.flags.c_contiguous:
        return fb3, cols2, lambda: None
    tmp = np.ascontiguousarray(fb3)

    def writeback():
        fb3[...] = tmp

    return tmp, cols2, writeback


def blend_kind(framebuffer: np.ndarray) -> int:
    """0: float buffer, 1: integer buffer (round to nearest, ties to even), 2: boolean."""
    kind = framebuffer.dtype.kind
    return 0 if kind == "f" else (1 if kind in "iu" else 2)


def as_grid(fragments: Fragments, width: int, height: int) -> str:
    """The fragments as text, row ``height - 1`` first (y up): ``#`` for a
    pixel of coverage 1 (or no coverage), a digit 1-9 for tenths of a
    partial coverage, ``.`` for none.  Pixels outside the grid are ignored."""
    rows = [["."] * width for _ in range(height)]
    cov = fragments.coverage
    for k in range(fragments.n):
        i, j = int(fragments.i[k]), int(fragments.j[k])
        if 0 <= i < width and 0 <= j < height:
            c = 1.0 if cov is None else float(cov[k])
            rows[j][i] = "#" if c >= 1.0 else str(max(1, min(9, int(round(c * 10)))))
    return "\n".join("".join(r) for r in reversed(rows))
