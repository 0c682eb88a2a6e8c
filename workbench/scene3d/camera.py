"""Cameras and projections (Angel & Shreiner 4.3-4.7): view matrices
(world -> eye) and projection matrices (eye -> clip), OpenGL conventions.

Conventions:

* Eye space is right-handed with the eye at the origin looking down -z,
  y up (4.3).  The camera frame is u (right), v (up), n (backwards, towards
  the viewer): the view matrix has rows u, v, n and maps the eye to the
  origin.
* Projection matrices map the view volume to the clip volume
  -w <= x, y, z <= w; after perspective division the near plane is at
  NDC z = -1 and the far plane at z = +1, left/right at x = -1/+1,
  bottom/top at y = -1/+1 (gluPerspective, glFrustum, glOrtho).  ``near``
  and ``far`` are distances along -z, as in OpenGL.
* The view-plane normal (VPN) of :func:`view_from_vrp` is n, the camera's
  +z axis, pointing from the scene towards the viewer (the camera looks
  along -VPN).  :func:`look_at` derives it as ``eye - at``, so
  ``look_at(e, a, up) == view_from_vrp(e, e - a, up)``.  (The textbook's
  prose writes vpn = a - e; its LookAt code and its matrices use
  n = e - a, which is what is implemented.)
* Aspect ratio: ``aspect = width / height`` of the view volume's window.
  When it differs from the frame buffer's, the scene picks "stretch" (the
  whole frame buffer, distorting the image) or "letterbox" (the largest
  centred viewport of the projection's aspect, 4.6; :func:`letterbox`).

Degenerate input is an InputError naming the camera or projection key
(``camera.at`` when the eye and the at point coincide, ``camera.up`` when
up is zero or parallel to the view direction, ``projection.near`` when
near <= 0 for a perspective, ``projection.left`` for l >= r, ...).
Complexity: O(1).

>>> import numpy as np
>>> from workbench.scene3d.transforms import apply
>>> V = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
>>> apply(V, [[0, 0, 5], [0, 0, 0]]).tolist()
[[0.0, 0.0, 0.0], [0.0, 0.0, -5.0]]
>>> P = perspective(90, 1.0, 1.0, 10.0)
>>> apply(P, [[-1, -1, -1], [10, 10, -10]]).round(12).tolist()
[[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]
>>> letterbox(400, 200, 1.0)
(100.0, 0.0, 200.0, 200.0)
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .transforms import _cos_sin, _finite, _vec3, rotate_x, rotate_y

__all__ = ["look_at", "view_from_vrp", "perspective", "frustum", "ortho", "oblique", "oblique_shear",
           "axonometric", "AXONOMETRIC_KINDS", "letterbox", "projection_aspect"]

AXONOMETRIC_KINDS = ("isometric", "dimetric", "trimetric")

#: The isometric tilt: the angle whose tangent is 1/sqrt(2) (35.264 degrees).
ISOMETRIC_ALPHA = math.degrees(math.atan(1.0 / math.sqrt(2.0)))


def _camera_frame(position, n, up, where: str, n_key: str, up_key: str) -> np.ndarray:
    if not np.all(np.isfinite(n)):
        raise InputError(f"{where}.{n_key}", "the camera's coordinates are too large to represent in float64")
    # pre-scale by the largest component so that norms cannot overflow or underflow
    n = n / max(float(np.abs(n).max()), 1e-300) if np.any(n) else n
    up = up / max(float(np.abs(up).max()), 1e-300) if np.any(up) else up
    norm = float(np.linalg.norm(n))
    if not norm > 0:
        raise InputError(f"{where}.{n_key}", "must be a non-zero vector" if n_key != "at"
                         else "coincides with the eye: no view direction")
    n = n / norm
    up_norm = float(np.linalg.norm(up))
    if not up_norm > 0:
        raise InputError(f"{where}.{up_key}", "must be a non-zero vector")
    u = np.cross(up, n)
    un = float(np.linalg.norm(u))
    if not un > 1e-9 * up_norm:
        raise InputError(f"{where}.{up_key}", f"is parallel to the view direction {(-n).tolist()}: "
                         "no unique up direction")
    u = u / un
    v = np.cross(n, u)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = u, v, n
    with np.errstate(all="ignore"):
        m[:3, 3] = -m[:3, :3] @ position
    if not np.all(np.isfinite(m)):
        raise InputError(f"{where}.{'eye' if n_key == 'at' else 'vrp'}",
                         "the camera's coordinates are too large to represent in float64")
    return m


def look_at(eye, at, up=(0.0, 1.0, 0.0), where: str = "camera") -> np.ndarray:
    """The view matrix of a camera at ``eye`` looking at ``at`` (4.3, the
    look-at function): n = normalize(eye - at), u = normalize(up x n),
    v = n x u.  Maps eye to the origin and at onto the -z axis.
    ``up`` need not be perpendicular to the view direction (it is projected
    onto the view plane).  Errors name ``where.at`` (eye == at) or
    ``where.up`` (zero, or parallel to the view direction)."""
    e = _vec3(eye, f"{where}.eye")
    a = _vec3(at, f"{where}.at")
    u = _vec3(up, f"{where}.up")
    with np.errstate(over="ignore", invalid="ignore"):
        n = e - a
    return _camera_frame(e, n, u, where, "at", "up")


def view_from_vrp(vrp, vpn, vup, where: str = "camera") -> np.ndarray:
    """The view-orientation matrix from the view-reference point, view-plane
    normal and view-up vector (4.3): n = normalize(VPN), u = normalize(VUP x n),
    v = n x u; VRP maps to the origin.  Errors name ``where.vpn`` (zero) or
    ``where.vup`` (zero or parallel to VPN)."""
    p = _vec3(vrp, f"{where}.vrp")
    n = _vec3(vpn, f"{where}.vpn")
    u = _vec3(vup, f"{where}.vup")
    return _camera_frame(p, n, u, where, "vpn", "vup")


def _representable(m: np.ndarray, where: str, what: str) -> np.ndarray:
    """Refuse a matrix whose entries overflowed or whose scale underflowed to
    zero (a view volume of 1e-320 or 1e308 units): an error, not garbage."""
    if not np.all(np.isfinite(m)) or m[0, 0] == 0 or m[1, 1] == 0 or m[2, 2] == 0:
        raise InputError(where, f"the {what} is too large or too small to represent in float64")
    return m


def _check_volume(left, right, bottom, top, near, far, where: str, perspective_volume: bool):
    vals = [_finite(v, f"{where}.{k}") for v, k in zip((left, right, bottom, top, near, far),
                                                       ("left", "right", "bottom", "top", "near", "far"))]
    l, r, b, t, n, f = vals
    if not l < r:
        raise InputError(f"{where}.left", f"must be less than right, got left={l}, right={r}")
    if not b < t:
        raise InputError(f"{where}.bottom", f"must be less than top, got bottom={b}, top={t}")
    if perspective_volume and not n > 0:
        raise InputError(f"{where}.near", f"must be positive for a perspective projection, got {n}")
    if not n < f:
        raise InputError(f"{where}.far", f"must be greater than near, got near={n}, far={f}")
    return vals


def frustum(left, right, bottom, top, near, far, where: str = "projection") -> np.ndarray:
    """The perspective projection of the frustum with the window [l, r] x
    [b, t] on the near plane (glFrustum, 4.6-4.7); 0 < near < far."""
    l, r, b, t, n, f = _check_volume(left, right, bottom, top, near, far, where, True)
    with np.errstate(all="ignore"):
        m = np.array([[2 * n / (r - l), 0, (r + l) / (r - l), 0],
                      [0, 2 * n / (t - b), (t + b) / (t - b), 0],
                      [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                      [0, 0, -1, 0]], dtype=np.float64)
    return _representable(m, where, "view volume")


def perspective(fovy_deg, aspect, near, far, where: str = "projection") -> np.ndarray:
    """The symmetric perspective projection (gluPerspective, 4.6): vertical
    field of view ``fovy_deg`` in (0, 180), ``aspect`` = width / height > 0,
    0 < near < far.  Equals ``frustum(-r, r, -t, t, near, far)`` with
    t = near tan(fovy / 2), r = t aspect."""
    fovy = _finite(fovy_deg, f"{where}.fovy")
    if not 0.0 < fovy < 180.0:
        raise InputError(f"{where}.fovy", f"must lie in (0, 180) degrees, got {fovy}")
    asp = _finite(aspect, f"{where}.aspect")
    if not asp > 0:
        raise InputError(f"{where}.aspect", f"must be positive, got {asp}")
    n, f = _finite(near, f"{where}.near"), _finite(far, f"{where}.far")
    if not n > 0:
        raise InputError(f"{where}.near", f"must be positive, got {n}")
    if not n < f:
        raise InputError(f"{where}.far", f"must be greater than near, got near={n}, far={f}")
    c = 1.0 / math.tan(math.radians(fovy) / 2.0)
    with np.errstate(all="ignore"):
        m = np.array([[c / asp, 0, 0, 0], [0, c, 0, 0],
                      [0, 0, (f + n) / (n - f), 2 * f * n / (n - f)],
                      [0, 0, -1, 0]], dtype=np.float64)
    return _representable(m, where, "view volume")


def ortho(left, right, bottom, top, near, far, where: str = "projection") -> np.ndarray:
    """The orthographic projection of the box [l, r] x [b, t] x [-far, -near]
    (glOrtho, 4.4): translate its centre to the origin, scale its sides to
    length 2 (and flip z).  near < far; near may be zero or negative."""
    l, r, b, t, n, f = _check_volume(left, right, bottom, top, near, far, where, False)
    with np.errstate(all="ignore"):
        m = np.array([[2 / (r - l), 0, 0, -(r + l) / (r - l)],
                      [0, 2 / (t - b), 0, -(t + b) / (t - b)],
                      [0, 0, -2 / (f - n), -(f + n) / (f - n)],
                      [0, 0, 0, 1]], dtype=np.float64)
    return _representable(m, where, "view volume")


def oblique_shear(theta_deg, phi_deg, where: str = "projection") -> np.ndarray:
    """H(theta, phi) (4.4, oblique projections): x' = x - z cot(theta),
    y' = y - z cot(phi), z' = z.  The direction of projection
    (cot theta, cot phi, 1) becomes +z, so the oblique projection turns
    into an orthographic one; theta = phi = 90 is the identity.  Angles lie
    in (0, 180) degrees: the angle the projectors make with the projection
    plane, seen from above (theta) and from the side (phi)."""
    cots = []
    for v, key in ((theta_deg, "theta"), (phi_deg, "phi")):
        a = _finite(v, f"{where}.{key}")
        if not 0.0 < a < 180.0:
            raise InputError(f"{where}.{key}", f"must lie in (0, 180) degrees, got {a}")
        c, s = _cos_sin(a)
        cots.append(c / s)
    m = np.eye(4)
    m[0, 2], m[1, 2] = -cots[0], -cots[1]
    return m


def oblique(theta_deg, phi_deg, left, right, bottom, top, near, far, where: str = "projection") -> np.ndarray:
    """The oblique parallel projection ``ortho(l, r, b, t, n, f) @ H(theta, phi)``
    (4.4): shear the direction of projection onto -z, then project
    orthographically.  Planes z = const keep their shapes and angles
    (only translated), so a face parallel to the projection plane is drawn
    true to shape; theta = phi = 90 is :func:`ortho`.  Cavalier:
    theta = phi = 45 (depth at full length along the diagonal); cabinet:
    cot theta = cot phi = 0.5 / sqrt(2) (depth at half length)."""
    return ortho(left, right, bottom, top, near, far, where) @ oblique_shear(theta_deg, phi_deg, where)


def axonometric(kind: str, alpha=None, beta=None, where: str = "projection") -> np.ndarray:
    """The view rotation of an axonometric preset (4.1, 4.4), to be used
    with an orthographic projection: ``R = R_x(alpha) R_y(-beta)``.

    * ``isometric``: beta = 45, alpha = atan(1 / sqrt 2) = 35.264: the
      view direction is along -(1, 1, 1); the three axes are foreshortened
      equally (each unit axis projects to length sqrt(2/3)) and their
      images meet at 120 degrees.
    * ``dimetric``: beta = 45 and a free tilt alpha (default 20): x and z
      are foreshortened equally, y differently (alpha != 35.264).
    * ``trimetric``: free alpha (default 20) and beta (default 30): all
      three foreshortenings differ.

    The camera then looks from ``R^T (0, 0, 1)`` towards the origin; the
    scene loader places the eye at ``at + distance R^T e_z``.  Angles in
    degrees; alpha in [-90, 90], beta any finite angle.  An unknown kind is
    an InputError naming ``where.kind``; parameters that the kind fixes are
    refused (naming ``where.alpha`` / ``where.beta``).
    """
    if kind not in AXONOMETRIC_KINDS:
        raise InputError(f"{where}.kind", f"unknown axonometric kind {kind!r}; choose one of "
                         f"{', '.join(AXONOMETRIC_KINDS)}")
    if kind == "isometric":
        for v, key in ((alpha, "alpha"), (beta, "beta")):
            if v is not None:
                raise InputError(f"{where}.{key}", "is fixed by the isometric view; use dimetric or trimetric")
        a, b = ISOMETRIC_ALPHA, 45.0
    elif kind == "dimetric":
        if beta is not None:
            raise InputError(f"{where}.beta", "is fixed (45 degrees) by the dimetric view; use trimetric")
        a, b = (20.0 if alpha is None else _finite(alpha, f"{where}.alpha")), 45.0
    else:
        a = 20.0 if alpha is None else _finite(alpha, f"{where}.alpha")
        b = 30.0 if beta is None else _finite(beta, f"{where}.beta")
    if not -90.0 <= a <= 90.0:
        raise InputError(f"{where}.alpha", f"must lie in [-90, 90] degrees, got {a}")
    return rotate_x(a) @ rotate_y(-b)


def letterbox(fb_width, fb_height, aspect) -> tuple[float, float, float, float]:
    """The largest viewport of aspect ratio ``aspect`` (width / height)
    centred in a ``fb_width x fb_height`` frame buffer: (x, y, w, h) in
    pixels, y up (4.6: matching the viewport's aspect to the projection's
    avoids distortion).  Not rounded to whole pixels, so the aspect is
    kept exactly; bands outside it keep the background colour."""
    W, H, a = float(fb_width), float(fb_height), _finite(aspect, "viewport.aspect")
    if not (W > 0 and H > 0 and a > 0):
        raise InputError("viewport", f"width, height and aspect must be positive, got {W}, {H}, {a}")
    if W / H > a:
        w = H * a
        return ((W - w) / 2.0, 0.0, w, H)
    h = W / a
    return (0.0, (H - h) / 2.0, W, h)


def projection_aspect(matrix) -> float:
    """The width / height ratio of a projection's view window, read off
    the matrix (P[1, 1] / P[0, 0]; shears of the oblique projection do not
    change it)."""
    m = np.asarray(matrix, dtype=np.float64)
    return float(m[1, 1] / m[0, 0])
