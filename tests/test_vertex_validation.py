"""The vertex stage boundary validates a frozen array once (issue 3's speed work).

A writable array is scanned for NaN and infinities on every call; a
read-only one whose bases are read-only too (``is_frozen``) only on its
first; the renderer makes its meshes' positions and normals read-only.
Parametrised over the registry's vertex variants.
"""

from __future__ import annotations

import gc

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.registry import get_registry
from workbench.stages import vertex as vertex_stage

VARIANTS = [v for v in get_registry().variants(stage="vertex") if v.available]


def _mesh(n=40, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3)), rng.normal(size=(n, 3))


def test_is_frozen_follows_the_bases():
    a = np.zeros((4, 3))
    v = a[1:]
    v.flags.writeable = False
    assert not vertex_stage.is_frozen(v)  # its base can still change it
    a.flags.writeable = False
    assert vertex_stage.is_frozen(v) and vertex_stage.is_frozen(a)
    assert not vertex_stage.is_frozen(np.zeros(3))
    assert vertex_stage.is_frozen(np.frombuffer(b"\0" * 24))


@pytest.mark.parametrize("variant", VARIANTS, ids=[v.id for v in VARIANTS])
def test_writable_arrays_are_scanned_every_call(variant):
    impl = variant.implementation()
    pos, nrm = _mesh()
    vertex_stage.transform(impl, pos, np.eye(4), np.eye(4), nrm)
    pos[3, 1] = np.nan
    with pytest.raises(InputError) as exc:
        vertex_stage.transform(impl, pos, np.eye(4), np.eye(4), nrm)
    assert exc.value.argument == "positions"
    pos[3, 1] = 0.0
    nrm[5, 2] = np.inf
    with pytest.raises(InputError) as exc:
        vertex_stage.transform(impl, pos, np.eye(4), np.eye(4), nrm)
    assert exc.value.argument == "normals"


@pytest.mark.parametrize("variant", VARIANTS, ids=[v.id for v in VARIANTS])
def test_frozen_arrays_are_scanned_once_and_forgotten_when_freed(variant):
    impl = variant.implementation()
    pos, nrm = _mesh()
    bad = pos.copy()
    bad[0, 0] = np.inf
    bad.flags.writeable = False
    for _ in range(2):  # a frozen bad array is refused every time (never remembered)
        with pytest.raises(InputError) as exc:
            vertex_stage.transform(impl, bad, np.eye(4), np.eye(4))
        assert exc.value.argument == "positions"
    pos.flags.writeable = nrm.flags.writeable = False
    first = vertex_stage.transform(impl, pos, np.eye(4), np.eye(4), nrm)
    assert id(pos) in vertex_stage._VALIDATED and id(nrm) in vertex_stage._VALIDATED
    again = vertex_stage.transform(impl, pos, np.eye(4), np.eye(4), nrm)
    assert np.array_equal(first.clip, again.clip) and np.array_equal(first.normals, again.normals)
    del pos, nrm, first, again
    gc.collect()
    assert all(r() is not None for r in vertex_stage._VALIDATED.values())  # dead arrays' entries are gone


def test_the_renderer_freezes_its_meshes():
    from workbench.render3d.pipeline import Renderer
    from workbench.scene3d.meshes import icosphere
    from workbench.scene3d.model import Camera, Light, Material, Object, Scene, Viewport

    m = icosphere(1)
    base = np.ascontiguousarray(np.concatenate([m.positions, m.positions]))
    v = icosphere(1)
    v.positions = base[: len(v.positions)]  # a view of the caller's array: left writable, scanned every frame
    light = [Light(kind="distant", direction=(0, 0, -1), diffuse=(1, 1, 1))]
    s = Scene(Camera(), Viewport(16, 16), [Object(m, material=Material(diffuse=(1, 1, 1)))], light,
              shading="gouraud")
    r = Renderer(s, linear=False)
    assert vertex_stage.is_frozen(m.positions)
    a, b = r.render(), r.render()
    assert np.array_equal(a.image, b.image)
    with pytest.raises(ValueError):
        m.positions[0, 0] = 2.0
    sv = Scene(Camera(), Viewport(16, 16), [Object(v, material=Material(diffuse=(1, 1, 1)))], light,
               shading="gouraud")
    rv = Renderer(sv, linear=False)
    assert base.flags.writeable and v.positions.flags.writeable and not vertex_stage.is_frozen(v.positions)
    assert np.array_equal(rv.render().image, a.image)
    base[0, 0] = np.nan  # the caller may still change a view's data: the next frame sees it and says so
    with pytest.raises(InputError, match="positions"):
        rv.render()
