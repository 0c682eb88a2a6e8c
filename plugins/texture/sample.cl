/* Texture sampling, OpenCL backend: point, bilinear and trilinear
 * (Angel & Shreiner 7.4-7.5; OpenGL 4.6 8.14-8.15).  The math of
 * workbench/stages/texture.py, restated per sample:
 *
 *   point      texel (floor(s w), floor(t h)) of level 0, wrapped;
 *   bilinear   x = s w - 1/2, i0 = floor(x), a = frac(x) (likewise y, j0, b),
 *              texels i0, i0 + 1 x j0, j0 + 1 (each wrapped) weighted
 *              (1 - a)(1 - b), a (1 - b), (1 - a) b, a b (as two lerps, below);
 *   trilinear  lambda = log2(max(|d(u,v)/dx|, |d(u,v)/dy|)) in level-0 texel
 *              units; lambda <= 0 (or -inf): bilinear on level 0; else
 *              bilinear on levels d = floor(lambda) and d + 1 (both clamped to
 *              the last level) blended by f = frac(lambda).
 *
 * Arithmetic (the parity rules; the host module is _opencl.py):
 *   - Coordinates are read as float or double (one kernel each) and the
 *     texel coordinate s w is formed in double, where it is exact for float
 *     input (24-bit mantissa x a side below 2^29), so the chosen texel is
 *     decided exactly; index and fraction come from the same double.
 *   - Weights a, b, f and the blends are float32 in the Numba twins' lerp
 *     form, p + a (q - p) (which gives a constant texture back exactly);
 *     RGBA8 texels are blended in texel units 0..255 and scaled by
 *     float32(1/255) afterwards, or (bilinear) rounded to the uint8 output
 *     directly, floor(v + 1/2) clamped; an RGBA8 texel point-sampled to
 *     uint8 is copied.  So the outputs are bit-identical to the Numba twins'
 *     wherever lambda is (a shared derivative row: lambda from the host).
 *   - Texel indices: floor by truncation corrected for negative values, in
 *     32-bit integers, wrapped as the Numba twin does (a bit mask for
 *     power-of-two sides, else a remainder; one branch on the mode, the same
 *     for every work item); the staged RGBA8 kernel wraps without branches
 *     (i mod 2n from a double reciprocal, corrected) so its loops vectorise.
 *   - Measured on PoCL 3.0 (CPU): floor(), clamp(), fmax() and hypot() on
 *     double are library calls (a floor() in the uint8 rounding made the
 *     bilinear kernel 5x slower, hypot() was 80 % of the per-sample-lambda
 *     trilinear kernel), helpers not forced inline stayed calls (2x), and
 *     PoCL's vectoriser across work items gives up on float4 / struct code
 *     (the SLP pass packs the channels first); hence selects, truncation,
 *     INLINE, and the staged RGBA8 kernel.
 *   - Coordinates with |s w| >= 2^30 (s = 1e7 on a 1024 texture, 1e300):
 *     the host sees them (min / max of s and t) and uses this source built
 *     with -DEXACT_REDUCTION, where x is first replaced, exactly, by
 *     fmod(floor(x), 2n) + frac(x) (repeat, mirror: same texels, same
 *     weight) or a value beyond the edge (clamp_to_edge), so every finite
 *     coordinate is valid.
 *   - FP_CONTRACT OFF: no fused multiply-add, so products and sums round as
 *     NumPy's and Numba's; no fast-math build options.  One exception, as
 *     its Numba twin: the staged bilinear kernel's lerps (lerp1c) are one
 *     fused multiply-add each.
 *
 * Storage: one byte buffer per texture holds every level (the host's cache,
 * uploaded once): level 0 RGBA8 (one little-endian uint per texel) or float
 * RGBA, levels k > 0 float RGBA; `info` holds per level LEVEL_FIELDS longs:
 * byte offset, width, height, and the wrap masks (side - 1 for a power-of-two
 * side, else -1) of width and height.  Level 0 is at offset 0.  Samples are float RGBA; the uint8
 * output is floor(255 x + 1/2) clamped to [0, 255], packed as one uint
 * (little-endian: R in the low byte, so the bytes are R, G, B, A).
 *
 * Kernels (one work item per sample, except the staged one):
 *   point_<C>_<T>_<O>      C coordinates f32|f64, T level-0 texels u8|f32,
 *   bilinear_<C>_<T>_<O>   O output f32|u8;
 *   bilinear_rgba8_<C>_<O> the staged hot path for RGBA8 level 0 (STAGE
 *                          samples per work item, work-groups of one): the
 *                          bilinear sampler, and the trilinear one where a
 *                          shared lambda selects level 0;
 *   level_<C>_<T>_<O>      bilinear of one level `k0` through float values (the
 *                          trilinear sampler's single-level case: a shared lambda
 *                          <= 0 or at / beyond the last level);
 *   blend_<C>_<T>_<O>      levels k0, k0 + 1 blended by a shared f;
 *   trilinear_<C>_<D>_<T>_<O>  per-sample lambda from derivatives of type D,
 *                          always two bilinear samples (k1 = k0, f = 0 for the
 *                          single-level cases: lo + 0 (hi - lo) is lo exactly);
 *   trilinear_rgba8_<C>_<D>  the staged hot path of an RGBA8 texture to uint8
 *                          output (TSTAGE samples per work item, work-groups of
 *                          one) on the host's RGBA8 copy of every level:
 *                          per-sample lambda, or the host's shared lambda > 0.
 * Wrap modes: 0 repeat, 1 clamp_to_edge, 2 mirrored_repeat. */

#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

#ifndef __ENDIAN_LITTLE__
#error "RGBA8 texels are read as little-endian words"
#endif

/* Every helper is forced inline: PoCL left the larger ones (the bilinear
 * blend) as calls, which measured 2x slower. */
#define INLINE inline __attribute__((always_inline))
#define WRAP_REPEAT 0
#define WRAP_CLAMP 1
#define WRAP_MIRROR 2
#define LEVEL_FIELDS 5

typedef float4 rgba;

/* floor(x) for |x| < 2^30, by truncation corrected for negative values. */
INLINE int ifloor(double x)
{
    const int i = (int)x;
    return i - ((double)i > x ? 1 : 0);
}

/* x replaced by a value with the same wrapped texels and the same fraction,
 * |x| < 2^30 (see the header); the identity unless built with EXACT_REDUCTION. */
INLINE double reduce_coord(double x, int n, int mode)
{
#ifdef EXACT_REDUCTION
    if (fabs(x) >= 0x1p30) {
        if (mode == WRAP_CLAMP) return x < 0.0 ? -2.5 : (double)n + 1.5;
        const double fl = floor(x);
        return fmod(fl, 2.0 * (double)n) + (x - fl);   /* both exact: see the header */
    }
#endif
    return x;
}

/* Texel index i wrapped into [0, n) (OpenGL 4.6 table 8.20; workbench.stages.texture.wrap_index),
 * as the Numba twin's _wrap: `mask` = n - 1 for a power-of-two side (repeat and mirror by a bit
 * mask), else -1 (a remainder); the mode is the same for every work item (a predictable branch). */
INLINE int wrap_index(int i, int n, int mode, int mask)
{
    if (mode == WRAP_REPEAT) {
        if (mask >= 0) return i & mask;
        const int r = i % n;
        return r < 0 ? r + n : r;
    }
    if (mode == WRAP_CLAMP) return i < 0 ? 0 : (i > n - 1 ? n - 1 : i);
    int m2;                                                  /* i mod 2n */
    if (mask >= 0) {
        m2 = i & (2 * mask + 1);
    } else {
        m2 = i % (2 * n);
        m2 = m2 < 0 ? m2 + 2 * n : m2;
    }
    return m2 >= n ? 2 * n - 1 - m2 : m2;                    /* (n - 1) - mirror((i mod 2n) - n) */
}

INLINE rgba texel_u8(__global const uint *restrict tex32, long idx)
{
    return convert_float4(as_uchar4(tex32[idx]));
}

INLINE rgba texel_f32(__global const float *restrict f, long idx) { return vload4(idx, f); }

INLINE rgba texel(__global const uchar *restrict buf, long off, long idx, int u8_level)
{
    return u8_level ? texel_u8((__global const uint *)buf, idx)
                    : texel_f32((__global const float *)(buf + off), idx);
}

INLINE rgba lerp(rgba p, rgba q, float a) { return p + a * (q - p); }

INLINE rgba scaled(rgba c, float k) { return c * k; }

/* Bilinear blend of level lvl in stored units (texel units 0..255 for an RGBA8
 * level, values for a float one), the Numba twin's lerp form:
 * top = T00 + a (T10 - T00), bottom = T01 + a (T11 - T01), top + b (bottom - top). */
INLINE rgba bilinear_raw(__global const uchar *restrict buf, __global const long *restrict info, int lvl,
                         int u8_level, double s, double t, int ws, int wt)
{
    __global const long *L = info + LEVEL_FIELDS * lvl;
    const long off = L[0];
    const int w = (int)L[1], h = (int)L[2];
    const int mw = (int)L[3], mh = (int)L[4];
    const double x = reduce_coord(s * (double)w - 0.5, w, ws);
    const double y = reduce_coord(t * (double)h - 0.5, h, wt);
    const int i = ifloor(x), j = ifloor(y);
    const float a = (float)(x - (double)i), b = (float)(y - (double)j);
    const long i0 = wrap_index(i, w, ws, mw), i1 = wrap_index(i + 1, w, ws, mw);
    const long r0 = (long)wrap_index(j, h, wt, mh) * w, r1 = (long)wrap_index(j + 1, h, wt, mh) * w;
    const rgba top = lerp(texel(buf, off, r0 + i0, u8_level), texel(buf, off, r0 + i1, u8_level), a);
    const rgba bot = lerp(texel(buf, off, r1 + i0, u8_level), texel(buf, off, r1 + i1, u8_level), a);
    return lerp(top, bot, b);
}

/* Bilinear sample of level lvl as float values (RGBA8 blended in texel units, then scaled). */
INLINE rgba bilinear_value(__global const uchar *restrict buf, __global const long *restrict info, int lvl,
                           int u8_level, float scale, double s, double t, int ws, int wt)
{
    if (u8_level) return scaled(bilinear_raw(buf, info, lvl, 1, s, t, ws, wt), scale);  /* two specialised copies */
    return bilinear_raw(buf, info, lvl, 0, s, t, ws, wt);
}

/* The wrapped level-0 texel index of point sampling: floor(s w), floor(t h). */
INLINE long point_index(__global const long *restrict info, double s, double t, int ws, int wt)
{
    const int w = (int)info[1], h = (int)info[2];
    const int u = wrap_index(ifloor(reduce_coord(s * (double)w, w, ws)), w, ws, (int)info[3]);
    const int v = wrap_index(ifloor(reduce_coord(t * (double)h, h, wt)), h, wt, (int)info[4]);
    return (long)v * w + u;
}

/* lambda from one row of derivatives (ds/dx, dt/dx, ds/dy, dt/dy) in double:
 * workbench.stages.texture.lod's log2(max(|d(u,v)/dx|, |d(u,v)/dy|)) taken as
 * 1/2 log2 of the larger squared length (rho = 0 gives -inf).  PoCL's double
 * hypot() is a slow library routine (8 M calls took 0.4 s, the whole kernel's
 * time); the squares differ from hypot's lengths by an ulp of lambda (moving the
 * continuous blend by about 1e-16), and where they overflow (|d u| > 1e154) or
 * underflow lambda is beyond every level either way. */
INLINE double lod_row(double dsdx, double dtdx, double dsdy, double dtdy, double w, double h)
{
    const double ux = dsdx * w, vx = dtdx * h, uy = dsdy * w, vy = dtdy * h;
    const double rx2 = ux * ux + vx * vx, ry2 = uy * uy + vy * vy;
    const double r2 = rx2 > ry2 ? rx2 : ry2;
    return r2 == 0.0 ? -INFINITY : 0.5 * log2(r2);
}

/* floor(v + 1/2) clamped to [0, 255], v in texel units (the Numba twin's _u8):
 * clamped first, then truncated (= floor for values >= 0), with selects: PoCL's
 * floor() and clamp() builtins are library calls (5x slower here); packed little-endian. */
INLINE uint pack_u8(rgba v)
{
    float4 x = v + 0.5f;
    x = x < 255.0f ? x : 255.0f;
    x = x > 0.0f ? x : 0.0f;
    return as_uint(convert_uchar4(x));
}

/* Store a float sample: as it is, or its uint8 output floor(255 x + 1/2) clamped. */
INLINE void store_f32(__global float *restrict out, long p, rgba v) { vstore4(v, p, out); }

INLINE void store_u8(__global uint *restrict out, long p, rgba v) { out[p] = pack_u8(scaled(v, 255.0f)); }

#define OUT_f32 float
#define OUT_u8 uint
#define U8_u8 1
#define U8_f32 0
#define TEXARGS __global const uchar *restrict buf, __global const long *restrict info

/* point: the texel containing (s, t); an RGBA8 texel is copied to a uint8 output exactly. */
#define POINT_KERNEL(CN, CT, TN, ON)                                                                  \
__kernel void point_##CN##_##TN##_##ON(__global const CT *restrict s, __global const CT *restrict t, \
                                       TEXARGS, const float scale, const int ws, const int wt,        \
                                       __global OUT_##ON *restrict out)                               \
{                                                                                                     \
    const long p = get_global_id(0);                                                                  \
    const long idx = point_index(info, (double)s[p], (double)t[p], ws, wt);                           \
    POINT_STORE_##TN##_##ON                                                                           \
}
#define POINT_STORE_u8_u8 out[p] = ((__global const uint *)buf)[idx];
#define POINT_STORE_u8_f32 store_f32(out, p, scaled(texel_u8((__global const uint *)buf, idx), scale));
#define POINT_STORE_f32_f32 store_f32(out, p, texel_f32((__global const float *)buf, idx));
#define POINT_STORE_f32_u8 store_u8(out, p, texel_f32((__global const float *)buf, idx));

/* bilinear: level 0; an RGBA8 blend is rounded to uint8 in texel units. */
#define BILINEAR_KERNEL(CN, CT, TN, ON)                                                               \
__kernel void bilinear_##CN##_##TN##_##ON(__global const CT *restrict s, __global const CT *restrict t, \
                                          TEXARGS, const float scale, const int ws, const int wt,     \
                                          __global OUT_##ON *restrict out)                            \
{                                                                                                     \
    const long p = get_global_id(0);                                                                  \
    const rgba v = bilinear_raw(buf, info, 0, U8_##TN, (double)s[p], (double)t[p], ws, wt);           \
    BILINEAR_STORE_##TN##_##ON                                                                        \
}
#define BILINEAR_STORE_u8_u8 out[p] = pack_u8(v);
#define BILINEAR_STORE_u8_f32 store_f32(out, p, scaled(v, scale));
#define BILINEAR_STORE_f32_f32 store_f32(out, p, v);
#define BILINEAR_STORE_f32_u8 store_u8(out, p, v);

/* level: bilinear of level k0 through its float value (trilinear, one level). */
#define LEVEL_KERNEL(CN, CT, TN, ON)                                                                  \
__kernel void level_##CN##_##TN##_##ON(__global const CT *restrict s, __global const CT *restrict t, \
                                       TEXARGS, const float scale, const int ws, const int wt,        \
                                       __global OUT_##ON *restrict out, const int k0)                 \
{                                                                                                     \
    const long p = get_global_id(0);                                                                  \
    store_##ON(out, p, bilinear_value(buf, info, k0, U8_##TN && k0 == 0, scale,                       \
                                      (double)s[p], (double)t[p], ws, wt));                           \
}

/* blend: levels k0 and k0 + 1 blended by f (trilinear, one shared lambda). */
#define BLEND_KERNEL(CN, CT, TN, ON)                                                                  \
__kernel void blend_##CN##_##TN##_##ON(__global const CT *restrict s, __global const CT *restrict t, \
                                       TEXARGS, const float scale, const int ws, const int wt,        \
                                       __global OUT_##ON *restrict out, const int k0, const float f)  \
{                                                                                                     \
    const long p = get_global_id(0);                                                                  \
    const double sp = (double)s[p], tp = (double)t[p];                                                \
    const rgba lo = bilinear_value(buf, info, k0, U8_##TN && k0 == 0, scale, sp, tp, ws, wt);         \
    const rgba hi = bilinear_value(buf, info, k0 + 1, 0, scale, sp, tp, ws, wt);                      \
    store_##ON(out, p, lerp(lo, hi, f));                                                              \
}

/* trilinear: lambda per sample from derivs[4 p ...]; always two bilinear samples. */
#define TRI_KERNEL(CN, CT, DN, DT, TN, ON)                                                            \
__kernel void trilinear_##CN##_##DN##_##TN##_##ON(__global const CT *restrict s,                      \
                                       __global const CT *restrict t, TEXARGS, const float scale,     \
                                       const int ws, const int wt, __global OUT_##ON *restrict out,   \
                                       __global const DT *restrict derivs, const int n_levels)        \
{                                                                                                     \
    const long p = get_global_id(0);                                                                  \
    const double lam = lod_row((double)derivs[4 * p], (double)derivs[4 * p + 1],                      \
                               (double)derivs[4 * p + 2], (double)derivs[4 * p + 3],                  \
                               (double)info[1], (double)info[2]);                                     \
    const int last = n_levels - 1;                                                                    \
    const double d = (double)ifloor(lam > 0.0 ? (lam < (double)last ? lam : (double)last) : 0.0);     \
    const int between = lam > 0.0 && d < (double)last;                                                \
    const int k0 = lam > 0.0 ? (between ? (int)d : last) : 0;                                         \
    const int k1 = between ? k0 + 1 : k0;                                                             \
    const float f = between ? (float)(lam - d) : 0.0f;                                                \
    const double sp = (double)s[p], tp = (double)t[p];                                                \
    const rgba lo = bilinear_value(buf, info, k0, U8_##TN && k0 == 0, scale, sp, tp, ws, wt);         \
    const rgba hi = bilinear_value(buf, info, k1, U8_##TN && k1 == 0, scale, sp, tp, ws, wt);         \
    store_##ON(out, p, lerp(lo, hi, f));                                                              \
}

/* bilinear_rgba8: the hot path, bilinear of an RGBA8 level 0, staged as the
 * Numba twin's chunked kernel so that each stage is a plain loop the compiler
 * vectorises: work item g takes samples [g STAGE, (g + 1) STAGE) and runs
 * (1) coordinates, weights and wrapped texel addresses (the branch-free wrap
 * below), (2) the four texel gathers, (3) the blends in texel units and the
 * stores: uint8 output floor(v + 1/2) by truncation (v lies in [0, 255]: a
 * lerp of two values in [0, 255] with a weight in [0, 1] stays between
 * them, so no clamp), float output scale x v.  Run with work-groups of one. */
#define STAGE 256
#define WIDE __attribute__((min_vector_width(512)))
#define VEC16 _Pragma("clang loop vectorize_width(16)")

/* The float32 address path of the staged kernels, where the host found every
 * side a power of two, the wrap modes repeat or clamp_to_edge, the coordinates
 * float32 and |s w|, |t h| < 2^22: v = s w is then exact in float32 (a
 * power-of-two scaling), i = floor(v - 1/2) is exact (v - 1/2 is exact for
 * |v| >= 1/2, and below its rounding cannot cross an integer) and so is the
 * weight v - (i + 1/2), rounded once: the same texels and float32 weights as
 * the double path and the Numba twin's _addresses32, bit for bit.  Floor by
 * truncation corrected for negative values (PoCL's floor() is a call). */
INLINE int ifloorf(float x)
{
    const int i = (int)x;
    return i - ((float)i > x ? 1 : 0);
}
INLINE int wrap_and(int i, int n1) { return i & n1; }                            /* repeat, n = n1 + 1 a power of two */
INLINE int wrap_clamp(int i, int n1) { return i < 0 ? 0 : (i > n1 ? n1 : i); }   /* clamp_to_edge */
#define WRAP2_S(i, n1) (ws == WRAP_REPEAT ? wrap_and(i, n1) : wrap_clamp(i, n1))
#define WRAP2_T(i, n1) (wt == WRAP_REPEAT ? wrap_and(i, n1) : wrap_clamp(i, n1))
/* Sample start + k on a W x H level at texel offset OFF: weights into AO, BO, addresses into the I's. */
#define ADDRESS32(S, T, W, H, W1, H1, WRAPS, WRAPT, OFF, AO, BO, I00O, I10O, I01O, I11O)             \
    {                                                                                                 \
        const float x_ = (float)S[start + k] * (float)(W), y_ = (float)T[start + k] * (float)(H);      \
        const int i_ = ifloorf(x_ - 0.5f), j_ = ifloorf(y_ - 0.5f);                                   \
        AO = x_ - ((float)i_ + 0.5f);                                                                 \
        BO = y_ - ((float)j_ + 0.5f);                                                                 \
        const int i0_ = WRAPS(i_, W1), i1_ = WRAPS(i_ + 1, W1);                                       \
        const int r0_ = (OFF) + WRAPT(j_, H1) * (W), r1_ = (OFF) + WRAPT(j_ + 1, H1) * (W);           \
        I00O = r0_ + i0_; I10O = r0_ + i1_; I01O = r1_ + i0_; I11O = r1_ + i1_;                       \
    }

/* i mod n2 in [0, n2) for |i| < 2^30 without a division: q from the double
 * reciprocal is floor(i / n2) or one off (the error of i x inv is below 2^-22),
 * corrected by two selects. */
INLINE int mod_pos(int i, int n2, double inv)
{
    const int q = ifloor((double)i * inv);
    int r = i - q * n2;
    r = r < 0 ? r + n2 : r;
    return r >= n2 ? r - n2 : r;
}

/* wrap_index without branches (selects only), for the staged loop. */
INLINE int wrap_select(int i, int n, int mode, double inv2n)
{
    const int m2 = mod_pos(i, 2 * n, inv2n);                 /* i mod 2n */
    const int rep = m2 >= n ? m2 - n : m2;
    const int mir = m2 >= n ? 2 * n - 1 - m2 : m2;
    const int clp = i < 0 ? 0 : (i > n - 1 ? n - 1 : i);
    return mode == WRAP_CLAMP ? clp : (mode == WRAP_REPEAT ? rep : mir);
}

/* The staged bilinear kernel's own check of its block (``check``; the host
 * then skips its pass over s and t): max |s|, max |t| over the block's samples
 * as the bits of |x| (ABS_BITS_MAX), then a block with a NaN or an infinity
 * sets bit 0 of *flag and one with |s w| or |t h| >= EXACT_FROM_CL (the
 * host's EXACT_FROM) bit 1, and returns without sampling (the host raises, or
 * runs the whole call again with the exactly reducing build); otherwise the
 * block takes the float32 address path when the host allows it (``fast32``)
 * and its extents are below 2^22 texels.  The float32 path gives the double
 * path's bits (ADDRESS32), so the per-block choice changes no sample. */
#define EXACT_FROM_CL 0x1p29
#define UT_f32 uint
#define UT_f64 ulong
#define ASU_f32 as_uint
#define ASU_f64 as_ulong
#define ASF_f32 as_float
#define ASF_f64 as_double
#define INFBITS_f32 0x7f800000u
#define INFBITS_f64 0x7ff0000000000000uL
#define ABSMASK_f32 0x7fffffffu
#define ABSMASK_f64 0x7fffffffffffffffuL
/* MS, MT = the bits of max |S|, max |T| over S[START .. START + M) as unsigned
 * integers, which order non-negative floats as their values and put every NaN
 * above the infinity (an integer reduction vectorises; a float one would need
 * fast-math; selects, since PoCL's max() is a call). */
#define ABS_BITS_MAX(CN, S, T, START, M, MS, MT)                                                      \
        UT_##CN MS = 0, MT = 0;                                                                       \
        VEC16 for (int k = 0; k < (M); ++k) {                                                         \
            const UT_##CN a_ = ASU_##CN(S[(START) + k]) & ABSMASK_##CN;                               \
            const UT_##CN b_ = ASU_##CN(T[(START) + k]) & ABSMASK_##CN;                               \
            MS = a_ > MS ? a_ : MS;                                                                   \
            MT = b_ > MT ? b_ : MT;                                                                   \
        }
#define BLOCK_CHECK(CN, S, T, START, M, FW, FH, FLAG, F32)                                            \
        ABS_BITS_MAX(CN, S, T, START, M, ms_, mt_)                                                    \
        if (ms_ >= INFBITS_##CN || mt_ >= INFBITS_##CN) { atomic_or(FLAG, 1); return; }               \
        const double rs_ = (double)ASF_##CN(ms_), rt_ = (double)ASF_##CN(mt_);                        \
        if (rs_ * (FW) >= EXACT_FROM_CL || rt_ * (FH) >= EXACT_FROM_CL) { atomic_or(FLAG, 2); return; } \
        F32 = F32 && rs_ * (FW) < 0x1p22 && rt_ * (FH) < 0x1p22;

#define STAGED_KERNEL(CN, CT, ON)                                                                     \
__kernel WIDE void bilinear_rgba8_##CN##_##ON(__global const CT *restrict s, __global const CT *restrict t, \
                                         TEXARGS, const float scale, const int ws, const int wt,      \
                                         __global OUT_##ON *restrict out, const long n,               \
                                         const int fast32, const int check,                           \
                                         __global int *restrict flag)                                 \
{                                                                                                     \
    const long start = get_global_id(0) * STAGE;                                                      \
    const int m = (int)min((long)STAGE, n - start);                                                   \
    const int w = (int)info[1], h = (int)info[2];                                                     \
    const double fw = (double)w, fh = (double)h, iw = 1.0 / (2.0 * fw), ih = 1.0 / (2.0 * fh);        \
    __global const uint *restrict tex32 = (__global const uint *)buf;                                 \
    float A[STAGE], B[STAGE];                                                                         \
    int I00[STAGE], I10[STAGE], I01[STAGE], I11[STAGE];                                               \
    uint Q00[STAGE], Q10[STAGE], Q01[STAGE], Q11[STAGE];                                              \
    int f32 = fast32;                                                                                 \
    if (check) {   /* the block's extents here instead of the host's (see BLOCK_CHECK) */             \
        BLOCK_CHECK(CN, s, t, start, m, fw, fh, flag, f32)                                            \
    }                                                                                                 \
    if (f32) {                     /* float32 addresses (see ADDRESS32); the wrap pair unswitched */   \
        const int w1 = w - 1, h1 = h - 1;                                                             \
        if (ws == WRAP_REPEAT && wt == WRAP_REPEAT) {                                                 \
            VEC16 for (int k = 0; k < m; ++k) { ADDRESS32(s, t, w, h, w1, h1, wrap_and, wrap_and, 0,  \
                                          A[k], B[k], I00[k], I10[k], I01[k], I11[k]) }               \
        } else if (ws == WRAP_CLAMP && wt == WRAP_CLAMP) {                                            \
            VEC16 for (int k = 0; k < m; ++k) { ADDRESS32(s, t, w, h, w1, h1, wrap_clamp, wrap_clamp, 0, \
                                          A[k], B[k], I00[k], I10[k], I01[k], I11[k]) }               \
        } else {                                                                                      \
            VEC16 for (int k = 0; k < m; ++k) { ADDRESS32(s, t, w, h, w1, h1, WRAP2_S, WRAP2_T, 0,    \
                                          A[k], B[k], I00[k], I10[k], I01[k], I11[k]) }               \
        }                                                                                             \
    } else                                                                                            \
    for (int k = 0; k < m; ++k) {                                                                     \
        const double x = reduce_coord((double)s[start + k] * fw - 0.5, w, ws);                        \
        const double y = reduce_coord((double)t[start + k] * fh - 0.5, h, wt);                        \
        const int i = ifloor(x), j = ifloor(y);                                                       \
        A[k] = (float)(x - (double)i);                                                                \
        B[k] = (float)(y - (double)j);                                                                \
        const int i0 = wrap_select(i, w, ws, iw), i1 = wrap_select(i + 1, w, ws, iw);                 \
        const int r0 = wrap_select(j, h, wt, ih) * w, r1 = wrap_select(j + 1, h, wt, ih) * w;         \
        I00[k] = r0 + i0; I10[k] = r0 + i1; I01[k] = r1 + i0; I11[k] = r1 + i1;                       \
    }                                                                                                 \
    VEC16 for (int k = 0; k < m; ++k) {                                                               \
        Q00[k] = tex32[I00[k]]; Q10[k] = tex32[I10[k]]; Q01[k] = tex32[I01[k]]; Q11[k] = tex32[I11[k]]; \
    }                                                                                                 \
    VEC16 for (int k = 0; k < m; ++k) {                                                               \
        const float a = A[k], b = B[k];                                                               \
        STAGED_STORE_##ON                                                                             \
    }                                                                                                 \
}
#define CHANNEL(q, sh) ((float)(int)(((q) >> (sh)) & 255u))   /* via int: a uint conversion costs more */
#define BLEND(sh) lerp1c(lerp1c(CHANNEL(Q00[k], sh), CHANNEL(Q10[k], sh), a),                           \
                        lerp1c(CHANNEL(Q01[k], sh), CHANNEL(Q11[k], sh), a), b)
#define STAGED_STORE_u8                                                                               \
        out[start + k] = (uint)((int)(BLEND(0) + 0.5f) | ((int)(BLEND(8) + 0.5f) << 8)                \
                                | ((int)(BLEND(16) + 0.5f) << 16) | ((int)(BLEND(24) + 0.5f) << 24));
#define STAGED_STORE_f32                                                                              \
        out[4 * (start + k)] = scale * BLEND(0); out[4 * (start + k) + 1] = scale * BLEND(8);         \
        out[4 * (start + k) + 2] = scale * BLEND(16); out[4 * (start + k) + 3] = scale * BLEND(24);

INLINE float lerp1(float p, float q, float a) { return p + a * (q - p); }
/* The staged bilinear kernel's lerp, contracted to one fused multiply-add as
 * the Numba twin's blend (fastmath "contract"): the same bits. */
INLINE float lerp1c(float p, float q, float a)
{
#pragma OPENCL FP_CONTRACT ON
    return p + a * (q - p);
}

/* extents: max |s| and max |t| of a chunk of `chunk` coordinates per work item
 * (work-groups of one), for the host's choice of address path and program
 * (fast32, EXACT_REDUCTION): one pass over both arrays on every core instead of
 * NumPy's four reductions on the host; part[2 g], part[2 g + 1] the bits of
 * max |s|, max |t| (ABS_BITS_MAX). */
#define EXTENTS_KERNEL(CN, CT)                                                                        \
__kernel WIDE void extents_##CN(__global const CT *restrict s, __global const CT *restrict t,       \
                                const long n, const long chunk, __global UT_##CN *restrict part)     \
{                                                                                                     \
    const long g = get_global_id(0), lo = g * chunk, hi = min(n, lo + chunk);                         \
    ABS_BITS_MAX(CN, s, t, lo, (int)(hi - lo), ms, mt)                                                \
    part[2 * g] = ms; part[2 * g + 1] = mt;                                                           \
}
EXTENTS_KERNEL(f32, float)
EXTENTS_KERNEL(f64, double)

STAGED_KERNEL(f32, float, u8)
STAGED_KERNEL(f32, float, f32)
STAGED_KERNEL(f64, double, u8)
STAGED_KERNEL(f64, double, f32)

/* trilinear_rgba8: trilinear of an RGBA8 texture to uint8 output, staged like
 * bilinear_rgba8 (TSTAGE samples per work item, work-groups of one) on the
 * host's RGBA8 copy of every level (_opencl.py `pack_u8_levels`, the Numba
 * twin's layout, workbench_plugins.texture._levels: level 0 as it is, the
 * float32 means of the levels below rounded to the nearest level), as the
 * Numba twin's _trilinear8_chunk: (1) lambda in float32 (the shared `lam1`
 * when `one`, else 1/2 log2f_poly of the larger squared length), the levels
 * k0, k1 and the weight f = frac(lambda); (2) per level the weights a, b and
 * the four texel addresses, in float32 where the host set `fast32` (every
 * level a power of two a side, repeat or clamp, float32 coordinates within
 * 2^22 texels: ADDRESS32, exact), else in double with the branch-free wrap
 * (wrap_select, per-level reciprocals 1 / 2n from `dinfo`); (3) the eight
 * gathers; (4) two float32 bilinear blends in texel units, lerp form, their
 * lerp by f, and the store floor(v + 1/2) by truncation.  Error against the
 * reference, before the rounding: the rounded levels <= 1/2 level, lambda's
 * float32 error moves f by about 1e-6 (times at most 255 levels), float32
 * blending about 1e-5 level: within one level after the rounding (the
 * stage's tolerance). */
#define TSTAGE 128

/* log2(r) in float32 for normal r without a library call, as the Numba twin's
 * _log2_block32: r = 2^e m with m in [sqrt(1/2), sqrt(2)) from the bits,
 * log2 m = (2 / ln 2) atanh(z), z = (m - 1) / (m + 1), by its series to z^9
 * (truncation < 1e-9; float32 rounding dominates); 0 and subnormals give
 * -inf, inf gives inf.  Used only for the trilinear lambda, where the output
 * is continuous in lambda. */
INLINE float log2f_poly(float r)
{
    const int bits = as_int(r);
    const int mant = bits & 0x7FFFFF;
    const int up = mant >= (0x3FB504F3 & 0x7FFFFF);
    const int ex = bits >> 23;
    const float m = as_float(mant | ((127 - up) << 23));
    const float e = (float)(ex - 127 + up);
    const float z = (m - 1.0f) / (m + 1.0f), z2 = z * z;
    const float c1 = (float)(2.0 / M_LN2), c3 = (float)(2.0 / (3.0 * M_LN2)), c5 = (float)(2.0 / (5.0 * M_LN2));
    const float c7 = (float)(2.0 / (7.0 * M_LN2)), c9 = (float)(2.0 / (9.0 * M_LN2));
    const float v = e + z * (c1 + z2 * (c3 + z2 * (c5 + z2 * (c7 + z2 * c9))));
    return ex == 0 ? -INFINITY : (ex >= 255 ? INFINITY : v);
}

/* Stage (2), float32 addresses, a level per sample (the sides by shifts: no
 * table look-up, so the loop vectorises), one wrap pair per copy. */
#define TRI8_LEVELS32(WRAPS, WRAPT)                                                                   \
    VEC16 for (int k = 0; k < m; ++k) {                                                               \
        const int lv = Ke[k];                                                                         \
        const int ws_ = w0 >> lv, hs_ = h0 >> lv;   /* selects: PoCL's max() is a call */            \
        const int wl = ws_ > 1 ? ws_ : 1, hl = hs_ > 1 ? hs_ : 1, w1 = wl - 1, h1 = hl - 1;           \
        ADDRESS32(s, t, wl, hl, w1, h1, WRAPS, WRAPT, 0, Ae[k], Be[k], I0[k], I1[k], I2[k], I3[k])    \
    }
#define TRI8_KERNEL(CN, CT, DN, DT)                                                                   \
__kernel WIDE void trilinear_rgba8_##CN##_##DN(__global const CT *restrict s, __global const CT *restrict t, \
                                  __global const uint *restrict words, __global const long *restrict qinfo, \
                                  __global const double *restrict dinfo, const int ws, const int wt,  \
                                  __global uint *restrict out, __global const DT *restrict derivs,    \
                                  const int n_levels, const int one, const double lam1, const long n, \
                                  const int fast32, __global int *restrict nonfinite)                 \
{                                                                                                     \
    const long start = get_global_id(0) * TSTAGE;                                                     \
    const int m = (int)min((long)TSTAGE, n - start);                                                  \
    const int last = n_levels - 1;                                                                    \
    const int w0 = (int)qinfo[1], h0 = (int)qinfo[2];                                                 \
    const float w0f = (float)w0, h0f = (float)h0;                                                     \
    float F[TSTAGE], A[2][TSTAGE], B[2][TSTAGE], LAM[TSTAGE];                                         \
    int K[2][TSTAGE], I[8][TSTAGE];                                                                   \
    uint Q[8][TSTAGE];                                                                                \
    if (one) {                                                                                        \
        VEC16 for (int k = 0; k < m; ++k) LAM[k] = (float)lam1;                                       \
    } else {                                                                                          \
        int bad = 0;                                                                                  \
        VEC16 for (int k = 0; k < m; ++k) {                                                           \
            const long p = start + k;                                                                 \
            const float ux = (float)derivs[4 * p] * w0f, vx = (float)derivs[4 * p + 1] * h0f;         \
            const float uy = (float)derivs[4 * p + 2] * w0f, vy = (float)derivs[4 * p + 3] * h0f;     \
            const float rx2 = ux * ux + vx * vx, ry2 = uy * uy + vy * vy;                             \
            LAM[k] = 0.5f * log2f_poly(rx2 > ry2 ? rx2 : ry2);                                        \
            const float q = rx2 + ry2;   /* NaN or inf in the row make it so (or an overflow) */      \
            bad |= q - q != 0.0f;                                                                     \
        }                                                                                             \
        if (bad) nonfinite[0] = 1;       /* the host rechecks exactly and names the argument */       \
    }                                                                                                 \
    VEC16 for (int k = 0; k < m; ++k) {                                                               \
        const float lam = LAM[k];                                                                     \
        const int d = lam > 0.0f ? (lam < (float)last ? ifloorf(lam) : last) : 0;                     \
        const int between = lam > 0.0f && d < last;                                                   \
        K[0][k] = d;                                                                                  \
        K[1][k] = between ? d + 1 : d;                                                                \
        F[k] = between ? lam - (float)d : 0.0f;                                                       \
    }                                                                                                 \
    for (int e = 0; e < 2; ++e) {                                                                     \
        if (fast32 && one) {       /* one level for the block: its fields hoisted, float32 addresses */ \
            const int lv = K[e][0], wl = (int)qinfo[3 * lv + 1];                                     \
            const int hl = (int)qinfo[3 * lv + 2], w1 = wl - 1, h1 = hl - 1;                          \
            VEC16 for (int k = 0; k < m; ++k) { ADDRESS32(s, t, wl, hl, w1, h1, WRAP2_S, WRAP2_T, 0,  \
                                          A[e][k], B[e][k], I[4 * e][k], I[4 * e + 1][k],             \
                                          I[4 * e + 2][k], I[4 * e + 3][k]) }                         \
        } else if (fast32) {       /* a level per sample: sides max(w0 >> k, 1) by shifts */           \
            float *restrict Ae = A[e], *restrict Be = B[e];                                          \
            int *restrict Ke = K[e], *restrict I0 = I[4 * e], *restrict I1 = I[4 * e + 1];            \
            int *restrict I2 = I[4 * e + 2], *restrict I3 = I[4 * e + 3];                             \
            if (ws == WRAP_REPEAT && wt == WRAP_REPEAT) {                                             \
                TRI8_LEVELS32(wrap_and, wrap_and)                                                     \
            } else if (ws == WRAP_CLAMP && wt == WRAP_CLAMP) {                                        \
                TRI8_LEVELS32(wrap_clamp, wrap_clamp)                                                 \
            } else {                                                                                  \
                TRI8_LEVELS32(WRAP2_S, WRAP2_T)                                                       \
            }                                                                                         \
        } else {                                                                                      \
            for (int k = 0; k < m; ++k) { const int lv = K[e][k]; TRI8_ADDRESS(wrap_select) }        \
        }                                                                                             \
    }                                                                                                 \
    for (int e = 0; e < 2; ++e) {          /* the gathers, each level's texel offset added here */   \
        if (one) {                                                                                    \
            const int off = (int)qinfo[3 * K[e][0]];                                                  \
            for (int c = 4 * e; c < 4 * e + 4; ++c)                                                   \
                for (int k = 0; k < m; ++k) Q[c][k] = words[off + I[c][k]];                           \
        } else {                                                                                      \
            for (int k = 0; k < m; ++k) {                                                             \
                const int off = (int)qinfo[3 * K[e][k]];                                              \
                Q[4 * e][k] = words[off + I[4 * e][k]]; Q[4 * e + 1][k] = words[off + I[4 * e + 1][k]]; \
                Q[4 * e + 2][k] = words[off + I[4 * e + 2][k]]; Q[4 * e + 3][k] = words[off + I[4 * e + 3][k]]; \
            }                                                                                         \
        }                                                                                             \
    }                                                                                                 \
    VEC16 for (int k = 0; k < m; ++k) {                                                               \
        const float a0 = A[0][k], b0 = B[0][k], a1 = A[1][k], b1 = B[1][k], f = F[k];                 \
        out[start + k] = T8STORE(0) | (T8STORE(8) << 8) | (T8STORE(16) << 16) | (T8STORE(24) << 24);  \
    }                                                                                                 \
}
/* Stage (2) in double for sample k of level lv (e: first or second level), indices within the level. */
#define TRI8_ADDRESS(WRAP)                                                                            \
            const int w = (int)qinfo[3 * lv + 1], h = (int)qinfo[3 * lv + 2];                         \
            const double fw = dinfo[4 * lv], fh = dinfo[4 * lv + 1];                                  \
            const double iw = dinfo[4 * lv + 2], ih = dinfo[4 * lv + 3];                              \
            const double x = reduce_coord((double)s[start + k] * fw - 0.5, w, ws);                    \
            const double y = reduce_coord((double)t[start + k] * fh - 0.5, h, wt);                    \
            const int i = ifloor(x), j = ifloor(y);                                                   \
            A[e][k] = (float)(x - (double)i);                                                         \
            B[e][k] = (float)(y - (double)j);                                                         \
            const int i0 = WRAP(i, w, ws, iw), i1 = WRAP(i + 1, w, ws, iw);                           \
            const int r0 = WRAP(j, h, wt, ih) * w, r1 = WRAP(j + 1, h, wt, ih) * w;                   \
            I[4 * e][k] = r0 + i0; I[4 * e + 1][k] = r0 + i1;                                         \
            I[4 * e + 2][k] = r1 + i0; I[4 * e + 3][k] = r1 + i1;
#define T8CH(c, sh) ((float)(int)((Q[c][k] >> (sh)) & 255u))
#define T8BLEND(sh)                                                                                   \
    lerp1(lerp1(lerp1(T8CH(0, sh), T8CH(1, sh), a0), lerp1(T8CH(2, sh), T8CH(3, sh), a0), b0),        \
          lerp1(lerp1(T8CH(4, sh), T8CH(5, sh), a1), lerp1(T8CH(6, sh), T8CH(7, sh), a1), b1), f)
/* floor(v + 1/2) by truncation: v, a lerp of values in [0, 255], lies in [0, 255]. */
#define T8STORE(sh) ((uint)(int)(T8BLEND(sh) + 0.5f))

TRI8_KERNEL(f32, float, f32, float)
TRI8_KERNEL(f32, float, f64, double)
TRI8_KERNEL(f64, double, f32, float)
TRI8_KERNEL(f64, double, f64, double)

#define FOUR(KIND, CN, CT) \
    KIND##_KERNEL(CN, CT, u8, f32) KIND##_KERNEL(CN, CT, u8, u8) \
    KIND##_KERNEL(CN, CT, f32, f32) KIND##_KERNEL(CN, CT, f32, u8)
#define FOUR_TRI(CN, CT, DN, DT) \
    TRI_KERNEL(CN, CT, DN, DT, u8, f32) TRI_KERNEL(CN, CT, DN, DT, u8, u8) \
    TRI_KERNEL(CN, CT, DN, DT, f32, f32) TRI_KERNEL(CN, CT, DN, DT, f32, u8)

FOUR(POINT, f32, float)
FOUR(POINT, f64, double)
FOUR(BILINEAR, f32, float)
FOUR(BILINEAR, f64, double)
FOUR(LEVEL, f32, float)
FOUR(LEVEL, f64, double)
FOUR(BLEND, f32, float)
FOUR(BLEND, f64, double)
FOUR_TRI(f32, float, f32, float)
FOUR_TRI(f32, float, f64, double)
FOUR_TRI(f64, double, f32, float)
FOUR_TRI(f64, double, f64, double)
