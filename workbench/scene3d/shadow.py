"""Projected shadows (Angel & Shreiner 4.10): the shadow-projection matrix
that flattens geometry onto a plane along the rays from a light.

A plane is ``(a, b, c, d)``: the points p with ``n . p + d = 0``,
n = (a, b, c).  A light is a homogeneous point L: ``(x, y, z, 1)`` for a
point light, ``(-dx, -dy, -dz, 0)`` for a distant light whose rays travel
in direction (dx, dy, dz) (the point at infinity they come from).  The
matrix

    M = (P . L) I - L P^T          (P = (a, b, c, d) as a column)

maps every point p to the intersection of the line through L and p with
the plane (after perspective division: M is projective for a point light,
affine for a distant one).  It is returned divided by P . L, i.e.
``M = I - L P^T / (P . L)``: the same projection, scaled so that w = 1 on
the plane and 0 < w <= 1 for points between the light and the plane
(whichever side of the plane the light is on; the unscaled matrix gives
w < 0 there when the plane's normal faces away from the light, which clip
space would read as "behind the eye"); for a distant light the last row
is exactly (0, 0, 0, 1).  The textbook's special case (light at (xl, yl,
zl), plane y = 0) is the translate-project-translate-back product
``T(l) M_p T(-l)`` with ``M_p`` having -1/yl in row 4; the general form
above reduces to it up to the (irrelevant) homogeneous scale.

The shadow is drawn by rendering the caster again with the model-view
``V @ M_shadow @ M_model`` in one constant colour (the scene's
:class:`~workbench.scene3d.model.Shadow`): the matrix acts in **world
space**, after the instance transformation.

**Offset against z-fighting.**  The shadow lies exactly in the plane
drawn beneath it, so the two would fight in the z-buffer (depth ties
resolved by rounding).  :func:`shadow_matrix` therefore projects onto the
parallel plane moved ``offset`` world units (default 0.001) along the
unit normal towards the light's side; choose it larger than the depth
buffer's resolution at the plane's distance (for fixed24 and a near plane
at 0.1, a plane 10 units away resolves about 10^2 / (0.1 * 2^24) = 6e-5
units).  ``offset = 0`` projects exactly onto the plane.

Degenerate input (InputError): a zero plane normal (``plane``); a point
light on the (offset) plane or a distant light parallel to it
(``light``), where the projection is undefined.  Geometry on the far side
of a point light from the plane projects to the wrong side (w < 0); the
pipeline's clipping removes it, so casters should lie between the light
and the plane.  Complexity O(1).

>>> M = shadow_matrix([0, 2, 0], [0, 1, 0, 0], offset=0)   # light 2 above the floor y = 0
>>> from workbench.scene3d.transforms import apply
>>> apply(M, [[1, 1, 0]]).tolist()                           # halfway up: twice as far out
[[2.0, 0.0, 0.0]]
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["shadow_matrix", "point_light", "distant_light", "DEFAULT_OFFSET"]

#: World units by which the shadow is lifted off its plane, towards the light.
DEFAULT_OFFSET = 1e-3


def point_light(position) -> np.ndarray:
    """The homogeneous point (x, y, z, 1) of a point light."""
    p = np.asarray(position, dtype=np.float64).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InputError("light", f"a point light's position must be 3 finite numbers, got {position!r}")
    return np.append(p, 1.0)


def distant_light(direction) -> np.ndarray:
    """The homogeneous point at infinity (-d, 0) of a distant light whose
    rays travel in direction d."""
    d = np.asarray(direction, dtype=np.float64).reshape(-1)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
        raise InputError("light", f"a distant light's direction must be a non-zero vector, got {direction!r}")
    return np.append(-d / np.linalg.norm(d), 0.0)


def shadow_matrix(light, plane, offset: float = DEFAULT_OFFSET, distant: bool = False,
                  where: str = "shadow") -> np.ndarray:
    """The 4x4 shadow-projection matrix of ``light`` onto ``plane`` (4.10).

    ``light``: a point light's position (3 numbers), or with
    ``distant=True`` a distant light's travel direction; or a homogeneous
    4-vector (w = 1 point, w = 0 distant, ``distant`` then ignored).
    ``plane``: (a, b, c, d) with a x + b y + c z + d = 0.  ``offset``: see the
    module docstring.  Errors name ``where.plane`` and ``where.light``.
    """
    P = np.asarray(plane, dtype=np.float64).reshape(-1)
    if P.shape != (4,) or not np.all(np.isfinite(P)):
        raise InputError(f"{where}.plane", f"must be 4 finite numbers (a, b, c, d), got {plane!r}")
    nn = float(np.linalg.norm(P[:3]))
    if not nn > 0:
        raise InputError(f"{where}.plane", f"has a zero normal (a, b, c) = {P[:3].tolist()}")
    P = P / nn                                    # unit normal: offset in world units
    L = np.asarray(light, dtype=np.float64).reshape(-1)
    if L.shape == (3,):
        L = distant_light(L) if distant else point_light(L)
    elif L.shape != (4,) or not np.all(np.isfinite(L)) or L[3] not in (0.0, 1.0):
        raise InputError(f"{where}.light", f"must be 3 numbers or a homogeneous (x, y, z, 1 | 0), got {light!r}")
    try:
        off = float(offset)
    except (TypeError, ValueError):
        off = math.nan
    if not (math.isfinite(off) and off >= 0):
        raise InputError(f"{where}.offset", f"must be a finite number >= 0, got {offset!r}")
    side = float(P @ L)                           # > 0: the light is on the normal's side
    if side == 0.0:
        what = "lies on the plane" if L[3] else "travels parallel to the plane"
        raise InputError(f"{where}.light", f"{what}: no shadow projection")
    P = P.copy()
    P[3] -= math.copysign(off, side)              # move the plane towards the light
    dot = float(P @ L)
    if dot == 0.0 or math.copysign(1.0, dot) != math.copysign(1.0, side):
        raise InputError(f"{where}.light", f"is within offset {off} of the plane: no shadow projection")
    M = np.eye(4) - np.outer(L, P) / dot
    if L[3] == 0.0:
        M[3] = (0.0, 0.0, 0.0, 1.0)               # exactly affine (the row is e4 up to rounding)
    return M
