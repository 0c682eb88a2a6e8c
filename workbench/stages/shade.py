"""Stage ``shade``: lighting and shading (Angel & Shreiner 5.1-5.6).

Conventions (docs/conventions.md, "Shading and interpolation"):

* Everything is in eye space (the eye at the origin looking down -z), so
  the view vector at p is v = normalize(-p).
* The lighting equation (the textbook's Phong model, 5.3), per light l:
  ``ka La`` (ambient, never attenuated or masked) plus, for point, spot and
  distant lights, ``att * spot * (kd Ld max(l.n, 0) + ks Ls spec)``, where
  ``spec = max(r.v, 0)**a`` (Phong, r = 2 (l.n) n - l) or
  ``max(n.h, 0)**a`` (Blinn-Phong, h = normalize(l + v)), and spec = 0
  when l.n <= 0; ``0**0 = 1``.  The emissive term is added once.
  Attenuation ``1 / (a + b d + c d**2)`` (a > 0) for point and spot
  lights, 1 for distant ones.  Spot: with cos(theta) = (-l).dir, the factor
  is ``cos(theta)**exponent`` when cos(theta) >= cos(cutoff) (the cone's
  edge inclusive), else 0.  Distant lights: ``direction`` is the way the
  light travels, so l = -direction.  A surface point coinciding with a
  point or spot light gets no diffuse or specular term from it; one at the
  eye gets no specular term.  One-sided: a normal facing away from the light
  gets only the ambient and emissive terms.  Unclamped float64.
* Materials: ``ambient``, ``diffuse``, ``specular``, ``emissive`` are RGB
  (the scene's ``colour`` times ka, kd; ks times white unless given),
  ``shininess`` the exponent a >= 0.

Shading frequency (a variant's ``frequency`` attribute):

``"primitive"``  flat: one lighting computation per source polygon, at its
                 centroid with its face normal (Angel & Shreiner 5.6.1).
``"vertex"``     Gouraud: per vertex, colours interpolated (5.6.2).
``"fragment"``   Phong and its kin: eye positions and normals interpolated
                 (normals renormalised), lighting per fragment (5.6.3).

Protocol (``Variant.load()`` returns it):

``frequency: str`` and
``light(points (N, 3), normals (N, 3) unit, material (N,) int64,
materials: Materials, lights: Lights, reflection: str) -> colours (N, 3)``
    ``reflection`` is ``"phong"`` or ``"blinn"``.  A variant may post-process
    (toon shading quantises the diffuse and specular terms).  The boundary
    :func:`light` refuses non-finite points and zero-length or non-finite
    normals; each variant normalises the normals it is given.

Row checks: the boundary refuses non-finite points, zero-length or
non-finite normals and material indices outside ``[0, materials.n)``.  By
default it scans the rows before lighting (NumPy passes: about 5 ms for
500k rows on this machine).  An implementation that sets
``checks_rows = True`` takes that scan over: it must stay memory-safe on
any row (a bad row is lit as some value, an out-of-range material index
is never used to index) and return ``None`` instead of the colours when
it met a row that may be invalid; the boundary then runs its exact scans,
which raise :class:`~workbench.errors.InputError` naming the argument
(``points``, ``normals`` or ``material``).  A false alarm (the scans find
nothing) is answered with the variant's ``reference_lighting`` on the
normalised normals, within the variant's ``tolerance``.

Optional attributes: ``tolerance`` (float, the largest |difference| per
channel from ``reference_lighting``, relative to max(1, |value|)),
``reference_lighting`` (the readable function the variant must match;
default :func:`lighting`), and ``bands`` for non-photorealistic variants.

>>> m = Materials.single(diffuse=(1, 1, 1))
>>> L = Lights.from_list([dict(kind="distant", direction=(0, 0, -1), diffuse=(1, 1, 1))])
>>> lighting(np.array([[0., 0, -2]]), np.array([[0., 0, 1]]), np.zeros(1, np.int64), m, L, "phong").round(3).tolist()
[[1.0, 1.0, 1.0]]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

FREQUENCIES = ("primitive", "vertex", "fragment")
REFLECTIONS = ("phong", "blinn")
LIGHT_KINDS = {"ambient": 0, "point": 1, "spot": 2, "distant": 3}


def _rgb(value, argument):
    a = np.asarray(value, dtype=np.float64)
    if a.shape == ():
        a = np.full(3, float(a))
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(argument, f"must be 3 finite numbers (RGB), got {value!r}")
    return a


@dataclass(frozen=True)
class Materials:
    """n materials (struct of arrays): ambient, diffuse, specular, emissive
    float64 (n, 3) and shininess float64 (n,)."""

    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    emissive: np.ndarray
    shininess: np.ndarray

    @property
    def n(self) -> int:
        return int(self.shininess.shape[0])

    @classmethod
    def single(cls, ambient=0.0, diffuse=0.0, specular=0.0, emissive=0.0, shininess=1.0) -> "Materials":
        return cls.from_list([dict(ambient=ambient, diffuse=diffuse, specular=specular,
                                   emissive=emissive, shininess=shininess)])

    @classmethod
    def from_list(cls, items, argument: str = "materials") -> "Materials":
        rows = {k: [] for k in ("ambient", "diffuse", "specular", "emissive")}
        shin = []
        for n, m in enumerate(items):
            for k in rows:
                rows[k].append(_rgb(m.get(k, 0.0), f"{argument}[{n}].{k}"))
            s = float(m.get("shininess", 1.0))
            if not (np.isfinite(s) and s >= 0):
                raise InputError(f"{argument}[{n}].shininess", f"must be finite and >= 0, got {s}")
            shin.append(s)
        return cls(*(np.array(rows[k]).reshape(-1, 3) for k in rows), np.array(shin, dtype=np.float64))


@dataclass(frozen=True)
class Lights:
    """L lights in eye space (struct of arrays).

    kind int64 (L,) (``LIGHT_KINDS``); ambient, diffuse, specular float64
    (L, 3) intensities; position (L, 3); direction (L, 3) unit (travel
    direction); cos_cutoff, exponent (L,); attenuation (L, 3) = (a, b, c).
    """

    kind: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    position: np.ndarray
    direction: np.ndarray
    cos_cutoff: np.ndarray
    exponent: np.ndarray
    attenuation: np.ndarray

    @property
    def n(self) -> int:
        return int(self.kind.shape[0])

    @classmethod
    def from_list(cls, items, argument: str = "lights") -> "Lights":
        """Lights from dicts (kind, ambient, diffuse, specular, position,
        direction, cutoff degrees in (0, 90] or 180, exponent, attenuation).
        Errors name the light and key."""
        cols = {k: [] for k in ("kind", "ambient", "diffuse", "specular", "position", "direction",
                                "cos_cutoff", "exponent", "attenuation")}
        for n, it in enumerate(items):
            where = f"{argument}[{n}]"
            kind = it.get("kind", "point")
            if kind not in LIGHT_KINDS:
                raise InputError(f"{where}.kind", f"unknown light kind {kind!r}; choose one of "
                                 f"{', '.join(LIGHT_KINDS)}")
            cols["kind"].append(LIGHT_KINDS[kind])
            for k in ("ambient", "diffuse", "specular"):
                cols[k].append(_rgb(it.get(k, 0.0), f"{where}.{k}"))
            cols["position"].append(_rgb(it.get("position", (0, 0, 0)), f"{where}.position"))
            d = _rgb(it.get("direction", (0, 0, -1)), f"{where}.direction")
            norm = float(np.linalg.norm(d))
            if kind in ("spot", "distant") and not norm > 0:
                raise InputError(f"{where}.direction", "must be a non-zero vector")
            cols["direction"].append(d / norm if norm > 0 else np.array([0.0, 0.0, -1.0]))
            cut = float(it.get("cutoff", 180.0))
            if kind == "spot" and not (0 < cut <= 90 or cut == 180):
                raise InputError(f"{where}.cutoff", f"must lie in (0, 90] degrees or be 180, got {cut}")
            # 180 degrees: an ordinary point light (no cone, no falloff); 90: exactly 0, not 6e-17.
            cols["cos_cutoff"].append(-1.0 if cut == 180 else 0.0 if cut == 90 else float(np.cos(np.radians(cut))))
            e = float(it.get("exponent", 0.0))
            if not (np.isfinite(e) and e >= 0):
                raise InputError(f"{where}.exponent", f"must be finite and >= 0, got {e}")
            cols["exponent"].append(e)
            att = np.asarray(it.get("attenuation", (1.0, 0.0, 0.0)), dtype=np.float64)
            if att.shape != (3,) or not np.all(np.isfinite(att)) or not att[0] > 0 or np.any(att < 0):
                raise InputError(f"{where}.attenuation", f"must be (a, b, c) with a > 0 and b, c >= 0, got {att.tolist()}")
            cols["attenuation"].append(att)
        return cls(np.array(cols["kind"], dtype=np.int64),
                   *(np.array(cols[k], dtype=np.float64).reshape(-1, 3) for k in ("ambient", "diffuse", "specular",
                                                                                   "position", "direction")),
                   np.array(cols["cos_cutoff"], dtype=np.float64), np.array(cols["exponent"], dtype=np.float64),
                   np.array(cols["attenuation"], dtype=np.float64).reshape(-1, 3))

    def transformed(self, view: np.ndarray) -> "Lights":
        """These lights (given in world space) moved to eye space by ``view``."""
        pos = self.position @ view[:3, :3].T + view[:3, 3]
        d = self.direction @ view[:3, :3].T
        n = np.linalg.norm(d, axis=1, keepdims=True)
        d = np.divide(d, n, out=np.zeros_like(d), where=n > 0)
        return Lights(self.kind, self.ambient, self.diffuse, self.specular, pos, d,
                      self.cos_cutoff, self.exponent, self.attenuation)


def unit_normals(normals: np.ndarray, argument: str = "normals") -> np.ndarray:
    """Normalise (N, 3) normals; a zero-length (or non-finite) normal is an error."""
    n = np.linalg.norm(normals, axis=-1, keepdims=True)
    bad = ~(n[..., 0] > 0) | ~np.isfinite(n[..., 0])
    if np.any(bad):
        k = int(np.flatnonzero(bad.ravel())[0])
        raise InputError(argument, f"normal {k} has zero or non-finite length: {normals.reshape(-1, 3)[k].tolist()}")
    return normals / n


def lighting(points, normals, material, materials: Materials, lights: Lights, reflection: str = "phong",
             bands: int = 0, threshold: float = 0.5):
    """The readable float64 lighting equation above, vectorised over points.

    ``points`` (N, 3) eye-space positions, ``normals`` (N, 3) unit normals,
    ``material`` (N,) indices into ``materials``.  Returns (N, 3) unclamped
    linear RGB.  O(N L).  Empty input gives an empty (0, 3) result.

    ``bands > 0`` is toon shading (Lake et al. 2000; the textbook's
    non-photorealistic examples): the diffuse factor l.n is quantised up to
    the next of ``bands`` tones, ``min(ceil(bands l.n), bands) / bands``,
    and the specular term is 1 where it reaches ``threshold``, else 0.
    """
    if reflection not in REFLECTIONS:
        raise InputError("reflection", f"unknown reflection model {reflection!r}; choose phong or blinn")
    if not (int(bands) == bands and bands >= 0):
        raise InputError("bands", f"must be an integer >= 0, got {bands!r}")
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    ka, kd, ks = materials.ambient[material], materials.diffuse[material], materials.specular[material]
    alpha = materials.shininess[material][:, None]
    out = materials.emissive[material].copy()
    dist_eye = np.linalg.norm(p, axis=1, keepdims=True)
    v = np.divide(-p, dist_eye, out=np.zeros_like(p), where=dist_eye > 0)
    for k in range(lights.n):
        out += ka * lights.ambient[k]
        kind = lights.kind[k]
        if kind == 0:
            continue
        if kind == 3:
            l = np.broadcast_to(-lights.direction[k], p.shape)
            att = np.ones((p.shape[0], 1))
            at_light = np.zeros((p.shape[0], 1), bool)
        else:
            to_light = lights.position[k] - p
            d = np.linalg.norm(to_light, axis=1, keepdims=True)
            at_light = ~(d > 0)
            l = np.divide(to_light, d, out=np.zeros_like(p), where=d > 0)
            a, b, c = lights.attenuation[k]
            att = 1.0 / (a + b * d + c * d * d)
            if kind == 2 and lights.cos_cutoff[k] > -1.0:  # cutoff 180 is a point light
                cos_t = -(l @ lights.direction[k])[:, None]
                att = att * np.where(cos_t >= lights.cos_cutoff[k],
                                     np.maximum(cos_t, 0.0) ** lights.exponent[k], 0.0)
        ln = np.sum(l * n, axis=1, keepdims=True)
        lit = (ln > 0) & ~at_light
        if bands:
            factor = np.where(lit, np.minimum(np.ceil(bands * ln), bands) / bands, 0.0)  # the quantised l.n
        else:
            factor = np.maximum(ln, 0.0)
        diffuse = kd * lights.diffuse[k] * factor
        if reflection == "phong":
            r = 2.0 * ln * n - l
            s = np.maximum(np.sum(r * v, axis=1, keepdims=True), 0.0)
        else:
            h = l + v
            hn = np.linalg.norm(h, axis=1, keepdims=True)
            h = np.divide(h, hn, out=np.zeros_like(h), where=hn > 0)
            s = np.maximum(np.sum(n * h, axis=1, keepdims=True), 0.0)
        spec = np.where((dist_eye > 0) & lit, s ** alpha, 0.0)
        if bands:
            spec = np.where(spec >= threshold, 1.0, 0.0)  # the highlight on or off
        out += np.where(lit, att * (diffuse + ks * lights.specular[k] * spec), 0.0)
    return out


def light(impl, points, normals, material, materials: Materials, lights: Lights,
          reflection: str = "phong") -> np.ndarray:
    """Stage boundary: validate once, then call the implementation (an
    implementation with ``checks_rows`` checks the rows in its own pass;
    see the module docstring)."""
    if reflection not in REFLECTIONS:
        raise InputError("reflection", f"unknown reflection model {reflection!r}; choose phong or blinn")
    points = np.ascontiguousarray(points, dtype=np.float64)
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    material = np.ascontiguousarray(material, dtype=np.int64)
    if points.ndim != 2 or points.shape[1] != 3 or normals.shape != points.shape:
        raise InputError("points", f"points and normals must both be (N, 3), got {points.shape} and {normals.shape}")
    if material.shape != (points.shape[0],):
        raise InputError("material", f"must have shape ({points.shape[0]},), got {material.shape}")
    if points.shape[0] == 0:
        return np.zeros((0, 3))
    if getattr(impl, "checks_rows", False):
        out = impl.light(points, normals, material, materials, lights, reflection)
        if out is not None:
            return out
        _check_rows(points, normals, material, materials)  # raises, naming the argument
        ref = getattr(impl, "reference_lighting", lighting)  # a false alarm: the readable equation
        return ref(points, unit_normals(normals), material, materials, lights, reflection)
    _check_rows(points, normals, material, materials)
    return impl.light(points, normals, material, materials, lights, reflection)


def _check_rows(points, normals, material, materials: Materials) -> None:
    """The boundary's row scans: finite points, normals of finite non-zero
    length, material indices in range; an InputError naming the first
    argument that fails."""
    if not np.all(np.isfinite(points)):
        k = int(np.flatnonzero(~np.isfinite(points).all(axis=1))[0])
        raise InputError("points", f"must be finite: point {k} is {points[k].tolist()}")
    length = np.einsum("pk,pk->p", normals, normals)
    bad = ~(length > 0) | ~np.isfinite(length)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError("normals", f"normal {k} has zero or non-finite length: {normals[k].tolist()}")
    if material.min() < 0 or material.max() >= materials.n:
        raise InputError("material", f"indices must lie in [0, {materials.n})")
