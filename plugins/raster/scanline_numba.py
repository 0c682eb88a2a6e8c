"""Triangle rasterization by scan lines, Numba backend.

Computes exactly what :mod:`.scanline` computes (and so what the edge
functions compute), bit for bit, in one single-threaded kernel over the
whole batch: per triangle and scan line the exact span
``[x_left, x_right)`` from the left edges (``dy < 0``, an exact ceiling
division each), the right edges (``dy > 0``) and the horizontal ones (the
whole row or nothing), then the span's pixels with the edge functions
stepped by ``-256 dy`` per pixel and the shared expressions
``b_k = E_k * (1 / |2A|)``, ``z = (b0 z0 + b1 z1) + b2 z2``.

The kernel runs in three modes: count (fragments per triangle), fill (the
Fragments3D arrays at the prefix-sum offsets) and resolve (the fused path:
straight into a Visibility buffer, triangles in order, with the z-test of
``DepthTest`` or painter's last write), so ``resolve`` equals ``rasterize``
+ ``resolve_fragments`` exactly.

Overflow: snapped coordinates below 2**29 keep every product below 2**61.
Degenerate input: zero-area triangles cover nothing; the stage boundary
handles the empty batch.

Complexity: O(M + rows + covered pixels): no centre outside the triangle
is tested, at the price of three integer divisions per row.

References: Angel & Shreiner 6.10-6.11 (scan-line fill, z-buffer); Foley et
al., *Computer Graphics: Principles and Practice*, 2nd ed., 3.6.
"""

from __future__ import annotations

import numba
import numpy as np

from workbench.stages.raster import Fragments3D, Scissor, Visibility, WindowTriangles, depth_clear_value

from .edge_function_numba import _edges, _quantize, setup


@numba.njit(cache=True, nogil=True, inline="always")
def _narrow(x_left, x_right, c, dx, dy):
    """Span after one edge whose function along the row is E = c - dy px."""
    if dy < 0:
        m = -dy
        x_left = max(x_left, -((c + 128 * m) // (256 * m)))
    elif dy > 0:
        x_right = min(x_right, -((128 * dy - c) // (256 * dy)))
    elif (c < 0) if dx > 0 else (c <= 0):
        x_right = x_left
    return x_left, x_right


@numba.njit(cache=True, nogil=True)
def _scan(S, box, z, mode, offsets, o_tri, o_i, o_j, o_b, o_z, code, vtri, vb, vz):
    """mode 0: offsets[t] = fragment count; 1: fill at offsets; 2: resolve
    into (vtri, vb, vz) with depth code 0..3 or painter's order (-1)."""
    for t in range(S.shape[0]):
        i0, i1 = np.int64(box[t, 0]), np.int64(box[t, 1])
        j0, j1 = np.int64(box[t, 2]), np.int64(box[t, 3])
        n = offsets[t] if mode == 1 else 0
        if i0 < i1:
            (a2, ax0, ay0, dx0, dy0, ax1, ay1, dx1, dy1,
             ax2, ay2, dx2, dy2) = _edges(np.int64(S[t, 0]), np.int64(S[t, 1]), np.int64(S[t, 2]),
                                      np.int64(S[t, 3]), np.int64(S[t, 4]), np.int64(S[t, 5]))
            r = 1.0 / np.float64(a2)
            z0, z1, z2 = z[t, 0], z[t, 1], z[t, 2]
            for j in range(j0, j1):
                py = j * 256 + 128
                c0 = dx0 * (py - ay0) + dy0 * ax0
                c1 = dx1 * (py - ay1) + dy1 * ax1
                c2 = dx2 * (py - ay2) + dy2 * ax2
                xl, xr = _narrow(i0, i1, c0, dx0, dy0)
                xl, xr = _narrow(xl, xr, c1, dx1, dy1)
                xl, xr = _narrow(xl, xr, c2, dx2, dy2)
                if xl >= xr:
                    continue
                px = xl * 256 + 128
                e0, e1, e2 = c0 - dy0 * px, c1 - dy1 * px, c2 - dy2 * px
                for i in range(xl, xr):
                    w0 = np.float64(e0) * r
                    w1 = np.float64(e1) * r
                    w2 = np.float64(e2) * r
                    zz = w0 * z0 + w1 * z1 + w2 * z2
                    if zz >= 0.0 and zz <= 1.0:
                        if mode == 1:
                            o_tri[n] = t
                            o_i[n] = i
                            o_j[n] = j
                            o_b[n, 0] = w0
                            o_b[n, 1] = w1
                            o_b[n, 2] = w2
                            o_z[n] = zz
                        elif mode == 2:
                            zs = zz if code < 0 else _quantize(zz, code)
                            if code < 0 or zs < vz[j, i]:
                                vtri[j, i] = t
                                vb[j, i, 0] = w0
                                vb[j, i, 1] = w1
                                vb[j, i, 2] = w2
                                vz[j, i] = zs
                        n += 1
                    e0 -= dy0 * 256
                    e1 -= dy1 * 256
                    e2 -= dy2 * 256
        if mode == 0:
            offsets[t] = n


_E_I = np.empty(0, np.int64)
_E_B = np.empty((0, 3))
_E_V = np.empty((0, 0), np.int64)
_E_VB = np.empty((0, 0, 3))
_E_VZ = np.empty((0, 0))


class Numba:
    """``raster/scanline@numba``: one single-threaded kernel over the batch."""

    def rasterize(self, tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
        S, box = setup(tris, scissor)
        z = np.ascontiguousarray(tris.z, dtype=np.float64)
        counts = np.empty(tris.n, np.int64)
        _scan(S, box, z, 0, counts, _E_I, _E_I, _E_I, _E_B, _E_B[:, 0], 0, _E_V, _E_VB, _E_VZ)
        offsets = np.zeros(tris.n, np.int64)
        np.cumsum(counts[:-1], out=offsets[1:])
        n = int(offsets[-1] + counts[-1])
        tri, i, j = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
        b, zf = np.empty((n, 3)), np.empty(n)
        if n:
            _scan(S, box, z, 1, offsets, tri, i, j, b, zf, 0, _E_V, _E_VB, _E_VZ)
        return Fragments3D(tri, i, j, b, zf)

    def resolve(self, tris: WindowTriangles, scissor: Scissor, width: int, height: int,
                depth) -> Visibility:
        S, box = setup(tris, scissor)
        z = np.ascontiguousarray(tris.z, dtype=np.float64)
        code = -1 if depth is None else depth.code
        vis = Visibility.empty(width, height, 1.0 if depth is None else depth_clear_value(code))
        _scan(S, box, z, 2, np.zeros(tris.n, np.int64), _E_I, _E_I, _E_I, _E_B, _E_B[:, 0],
              code, vis.tri, vis.b, vis.z)
        return vis
