"""Stage ``line``: rasterize line segments with integer pixel endpoints.

Conventions (docs/conventions.md, "Lines"; Angel & Shreiner 6.8-6.9):

* A segment runs from pixel (i0, j0) to pixel (i1, j1); both endpoints are
  drawn.  Window coordinates map to the pixel containing them,
  ``(floor(x), floor(y))`` (:meth:`Segments.from_window`).
* The ideal line is the exact segment between the two pixel centres.  An
  x-major line (|di| >= |dj|) draws exactly one pixel per column, the one
  whose centre is nearest the ideal line; on an exact tie either (never both)
  is right.  y-major lines swap the roles.  A zero-length segment draws its
  one pixel.
* Fragments come in segment order and, within a segment, in order from p0 to
  p1.  Pixels outside a frame buffer are skipped when drawing (pixel-level
  scissor), never wrapped.

Data (struct of arrays, validated once by :func:`Segments.from_array`):

========== ============ ==============================================
Segments   i0 j0 i1 j1  int64 (N,), |coordinate| <= MAX_COORD
Fragments  prim i j     int64 (K,): segment index, pixel column, row
           coverage     float64 (K,) or None (None means 1 everywhere)
========== ============ ==============================================

Protocol of an implementation (``Variant.load()`` returns it):

``rasterize(segments: Segments) -> Fragments``
    The pixels of every segment.
``draw(segments, framebuffer, colours) -> None`` (optional)
    Write ``colours[k]`` into ``framebuffer[j, i]`` for every fragment of
    segment k, in order (a later segment overwrites an earlier one).  When
    missing, :func:`draw` falls back to rasterize-then-scatter.

>>> s = Segments.from_array([[0, 0, 3, 1]])
>>> s.n, s.i1.tolist()
(1, [3])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..validate import as_colours, as_framebuffer, as_int_array

#: Largest |coordinate| of a segment endpoint.  Bounds the work per segment
#: (a segment draws max(|di|, |dj|) + 1 pixels) and keeps 2*di*dj in int64.
MAX_COORD = 2 ** 24
#: Largest number of fragments one call may produce (8 bytes x 3 arrays each).
MAX_FRAGMENTS = 2 ** 28


@dataclass(frozen=True)
class Segments:
    """A batch of N segments between integer pixels (struct of arrays)."""

    i0: np.ndarray
    j0: np.ndarray
    i1: np.ndarray
    j1: np.ndarray

    @property
    def n(self) -> int:
        return int(self.i0.shape[0])

    @classmethod
    def from_array(cls, segments, argument: str = "segments") -> "Segments":
        """From an (N, 4) array-like of (i0, j0, i1, j1) integer pixels.

        Floats with integer values are accepted; fractions, NaN, inf, other
        shapes and |coordinates| > MAX_COORD raise :class:`InputError`.
        An empty (0, 4) batch is valid and draws nothing.
        """
        try:
            arr = np.asarray(segments) if not isinstance(segments, np.ndarray) else segments
        except Exception as exc:  # ragged lists
            raise InputError(argument, f"must be an (N, 4) array of pixel endpoints ({exc})") from None
        if arr.ndim == 1 and arr.shape[0] == 4:
            arr = arr[None, :]
        if arr.size == 0 and arr.ndim <= 2:
            arr = np.zeros((0, 4), dtype=np.int64)
        a = as_int_array(arr, argument, (4,), bound=MAX_COORD)
        return cls(*(np.ascontiguousarray(a[:, k]) for k in range(4)))

    @classmethod
    def from_window(cls, p0, p1, argument: str = "points") -> "Segments":
        """From window-coordinate endpoints (N, 2) floats: each maps to the
        pixel containing it, (floor(x), floor(y))."""
        from ..validate import as_float_array

        a = as_float_array(p0, argument + "[p0]", (2,))
        b = as_float_array(p1, argument + "[p1]", (2,))
        if a.shape != b.shape:
            raise InputError(argument, f"p0 and p1 differ in shape: {a.shape} vs {b.shape}")
        if a.size and max(np.abs(a).max(), np.abs(b).max()) > MAX_COORD:
            raise InputError(argument, f"window coordinates must satisfy |c| <= {MAX_COORD}")
        return cls.from_array(np.floor(np.concatenate([a, b], axis=1)).astype(np.int64), argument)

    def checked(self, argument: str = "segments") -> "Segments":
        """Re-validate a batch built directly (not through from_array): equal
        length 1-D integer arrays within MAX_COORD."""
        cols = [self.i0, self.j0, self.i1, self.j1]
        if not all(isinstance(c, np.ndarray) and c.ndim == 1 and c.shape == self.i0.shape for c in cols):
            raise InputError(argument, "i0, j0, i1, j1 must be 1-D numpy arrays of equal length")
        if all(c.dtype == np.int64 and c.flags.c_contiguous for c in cols):
            for c in cols:
                as_int_array(c, argument, bound=MAX_COORD)  # range check only, no copy
            return self
        return Segments.from_array(np.stack(cols, axis=1), argument)

    def as_array(self) -> np.ndarray:
        return np.stack([self.i0, self.j0, self.i1, self.j1], axis=1)

    def reversed(self) -> "Segments":
        """The same segments drawn from p1 to p0."""
        return Segments(self.i1, self.j1, self.i0, self.j0)

    def fragment_counts(self) -> np.ndarray:
        """Pixels per segment for a one-pixel-per-major-step rasterizer."""
        return np.maximum(np.abs(self.i1 - self.i0), np.abs(self.j1 - self.j0)) + 1


@dataclass(frozen=True)
class Fragments:
    """Pixels produced by a rasterizer, struct of arrays (see module docstring)."""

    prim: np.ndarray
    i: np.ndarray
    j: np.ndarray
    coverage: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.prim.shape[0])

    def of(self, k: int) -> "Fragments":
        """The fragments of primitive k."""
        m = self.prim == k
        return Fragments(self.prim[m], self.i[m], self.j[m],
                         None if self.coverage is None else self.coverage[m])

    def check(self, n_prims: int, argument: str = "fragments") -> "Fragments":
        """Validate a variant's output: dtypes, equal lengths, prim in range and
        non-decreasing, coverage in (0, 1].  Raises InputError on a malformed result."""
        for name in ("prim", "i", "j"):
            a = getattr(self, name)
            if not isinstance(a, np.ndarray) or a.dtype != np.int64 or a.ndim != 1:
                raise InputError(argument, f"{name} must be a 1-D int64 array")
            if a.shape != self.prim.shape:
                raise InputError(argument, f"{name} has length {a.shape[0]}, prim has {self.prim.shape[0]}")
        if self.n and (self.prim.min() < 0 or self.prim.max() >= n_prims):
            raise InputError(argument, "prim index out of range")
        if self.n > 1 and (np.diff(self.prim) < 0).any():
            raise InputError(argument, "fragments must come in primitive order")
        if self.coverage is not None:
            c = self.coverage
            if not isinstance(c, np.ndarray) or c.shape != self.prim.shape or c.dtype.kind != "f":
                raise InputError(argument, "coverage must be a float array like prim")
            if self.n and not ((c > 0) & (c <= 1)).all():
                raise InputError(argument, "coverage must lie in (0, 1]")
        return self


def check_fragment_budget(segments: Segments, per_step: int = 1) -> None:
    """Refuse a batch whose output would exceed MAX_FRAGMENTS (memory guard).

    ``per_step`` is the most pixels a variant emits per major-axis step: 1
    for the ``line`` stage, 2 for antialiased lines (``line_aa``)."""
    total = int((per_step * segments.fragment_counts()).sum()) if segments.n else 0
    if total > MAX_FRAGMENTS:
        raise InputError("segments", f"would produce {total} fragments, more than the limit {MAX_FRAGMENTS}")


def _segments(segments) -> Segments:
    return segments.checked() if isinstance(segments, Segments) else Segments.from_array(segments)


def rasterize(impl, segments, per_step: int = 1) -> Fragments:
    """Validate ``segments`` once and run ``impl.rasterize`` on them."""
    segs = _segments(segments)
    check_fragment_budget(segs, per_step)
    return impl.rasterize(segs)


def last_writes(flat: np.ndarray) -> np.ndarray:
    """Indices of the last occurrence of each distinct value of ``flat``.

    Painting the selected writes only gives the same picture as painting
    every write in order (later writes win), without relying on how numpy
    orders repeated indices in fancy assignment.  O(K log K).
    """
    if flat.shape[0] < 2:
        return np.arange(flat.shape[0])
    _, first_in_reversed = np.unique(flat[::-1], return_index=True)
    return flat.shape[0] - 1 - first_in_reversed


def occurrence_rank(flat: np.ndarray) -> np.ndarray:
    """For each element, how many earlier elements of ``flat`` share its value.

    Order-dependent writes (blending) are applied rank by rank: within one
    rank every pixel appears at most once, so each rank is one vectorised
    step, and the number of steps is the largest overdraw of a pixel.
    """
    n = flat.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    order = np.argsort(flat, kind="stable")
    sorted_flat = flat[order]
    starts = np.r_[True, sorted_flat[1:] != sorted_flat[:-1]]
    position = np.arange(n)
    group_start = np.maximum.accumulate(np.where(starts, position, 0))
    rank = np.empty(n, dtype=np.int64)
    rank[order] = position - group_start
    return rank


def scatter(fragments: Fragments, framebuffer: np.ndarray, colours: np.ndarray) -> None:
    """Write fragment colours into a frame buffer, later fragments winning;
    fragments outside the buffer are skipped.  With coverage, blends
    ``c*colour + (1-c)*dst`` (in float, rounded back for integer buffers),
    in fragment order where fragments overlap.  Vectorised: O(K log K)."""
    h, w = framebuffer.shape[:2]
    m = (fragments.i >= 0) & (fragments.i < w) & (fragments.j >= 0) & (fragments.j < h)
    i, j, p = fragments.i[m], fragments.j[m], fragments.prim[m]
    flat = j * w + i
    if fragments.coverage is None:
        keep = last_writes(flat)
        framebuffer[j[keep], i[keep]] = colours[p[keep]]
        return
    cov = fragments.coverage[m]
    rank = occurrence_rank(flat)
    for r in range(int(rank.max()) + 1 if rank.size else 0):  # one pass per overdraw depth
        sel = rank == r
        js, is_, c = j[sel], i[sel], cov[sel]
        if framebuffer.ndim == 3:
            c = c[:, None]
        dst = framebuffer[js, is_].astype(np.float64)
        val = c * colours[p[sel]].astype(np.float64) + (1.0 - c) * dst
        if framebuffer.dtype.kind in "iu":
            val = np.rint(val)
        framebuffer[js, is_] = val


def draw(impl, segments, framebuffer, colours, per_step: int = 1) -> None:
    """Validate once, then draw the segments into ``framebuffer`` with ``impl``.

    A variant's own ``draw`` may skip the fragment budget when its cost is
    bounded by the visible extent (Bresenham clips to the buffer first)."""
    segs = _segments(segments)
    fb = as_framebuffer(framebuffer)
    cols = as_colours(colours, segs.n, fb)
    if hasattr(impl, "draw"):
        impl.draw(segs, fb, cols)
    else:
        check_fragment_budget(segs, per_step)
        scatter(impl.rasterize(segs).check(segs.n), fb, cols)
