"""Stage ``tri_clip``: clip triangles in homogeneous clip space.

Conventions (docs/conventions.md, "Clipping"; Angel & Shreiner 6.4-6.5,
Sutherland & Hodgman 1974, Blinn & Newell 1978 on clipping before
division):

* Input triangles are in clip coordinates (x, y, z, w), before perspective
  division.  The clip volume is -w <= x, y, z <= w (which implies w >= 0).
  Clipping happens before division, so triangles crossing w = 0 (partly
  behind the eye) come out right.
* A triangle is clipped to a convex polygon (at most 3 + the number of
  planes vertices), which is re-fanned from its first vertex into
  triangles (v0, v_k, v_k+1).  Each output vertex is a point of the input
  triangle, and its attributes are interpolated *linearly in clip space*
  with the same parameter as its position (which is what makes
  perspective-correct interpolation afterwards correct).  Output keeps the
  input's orientation and order: the pieces of triangle a come before those
  of triangle b > a, and carry ``source[a]``.
* Degenerate output: a polygon with fewer than three vertices is dropped;
  a triangle lying exactly in a clip plane is kept if it is inside the
  closed volume.  A clipped part with w = 0 everywhere (only the apex) is
  dropped, as for lines.
* The ``GuardBand`` given to every call describes the viewport: variants
  that clip fully (Sutherland-Hodgman against the six planes) ignore it;
  guard-band variants clip only against the near plane (z >= -w) and the
  guard-band planes |x| <= gx w, |y| <= gy w (so snapped window coordinates
  stay within :data:`workbench.stages.raster.MAX_WINDOW_COORD`), and leave
  the rest to the rasterizer's scissor and depth-range test.  The far
  plane is not clipped by guard-band variants.

Data (struct of arrays):

=============== ============================================================
ClipTriangles   xyzw float64 (M, 3, 4); attrs float64 (M, 3, K);
                source int64 (M,)
GuardBand       gx, gy: guard-band half-widths in NDC units (>= 1)
=============== ============================================================

Protocol: ``clip(tris: ClipTriangles, guard: GuardBand) -> ClipTriangles``.

>>> t = ClipTriangles.from_arrays([[[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]]])
>>> t.n, t.n_attrs
(1, 0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..validate import as_float_array, as_int_array
from .raster import MAX_WINDOW_COORD


@dataclass(frozen=True)
class ClipTriangles:
    """M triangles in clip coordinates, with per-vertex attributes."""

    xyzw: np.ndarray
    attrs: np.ndarray
    source: np.ndarray

    @property
    def n(self) -> int:
        return int(self.xyzw.shape[0])

    @property
    def n_attrs(self) -> int:
        return int(self.attrs.shape[2])

    @classmethod
    def from_arrays(cls, xyzw, attrs=None, source=None, argument: str = "triangles") -> "ClipTriangles":
        """Validate: finite float64 (M, 3, 4); attrs (M, 3, K) or none;
        source defaults to 0..M-1."""
        xyzw = as_float_array(xyzw, f"{argument}.xyzw", (3, 4))
        m = xyzw.shape[0]
        if attrs is None:
            attrs = np.zeros((m, 3, 0))
        else:
            attrs = as_float_array(attrs, f"{argument}.attrs")
            if attrs.ndim != 3 or attrs.shape[:2] != (m, 3):
                raise InputError(f"{argument}.attrs", f"must have shape ({m}, 3, K), got {attrs.shape}")
        source = np.arange(m, dtype=np.int64) if source is None else as_int_array(source, f"{argument}.source")
        if source.shape != (m,):
            raise InputError(f"{argument}.source", f"must have shape ({m},), got {source.shape}")
        big = float(np.max(np.abs(xyzw))) if m else 0.0
        if big > 2.0 ** 500:
            raise InputError(f"{argument}.xyzw", f"|coordinate| {big:g} is too large (limit 2**500: "
                             "products of coordinates must not overflow)")
        return cls(xyzw, attrs, source)

    @classmethod
    def empty(cls, n_attrs: int = 0) -> "ClipTriangles":
        return cls(np.zeros((0, 3, 4)), np.zeros((0, 3, n_attrs)), np.zeros(0, np.int64))

    def take(self, index) -> "ClipTriangles":
        return ClipTriangles(self.xyzw[index], self.attrs[index], self.source[index])


@dataclass(frozen=True)
class GuardBand:
    """Guard-band half-widths in NDC units: the band is |x/w| <= gx, |y/w| <= gy."""

    gx: float
    gy: float

    def __post_init__(self):
        for name in ("gx", "gy"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                    or not np.isfinite(v) or v < 1:
                raise InputError("guard", f"{name} must be a finite number >= 1, got {v!r}")
            object.__setattr__(self, name, float(v))

    @classmethod
    def for_viewport(cls, width: float, height: float, margin: float = 0.5) -> "GuardBand":
        """The widest band whose window coordinates stay within
        ``margin * MAX_WINDOW_COORD`` for a viewport of ``width x height``
        pixels (window x = (x_ndc + 1) width / 2 + x0)."""
        if not (width > 0 and height > 0):
            raise InputError("viewport", f"size must be positive, got {width}x{height}")
        lim = margin * MAX_WINDOW_COORD
        return cls(max(1.0, 2.0 * lim / width - 1.0), max(1.0, 2.0 * lim / height - 1.0))


def in_clip_volume(xyzw: np.ndarray, guard: GuardBand | None = None, tol: float = 0.0) -> np.ndarray:
    """Whether each point (..., 4) lies in the closed clip volume (or, with
    ``guard``, in the guard-band volume: near plane and |x| <= gx w,
    |y| <= gy w), with a relative tolerance ``tol`` of |w|."""
    x, y, z, w = (xyzw[..., k] for k in range(4))
    slack = tol * np.abs(w) + tol
    gx, gy = (1.0, 1.0) if guard is None else (guard.gx, guard.gy)
    ok = (np.abs(x) <= gx * w + slack) & (np.abs(y) <= gy * w + slack) & (z >= -w - slack)
    if guard is None:
        ok &= z <= w + slack
    return ok


def clip(impl, tris: ClipTriangles, guard: GuardBand) -> ClipTriangles:
    """Stage boundary: validate once, call the implementation, check shapes."""
    if not isinstance(tris, ClipTriangles):
        raise InputError("triangles", f"must be ClipTriangles, got {type(tris).__name__}")
    if not isinstance(guard, GuardBand):
        raise InputError("guard", f"must be a GuardBand, got {type(guard).__name__}")
    if tris.n == 0:
        return ClipTriangles.empty(tris.n_attrs)
    return impl.clip(tris, guard)
