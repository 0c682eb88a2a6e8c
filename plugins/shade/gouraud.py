"""Gouraud (smooth) shading, readable reference (Angel & Shreiner 5.5).

The lighting equation is evaluated at each vertex, with the vertex normal
(the mesh's own, the exact one of an analytic surface such as the sphere
(5.9), or the normalised average of the normals of the faces that share the
vertex), and the rasterizer interpolates the vertex colours across each
triangle.  Highlights that fall inside a triangle are missed or smeared
and the silhouette of a coarse mesh stays polygonal.  Lighting:
:func:`workbench.stages.shade.lighting` on the normals normalised first.

Complexity: O(V L) for V vertices and L lights.  Degenerate input: a
zero-length or non-finite normal, or a non-finite point, is an
``InputError``; an empty batch gives (0, 3).

Example: three vertices of a sphere of radius 1 about (0, 0, -3), exact
normals, a distant light from the eye's side; the vertex facing the light
gets ka + kd, the tilted ones kd cos(45 deg) less:

>>> import numpy as np
>>> from workbench.stages import shade
>>> p = np.array([[0., 0, -2], [np.sqrt(0.5), 0, -3 + np.sqrt(0.5)], [0, np.sqrt(0.5), -3 + np.sqrt(0.5)]])
>>> n = p - [0, 0, -3]
>>> m = shade.Materials.single(ambient=0.1, diffuse=0.8)
>>> L = shade.Lights.from_list([dict(kind="distant", direction=(0, 0, -1), ambient=1, diffuse=1)])
>>> shade.light(Reference(), p, n, [0, 0, 0], m, L)[:, 0].round(4).tolist()
[0.9, 0.6657, 0.6657]
"""

from __future__ import annotations

from ._common import LightingReference


class Reference(LightingReference):
    """Gouraud shading: lighting per vertex, colours interpolated (frequency "vertex")."""

    frequency = "vertex"
