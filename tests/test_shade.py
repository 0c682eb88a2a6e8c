"""Tests of the shade stage, its lighting reference and its helpers.

* The lighting reference (:func:`workbench.stages.shade.lighting`) against
  values computed by hand: head-on and 45-degree distant lights (Phong and
  Blinn-Phong), a point light's attenuation, a spotlight's falloff and cone,
  several lights, several materials, and the spot cone's edge cases
  (``test_spot_cutoff_*``).
* Properties over every registered variant (hypothesis): linearity in the
  lights' intensities and additivity over lights; Phong and Blinn-Phong agree
  at the mirror direction; the n.h formulation (symmetric in l and v, 1 on
  the bisector, 2 (n.h)^2 - 1 = r.v for coplanar vectors); distance
  attenuation; a distant light's invariance to translating the point;
  every backend equals its algorithm's reference within its tolerance, and
  the Numba kernel gives the same bits on 1 and 2 threads.
* Bad input: zero-length normals (the issue's test), non-finite points.
* Silhouette edges: a cube along an axis and off-axis, orthographic view,
  open meshes, an icosphere (one closed loop) and a torus (two loops).
* The shading error on a tessellated sphere ranks flat > Gouraud > Phong.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.exact.shade import exact_sphere_normals, shading_error
from workbench.registry import get_registry
from workbench.scene3d.meshes import face_normals, vertex_normals
from workbench.silhouette import front_facing, silhouette_edges
from workbench.stages import shade as stage
from workbench.stages.shade import Lights, Materials, lighting, unit_normals

REGISTRY = get_registry()
VARIANTS = REGISTRY.variants(stage="shade")


def _param(v):
    marks = () if v.available else (pytest.mark.skip(reason=v.unavailable_reason),)
    return pytest.param(v, id=v.id, marks=marks)


ALL = [_param(v) for v in VARIANTS]
BACKEND_PAIRS = [
    pytest.param(v, REGISTRY.get(f"shade/{v.algorithm}@reference"), id=v.id,
                 marks=() if v.available else (pytest.mark.skip(reason=v.unavailable_reason),))
    for v in VARIANTS if v.backend != "reference"
    and any(w.id == f"shade/{v.algorithm}@reference" for w in VARIANTS)]
ZERO = np.zeros(1, np.int64)


def light(variant, points, normals, material, materials, lights, reflection="phong"):
    return stage.light(variant.implementation(), np.asarray(points, float), np.asarray(normals, float),
                       np.asarray(material, np.int64), materials, lights, reflection)


def is_toon(variant) -> bool:
    return bool(getattr(variant.implementation(), "bands", 0))


def close(a, b, rtol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    return np.all(np.abs(a - b) <= rtol * np.maximum(1.0, np.abs(b)))


# -- the lighting reference against hand-computed values -------------------------------------------

def _ref(points, normals, lights, material=None, reflection="phong", **mat):
    m = Materials.single(**mat) if material is None else material
    p = np.asarray(points, float).reshape(-1, 3)
    return lighting(p, unit_normals(np.asarray(normals, float).reshape(-1, 3)), np.zeros(len(p), np.int64),
                    m, Lights.from_list(lights), reflection)


def test_lighting_head_on_distant():
    # l = n = v = r: every factor is 1: emissive + ka La + kd Ld + ks Ls.
    got = _ref([0, 0, -3], [0, 0, 1], [dict(kind="distant", direction=(0, 0, -1), ambient=0.5, diffuse=1,
                                            specular=(1, 0.5, 0.25))],
               ambient=0.2, diffuse=0.6, specular=0.4, emissive=0.01, shininess=30)
    assert np.allclose(got, [[0.01 + 0.1 + 0.6 + 0.4, 0.01 + 0.1 + 0.6 + 0.2, 0.01 + 0.1 + 0.6 + 0.1]], atol=1e-15)


def test_lighting_45_degrees_phong_and_blinn():
    # l = (1, 0, 1)/sqrt2: l.n = cos 45; Phong r = (-1, 0, 1)/sqrt2, r.v = cos 45;
    # Blinn h bisects l and v = (0, 0, 1): n.h = cos 22.5 deg.
    lights = [dict(kind="distant", direction=(-1, 0, -1), diffuse=1, specular=1)]
    args = ([0, 0, -3], [0, 0, 1], lights)
    mat = dict(diffuse=1.0, specular=1.0, shininess=2.0)
    c45, c225 = math.cos(math.pi / 4), math.cos(math.pi / 8)
    assert np.allclose(_ref(*args, **mat), c45 + c45 ** 2, atol=1e-15)
    assert np.allclose(_ref(*args, reflection="blinn", **mat), c45 + c225 ** 2, atol=1e-15)


def test_lighting_point_light_attenuation():
    # light 2 units along the normal: l = v = n, d = 2, 1/(a + b d + c d^2) = 1/(1 + 1 + 1).
    got = _ref([0, 0, -4], [0, 0, 1], [dict(kind="point", position=(0, 0, -2), diffuse=1, specular=1,
                                            attenuation=(1.0, 0.5, 0.25))], diffuse=0.6, specular=0.3, shininess=9)
    assert np.allclose(got, 0.9 / 3, atol=1e-15)


def test_lighting_spot_falloff_and_cone():
    # spot at the eye looking down -z, cutoff 30, exponent 2; the points face it (n = l).
    lights = [dict(kind="spot", position=(0, 0, 0), direction=(0, 0, -1), cutoff=30, exponent=2, diffuse=1)]
    for deg, want in ((0, 1.0), (20, math.cos(math.radians(20)) ** 2), (29.9, math.cos(math.radians(29.9)) ** 2),
                      (30.1, 0.0), (60, 0.0)):
        p = np.array([0.0, 4 * math.sin(math.radians(deg)), -4 * math.cos(math.radians(deg))])
        assert np.allclose(_ref(p, -p, lights, diffuse=1.0), want, atol=1e-12), deg


def test_lighting_several_lights_and_materials():
    # two materials, an ambient light, a distant light from the side (l.n = 0.6) and one from behind.
    m = Materials.from_list([dict(ambient=0.5, diffuse=1.0), dict(ambient=(1, 0, 0), diffuse=(0, 0.5, 0),
                                                                  emissive=(0, 0, 0.25))])
    lights = Lights.from_list([dict(kind="ambient", ambient=0.2),
                               dict(kind="distant", direction=(-0.8, 0, -0.6), diffuse=1, ambient=0.1),
                               dict(kind="distant", direction=(0, 0, 1), diffuse=5)])
    got = lighting(np.array([[0, 0, -3.0], [1, 1, -3]]), np.array([[0, 0, 1.0], [0, 0, 1]]),
                   np.array([0, 1]), m, lights, "phong")
    want = [[0.5 * 0.3 + 0.6] * 3, [0.3, 0.5 * 0.6, 0.25]]
    assert np.allclose(got, want, atol=1e-15)


def test_lighting_zero_shininess_and_eye():
    # 0**0 = 1: with shininess 0 a lit point gets ks Ls even where r.v <= 0; at the eye, none.
    lights = [dict(kind="distant", direction=(-0.6, 0, -0.8), diffuse=0, specular=1)]  # l = (0.6, 0, 0.8)
    # at (-5, 0, -1): r = (-0.6, 0, 0.8), v = (5, 0, 1)/|.|, r.v < 0, yet (max(r.v, 0))^0 = 1
    assert np.allclose(_ref([-5, 0, -1], [0, 0, 1], lights, specular=1.0, shininess=0.0), 1.0)
    assert np.allclose(_ref([-5, 0, -1], [0, 0, 1], lights, specular=1.0, shininess=1.0), 0.0)
    assert np.allclose(_ref([0, 0, 0], [0, 0, 1], lights, specular=1.0, shininess=0.0), 0.0)


def test_spot_cutoff_90_edge_is_lit():
    lights = [dict(kind="spot", position=(0, 0, 0), direction=(0, 0, -1), cutoff=90, diffuse=1)]
    assert np.allclose(_ref([2, 0, 0], [-1, 0, 0], lights, diffuse=1.0), 1.0)


def test_spot_cutoff_180_is_a_point_light_whatever_the_exponent():
    lights = [dict(kind="spot", position=(0, 0, 0), direction=(0, 0, -1), cutoff=180, exponent=2, diffuse=1)]
    assert np.allclose(_ref([2, 0, 0], [-1, 0, 0], lights, diffuse=1.0), 1.0)


def test_spot_cutoff_180_lights_straight_behind():
    lights = [dict(kind="spot", position=(0, 0, 0), direction=(1, 1, 1), cutoff=180, diffuse=1)]
    assert np.allclose(_ref([-2, -2, -2], [1, 1, 1], lights, diffuse=1.0), 1.0)


# -- strategies ------------------------------------------------------------------------------------

coord = st.floats(-8, 8, allow_nan=False, allow_infinity=False)
vec = st.tuples(coord, coord, coord)
nonzero_vec = vec.filter(lambda v: math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2) > 1e-3)
intensity = st.floats(0, 2, allow_nan=False)
rgb = st.tuples(intensity, intensity, intensity)


@st.composite
def light_dicts(draw, kinds=("ambient", "point", "spot", "distant"), positions=()):
    kind = draw(st.sampled_from(kinds))
    pos = draw(st.sampled_from(list(positions))) if positions and draw(st.booleans()) else draw(vec)
    d = dict(kind=kind, ambient=draw(rgb), diffuse=draw(rgb), specular=draw(rgb), position=tuple(pos),
             direction=draw(nonzero_vec),
             attenuation=(draw(st.floats(0.1, 3)), draw(st.floats(0, 1)), draw(st.floats(0, 0.5))))
    if kind == "spot":
        d["cutoff"] = draw(st.one_of(st.floats(1, 90), st.just(90.0), st.just(180.0)))
        d["exponent"] = draw(st.one_of(st.just(0.0), st.floats(0, 16)))
    return d


@st.composite
def shading_cases(draw, max_points=12, max_lights=4):
    n = draw(st.integers(1, max_points))
    points = np.array(draw(st.lists(vec, min_size=n, max_size=n)), float)
    normals = np.array(draw(st.lists(nonzero_vec, min_size=n, max_size=n)), float)
    mats = draw(st.lists(st.fixed_dictionaries(dict(
        ambient=rgb, diffuse=rgb, specular=rgb, emissive=rgb,
        shininess=st.one_of(st.just(0.0), st.just(1.0), st.floats(0, 300)))), min_size=1, max_size=3))
    materials = Materials.from_list(mats)
    material = np.array(draw(st.lists(st.integers(0, len(mats) - 1), min_size=n, max_size=n)), np.int64)
    lights = draw(st.lists(light_dicts(positions=[tuple(p) for p in points] + [(0.0, 0.0, 0.0)]),
                           max_size=max_lights))
    return points, normals, material, materials, lights, draw(st.sampled_from(stage.REFLECTIONS))


def scaled(lights: list[dict], t: float) -> list[dict]:
    return [dict(d, ambient=tuple(t * np.asarray(d["ambient"])), diffuse=tuple(t * np.asarray(d["diffuse"])),
                 specular=tuple(t * np.asarray(d["specular"]))) for d in lights]


# -- properties over every variant ----------------------------------------------------------------

@pytest.mark.parametrize("variant, reference", BACKEND_PAIRS)
@given(case=shading_cases())
def test_backend_matches_reference(variant, reference, case):
    points, normals, material, materials, lights, reflection = case
    L = Lights.from_list(lights)
    got = light(variant, points, normals, material, materials, L, reflection)
    want = light(reference, points, normals, material, materials, L, reflection)
    tol = variant.implementation().tolerance
    assert close(got, want, tol), (np.abs(got - want).max(), case)


@pytest.mark.parametrize("variant", ALL)
@given(case=shading_cases(max_lights=3), t=st.floats(0, 10))
def test_linear_in_light_intensity(variant, case, t):
    points, normals, material, materials, lights, reflection = case
    e = materials.emissive[material]
    one = light(variant, points, normals, material, materials, Lights.from_list(lights), reflection) - e
    many = light(variant, points, normals, material, materials, Lights.from_list(scaled(lights, t)), reflection) - e
    assert np.all(np.abs(many - t * one) <= 1e-12 * (1 + t * np.abs(one))), (t, case)


@pytest.mark.parametrize("variant", ALL)
@given(case=shading_cases(max_lights=4))
def test_additive_over_lights(variant, case):
    points, normals, material, materials, lights, reflection = case
    e = materials.emissive[material]
    total = light(variant, points, normals, material, materials, Lights.from_list(lights), reflection) - e
    parts = sum((light(variant, points, normals, material, materials, Lights.from_list([d]), reflection) - e
                 for d in lights), np.zeros_like(total))
    assert np.all(np.abs(total - parts) <= 1e-12 * (1 + np.abs(parts)))


@st.composite
def mirror_cases(draw):
    """A unit normal, a light direction with l.n > 0 and the eye at the mirror direction r."""
    n = np.array(draw(nonzero_vec))
    n /= np.linalg.norm(n)
    l = np.array(draw(nonzero_vec))
    l /= np.linalg.norm(l)
    l = l - 2 * (l @ n) * n if l @ n < 0 else l
    assume(l @ n > 0.05)
    r = 2 * (l @ n) * n - l
    dist = draw(st.floats(0.5, 20))
    return n, l, r, dist


@pytest.mark.parametrize("variant", ALL)
@given(case=mirror_cases(), shininess=st.floats(0, 200))
def test_phong_and_blinn_agree_at_the_mirror_direction(variant, case, shininess):
    n, l, r, dist = case
    p = -r * dist  # v = -p / |p| = r
    m = Materials.single(diffuse=0.5, specular=1.0, shininess=shininess)
    L = Lights.from_list([dict(kind="distant", direction=tuple(-l), diffuse=1, specular=1)])
    a = light(variant, [p], [n], ZERO, m, L, "phong")
    b = light(variant, [p], [n], ZERO, m, L, "blinn")
    assert np.allclose(a, b, rtol=0, atol=1e-9 * max(1.0, shininess)), (a, b)
    if not is_toon(variant):
        assert np.allclose(a, 0.5 * (l @ n) + 1.0, atol=1e-9 * max(1.0, shininess))  # (r.v)^a = (n.h)^a = 1


def _spec_only(variant, n, l, v, reflection, shininess=1.0):
    """ks Ls spec for a distant light along l and the eye along v (points at -v)."""
    m = Materials.single(specular=1.0, shininess=shininess)
    L = Lights.from_list([dict(kind="distant", direction=tuple(-l), diffuse=0, specular=1)])
    return float(light(variant, [-3 * v], [n], ZERO, m, L, reflection)[0, 0])


@st.composite
def unit_vectors(draw):
    v = np.array(draw(nonzero_vec))
    return v / np.linalg.norm(v)


SMOOTH = [p for p in ALL if not is_toon(p.values[0])]


@pytest.mark.parametrize("variant", SMOOTH)
@given(n=unit_vectors(), l=unit_vectors(), v=unit_vectors(), shininess=st.floats(0.5, 100))
def test_specular_symmetric_in_l_and_v(variant, n, l, v, shininess):
    """(r.v) = 2 (l.n)(v.n) - l.v and n.h with h = (l + v)/|l + v| are both symmetric in l and v."""
    l, v = (u - 2 * (u @ n) * n if u @ n < 0 else u for u in (l, v))  # into n's hemisphere
    assume(l @ n > 1e-3 and v @ n > 1e-3)
    for reflection in stage.REFLECTIONS:
        a = _spec_only(variant, n, l, v, reflection, shininess)
        b = _spec_only(variant, n, v, l, reflection, shininess)
        # r.v and n.h are symmetric up to rounding (~1e-16); x**a with a < 1 amplifies that near
        # x = 0 (|x**a - y**a| <= |x - y|**a), so the bound grows as the exponent drops below 1.
        tol = max(1e-9 * max(1.0, shininess), 4.0 * (1e-15) ** min(shininess, 1.0))
        assert abs(a - b) <= tol, (reflection, a, b)


@pytest.mark.parametrize("variant", SMOOTH)
@given(n=unit_vectors(), l=unit_vectors(), shininess=st.floats(0, 300))
def test_blinn_is_one_on_the_bisector(variant, n, l, shininess):
    """When n bisects l and v (the eye at the mirror of l about n... and so h = n), (n.h)^a = 1."""
    l = l - 2 * (l @ n) * n if l @ n < 0 else l
    assume(l @ n > 0.05)
    v = 2 * (l @ n) * n - l  # the mirror of l about n: h = normalize(l + v) = n
    assert abs(_spec_only(variant, n, l, v, "blinn", shininess) - 1.0) <= 1e-9 * max(1.0, shininess)


@pytest.mark.parametrize("variant", SMOOTH)
@given(theta_l=st.floats(-1.5, 1.5), theta_v=st.floats(-1.5, 1.5))
def test_coplanar_half_angle(variant, theta_l, theta_v):
    """For l, v, n in one plane the angle between n and h is half that between r and v:
    r.v = 2 (n.h)^2 - 1 (textbook 5.3: Blinn-Phong needs a larger exponent for the same highlight)."""
    n = np.array([0.0, 0.0, 1.0])
    l = np.array([math.sin(theta_l), 0.0, math.cos(theta_l)])
    v = np.array([math.sin(theta_v), 0.0, math.cos(theta_v)])
    nh = _spec_only(variant, n, l, v, "blinn")
    rv = _spec_only(variant, n, l, v, "phong")
    assert abs(max(2 * nh * nh - 1, 0.0) - rv) <= 1e-12


@pytest.mark.parametrize("variant", ALL)
@given(d=st.floats(0.01, 100), a=st.floats(0.1, 5), b=st.floats(0, 2), c=st.floats(0, 2), n=unit_vectors())
def test_distance_attenuation(variant, d, a, b, c, n):
    """A point light at distance d along the normal lights kd Ld / (a + b d + c d^2) (diffuse only)."""
    p = np.array([1.0, -2.0, -5.0])
    L = Lights.from_list([dict(kind="point", position=tuple(p + d * n), diffuse=1, attenuation=(a, b, c))])
    got = light(variant, [p], [n], ZERO, Materials.single(diffuse=0.7), L)
    assert np.allclose(got, 0.7 / (a + b * d + c * d * d), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("variant", ALL)
@given(case=shading_cases(max_lights=3), shift=vec, t=st.floats(0.1, 10))
def test_distant_light_invariance(variant, case, shift, t):
    """Distant lights: without specular, translating a point changes nothing; with it, moving the
    point along its view ray (p -> t p, v unchanged) changes nothing."""
    points, normals, material, materials, lights, reflection = case
    assume(np.all(np.linalg.norm(points, axis=1) > 1e-3))
    lights = [dict(d, kind="distant") for d in lights]
    L = Lights.from_list(lights)
    no_spec = Materials(materials.ambient, materials.diffuse, 0 * materials.specular, materials.emissive,
                        materials.shininess)
    base = light(variant, points, normals, material, no_spec, L, reflection)
    moved = light(variant, points + np.array(shift), normals, material, no_spec, L, reflection)
    assert np.allclose(moved, base, rtol=1e-12, atol=1e-12)
    if not is_toon(variant):  # toon's highlight is a threshold: a last-bit change of v may flip it
        base = light(variant, points, normals, material, materials, L, reflection)
        along = light(variant, points * t, normals, material, materials, L, reflection)
        assert np.allclose(along, base, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("variant", [p for p in ALL if p.values[0].backend == "numba"])
def test_numba_bit_identical_on_one_and_two_threads(variant):
    numba = pytest.importorskip("numba")
    from workbench.testing.shade import random_case

    points, normals, material, materials, lights = random_case(11, n=40_000, n_lights=6)  # > PARALLEL_MIN
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = light(variant, points, normals, material, materials, lights, "blinn")
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = light(variant, points, normals, material, materials, lights, "blinn")
        small = light(variant, points[:10], normals[:10], material[:10], materials, lights, "blinn")
        assert numba.get_num_threads() == min(2, numba.config.NUMBA_NUM_THREADS)  # restored after a small batch
        assert np.array_equal(small, two[:10])
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one, two)


# -- bad input ------------------------------------------------------------------------------------

@pytest.mark.parametrize("variant", ALL)
@pytest.mark.parametrize("bad", [[0.0, 0.0, 0.0], [1e-200, 0.0, 0.0], [np.nan, 1, 0], [np.inf, 0, 0]])
def test_zero_length_normals_are_an_error(variant, bad):
    normals = np.array([[0, 0, 1.0], bad, [0, 1.0, 0]])
    with pytest.raises(InputError, match="normals.*normal 1"):
        light(variant, np.full((3, 3), -1.0), normals, np.zeros(3, np.int64), Materials.single(diffuse=1),
              Lights.from_list([dict(kind="distant")]))


@pytest.mark.parametrize("variant", ALL)
def test_bad_points_materials_shapes(variant):
    m, L = Materials.single(diffuse=1), Lights.from_list([dict(kind="point")])
    with pytest.raises(InputError, match="points"):
        light(variant, [[np.inf, 0, -1]], [[0, 0, 1]], ZERO, m, L)
    with pytest.raises(InputError, match="points"):
        light(variant, [[0, 0, -1]], [[0, 0, 1], [0, 0, 1]], ZERO, m, L)
    with pytest.raises(InputError, match="material"):
        light(variant, [[0, 0, -1]], [[0, 0, 1]], [3], m, L)
    with pytest.raises(InputError, match="reflection"):
        light(variant, [[0, 0, -1]], [[0, 0, 1]], ZERO, m, L, "lambert")


def test_light_and_material_errors_name_the_key():
    with pytest.raises(InputError, match=r"lights\[0\].attenuation"):
        Lights.from_list([dict(kind="point", attenuation=(0, 1, 0))])
    with pytest.raises(InputError, match=r"lights\[1\].cutoff"):
        Lights.from_list([dict(kind="point"), dict(kind="spot", cutoff=120)])
    with pytest.raises(InputError, match=r"materials\[0\].shininess"):
        Materials.from_list([dict(shininess=-1)])


# -- silhouettes and normals ----------------------------------------------------------------------

def cube():
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return corners, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])


def icosphere(level: int):
    """Recursive subdivision of an octahedron onto the unit sphere (textbook 5.6), CCW outside."""
    verts = [np.array(v, float) for v in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))]
    tris = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    for _ in range(level):
        mid, out = {}, []

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                v = verts[a] + verts[b]
                verts.append(v / np.linalg.norm(v))
                mid[key] = len(verts) - 1
            return mid[key]

        for a, b, c in tris:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            out += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        tris = out
    return np.array(verts), np.array(tris, np.int64)


def torus(n_major=24, n_minor=12, major=2.0, minor=0.6):
    u, v = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    a, b = 2 * np.pi * u / n_major, 2 * np.pi * v / n_minor
    pos = np.stack([(major + minor * np.cos(b)) * np.cos(a), (major + minor * np.cos(b)) * np.sin(a),
                    minor * np.sin(b)], axis=-1).reshape(-1, 3)
    idx = lambda i, j: (i % n_major) * n_minor + (j % n_minor)  # noqa: E731
    tris = []
    for i in range(n_major):
        for j in range(n_minor):
            tris += [(idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)), (idx(i, j), idx(i + 1, j + 1), idx(i, j + 1))]
    return pos, np.array(tris, np.int64)


def loops(edges: np.ndarray) -> int:
    """The number of closed loops, checking every vertex of the edge set has degree 2."""
    deg = np.bincount(edges.ravel())
    assert set(np.unique(deg[deg > 0])) == {2}, f"silhouette is not a set of closed loops: degrees {np.unique(deg)}"
    parent = {int(v): int(v) for v in np.unique(edges)}

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in edges.tolist():
        parent[find(a)] = find(b)
    return len({find(v) for v in parent})


def test_cube_faces_outward():
    pos, tri = cube()
    fn = face_normals(pos, tri)
    centroids = pos[tri].mean(axis=1)
    assert np.all(np.sum(fn * centroids, axis=1) > 0)


@pytest.mark.parametrize("axis", range(3))
@pytest.mark.parametrize("sign", [1, -1])
def test_cube_silhouette_along_an_axis(axis, sign):
    """Seen along an axis (perspective or orthographic) the silhouette is the near face's square."""
    pos, tri = cube()
    # rotate so that the face normal (sign * e_axis) points to +z, then move 6 units in front of the eye
    perm = np.roll(np.eye(3), 2 - axis, axis=0)
    rot = perm if sign > 0 else np.diag([1.0, -1.0, -1.0]) @ perm
    eye = pos @ rot.T + [0, 0, -6]
    near = np.flatnonzero(np.isclose(eye[:, 2], -5))
    for view_dir in (None, (0, 0, -1)):
        edges = silhouette_edges(eye, tri, view_dir=view_dir)
        assert len(edges) == 4 and set(edges.ravel()) == set(near), (axis, sign, view_dir, edges)
        assert loops(edges) == 1


def test_cube_off_axis_hexagon():
    pos, tri = cube()
    edges = silhouette_edges(pos + [3, 3, -6], tri)
    assert len(edges) == 6 and loops(edges) == 1
    nearest = int(np.argmin(np.linalg.norm(pos + [3, 3, -6], axis=1)))
    assert nearest not in edges.ravel()


@pytest.mark.parametrize("level", [1, 2, 3])
@pytest.mark.parametrize("where", [(0, 0, -5), (1.5, -0.7, -4), (0.3, 0.2, -20)])
def test_sphere_silhouette_is_one_closed_loop(level, where):
    pos, tri = icosphere(level)
    edges = silhouette_edges(pos + where, tri)
    assert loops(edges) == 1
    assert np.all(edges[:, 0] < edges[:, 1]) and len(np.unique(edges, axis=0)) == len(edges)
    # every silhouette edge separates a front and a back face
    front = front_facing(pos + where, tri)
    assert 0 < front.sum() < len(tri)


def test_torus_silhouette_has_two_loops_seen_along_its_axis():
    pos, tri = torus()
    edges = silhouette_edges(pos + [0, 0, -10], tri)  # seen from above its axis: outer and inner rims
    assert loops(edges) == 2


def test_open_meshes_and_degenerate():
    tri = np.array([[0, 1, 2]])
    facing = np.array([[0, 0, -3.0], [1, 0, -3], [0, 1, -3]])
    assert silhouette_edges(facing, tri).tolist() == [[0, 1], [0, 2], [1, 2]]  # the rim of a front face
    assert silhouette_edges(facing, tri[:, ::-1]).tolist() == []               # a back face shows nothing
    assert silhouette_edges(facing, np.zeros((0, 3), np.int64)).shape == (0, 2)
    assert silhouette_edges(facing, [[0, 0, 1]]).shape == (0, 2)               # zero-area: back-facing
    with pytest.raises(InputError, match="triangles"):
        silhouette_edges(facing, [[0, 1, 3]])
    with pytest.raises(InputError, match="eye_positions"):
        silhouette_edges(np.array([[np.nan, 0, 0], [1, 0, 0], [0, 1, 0]]), tri)
    with pytest.raises(InputError, match="view_dir"):
        silhouette_edges(facing, tri, view_dir=(0, 0, 0))


# -- the shading error on the sphere --------------------------------------------------------------

def test_exact_sphere_normals():
    n = exact_sphere_normals(np.array([[0.0, 0, 3], [1, 0, 2], [0, -2, 2]]), (0, 0, 2))
    assert np.allclose(n, [[0, 0, 1], [1, 0, 0], [0, -1, 0]])
    n = exact_sphere_normals(np.array([[1.0, 0, 0]]), (0, 0, 0), normal_matrix=np.diag([1.0, 2.0, 3.0]))
    assert np.allclose(n, [[1, 0, 0]])
    assert exact_sphere_normals(np.zeros((0, 3)), (0, 0, 0)).shape == (0, 3)
    with pytest.raises(InputError, match="points_object"):
        exact_sphere_normals(np.array([[0.0, 0, 2]]), (0, 0, 2))


def test_shading_error():
    a = np.array([[0.5, 0.5, 0.5], [1.0, 1.0, 1.0]])
    assert shading_error(a, a) == {"rmse": 0.0, "max_abs": 0.0, "pixels": 2}
    e = shading_error(a, a + [0, 0, 0.3])
    assert math.isclose(e["rmse"], math.sqrt(2 * 0.09 / 6)) and math.isclose(e["max_abs"], 0.3)
    img, ref = np.zeros((2, 2, 3)), np.ones((2, 2, 3))
    mask = np.array([[True, False], [False, False]])
    assert shading_error(img, ref, mask) == {"rmse": 1.0, "max_abs": 1.0, "pixels": 1}
    assert shading_error(img, ref, np.zeros((2, 2), bool))["pixels"] == 0
    with pytest.raises(InputError, match="reference"):
        shading_error(a, a[:1])
    with pytest.raises(InputError, match="covered"):
        shading_error(img, ref, np.ones((3, 2), bool))
    with pytest.raises(InputError, match="colours"):
        shading_error(a + np.nan, a)


SPHERE_CENTRE = (0.3, -0.2, -4.0)


def sphere_fragments(level=2, per_edge=8, centre=SPHERE_CENTRE, averaged=False):
    """Fragments of the front faces of an icosphere in eye space: for each
    triangle, barycentric samples b (interior grid) and the data each frequency needs."""
    pos, tri = icosphere(level)
    eye = pos + centre
    vn = vertex_normals(pos, tri) if averaged else exact_sphere_normals(pos, (0, 0, 0))
    tri = tri[front_facing(eye, tri)]
    k = np.array([(i, j) for i in range(per_edge + 1) for j in range(per_edge + 1 - i)], float)
    b = np.column_stack([k[:, 0], k[:, 1], per_edge - k.sum(axis=1)]) / per_edge
    b = (b + 1.0 / (3 * per_edge)) / (1 + 1.0 / per_edge)      # strictly inside each triangle
    frag_pos = np.einsum("sk,tkc->tsc", b, eye[tri]).reshape(-1, 3)
    frag_nrm = np.einsum("sk,tkc->tsc", b, vn[tri]).reshape(-1, 3)
    return eye, tri, vn, b, frag_pos, frag_nrm


SPHERE_MATERIAL = Materials.single(ambient=(0.1, 0.1, 0.1), diffuse=(0.7, 0.5, 0.3), specular=0.6, shininess=40)
SPHERE_LIGHTS = Lights.from_list([dict(kind="ambient", ambient=1.0),
                                  dict(kind="point", position=(4, 4, 2), diffuse=1.0, specular=1.0)])


def sphere_shading(variant, reflection="phong", averaged=False, level=2, material=None):
    """Colours of every fragment shaded by ``variant`` at its frequency, and the reference."""
    impl = variant.implementation()
    eye, tri, vn, b, frag_pos, frag_nrm = sphere_fragments(level, averaged=averaged)
    mat = SPHERE_MATERIAL if material is None else material
    s = b.shape[0]
    m = lambda n: np.zeros(n, np.int64)  # noqa: E731
    if impl.frequency == "primitive":
        centroid = eye[tri].mean(axis=1)
        c = stage.light(impl, centroid, face_normals(eye, tri), m(len(tri)), mat, SPHERE_LIGHTS, reflection)
        colours = np.repeat(c, s, axis=0)
    elif impl.frequency == "vertex":
        c = stage.light(impl, eye, vn, m(len(eye)), mat, SPHERE_LIGHTS, reflection)
        colours = np.einsum("sk,tkc->tsc", b, c[tri]).reshape(-1, 3)
    else:
        colours = stage.light(impl, frag_pos, frag_nrm, m(len(frag_pos)), mat, SPHERE_LIGHTS, reflection)
    exact = exact_sphere_normals(frag_pos, SPHERE_CENTRE)
    ref = lighting(frag_pos, exact, m(len(frag_pos)), mat, SPHERE_LIGHTS, reflection)
    return colours, ref


DIFFUSE_ONLY = Materials.single(ambient=(0.1, 0.1, 0.1), diffuse=(0.7, 0.5, 0.3))


@pytest.mark.parametrize("backend", sorted({v.backend for v in VARIANTS}))
@pytest.mark.parametrize("reflection", stage.REFLECTIONS)
def test_sphere_error_ranks_flat_gouraud_phong(backend, reflection):
    """On an icosphere (level 2, 128 triangles, 2160 fragments of the front faces) the RMSE against
    per-fragment lighting with exact normals ranks flat > Gouraud > Phong, with exact or
    face-averaged vertex normals, with and without a highlight; so does the maximum error without
    a highlight.  With one (shininess 40, Phong r.v) Gouraud's maximum error exceeds flat's (0.60
    vs 0.40): a vertex inside the highlight spreads its peak over its triangles.  With exact
    vertex normals Phong shading is exact (the interpolated normal points along q - centre)."""
    ids = {a: f"shade/{a}@{backend}" for a in ("flat", "gouraud", "phong")}
    vs = {a: REGISTRY.get(i) for a, i in ids.items() if any(v.id == i for v in VARIANTS)}
    if len(vs) < 3 or not all(v.available for v in vs.values()):
        pytest.skip(f"flat, gouraud and phong not all available on {backend}")
    for material in (SPHERE_MATERIAL, DIFFUSE_ONLY):
        for averaged in (False, True):
            err = {a: shading_error(*sphere_shading(v, reflection, averaged, material=material))
                   for a, v in vs.items()}
            assert err["flat"]["rmse"] > err["gouraud"]["rmse"] > err["phong"]["rmse"], err
            if material is DIFFUSE_ONLY:
                assert err["flat"]["max_abs"] > err["gouraud"]["max_abs"] > err["phong"]["max_abs"], err
            else:
                assert min(err["gouraud"]["max_abs"], err["flat"]["max_abs"]) > err["phong"]["max_abs"], err
                if reflection == "phong":  # Blinn's wider highlight: 0.52 (Gouraud) vs 0.54 (flat)
                    assert err["gouraud"]["max_abs"] > err["flat"]["max_abs"], err
            if not averaged:
                assert err["phong"]["max_abs"] < 1e-12, err
