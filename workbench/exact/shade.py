"""Shading reference and error metrics for the ``shade`` stage (Angel & Shreiner 5.5, 5.9).

The conventions' shading reference is per-fragment lighting in float64
(:func:`workbench.stages.shade.lighting`) with the surface's **exact
normal** where the scene knows it: for a sphere the normal at p is
``p - centre`` (5.9), normalised, at the fragment's own position on the
tessellated surface.  A variant's error is measured in linear RGB over the
covered pixels only:

* ``rmse``: the root mean square of the per-channel differences,
  ``sqrt(mean((c - r)**2))`` over the P covered pixels and 3 channels;
* ``max_abs``: the largest per-channel absolute difference;
* ``pixels``: P.

On a tessellated sphere these rank the shading frequencies as the textbook
says (flat > Gouraud > Phong; see ``tests/test_shade.py``).

>>> import numpy as np
>>> shading_error(np.array([[0.5, 0.5, 0.5], [1, 1, 1]]), np.array([[0.5, 0.5, 0.5], [1, 1, 0.7]]))
{'rmse': 0.12247..., 'max_abs': 0.30000..., 'pixels': 2}
>>> exact_sphere_normals(np.array([[0., 0, 3], [1, 0, 2]]), centre=(0, 0, 2)).tolist()
[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..stages import shade as stage
from ..validate import as_float_array


def shading_error(colours, reference, covered=None) -> dict:
    """RMSE and maximum absolute error of ``colours`` against ``reference``.

    Parameters
    ----------
    colours, reference : (P, 3) float, or (H, W, 3) images with ``covered``
        Linear RGB (unclamped floats, or the 8-bit buffer divided by 255).
    covered : (H, W) bool, optional
        The covered pixels of two images; only they are compared.

    Returns
    -------
    dict
        ``rmse`` and ``max_abs`` (floats) and ``pixels`` (int).  No covered
        pixels gives ``{'rmse': 0.0, 'max_abs': 0.0, 'pixels': 0}``.

    Shapes that differ, a mask of the wrong shape and non-finite values
    are an ``InputError`` naming the argument.
    """
    c = as_float_array(colours, "colours")
    r = as_float_array(reference, "reference")
    if c.shape != r.shape:
        raise InputError("reference", f"must have the shape of colours {c.shape}, got {r.shape}")
    if covered is not None:
        m = np.asarray(covered)
        if m.dtype != bool or c.ndim != 3 or m.shape != c.shape[:2]:
            raise InputError("covered", f"must be a bool (H, W) mask of images (H, W, 3) {c.shape}, "
                                        f"got {m.dtype}{m.shape}")
        c, r = c[m], r[m]
    if c.ndim != 2 or c.shape[1] != 3:
        raise InputError("colours", f"must be (P, 3) colours (or images with a mask), got {c.shape}")
    if c.shape[0] == 0:
        return {"rmse": 0.0, "max_abs": 0.0, "pixels": 0}
    d = c - r
    return {"rmse": float(np.sqrt(np.mean(d * d))), "max_abs": float(np.abs(d).max()), "pixels": int(c.shape[0])}


def exact_sphere_normals(points_object, centre, normal_matrix=None) -> np.ndarray:
    """Unit normals of the sphere about ``centre`` at (N, 3) object-space points.

    ``n = (p - centre) / |p - centre|`` (Angel & Shreiner 5.9), for points on
    the sphere or on a tessellation of it (then it is the normal of the
    sphere in the point's direction from the centre).  With
    ``normal_matrix`` (3, 3) (the inverse transpose of the model-view's
    upper 3x3, ``workbench.stages.vertex.normal_matrix``) the normals are
    moved to eye space and renormalised.  A point at the centre has no
    normal: ``InputError`` naming ``points_object``.  Empty input gives (0, 3).
    """
    p = as_float_array(points_object, "points_object", (3,))
    c = as_float_array(centre, "centre")
    if c.shape != (3,):
        raise InputError("centre", f"must be 3 numbers, got {c.shape}")
    if p.shape[0] == 0:
        return np.zeros((0, 3))
    n = stage.unit_normals(p - c, "points_object (a point at the sphere's centre has no normal)")
    if normal_matrix is not None:
        nm = as_float_array(normal_matrix, "normal_matrix")
        if nm.shape != (3, 3):
            raise InputError("normal_matrix", f"must be 3 x 3, got {nm.shape}")
        n = stage.unit_normals(n @ nm.T, "normal_matrix (maps a normal to zero)")
    return n


def score(variant, points, normals, material, materials, lights, reflection="phong", exact_normals=None) -> dict:
    """Light fragments with ``variant`` (its normals) and with the float64
    reference (``exact_normals``, default ``normals``), and return
    :func:`shading_error` of the two.

    For per-fragment variants only: flat and Gouraud are scored on rendered
    images, where their frequency shows (the pipeline's job).
    """
    impl = variant.implementation() if hasattr(variant, "implementation") else variant
    got = stage.light(impl, points, normals, material, materials, lights, reflection)
    ref_n = normals if exact_normals is None else exact_normals
    want = stage.lighting(np.asarray(points, np.float64), stage.unit_normals(np.asarray(ref_n, np.float64)),
                          np.asarray(material, np.int64), materials, lights, reflection)
    return shading_error(got, want)
