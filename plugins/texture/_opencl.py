"""Shared host code of the OpenCL texture samplers (``sample.cl``).

:class:`Sampler` is the driver of :mod:`.point_opencl`,
:mod:`.bilinear_opencl` and :mod:`.trilinear_opencl`; each of them sets
``kind`` (which kernel family) and ``mipmapped``.

The device texture cache
------------------------
Every level of a :class:`~workbench.stages.texture.Texture` is packed into
one byte buffer (level 0 as uint8 or float32 RGBA, levels k > 0 float32,
each level at a 64-byte-aligned offset) beside a small ``info`` buffer of
(byte offset, width, height) per level, and uploaded once per texture and
device.  The cache (:data:`_CACHE`) is keyed by ``id(texture)`` and the
device and context; each entry holds a weak reference to the texture, whose callback
drops the entry (and so frees the device buffers) when the texture is
garbage-collected, so an id can never be reused while its entry lives.  An
entry also records the identity, shape and dtype of every level array and
is rebuilt when one differs.  **Textures are treated as immutable**: the
dataclass is frozen, but a level array changed in place is not detected
(make a new Texture instead).  :data:`UPLOADS` counts the uploads (and
their bytes and seconds) so tests and benchmarks can tell an upload from a
cache hit; :func:`clear_cache` empties the cache.

Per-call data
-------------
Kernels: ``sample.cl``, built once per process and device (and cached on
disk, :func:`workbench.opencl.program`); a second build of the same source
with ``-DEXACT_REDUCTION`` is used, built on first need, when some
``|s w|`` or ``|t h|`` reaches :data:`EXACT_FROM`: its kernels reduce
huge texel coordinates exactly before the 32-bit index arithmetic.  The
extents of s and t that choose it (and the float32 address path, and show
a NaN or an infinity) come from the device's ``extents_*`` kernel, one
pass over both arrays (:func:`_extents`; NumPy's min / max below
:data:`_DEVICE_FROM` samples).  RGBA8 bilinear sampling (and trilinear
sampling whose shared lambda selects level 0) runs the staged kernel
``bilinear_rgba8_*`` with :data:`STAGE` samples per work item; called by
the bilinear sampler, it checks each block itself instead (``check``,
BLOCK_CHECK in sample.cl: finiteness, the float32 path per block, a flag
for coordinates beyond EXACT_FROM upon which the call runs again with host
extents and the exact build), which saves the host's pass over s and t:
the magnify set's call 11.3-12.0 -> 9.4-10.1 ms (one PoCL thread, CPU
time, alternating processes).

``s``, ``t`` and ``out`` are wrapped, not copied (``USE_HOST_PTR``, see
:func:`workbench.opencl.wrap_host`): on PoCL's CPU device the kernel reads
and writes the NumPy memory.  ``s`` and ``t`` are read as float32 or
float64, whichever they are (one kernel per type; if their dtypes differ
both are converted to float64 on the host, exactly); derivatives likewise,
and a single row of derivatives (``(1, 4)``) has its lambda computed once
on the host in float64 with :func:`workbench.stages.texture.lod`, the
level(s) and blend weight chosen on the host (one level: the ``level`` or
staged kernel; two: ``blend``).  Trilinear sampling of an RGBA8 texture to
uint8 output runs the staged ``trilinear_rgba8_*`` kernel (:data:`TSTAGE`
samples per work item) on an RGBA8 copy of every level (:func:`pack_u8_levels`,
one uint per texel, about 5.6 MB for a 1024^2 texture), per-sample lambda
or the host's shared lambda where it is > 0 (lambda <= 0: the staged
bilinear kernel); both staged kernels take a float32 address path where
:func:`fast32` allows it (exact there, the Numba twins' path); the trilinear
sampler uploads those levels with the
texture (one upload, whatever the output dtype, so a later uint8 call is a
cache hit), or as an upload of their own when another sampler made the entry.

A uint8 ``out`` is written as one uint per sample (a copy through an aligned temporary if ``out`` is not 4-byte aligned).  After every call :attr:`Sampler.last_timings` holds
``upload_s`` (0 on a cache hit), ``transfer_s`` (wrapping the arrays and
mapping ``out`` back) and ``kernel_s`` (enqueue to finish), and
:data:`workbench.opencl.COUNTERS` ``first_calls`` the first call's time.

Tolerance against the reference and Numba backends of the same algorithm:
:data:`workbench.stages.texture.TOLERANCE` (absolute) on float32 output,
one level on uint8 output (see ``sample.cl`` for the arithmetic).

Degenerate input: an empty batch never reaches here (the stage boundary
returns a (0, 4) array); a 1 x 1 texture, a texture without mipmaps and
zero derivatives are ordinary input (lambda = -inf magnifies).
"""

from __future__ import annotations

import math
import threading
import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from workbench import opencl as ocl
from workbench.stages.texture import Texture, lod

from ._levels import u8_level_words

_HERE = Path(__file__).resolve().parent
CL_FILE = _HERE / "sample.cl"
WRAP_CODES = {"repeat": 0, "clamp_to_edge": 1, "mirrored_repeat": 2}
_ALIGN = 64


@dataclass
class UploadCounters:
    """Texture uploads of this process (see the module docstring)."""

    uploads: int = 0
    bytes: int = 0
    seconds: float = 0.0
    hits: int = 0


UPLOADS = UploadCounters()


@dataclass
class _Entry:
    ref: Any
    device: str
    levels: tuple          # (id, shape, dtype) of every level array
    buf: Any
    info: Any
    n_levels: int
    u8: bool
    scale: np.float32
    nbytes: int = field(default=0)
    u8w: Any = None        # (words, qinfo, dinfo) buffers of an RGBA8 texture (device_texture's levels8)
    fresh: bool = True     # made by this call of device_texture (its RGBA8 levels join this upload)


_CACHE: dict[tuple[int, str], _Entry] = {}
_LOCK = threading.RLock()  # re-entrant: a weakref callback may run during an upload


def clear_cache() -> None:
    """Forget every uploaded texture (the next call uploads again)."""
    with _LOCK:
        _CACHE.clear()


def _level_keys(texture: Texture) -> tuple:
    return tuple((id(lv), lv.shape, lv.dtype.str) for lv in texture.levels)


LEVEL_FIELDS = 5  # per level in ``info``: byte offset, width, height, wrap masks of width and height


def pack_levels(texture: Texture) -> tuple[np.ndarray, np.ndarray]:
    """All levels in one byte array, each at a 64-byte-aligned offset (level 0
    at 0), and the (n_levels, 5) int64 ``info`` table: byte offset, width,
    height and the wrap masks of width and height (side - 1 for a power-of-two
    side, else -1: ``repeat`` and ``mirrored_repeat`` by a bit mask, see ``sample.cl``)."""
    offsets, pos = [], 0
    for lv in texture.levels:
        offsets.append(pos)
        pos += -(-lv.nbytes // _ALIGN) * _ALIGN
    packed = np.zeros(max(pos, 1), dtype=np.uint8)
    info = np.empty((len(texture.levels), LEVEL_FIELDS), dtype=np.int64)
    for k, (lv, off) in enumerate(zip(texture.levels, offsets)):
        a = np.ascontiguousarray(lv)
        packed[off:off + a.nbytes] = a.reshape(-1).view(np.uint8)
        h, w = a.shape[:2]
        info[k, :3] = (off, w, h)
        info[k, 3:] = [n - 1 if n & (n - 1) == 0 else -1 for n in (w, h)]
    return packed, info


def device_texture(kernels: ocl.Kernels, texture: Texture, levels8: bool = False) -> _Entry:
    """The cached device copy of ``texture`` for the device in force (uploaded on a miss);
    with ``levels8`` (the trilinear sampler) an RGBA8 texture's entry also holds the RGBA8
    levels of :func:`pack_u8_levels`, uploaded with the texture on a miss (one upload), or
    as an upload of their own when an entry made by another sampler lacks them."""
    import pyopencl as cl

    entry = _device_texture(kernels, texture, cl)
    if levels8 and entry.u8 and entry.u8w is None:
        with _LOCK:
            if entry.u8w is None:
                t0 = time.perf_counter()
                arrays = pack_u8_levels(texture)
                mf = cl.mem_flags
                entry.u8w = tuple(cl.Buffer(kernels.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a)
                                  for a in arrays)
                nb = sum(a.nbytes for a in arrays)
                entry.nbytes += nb
                if not entry.fresh:
                    UPLOADS.uploads += 1
                UPLOADS.bytes += nb
                UPLOADS.seconds += time.perf_counter() - t0
    entry.fresh = False
    return entry


def _device_texture(kernels: ocl.Kernels, texture: Texture, cl) -> _Entry:
    """The cache entry of ``texture``: a hit, or its levels packed and uploaded."""
    ctx = kernels.context
    dev_key = f"{ocl.select_device().key}|{ctx.int_ptr}"  # a buffer belongs to its context
    key = (id(texture), dev_key)
    levels = _level_keys(texture)
    with _LOCK:
        entry = _CACHE.get(key)
        if entry is not None and entry.ref() is texture and entry.levels == levels:
            UPLOADS.hits += 1
            return entry
        t0 = time.perf_counter()
        packed, info = pack_levels(texture)
        mf = cl.mem_flags
        buf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=packed)
        ibuf = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=info)
        ref = weakref.ref(texture, lambda _r, key=key: _drop(key, _r))
        entry = _Entry(ref, dev_key, levels, buf, ibuf, len(texture.levels),
                       texture.levels[0].dtype == np.uint8, np.float32(texture.scale), packed.nbytes)
        _CACHE[key] = entry
        UPLOADS.uploads += 1
        UPLOADS.bytes += packed.nbytes
        UPLOADS.seconds += time.perf_counter() - t0
        return entry


def pack_u8_levels(texture: Texture) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every level of an RGBA8 ``texture`` as RGBA8 words for the
    ``trilinear_rgba8_*`` kernels (the Numba twin's layout,
    :func:`workbench_plugins.texture._levels.u8_level_words`: levels >= 1
    rounded to the nearest level), level k's texel (u, v) at ``qinfo[k, 0] + v
    w + u``; ``qinfo`` (n_levels, 3) int64 (texel offset, width, height),
    ``dinfo`` (n_levels, 4) float64 (width, height, 1 / (2 width), 1 / (2
    height): the branch-free wrap's reciprocals)."""
    words, woff = u8_level_words(texture)
    sides = [lv.shape[:2] for lv in texture.levels]
    qinfo = np.array([(o, w, h) for o, (h, w) in zip(woff, sides)], np.int64)
    dinfo = np.array([(w, h, 1.0 / (2.0 * w), 1.0 / (2.0 * h)) for h, w in sides], np.float64)
    return words.view(np.uint32), qinfo, dinfo


def _drop(key, ref) -> None:
    with _LOCK:
        entry = _CACHE.get(key)
        if entry is not None and entry.ref is ref:
            del _CACHE[key]


def _suffix(dtype) -> str:
    return "f64" if np.dtype(dtype) == np.float64 else "f32"


#: |s w| or |t h| from which the exactly reducing build of ``sample.cl`` is used
#: (the fast kernels' 32-bit indices need |x| < 2^30; a margin for x = s w - 1/2).
EXACT_FROM = 2.0 ** 29  # EXACT_FROM_CL in sample.cl (the staged kernel's own check): keep them equal
#: Samples per work item of the staged RGBA8 bilinear kernel (``STAGE`` in sample.cl).
STAGE = 256
#: Samples per work item of the staged RGBA8-to-uint8 trilinear kernel (``TSTAGE`` in sample.cl).
TSTAGE = 128


def _nonfinite(a: np.ndarray) -> bool:
    return bool(a.size) and not (np.isfinite(a.min()) and np.isfinite(a.max()))


def _extent(c: np.ndarray) -> float:
    """max |c| (two reductions, no temporary); NaN where c holds a NaN."""
    return max(-float(c.min()), float(c.max()))


_DEVICE_FROM = 1 << 18  # samples: from here the extents are computed by the device (extents_* in sample.cl)
EXTENT_CHUNK = 1 << 16  # coordinates per work item of the extents kernel


def _extents(kernels, s: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """(max |s|, max |t|), NaN where s or t holds a NaN: for large arrays by the
    device's ``extents_*`` kernel (one pass over both arrays on every core: 4M
    float32 pairs 1.7 -> 0.6 ms on this 2-core machine, where NumPy's four
    reductions, even split over two threads, took a quarter of the bilinear
    magnify call), else :func:`_extent` of each (NumPy)."""
    P = s.shape[0]
    if P < _DEVICE_FROM or s.dtype != t.dtype or s.dtype not in (np.float32, np.float64) \
            or not (s.flags.c_contiguous and t.flags.c_contiguous):
        return _extent(s), _extent(t)
    groups = -(-P // EXTENT_CHUNK)
    bits = np.uint32 if s.dtype == np.float32 else np.uint64
    part = np.empty(2 * groups, bits)
    ctx, queue = kernels.context, kernels.queue
    pb = ocl.wrap_host(ctx, part)
    ocl.run(getattr(kernels, f"extents_{_suffix(s.dtype)}"), queue, groups,
            ocl.wrap_host(ctx, s, writable=False), ocl.wrap_host(ctx, t, writable=False), np.int64(P),
            np.int64(EXTENT_CHUNK), pb, local=1)
    ocl.sync_host(queue, pb, part)
    top = part.reshape(groups, 2).max(axis=0).view(s.dtype)  # the bits of max |s|, max |t|; a NaN above inf
    if np.isnan(top).any():
        return math.nan, math.nan
    return float(top[0]), float(top[1])


#: |s w| and |t h| below this (with float32 coordinates, power-of-two sides, repeat or clamp):
#: the staged kernels' float32 address path is exact (see ADDRESS32 in sample.cl).
FAST32_BELOW = 2.0 ** 22


def fast32_allowed(texture: Texture, s: np.ndarray, wrap, every_level: bool) -> bool:
    """Whether the staged kernels' float32 address path applies but for the
    coordinates' extents: float32 coordinates, repeat or clamp_to_edge on both
    axes, level 0's (or, with ``every_level``, every level's) sides powers of
    two (the staged bilinear kernel's own check, ``check``, tests the extents
    per block)."""
    if s.dtype != np.float32 or any(m not in ("repeat", "clamp_to_edge") for m in wrap):
        return False
    levels = texture.levels if every_level else texture.levels[:1]
    return not any(n & (n - 1) for lv in levels for n in lv.shape[:2])


def fast32(texture: Texture, s: np.ndarray, rs: float, rt: float, wrap, every_level: bool) -> bool:
    """Whether the staged kernels may take their float32 address path:
    :func:`fast32_allowed`, and max |s| w, max |t| h below
    :data:`FAST32_BELOW` (``rs``, ``rt`` the extents of s and t)."""
    return fast32_allowed(texture, s, wrap, every_level) and \
        rs * texture.width < FAST32_BELOW and rt * texture.height < FAST32_BELOW


class Sampler:
    """Driver of one sampler's kernels in ``sample.cl`` (see the module docstring)."""

    kind = "point"
    mipmapped = False
    checks_finite = True  # see sample(): the extents of s and t, and the kernels' flag for derivatives
    name = "texture/point@opencl"

    def __init__(self):
        self.kernels = ocl.Kernels(CL_FILE)
        self.exact_kernels = ocl.Kernels(CL_FILE, options=("-DEXACT_REDUCTION",))
        self._first = True
        self.last_timings: dict[str, float] = {}

    def warm(self) -> None:
        """Build (or load) the fast program now, outside any timing."""
        self.kernels._current()

    def sample(self, texture: Texture, s, t, derivs, wrap, out) -> bool:
        """Write the samples of ``texture`` at (s, t) into ``out`` (the protocol of
        :mod:`workbench.stages.texture`; inputs validated by its ``sample`` except
        finiteness, ``checks_finite``): returns True, without sampling, when s or t
        holds a NaN or an infinity (their extents, computed anyway, show it) or
        per-sample derivatives do (the trilinear RGBA8 kernel's flag, else a scan
        first), so that the boundary names the argument."""
        return self._sample(texture, s, t, derivs, wrap, out, host_extents=False)

    def _sample(self, texture: Texture, s, t, derivs, wrap, out, host_extents: bool) -> bool:
        """:meth:`sample`; ``host_extents`` False lets the staged RGBA8 bilinear
        kernel (the bilinear sampler's, and the trilinear one's where a shared
        lambda <= 0 selects level 0) check its blocks itself (BLOCK_CHECK in sample.cl: the host's pass
        over s and t was a quarter of the magnify set's call), True computes the
        extents here first (every other kernel, and the rerun of a call whose
        kernel found coordinates that need the exactly reducing build)."""
        self.kernels._current()  # build / load the program before the timing starts
        check = not host_extents and texture.levels[0].dtype == np.uint8 and s.dtype == t.dtype and (
            self.kind == "bilinear" or (self.kind == "trilinear" and derivs is not None and derivs.shape[0] == 1
                                        and not float(lod(texture, derivs)[0]) > 0))  # the staged bilinear
        if check:  # the staged kernel checks each block (finiteness, EXACT_FROM, the float32 path)
            rs = rt = math.nan  # not computed: read only where check is False
            exact = False
            k = self.kernels
        else:
            rs, rt = _extents(self.kernels, s, t)  # max |s|, max |t|; NaN shows
            if not (math.isfinite(rs) and math.isfinite(rt)):
                return True
            exact = rs * texture.width >= EXACT_FROM or rt * texture.height >= EXACT_FROM
            k = self.exact_kernels if exact else self.kernels
            k._current()
        t0 = time.perf_counter()
        before = UPLOADS.seconds
        tex = device_texture(k, texture, levels8=self.kind == "trilinear")
        u8w = tex.u8w if self.kind == "trilinear" and out.dtype == np.uint8 else None
        upload = UPLOADS.seconds - before
        t1 = time.perf_counter()
        if s.dtype != t.dtype:
            s, t = s.astype(np.float64), t.astype(np.float64)
        target = out
        if out.dtype == np.uint8 and (out.ctypes.data % 4 or not out.flags.c_contiguous):
            out = np.empty(out.shape, np.uint8)  # the kernels store one uint per sample
        c = _suffix(s.dtype)
        tn = "u8" if tex.u8 else "f32"
        on = "u8" if out.dtype == np.uint8 else "f32"
        ctx, queue = k.context, k.queue
        P = s.shape[0]
        sb, tb = ocl.wrap_host(ctx, s, writable=False), ocl.wrap_host(ctx, t, writable=False)
        ob = ocl.wrap_host(ctx, out)
        args = [sb, tb, tex.buf, tex.info, tex.scale,
                np.int32(WRAP_CODES[wrap[0]]), np.int32(WRAP_CODES[wrap[1]]), ob]
        n_items, local = P, None
        flagb = None  # the trilinear RGBA8 kernel's non-finite-derivative flag
        staged = tex.u8 and self.kind == "bilinear"
        if self.kind == "point" or (self.kind == "bilinear" and not staged):
            kernel = getattr(k, f"{self.kind}_{c}_{tn}_{on}")
        elif u8w is not None and derivs.shape[0] > 1:  # RGBA8 to uint8, per-sample lambda: staged, RGBA8 levels
            kernel = getattr(k, f"trilinear_rgba8_{c}_{_suffix(derivs.dtype)}")
            flag = np.zeros(1, np.int32)
            flagb = ocl.wrap_host(ctx, flag)
            args = [sb, tb, *u8w, *args[5:]] + [ocl.wrap_host(ctx, derivs, writable=False),
                                                np.int32(tex.n_levels), np.int32(0), np.float64(0.0), np.int64(P),
                                                np.int32(fast32(texture, s, rs, rt, wrap, every_level=True)), flagb]
            n_items, local = -(-P // TSTAGE), 1
        elif self.kind == "trilinear" and derivs.shape[0] > 1 and _nonfinite(derivs):
            return True
        elif self.kind == "trilinear" and derivs.shape[0] > 1:
            kernel = getattr(k, f"trilinear_{c}_{_suffix(derivs.dtype)}_{tn}_{on}")
            args += [ocl.wrap_host(ctx, derivs, writable=False), np.int32(tex.n_levels)]
        elif self.kind == "trilinear":  # one lambda for every sample, from lod() in float64
            lam = float(lod(texture, derivs)[0])
            last = tex.n_levels - 1
            d = math.floor(lam) if lam > 0 and lam != math.inf else 0
            if u8w is not None and lam > 0:  # RGBA8 to uint8 beyond level 0: staged, RGBA8 levels
                kernel = getattr(k, f"trilinear_rgba8_{c}_{_suffix(derivs.dtype)}")
                flag = np.zeros(1, np.int32)
                flagb = ocl.wrap_host(ctx, flag)
                args = [sb, tb, *u8w, *args[5:]] + [ocl.wrap_host(ctx, derivs, writable=False),
                                                    np.int32(tex.n_levels), np.int32(1), np.float64(lam), np.int64(P),
                                                    np.int32(fast32(texture, s, rs, rt, wrap, every_level=True)), flagb]
                n_items, local = -(-P // TSTAGE), 1
            elif lam > 0 and d < last:
                kernel = getattr(k, f"blend_{c}_{tn}_{on}")
                args += [np.int32(d), np.float32(lam - d)]
            elif tex.u8 and (not lam > 0 or last == 0):  # bilinear of the RGBA8 level 0
                staged = True
            else:
                kernel = getattr(k, f"level_{c}_{tn}_{on}")
                args.append(np.int32(last if lam > 0 else 0))
        if staged:  # the staged RGBA8 bilinear kernel: STAGE samples per work item
            kernel = getattr(k, f"bilinear_rgba8_{c}_{on}")
            f32 = fast32_allowed(texture, s, wrap, every_level=False) if check else \
                fast32(texture, s, rs, rt, wrap, every_level=False)
            flag = np.zeros(1, np.int32)
            flagb = ocl.wrap_host(ctx, flag)
            args += [np.int64(P), np.int32(f32), np.int32(check), flagb]
            n_items, local = -(-P // STAGE), 1
        t2 = time.perf_counter()
        ocl.run(kernel, queue, n_items, *args, local=local)
        t3 = time.perf_counter()
        ocl.sync_host(queue, ob, out)
        flagged = False
        if flagb is not None:
            ocl.sync_host(queue, flagb, flag)
            flagged = bool(flag[0])
            if check and flag[0] & 2 and not flag[0] & 1:  # huge coordinates: the exact build, host extents
                return self._sample(texture, s, t, derivs, wrap, target, host_extents=True)
        if out is not target:
            target[...] = out
        t4 = time.perf_counter()
        self.last_timings = {"upload_s": upload, "transfer_s": (t2 - t1) + (t4 - t3), "kernel_s": t3 - t2,
                             "total_s": t4 - t0, "exact": exact}
        if self._first:
            ocl.COUNTERS.first_calls[self.name] = t4 - t0
            self._first = False
        return flagged
