"""Silhouette edges of triangle meshes (Angel & Shreiner 5.4, 5.10).

Emphasising the edges of objects is one of the two non-photorealistic
effects of 5.10 (the other, few-tone shading, is the ``shade/toon``
variant).  A mesh's **silhouette edges** seen from the eye are

* the edges shared by a front-facing and a back-facing triangle (the
  outline of the object and of its folds), and
* the boundary edges (used by one triangle only) of front-facing triangles
  (the rim of an open mesh),

each once, as ``(min, max)`` vertex pairs in increasing order.

Conventions: eye space (the eye at the origin looking down -z, as
``workbench.stages.shade``).  A triangle (p0, p1, p2), counter-clockwise
seen from its front, has the face normal ``(p1 - p0) x (p2 - p0)`` (5.4;
the textbook writes the other order for the opposite winding).  It is
**front-facing** when that normal points towards the eye: ``n . (-c) > 0``
with ``c`` its centroid (perspective), or ``n . (-view_dir) > 0`` for an
orthographic camera looking along ``view_dir``.  Every other triangle,
edge-on (``= 0``) and zero-area ones included, counts as back-facing: back-face
culling would not draw it.  An edge used by more than two triangles
(non-manifold) is a silhouette edge when at least one of them is
front-facing and at least one is not.  Edges of repeated vertices
(``(i, i)``) are ignored.

Complexity: O(T log T) for T triangles (one sort of the 3T edge keys),
vectorised NumPy, no Python loop over triangles.

Example: a cube seen along its axis shows one square face; its four edges
are the silhouette (the face's diagonal is shared by two front faces):

>>> import numpy as np
>>> corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
>>> quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
>>> tris = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
>>> eye = corners + [0, 0, -5]          # the cube 5 units in front of the eye
>>> silhouette_edges(eye, tris).tolist()
[[1, 3], [1, 5], [3, 7], [5, 7]]
>>> silhouette_edges(eye, tris, view_dir=(0, 0, -1)).tolist()  # orthographic: the same square
[[1, 3], [1, 5], [3, 7], [5, 7]]
>>> len(silhouette_edges(eye + [3, 3, 0], tris))  # off-axis, three faces show: a hexagon
6
"""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .validate import as_float_array, as_int_array


def _mesh(positions, triangles, argument="eye_positions"):
    """Validated float64 (V, 3) positions and int64 (T, 3) triangles."""
    pos = as_float_array(positions, argument, (3,))
    tri = as_int_array(triangles, "triangles", (3,))
    if tri.size and (tri.min() < 0 or tri.max() >= pos.shape[0]):
        raise InputError("triangles", f"vertex indices must lie in [0, {pos.shape[0]}), "
                                      f"found {int(tri.min())}..{int(tri.max())}")
    return pos, tri


def _face_normals(pos: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Face normals ``(p1 - p0) x (p2 - p0)`` (length twice the area; zero for a zero-area face)."""
    p0, p1, p2 = pos[tri[:, 0]], pos[tri[:, 1]], pos[tri[:, 2]]
    return np.cross(p1 - p0, p2 - p0).reshape(-1, 3)


def front_facing(eye_positions, triangles, view_dir=None) -> np.ndarray:
    """bool (T,): whether each triangle faces the eye (see the module's conventions).

    ``view_dir`` (3,) is an orthographic camera's viewing direction (for
    example (0, 0, -1)); None means perspective, the eye at the origin.
    """
    pos, tri = _mesh(eye_positions, triangles)
    n = _face_normals(pos, tri)
    if view_dir is None:
        centroid = (pos[tri[:, 0]] + pos[tri[:, 1]] + pos[tri[:, 2]]) / 3.0
        facing = -np.sum(n * centroid, axis=1)
    else:
        d = as_float_array(view_dir, "view_dir")
        if d.shape != (3,) or not np.any(d != 0):
            raise InputError("view_dir", f"must be a non-zero 3-vector, got {np.asarray(view_dir).tolist()}")
        facing = -(n @ d)
    return facing > 0


def silhouette_edges(eye_positions, triangles, view_dir=None) -> np.ndarray:
    """The silhouette edges of a triangle mesh seen from the eye, int64 (E, 2).

    Parameters
    ----------
    eye_positions : (V, 3) float
        Vertex positions in eye space (the eye at the origin).
    triangles : (T, 3) int
        Counter-clockwise front faces, indices into ``eye_positions``.
    view_dir : (3,) float, optional
        For an orthographic camera, the direction it looks along; triangles
        then face the eye when their normal points against it.

    Returns
    -------
    edges : (E, 2) int64
        Edges between a front-facing and a back-facing triangle, and the
        boundary edges of front-facing triangles, each once as (min, max),
        sorted.  No triangles, or none facing the eye, gives (0, 2).

    Bad input (non-finite positions, out-of-range indices, a zero
    ``view_dir``) is an ``InputError`` naming the argument.
    """
    pos, tri = _mesh(eye_positions, triangles)
    if tri.shape[0] == 0:
        return np.zeros((0, 2), np.int64)
    front = front_facing(pos, tri, view_dir)
    edges = tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    edges = np.sort(edges, axis=1)
    edge_front = np.repeat(front, 3)
    keep = edges[:, 0] != edges[:, 1]
    edges, edge_front = edges[keep], edge_front[keep]
    key = edges[:, 0] * np.int64(pos.shape[0]) + edges[:, 1]
    unique, inverse = np.unique(key, return_inverse=True)
    uses = np.bincount(inverse, minlength=unique.size)
    fronts = np.bincount(inverse, weights=edge_front, minlength=unique.size).astype(np.int64)
    chosen = (fronts >= 1) & ((fronts < uses) | (uses == 1))
    k = unique[chosen]
    n = np.int64(pos.shape[0])
    return np.stack([k // n, k % n], axis=1).astype(np.int64).reshape(-1, 2)
