/* Bresenham's line algorithm, OpenCL backend (Angel & Shreiner 6.9).
 * The decision variable of workbench_plugins.line.bresenham: D = 2B - A at
 * the start, minor step when D > thr (thr = 0 stepping up the minor axis,
 * -1 stepping down: ties go to the smaller minor coordinate), D -= 2A on a
 * minor step, D += 2B every step.  D can be started at any step t in
 * closed form: k = ceil((2 B t - A - thr) / 2A) minor steps taken before
 * step t, D = 2 B (t + 1) - (2 k + 1) A (the Numba draw's formula). */

/* rasterize: one work item per segment, fragments at offs[k] (two-pass). */
__kernel void rasterize(__global const long *i0, __global const long *j0,
                        __global const long *i1, __global const long *j1,
                        __global const long *offs,
                        __global long *prim, __global long *out_i, __global long *out_j)
{
    const long k = get_global_id(0);
    long p = offs[k];
    const long di = i1[k] - i0[k], dj = j1[k] - j0[k];
    const long si = di >= 0 ? 1 : -1, sj = dj >= 0 ? 1 : -1;
    const long a = di >= 0 ? di : -di, b = dj >= 0 ? dj : -dj;
    long i = i0[k], j = j0[k];
    if (a >= b) {
        const long thr = sj > 0 ? 0 : -1;
        long d = 2 * b - a;
        for (long t = 0; t <= a; ++t) {
            prim[p] = k; out_i[p] = i; out_j[p] = j; ++p;
            if (d > thr) { j += sj; d -= 2 * a; }
            d += 2 * b;
            i += si;
        }
    } else {
        const long thr = si > 0 ? 0 : -1;
        long d = 2 * a - b;
        for (long t = 0; t <= b; ++t) {
            prim[p] = k; out_i[p] = i; out_j[p] = j; ++p;
            if (d > thr) { i += si; d -= 2 * b; }
            d += 2 * a;
            j += sj;
        }
    }
}

/* Steps t of one segment (in major / minor terms) whose major coordinate lies
 * in [mlo, mhi] and whose minor coordinate may lie in [nlo, nhi] (a superset
 * for the minor axis: |k(t) - B t / A| <= 1/2); returns t_lo > t_hi if none. */
inline long2 step_range(long major0, long minor0, long s_major, long s_minor, long A, long B,
                        long mlo, long mhi, long nlo, long nhi)
{
    long t_lo = s_major > 0 ? mlo - major0 : major0 - mhi;
    long t_hi = s_major > 0 ? mhi - major0 : major0 - mlo;
    t_lo = max(t_lo, 0L);
    t_hi = min(t_hi, A);
    const long kmin = s_minor > 0 ? nlo - minor0 : minor0 - nhi;   /* minor steps allowed */
    const long kmax = s_minor > 0 ? nhi - minor0 : minor0 - nlo;
    if (kmax < 0 || kmin > B) return (long2)(1, 0);
    if (B > 0) {
        t_lo = max(t_lo, floordiv((kmin - 1) * A, B));
        t_hi = min(t_hi, ceildiv((kmax + 1) * A, B));
    }
    return (long2)(t_lo, t_hi);
}

/* Draw steps t_lo..t_hi of one segment, pixels with minor in [nlo, nhi] only. */
inline void run_steps(__global uchar *fb, __global const uchar *cols, long k, int bpp,
                      long major0, long minor0, long s_major, long s_minor, long A, long B,
                      long t_lo, long t_hi, long nlo, long nhi, long stride_major, long stride_minor)
{
    const long thr = s_minor > 0 ? 0 : -1;
    long kk = 0;
    if (t_lo > 0) {
        kk = ceildiv(2 * B * t_lo - A - thr, 2 * A);
        if (kk < 0) kk = 0;
    }
    long d = 2 * B * (t_lo + 1) - (2 * kk + 1) * A;
    long minor = minor0 + s_minor * kk;
    long pix = (major0 + s_major * t_lo) * stride_major + minor * stride_minor;
    const long step_major = s_major * stride_major, step_minor = s_minor * stride_minor;
    for (long t = t_lo; t <= t_hi; ++t) {
        if (minor >= nlo && minor <= nhi) put_pixel(fb, cols, k, bpp, pix);
        if (d > thr) { minor += s_minor; pix += step_minor; d -= 2 * A; }
        d += 2 * B;
        pix += step_major;
    }
}

/* draw_bands: work item b owns rows [b * rows, (b + 1) * rows) of the (h, w)
 * buffer and draws every segment's pixels in that band, in segment order, so
 * later segments overwrite earlier ones with plain stores. */
__kernel void draw_bands(__global const long *i0, __global const long *j0,
                         __global const long *i1, __global const long *j1, const long n,
                         __global uchar *fb, __global const uchar *cols, const int bpp,
                         const long h, const long w, const long rows)
{
    const long r0 = get_global_id(0) * rows;
    const long r1 = min(r0 + rows, h) - 1;           /* inclusive */
    for (long k = 0; k < n; ++k) {
        const long a0 = i0[k], b0 = j0[k], a1 = i1[k], b1 = j1[k];
        if (max(b0, b1) < r0 || min(b0, b1) > r1 || max(a0, a1) < 0 || min(a0, a1) >= w) continue;
        const long di = a1 - a0, dj = b1 - b0;
        const long si = di >= 0 ? 1 : -1, sj = dj >= 0 ? 1 : -1;
        const long a = di >= 0 ? di : -di, b = dj >= 0 ? dj : -dj;
        if (a >= b) {   /* x-major: major = column in [0, w), minor = row in the band */
            const long2 tr = step_range(a0, b0, si, sj, a, b, 0, w - 1, r0, r1);
            if (tr.x <= tr.y) run_steps(fb, cols, k, bpp, a0, b0, si, sj, a, b, tr.x, tr.y, r0, r1, 1, w);
        } else {        /* y-major: major = row in the band, minor = column in [0, w) */
            const long2 tr = step_range(b0, a0, sj, si, b, a, r0, r1, 0, w - 1);
            if (tr.x <= tr.y) run_steps(fb, cols, k, bpp, b0, a0, sj, si, b, a, tr.x, tr.y, 0, w - 1, w, 1);
        }
    }
}

/* draw_owner: one work item per segment, atomic_max of its index into the
 * owner buffer at each pixel inside the (h, w) buffer; then `resolve`. */
__kernel void draw_owner(__global const long *i0, __global const long *j0,
                         __global const long *i1, __global const long *j1,
                         __global int *owner, const long h, const long w)
{
    const long k = get_global_id(0);
    const long di = i1[k] - i0[k], dj = j1[k] - j0[k];
    const long si = di >= 0 ? 1 : -1, sj = dj >= 0 ? 1 : -1;
    const long a = di >= 0 ? di : -di, b = dj >= 0 ? dj : -dj;
    long i = i0[k], j = j0[k];
    const int kk = (int)k;
    if (a >= b) {
        const long thr = sj > 0 ? 0 : -1;
        long d = 2 * b - a;
        for (long t = 0; t <= a; ++t) {
            if (i >= 0 && i < w && j >= 0 && j < h) atomic_max(owner + (j * w + i), kk);
            if (d > thr) { j += sj; d -= 2 * a; }
            d += 2 * b;
            i += si;
        }
    } else {
        const long thr = si > 0 ? 0 : -1;
        long d = 2 * a - b;
        for (long t = 0; t <= b; ++t) {
            if (i >= 0 && i < w && j >= 0 && j < h) atomic_max(owner + (j * w + i), kk);
            if (d > thr) { i += si; d -= 2 * b; }
            d += 2 * a;
            j += sj;
        }
    }
}
