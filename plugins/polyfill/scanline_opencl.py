"""Polygon fill by scan conversion, OpenCL backend (Angel & Shreiner 6.10).

Computes exactly what :mod:`.scanline` and :mod:`.scanline_numba` compute,
span for span: ``scanline.cl`` restates the Numba kernel (edge table
sorted by first row, active edge list sorted by k = first_centre(crossing),
the exact integer edge DDA k += q, r -= s, the one-contour triangle fast
path, odd-even or nonzero spans) in OpenCL C on the snapped int64 vertices.

Why scan conversion and not the per-pixel crossing test: the crossing test
costs O(bounding-box pixels x edges) per polygon; scan conversion costs
O(rows x active edges), and both parallelise the same way here (over
polygons for ``fill``, over bands of rows for ``draw``), so the scan
conversion is the one worth a device backend.

* ``fill``: one work item per polygon writes its spans into its own slot,
  sized by an upper bound computed on the host (half the edge-rows the
  polygon crosses: a span needs two crossings of its row), and reports
  their number; a second small kernel compacts the slots into the final
  arrays at the prefix-sum offsets (skipped when every bound is met
  exactly), so spans come out sorted by (prim, j, i0) as the contract wants.
  Each work item keeps its edge records in a global scratch area at the
  polygon's own vertex slots (a polygon has at most as many edges as
  vertices), so work items never share memory.
* ``draw``: bands, as the line backends: work item b owns a band of rows
  and scan-converts every polygon whose row range meets the band, only
  inside it (each edge's DDA state is started in closed form at the band's
  first row), in polygon order, so later polygons are painted over earlier
  ones with plain stores: race-free, the same picture as the sequential
  draw.  Bands: ``max(16, 8 x compute units)``, fewer when their edge
  records (16 x 8 bytes per edge of the largest polygon, per band) would
  pass 256 MB; each band re-reads the
  polygons' row ranges, O(P x bands), and re-builds the edge table of the
  polygons it meets.
* Frame buffers are handled as bytes (channels x itemsize per pixel), so
  every dtype works; buffers wrap the NumPy arrays (no copies on PoCL).

Integer outputs: identical to the reference (tested).  Overflow: the
Numba backend's bounds (|X|, |Y| <= 2**30, every term below 3 * 2**61).
Degenerate input: contours of fewer than 3 vertices and zero-area polygons
cover nothing; an empty batch gives empty spans and leaves the frame buffer
untouched, without touching OpenCL.

Complexity: O(E log E + R A) per polygon as the Numba backend; draw adds
O(P x bands) rejections and the edge-table rebuilds per band.

References: Angel & Shreiner 6.10; Foley et al., *Computer Graphics:
Principles and Practice*, 2nd ed., 3.6 (edge table, active edge table).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from workbench import opencl as ocl
from workbench.stages.polyfill import Polygons, Spans

from ._fixed import first_centre, snapped_xy

_HERE = Path(__file__).resolve().parent
NF = 16  # edge-record fields in the scratch area (see scanline.cl)
#: Scratch memory draw() allows for its bands' edge records (one band at least).
SCRATCH_BYTES = 1 << 28


def _row_ranges(polygons: Polygons, Y: np.ndarray) -> np.ndarray:
    """(P, 2) int64: rows [first_centre(min Y), first_centre(max Y)) each polygon
    can cover (0, 0 for a polygon without vertices); vectorised."""
    P = polygons.n_polygons
    out = np.zeros((P, 2), dtype=np.int64)
    cs, ps = polygons.contour_start, polygons.polygon_start
    v0, v1 = cs[ps[:-1]], cs[ps[1:]]
    nonempty = v1 > v0
    if nonempty.any():
        starts = v0[nonempty]
        out[nonempty, 0] = first_centre(np.minimum.reduceat(Y, starts), 1)
        out[nonempty, 1] = first_centre(np.maximum.reduceat(Y, starts), 1)
    return out


def _span_bounds(polygons: Polygons, Y: np.ndarray, height: int) -> np.ndarray:
    """Per polygon, an upper bound on its spans: half the rows of [0, height)
    its edges cross (a span needs two crossings of its row; see
    ``_fixed.span_bound``, here per polygon).  Vectorised; 0 for a polygon
    without vertices."""
    P = polygons.n_polygons
    V = Y.shape[0]
    cs, ps = polygons.contour_start, polygons.polygon_start
    nxt = np.arange(1, V + 1)
    nonempty_c = cs[1:] > cs[:-1]
    nxt[cs[1:][nonempty_c] - 1] = cs[:-1][nonempty_c]  # close every contour
    y1 = Y[nxt]
    lo = np.clip(first_centre(np.minimum(Y, y1), 1), 0, height)
    hi = np.clip(first_centre(np.maximum(Y, y1), 1), 0, height)
    rows = hi - lo
    out = np.zeros(P, dtype=np.int64)
    v0, v1 = cs[ps[:-1]], cs[ps[1:]]
    nonempty = v1 > v0
    if nonempty.any():
        out[nonempty] = np.add.reduceat(rows, v0[nonempty]) // 2
    return out


class OpenCL:
    """Scan conversion with an exact integer edge DDA on OpenCL."""

    name = "polyfill/scanline@opencl"

    def __init__(self):
        self.kernels = ocl.Kernels(_HERE / "scanline.cl")
        self._first = True

    def _timed_first(self, t0: float) -> None:
        if self._first:
            ocl.COUNTERS.first_calls[self.name] = time.perf_counter() - t0
            self._first = False

    def _inputs(self, ctx, polygons: Polygons):
        X, Y = snapped_xy(polygons)
        self._keep = (X, Y, polygons.contour_start, polygons.polygon_start, polygons.rule)
        return X, Y, [ocl.wrap_host(ctx, a, writable=False) for a in self._keep]

    def fill(self, polygons: Polygons, width: int, height: int) -> Spans:
        """Spans covered by each polygon, sorted by (prim, j, i0); empty for an empty batch."""
        P = polygons.n_polygons
        if P == 0 or polygons.vertices.shape[0] == 0:
            return Spans.empty()
        k = self.kernels
        kernel = k.fill_spans
        t0 = time.perf_counter()
        ctx, queue = k.context, k.queue
        X, Y, ins = self._inputs(ctx, polygons)
        V = X.shape[0]
        bound = _span_bounds(polygons, Y, height)
        slot = np.zeros(P, dtype=np.int64)
        np.cumsum(bound[:-1], out=slot[1:])
        room = int(slot[-1] + bound[-1])
        counts = np.empty(P, dtype=np.int64)
        first = [np.empty(room, dtype=np.int64) for _ in range(4)]
        fbufs = [ocl.wrap_host(ctx, a) for a in first]
        cbuf = ocl.wrap_host(ctx, counts)
        sbuf = ocl.wrap_host(ctx, slot, writable=False)
        scratch = ocl.empty_buffer(ctx, NF * V * 8)
        ocl.run(kernel, queue, P, *ins, np.int64(width), np.int64(height), scratch, np.int64(V),
                sbuf, cbuf, *fbufs)
        ocl.sync_host(queue, cbuf, counts)
        total = int(counts.sum())
        if total == room:  # every bound met exactly: the spans are in place
            for b, a in zip(fbufs, first):
                ocl.sync_host(queue, b, a)
            self._timed_first(t0)
            return Spans(*first)
        offs = np.zeros(P, dtype=np.int64)
        np.cumsum(counts[:-1], out=offs[1:])
        out = [np.empty(total, dtype=np.int64) for _ in range(4)]
        obufs = [ocl.wrap_host(ctx, a) for a in out]
        ocl.run(k.compact, queue, P, sbuf, ocl.wrap_host(ctx, offs, writable=False), cbuf, *fbufs, *obufs)
        for b, a in zip(obufs, out):
            ocl.sync_host(queue, b, a)
        self._timed_first(t0)
        return Spans(*out)

    def draw(self, polygons: Polygons, framebuffer: np.ndarray, colours: np.ndarray) -> None:
        """Paint polygon p with colours[p], in order (later on top), straight into
        ``framebuffer`` ((H, W) or (H, W, C); colours (P,) or (P, C) in its dtype)."""
        P = polygons.n_polygons
        if P == 0 or polygons.vertices.shape[0] == 0:
            return
        k = self.kernels
        kernel = k.draw_bands
        t0 = time.perf_counter()
        ctx, queue = k.context, k.queue
        fb3 = framebuffer if framebuffer.ndim == 3 else framebuffer[:, :, None]
        contiguous = fb3.flags.c_contiguous
        work = fb3 if contiguous else np.ascontiguousarray(fb3)
        h, w, nc = work.shape
        bpp = nc * work.dtype.itemsize
        fb_bytes = work.reshape(-1).view(np.uint8)
        col_bytes = np.ascontiguousarray(colours).reshape(-1).view(np.uint8)
        X, Y, ins = self._inputs(ctx, polygons)
        jr = _row_ranges(polygons, Y)
        cs, ps = polygons.contour_start, polygons.polygon_start
        max_edges = max(int((cs[ps[1:]] - cs[ps[:-1]]).max()), 1)
        bands = min(h, max(16, 8 * int(k.device.max_compute_units)))
        # each band holds the edge records of one polygon at a time: cap the
        # scratch at SCRATCH_BYTES (fewer bands for polygons of many vertices)
        bands = max(1, min(bands, SCRATCH_BYTES // (NF * 8 * max_edges)))
        rows = -(-h // bands)
        bands = -(-h // rows)
        stride = bands * max_edges
        scratch = ocl.empty_buffer(ctx, NF * stride * 8)
        fbuf = ocl.wrap_host(ctx, fb_bytes)
        ocl.run(kernel, queue, bands, *ins, ocl.wrap_host(ctx, jr, writable=False), np.int64(P),
                np.int64(w), np.int64(h), np.int64(rows), scratch, np.int64(stride), np.int64(max_edges),
                fbuf, ocl.wrap_host(ctx, col_bytes, writable=False), np.int32(bpp), local=1)
        ocl.sync_host(queue, fbuf, fb_bytes)
        if not contiguous:
            fb3[...] = work
        self._timed_first(t0)
