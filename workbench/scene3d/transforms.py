"""Affine transformations in homogeneous coordinates (Angel & Shreiner 3.7-3.10).

Every function returns a 4x4 float64 matrix for **column vectors**: a point
p (x, y, z, 1) maps to q = M p; an (N, 4) array of points maps as
``P @ M.T`` (:func:`apply` does this for (N, 3) points).  Angles are in
degrees; a positive angle turns counter-clockwise when one looks from the
positive end of the axis towards the origin (the right-hand rule, 3.8).

Concatenation (3.10): ``compose(A, B, C) = A @ B @ C`` applies C first,
then B, then A.  The instance transformation is ``M = T R S``: scale first,
then rotate, then translate.  Rotation about a fixed point p_f is
``T(p_f) R T(-p_f)``.

Inverses (3.9): ``T(a)^-1 = T(-a)``, ``R(theta)^-1 = R(-theta) = R^T``,
``S(b)^-1 = S(1/b)``; :func:`inverse_translate`, :func:`inverse_rotate`,
:func:`inverse_scale` and :func:`inverse_shear` build them without a
general matrix inversion.

Degenerate input: a zero-length rotation axis is an InputError naming
``axis``; a zero scale factor is allowed (a singular, flattening matrix;
:func:`inverse_scale` refuses it); non-finite numbers are refused.
Complexity: O(1) per matrix.

>>> import numpy as np
>>> M = compose(translate(1, 0, 0), rotate_z(90), scale(2))   # M = T R S
>>> apply(M, [[1.0, 0.0, 0.0]]).round(12).tolist()
[[1.0, 2.0, 0.0]]
>>> bool(np.allclose(inverse_rotate(rotate(30, [1, 1, 0])) @ rotate(30, [1, 1, 0]), np.eye(4)))
True
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["translate", "rotate_x", "rotate_y", "rotate_z", "rotate", "scale", "shear", "shear_angle",
           "compose", "apply", "apply_vectors", "inverse_translate", "inverse_rotate", "inverse_scale",
           "inverse_shear", "determinant3"]


def _vec3(v, argument: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(argument, f"must be 3 finite numbers, got {v!r}")
    return a


def _finite(x, argument: str) -> float:
    try:
        f = float(x)
    except (TypeError, ValueError):
        raise InputError(argument, f"must be a finite number, got {x!r}") from None
    if not math.isfinite(f):
        raise InputError(argument, f"must be a finite number, got {x!r}")
    return f


def _cos_sin(angle_deg: float) -> tuple[float, float]:
    """cos and sin of an angle in degrees, exact at multiples of 90 degrees
    (so rotate_z(90) is the exact permutation matrix, not one with 6e-17)."""
    a = math.fmod(angle_deg, 360.0)
    quarter = a / 90.0
    if quarter == int(quarter):
        return [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][int(quarter) % 4]
    r = math.radians(a)
    return math.cos(r), math.sin(r)


def translate(dx, dy=None, dz=None) -> np.ndarray:
    """T(dx, dy, dz) (3.9); ``translate([dx, dy, dz])`` is accepted too."""
    d = _vec3(dx if dy is None and dz is None else (dx, dy, dz), "translate")
    m = np.eye(4)
    m[:3, 3] = d
    return m


def rotate_x(angle_deg) -> np.ndarray:
    """R_x(theta): rotation about the x axis (3.9)."""
    c, s = _cos_sin(_finite(angle_deg, "angle"))
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def rotate_y(angle_deg) -> np.ndarray:
    """R_y(theta): rotation about the y axis (3.9); note the sign of sin is
    the other way round, because z x x = y."""
    c, s = _cos_sin(_finite(angle_deg, "angle"))
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def rotate_z(angle_deg) -> np.ndarray:
    """R_z(theta): rotation about the z axis (3.9)."""
    c, s = _cos_sin(_finite(angle_deg, "angle"))
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=np.float64)


def rotate(angle_deg, axis, point=None, argument: str = "axis") -> np.ndarray:
    """Rotation by ``angle_deg`` about the line through ``point`` (default
    the origin) in direction ``axis``.

    The 3x3 part is Rodrigues' formula ``R = cos t I + sin t [u]x + (1 - cos t) u u^T``
    with u the unit axis: the same matrix as the textbook's construction
    ``R_x^-1 R_y^-1 R_z(t) R_y R_x`` (3.10), which aligns the axis with z,
    turns, and undoes the alignment.  With a point, the fixed-point
    composition ``T(p) R T(-p)`` (3.10) so every point of the axis line is
    fixed.  A zero axis is an InputError naming ``argument``.
    """
    t = _finite(angle_deg, "angle")
    u = _vec3(axis, argument)
    norm = float(np.linalg.norm(u))
    if not norm > 0:
        raise InputError(argument, "must be a non-zero vector")
    u = u / norm
    c, s = _cos_sin(t)
    x, y, z = u
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])   # the cross-product matrix [u]x
    m = np.eye(4)
    m[:3, :3] = c * np.eye(3) + s * k + (1.0 - c) * np.outer(u, u)
    if point is not None:
        p = _vec3(point, "point")
        m = translate(p) @ m @ translate(-p)
    return m


def scale(sx, sy=None, sz=None, point=None) -> np.ndarray:
    """S(sx, sy, sz) (3.9) with its fixed point at the origin, or at
    ``point`` (``T(p) S T(-p)``).  ``scale(s)`` is uniform; ``scale([sx, sy,
    sz])`` is accepted.  Negative factors reflect (3.8); a mesh drawn through
    a matrix of negative determinant must have its winding reversed to keep
    front faces counter-clockwise (the scene loader does this)."""
    if sy is None and sz is None:
        arr = np.asarray(sx, dtype=np.float64).reshape(-1)
        f = _vec3(np.repeat(arr, 3) if arr.size == 1 else arr, "scale")
    else:
        f = _vec3((sx, sy, sz), "scale")
    m = np.diag([f[0], f[1], f[2], 1.0])
    if point is not None:
        p = _vec3(point, "point")
        m = translate(p) @ m @ translate(-p)
    return m


def shear(xy=0.0, xz=0.0, yx=0.0, yz=0.0, zx=0.0, zy=0.0) -> np.ndarray:
    """The general shear: x' = x + xy y + xz z, y' = yx x + y + yz z,
    z' = zx x + zy y + z (each coefficient ``ab`` adds b times a multiple
    to a).  Its inverse is :func:`inverse_shear` (a general inverse, since
    two shears do not commute); a shear whose 3x3 part is singular (e.g.
    xy = yx = 1) has none."""
    vals = [_finite(v, n) for v, n in zip((xy, xz, yx, yz, zx, zy), ("xy", "xz", "yx", "yz", "zx", "zy"))]
    m = np.eye(4)
    m[0, 1], m[0, 2], m[1, 0], m[1, 2], m[2, 0], m[2, 1] = vals
    return m


def shear_angle(theta_deg) -> np.ndarray:
    """The textbook's shear H(theta) (3.8 and 4.4): x' = x + cot(theta) y,
    pulling the top of the object to the right; theta = 90 is the identity.
    theta must lie in (0, 180) degrees (cot is infinite at 0 and 180)."""
    t = _finite(theta_deg, "theta")
    if not 0.0 < t < 180.0:
        raise InputError("theta", f"must lie in (0, 180) degrees, got {t}")
    c, s = _cos_sin(t)
    return shear(xy=c / s)


def compose(*matrices) -> np.ndarray:
    """``m1 @ m2 @ ... @ mn`` (3.10): the last matrix is applied first.
    No matrices gives the identity."""
    m = np.eye(4)
    for k, a in enumerate(matrices):
        a = np.asarray(a, dtype=np.float64)
        if a.shape != (4, 4):
            raise InputError(f"matrices[{k}]", f"must be 4x4, got shape {a.shape}")
        m = m @ a
    return m


def apply(matrix, points) -> np.ndarray:
    """Transform (N, 3) points by a 4x4 matrix, with perspective division
    when the matrix is projective (w != 1).  Returns (N, 3) float64; empty
    input gives (0, 3)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    h = np.concatenate([p, np.ones((p.shape[0], 1))], axis=1) @ np.asarray(matrix, dtype=np.float64).T
    return h[:, :3] / h[:, 3:4]


def apply_vectors(matrix, vectors) -> np.ndarray:
    """Transform (N, 3) direction vectors (w = 0: translations do not act)."""
    v = np.asarray(vectors, dtype=np.float64).reshape(-1, 3)
    return v @ np.asarray(matrix, dtype=np.float64)[:3, :3].T


def inverse_translate(m) -> np.ndarray:
    """The inverse of a translation matrix: T(-a) (3.9)."""
    return translate(-np.asarray(m, dtype=np.float64)[:3, 3])


def inverse_rotate(m) -> np.ndarray:
    """The inverse of a rotation about the origin: R^T (3.9).  For a
    rotation about a point (which has a translation part), the inverse of
    the rigid motion: [R^T, -R^T t]."""
    m = np.asarray(m, dtype=np.float64)
    out = np.eye(4)
    out[:3, :3] = m[:3, :3].T
    out[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return out


def inverse_scale(m) -> np.ndarray:
    """The inverse of a scaling about the origin: S(1/sx, 1/sy, 1/sz) (3.9).
    A zero factor is an InputError (a flattening has no inverse)."""
    d = np.diag(np.asarray(m, dtype=np.float64))[:3]
    if np.any(d == 0):
        raise InputError("scale", f"has a zero factor {d.tolist()}: no inverse")
    return scale(1.0 / d)


def inverse_shear(m) -> np.ndarray:
    """The inverse of a shear (a general 3x3 inverse of its linear part)."""
    m = np.asarray(m, dtype=np.float64)
    if abs(np.linalg.det(m[:3, :3])) < 1e-300:
        raise InputError("shear", "is singular: no inverse")
    out = np.eye(4)
    out[:3, :3] = np.linalg.inv(m[:3, :3])
    return out


def determinant3(m) -> float:
    """The determinant of the linear (3x3) part: negative for a reflection,
    which reverses the orientation of every triangle."""
    return float(np.linalg.det(np.asarray(m, dtype=np.float64)[:3, :3]))
