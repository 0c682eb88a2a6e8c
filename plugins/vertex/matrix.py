"""Vertex processing by 4x4 matrices: the readable reference (Angel &
Shreiner 4.3-4.7 for the model-view and projection matrices, 5.5 for
transforming normals).

For each vertex p (homogeneous, w = 1): ``eye = MV p`` and ``clip = P eye``;
with normals, ``n' = N n / |N n|`` where ``N = ((MV)_3x3^-1)^T``.
Complexity O(V).  V = 0 gives empty arrays; a zero-length transformed
normal is an InputError naming the vertex.

>>> import numpy as np
>>> out = Reference().transform(np.array([[0.0, 0.0, -2.0]]), np.eye(4), np.eye(4))
>>> out.clip.tolist()
[[0.0, 0.0, -2.0, 1.0]]
"""

from workbench.stages.vertex import transform_reference


class Reference:
    def transform(self, positions, model_view, projection, normals=None):
        return transform_reference(positions, model_view, projection, normals)
