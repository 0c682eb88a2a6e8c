"""Numba kernels shared by the texture samplers: one texel fetch, one wrap,
one bilinear blend, one level-of-detail formula, used by all five
algorithms (see their reference modules for the mathematics).

Layout (struct of arrays, built once per texture and cached, see
:func:`prepare`):

* ``t32`` (h0, w0) uint32: level 0 of an RGBA8 texture viewed as one
  little-endian word per texel, so a texel is one load and a uint8 sample
  one store; a (1, 1) dummy for float textures.
* ``pyr`` float32 flat: every float32 level (levels >= 1 of an RGBA8
  texture, all levels of a float one), texel ``(u, v)`` of level ``k`` at
  ``off[k] + 4 (v lw[k] + u)``; ``lw``, ``lh`` the level sides, ``lmask``
  ``side - 1`` for power-of-two sides (else -1) so ``repeat`` is a bit mask.

Arithmetic: the coordinate transform ``x = s n - 1/2``, floor and the
integer wrap follow the reference exactly, so every backend picks the same
texels (``s = 1.0`` and ``1e7`` included).  Three paths compute them, the
fastest that applies per block of samples: float32 positions and int32
indices on power-of-two sides with repeat or clamp (:func:`_addresses32`:
``s w`` is then exact in float32, and so are the floor and the weight
for ``|s w| < 2**22``: bit-identical to the reference's float64, proof in
its docstring, tested in tests/test_texture_kernels.py); float64 with
int32 indices on other sides (:func:`_fast_addresses`); the reference's
scalar float64 formula for mirrored repeat, huge or non-finite
coordinates (:func:`_general_addresses`).  Numba widens int32 arithmetic
to int64 unless each result is cast back (``_I32(...)``), which would
halve the vector width, hence the casts.  The nearest mip level and the
anisotropic probe count N are discontinuous, so they use the reference's
float64 operations (``hypot``, ``log2``, ``ceil``) and agree with it;
trilinear, continuous in lambda, takes a per-sample lambda as ``0.5
log2(rho^2)`` (no hypot).  Weights and blends are float32 (lerp form,
which reproduces a constant texture exactly); RGBA8 texels are blended in
texel units 0..255 (the channels extracted in int32 arithmetic, so the
blend loop stays 32-bit wide) and scaled by 1/255 at the end; bilinear
RGBA8 to uint8 blends in 16-bit fixed point instead (:func:`_blend8_fixed`,
within 0.03 level of the exact blend before the final rounding).
Agreement with the float64 reference: within 1e-5 for texel values in
[-1, 1] (relative beyond), 1 level on uint8 output; point sampling is
bit-identical.

Structure: the hot kernels (bilinear RGBA8, trilinear with one lambda for
all samples, the general mipmapped kernel, trilinear to uint8) work in
blocks of 256 samples: (1) weights and texel addresses, (2) the texel
loads (gathers), (3) the blend and the store, each a simple loop that LLVM
can vectorise, with 16 lanes (:func:`_wide`); a ``prange`` over chunks of
16384 samples calls a serial chunk function (a prange body with inner
loops compiles to slower code); the bilinear RGBA8 kernel's threads take
the chunks in turn from a shared counter instead
(``workbench.render3d._kernels.fetch_add``), so a thread the host slows
down takes fewer (paired processes on a loaded host, two threads, magnify
set: 1.01-1.10x faster than the static split, the same bytes).  Bilinear RGBA8 on power-of-two sides with
repeat or clamp loads each row's texel pair in one 64-bit load from
:func:`prepare_pairs`'s padded copy (:func:`_pair_addresses32`).
Point and anisotropic sampling are one scalar loop over samples.

Trilinear's uint8 output of an RGBA8 texture (:func:`_trilinear8_chunk`)
reads every level as RGBA8 words (:func:`prepare_u8_levels`: the float32
means of levels >= 1 rounded to the nearest level, half the bytes of
float16-like copies, so fewer cache misses), takes lambda in float32 from a
vectorised series log2 (:func:`_log2_block32`), and blends the two
bilinear samples in float32: within 0.51 level of the exact value before
the final rounding, so within 1 level of the reference.

Finiteness (``checks_finite``, see workbench.stages.texture): the bilinear
RGBA8 and the trilinear uint8 kernels count non-finite coordinates and
derivatives themselves, in the passes they make anyway (a non-finite value
is read as 0, so every address stays in range), and return the count; the
other paths scan first (:func:`nonfinite`).  That saves the boundary's
separate scan: 2.5 ms per 4M coordinates, 9 ms for (4M, 4) derivatives.

Blocks index per-block slices (``s[start:start + n]``) so the loads are
contiguous (a signed ``start + k`` index made Numba emit negative-index
wraparound and LLVM a gather).

Every kernel is ``njit(cache=True, nogil=True, parallel=True)`` with a
``prange`` over samples; P = 0 never reaches them (the stage boundary).
"""

from __future__ import annotations

import math
import sys
import weakref

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from workbench.render3d._kernels import fetch_add

from workbench.stages.texture import MAX_ANISOTROPY

from ._levels import pair_words, u8_level_words

WRAP_CODES = {"repeat": 0, "clamp_to_edge": 1, "mirrored_repeat": 2}
_TWO52 = 2.0 ** 52
_ANISO_SLACK = 2.0 ** -16
_F0 = np.float32(0.0)
_HALF = np.float32(0.5)
_F255 = np.float32(255.0)


# -- code generation ------------------------------------------------------------------------------

def _add_fn_attr(attrs, text: str) -> bool:
    """Add the string attribute ``text`` to an llvmlite function's attribute set
    (llvmlite's ``add`` accepts only its list of enum attributes; the set
    prints its items as they are).  False where this llvmlite does not allow
    it: the kernel then compiles with the target's default width, slower,
    same results."""
    try:
        set.add(attrs, text)
        return True
    except TypeError:  # pragma: no cover - another llvmlite
        return False


@intrinsic
def _wide(typingctx):
    """Let LLVM vectorise the calling function with 512-bit vectors
    (the ``prefer-vector-width`` and ``min-legal-vector-width`` function
    attributes, as clang's ``-mprefer-vector-width=512``).  LLVM's tuning for
    recent Intel cores prefers 256-bit vectors even where AVX-512 exists;
    the blend and address loops of the bilinear RGBA8 kernel run 1.4x faster
    with 16 lanes (benchmarks/bench_texture.py, magnify set).  On a CPU
    without AVX-512 the attributes change nothing.  Results are the same
    bits either way (no reassociation, no contraction)."""
    def codegen(context, builder, signature, args):
        attrs = builder.function.attributes
        _add_fn_attr(attrs, '"prefer-vector-width"="512"')
        _add_fn_attr(attrs, '"min-legal-vector-width"="512"')
        return context.get_dummy_value()
    return types.none(), codegen


@intrinsic
def _load_pair(typingctx, words, i):
    """The texels ``words[i]`` and ``words[i + 1]`` of a 1-D int32 array in one
    unaligned 64-bit load (little-endian: ``words[i]`` in the low half).  No
    bounds check: the caller guarantees ``0 <= i < len(words) - 1``."""
    if not (isinstance(words, types.Array) and words.dtype == types.int32 and words.ndim == 1
            and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        arr = context.make_array(signature.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], signature.args[1], types.intp)
        ptr = builder.gep(arr.data, [idx])
        return builder.load(builder.bitcast(ptr, ir.IntType(64).as_pointer()), align=4)
    return types.int64(words, i), codegen


# -- the RGBA8 bilinear blend in 16-bit fixed point ---------------------------------------------------
#
# Per channel, values are held in units of 1/64 level (texel c as 64 c) and the weights a, b in [0, 1]
# as nw = -round(32768 a) in [-32768, 0] (int16).  One lerp is
#     lerp64(c0, c1, nw) = 64 c0 - mulhs(128 (c1 - c0), nw),   mulhs(x, y) = (x y) >> 16 (floor),
# i.e. 64 (c0 + a (c1 - c0)) rounded up to an integer; mulhs is one pmulhw on 32 lanes.  It is exact
# where a = 0, where a = 1 (mulhs(128 d, -32768) = -64 d exactly) and where c0 = c1 (d = 0), so the
# texel-pair path's clamp trick (a weight of 0 or 1 at an edge) gives the four-load path's bits.  The
# rows' lerps h0, h1 are blended by y = h0 - mulhs(2 (h1 - h0), nw_b) (exact at b = 0 and 1 too), and the
# byte is (y + 31) >> 6: floor(v + 1/2) with the two upward roundings' mean (one unit) taken back.
# Error against the exact blend: the weights' rounding (2**-16) and under one unit per lerp, at most about
# 0.03 level before the final rounding, so the uint8 output is within one level of the exact value (the
# contract's tolerance) and equals the correctly rounded byte on about 99.6% of channels.  Every step is
# an integer operation: the vector code, the scalar remainder and the OpenCL twin give the same bits.

_I8, _I16, _I32T = ir.IntType(8), ir.IntType(16), ir.IntType(32)
_V64B, _V32W, _V32D, _V8W, _V32B = (ir.VectorType(_I8, 64), ir.VectorType(_I16, 32), ir.VectorType(_I32T, 32),
                                    ir.VectorType(_I16, 8), ir.VectorType(_I8, 32))
_ROUND64 = 31  # the final rounding constant, see above


def _shuffle_mask(idx):
    return ir.Constant(ir.VectorType(_I32T, len(idx)), [ir.Constant(_I32T, int(x)) for x in idx])


# Word j of a group of 8 samples (sample j // 4, channel j % 4) from the group's 64 pair bytes: its low
# byte is byte 8 (j // 4) + j % 4 (the left texel) or that + 4 (the right), its high byte a zero (index 64,
# the shuffle's all-zero second operand).
_LEFT_WORDS = _shuffle_mask([64 if b % 2 else 8 * (b // 8) + (b // 2) % 4 for b in range(64)])
_RIGHT_WORDS = _shuffle_mask([64 if b % 2 else 8 * (b // 8) + 4 + (b // 2) % 4 for b in range(64)])
_SPREAD4 = _shuffle_mask([j // 4 for j in range(32)])  # a sample's weight to its four channel words


def _array_arg(a, dtype) -> bool:
    return isinstance(a, types.Array) and a.ndim == 1 and a.dtype == dtype


@intrinsic
def _blend8_fixed(typingctx, row0, row1, nwa, nwb, out, groups):
    """The fixed-point bilinear RGBA8 blend (see above) of ``groups`` groups
    of 8 samples as explicit vector code, 32 int16 lanes: ``row0``, ``row1``
    the texel pairs of rows j0 and j1 (uint8, 8 bytes a sample: left texel,
    right texel), ``nwa``, ``nwb`` the int16 weights, ``out`` the uint8
    output (4 bytes a sample).  LLVM IR by hand because LLVM's vectoriser
    does not narrow the scalar form to 16-bit lanes; here a group is one
    64-byte load a row, byte shuffles, ``pmulhw`` (LLVM selects it from the
    widened product's high half) and one 32-byte store: 28 instructions for
    8 samples with AVX-512BW, against 41 for the float32 lerps.  Generic IR:
    other targets get their own instructions, same bits.  No bounds checks:
    the caller guarantees 8 ``groups`` samples in each array."""
    if not (_array_arg(row0, types.uint8) and _array_arg(row1, types.uint8) and _array_arg(nwa, types.int16)
            and _array_arg(nwb, types.int16) and _array_arg(out, types.uint8)
            and isinstance(groups, types.Integer)):
        return None
    sig = types.none(row0, row1, nwa, nwb, out, groups)

    def codegen(context, builder, signature, args):
        r0, r1, wa_, wb_, o_ = (context.make_array(ty)(context, builder, v)
                                for ty, v in zip(signature.args[:5], args[:5]))
        count = context.cast(builder, args[5], signature.args[5], types.intp)

        def words(v):
            return ir.Constant(_V32W, [ir.Constant(_I16, v)] * 32)

        def mulhs(x, y):  # (x y) >> 16 on 32 int16 lanes
            p = builder.mul(builder.sext(x, _V32D), builder.sext(y, _V32D))
            return builder.trunc(builder.lshr(p, ir.Constant(_V32D, [ir.Constant(_I32T, 16)] * 32)), _V32W)

        def load(arr, index, vt):
            ptr = builder.gep(arr.data, [index])
            return builder.load(builder.bitcast(ptr, vt.as_pointer()), align=1)

        zero = ir.Constant(_V64B, None)
        with cgutils.for_range(builder, count) as loop:
            g = loop.index
            wa = builder.shuffle_vector(load(wa_, builder.mul(g, g.type(8)), _V8W), ir.Constant(_V8W, None), _SPREAD4)
            wb = builder.shuffle_vector(load(wb_, builder.mul(g, g.type(8)), _V8W), ir.Constant(_V8W, None), _SPREAD4)
            rows = []
            for r in (r0, r1):
                q = load(r, builder.mul(g, g.type(64)), _V64B)
                c0 = builder.bitcast(builder.shuffle_vector(q, zero, _LEFT_WORDS), _V32W)
                c1 = builder.bitcast(builder.shuffle_vector(q, zero, _RIGHT_WORDS), _V32W)
                rows.append(builder.sub(builder.shl(c0, words(6)), mulhs(builder.shl(builder.sub(c1, c0), words(7)), wa)))
            dh = builder.sub(rows[1], rows[0])
            y = builder.sub(rows[0], mulhs(builder.add(dh, dh), wb))
            byte = builder.trunc(builder.lshr(builder.add(y, words(_ROUND64)), words(6)), _V32B)
            ptr = builder.gep(o_.data, [builder.mul(g, g.type(32))])
            builder.store(byte, builder.bitcast(ptr, _V32B.as_pointer()), align=1)
        return context.get_dummy_value()

    return sig, codegen


# -- helpers (inlined into every kernel) ----------------------------------------------------------
@numba.njit(cache=True, nogil=True, inline="always")
def _reduce(fl, n, mode):
    """An integer-valued float64 index as an int64 that wraps alike (and whose
    successor does): clipped to [-1, n] for clamp, else reduced mod 2n beyond 2**52."""
    if mode == 1:
        if fl < -1.0:
            return np.int64(-1)
        if fl > n:
            return np.int64(n)
        return np.int64(fl)
    if fl >= _TWO52 or fl <= -_TWO52:
        fl = fl % (2.0 * n)  # the exact floating-point remainder (LLVM frem)
    return np.int64(fl)


@numba.njit(cache=True, nogil=True, inline="always")
def _wrap(i, n, mode, mask):
    """workbench.stages.texture.wrap_index for one int64 index."""
    if mode == 0:
        if mask >= 0:
            return i & mask
        return i % n
    if mode == 1:
        return min(max(i, 0), n - 1)
    a = i % (2 * n) - n
    if a < 0:
        a = -(1 + a)
    return n - 1 - a


@numba.njit(cache=True, nogil=True, inline="always")
def _linear_axis(c, n, mode, mask):
    """Bilinear along one axis: wrapped i0, i0 + 1 and the weight a (float32)."""
    x = np.float64(c) * n - 0.5
    fl = np.floor(x)
    i = _reduce(fl, n, mode)
    return _wrap(i, n, mode, mask), _wrap(i + 1, n, mode, mask), np.float32(x - fl)


@numba.njit(cache=True, nogil=True, inline="always")
def _nearest_axis(c, n, mode, mask):
    """Point sampling along one axis: the wrapped floor(c n)."""
    return _wrap(_reduce(np.floor(np.float64(c) * n), n, mode), n, mode, mask)


@numba.njit(cache=True, nogil=True, inline="always")
def _lerp2(c00, c10, c01, c11, a, b):
    top = c00 + a * (c10 - c00)
    bot = c01 + a * (c11 - c01)
    return top + b * (bot - top)


@numba.njit(cache=True, nogil=True, inline="always")
def _ch(p, k):
    return np.float32((np.int64(p) >> (8 * k)) & 255)


@numba.njit(cache=True, nogil=True, inline="always")
def _bilinear_u8(t32, i0, i1, j0, j1, a, b):
    """Bilinear blend of four RGBA8 words, in texel units (0..255)."""
    p00 = t32[j0, i0]
    p10 = t32[j0, i1]
    p01 = t32[j1, i0]
    p11 = t32[j1, i1]
    return (_lerp2(_ch(p00, 0), _ch(p10, 0), _ch(p01, 0), _ch(p11, 0), a, b),
            _lerp2(_ch(p00, 1), _ch(p10, 1), _ch(p01, 1), _ch(p11, 1), a, b),
            _lerp2(_ch(p00, 2), _ch(p10, 2), _ch(p01, 2), _ch(p11, 2), a, b),
            _lerp2(_ch(p00, 3), _ch(p10, 3), _ch(p01, 3), _ch(p11, 3), a, b))


@numba.njit(cache=True, nogil=True, inline="always")
def _bilinear_f32(pyr, o, w, i0, i1, j0, j1, a, b):
    """Bilinear blend of four float32 RGBA texels of the level at offset o, width w."""
    q00 = o + 4 * (j0 * w + i0)
    q10 = o + 4 * (j0 * w + i1)
    q01 = o + 4 * (j1 * w + i0)
    q11 = o + 4 * (j1 * w + i1)
    return (_lerp2(pyr[q00], pyr[q10], pyr[q01], pyr[q11], a, b),
            _lerp2(pyr[q00 + 1], pyr[q10 + 1], pyr[q01 + 1], pyr[q11 + 1], a, b),
            _lerp2(pyr[q00 + 2], pyr[q10 + 2], pyr[q01 + 2], pyr[q11 + 2], a, b),
            _lerp2(pyr[q00 + 3], pyr[q10 + 3], pyr[q01 + 3], pyr[q11 + 3], a, b))


@numba.njit(cache=True, nogil=True, inline="always")
def _bilinear(k, s, t, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt):
    """Bilinear sample (float32 values) of level k at (s, t)."""
    w = lw[k]
    h = lh[k]
    i0, i1, a = _linear_axis(s, w, ms, lmask[k, 0])
    j0, j1, b = _linear_axis(t, h, mt, lmask[k, 1])
    if k == 0 and is_u8:
        r, g, bb, al = _bilinear_u8(t32, i0, i1, j0, j1, a, b)
        return r * scale, g * scale, bb * scale, al * scale
    return _bilinear_f32(pyr, off[k], w, i0, i1, j0, j1, a, b)


@numba.njit(cache=True, nogil=True, inline="always")
def _trilinear(lam, s, t, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt):
    """Trilinear sample at (s, t) with level of detail lam (see trilinear.py)."""
    last = lw.shape[0] - 1
    if not lam > 0.0:
        return _bilinear(0, s, t, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt)
    d = np.floor(lam)
    if d >= last:
        return _bilinear(last, s, t, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt)
    k = np.int64(d)
    f = np.float32(lam - d)
    r0, g0, b0, a0 = _bilinear(k, s, t, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt)
    r1, g1, b1, a1 = _bilinear(k + 1, s, t, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt)
    return r0 + f * (r1 - r0), g0 + f * (g1 - g0), b0 + f * (b1 - b0), a0 + f * (a1 - a0)


@numba.njit(cache=True, nogil=True, inline="always")
def _lengths(d, r, w, h):
    """Px, Py of derivative row r in texel units (workbench.stages.texture.lod)."""
    px = math.hypot(np.float64(d[r, 0]) * w, np.float64(d[r, 1]) * h)
    py = math.hypot(np.float64(d[r, 2]) * w, np.float64(d[r, 3]) * h)
    return px, py


@numba.njit(cache=True, nogil=True, inline="always")
def _lod(d, r, w, h):
    px, py = _lengths(d, r, w, h)
    rho = max(px, py)
    if rho == 0.0:
        return -np.inf
    return math.log2(rho)


@numba.njit(cache=True, nogil=True, inline="always")
def _u8(v):
    """floor(v + 1/2) clamped to [0, 255] (v in texel units), as an int64."""
    x = np.floor(v + _HALF)
    if x < _F0:
        x = _F0
    elif x > _F255:
        x = _F255
    return np.int64(x)


@numba.njit(cache=True, nogil=True, inline="always")
def _store(p, r, g, b, a, u8out, out_f, out_u):
    """Write one sample (float32 values) to the float32 or the packed uint8 output."""
    if u8out:
        out_u[p] = np.uint32(_u8(r * _F255) | (_u8(g * _F255) << 8) | (_u8(b * _F255) << 16)
                             | (_u8(a * _F255) << 24))
    else:
        out_f[p, 0] = r
        out_f[p, 1] = g
        out_f[p, 2] = b
        out_f[p, 3] = a


#: _trilinear as a called (not inlined) function for the anisotropic probe loop: inlining it there
#: made that kernel take ~30 s to compile for ~25% speed.
_trilinear_probe = numba.njit(cache=True, nogil=True)(_trilinear.py_func)


# -- kernels -----------------------------------------------------------------------------------
@numba.njit(cache=True, nogil=True, parallel=True)
def point_kernel(s, t, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt, u8out, out_f, out_u):
    w = lw[0]
    h = lh[0]
    for p in numba.prange(s.shape[0]):
        u = _nearest_axis(s[p], w, ms, lmask[0, 0])
        v = _nearest_axis(t[p], h, mt, lmask[0, 1])
        if is_u8:
            px = t32[v, u]
            if u8out:
                out_u[p] = px  # the stored texel, exactly
            else:
                out_f[p, 0] = _ch(px, 0) * scale
                out_f[p, 1] = _ch(px, 1) * scale
                out_f[p, 2] = _ch(px, 2) * scale
                out_f[p, 3] = _ch(px, 3) * scale
        else:
            q = off[0] + 4 * (v * w + u)
            _store(p, pyr[q], pyr[q + 1], pyr[q + 2], pyr[q + 3], u8out, out_f, out_u)


_BLOCK = 256  # samples per block of the blocked kernels (fits L1 with its buffers)
_CHUNK = 16384  # samples per parallel task
_LIM = 2.0 ** 30  # |x| below this: the fast path's int32 texel index is exact


@numba.njit(cache=True, nogil=True, inline="always")
def _wrap_pair(i, n, mode):
    """int32 i, i + 1 wrapped for the fast paths: repeat on a power-of-two side
    (mode 0, by the mask n - 1) or clamp to [0, n - 1]."""
    if mode == 0:
        m = np.int32(n - 1)
        return i & m, (i + np.int32(1)) & m
    top = np.int32(n - 1)
    return min(max(i, np.int32(0)), top), min(max(i + np.int32(1), np.int32(0)), top)


@numba.njit(cache=True, nogil=True, inline="always")
def _fast_axis(x, n, mode):
    """Wrapped i0, i0 + 1 for the fast path (repeat on a power-of-two side, or
    clamp): x already limited to +-2**30, so int32 is exact."""
    return _wrap_pair(np.int32(np.floor(x)), n, mode)


_I32 = np.int32
_L32 = np.float32(2.0 ** 22)  # |s n| below this (n a power of two): float32 positions are exact


@numba.njit(cache=True, nogil=True, inline="always")
def _pair32(i, n1, mode):
    """int32 i, i + 1 wrapped on a power-of-two side (n1 = n - 1): repeat by the
    mask (mode 0) or clamp to [0, n1] (mode 1), every operation int32 (Numba
    widens int32 arithmetic to int64 unless each result is cast back, which
    halves the vector width)."""
    j = _I32(i + _I32(1))
    if mode == 0:
        return _I32(i & n1), _I32(j & n1)
    return _I32(min(max(i, _I32(0)), n1)), _I32(min(max(j, _I32(0)), n1))


@numba.njit(cache=True, nogil=True, inline="always")
def _addresses32_levels(sb, tb, Le, n, w0, h0, ms, mt, A, Bw, I):
    """Fast path of one block on power-of-two sides, repeat or clamp: the
    weights into A, Bw and the texel indices v w + u of (j0,i0), (j0,i1),
    (j1,i0), (j1,i1) into I[0..3], sample k in level ``Le[k]`` (int32) of a
    texture whose levels all have power-of-two sides, level k's sides max(w0
    >> k, 1), max(h0 >> k, 1) (the mip chain's rule, by shifts, so that the
    loop vectorises: a table look-up per sample would not; one level: ``Le``
    all zeros, w0, h0 its sides), in float32 and int32 (8 samples per AVX2
    vector).  Exact: v = s w is exact in float32 (w a power of two), and for
    |v| < 2**22 so are fl = floor(v - 1/2) (v - 1/2 is exact for |v| >= 1/2,
    and below 1/2 its rounding cannot cross an integer) and the weight
    v - (fl + 1/2), one rounding of the exact value as the reference's
    float64 ``x - floor(x)`` rounded to float32 (exact in float64 for
    |v| >= 2**-29; below, both round to 1/2).  So texels and weights are the
    reference's, bit for bit (tests/test_texture_kernels.py).  Returns False
    where a coordinate is beyond +-2**22 texels or not finite (then the block
    takes :func:`_general_addresses`).  The loop body is written out here, not
    shared through a per-sample helper: that helper stopped LLVM vectorising
    the loop."""
    bad = _I32(0)
    for k in range(n):
        lv = Le[k]
        wi = max(_I32(w0 >> lv), _I32(1))
        hi = max(_I32(h0 >> lv), _I32(1))
        x = sb[k] * np.float32(wi)
        y = tb[k] * np.float32(hi)
        xc = min(max(x, -_L32), _L32)
        yc = min(max(y, -_L32), _L32)
        bad = _I32(bad | _I32(xc != x) | _I32(yc != y))  # also true for NaN, whatever min/max made of it
        fx = np.floor(xc - _HALF)
        fy = np.floor(yc - _HALF)
        A[k] = xc - (fx + _HALF)
        Bw[k] = yc - (fy + _HALF)
        i0, i1 = _pair32(_I32(fx), _I32(wi - _I32(1)), ms)
        j0, j1 = _pair32(_I32(fy), _I32(hi - _I32(1)), mt)
        r0 = _I32(j0 * wi)
        r1 = _I32(j1 * wi)
        I[0, k] = _I32(r0 + i0)
        I[1, k] = _I32(r0 + i1)
        I[2, k] = _I32(r1 + i0)
        I[3, k] = _I32(r1 + i1)
    return bad == 0


_LEVEL0 = np.zeros(_BLOCK, np.int32)  # a block's samples all in level 0 (a constant of the kernels)


@numba.njit(cache=True, nogil=True, inline="always")
def _level_addresses32(sb, tb, Le, n, w, h, w0, h0, ms, mt, A, Bw, I):
    """One level's addresses for a block on power-of-two sides: the whole block
    in one level (``Le`` None: sides w, h) or a level per sample (sides from
    w0, h0); one loop per wrap pair repeat/repeat and clamp/clamp, so no mode
    test runs per sample."""
    if Le is None:  # (n <= _BLOCK)
        return _mode_addresses32(sb, tb, _LEVEL0, n, w, h, ms, mt, A, Bw, I)
    return _mode_addresses32(sb, tb, Le, n, w0, h0, ms, mt, A, Bw, I)


@numba.njit(cache=True, nogil=True, inline="always")
def _mode_addresses32(sb, tb, Le, n, w0, h0, ms, mt, A, Bw, I):
    if ms == 0 and mt == 0:
        return _addresses32_levels(sb, tb, Le, n, w0, h0, 0, 0, A, Bw, I)
    if ms == 1 and mt == 1:
        return _addresses32_levels(sb, tb, Le, n, w0, h0, 1, 1, A, Bw, I)
    return _addresses32_levels(sb, tb, Le, n, w0, h0, ms, mt, A, Bw, I)


@numba.njit(cache=True, nogil=True, inline="always")
def _fast_addresses(sb, tb, n, w, h, ms, mt, A, Bw, I):
    """The same for any side (repeat on a power-of-two side, or clamp) in
    float64, exactly as the reference: x = s n - 1/2 limited to +-2**30 so
    int32 is exact; False where a coordinate was beyond +-2**30 texels or not
    finite."""
    wi = np.int32(w)
    bad = 0
    for k in range(n):
        x = np.float64(sb[k]) * w - 0.5
        y = np.float64(tb[k]) * h - 0.5
        xc = min(max(x, -_LIM), _LIM)
        yc = min(max(y, -_LIM), _LIM)
        bad += (xc != x) + (yc != y) + (x - x != 0.0) + (y - y != 0.0)
        fx = np.floor(xc)
        fy = np.floor(yc)
        A[k] = np.float32(xc - fx)
        Bw[k] = np.float32(yc - fy)
        i0, i1 = _fast_axis(xc, w, ms)
        j0, j1 = _fast_axis(yc, h, mt)
        I[0, k] = j0 * wi + i0
        I[1, k] = j0 * wi + i1
        I[2, k] = j1 * wi + i0
        I[3, k] = j1 * wi + i1
    return bad == 0


@numba.njit(cache=True, nogil=True, inline="always")
def _general_addresses(sb, tb, n, w, h, ms, mt, mask_s, mask_t, A, Bw, I):
    """The same for any wrap mode and coordinate, by the reference's scalar
    float64 path; a non-finite coordinate is read as 0 (texel addresses stay in
    range) and counted: returns how many there were."""
    bad = 0
    for k in range(n):
        sk = sb[k]
        tk = tb[k]
        if not (math.isfinite(sk) and math.isfinite(tk)):
            bad += 1
            sk = sb[k] if math.isfinite(sk) else _F0
            tk = tb[k] if math.isfinite(tk) else _F0
        i0, i1, a = _linear_axis(sk, w, ms, mask_s)
        j0, j1, b = _linear_axis(tk, h, mt, mask_t)
        A[k] = a
        Bw[k] = b
        I[0, k] = np.int32(j0 * w + i0)
        I[1, k] = np.int32(j0 * w + i1)
        I[2, k] = np.int32(j1 * w + i0)
        I[3, k] = np.int32(j1 * w + i1)
    return bad


@numba.njit(cache=True, nogil=True, inline="always")
def _block_addresses(sb, tb, n, w, h, ms, mt, mask_s, mask_t, A, Bw, I):
    """Weights and the four texel addresses of one block by the fastest exact
    path that applies (float32 on power-of-two sides, float64, the general
    scalar path); returns the number of non-finite coordinates (0 normally)."""
    ok = False
    if mask_s >= 0 and mask_t >= 0 and ms <= 1 and mt <= 1:
        ok = _level_addresses32(sb, tb, None, n, w, h, w, h, ms, mt, A, Bw, I)
    if not ok and (ms == 1 or (ms == 0 and mask_s >= 0)) and (mt == 1 or (mt == 0 and mask_t >= 0)):
        ok = _fast_addresses(sb, tb, n, w, h, ms, mt, A, Bw, I)
    if ok:
        return 0
    return _general_addresses(sb, tb, n, w, h, ms, mt, mask_s, mask_t, A, Bw, I)


@numba.njit(cache=True, nogil=True, inline="always")
def _pair_addresses32(sb, tb, n, w, h, stride, ms, mt, A, Bw, I):
    """The float32 fast path of :func:`_addresses32_levels` (power-of-two
    sides, repeat or clamp, |s w| < 2**22, same positions and floors, so
    the same texels) for the texel-pair layout of :func:`prepare_pairs`:
    I[0, k], I[1, k] the index of the left texel of the pair in rows j0 and
    j1 (row stride ``stride = w + 1``), the right texel the next word.
    Repeat: the left column ``i0 & (w - 1)``, the pad column holds column 0,
    so the pair is (i0, i1) as the reference wraps them.  Clamp: the left
    column is ``clamp(i0, 0, max(w - 2, 0))`` and the weight A is set to 0
    where i0 < 0 and to 1 where i0 > w - 2, where the reference clamps both
    columns to the same edge texel: the lerp ``c0 + a (c1 - c0)`` gives that
    texel exactly with a = 0 (c0) or a = 1 (c1; small integers in float32),
    so the blend is bit-identical (tests/test_texture_kernels.py); for
    w = 1 both words are the one texel.  Returns False where a coordinate is
    beyond +-2**22 texels or not finite (the block then takes the general
    paths)."""
    bad = _I32(0)
    wf = np.float32(w)
    hf = np.float32(h)
    wm = _I32(w - 1)
    top = _I32(max(w - 2, 0))
    for k in range(n):
        x = sb[k] * wf
        y = tb[k] * hf
        xc = min(max(x, -_L32), _L32)
        yc = min(max(y, -_L32), _L32)
        bad = _I32(bad | _I32(xc != x) | _I32(yc != y))  # also true for NaN
        fx = np.floor(xc - _HALF)
        fy = np.floor(yc - _HALF)
        a = xc - (fx + _HALF)
        ix = _I32(fx)
        if ms == 0:
            base = _I32(ix & wm)
        else:
            base = _I32(min(max(ix, _I32(0)), top))
            a = _F0 if ix < _I32(0) else a
            a = _F1 if ix > top else a
        A[k] = a
        Bw[k] = yc - (fy + _HALF)
        j0, j1 = _pair32(_I32(fy), _I32(h - 1), mt)
        I[0, k] = _I32(_I32(j0 * _I32(stride)) + base)
        I[1, k] = _I32(_I32(j1 * _I32(stride)) + base)
    return bad == 0


@numba.njit(cache=True, nogil=True, inline="always")
def _pair_modes32(sb, tb, n, w, h, stride, ms, mt, A, Bw, I):
    """:func:`_pair_addresses32` with one loop per wrap pair repeat/repeat and
    clamp/clamp (no mode test per sample)."""
    if ms == 0 and mt == 0:
        return _pair_addresses32(sb, tb, n, w, h, stride, 0, 0, A, Bw, I)
    if ms == 1 and mt == 1:
        return _pair_addresses32(sb, tb, n, w, h, stride, 1, 1, A, Bw, I)
    return _pair_addresses32(sb, tb, n, w, h, stride, ms, mt, A, Bw, I)


@numba.njit(cache=True, nogil=True, inline="always")
def _lerp_pairs(Q, k, c, a, b):
    """Bilinear blend (float32, texel units, lerp form) of channel c of sample
    k's texels in a (2, 2B) int32 block: row j0's pair Q[0, 2k], Q[0, 2k + 1],
    row j1's Q[1, 2k], Q[1, 2k + 1]."""
    return _lerp2(_byte(Q[0, 2 * k], c), _byte(Q[0, 2 * k + 1], c), _byte(Q[1, 2 * k], c),
                  _byte(Q[1, 2 * k + 1], c), a, b)


@numba.njit(cache=True, nogil=True, fastmath={"contract"})
def _blend_pairs_block(Q, A, Bw, n, scale, ob_f):
    """Blend one block to float32 (phase 3 of :func:`_bilinear_u8_chunk`),
    16 lanes (:func:`_wide`): ``scale v``, v the float32 blend in texel
    units.  Each lerp ``c0 + a (c1 - c0)`` is one fused multiply-add
    (``contract``: one rounding instead of two; c0 exactly where a = 0, c1
    where a = 1); the OpenCL twin contracts the same expressions
    (``FP_CONTRACT``).  uint8 output takes :func:`_blend_fixed_block`."""
    _wide()
    for k in range(n):
        a = A[k]
        b = Bw[k]
        for c in range(4):
            ob_f[k, c] = scale * _lerp_pairs(Q, k, c, a, b)


@numba.njit(cache=True, nogil=True, inline="always")
def _mulhs(x, y):
    """(x y) >> 16 in int32, as pmulhw (the fixed-point blend above)."""
    return _I32(_I32(x * y) >> _I32(16))


@numba.njit(cache=True, nogil=True, inline="always")
def _lerp64(c0, c1, nw):
    """64 (c0 + a (c1 - c0)) rounded up, nw = -round(32768 a) (the fixed-point blend above)."""
    return _I32(_I32(c0 << _I32(6)) - _mulhs(_I32(_I32(c1 - c0) << _I32(7)), nw))


@numba.njit(cache=True, nogil=True, inline="always")
def fixed_weight(a):
    """-round(32768 a) for a float32 weight a in [0, 1]: float32 product and sum, truncated (the OpenCL
    twin's ``-(int)(a * 32768.0f + 0.5f)``)."""
    return np.int16(-_I32(a * np.float32(32768.0) + _HALF))


@numba.njit(cache=True, nogil=True)
def _blend_fixed_block(Q8, A, Bw, n, NA, NB, ob8):
    """Blend one block to uint8 in 16-bit fixed point (the section above):
    the weights to int16 (``NA``, ``NB`` scratch), groups of 8 samples by
    :func:`_blend8_fixed`, the last n mod 8 by the same arithmetic in
    scalar code.  ``Q8`` (2, 8B) uint8: row j0's texel pairs, row j1's;
    ``ob8`` the block's 4 n output bytes."""
    _wide()
    for k in range(n):
        NA[k] = fixed_weight(A[k])
        NB[k] = fixed_weight(Bw[k])
    groups = n // 8
    _blend8_fixed(Q8[0], Q8[1], NA, NB, ob8, groups)
    for k in range(8 * groups, n):
        wa, wb = _I32(NA[k]), _I32(NB[k])
        for c in range(4):
            h0 = _lerp64(_I32(Q8[0, 8 * k + c]), _I32(Q8[0, 8 * k + 4 + c]), wa)
            h1 = _lerp64(_I32(Q8[1, 8 * k + c]), _I32(Q8[1, 8 * k + 4 + c]), wa)
            y = _I32(h0 - _mulhs(_I32(_I32(h1 - h0) << _I32(1)), wb))
            ob8[4 * k + c] = np.uint8(_I32(y + _I32(_ROUND64)) >> _I32(6))


@numba.njit(cache=True, nogil=True)
def _bilinear_u8_chunk(s, t, flat, pairs, stride, w, h, ms, mt, mask_s, mask_t, scale, u8out, out_f, out_i,
                       lo, hi):
    """Bilinear RGBA8 samples lo..hi-1, in blocks: (1) coordinates, weights and
    texel addresses, (2) the texel words (gathers) into a (2, 2B) block, row
    j0's two texels then row j1's, (3) the blend and the store (uint8:
    :func:`_blend_fixed_block`, 16-bit fixed point; float32:
    :func:`_blend_pairs_block`, float32 in texel units).  Where the texel-pair layout
    applies (``stride`` > 0: power-of-two sides, repeat or clamp, see
    :func:`prepare_pairs`) a block takes :func:`_pair_addresses32` and two
    64-bit loads per sample instead of four 32-bit ones; a block it refuses
    (huge or non-finite coordinates) and every other case take
    :func:`_block_addresses` and four loads from ``flat``.  16 lanes
    (:func:`_wide`).  Blocks are indexed through slices (no negative-index
    wraparound, so the loads are contiguous).  Returns the number of
    non-finite coordinates met (they are sampled as 0)."""
    _wide()
    B = _BLOCK
    A = np.empty(B, np.float32)
    Bw = np.empty(B, np.float32)
    I = np.empty((4, B), np.int32)
    Q64 = np.empty((2, B), np.int64)
    Q = Q64.view(np.int32)
    Q8 = Q64.view(np.uint8)
    NA = np.empty(B, np.int16)
    NB = np.empty(B, np.int16)
    o8 = out_i.view(np.uint8)
    use_pairs = stride > 0 and mask_s >= 0 and mask_t >= 0 and ms <= 1 and mt <= 1
    nonfinite = 0
    for start in range(lo, hi, B):
        n = min(B, hi - start)
        sb = s[start:start + n]
        tb = t[start:start + n]
        ok = False
        if use_pairs:
            ok = _pair_modes32(sb, tb, n, w, h, stride, ms, mt, A, Bw, I)
            if ok:
                for m in range(2):
                    for k in range(n):
                        Q64[m, k] = _load_pair(pairs, I[m, k])
        if not ok:
            nonfinite += _block_addresses(sb, tb, n, w, h, ms, mt, mask_s, mask_t, A, Bw, I)
            for k in range(n):
                Q[0, 2 * k] = flat[np.uint32(I[0, k])]
                Q[0, 2 * k + 1] = flat[np.uint32(I[1, k])]
                Q[1, 2 * k] = flat[np.uint32(I[2, k])]
                Q[1, 2 * k + 1] = flat[np.uint32(I[3, k])]
        if u8out:
            _blend_fixed_block(Q8, A, Bw, n, NA, NB, o8[4 * start:4 * (start + n)])
        else:
            _blend_pairs_block(Q, A, Bw, n, scale, out_f[start:start + n])
    return nonfinite


@numba.njit(cache=True, nogil=True, parallel=True)
def bilinear_u8_kernel(s, t, flat, pairs, stride, w, h, scale, ms, mt, mask_s, mask_t, u8out, out_f, out_i,
                       workers=1):
    """The hot path: bilinear in an RGBA8 level 0 (``flat`` its int32 words,
    row-major; ``pairs``, ``stride`` its texel-pair layout from
    :func:`prepare_pairs`, or a dummy and 0), in chunks of
    :func:`_bilinear_u8_chunk` that each thread takes in turn from a shared
    counter (``workbench.render3d._kernels.fetch_add``: a thread slowed by the host takes fewer
    chunks instead of holding the others at the end, as a static split
    would); returns the number of non-finite coordinates (sampled as 0: the
    caller raises).  ``workers``: the loop's thread count
    (``numba.get_num_threads()``, which a cached kernel cannot call).  Each
    chunk's samples are computed alike whichever thread takes it, so the
    bytes do not depend on the schedule."""
    P = s.shape[0]
    nc = (P + _CHUNK - 1) // _CHUNK
    bad = np.zeros(nc, np.int64)
    nxt = np.zeros(1, np.int64)
    for _worker in numba.prange(max(1, min(workers, nc))):
        c = fetch_add(nxt, 1)
        while c < nc:
            bad[c] = _bilinear_u8_chunk(s, t, flat, pairs, stride, w, h, ms, mt, mask_s, mask_t, scale, u8out,
                                        out_f, out_i, c * _CHUNK, min(P, (c + 1) * _CHUNK))
            c = fetch_add(nxt, 1)
    return bad.sum()


@numba.njit(cache=True, nogil=True, parallel=True)
def bilinear_kernel(s, t, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt, u8out, out_f, out_u):
    for p in numba.prange(s.shape[0]):
        r, g, b, a = _bilinear(0, s[p], t[p], t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt)
        _store(p, r, g, b, a, u8out, out_f, out_u)


@numba.njit(cache=True, nogil=True, inline="always")
def _fetch4(L, i0, i1, j0, j1, t32, is_u8, scale, pyr, off, lw, V, k):
    """The four RGBA texels (j0,i0), (j0,i1), (j1,i0), (j1,i1) of level L as
    float32 values into V[4 m + c, k] (m the texel, c the channel)."""
    if L == 0 and is_u8:
        p00 = np.int64(t32[j0, i0])
        p10 = np.int64(t32[j0, i1])
        p01 = np.int64(t32[j1, i0])
        p11 = np.int64(t32[j1, i1])
        for c in range(4):
            sh = 8 * c
            V[c, k] = np.float32((p00 >> sh) & 255) * scale
            V[4 + c, k] = np.float32((p10 >> sh) & 255) * scale
            V[8 + c, k] = np.float32((p01 >> sh) & 255) * scale
            V[12 + c, k] = np.float32((p11 >> sh) & 255) * scale
    else:
        o = off[L]
        w = lw[L]
        q00 = o + 4 * (j0 * w + i0)
        q10 = o + 4 * (j0 * w + i1)
        q01 = o + 4 * (j1 * w + i0)
        q11 = o + 4 * (j1 * w + i1)
        for c in range(4):
            V[c, k] = pyr[q00 + c]
            V[4 + c, k] = pyr[q10 + c]
            V[8 + c, k] = pyr[q01 + c]
            V[12 + c, k] = pyr[q11 + c]


@numba.njit(cache=True, nogil=True, inline="always")
def _blend2(V, c, k, a, b):
    return _lerp2(V[c, k], V[4 + c, k], V[8 + c, k], V[12 + c, k], a, b)


@numba.njit(cache=True, nogil=True, inline="always")
def _blend_levels(V0, V1, k, a0, b0, a1, b1, f):
    """Trilinear's RGBA of sample k: the bilinear blends of two levels' texels
    (V0 with weights a0, b0; V1 with a1, b1) and their lerp by f."""
    r0, r1 = _blend2(V0, 0, k, a0, b0), _blend2(V1, 0, k, a1, b1)
    g0, g1 = _blend2(V0, 1, k, a0, b0), _blend2(V1, 1, k, a1, b1)
    x0, x1 = _blend2(V0, 2, k, a0, b0), _blend2(V1, 2, k, a1, b1)
    l0, l1 = _blend2(V0, 3, k, a0, b0), _blend2(V1, 3, k, a1, b1)
    return r0 + f * (r1 - r0), g0 + f * (g1 - g0), x0 + f * (x1 - x0), l0 + f * (l1 - l0)


@numba.njit(cache=True, nogil=True)
def _mip_chunk(nearest, s, t, d, lam1, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt, u8out, out_f, out_u,
               lo, hi):
    """Samples lo..hi-1 of trilinear (``nearest`` False) or nearest-level
    mipmapping, in blocks: (1) lambda and the levels, (2) the 2 x 4 texels
    (gathers), (3) the float32 blend and the store."""
    _wide()
    B = _BLOCK
    last = lw.shape[0] - 1
    one = d.shape[0] == 1
    L0 = np.empty(B, np.int64)
    L1 = np.empty(B, np.int64)
    F = np.empty(B, np.float32)
    A0 = np.empty(B, np.float32)
    B0 = np.empty(B, np.float32)
    A1 = np.empty(B, np.float32)
    B1 = np.empty(B, np.float32)
    V0 = np.zeros((16, B), np.float32)
    V1 = np.zeros((16, B), np.float32)
    for start in range(lo, hi, B):
        n = min(B, hi - start)
        for k in range(n):  # (1) levels
            if nearest:  # workbench.stages.texture.nearest_level(lod): the reference's float64 formula
                lam = lam1 if one else _lod(d, start + k, lw[0], lh[0])
                lv = 0
                if lam > 0.5:
                    lv = np.int64(min(np.ceil(lam + 0.5) - 1.0, np.float64(last)))
                L0[k] = lv
                L1[k] = lv
                F[k] = _F0
            else:
                if one:
                    lam = lam1
                else:  # lambda = log2(rho) as 0.5 log2(rho^2): trilinear is continuous in lambda
                    r = start + k
                    ux = np.float64(d[r, 0]) * lw[0]
                    vx = np.float64(d[r, 1]) * lh[0]
                    uy = np.float64(d[r, 2]) * lw[0]
                    vy = np.float64(d[r, 3]) * lh[0]
                    rho2 = max(ux * ux + vx * vx, uy * uy + vy * vy)
                    lam = 0.5 * math.log2(rho2) if rho2 > 0.0 else -np.inf
                if not lam > 0.0:
                    L0[k] = 0
                    L1[k] = 0
                    F[k] = _F0
                else:
                    dl = np.floor(lam)
                    if dl >= last:
                        L0[k] = last
                        L1[k] = last
                        F[k] = _F0
                    else:
                        L0[k] = np.int64(dl)
                        L1[k] = np.int64(dl) + 1
                        F[k] = np.float32(lam - dl)
        for k in range(n):  # (2) texels of the two levels (the second only where it has weight)
            lv = L0[k]
            i0, i1, a = _linear_axis(s[start + k], lw[lv], ms, lmask[lv, 0])
            j0, j1, b = _linear_axis(t[start + k], lh[lv], mt, lmask[lv, 1])
            A0[k] = a
            B0[k] = b
            _fetch4(lv, i0, i1, j0, j1, t32, is_u8, scale, pyr, off, lw, V0, k)
            if F[k] != _F0:
                lv = L1[k]
                i0, i1, a = _linear_axis(s[start + k], lw[lv], ms, lmask[lv, 0])
                j0, j1, b = _linear_axis(t[start + k], lh[lv], mt, lmask[lv, 1])
                A1[k] = a
                B1[k] = b
                _fetch4(lv, i0, i1, j0, j1, t32, is_u8, scale, pyr, off, lw, V1, k)
            else:
                A1[k] = A0[k]
                B1[k] = B0[k]
                for m in range(16):
                    V1[m, k] = V0[m, k]
        for k in range(n):  # (3) blend
            a0 = A0[k]
            b0 = B0[k]
            a1 = A1[k]
            b1 = B1[k]
            f = F[k]
            r, g, x, al = _blend_levels(V0, V1, k, a0, b0, a1, b1, f)
            _store(start + k, r, g, x, al, u8out, out_f, out_u)


@numba.njit(cache=True, nogil=True, parallel=True)
def mip_kernel(nearest, s, t, d, lam1, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt, u8out, out_f, out_u):
    """Trilinear or nearest-level mipmapped sampling (``nearest``), in parallel
    chunks of :func:`_mip_chunk`; ``lam1`` is lambda when ``d`` has one row."""
    P = s.shape[0]
    for c in numba.prange((P + _CHUNK - 1) // _CHUNK):
        _mip_chunk(nearest, s, t, d, lam1, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt, u8out, out_f,
                   out_u, c * _CHUNK, min(P, (c + 1) * _CHUNK))


@numba.njit(cache=True, nogil=True, inline="always")
def _level_texels(s, t, start, n, pyr, o, w, h, ms, mt, mask_s, mask_t, A, Bw, I, V):
    """One float32 level for samples start..start+n-1: weights into A, Bw,
    texel indices (v w + u) into I[0..3], and the 4 x 4 texel values into
    V[4 m + c]; the vectorisable fast path of _bilinear_u8_chunk where it
    applies, else the general scalar one."""
    ok = (ms == 1 or (ms == 0 and mask_s >= 0)) and (mt == 1 or (mt == 0 and mask_t >= 0))
    if ok:
        bad = 0
        for k in range(n):
            x = np.float64(s[start + k]) * w - 0.5
            y = np.float64(t[start + k]) * h - 0.5
            xc = min(max(x, -_LIM), _LIM)
            yc = min(max(y, -_LIM), _LIM)
            bad += (xc != x) + (yc != y)
            fx = np.floor(xc)
            fy = np.floor(yc)
            A[k] = np.float32(xc - fx)
            Bw[k] = np.float32(yc - fy)
            i0, i1 = _fast_axis(xc, w, ms)
            j0, j1 = _fast_axis(yc, h, mt)
            I[0, k] = j0 * np.int32(w) + i0
            I[1, k] = j0 * np.int32(w) + i1
            I[2, k] = j1 * np.int32(w) + i0
            I[3, k] = j1 * np.int32(w) + i1
        ok = bad == 0
    if not ok:
        for k in range(n):
            i0, i1, a = _linear_axis(s[start + k], w, ms, mask_s)
            j0, j1, b = _linear_axis(t[start + k], h, mt, mask_t)
            A[k] = a
            Bw[k] = b
            I[0, k] = np.int32(j0 * w + i0)
            I[1, k] = np.int32(j0 * w + i1)
            I[2, k] = np.int32(j1 * w + i0)
            I[3, k] = np.int32(j1 * w + i1)
    for m in range(4):
        for k in range(n):
            q = o + 4 * I[m, k]
            V[4 * m, k] = pyr[q]
            V[4 * m + 1, k] = pyr[q + 1]
            V[4 * m + 2, k] = pyr[q + 2]
            V[4 * m + 3, k] = pyr[q + 3]


@numba.njit(cache=True, nogil=True)
def _two_levels_chunk(s, t, pyr, o0, w0, h0, mk0s, mk0t, o1, w1, h1, mk1s, mk1t, f, ms, mt, u8out, out_f, out_u,
                      lo, hi):
    """Trilinear samples lo..hi-1 with one lambda for all: float32 levels at
    offsets o0, o1 blended by f (f = 0: level o0 alone), in blocks as
    _bilinear_u8_chunk: addresses, gathers, a vectorised blend."""
    _wide()
    B = _BLOCK
    A0 = np.empty(B, np.float32)
    B0 = np.empty(B, np.float32)
    A1 = np.empty(B, np.float32)
    B1 = np.empty(B, np.float32)
    I = np.empty((4, B), np.int32)
    V0 = np.empty((16, B), np.float32)
    V1 = np.empty((16, B), np.float32)
    two = f != _F0
    for start in range(lo, hi, B):
        n = min(B, hi - start)
        _level_texels(s, t, start, n, pyr, o0, w0, h0, ms, mt, mk0s, mk0t, A0, B0, I, V0)
        if two:
            _level_texels(s, t, start, n, pyr, o1, w1, h1, ms, mt, mk1s, mk1t, A1, B1, I, V1)
            for k in range(n):
                a0 = A0[k]
                b0 = B0[k]
                a1 = A1[k]
                b1 = B1[k]
                r, g, x, al = _blend_levels(V0, V1, k, a0, b0, a1, b1, f)
                _store(start + k, r, g, x, al, u8out, out_f, out_u)
        else:
            for k in range(n):
                a0 = A0[k]
                b0 = B0[k]
                _store(start + k, _blend2(V0, 0, k, a0, b0), _blend2(V0, 1, k, a0, b0), _blend2(V0, 2, k, a0, b0),
                       _blend2(V0, 3, k, a0, b0), u8out, out_f, out_u)


@numba.njit(cache=True, nogil=True, parallel=True)
def two_levels_kernel(s, t, pyr, o0, w0, h0, mk0s, mk0t, o1, w1, h1, mk1s, mk1t, f, ms, mt, u8out, out_f, out_u):
    """Trilinear with one lambda for every sample, both levels float32."""
    P = s.shape[0]
    for c in numba.prange((P + _CHUNK - 1) // _CHUNK):
        _two_levels_chunk(s, t, pyr, o0, w0, h0, mk0s, mk0t, o1, w1, h1, mk1s, mk1t, f, ms, mt, u8out, out_f,
                          out_u, c * _CHUNK, min(P, (c + 1) * _CHUNK))


_MANT32 = (1 << 23) - 1
_EXP0_32 = 127 << 23
_SQRT2_BITS = 0x3FB504F3  # float32 sqrt(2): mantissas at or above it are halved
_F1 = np.float32(1.0)
_TINY32 = np.float32(2.0 ** -126)
_C1 = np.float32(2.0 / math.log(2.0))
_C3 = np.float32(2.0 / (3.0 * math.log(2.0)))
_C5 = np.float32(2.0 / (5.0 * math.log(2.0)))
_C7 = np.float32(2.0 / (7.0 * math.log(2.0)))
_C9 = np.float32(2.0 / (9.0 * math.log(2.0)))


@numba.njit(cache=True, nogil=True, inline="always")
def _log2_block32(R, out, n):
    """out[k] = log2(R[k]) in float32 for k < n (R >= 0; 0 and subnormals give
    -inf, +inf gives +inf), vectorisable (8 samples per AVX2 vector): R = 2**e
    m from the float32 bits with m in [sqrt(1/2), sqrt(2)), log2 m = (2 / ln 2)
    atanh(z), z = (m - 1) / (m + 1) in [-0.172, 0.172], by the series to z**9
    (truncation 2.885 0.172**11 / 11 < 1e-9; float32 rounding dominates:
    |error| <= 4e-7 + 2**-23 |log2 R| over the normal range,
    tests/test_texture_kernels.py).
    Used only where the result is continuous in lambda (trilinear's level
    weight), never for a level or probe-count decision."""
    bits = R.view(np.int32)
    mb = out.view(np.int32)
    for k in range(n):
        b = bits[k]
        up = _I32(_I32(b & _I32(_MANT32)) >= _I32(_SQRT2_BITS & _MANT32))  # m >= sqrt 2: use m / 2, e + 1
        mb[k] = _I32(_I32(b & _I32(_MANT32)) | _I32(_EXP0_32 - (up << _I32(23))))
    special = _I32(0)
    for k in range(n):
        b = bits[k]
        up = _I32(_I32(b & _I32(_MANT32)) >= _I32(_SQRT2_BITS & _MANT32))
        ex = _I32(b >> _I32(23))
        special = _I32(special | _I32(ex == _I32(0)) | _I32(ex >= _I32(255)))  # zero, subnormal, inf (R >= 0)
        e = np.float32(_I32(ex - _I32(127) + up))
        m = out[k]
        z = (m - _F1) / (m + _F1)
        z2 = z * z
        out[k] = e + z * (_C1 + z2 * (_C3 + z2 * (_C5 + z2 * (_C7 + z2 * _C9))))
    if special:
        for k in range(n):
            r = R[k]
            if not (r >= _TINY32 and r < np.inf):
                out[k] = np.float32(-np.inf) if not r > _F0 or r < _TINY32 else r  # 0, subnormal: -inf; inf: inf


@numba.njit(cache=True, nogil=True, inline="always")
def _byte(p, c):
    """Channel c (0..3, little-endian RGBA) of the int32 texel word p as float32,
    every step int32 (cast back: Numba widens int32 arithmetic to int64, and a
    uint8 view of the words made LLVM pack and unpack bytes; both measured
    slower)."""
    sh = _I32(8 * c)
    return np.float32(_I32(_I32(p >> sh) & _I32(255)))


@numba.njit(cache=True, nogil=True, inline="always")
def _lerp_words(Q, k, c, a, b):
    """Bilinear blend (float32, texel units, lerp form) of channel c of the four
    RGBA8 words Q[0..3, k] of a (4, B) int32 block."""
    return _lerp2(_byte(Q[0, k], c), _byte(Q[1, k], c), _byte(Q[2, k], c), _byte(Q[3, k], c), a, b)


@numba.njit(cache=True, nogil=True)
def _trilinear8_chunk(s, t, d, lam1, words, woff, lw, lh, lmask, ms, mt, out_i, lo, hi):
    """Trilinear samples lo..hi-1 of an RGBA8 texture to uint8 output, every
    level as RGBA8 words (:func:`prepare_u8_levels`: level 0 itself, the
    others their float32 means rounded to the nearest level), in blocks:
    (1) lambda = 0.5 log2(rho^2) in float32 (:func:`_log2_block32`), the two
    levels and the level weight f = frac(lambda); (2) per level the weights
    and the four texel addresses (float32 on power-of-two sides, exactly the
    reference's texels and weights, :func:`_addresses32`; else the
    reference's scalar float64 path) and the four words (gathers); (3) two
    float32 bilinear blends of the bytes, their lerp by f, rounded once.
    Error bound against the reference (exact float32 means): the rounded
    levels are within 1/2 level, lambda's float32 error moves f by < 1e-6:
    under 0.51 level before the final rounding, so within 1 level after it.
    Returns the number of samples with a non-finite coordinate or
    derivative (sampled as coordinate 0 and level 0: the caller raises)."""
    _wide()
    B = _BLOCK
    last = lw.shape[0] - 1
    one = d.shape[0] == 1
    pow2 = ms <= 1 and mt <= 1  # every level a power of two a side, repeat or clamp: the float32 addresses
    for lv in range(last + 1):
        pow2 = pow2 and lmask[lv, 0] >= 0 and lmask[lv, 1] >= 0
    w0i = _I32(lw[0])
    h0i = _I32(lh[0])
    wf0 = np.float32(lw[0])
    hf0 = np.float32(lh[0])
    L0 = np.empty(B, np.int32)
    L1 = np.empty(B, np.int32)
    F = np.empty(B, np.float32)
    R = np.empty(B, np.float32)
    Rm = np.empty(B, np.float32)
    A0 = np.empty(B, np.float32)
    B0 = np.empty(B, np.float32)
    A1 = np.empty(B, np.float32)
    B1 = np.empty(B, np.float32)
    I0 = np.empty((4, B), np.int32)
    I1 = np.empty((4, B), np.int32)
    Q0 = np.empty((4, B), np.int32)
    Q1 = np.empty((4, B), np.int32)
    nonfinite = 0
    for start in range(lo, hi, B):
        n = min(B, hi - start)
        sb = s[start:start + n]
        tb = t[start:start + n]
        if not one:  # (1) lambda = log2(rho) = 0.5 log2(rho^2), float32 and vectorised
            db = d[start:start + n]
            nf = _I32(0)
            for k in range(n):
                ux = np.float32(db[k, 0]) * wf0
                vx = np.float32(db[k, 1]) * hf0
                uy = np.float32(db[k, 2]) * wf0
                vy = np.float32(db[k, 3]) * hf0
                r0 = ux * ux + vx * vx
                r1 = uy * uy + vy * vy
                R[k] = r0 if r0 > r1 else r1
                Rm[k] = r0 + r1  # NaN or an infinity in the row makes it so (or an overflow: rechecked below)
            for k in range(n):  # a separate reduction loop: inside the one above it stopped its vectorisation
                nf = _I32(nf | _I32(Rm[k] - Rm[k] != _F0))
            if nf:
                for k in range(n):
                    if not (math.isfinite(db[k, 0]) and math.isfinite(db[k, 1]) and math.isfinite(db[k, 2])
                            and math.isfinite(db[k, 3])):
                        nonfinite += 1
                        R[k] = _F1  # lambda 0: level 0, a valid level
            _log2_block32(R, Rm, n)
        for k in range(n):  # the levels
            lam = np.float32(lam1) if one else _HALF * Rm[k]
            if not lam > _F0:
                L0[k] = 0
                L1[k] = 0
                F[k] = _F0
            else:
                dl = np.floor(lam)
                if dl >= last:
                    L0[k] = last
                    L1[k] = last
                    F[k] = _F0
                else:
                    L0[k] = _I32(dl)
                    L1[k] = _I32(_I32(dl) + _I32(1))
                    F[k] = lam - dl
        fast = pow2
        for e in range(2 if pow2 else 0):  # (2) addresses: float32, exact, vectorised
            Ae = A0 if e == 0 else A1
            Be = B0 if e == 0 else B1
            Ie = I0 if e == 0 else I1
            if one:
                lv = L0[0] if e == 0 else L1[0]
                fast = fast and _level_addresses32(sb, tb, None, n, lw[lv], lh[lv], w0i, h0i, ms, mt, Ae, Be, Ie)
            else:
                fast = fast and _level_addresses32(sb, tb, L0 if e == 0 else L1, n, 1, 1, w0i, h0i, ms, mt,
                                                   Ae, Be, Ie)
        for k in range(0 if fast else n):  # the general path: the reference's float64 scalar formula
            sk = sb[k]
            tk = tb[k]
            if not (math.isfinite(sk) and math.isfinite(tk)):  # read as 0 (addresses stay in range), counted
                nonfinite += 1
                sk = sb[k] if math.isfinite(sk) else _F0
                tk = tb[k] if math.isfinite(tk) else _F0
            for e in range(2):
                lv = L0[k] if e == 0 else L1[k]
                w = lw[lv]
                i0, i1, a = _linear_axis(sk, w, ms, lmask[lv, 0])
                j0, j1, b = _linear_axis(tk, lh[lv], mt, lmask[lv, 1])
                Ae = A0 if e == 0 else A1
                Be = B0 if e == 0 else B1
                Ie = I0 if e == 0 else I1
                Ae[k] = a
                Be[k] = b
                Ie[0, k] = np.int32(j0 * w + i0)
                Ie[1, k] = np.int32(j0 * w + i1)
                Ie[2, k] = np.int32(j1 * w + i0)
                Ie[3, k] = np.int32(j1 * w + i1)
        for e in range(2):  # the texel words (gathers)
            Ie = I0 if e == 0 else I1
            Qe = Q0 if e == 0 else Q1
            Le = L0 if e == 0 else L1
            if one:
                o = woff[Le[0]]
                for m in range(4):
                    for k in range(n):
                        Qe[m, k] = words[np.uint32(o + Ie[m, k])]
            else:
                for k in range(n):
                    o = woff[Le[k]]
                    Qe[0, k] = words[np.uint32(o + Ie[0, k])]
                    Qe[1, k] = words[np.uint32(o + Ie[1, k])]
                    Qe[2, k] = words[np.uint32(o + Ie[2, k])]
                    Qe[3, k] = words[np.uint32(o + Ie[3, k])]
        ob = out_i[start:start + n]
        for k in range(n):  # (3) two bilinear blends and their lerp, rounded once
            a0 = A0[k]
            b0 = B0[k]
            a1 = A1[k]
            b1 = B1[k]
            f = F[k]
            o = _I32(0)
            for c in range(4):
                v0 = _lerp_words(Q0, k, c, a0, b0)
                v = v0 + f * (_lerp_words(Q1, k, c, a1, b1) - v0)
                o = _I32(o | _I32(_I32(v + _HALF) << _I32(8 * c)))  # v in [0, 255]: floor(v + 1/2)
            ob[k] = o
    return nonfinite


@numba.njit(cache=True, nogil=True, parallel=True)
def trilinear8_kernel(s, t, d, lam1, words, woff, lw, lh, lmask, ms, mt, out_i):
    """Trilinear of an RGBA8 texture to uint8 output (:func:`_trilinear8_chunk`),
    in parallel chunks; ``lam1`` is lambda when ``d`` has one row.  Returns
    the number of samples with a non-finite input (the caller raises)."""
    P = s.shape[0]
    nc = (P + _CHUNK - 1) // _CHUNK
    bad = np.zeros(nc, np.int64)
    for c in numba.prange(nc):
        bad[c] = _trilinear8_chunk(s, t, d, lam1, words, woff, lw, lh, lmask, ms, mt, out_i, c * _CHUNK,
                                   min(P, (c + 1) * _CHUNK))
    return bad.sum()


@numba.njit(cache=True, nogil=True, parallel=True)
def anisotropic_kernel(s, t, d, t32, is_u8, scale, pyr, off, lw, lh, lmask, ms, mt, u8out, out_f, out_u):
    one = d.shape[0] == 1
    w = lw[0]
    h = lh[0]
    for p in numba.prange(s.shape[0]):
        r = 0 if one else np.int64(p)
        px, py = _lengths(d, r, w, h)
        pmax = max(px, py)
        pmin = min(px, py)
        ratio = pmax / max(pmin, 1.0)  # anisotropic.py: the minor axis counts as >= 1 texel
        if ratio < MAX_ANISOTROPY:
            n = np.int64(max(1.0, np.ceil(ratio - _ANISO_SLACK)))
        else:
            n = np.int64(MAX_ANISOTROPY)
        lam = math.log2(pmax / n) if pmax > 0.0 else -np.inf
        if px >= py:
            ds = np.float64(d[r, 0])
            dt = np.float64(d[r, 1])
        else:
            ds = np.float64(d[r, 2])
            dt = np.float64(d[r, 3])
        sp = np.float64(s[p])
        tp = np.float64(t[p])
        ar = _F0
        ag = _F0
        ab = _F0
        aa = _F0
        for i in range(n):
            c = (i + 0.5) / n - 0.5
            r1, g1, b1, a1 = _trilinear_probe(lam, sp + c * ds, tp + c * dt, t32, is_u8, scale, pyr, off, lw, lh,
                                        lmask, ms, mt)
            ar += r1
            ag += g1
            ab += b1
            aa += a1
        inv = np.float32(n)
        _store(p, ar / inv, ag / inv, ab / inv, aa / inv, u8out, out_f, out_u)


# -- Python side ---------------------------------------------------------------------------------
_LITTLE = sys.byteorder == "little"
_CACHE: dict = {}


def _mask(n: int) -> int:
    return n - 1 if n & (n - 1) == 0 else -1


def prepare(texture):
    """The kernel layout of ``texture`` (see the module docstring), cached per
    Texture object for its lifetime: ``(t32, is_u8, scale, pyr, off, lw, lh, lmask)``."""
    key = id(texture)
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is texture:
        return hit[1]
    levels = texture.levels
    is_u8 = levels[0].dtype == np.uint8 and _LITTLE
    if is_u8:
        t32 = np.ascontiguousarray(levels[0]).view(np.uint32).reshape(levels[0].shape[:2])
        flo = [np.zeros((0,), np.float32)] + [np.ascontiguousarray(lv, np.float32).ravel() for lv in levels[1:]]
    else:
        t32 = np.zeros((1, 1), np.uint32)
        flo = [np.ascontiguousarray(texture.level_f32(k), np.float32).ravel() for k in range(len(levels))]
    off = np.zeros(len(levels), np.int64)
    off[1:] = np.cumsum([f.size for f in flo])[:-1]
    pyr = np.concatenate(flo) if sum(f.size for f in flo) else np.zeros(4, np.float32)
    lw = np.array([lv.shape[1] for lv in levels], np.int64)
    lh = np.array([lv.shape[0] for lv in levels], np.int64)
    lmask = np.array([[_mask(int(a)), _mask(int(b))] for a, b in zip(lw, lh)], np.int64)
    data = (t32, bool(is_u8), np.float32(texture.scale), pyr, off, lw, lh, lmask)
    _CACHE[key] = (weakref.ref(texture, lambda _r, k=key: _CACHE.pop(k, None)), data)
    return data


_U8L: dict = {}


def prepare_u8_levels(texture):
    """Every level of an RGBA8 ``texture`` as RGBA8 words
    (:func:`workbench_plugins.texture._levels.u8_level_words`: levels >= 1
    rounded to the nearest level), cached per Texture like :func:`prepare`.
    Returns ``(words, woff)``; None for a float texture or a big-endian
    machine."""
    if texture.levels[0].dtype != np.uint8 or not _LITTLE:
        return None
    key = id(texture)
    hit = _U8L.get(key)
    if hit is not None and hit[0]() is texture:
        return hit[1]
    data = u8_level_words(texture)
    _U8L[key] = (weakref.ref(texture, lambda _r, k=key: _U8L.pop(k, None)), data)
    return data


_PAIRS: dict = {}
_NO_PAIRS = np.zeros(2, np.int32)


def prepare_pairs(texture):
    """Level 0 of an RGBA8 ``texture`` with power-of-two sides as texel pairs
    (:func:`workbench_plugins.texture._levels.pair_words`): ``(words,
    stride)``, cached per Texture like :func:`prepare`; the bilinear kernel
    loads a row's two texels at once from it (:func:`_pair_addresses32`).
    ``(dummy, 0)`` where the layout does not apply (a float texture, sides
    not powers of two, more than 2**31 words, a big-endian machine): the
    kernels then take the four-load path."""
    key = id(texture)
    hit = _PAIRS.get(key)
    if hit is not None and hit[0]() is texture:
        return hit[1]
    data = pair_words(texture) or (_NO_PAIRS, 0)
    _PAIRS[key] = (weakref.ref(texture, lambda _r, k=key: _PAIRS.pop(k, None)), data)
    return data


def bilinear_u8(texture, lay, s, t, wrap, outs) -> int:
    """Bilinear samples of an RGBA8 ``texture`` by :func:`bilinear_u8_kernel`
    (level 0; its texel-pair layout where it applies): the number of
    non-finite coordinates met (0 normally)."""
    t32, _, scale, _, _, lw, lh, lmask = lay
    pairs, stride = prepare_pairs(texture)
    u8out, out_f, out_u = outs
    return int(bilinear_u8_kernel(s, t, t32.view(np.int32).reshape(-1), pairs, stride, int(lw[0]), int(lh[0]),
                                  scale, wrap[0], wrap[1], lmask[0, 0], lmask[0, 1], u8out, out_f,
                                  out_u.view(np.int32), numba.get_num_threads()))


def outputs(out):
    """``(u8out, out_f, out_u)``: the output array as the kernels take it."""
    if out.dtype == np.uint8:
        return True, np.zeros((1, 4), np.float32), out.view(np.uint32).reshape(out.shape[0])
    return False, out, np.zeros(1, np.uint32)


def modes(wrap):
    return WRAP_CODES[wrap[0]], WRAP_CODES[wrap[1]]


def nonfinite(*arrays) -> bool:
    """True when one of ``arrays`` (None skipped) holds a NaN or an infinity:
    the scan that the paths whose kernels do not check for themselves run
    first (a min and a max per array, as the stage boundary's)."""
    return any(a is not None and a.size and not (np.isfinite(a.min()) and np.isfinite(a.max())) for a in arrays)


class NumbaSampler:
    """Base of the Numba backends: ``sample`` prepares the layout and calls
    :meth:`run`, which returns True when it met a value that may be
    non-finite (``checks_finite``: the stage boundary skips its scan and
    names the argument only then, see workbench.stages.texture).  A path
    whose kernel does not check calls :func:`nonfinite` first and, on True,
    returns without sampling."""

    mipmapped = False
    checks_finite = True

    def sample(self, texture, s, t, derivs, wrap, out) -> bool:
        """Fill ``out`` (P >= 1, 4) from validated input (the stage boundary)."""
        if out.dtype == np.uint8 and not out.flags.c_contiguous:
            raise ValueError("out must be C-contiguous")
        return bool(self.run(texture, prepare(texture), s, t, derivs, modes(wrap), outputs(out)))

    def run(self, texture, lay, s, t, derivs, wrap, outs) -> bool:  # pragma: no cover - overridden
        raise NotImplementedError
