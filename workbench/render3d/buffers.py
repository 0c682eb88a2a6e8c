"""Frame-sized buffers reused between frames (NumPy only: the Numba and the
OpenCL raster backends both use them)."""

from __future__ import annotations

import sys

import numpy as np


class BufferPool:
    """Large arrays kept from one frame to the next, so that a renderer
    drawing frame after frame writes into memory it has touched before
    (a fresh array costs a page fault per page, or per huge page with its
    zeroing and compaction, on first touch: for the 1M-triangle terrain that
    was a third of a frame).  :meth:`empty` hands a kept array out again
    only when nothing else references it (its reference count), so an array
    still held by an earlier :class:`~workbench.render3d.pipeline.Frame`, or
    by any view of it, is never overwritten: a fresh one is made instead.
    Up to :attr:`depth` arrays are kept per name, so a caller that keeps the
    previous frame while drawing the next (a benchmark loop, an animation
    writer) still draws into touched memory: the 1M-triangle terrain's
    frame took 157-192 ms instead of 144-148 ms when each frame's buffers
    were fresh.  Contents are undefined, as ``np.empty``'s."""

    #: Arrays kept per name (the frame being drawn and the one still held).
    depth = 2

    def __init__(self):
        self._bufs: dict[str, list] = {}

    def empty(self, name: str, shape, dtype=np.float64) -> np.ndarray:
        """An uninitialised C-contiguous array of ``shape`` and ``dtype``."""
        shape = tuple(int(n) for n in (shape if isinstance(shape, tuple) else (shape,)))
        dtype = np.dtype(dtype)
        n = 1
        for d in shape:
            n *= d
        ring = self._bufs.setdefault(name, [])
        for k in range(len(ring)):  # (no enumerate: its result tuple would hold a reference)
            buf = ring[k]
            # references to buf here: the list's, this local's and getrefcount's argument
            if buf.dtype == dtype and buf.size >= n and sys.getrefcount(buf) <= 3:
                return buf[:n].reshape(shape)
        buf = np.empty(n, dtype)
        for k in range(len(ring)):  # replace a free array too small or of another type
            if sys.getrefcount(ring[k]) <= 2:
                ring[k] = buf
                break
        else:
            if len(ring) >= self.depth:
                ring.pop(0)
            ring.append(buf)
        return buf[:n].reshape(shape)
