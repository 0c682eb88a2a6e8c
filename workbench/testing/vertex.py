"""Contract checks for the ``vertex`` stage (run on every registered variant):
agreement with the readable matrix reference, normals under non-uniform
scale and reflection, the empty batch, zero-length normals and singular
matrices refused."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..registry import Variant
from ..stages import vertex as stage
from . import contract


def _rng_case(seed=0, n=50):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-5, 5, (n, 3))
    nrm = rng.normal(size=(n, 3))
    a = rng.normal(size=(3, 3)) + 3 * np.eye(3)
    mv = np.eye(4)
    mv[:3, :3] = a
    mv[:3, 3] = rng.normal(size=3)
    f, nr = 10.0, 0.5
    pr = np.array([[1.2, 0, 0, 0], [0, 1.5, 0, 0], [0, 0, -(f + nr) / (f - nr), -2 * f * nr / (f - nr)],
                   [0, 0, -1, 0]])
    return pos, nrm, mv, pr


@contract("vertex")
def check_matches_reference(variant: Variant) -> None:
    pos, nrm, mv, pr = _rng_case()
    got = stage.transform(variant.implementation(), pos, mv, pr, nrm)
    want = stage.transform_reference(pos, mv, pr, nrm)
    for name in ("clip", "eye", "normals"):
        g, w = getattr(got, name), getattr(want, name)
        assert g.shape == w.shape and g.dtype == np.float64, f"{variant.id}: {name} shape/dtype {g.shape} {g.dtype}"
        assert np.allclose(g, w, rtol=1e-12, atol=1e-12), f"{variant.id}: {name} differs from p @ M.T"


@contract("vertex")
def check_normals_stay_perpendicular(variant: Variant) -> None:
    # A tangent t of the surface maps to MV t; the transformed normal must stay perpendicular to it
    # under a non-uniform scale and a reflection (why normals use the inverse transpose, textbook 5.5).
    mv = np.diag([3.0, 0.5, -2.0, 1.0])
    n = np.array([[1.0, 1.0, 0.0]]) / np.sqrt(2)
    t = np.array([[1.0, -1.0, 0.0]])
    out = stage.transform(variant.implementation(), np.zeros((1, 3)), mv, np.eye(4), n)
    t2 = t @ mv[:3, :3].T
    assert abs(float(out.normals[0] @ t2[0])) < 1e-12, f"{variant.id}: normal not perpendicular: {out.normals}"
    assert abs(np.linalg.norm(out.normals[0]) - 1) < 1e-12, f"{variant.id}: normal not unit: {out.normals}"


@contract("vertex")
def check_empty_and_degenerate(variant: Variant) -> None:
    impl = variant.implementation()
    out = stage.transform(impl, np.zeros((0, 3)), np.eye(4), np.eye(4), np.zeros((0, 3)))
    assert out.clip.shape == (0, 4) and out.eye.shape == (0, 3) and out.normals.shape == (0, 3), \
        f"{variant.id}: empty batch gave {out.clip.shape}"
    for bad, what in ((dict(normals=np.zeros((1, 3))), "zero-length normal"),
                      (dict(normals=np.ones((1, 3)), mv=np.diag([1.0, 0.0, 1.0, 1.0])), "singular model-view")):
        try:
            stage.transform(impl, np.zeros((1, 3)), bad.get("mv", np.eye(4)), np.eye(4), bad["normals"])
        except InputError:
            continue
        raise AssertionError(f"{variant.id}: a {what} was not refused")
