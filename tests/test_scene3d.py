"""Transforms, cameras, projections and shadow matrices of the 3D scene model
(workbench.scene3d.transforms / camera / shadow)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.scene3d import camera as cam
from workbench.scene3d import transforms as tf
from workbench.scene3d.shadow import shadow_matrix

finite = st.floats(-100, 100, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(finite, finite, finite)
angle = st.floats(-720, 720, allow_nan=False, allow_infinity=False)
axis = vec3.filter(lambda v: np.linalg.norm(v) > 1e-3)
factor = st.floats(0.05, 20, allow_nan=False) | st.floats(-20, -0.05, allow_nan=False)


# -- transforms ---------------------------------------------------------------

@given(vec3)
def test_translate_inverse(d):
    T = tf.translate(*d)
    assert np.allclose(tf.inverse_translate(T), tf.translate(*(-np.array(d))))
    assert np.allclose(tf.inverse_translate(T) @ T, np.eye(4))


@given(angle, axis)
def test_rotation_inverse_is_transpose(a, u):
    R = tf.rotate(a, u)
    assert np.allclose(R[:3, :3].T @ R[:3, :3], np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(R[:3, :3]), 1.0)
    assert np.allclose(tf.inverse_rotate(R), R.T, atol=1e-12)
    assert np.allclose(tf.rotate(-a, u), R.T, atol=1e-12)


@given(factor, factor, factor)
def test_scale_inverse(sx, sy, sz):
    S = tf.scale(sx, sy, sz)
    assert np.allclose(tf.inverse_scale(S) @ S, np.eye(4))
    assert np.allclose(tf.inverse_scale(S), tf.scale(1 / sx, 1 / sy, 1 / sz))


@given(finite, finite, finite)
def test_shear_inverse(a, b, c):
    H = tf.shear(xy=a / 10, xz=b / 10, zy=c / 10)
    assert np.allclose(tf.inverse_shear(H) @ H, np.eye(4), atol=1e-9)


@given(angle, axis, vec3)
def test_rotation_about_a_point_fixes_the_axis_line(a, u, p):
    M = tf.rotate(a, u, point=p)
    line = np.array(p) + np.outer([-2.0, 0.0, 1.5], u)
    assert np.allclose(tf.apply(M, line), line, atol=1e-9 * (1 + np.abs(line).max()))


@given(angle, axis)
def test_rodrigues_matches_the_textbook_alignment_construction(a, u):
    """R = Rx^-1 Ry^-1 Rz(theta) Ry Rx (3.10): align the axis with z, turn, undo."""
    u = np.array(u) / np.linalg.norm(u)
    d = math.hypot(u[1], u[2])
    ax = math.degrees(math.atan2(u[1], u[2])) if d > 0 else 0.0   # Rx turns u into the xz plane
    ay = math.degrees(math.atan2(-u[0], d))                        # Ry turns it onto z
    Rx, Ry = tf.rotate_x(ax), tf.rotate_y(ay)
    assert np.allclose(tf.apply(Ry @ Rx, [u]), [[0, 0, 1]], atol=1e-12)
    R = Rx.T @ Ry.T @ tf.rotate_z(a) @ Ry @ Rx
    assert np.allclose(R, tf.rotate(a, u), atol=1e-12)


def test_axis_rotations_are_right_handed():
    assert np.allclose(tf.apply(tf.rotate_z(90), [[1, 0, 0]]), [[0, 1, 0]])
    assert np.allclose(tf.apply(tf.rotate_x(90), [[0, 1, 0]]), [[0, 0, 1]])
    assert np.allclose(tf.apply(tf.rotate_y(90), [[0, 0, 1]]), [[1, 0, 0]])
    assert np.array_equal(tf.rotate_z(90)[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]])  # exact at 90
    for f, ax in ((tf.rotate_x, [1, 0, 0]), (tf.rotate_y, [0, 1, 0]), (tf.rotate_z, [0, 0, 1])):
        assert np.allclose(f(37), tf.rotate(37, ax))


def test_concatenation_order_TRS():
    """M = T R S: a point is scaled first, then rotated, then translated."""
    T, R, S = tf.translate(5, 0, 0), tf.rotate_z(90), tf.scale(2, 3, 1)
    M = tf.compose(T, R, S)
    assert np.allclose(M, T @ R @ S)
    # (1, 1, 0) -S-> (2, 3, 0) -R-> (-3, 2, 0) -T-> (2, 2, 0)
    assert np.allclose(tf.apply(M, [[1, 1, 0]]), [[2, 2, 0]])
    assert not np.allclose(tf.apply(tf.compose(S, R, T), [[1, 1, 0]]), [[2, 2, 0]])
    assert np.allclose(tf.compose(), np.eye(4))


@given(factor, factor, factor)
def test_reflection_flips_winding(sx, sy, sz):
    tri = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0.5]])
    M = tf.scale(sx, sy, sz)
    q = tf.apply(M, tri)
    n0 = np.cross(tri[1] - tri[0], tri[2] - tri[0])
    n1 = np.cross(q[1] - q[0], q[2] - q[0])
    # the transformed face normal agrees with the normal matrix's image of n0 iff det > 0
    n_expected = n0 @ np.linalg.inv(M[:3, :3])
    assert np.sign(n1 @ n_expected) == np.sign(tf.determinant3(M))


def test_textbook_shear():
    H = tf.shear_angle(45)
    assert np.allclose(tf.apply(H, [[0, 1, 0]]), [[1, 1, 0]])
    assert np.allclose(tf.shear_angle(90), np.eye(4))
    with pytest.raises(InputError, match="theta"):
        tf.shear_angle(0)


@pytest.mark.parametrize("call, arg", [
    (lambda: tf.rotate(10, [0, 0, 0]), "axis"),
    (lambda: tf.translate(1, math.nan, 0), "translate"),
    (lambda: tf.rotate_x(math.inf), "angle"),
    (lambda: tf.inverse_scale(tf.scale(1, 0, 1)), "scale"),
    (lambda: tf.compose(np.eye(3)), "matrices[0]"),
])
def test_transform_errors(call, arg):
    with pytest.raises(InputError) as e:
        call()
    assert e.value.argument == arg


# -- cameras ------------------------------------------------------------------

@given(vec3, vec3, axis)
def test_look_at_maps_eye_to_origin_and_at_to_minus_z(e, a, up):
    e, a = np.array(e), np.array(a)
    d = a - e
    if not np.any(d):
        with pytest.raises(InputError, match="camera.at"):
            cam.look_at(e, a, up)
        return
    ds, us = d / np.abs(d).max(), np.array(up) / np.abs(up).max()      # rescaled: no underflow
    sine = np.linalg.norm(np.cross(us, ds)) / (np.linalg.norm(us) * np.linalg.norm(ds))
    if sine == 0:
        with pytest.raises(InputError, match="camera.up"):
            cam.look_at(e, a, up)
        return
    if sine < 1e-3 or np.linalg.norm(d) < 1e-6 * (1 + np.abs(e).max()):
        return          # nearly parallel or nearly coincident: an error or a valid frame, both fine
    V = cam.look_at(e, a, up)
    assert np.allclose(V[:3, :3] @ V[:3, :3].T, np.eye(3), atol=1e-9)
    assert np.isclose(np.linalg.det(V[:3, :3]), 1)
    q = tf.apply(V, [e, a])
    scale = 1 + np.abs(e).max() + np.abs(a).max()
    assert np.allclose(q[0], 0, atol=1e-9 * scale)
    assert np.allclose(q[1][:2], 0, atol=1e-9 * scale) and q[1][2] < 0
    assert np.isclose(-q[1][2], np.linalg.norm(d))
    # up lands in the upper half of the view plane
    assert (V[:3, :3] @ np.asarray(up, float))[1] > 0
    assert np.allclose(V, cam.view_from_vrp(e, e - a, up))


@pytest.mark.parametrize("eye, at, up, arg", [
    ([0, 0, 5], [0, 0, 0], [0, 0, 1], "camera.up"),     # parallel to the view direction
    ([0, 0, 5], [0, 0, 0], [0, 0, -3], "camera.up"),
    ([0, 0, 5], [0, 0, 0], [0, 0, 0], "camera.up"),
    ([1, 2, 3], [1, 2, 3], [0, 1, 0], "camera.at"),     # eye == at
])
def test_look_at_errors(eye, at, up, arg):
    with pytest.raises(InputError) as e:
        cam.look_at(eye, at, up)
    assert e.value.argument == arg


def test_look_at_is_scale_robust():
    """Coordinates far from 1 (whose squares overflow or underflow) still give an orthonormal frame."""
    for e, a in (([1e200, 1e200, 0], [0, 0, 0]), ([1e-200, 0, 3e-200], [0, 0, 0])):
        V = cam.look_at(e, a, [0, 1, 0])
        assert np.allclose(V[:3, :3] @ V[:3, :3].T, np.eye(3))
        d = np.array(e) / np.abs(e).max()                       # the view-plane normal, rescaled
        assert np.allclose(V[:3, :3] @ (d / np.linalg.norm(d)), [0, 0, 1])


def test_vrp_errors():
    with pytest.raises(InputError, match="camera.vpn"):
        cam.view_from_vrp([0, 0, 0], [0, 0, 0], [0, 1, 0])
    with pytest.raises(InputError, match="camera.vup"):
        cam.view_from_vrp([0, 0, 0], [0, 2, 0], [0, 1, 0])


def _corners(l, r, b, t, n, f, perspective):
    out = []
    for z, d in ((-n, n), (-f, f)):
        k = d / n if perspective else 1.0
        out += [[x * k, y * k, z] for x in (l, r) for y in (b, t)]
    return np.array(out)


NDC_CORNERS = np.array([[x, y, z] for z in (-1, 1) for x in (-1, 1) for y in (-1, 1)], dtype=float)


@pytest.mark.parametrize("vol", [(-1, 1, -1, 1, 1, 10), (-2, 3, -0.5, 4, 0.5, 100), (0.1, 0.2, 1, 3, 2, 3)])
def test_frustum_maps_corners_to_the_ndc_cube(vol):
    P = cam.frustum(*vol)
    assert np.allclose(tf.apply(P, _corners(*vol, True)), NDC_CORNERS)


@pytest.mark.parametrize("vol", [(-1, 1, -1, 1, 1, 10), (-2, 3, -0.5, 4, -5, 100), (0.1, 0.2, 1, 3, 0, 3)])
def test_ortho_maps_corners_to_the_ndc_cube(vol):
    P = cam.ortho(*vol)
    assert np.allclose(tf.apply(P, _corners(*vol, False)), NDC_CORNERS)
    assert np.array_equal(P[3], [0, 0, 0, 1])


@given(st.floats(1, 179), st.floats(0.1, 10), st.floats(0.01, 10), st.floats(1.01, 1000))
def test_perspective_is_the_symmetric_frustum(fovy, aspect, near, ratio):
    far = near * ratio
    t = near * math.tan(math.radians(fovy) / 2)
    P = cam.perspective(fovy, aspect, near, far)
    assert np.allclose(P, cam.frustum(-t * aspect, t * aspect, -t, t, near, far), rtol=1e-9, atol=1e-12)
    assert math.isclose(cam.projection_aspect(P), aspect)


def test_perspective_division():
    """w_clip = -z_eye; NDC x = x_eye / (-z_eye) scaled; depth increases with distance."""
    P = cam.perspective(90, 1.0, 1.0, 100.0)
    pts = np.array([[1.0, 0.5, -2.0, 1.0], [1.0, 0.5, -4.0, 1.0]])
    clip = pts @ P.T
    assert np.allclose(clip[:, 3], [2, 4])
    ndc = clip[:, :3] / clip[:, 3:]
    assert np.allclose(ndc[:, 0], [0.5, 0.25]) and np.allclose(ndc[:, 1], [0.25, 0.125])
    assert ndc[0, 2] < ndc[1, 2]


@pytest.mark.parametrize("call, arg", [
    (lambda: cam.perspective(0, 1, 1, 10), "projection.fovy"),
    (lambda: cam.perspective(180, 1, 1, 10), "projection.fovy"),
    (lambda: cam.perspective(60, 0, 1, 10), "projection.aspect"),
    (lambda: cam.perspective(60, 1, 0, 10), "projection.near"),
    (lambda: cam.perspective(60, 1, 5, 5), "projection.far"),
    (lambda: cam.frustum(1, -1, -1, 1, 1, 10), "projection.left"),
    (lambda: cam.frustum(-1, 1, 1, 1, 1, 10), "projection.bottom"),
    (lambda: cam.frustum(-1, 1, -1, 1, -1, 10), "projection.near"),
    (lambda: cam.ortho(-1, 1, -1, 1, 10, 1), "projection.far"),
    (lambda: cam.oblique(0, 45, -1, 1, -1, 1, 1, 10), "projection.theta"),
    (lambda: cam.oblique(45, 180, -1, 1, -1, 1, 1, 10), "projection.phi"),
    (lambda: cam.axonometric("cabinet"), "projection.kind"),
    (lambda: cam.axonometric("isometric", alpha=10), "projection.alpha"),
    (lambda: cam.axonometric("dimetric", beta=10), "projection.beta"),
    (lambda: cam.frustum(-1e308, 1e308, -1, 1, 1, 2), "projection"),     # overflows: an error, not zeros
    (lambda: cam.ortho(-1e-320, 1e-320, -1, 1, 1, 2), "projection"),
    (lambda: cam.look_at([1e308, 0, 0], [-1e308, 0, 0]), "camera.at"),
])
def test_projection_errors(call, arg):
    with pytest.raises(InputError) as e:
        call()
    assert e.value.argument == arg


@given(st.floats(5, 175), st.floats(5, 175), finite, finite)
def test_oblique_properties(theta, phi, x, y):
    vol = (-2, 2, -1, 1, 1, 10)
    P = cam.oblique(theta, phi, *vol)
    O = cam.ortho(*vol)
    # a point on the projection plane z = 0 projects as orthographically
    assert np.allclose(tf.apply(P, [[x, y, 0]])[:, :2], tf.apply(O, [[x, y, 0]])[:, :2])
    # points along the direction of projection land on the same image point
    dop = np.array([1 / math.tan(math.radians(theta)), 1 / math.tan(math.radians(phi)), 1.0])
    q = tf.apply(P, [[x, y, -3.0], np.array([x, y, -3.0]) + 2.5 * dop])
    assert np.allclose(q[0, :2], q[1, :2], atol=1e-9 * (1 + abs(x) + abs(y)))
    # planes parallel to the projection plane keep their shape: translated only
    a = tf.apply(P, [[x, y, -4.0], [x + 1, y + 2, -4.0]])
    b = tf.apply(O, [[x, y, -4.0], [x + 1, y + 2, -4.0]])
    assert np.allclose(a[1] - a[0], b[1] - b[0])
    assert np.allclose(cam.oblique(90, 90, *vol), O)


def _foreshortening(R):
    return np.linalg.norm(R[:2, :3], axis=0)     # projected length of each unit axis


def test_axonometric_properties():
    iso = cam.axonometric("isometric")
    assert np.allclose(tf.apply(iso, [[1, 1, 1]]), [[0, 0, math.sqrt(3)]])
    f = _foreshortening(iso)
    assert np.allclose(f, math.sqrt(2 / 3))
    img = iso[:2, :3].T                            # images of the axes, 2D
    cosines = [img[i] @ img[j] / (np.linalg.norm(img[i]) * np.linalg.norm(img[j])) for i, j in ((0, 1), (1, 2), (0, 2))]
    assert np.allclose(cosines, -0.5)              # 120 degrees apart
    for kind, kw in (("dimetric", {}), ("dimetric", {"alpha": 50}), ("trimetric", {}), ("trimetric", {"alpha": 10, "beta": 20})):
        R = cam.axonometric(kind, **kw)
        assert np.allclose(R[:3, :3] @ R[:3, :3].T, np.eye(3))
        f = _foreshortening(R)
        if kind == "dimetric":
            assert np.isclose(f[0], f[2]) and not np.isclose(f[0], f[1])
        else:
            assert len({round(v, 6) for v in f}) == 3


@given(st.integers(1, 4000), st.integers(1, 4000), st.floats(0.05, 20))
def test_letterbox_is_the_largest_centred_viewport(W, H, aspect):
    x, y, w, h = cam.letterbox(W, H, aspect)
    assert math.isclose(w / h, aspect, rel_tol=1e-12)
    assert (math.isclose(w, W) or math.isclose(h, H)) and w <= W * (1 + 1e-12) and h <= H * (1 + 1e-12)
    assert math.isclose(x + w / 2, W / 2) and math.isclose(y + h / 2, H / 2)


# -- shadows ------------------------------------------------------------------

@given(vec3, st.floats(0.5, 50), st.floats(-20, 20), st.floats(-20, 20), st.floats(0.05, 0.95))
def test_shadow_point_light_projects_onto_the_plane(n, d, px, pz, frac):
    n = np.array(n)
    if np.linalg.norm(n) < 1e-2:
        return
    n = n / np.linalg.norm(n)
    plane = np.append(n, -1.0)                    # n.p = 1
    light = n * (1 + d)                           # on the positive side, at height d
    base = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0])
    on_plane = n + px * base / np.linalg.norm(base) + pz * np.cross(n, base) / np.linalg.norm(base)
    p = light + frac * (on_plane - light)         # a point between the light and the plane
    M = shadow_matrix(light, plane, offset=0.0)
    q = tf.apply(M, [p])[0]
    assert np.isclose(q @ n - 1, 0, atol=1e-8 * (1 + np.abs(q).max()))
    assert np.allclose(q, on_plane, atol=1e-8 * (1 + np.abs(on_plane).max()))
    # with the offset, the shadow lies just above the plane, towards the light
    q2 = tf.apply(shadow_matrix(light, plane, offset=1e-3), [p])[0]
    assert np.isclose(q2 @ n - 1, 1e-3, atol=1e-7)


def test_shadow_textbook_case_and_distant_light():
    M = shadow_matrix([0, 4, 0], [0, 1, 0, 0], offset=0)
    assert np.allclose(tf.apply(M, [[1, 2, 1], [2, 1, -1]]), [[2, 0, 2], [8 / 3, 0, -4 / 3]])
    D = shadow_matrix([1, -1, 0], [0, 1, 0, 0], offset=0, distant=True)   # rays go down-right
    assert np.allclose(tf.apply(D, [[0, 2, 0]]), [[2, 0, 0]])
    assert np.array_equal(D[3, :3], [0, 0, 0])                              # affine


@pytest.mark.parametrize("light, plane, kw, arg", [
    ([0, 1, 0], [0, 0, 0, 1], {}, "shadow.plane"),
    ([0, 0, 0], [0, 1, 0, 0], {"offset": 0}, "shadow.light"),   # the light on the plane
    ([1, 0, 0], [0, 1, 0, 0], {"distant": True}, "shadow.light"),  # parallel rays
    ([0, 1, 0], [0, 1, 0, 0], {"offset": -1}, "shadow.offset"),
    ([0, 1, 0], [0, 1, math.nan, 0], {}, "shadow.plane"),
])
def test_shadow_errors(light, plane, kw, arg):
    with pytest.raises(InputError) as e:
        shadow_matrix(light, plane, **kw)
    assert e.value.argument == arg


@pytest.mark.parametrize("sign", [1, -1])
def test_shadow_w_is_positive_between_light_and_plane(sign):
    """Whichever way the plane's normal points, w = 1 on the plane and w in (0, 1] towards the light."""
    M = shadow_matrix([0, 4, 0], [0, sign, 0, 0], offset=0)
    h = np.array([[1, 0, 0, 1], [1, 2, 3, 1], [0, 3.9, 0, 1]]) @ M.T
    assert np.isclose(h[0, 3], 1) and np.all(h[:, 3] > 0) and np.all(h[:, 3] <= 1)
    D = shadow_matrix([0, -1, 0], [0, sign, 0, 0], offset=0, distant=True)
    assert np.array_equal(D[3], [0, 0, 0, 1])
