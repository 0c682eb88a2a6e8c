"""Triangle rasterization with integer edge functions, OpenCL backend (issue 5).

Computes exactly what :mod:`.edge_function` and :mod:`.edge_function_numba`
compute, bit for bit: ``edge_function.cl`` restates the Numba kernels in
OpenCL C (``#pragma OPENCL FP_CONTRACT OFF``, no fast-math options, double
precision by ``cl_khr_fp64``), so the snapping ``rint(256 x)`` (ties to
even), the int64 edge functions and the half-open rule, the barycentrics
``b_k = (double)E_k * (1 / |2A|)`` and the depth ``z = (b0 z0 + b1 z1) +
b2 z2`` are the same operations on the same bits.  Integer outputs
(fragment sets, triangle ids) are identical to the reference; float outputs
(b, z, stored depths) are identical too (stated tolerance 0 ulp, tested).

* ``rasterize``: a ``setup`` kernel (per triangle, a work item taking a
  contiguous run of them: snapped vertices and the box of centres, clipped
  to the scissor; empty for zero area), then ``rasterize`` twice (count,
  host prefix sum, fill; runs of triangles as well).  Fragments
  come in triangle order, within a triangle by row then column, exactly as
  the reference emits them (``Fragments3D`` wants triangle order).
* ``resolve`` (the fused path, with a :class:`DepthTest` or in painter's
  order): the triangles are binned into screen tiles, full-width bands of
  ``2**BAND_SHIFT = 16`` rows (the Numba twin's are 32; the result does not depend on it) (two passes, the batch cut
  into consecutive chunks so every tile's list keeps triangle order), then
  **one work item per tile, each a work-group of its own, clears its tile
  and draws its triangles in order** with the depth test (the depth
  quantised exactly as :func:`workbench.stages.raster.quantize_depth`,
  ``less`` against the clear value) or the painter's last write.

The race-free z-buffer: tiles owned by one work item
---------------------------------------------------
Option (b) of the issue.  Every pixel lies in exactly one tile and only
that tile's work item reads or writes it, with plain loads and stores, in
triangle order: the result is the sequential z-buffer loop's, for every
precision (float64 included: nothing is packed), for ties (the strict less
keeps the first), and for the painter's order that depth sort needs (which
an atomic minimum cannot express).  No write is lost or torn because no two
work items share a pixel.  Why not (a), the 64-bit atomic minimum on a
packed (depth, id) word: PoCL supports ``atom_min`` on ``ulong``
(``cl_khr_int64_extended_atomics``) and ``hsr/zbuffer@opencl`` uses it for
rasterizers without a fused path (see :mod:`workbench_plugins.hsr.zbuffer_opencl`,
which proves its tie rule), but on the CPU device every fragment then costs
a locked read-modify-write on a shared cache line, the float64 precision
needs a second pass, and the painter's order a third formulation; the
tiles need none of that and keep each 16-row band (a few hundred KiB of
Visibility) in the core's cache while it is drawn.  Measured side by side
in ``benchmarks/bench_opencl_3d.py`` (``opencl3d-hsr-*`` groups, 2 PoCL
threads, culled sphere at 1024 x 1024): rasterize + atomic resolve 132 ms
median against 35 ms for the tiles; the atomic resolve of given fragments
alone is 3-4x the tiles' whole fused pass.

Speed note: PoCL's ``rint()`` on double is a library call; the snapping
and the fixed-point depths use ``rint_small`` (``(v + 1.5 2**52) - 1.5
2**52``, exact rint for |v| < 2**51), which halved the fused resolve's
time at fixed24.  Per-triangle kernels take contiguous runs of triangles
per work item (a work-group of one), so each is worth its scheduling.

The fused resolve writes the triangle id and the stored depth per pixel
and leaves the barycentrics to :class:`Visibility` (computed on first use,
bit-identical), as the Numba twin does.

Overflow: ``|x|, |y| <= MAX_WINDOW_COORD = 2**21``, so snapped coordinates
fit int32 (|X| <= 2**29) and every edge-function product stays below 2**61
(long arithmetic in the kernels).  Degenerate input: zero-area triangles
cover nothing; an empty batch or scissor never reaches the kernels (the
stage boundary returns an empty result first).

Complexity: O(M + sum of clipped bounding-box areas) for rasterize; resolve
adds O(M x tiles per triangle) binning and O(W H) for clearing the buffer.
Programs are built once per process and cached on disk
(:func:`workbench.opencl.program`).

References: J. Pineda, "A parallel algorithm for polygon rasterization",
SIGGRAPH 1988; Angel & Shreiner 6.9-6.11 (rasterization; the z-buffer of
6.11); OpenGL 4.6 14.6 and 2.3.5.1 (fixed-point depth).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from workbench import opencl as ocl
from workbench.errors import VariantUnavailableError
from workbench.render3d.buffers import BufferPool
from workbench.stages.raster import Fragments3D, Scissor, Visibility, WindowTriangles, depth_clear_value

_HERE = Path(__file__).resolve().parent

#: Rows per band of the fused resolve (2**BAND_SHIFT): 16, half the Numba twin's 32 (more work items
#: for the device; the result does not depend on the band height).
BAND_SHIFT = 4
#: Fewest triangles per work item of the per-triangle kernels (setup, rasterize).
RUN = 256


class OpenCL:
    """``raster/edge_function@opencl``: the Numba twin's kernels on an OpenCL device."""

    name = "raster/edge_function@opencl"

    def __init__(self, shift_x: int | None = None, shift_y: int = BAND_SHIFT):
        # tiles of 2**shift_x x 2**shift_y pixels; shift_x None: full-width bands
        self.shift_x, self.shift_y = shift_x, shift_y
        self.kernels = ocl.Kernels(_HERE / "edge_function.cl")
        self._first = True
        # the resolve's frame-sized outputs, reused while no caller holds them (as the Numba twin's)
        self._pool = BufferPool()

    def _timed_first(self, t0: float) -> None:
        if self._first:
            ocl.COUNTERS.first_calls[self.name] = time.perf_counter() - t0
            self._first = False

    def _setup(self, tris: WindowTriangles, scissor: Scissor):
        """Snapped vertices S (M, 6) and boxes (M, 4), int32, as device buffers
        (plus the host arrays, kept alive while the kernels use them)."""
        k = self.kernels
        ctx, queue = k.context, k.queue
        if "cl_khr_fp64" not in k.device.extensions:
            raise VariantUnavailableError(f"{self.name} needs double precision (cl_khr_fp64) on the OpenCL device")
        m = tris.n
        xy = np.ascontiguousarray(tris.xy, dtype=np.float64)
        z = np.ascontiguousarray(tris.z, dtype=np.float64)
        S = np.empty((m, 6), np.int32)
        box = np.empty((m, 4), np.int32)
        bufs = [ocl.wrap_host(ctx, xy, writable=False), ocl.wrap_host(ctx, S), ocl.wrap_host(ctx, box),
                ocl.wrap_host(ctx, z, writable=False)]
        items, per = self._runs(m)
        ocl.run(k.setup, queue, items, bufs[0], np.int64(scissor.x0), np.int64(scissor.y0),
                np.int64(scissor.x1), np.int64(scissor.y1), bufs[1], bufs[2], np.int64(m), np.int64(per),
                local=1)
        return (xy, S, box, z), bufs

    def _runs(self, m: int) -> tuple[int, int]:
        """(work items, triangles per work item) for the per-triangle kernels:
        runs of at least RUN triangles, at most 16 runs per compute unit (a
        work-group of one each, so PoCL deals them to its threads)."""
        items = max(1, min(16 * int(self.kernels.device.max_compute_units), -(-m // RUN)))
        per = -(-m // items)
        return -(-m // per), per

    def rasterize(self, tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
        """Every covered centre inside the scissor, in triangle order (row, then column)."""
        t0 = time.perf_counter()
        k = self.kernels
        ctx, queue = k.context, k.queue
        m = tris.n
        host, (_, Sb, boxb, zb) = self._setup(tris, scissor)
        counts = np.empty(m, np.int64)
        cb = ocl.wrap_host(ctx, counts)
        dummy = ocl.empty_buffer(ctx, 8)
        items, per = self._runs(m)
        runs = (np.int64(m), np.int64(per))
        ocl.run(k.rasterize, queue, items, Sb, boxb, zb, cb, np.int32(0), dummy, dummy, dummy, dummy, dummy,
                *runs, local=1)
        ocl.sync_host(queue, cb, counts)
        offsets = np.zeros(m, np.int64)
        np.cumsum(counts[:-1], out=offsets[1:])
        n = int(offsets[-1] + counts[-1])
        out = [np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64),
               np.empty((n, 3)), np.empty(n)]
        if n:
            ob = [ocl.wrap_host(ctx, a) for a in out]
            ocl.run(k.rasterize, queue, items, Sb, boxb, zb, ocl.wrap_host(ctx, offsets, writable=False),
                    np.int32(1), *ob, *runs, local=1)
            for b, a in zip(ob, out):
                ocl.sync_host(queue, b, a)
        self._timed_first(t0)
        del host
        return Fragments3D(*out)

    def resolve(self, tris: WindowTriangles, scissor: Scissor, width: int, height: int,
                depth) -> Visibility:
        """The fused rasterize-and-resolve into a ``width x height`` Visibility:
        per pixel the depth-test winner (``depth``) or the last fragment in
        triangle order (``depth is None``); barycentrics computed on use."""
        t0 = time.perf_counter()
        k = self.kernels
        ctx, queue = k.context, k.queue
        m = tris.n
        host, (_, Sb, boxb, zb) = self._setup(tris, scissor)
        sx, sy = self.shift_x, self.shift_y
        if sx is None:
            sx = max(5, (width - 1).bit_length())
        ntx, nty = -(-width >> sx), -(-height >> sy)
        nt = ntx * nty
        nchunks = max(1, min(4 * int(k.device.max_compute_units), -(-m // 2048)))
        per = -(-m // nchunks)
        count = np.empty((nchunks, nt), np.int64)
        countb = ocl.wrap_host(ctx, count)
        args = (boxb, np.int64(m), np.int64(per), np.int64(ntx), np.int64(nt), np.int32(sx), np.int32(sy), countb)
        ocl.run(k.bin_count, queue, nchunks, *args, local=1)
        ocl.sync_host(queue, countb, count)
        # each chunk's first slot in each tile (chunks in order inside a tile), and the tiles' starts
        flat = count.T.reshape(-1)
        slots = np.zeros(flat.size, np.int64)
        np.cumsum(flat[:-1], out=slots[1:])
        total = int(slots[-1] + flat[-1]) if flat.size else 0
        start = np.append(slots.reshape(nt, nchunks)[:, 0], total).astype(np.int64)
        count[...] = slots.reshape(nt, nchunks).T
        items = np.empty(max(total, 1), np.int32)
        itemsb = ocl.wrap_host(ctx, items)
        countb = ocl.wrap_host(ctx, count)
        ocl.run(k.bin_fill, queue, nchunks, *args[:-1], countb, itemsb, local=1)
        code = -1 if depth is None else depth.code
        clear = 1.0 if depth is None else depth_clear_value(code)
        vtri = self._pool.empty("tri", (height, width), np.int64)
        vz = self._pool.empty("z", (height, width))
        tb, zvb = ocl.wrap_host(ctx, vtri), ocl.wrap_host(ctx, vz)
        kernel = getattr(k, "resolve_painter" if depth is None else f"resolve_{depth.precision}")
        ocl.run(kernel, queue, nt, Sb, boxb, zb, ocl.wrap_host(ctx, start, writable=False), itemsb,
                np.int64(ntx), np.int32(sx), np.int32(sy), np.float64(clear),
                np.int64(width), np.int64(height), tb, zvb, local=1)
        ocl.sync_host(queue, tb, vtri)
        ocl.sync_host(queue, zvb, vz)
        self._timed_first(t0)
        del host
        return Visibility(vtri, None, vz, tris)
