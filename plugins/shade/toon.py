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

from workbench.stages.shade import Lights, Materials, lighting
from workbench.errors import InputError

from ._common import prepared_normals

#: Default number of diffuse bands and the specular on/off threshold.
BANDS = 4
THRESHOLD = 0.5


def toon_lighting(points, normals, material, materials: Materials, lights: Lights, reflection: str = "phong",
                  bands: int = BANDS, threshold: float = THRESHOLD) -> np.ndarray:
    """The toon lighting equation, vectorised over points (float64, unclamped):
    :func:`workbench.stages.shade.lighting` with ``bands >= 1`` diffuse tones
    and the specular ``threshold``.  Returns (N, 3); an empty batch gives
    (0, 3).  O(N L)."""
    if not (int(bands) == bands and bands >= 1):
        raise InputError("bands", f"must be an integer >= 1, got {bands!r}")
    return lighting(points, normals, material, materials, lights, reflection, int(bands), threshold)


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
