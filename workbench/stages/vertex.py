"""Stage ``vertex``: vertex processing (Angel & Shreiner 4.3-4.7, 5.5).

Object coordinates go through the model-view matrix to eye coordinates and
through the projection matrix to clip coordinates: ``eye = MV p``,
``clip = P eye`` (column vectors; arrays transform as ``p @ M.T``).
Normals go through the normal matrix ``N = ((MV)_3x3^-1)^T`` and are
renormalised, so non-uniform scales and reflections keep them
perpendicular to the surface (a reflection reverses the winding, which the
mesh builder accounts for).

Data:

============= ===========================================================
positions     float64 (V, 3) object coordinates, finite
normals       float64 (V, 3) or None
VertexOut     clip float64 (V, 4); eye float64 (V, 3); normals float64
              (V, 3) unit, or None when none were asked for
============= ===========================================================

Protocol: ``transform(positions, model_view, projection, normals=None) -> VertexOut``.

Validation once per array: the boundary refuses non-finite positions and
normals (a min and a max per array, about 2.4 ms per (500k, 3) array on
this machine).  An array it has validated that cannot change (read-only,
and so is every array it is a view of: :func:`is_frozen`) is remembered,
by identity with a weak reference, and not scanned again: a renderer
drawing frame after frame from the same mesh (whose arrays
``workbench.render3d.pipeline.Renderer`` makes read-only) validates it
once.  A writable array is scanned on every call.

Degenerate input: V = 0 gives empty arrays; a zero-length normal after
transformation is an InputError naming the vertex; a singular model-view
matrix with normals asked for is an InputError (no normal matrix exists).

>>> out = transform_reference(np.array([[1.0, 2.0, 3.0]]), np.eye(4), np.eye(4))
>>> out.clip.tolist(), out.eye.tolist()
([[1.0, 2.0, 3.0, 1.0]], [[1.0, 2.0, 3.0]])
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..validate import as_float_array


@dataclass(frozen=True)
class VertexOut:
    clip: np.ndarray
    eye: np.ndarray
    normals: np.ndarray | None


def as_matrix(m, argument: str) -> np.ndarray:
    """A finite float64 4x4 matrix, else an InputError naming ``argument``."""
    a = np.asarray(m, dtype=np.float64)
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise InputError(argument, f"must be a finite 4x4 matrix, got shape {a.shape}")
    return a


def normal_matrix(model_view: np.ndarray) -> np.ndarray:
    """The inverse transpose of the upper-left 3x3 of ``model_view``."""
    m3 = model_view[:3, :3]
    det = float(np.linalg.det(m3))
    if not np.isfinite(det) or abs(det) < 1e-300:
        raise InputError("model_view", "is singular: no normal matrix (a zero scale flattens the object)")
    return np.linalg.inv(m3).T


def transform_reference(positions, model_view, projection, normals=None) -> VertexOut:
    """The readable transform: homogeneous points times the matrices."""
    p = np.concatenate([positions, np.ones((positions.shape[0], 1))], axis=1)
    eye4 = p @ model_view.T
    clip = eye4 @ projection.T
    nrm = None
    if normals is not None:
        from .shade import unit_normals

        nrm = unit_normals(normals @ normal_matrix(model_view).T, "normals (after the normal matrix)")
    return VertexOut(clip, eye4[:, :3] / eye4[:, 3:4], nrm)


def is_frozen(a) -> bool:
    """Whether the contents of ndarray ``a`` cannot change through NumPy:
    ``a`` is read-only and so is every array it is a view of (a base that
    is an immutable ``bytes`` object counts as frozen, any other buffer
    does not)."""
    while isinstance(a, np.ndarray):
        if a.flags.writeable:
            return False
        a = a.base
        if a is None:
            return True
    return isinstance(a, bytes)


#: id -> weak reference of the frozen float64 (V, 3) arrays the boundary has found finite.
_VALIDATED: dict[int, weakref.ref] = {}


def _rows3(value, argument: str) -> np.ndarray:
    """:func:`as_float_array` (finite float64 (V, 3)), scanning a frozen
    float64 C-contiguous array only the first time it is seen."""
    if not (isinstance(value, np.ndarray) and value.dtype == np.float64 and value.ndim == 2
            and value.shape[1] == 3 and value.flags.c_contiguous and is_frozen(value)):
        return as_float_array(value, argument, (3,))
    key = id(value)
    ref = _VALIDATED.get(key)
    if ref is not None and ref() is value:
        return value
    as_float_array(value, argument, (3,))  # raises, naming the argument, on NaN or inf
    _VALIDATED[key] = weakref.ref(value, lambda r, k=key: _VALIDATED.pop(k) if _VALIDATED.get(k) is r else None)
    return value


def transform(impl, positions, model_view, projection, normals=None) -> VertexOut:
    """Stage boundary: validate once, then call the implementation.
    Frozen position and normal arrays (:func:`is_frozen`) are scanned for
    NaN and infinities only on their first call (see the module docstring)."""
    positions = _rows3(positions, "positions")
    model_view = as_matrix(model_view, "model_view")
    projection = as_matrix(projection, "projection")
    if normals is not None:
        normals = _rows3(normals, "normals")
        if normals.shape != positions.shape:
            raise InputError("normals", f"must match positions {positions.shape}, got {normals.shape}")
    if not np.allclose(model_view[3], [0, 0, 0, 1]):
        raise InputError("model_view", "must be affine (last row 0 0 0 1)")
    return impl.transform(positions, model_view, projection, normals)
