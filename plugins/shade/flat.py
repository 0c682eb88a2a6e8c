"""Flat (constant) shading, readable reference (Angel & Shreiner 5.5).

The lighting equation is evaluated once per polygon: the pipeline calls
``light`` with each source polygon's centroid (eye space) and its face
normal, ``(p1 - p0) x (p2 - p0)`` for a counter-clockwise front face
(5.4), and paints the polygon in that one colour.  Neighbouring faces of a
curved mesh therefore differ by a step in colour, which the eye amplifies
into Mach bands (5.5).  Lighting: :func:`workbench.stages.shade.lighting`
(the Phong model of 5.3 with the conventions' attenuation, spot, coincide
and 0**0 rules) on the normals normalised first.

Complexity: O(P L) for P polygons and L lights.  Degenerate input: a
zero-length normal (a zero-area polygon's face normal) or a non-finite
point is an ``InputError``; an empty batch gives (0, 3).

Example: a triangle facing the eye, lit head-on by a distant white light;
its one colour is ka La + kd Ld (l.n = 1) = 0.1 + 0.8:

>>> import numpy as np
>>> from workbench.stages import shade
>>> p = np.array([[0., 0, -5], [1, 0, -5], [0, 1, -5]])
>>> centroid, face_normal = p.mean(axis=0), np.cross(p[1] - p[0], p[2] - p[0])
>>> m = shade.Materials.single(ambient=0.1, diffuse=0.8)
>>> L = shade.Lights.from_list([dict(kind="distant", direction=(0, 0, -1), ambient=1, diffuse=1)])
>>> shade.light(Reference(), centroid[None], face_normal[None], [0], m, L).round(6).tolist()
[[0.9, 0.9, 0.9]]
"""

from __future__ import annotations

from ._common import LightingReference


class Reference(LightingReference):
    """Flat shading: one lighting computation per polygon (frequency "primitive")."""

    frequency = "primitive"
