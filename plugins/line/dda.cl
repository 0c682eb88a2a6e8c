/* The DDA line, OpenCL backend (Angel & Shreiner 6.8), REAL = double or float
 * (build option -DREAL=...).  The parameters come from the host, computed by
 * workbench_plugins.line.dda.dda_parameters exactly as for the other
 * backends; each step writes (major, floor(y + 0.5)) and then y = y + m, in
 * REAL, with FP_CONTRACT OFF: the reference's operations, bit for bit.
 * The accumulation cannot jump ahead (that would change the rounding), so
 * a band re-runs it from the segment's start and writes only its rows. */

#ifndef CP_STEP
#define CP_STEP 64
#endif

#ifdef USE_FP64
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif

/* floor(v) as a long, without a libm call: truncate, then step down where
 * truncation went up (negative non-integers).  Exact for |v| < 2**62, and
 * equal to (long)floor(v); the argument is y + 0.5 rounded in REAL, as in
 * the reference. */
inline long floor_to_long(const REAL v)
{
    const long i = (long)v;
    return (REAL)i > v ? i - 1 : i;
}

__kernel void rasterize(__global const uchar *x_major, __global const long *big_a,
                        __global const long *major0, __global const long *s_major,
                        __global const REAL *minor0, __global const REAL *slope,
                        __global const long *offs,
                        __global long *prim, __global long *out_i, __global long *out_j)
{
    const long k = get_global_id(0);
    long p = offs[k];
    REAL y = minor0[k];
    const REAL m = slope[k], rhalf = (REAL)0.5;
    long x = major0[k];
    const long s = s_major[k], a = big_a[k];
    const int xm = x_major[k];
    for (long t = 0; t <= a; ++t) {
        const long minor = floor_to_long(y + rhalf);
        prim[p] = k;
        out_i[p] = xm ? x : minor;
        out_j[p] = xm ? minor : x;
        ++p;
        y = y + m;
        x += s;
    }
}

/* checkpoints: one work item per segment runs the accumulation once and
 * keeps y before every step t = c * CP_STEP (c = 0 .. A / CP_STEP) at
 * cp[cp_offs[k] + c], so a band can resume it there, bit for bit. */
__kernel void checkpoints(__global const long *big_a, __global const REAL *minor0,
                          __global const REAL *slope, __global const long *cp_offs, __global REAL *cp)
{
    const long k = get_global_id(0);
    __global REAL *out = cp + cp_offs[k];
    REAL y = minor0[k];
    const REAL m = slope[k];
    const long a = big_a[k];
    for (long t = 0; t <= a; ++t) {
        if (t % CP_STEP == 0) out[t / CP_STEP] = y;
        y = y + m;
    }
}

/* draw_bands: work item b owns rows [b rows, (b + 1) rows) and draws, in
 * segment order, the pixels of every segment that fall in its band.  It
 * resumes the accumulation at the last checkpoint before the band: for a
 * y-major segment the band's first step is known exactly; for an x-major
 * one the rounded row floor(y + 0.5) is monotone in t (y += m with a fixed
 * sign only moves one way, and rounding is monotone), so a binary search
 * over the checkpoints finds the last one still before the band, and the
 * walk stops once the row has passed the band. */
__kernel void draw_bands(__global const uchar *x_major, __global const long *big_a,
                         __global const long *major0, __global const long *s_major,
                         __global const REAL *minor0, __global const REAL *slope,
                         __global const long *cp_offs, __global const REAL *cp,
                         __global const long *i0, __global const long *j0,
                         __global const long *i1, __global const long *j1, const long n,
                         __global uchar *fb, __global const uchar *cols, const int bpp,
                         const long h, const long w, const long rows)
{
    const long r0 = get_global_id(0) * rows;
    const long r1 = min(r0 + rows, h) - 1;            /* inclusive */
    const REAL rhalf = (REAL)0.5;
    for (long k = 0; k < n; ++k) {
        const long jlo = min(j0[k], j1[k]), jhi = max(j0[k], j1[k]);
        if (jhi < r0 - 1 || jlo > r1 + 1 || max(i0[k], i1[k]) < -1 || min(i0[k], i1[k]) > w) continue;
        __global const REAL *c = cp + cp_offs[k];
        const REAL m = slope[k];
        const long s = s_major[k], a = big_a[k];
        if (x_major[k]) {                 /* major = column, minor = row */
            long lo = 0, hi = a / CP_STEP;    /* last checkpoint whose row is before the band */
            if (m > 0) {
                while (lo < hi) { const long mid = (lo + hi + 1) / 2;
                    if (floor_to_long(c[mid] + rhalf) < r0) lo = mid; else hi = mid - 1; }
            } else if (m < 0) {
                while (lo < hi) { const long mid = (lo + hi + 1) / 2;
                    if (floor_to_long(c[mid] + rhalf) > r1) lo = mid; else hi = mid - 1; }
            }
            REAL y = c[lo];
            long x = major0[k] + s * lo * CP_STEP;
            for (long t = lo * CP_STEP; t <= a; ++t) {
                const long j = floor_to_long(y + rhalf);
                if (j >= r0 && j <= r1) {
                    if (x >= 0 && x < w) put_pixel(fb, cols, k, bpp, j * w + x);
                } else if ((m > 0 && j > r1) || (m < 0 && j < r0)) {
                    break;                /* the band is behind */
                }
                y = y + m;
                x += s;
            }
        } else {                          /* major = row, minor = column */
            const long x0 = major0[k];
            const long t_lo = max(0L, s > 0 ? r0 - x0 : x0 - r1);
            const long t_hi = min(a, s > 0 ? r1 - x0 : x0 - r0);
            if (t_lo > t_hi) continue;
            const long c0 = t_lo / CP_STEP;
            REAL y = c[c0];
            long x = x0 + s * c0 * CP_STEP;
            for (long t = c0 * CP_STEP; t <= t_hi; ++t) {
                if (t >= t_lo) {
                    const long i = floor_to_long(y + rhalf);
                    if (i >= 0 && i < w) put_pixel(fb, cols, k, bpp, x * w + i);
                }
                y = y + m;
                x += s;
            }
        }
    }
}
