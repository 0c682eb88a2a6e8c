"""Contract checks for the ``shade`` stage (run on every registered variant).

Each check calls the variant through the stage boundary
(:func:`workbench.stages.shade.light`) and raises ``AssertionError`` naming
the failing input.  What a variant must satisfy (docs/conventions.md,
"Shading and interpolation"; Angel & Shreiner 5.3-5.10):

* ``frequency`` is one of ``FREQUENCIES``; the output is (N, 3) float64 and
  finite; an empty batch gives (0, 3), also when the variant is called
  directly; no lights gives the emissive colour.
* It matches its **reference lighting** on random inputs of every light
  kind, both reflection models and several materials:
  ``|got - want| <= tolerance * max(1, |want|)`` per channel (exact equality
  when the tolerance is 0).  A variant says what it matches through two
  optional attributes: ``reference_lighting`` (a function with the
  signature of :func:`workbench.stages.shade.lighting`, called with unit
  normals; default that function) and ``tolerance`` (default
  :data:`DEFAULT_TOLERANCE`).  Flat, Gouraud and Phong match ``lighting``
  itself; toon matches its own readable toon lighting.
* Normals are normalised before use: scaling every normal changes nothing
  (within the tolerance); a zero-length or non-finite normal, and a
  non-finite point, are an ``InputError`` (``normals`` / ``points``).
* Ambient-only light gives ``emissive + ka La``; a light behind the surface
  (and a grazing one, l.n = 0) gives no diffuse or specular term, even with
  shininess 0 (where (r.v)^0 = 1 would show a missing mask); a spotlight's
  cone edge is inclusive; a point at a point light gets nothing from it and
  a point at the eye gets no specular term.
* Variants with ``bands > 0`` (toon) give only the banded diffuse tones.

All checks are small fixed inputs (a few hundred points), well under a
second each once a variant's kernels are compiled.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..registry import Variant
from ..stages import shade as stage
from ..stages.shade import FREQUENCIES, REFLECTIONS, Lights, Materials
from . import contract

#: The tolerance assumed for a variant that states none (relative, per channel).
DEFAULT_TOLERANCE = 1e-12


def random_materials(rng: np.random.Generator, n: int = 3) -> Materials:
    """``n`` materials with non-negative RGB coefficients; shininess cycles
    through 0, 1, 8, 64, 300 (so 0**0 = 1 is exercised)."""
    shin = [0.0, 1.0, 8.0, 64.0, 300.0]
    return Materials.from_list([dict(ambient=rng.uniform(0, 0.3, 3), diffuse=rng.uniform(0, 1, 3),
                                     specular=rng.uniform(0, 1, 3), emissive=rng.uniform(0, 0.1, 3),
                                     shininess=shin[k % len(shin)]) for k in range(n)])


def random_light_list(rng: np.random.Generator, n: int = 4) -> list[dict]:
    """``n`` light dicts cycling through ambient, point, spot and distant, with
    random colours, positions near the points, attenuation and spot cones."""
    kinds = ["ambient", "point", "spot", "distant"]
    out = []
    for k in range(n):
        kind = kinds[k % 4]
        d = dict(kind=kind, ambient=rng.uniform(0, 0.3, 3), diffuse=rng.uniform(0, 1.5, 3),
                 specular=rng.uniform(0, 1.5, 3), position=rng.uniform(-6, 6, 3) + [0, 0, -4],
                 direction=rng.normal(size=3) + [0, 0, -1.5],
                 attenuation=(rng.uniform(0.5, 2), rng.uniform(0, 0.3), rng.uniform(0, 0.05)))
        if kind == "spot":
            d.update(cutoff=float(rng.choice([20.0, 45.0, 80.0, 180.0])), exponent=float(rng.choice([0, 1, 7.5])),
                     position=(0.0, 0.0, 1.0), direction=(0.0, 0.0, -1.0))
        out.append(d)
    return out


def random_case(seed: int = 0, n: int = 200, n_lights: int = 4):
    """(points, normals, material, materials, lights): eye-space points in
    front of the eye, random (non-unit) normals, three materials, and
    ``n_lights`` lights of every kind."""
    rng = np.random.default_rng(seed)
    points = rng.uniform([-4, -4, -10], [4, 4, -1], (n, 3))
    normals = rng.normal(size=(n, 3)) * rng.uniform(0.2, 5, (n, 1))
    normals[:, 2] = np.abs(normals[:, 2])  # mostly towards the eye, so most points are lit
    materials = random_materials(rng)
    material = rng.integers(0, materials.n, n)
    return points, normals, material, materials, Lights.from_list(random_light_list(rng, n_lights))


def reference_of(impl):
    """The reference lighting function and tolerance a variant's implementation states."""
    return getattr(impl, "reference_lighting", stage.lighting), float(getattr(impl, "tolerance", DEFAULT_TOLERANCE))


def assert_close(got, want, tolerance: float, what: str) -> None:
    """``|got - want| <= tolerance max(1, |want|)`` per channel (exact if 0), else AssertionError."""
    got, want = np.asarray(got), np.asarray(want)
    if got.shape != want.shape:
        raise AssertionError(f"{what}: shape {got.shape}, expected {want.shape}")
    bound = tolerance * np.maximum(1.0, np.abs(want))
    bad = ~(np.abs(got - want) <= bound)
    if np.any(bad):
        i = int(np.argwhere(bad)[0][0])
        err = float(np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want))))
        raise AssertionError(f"{what}: row {i} got {got[i].tolist()}, expected {want[i].tolist()} "
                             f"(max relative error {err:.3g} > tolerance {tolerance:g})")


def _light(variant, points, normals, material, materials, lights, reflection="phong"):
    out = stage.light(variant.implementation(), points, normals, material, materials, lights, reflection)
    if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == (len(points), 3)):
        raise AssertionError(f"{variant.id}: light() must return float64 ({len(points)}, 3), got "
                             f"{getattr(out, 'dtype', type(out))} {getattr(out, 'shape', '')}")
    return out


def _one(point, normal, light: dict, material: dict | None = None):
    m = Materials.from_list([material or dict(ambient=0.1, diffuse=0.8, specular=0.5, emissive=0.05,
                                              shininess=0.0)])
    return (np.array([point], float), np.array([normal], float), np.zeros(1, np.int64), m,
            Lights.from_list([light]))


def _describe(points, normals, light):
    return f"point {np.asarray(points)[0].tolist()}, normal {np.asarray(normals)[0].tolist()}, light {light}"


@contract("shade")
def check_frequency(variant: Variant) -> None:
    """``frequency`` names when the pipeline calls the variant."""
    f = getattr(variant.implementation(), "frequency", None)
    if f not in FREQUENCIES:
        raise AssertionError(f"{variant.id}: frequency must be one of {FREQUENCIES}, got {f!r}")


@contract("shade")
def check_matches_reference_lighting(variant: Variant) -> None:
    """On random inputs (every light kind, three materials, both reflection
    models) the output matches the variant's reference lighting within its
    tolerance, and is finite."""
    impl = variant.implementation()
    ref, tol = reference_of(impl)
    name = getattr(ref, "__name__", getattr(getattr(ref, "func", None), "__name__", "its reference"))
    for seed in (0, 1, 2):
        points, normals, material, materials, lights = random_case(seed, n=200, n_lights=4 + seed)
        for reflection in REFLECTIONS:
            got = _light(variant, points, normals, material, materials, lights, reflection)
            if not np.isfinite(got).all():
                raise AssertionError(f"{variant.id}: non-finite colours on random_case({seed}), {reflection}")
            want = ref(points, stage.unit_normals(normals), material, materials, lights, reflection)
            assert_close(got, want, tol, f"{variant.id}: random_case({seed}), {reflection}, against {name}")


@contract("shade")
def check_normals_are_normalised(variant: Variant) -> None:
    """Scaling the normals (by 1e-3 or 1e3 per point) does not change the colours."""
    _, tol = reference_of(variant.implementation())
    points, normals, material, materials, lights = random_case(3, n=100)
    unit = stage.unit_normals(normals)
    scale = np.where(np.arange(100) % 2 == 0, 1e-3, 1e3)[:, None]
    for reflection in REFLECTIONS:
        a = _light(variant, points, unit, material, materials, lights, reflection)
        b = _light(variant, points, unit * scale, material, materials, lights, reflection)
        assert_close(b, a, max(tol, 1e-13), f"{variant.id}: scaled normals ({reflection}) change the colours")


@contract("shade")
def check_ambient_only(variant: Variant) -> None:
    """An ambient light alone gives emissive + ka La, whatever the normal;
    a point light's ambient part is added unmasked, even from behind."""
    m = dict(ambient=(0.2, 0.4, 0.6), diffuse=0.9, specular=0.9, emissive=(0.01, 0.02, 0.03), shininess=5)
    want = np.array([[0.01 + 0.2 * 0.5, 0.02 + 0.4 * 0.25, 0.03 + 0.6 * 1.0]])
    for light in (dict(kind="ambient", ambient=(0.5, 0.25, 1.0), diffuse=1, specular=1),
                  dict(kind="point", position=(0, 0, -9), ambient=(0.5, 0.25, 1.0), diffuse=1, specular=1)):
        for normal in ((0, 0, 1), (0.3, -0.2, 1), (0, 1, 0)):
            args = _one((0.5, 0.25, -4.0), normal, light, m)
            for reflection in REFLECTIONS:
                got = _light(variant, *args, reflection)
                assert_close(got, want, 1e-12, f"{variant.id}: ambient only, {_describe(args[0], args[1], light)}")


@contract("shade")
def check_light_behind_surface(variant: Variant) -> None:
    """A light behind the surface (l.n < 0) or grazing it (l.n = 0) gives no
    diffuse or specular term: only emissive + ka La.  Shininess 0 makes a
    missing mask visible, since (r.v)^0 = 1."""
    p, n = (0.0, 0.0, -5.0), (0.0, 0.0, 1.0)
    cases = [dict(kind="point", position=(0, 0, -8)),                 # straight behind
             dict(kind="point", position=(2, 1, -5)),                 # grazing: l.n = 0 exactly
             dict(kind="distant", direction=(0, 0, 1)),               # travelling towards the eye
             dict(kind="distant", direction=(1, 0, 0)),               # grazing
             dict(kind="spot", position=(0, 0, -9), direction=(0, 0, 1), cutoff=30)]  # spot aimed from behind
    for shininess in (0.0, 10.0):
        mat = dict(ambient=0.1, diffuse=0.8, specular=0.7, emissive=0.05, shininess=shininess)
        for light in cases:
            light = dict(light, ambient=0.5, diffuse=1.0, specular=1.0)
            args = _one(p, n, light, mat)
            for reflection in REFLECTIONS:
                got = _light(variant, *args, reflection)
                want = np.full((1, 3), 0.05 + 0.1 * 0.5)
                assert_close(got, want, 1e-12, f"{variant.id}: light behind/grazing the surface gives "
                                               f"light ({reflection}, shininess {shininess}): "
                                               f"{_describe(args[0], args[1], light)}")


@contract("shade")
def check_spot_cone_edge_inclusive(variant: Variant) -> None:
    """A point exactly on a spotlight's cone (cos t == cos cutoff) is lit; one
    just outside is not.  The spot at the origin looks down -z; the point
    (0, 3, -4) has cos t = 0.8 exactly (l = (0, -0.6, 0.8))."""
    base = Lights.from_list([dict(kind="spot", position=(0, 0, 0), direction=(0, 0, -1), cutoff=40,
                                  diffuse=1.0, specular=0.0)])
    cos_t = float(-(np.array([0.0, -3.0, 4.0]) / 5.0) @ np.array([0.0, 0.0, -1.0]))
    lights = Lights(base.kind, base.ambient, base.diffuse, base.specular, base.position, base.direction,
                    np.array([cos_t]), base.exponent, base.attenuation)
    m = Materials.single(diffuse=1.0)
    normal = np.array([[0.0, -3.0, 4.0]])  # facing the light: l.n = 1
    for point, lit in (((0.0, 3.0, -4.0), True), ((0.0, 3.0 + 1e-9, -4.0), False), ((0.0, 1.0, -4.0), True)):
        got = _light(variant, np.array([point]), normal, np.zeros(1, np.int64), m, lights)
        if lit != bool(got[0, 0] > 0.5):
            raise AssertionError(f"{variant.id}: spot (cos cutoff {cos_t!r}) at point {point} with normal "
                                 f"{normal[0].tolist()} gave {got[0].tolist()}; expected it "
                                 f"{'lit (the cone edge is inclusive)' if lit else 'unlit (outside the cone)'}")


@contract("shade")
def check_coincide_rules(variant: Variant) -> None:
    """A point at a point or spot light gets no diffuse or specular from it;
    a point at the eye (the origin) gets diffuse but no specular."""
    mat = dict(ambient=0.1, diffuse=0.8, specular=0.7, emissive=0.0, shininess=0.0)
    for light in (dict(kind="point", position=(1, 2, -3)), dict(kind="spot", position=(1, 2, -3), cutoff=90)):
        args = _one((1, 2, -3), (0, 0, 1), dict(light, ambient=0.5, diffuse=1, specular=1), mat)
        got = _light(variant, *args)
        assert_close(got, np.full((1, 3), 0.05), 1e-12, f"{variant.id}: a point at the light gets light: "
                                                       f"{_describe(args[0], args[1], light)}")
    light = dict(kind="distant", direction=(0, 0, -1), ambient=0.5, diffuse=1.0, specular=1.0)
    for reflection in REFLECTIONS:
        args = _one((0, 0, 0), (0, 0, 1), light, mat)
        got = _light(variant, *args, reflection)
        impl = variant.implementation()
        diffuse = 0.8 * (1.0 if getattr(impl, "bands", 0) else 1.0)  # l.n = 1: the top band for toon
        assert_close(got, np.full((1, 3), 0.05 + diffuse), 1e-12,
                     f"{variant.id}: a point at the eye ({reflection}) must get diffuse but no specular: "
                     f"{_describe(args[0], args[1], light)}")


@contract("shade")
def check_bad_input_refused(variant: Variant) -> None:
    """A zero-length or non-finite normal, a non-finite point and an unknown
    reflection model are an ``InputError`` naming the argument."""
    points, normals, material, materials, lights = random_case(4, n=10)
    impl = variant.implementation()
    cases = []
    for bad, arg in (([0.0, 0.0, 0.0], "normals"), ([np.nan, 0.0, 1.0], "normals"), ([np.inf, 0, 0], "normals")):
        n2 = normals.copy()
        n2[7] = bad
        cases.append((points, n2, "phong", arg, f"normal {bad}"))
    p2 = points.copy()
    p2[3] = [0.0, np.nan, -1.0]
    cases.append((p2, normals, "phong", "points", "point [0, nan, -1]"))
    cases.append((points, normals, "gouraud", "reflection", "reflection 'gouraud'"))
    for p, n, reflection, arg, what in cases:
        try:
            stage.light(impl, p, n, material, materials, lights, reflection)
        except InputError as exc:
            if exc.argument.split()[0] != arg:
                raise AssertionError(f"{variant.id}: {what} refused naming {exc.argument!r}, expected {arg!r}")
            continue
        raise AssertionError(f"{variant.id}: {what} was not refused (InputError naming {arg!r} expected)")


@contract("shade")
def check_empty_and_no_lights(variant: Variant) -> None:
    """An empty batch gives (0, 3), through the boundary and called directly;
    no lights gives the emissive colour."""
    impl = variant.implementation()
    m = random_materials(np.random.default_rng(5))
    lights = Lights.from_list(random_light_list(np.random.default_rng(5)))
    for reflection in REFLECTIONS:
        out = stage.light(impl, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, np.int64), m, lights, reflection)
        direct = impl.light(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, np.int64), m, lights, reflection)
        for name, o in (("boundary", out), ("direct call", direct)):
            if np.asarray(o).shape != (0, 3):
                raise AssertionError(f"{variant.id}: empty batch ({name}) gave shape {np.asarray(o).shape}")
    points, normals, material, materials, _ = random_case(6, n=20)
    got = _light(variant, points, normals, material, materials, Lights.from_list([]))
    assert_close(got, materials.emissive[material], 1e-12, f"{variant.id}: no lights must give the emissive colour")


@contract("shade")
def check_batch_independent(variant: Variant) -> None:
    """Each point's colour depends on that point only: lighting a batch
    equals lighting its halves (within the tolerance, at least 1e-15)."""
    _, tol = reference_of(variant.implementation())
    points, normals, material, materials, lights = random_case(7, n=301)
    whole = _light(variant, points, normals, material, materials, lights, "blinn")
    parts = np.concatenate([_light(variant, points[s], normals[s], material[s], materials, lights, "blinn")
                            for s in (slice(0, 150), slice(150, 301))])
    assert_close(parts, whole, max(tol, 1e-15), f"{variant.id}: a batch's halves differ from the whole batch")


@contract("shade")
def check_toon_bands(variant: Variant) -> None:
    """Variants with ``bands > 0`` (toon): under one distant white light with
    kd = 1, ks = 0, the colour takes only the values k / bands, the band
    being ceil(bands l.n) / bands; other variants give l.n itself."""
    impl = variant.implementation()
    bands = int(getattr(impl, "bands", 0) or 0)
    ln = np.array([0.05, 0.2, 0.3, 0.45, 0.55, 0.7, 0.8, 0.95, 1.0])
    normals = np.stack([np.sqrt(1 - ln ** 2), np.zeros_like(ln), ln], axis=1)
    points = np.tile([0.0, 0.0, -3.0], (ln.size, 1))
    m = Materials.single(diffuse=1.0)
    L = Lights.from_list([dict(kind="distant", direction=(0, 0, -1), diffuse=1.0, specular=0.0)])
    got = _light(variant, points, normals, np.zeros(ln.size, np.int64), m, L)[:, 0]
    want = np.minimum(np.ceil(bands * ln), bands) / bands if bands else ln
    if not np.allclose(got, want, rtol=0, atol=1e-12):
        raise AssertionError(f"{variant.id}: with l.n = {ln.tolist()} (bands={bands}) got {got.tolist()}, "
                             f"expected {want.tolist()}")


# -- a hypothesis property, for workbench.testing.properties ------------------------------------

def shading_case_strategy(max_points: int = 10, max_lights: int = 4):
    """A hypothesis strategy of ``(points, normals, material, materials, lights, reflection)``:
    points and non-zero normals in [-8, 8]^3, up to 3 materials (shininess 0, 1 or up to 300),
    up to ``max_lights`` lights of every kind, some placed exactly at a point or at the eye.
    Imports hypothesis when called (the contract checks above do not need it)."""
    from hypothesis import strategies as st

    coord = st.floats(-8, 8, allow_nan=False, allow_infinity=False)
    vec = st.tuples(coord, coord, coord)
    nonzero = vec.filter(lambda v: sum(c * c for c in v) > 1e-6)
    level = st.floats(0, 2, allow_nan=False)
    rgb = st.tuples(level, level, level)

    @st.composite
    def case(draw):
        n = draw(st.integers(1, max_points))
        points = np.array(draw(st.lists(vec, min_size=n, max_size=n)), float)
        normals = np.array(draw(st.lists(nonzero, min_size=n, max_size=n)), float)
        mats = draw(st.lists(st.fixed_dictionaries(dict(
            ambient=rgb, diffuse=rgb, specular=rgb, emissive=rgb,
            shininess=st.one_of(st.just(0.0), st.just(1.0), st.floats(0, 300)))), min_size=1, max_size=3))
        material = np.array(draw(st.lists(st.integers(0, len(mats) - 1), min_size=n, max_size=n)), np.int64)
        lights = []
        for _ in range(draw(st.integers(0, max_lights))):
            kind = draw(st.sampled_from(list(stage.LIGHT_KINDS)))
            pos = draw(st.one_of(vec, st.sampled_from([tuple(p) for p in points] + [(0.0, 0.0, 0.0)])))
            d = dict(kind=kind, ambient=draw(rgb), diffuse=draw(rgb), specular=draw(rgb), position=pos,
                     direction=draw(nonzero), attenuation=(draw(st.floats(0.1, 3)), draw(st.floats(0, 1)),
                                                           draw(st.floats(0, 0.5))))
            if kind == "spot":
                d.update(cutoff=draw(st.one_of(st.floats(1, 90), st.just(90.0), st.just(180.0))),
                         exponent=draw(st.one_of(st.just(0.0), st.floats(0, 16))))
            lights.append(d)
        return (points, normals, material, Materials.from_list(mats), Lights.from_list(lights),
                draw(st.sampled_from(REFLECTIONS)))

    return case()


def shade_matches_reference(variant: Variant, hsettings, seed: int | None = None) -> None:
    """Matches its reference lighting within its stated tolerance on random points, normals,
    materials and lights of every kind (lights at a point or at the eye included).

    A property check in the form :mod:`workbench.testing.properties` registers
    (``property_check("shade")(shade_matches_reference)``)."""
    from .properties import falsify

    impl = variant.implementation()
    ref, tol = reference_of(impl)

    def body(case):
        points, normals, material, materials, lights, reflection = case
        got = _light(variant, points, normals, material, materials, lights, reflection)
        want = ref(points, stage.unit_normals(normals), material, materials, lights, reflection)
        assert_close(got, want, tol, f"{variant.id} ({reflection})")

    falsify("shade_matches_reference", body, {"case": shading_case_strategy()}, hsettings, seed)
