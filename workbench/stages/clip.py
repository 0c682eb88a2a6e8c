"""Stage ``clip``: clip line segments to a 2D window or the homogeneous clip volume.

Conventions (docs/conventions.md, "Clipping"; textbook 6.3-6.4):

* 2D window: the closed rectangle xmin <= x <= xmax, ymin <= y <= ymax
  (xmin > xmax or ymin > ymax is an error; a zero-width window is valid).
  A segment is rejected when no point of it lies in the window; one that
  touches it at a single point is accepted as that point.  A clipped
  segment keeps its direction: p0' = p0 + t0 (p1 - p0), p1' = p0 + t1 (p1 - p0)
  with 0 <= t0 <= t1 <= 1.
* Homogeneous (4D): the clip volume -w <= x, y, z <= w, before perspective
  division.  Those six closed half-spaces imply w >= 0; the only point of
  the volume with w = 0 is the apex (0, 0, 0, 0), where division is
  undefined.  Decision (documented in docs/conventions.md): a segment whose
  clipped part is only the apex is rejected; otherwise the clipped interval
  is the closed one and an endpoint may be the apex.  Segments crossing
  w = 0 (through the eye plane) come out right because clipping happens
  before division.
* Zero-length segments are accepted iff their point is inside.
* Rejected rows have accepted = False and NaN in p0, p1, t0 and t1.

Data:

=============== ===================================================
p0, p1          float64 (N, 2) or (N, 4), finite
window          :class:`Window` (2D only)
ClipResult      accepted bool (N,), p0, p1 float64 like the input,
                t0, t1 float64 (N,)
=============== ===================================================

Inputs whose differences overflow float64 (|p1 - p0| = inf, e.g. with
coordinates near 1.8e308) are refused with an :class:`InputError`;
coordinates of 1e300 are fine.

Protocol: ``clip_window(p0, p1, window) -> ClipResult`` and
``clip_homogeneous(p0, p1) -> ClipResult``.

>>> w = Window(0, 0, 10, 10)
>>> w.diagonal
14.142135623730951
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..validate import as_float_array, max_abs

#: Below this magnitude p1 - p0 cannot overflow float64 (|p1 - p0| <= 2**1023).
_NO_OVERFLOW = 2.0 ** 1022


@dataclass(frozen=True)
class Window:
    """The closed clip rectangle [xmin, xmax] x [ymin, ymax]."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def __post_init__(self):
        vals = []
        for name in ("xmin", "ymin", "xmax", "ymax"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise InputError("window", f"{name} must be a real number, got {v!r}")
            v = float(v)
            if not math.isfinite(v):
                raise InputError("window", f"{name} must be finite, got {v}")
            object.__setattr__(self, name, v)
            vals.append(v)
        if self.xmin > self.xmax:
            raise InputError("window", f"inverted: xmin {self.xmin} > xmax {self.xmax}")
        if self.ymin > self.ymax:
            raise InputError("window", f"inverted: ymin {self.ymin} > ymax {self.ymax}")

    @classmethod
    def of(cls, window) -> "Window":
        """From a Window or a 4-sequence (xmin, ymin, xmax, ymax)."""
        if isinstance(window, Window):
            return window
        try:
            vals = list(window)
        except TypeError:
            raise InputError("window", f"must be (xmin, ymin, xmax, ymax), got {window!r}") from None
        if len(vals) != 4:
            raise InputError("window", f"must have 4 numbers (xmin, ymin, xmax, ymax), got {len(vals)}")
        return cls(*vals)

    @property
    def diagonal(self) -> float:
        return math.hypot(self.xmax - self.xmin, self.ymax - self.ymin)

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.xmin, self.ymin, self.xmax, self.ymax)


@dataclass(frozen=True)
class ClipResult:
    accepted: np.ndarray
    p0: np.ndarray
    p1: np.ndarray
    t0: np.ndarray
    t1: np.ndarray

    @property
    def n(self) -> int:
        return int(self.accepted.shape[0])

    def check(self, n: int, dim: int, argument: str = "clip result") -> "ClipResult":
        """Validate a variant's output shape and invariants."""
        if not isinstance(self.accepted, np.ndarray) or self.accepted.dtype != np.bool_ or self.accepted.shape != (n,):
            raise InputError(argument, f"accepted must be bool of shape ({n},)")
        for name, shape in (("p0", (n, dim)), ("p1", (n, dim)), ("t0", (n,)), ("t1", (n,))):
            a = getattr(self, name)
            if not isinstance(a, np.ndarray) or a.dtype != np.float64 or a.shape != shape:
                raise InputError(argument, f"{name} must be float64 of shape {shape}")
        acc = self.accepted
        if acc.any():
            t0, t1 = self.t0[acc], self.t1[acc]
            if not (np.isfinite(t0).all() and np.isfinite(t1).all()
                    and (t0 >= 0).all() and (t1 <= 1).all() and (t0 <= t1).all()):
                raise InputError(argument, "accepted rows need 0 <= t0 <= t1 <= 1")
        if (~acc).any():
            rej = ~acc
            if not all(np.isnan(a[rej]).all() for a in (self.p0, self.p1, self.t0, self.t1)):
                raise InputError(argument, "rejected rows must hold NaN")
        return self


def check_segments(p0, p1, dim: int, argument: str = "segments") -> tuple[np.ndarray, np.ndarray]:
    """Validate a batch of segment endpoints of dimension ``dim`` (2 or 4).
    An empty batch (``[]``, or any array of size 0) is valid: the result is empty."""
    def arr(value, name):
        if isinstance(value, (list, tuple)) and len(value) == 0:
            value = np.zeros((0, dim))
        a = as_float_array(value, name, None, finite=False)
        if a.size == 0 and a.ndim == 1:
            a = a.reshape(0, dim)
        return as_float_array(a, name, (dim,), finite=False)

    a = arr(p0, argument + ".p0")
    b = arr(p1, argument + ".p1")
    if a.shape != b.shape:
        raise InputError(argument, f"p0 and p1 differ in shape: {a.shape} vs {b.shape}")
    extent = max(max_abs(a, argument + ".p0"), max_abs(b, argument + ".p1"))
    if extent > _NO_OVERFLOW:
        with np.errstate(over="ignore", invalid="ignore"):
            d = b - a
        if not np.isfinite(d).all():
            k = int(np.argwhere(~np.isfinite(d))[0][0])
            raise InputError(argument, f"segment {k}: p1 - p0 overflows float64; scale the coordinates down")
    return a, b


def clip_window(impl, p0, p1, window) -> ClipResult:
    """Validate once and clip 2D segments against ``window`` with ``impl``."""
    a, b = check_segments(p0, p1, 2)
    return impl.clip_window(a, b, Window.of(window))


def clip_homogeneous(impl, p0, p1) -> ClipResult:
    """Validate once and clip homogeneous (N, 4) segments against the clip volume."""
    a, b = check_segments(p0, p1, 4)
    return impl.clip_homogeneous(a, b)


def empty_result(n: int, dim: int) -> ClipResult:
    """A result with every row rejected (NaN), for variants to fill in."""
    nan = np.full((n, dim), np.nan)
    return ClipResult(np.zeros(n, dtype=bool), nan.copy(), nan.copy(), np.full(n, np.nan), np.full(n, np.nan))
