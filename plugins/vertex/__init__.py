"""Variants of the ``vertex`` stage: the model-view-projection transform
(Angel & Shreiner 4.3-4.7) on the readable NumPy reference and on Numba."""

from workbench.hookspecs import hookimpl
from workbench.registry import Variant


@hookimpl
def workbench_variants():
    return [
        Variant(stage="vertex", algorithm="matrix", backend="reference", name="Matrix transform (NumPy)",
                load="workbench_plugins.vertex.matrix:Reference", tags={"exact"},
                description="eye = MV p, clip = P eye as p @ M.T; normals by the inverse-transpose normal matrix."),
        Variant(stage="vertex", algorithm="matrix", backend="numba", name="Matrix transform (Numba)",
                load="workbench_plugins.vertex.matrix_numba:Numba", requires=("numba",), tags={"exact"},
                description="The same transform, one parallel loop over vertices."),
    ]
