"""Indexed window batches change nothing (issue 3's speed work).

When the fused rasterizer reads batches at their vertices (a raster
variant with ``indexed_batches``), the renderer hands it an
``IndexedWindowTriangles`` for one mesh none of whose triangles was
clipped (interpolated colours, or Phong's eye positions and normals): vertex ids into the per-vertex window coordinates and
attributes.  Its image, visibility and sources equal the unfused chain's,
and its gathered arrays (made on first use) equal the gathered batch's
(a renderer whose raster variant lacks the attribute), bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.render3d.pipeline import IndexedWindowTriangles, Renderer
from workbench.scene3d.meshes import icosphere, terrain
from workbench.scene3d.model import Camera, Light, Material, Object, Scene, Viewport
from workbench.stages.raster import WindowTriangles


def _persp(fovy, aspect, n, f):
    t = 1 / np.tan(np.radians(fovy) / 2)
    return np.array([[t / aspect, 0, 0, 0], [0, t, 0, 0], [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                     [0, 0, -1, 0]])


def _scene(mesh, cull, shading="gouraud", eye=2.6, size=(64, 48), near=0.5, lights=None, specular=0.0):
    view = np.eye(4)
    view[2, 3] = -eye
    view[:3, :3] = np.array([[1, 0, 0], [0, 0.8, -0.6], [0, 0.6, 0.8]])  # tilted: the terrain seen from above
    mat = Material(ambient=(0.2, 0.1, 0.1), diffuse=(0.8, 0.3, 0.2), specular=(specular,) * 3, shininess=8)
    return Scene(Camera(view, _persp(45, size[0] / size[1], near, 10.0)), Viewport(*size),
                 [Object(mesh, material=mat)],
                 lights or [Light(kind="distant", direction=(-1.0, -1.0, -1.0), diffuse=(1.0, 1.0, 1.0))],
                 shading=shading, cull=cull)


class _Gathered:
    """The raster variant without ``indexed_batches``: the renderer gives it gathered batches."""

    def __init__(self, impl):
        self._impl = impl

    def __getattr__(self, name):
        if name == "indexed_batches":
            raise AttributeError(name)
        return getattr(self._impl, name)


MESHES = {"sphere": lambda: icosphere(3), "terrain": lambda: terrain(24, seed=2, size=2.0, height=0.3)}


LIGHTINGS = {"sun": {}, "point+specular": dict(  # one distant light (sun_lighting), or light_point per pixel
    lights=[Light(kind="point", position=(1.0, 2.0, 3.0), diffuse=(0.9, 0.9, 0.9), specular=(1.0, 1.0, 1.0))],
    specular=0.5)}


@pytest.mark.parametrize("lighting", sorted(LIGHTINGS))
@pytest.mark.parametrize("cull", ["back", "off"])
@pytest.mark.parametrize("shading", ["gouraud", "flat", "phong"])
@pytest.mark.parametrize("mesh", sorted(MESHES))
def test_indexed_batches_give_the_gathered_batch_and_its_image(mesh, cull, shading, lighting):
    s = _scene(MESHES[mesh](), cull, shading, **LIGHTINGS[lighting])
    fast = Renderer(s, linear=False)
    slow = Renderer(s, linear=False)
    slow.impl["raster"] = _Gathered(slow.impl["raster"])
    ref = Renderer(s, linear=True).render()
    f, g = fast.render(), slow.render()
    if shading == "gouraud" or (shading == "phong" and mesh == "sphere"):  # (the terrain has vertex colours)
        assert isinstance(f.hsr_input, IndexedWindowTriangles)
    assert not isinstance(g.hsr_input, IndexedWindowTriangles) and not isinstance(ref.hsr_input,
                                                                                  IndexedWindowTriangles)
    assert (f.source >= 0).sum() > 0
    for a in (g, ref):
        assert np.array_equal(f.image, a.image)
        assert np.array_equal(f.visibility.tri, a.visibility.tri)
        assert np.array_equal(f.visibility.z, a.visibility.z)
        assert np.array_equal(f.source, a.source)
    assert isinstance(f.triangles, WindowTriangles) and f.triangles.n == g.triangles.n
    for name in ("source", "xy", "z", "inv_w", "attrs"):  # the gathered arrays, made on first use
        assert np.array_equal(getattr(f.triangles, name), getattr(g.triangles, name)), name
    assert np.array_equal(f.visibility.b, g.visibility.b)  # computed from the (gathered) batch


def test_clipped_or_several_meshes_take_the_gathered_batch():
    m = icosphere(2)
    near = _scene(m, "off", eye=3.0, near=2.1)  # the near plane cuts the sphere in view: pieces are clipped
    f = Renderer(near, linear=False).render()
    assert f.stats["clipped"] > f.stats["triangles"]  # the clipper cut some triangles into several pieces
    assert not isinstance(f.hsr_input, IndexedWindowTriangles)
    assert np.array_equal(f.image, Renderer(near, linear=True).render().image)
    two = _scene(m, "back")
    model = np.diag([0.5, 0.5, 0.5, 1.0])
    model[:3, 3] = (0.9, 0.0, 0.5)
    two.objects.append(Object(icosphere(1), model=model, material=two.objects[0].material))
    f = Renderer(two, linear=False).render()
    assert not isinstance(f.hsr_input, IndexedWindowTriangles)
    assert np.array_equal(f.image, Renderer(two, linear=True).render().image)
