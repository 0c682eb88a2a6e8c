"""Phong shading (per-fragment lighting), readable reference (Angel & Shreiner 5.5, 5.10).

The normals (and eye-space positions) are interpolated across each triangle
and the interpolated normal renormalised; the lighting equation is then
evaluated at every fragment, so a highlight inside a triangle is caught and
a curved surface shades smoothly even on a coarse mesh.  This is the stage's
reference variant: with the exact normal of the surface it is the shading
reference of the conventions.  Lighting:
:func:`workbench.stages.shade.lighting` (5.3: ambient, Lambert diffuse
max(l.n, 0), specular (r.v)^a or Blinn-Phong (n.h)^a, attenuation
1 / (a + b d + c d^2), spot cone and falloff, emissive) on the normals
normalised first; ``reflection`` chooses r.v or n.h.

Complexity: O(F L) for F fragments and L lights.  Degenerate input: a
zero-length or non-finite normal (an interpolated normal can cancel), or a
non-finite point, is an ``InputError``; an empty batch gives (0, 3).

Example: a fragment at the mirror direction of a point light: r = v, so
(r.v)^a = 1 and Phong and Blinn-Phong agree (n.h = 1 too):

>>> import numpy as np
>>> from workbench.stages import shade
>>> m = shade.Materials.single(specular=1.0, shininess=50)
>>> L = shade.Lights.from_list([dict(kind="point", position=(0, 0, 0), diffuse=0, specular=1)])
>>> p, n = np.array([[0., 0, -4]]), np.array([[0., 0, 1]])
>>> [shade.light(Reference(), p, n, [0], m, L, r).tolist() for r in ("phong", "blinn")]
[[[1.0, 1.0, 1.0]], [[1.0, 1.0, 1.0]]]
"""

from __future__ import annotations

from ._common import LightingReference


class Reference(LightingReference):
    """Phong shading: normals interpolated and renormalised, lighting per fragment."""

    frequency = "fragment"
