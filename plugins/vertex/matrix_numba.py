"""Vertex processing by 4x4 matrices on Numba: one parallel loop over the
vertices computing eye and clip coordinates and, when asked for, unit
normals (a zero-length one is refused with the reference's error).  Same
arithmetic as the reference up to summation order (agreement within 1e-12
relative, tested).  Batches under ``workbench.render3d._kernels.PARALLEL_MIN``
vertices run on one thread (the same bits).  Complexity O(V)."""

import numba
import numpy as np

from workbench.errors import InputError
from workbench.stages.shade import unit_normals
from workbench.stages.vertex import VertexOut, normal_matrix


@numba.njit(cache=True, nogil=True, inline="always")
def _eye_clip(pos, mv, pr, clip, eye, v):
    """Vertex v: eye = MV p and clip = P eye (rows of the 4 x 4 matrices, w = 1)."""
    x, y, z = pos[v, 0], pos[v, 1], pos[v, 2]
    e0 = mv[0, 0] * x + mv[0, 1] * y + mv[0, 2] * z + mv[0, 3]
    e1 = mv[1, 0] * x + mv[1, 1] * y + mv[1, 2] * z + mv[1, 3]
    e2 = mv[2, 0] * x + mv[2, 1] * y + mv[2, 2] * z + mv[2, 3]
    eye[v, 0] = e0
    eye[v, 1] = e1
    eye[v, 2] = e2
    for r in range(4):
        clip[v, r] = pr[r, 0] * e0 + pr[r, 1] * e1 + pr[r, 2] * e2 + pr[r, 3]


@numba.njit(cache=True, nogil=True, parallel=True)
def _transform(pos, mv, pr, clip, eye):
    for v in numba.prange(pos.shape[0]):
        _eye_clip(pos, mv, pr, clip, eye, v)


@numba.njit(cache=True, nogil=True, parallel=True)
def _transform_normals(pos, nrm, mv, pr, nm, clip, eye, out):
    """:func:`_transform` and the normals, out = unit(N n) per vertex (the
    reference's n @ N.T then n / |n|), in one pass over the vertices (the
    terrain's 500k vertices 6.4 -> 5.1 ms against a pass each); returns how
    many normals came out zero or non-finite (then out is invalid)."""
    bad = 0
    for v in numba.prange(pos.shape[0]):
        _eye_clip(pos, mv, pr, clip, eye, v)
        a = nm[0, 0] * nrm[v, 0] + nm[0, 1] * nrm[v, 1] + nm[0, 2] * nrm[v, 2]
        b = nm[1, 0] * nrm[v, 0] + nm[1, 1] * nrm[v, 1] + nm[1, 2] * nrm[v, 2]
        c = nm[2, 0] * nrm[v, 0] + nm[2, 1] * nrm[v, 1] + nm[2, 2] * nrm[v, 2]
        n = np.sqrt(a * a + b * b + c * c)
        if n > 0.0 and np.isfinite(n):
            out[v, 0], out[v, 1], out[v, 2] = a / n, b / n, c / n
        else:
            bad += 1
    return bad


class Numba:
    """``vertex/matrix@numba``.  Outputs come from a per-instance
    ``workbench.render3d._kernels.BufferPool`` (an array still referenced
    by an earlier result is never reused): a renderer drawing frame after
    frame writes into memory it touched before (the terrain's 500k vertices:
    40 MB a frame of fresh pages otherwise)."""

    def __init__(self):
        from workbench.render3d.buffers import BufferPool

        self._pool = BufferPool()

    def transform(self, positions, model_view, projection, normals=None):
        from workbench.render3d._kernels import threads_for  # small batches on one thread

        v = positions.shape[0]
        pool = self.__dict__.get("_pool")
        if pool is None or v < 4096:
            clip, eye = np.empty((v, 4)), np.empty((v, 3))
            nrm = None if normals is None else np.empty((v, 3))
        else:
            clip, eye = pool.empty("clip", (v, 4)), pool.empty("eye", (v, 3))
            nrm = None if normals is None else pool.empty("normals", (v, 3))
        bad = 0
        mv, pr = np.ascontiguousarray(model_view), np.ascontiguousarray(projection)
        with threads_for(v):
            if normals is None:
                if v:
                    _transform(np.ascontiguousarray(positions), mv, pr, clip, eye)
            else:
                nm = np.ascontiguousarray(normal_matrix(model_view))
                if v:
                    bad = _transform_normals(np.ascontiguousarray(positions), np.ascontiguousarray(normals), mv,
                                             pr, nm, clip, eye, nrm)
        if bad:
            unit_normals(normals @ nm.T, "normals (after the normal matrix)")  # raises, naming the vertex
            raise InputError("normals", "a normal has zero or non-finite length after the normal matrix")
        return VertexOut(clip, eye, nrm)
