"""Toon (cel) shading, readable reference (Angel & Shreiner 5.10; Lake et al. 2000).

A non-photorealistic variant of per-fragment lighting: "the use of only a
few colours" (5.10).  The Phong model (5.3) is evaluated with its terms
kept apart, and two of them are quantised, as in Lake et al.'s hard
shading (a one-dimensional texture of a few tones indexed by l.n):

* **Diffuse**: ``l.n`` is replaced by ``min(ceil(B l.n), B) / B`` with
  ``B = bands`` (default 4).  With four bands the thresholds on l.n are
  0, 1/4, 1/2 and 3/4: l.n in (0, 1/4] gives 1/4, (1/4, 1/2] gives 1/2,
  (1/2, 3/4] gives 3/4 and (3/4, 1] gives 1; a surface facing away from the
  light (l.n <= 0) gets none, as in the Phong model.  ``B l.n`` is exact
  for B a power of two, so the thresholds are decided exactly.
* **Specular**: on or off: 1 where the Phong (r.v)^a or Blinn-Phong (n.h)^a
  term is ``>= threshold`` (default 1/2), else 0, giving a hard-edged
  highlight of the light's specular colour.
* Everything else is as in :func:`workbench.stages.shade.lighting`:
  ambient ``ka La`` per light, the emissive term, attenuation and the spot
  factor (kept continuous), one-sided lighting, and the coincide rules.

Frequency "fragment": the bands' edges follow the interpolated normal, so
they are smooth curves on a coarse mesh.  Silhouette emphasis, the other
non-photorealistic effect of 5.10, is :func:`workbench.silhouette.silhouette_edges`.

Complexity: O(N L).  Degenerate input: a zero-length or non-finite normal
or a non-finite point is an ``InputError``; an empty batch gives (0, 3).

References: A. Lake, C. Marshall, M. Harris, M. Blackstein, "Stylized
rendering techniques for scalable real-time 3D animation", NPAR 2000;
Angel & Shreiner 5.10.

Example: l.n = 0.3 falls in the band (1/4, 1/2], so the diffuse term is
kd Ld / 2; the highlight is off ((r.v)^10 = 0.3^10 < 1/2):

>>> import numpy as np
>>> from workbench.stages import shade
>>> m = shade.Materials.single(diffuse=1.0, specular=1.0, shininess=10)
>>> L = shade.Lights.from_list([dict(kind="distant", direction=(-np.sqrt(0.91), 0, -0.3), diffuse=1, specular=1)])
>>> p, n = np.array([[0., 0, -4]]), np.array([[0., 0, 1]])
>>> shade.light(Reference(), p, n, [0], m, L).round(6).tolist()
[[0.5, 0.5, 0.5]]
>>> shade.lighting(p, n, [0], m, L).round(6).tolist()  # the smooth Phong model: 0.3 + 0.3^10
[[0.300006, 0.300006, 0.300006]]
"""

from __future__ import annotations

import functools

import numpy as np

from workbench.stages.shade import REFLECTIONS, Lights, Materials
from workbench.errors import InputError

from ._common import prepared_normals

#: Default number of diffuse bands and the specular on/off threshold.
BANDS = 4
THRESHOLD = 0.5


def toon_lighting(points, normals, material, materials: Materials, lights: Lights, reflection: str = "phong",
                  bands: int = BANDS, threshold: float = THRESHOLD) -> np.ndarray:
    """The toon lighting equation, vectorised over points (float64, unclamped).

    Same inputs as :func:`workbench.stages.shade.lighting` (``normals`` unit);
    ``bands >= 1`` diffuse tones and the specular ``threshold``.  Returns
    (N, 3); an empty batch gives (0, 3).  O(N L).
    """
    if reflection not in REFLECTIONS:
        raise InputError("reflection", f"unknown reflection model {reflection!r}; choose phong or blinn")
    if not (int(bands) == bands and bands >= 1):
        raise InputError("bands", f"must be an integer >= 1, got {bands!r}")
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    ka, kd, ks = materials.ambient[material], materials.diffuse[material], materials.specular[material]
    alpha = materials.shininess[material][:, None]
    out = materials.emissive[material].copy()
    # the view vector v = -p / |p| (none at the eye)
    dist_eye = np.linalg.norm(p, axis=1, keepdims=True)
    v = np.divide(-p, dist_eye, out=np.zeros_like(p), where=dist_eye > 0)
    for k in range(lights.n):
        out += ka * lights.ambient[k]                      # ambient: ka La, for every light
        kind = lights.kind[k]
        if kind == 0:
            continue
        if kind == 3:                                      # distant: l = -direction, no attenuation
            l = np.broadcast_to(-lights.direction[k], p.shape)
            att = np.ones((p.shape[0], 1))
            at_light = np.zeros((p.shape[0], 1), bool)
        else:                                              # point / spot: l towards the light
            to_light = lights.position[k] - p
            d = np.linalg.norm(to_light, axis=1, keepdims=True)
            at_light = ~(d > 0)
            l = np.divide(to_light, d, out=np.zeros_like(p), where=d > 0)
            a, b, c = lights.attenuation[k]
            att = 1.0 / (a + b * d + c * d * d)            # distance term 1 / (a + b d + c d^2)
            if kind == 2 and lights.cos_cutoff[k] > -1.0:                                # spot: cos^e inside the inclusive cone
                cos_t = -(l @ lights.direction[k])[:, None]
                att = att * np.where(cos_t >= lights.cos_cutoff[k],
                                     np.maximum(cos_t, 0.0) ** lights.exponent[k], 0.0)
        ln = np.sum(l * n, axis=1, keepdims=True)
        lit = (ln > 0) & ~at_light                         # one-sided; nothing from a light at the point
        band = np.minimum(np.ceil(bands * ln), bands) / bands   # the quantised l.n
        diffuse = kd * lights.diffuse[k] * np.where(lit, band, 0.0)
        if reflection == "phong":
            r = 2.0 * ln * n - l
            s = np.maximum(np.sum(r * v, axis=1, keepdims=True), 0.0)
        else:
            h = l + v
            hn = np.linalg.norm(h, axis=1, keepdims=True)
            h = np.divide(h, hn, out=np.zeros_like(h), where=hn > 0)
            s = np.maximum(np.sum(n * h, axis=1, keepdims=True), 0.0)
        spec = np.where((dist_eye > 0) & lit, s ** alpha, 0.0)
        highlight = np.where(spec >= threshold, 1.0, 0.0)  # the specular term on or off
        out += np.where(lit, att * (diffuse + ks * lights.specular[k] * highlight), 0.0)
    return out


class Reference:
    """Toon shading per fragment: ``bands`` diffuse tones, the highlight on or off."""

    frequency = "fragment"
    tolerance = 0.0
    bands = BANDS
    threshold = THRESHOLD

    @property
    def reference_lighting(self):
        return functools.partial(toon_lighting, bands=self.bands, threshold=self.threshold)

    def light(self, points, normals, material, materials, lights, reflection="phong"):
        return toon_lighting(points, prepared_normals(points, normals), material, materials, lights,
                             reflection, self.bands, self.threshold)
