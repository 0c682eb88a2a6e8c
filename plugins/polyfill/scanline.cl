/* Polygon fill by scan conversion, OpenCL backend (Angel & Shreiner 6.10).
 * The algorithm of scanline_numba.py, statement for statement, on the
 * snapped int64 vertices: edge table (non-horizontal edges oriented upward,
 * first row j0 = first_centre(ya), end row j1 = first_centre(yb), sorted by
 * j0), active edge list sorted by k = first_centre(crossing x), stepped from
 * row to row by an exact integer DDA (quotient q and remainder s of
 * 256 dx / m, m = 256 dy), spans from the sorted k by parity or winding sum;
 * one-contour triangles take the two-edge fast path.
 *
 * scan_polygon() converts the rows [jlo, jhi) of one polygon and either
 * counts its spans (mode 0), stores them (mode 1) or paints them (mode 2).
 * Its edge records live in `scratch`: NF arrays of `stride` longs, this
 * call's slots starting at `base`. */

#pragma OPENCL FP_CONTRACT OFF

#define NF 16

inline long floordiv(long a, long b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
inline long ceildiv(long a, long b) { return -floordiv(-a, b); }
/* smallest i with 256 i + 128 >= num / den (den > 0) */
inline long first_centre(long num, long den) { return -floordiv(128 * den - num, 256 * den); }

/* Exact DDA state of the upward edge (xa, ya) -> (xb, yb) on row j. */
inline void edge_start(long xa, long ya, long xb, long yb, long j,
                       long *k, long *r, long *q, long *s, long *m)
{
    const long dy = yb - ya, dx = xb - xa;
    *m = 256 * dy;
    const long num = (xa - 128) * dy + (256 * j + 128 - ya) * dx;
    *k = ceildiv(num, *m);
    *q = floordiv(dx, dy);
    *r = *k * *m - num;
    *s = 256 * (dx - *q * dy);
}

inline void paint_span(__global uchar *fb, __global const uchar *cols, long p, int bpp, long pix, long len)
{
    __global const uchar *src = cols + p * bpp;
    __global uchar *dst = fb + pix * bpp;
    if (bpp == 3) {
        const uchar c0 = src[0], c1 = src[1], c2 = src[2];
        for (long i = 0; i < len; ++i) { dst[3 * i] = c0; dst[3 * i + 1] = c1; dst[3 * i + 2] = c2; }
    } else {
        for (long i = 0; i < len * bpp; ++i) dst[i] = src[i % bpp];
    }
}

#define EMIT(J, A, B) do { \
    if (mode == 2) paint_span(fb, cols, p, bpp, (J) * width + (A), (B) - (A)); \
    else { if (mode == 1) { o_p[n] = p; o_j[n] = (J); o_a[n] = (A); o_b[n] = (B); } ++n; } \
} while (0)

inline long scan_polygon(const long p, __global const long *X, __global const long *Y,
                         __global const long *cs, __global const long *ps, __global const uchar *rule,
                         const long width, const long jlo, const long jhi, const int mode,
                         __global long *scratch, const long stride, const long base,
                         __global long *o_p, __global long *o_j, __global long *o_a, __global long *o_b,
                         __global uchar *fb, __global const uchar *cols, const int bpp)
{
    long n = 0;
    if (ps[p + 1] - ps[p] == 1 && cs[ps[p] + 1] - cs[ps[p]] == 3) {
        /* fast path: one 3-vertex contour; each row meets the long edge v0 -> v2
         * and v0 -> v1 below v1's row, v1 -> v2 from it on; span [min k, max k) */
        const long v = cs[ps[p]];
        long x0 = X[v], y0 = Y[v], x1 = X[v + 1], y1 = Y[v + 1], x2 = X[v + 2], y2 = Y[v + 2], tx, ty;
        if (y1 < y0) { tx = x0; ty = y0; x0 = x1; y0 = y1; x1 = tx; y1 = ty; }
        if (y2 < y1) {
            tx = x1; ty = y1; x1 = x2; y1 = y2; x2 = tx; y2 = ty;
            if (y1 < y0) { tx = x0; ty = y0; x0 = x1; y0 = y1; x1 = tx; y1 = ty; }
        }
        const long j0 = max(first_centre(y0, 1), jlo);
        const long j2 = min(first_centre(y2, 1), jhi);
        if (j0 >= j2) return 0;
        const long jm = first_centre(y1, 1);
        long kl, rl, ql, sl, ml, ks, rs, qs, ss, ms;
        edge_start(x0, y0, x2, y2, j0, &kl, &rl, &ql, &sl, &ml);
        for (int hf = 0; hf < 2; ++hf) {
            long ja, jb;
            if (hf == 0) {
                ja = j0; jb = min(jm, j2);
                if (ja >= jb) continue;
                edge_start(x0, y0, x1, y1, ja, &ks, &rs, &qs, &ss, &ms);
            } else {
                ja = max(jm, j0); jb = j2;
                if (ja >= jb) continue;
                edge_start(x1, y1, x2, y2, ja, &ks, &rs, &qs, &ss, &ms);
            }
            for (long j = ja; j < jb; ++j) {
                const long a = max(min(kl, ks), 0L);
                const long b = min(max(kl, ks), width);
                if (a < b) EMIT(j, a, b);
                kl += ql; rl -= sl; if (rl < 0) { kl += 1; rl += ml; }
                ks += qs; rs -= ss; if (rs < 0) { ks += 1; rs += ms; }
            }
        }
        return n;
    }
    __global long *e_j0 = scratch + 0 * stride + base, *e_j1 = scratch + 1 * stride + base;
    __global long *e_w = scratch + 2 * stride + base, *e_k = scratch + 3 * stride + base;
    __global long *e_r = scratch + 4 * stride + base, *e_m = scratch + 5 * stride + base;
    __global long *e_q = scratch + 6 * stride + base, *e_s = scratch + 7 * stride + base;
    __global long *order = scratch + 8 * stride + base;
    __global long *a_k = scratch + 9 * stride + base, *a_r = scratch + 10 * stride + base;
    __global long *a_q = scratch + 11 * stride + base, *a_s = scratch + 12 * stride + base;
    __global long *a_m = scratch + 13 * stride + base, *a_w = scratch + 14 * stride + base;
    __global long *a_j1 = scratch + 15 * stride + base;
    /* edge table */
    long ne = 0;
    for (long c = ps[p]; c < ps[p + 1]; ++c) {
        const long s = cs[c], e = cs[c + 1];
        if (e - s < 3) continue;               /* fewer than 3 vertices cover nothing */
        for (long v = s; v < e; ++v) {
            const long u = v + 1 < e ? v + 1 : s;
            if (Y[v] == Y[u]) continue;         /* horizontal: dropped */
            long xa, ya, xb, yb, w;
            if (Y[v] < Y[u]) { xa = X[v]; ya = Y[v]; xb = X[u]; yb = Y[u]; w = 1; }
            else { xa = X[u]; ya = Y[u]; xb = X[v]; yb = Y[v]; w = -1; }
            const long j0 = max(first_centre(ya, 1), jlo);
            const long j1 = min(first_centre(yb, 1), jhi);
            if (j0 >= j1) continue;             /* crosses no row of [jlo, jhi) */
            long k, r, q, st, m;
            edge_start(xa, ya, xb, yb, j0, &k, &r, &q, &st, &m);
            e_j0[ne] = j0; e_j1[ne] = j1; e_w[ne] = w; e_k[ne] = k;
            e_r[ne] = r; e_q[ne] = q; e_s[ne] = st; e_m[ne] = m;
            ++ne;
        }
    }
    if (ne == 0) return 0;
    /* order by first row: Shell sort (insertion sort for small tables) */
    for (long a = 0; a < ne; ++a) order[a] = a;
    long gap = 1;
    while (gap < ne / 3) gap = 3 * gap + 1;
    for (; gap >= 1; gap /= 3) {
        for (long a = gap; a < ne; ++a) {
            const long t = order[a], key = e_j0[t];
            long b = a - gap;
            while (b >= 0 && e_j0[order[b]] > key) { order[b + gap] = order[b]; b -= gap; }
            order[b + gap] = t;
        }
    }
    /* scan lines upward with the active edge list, sorted by k */
    const int even_odd = rule[p] == 0;
    long nxt = 0, na = 0, j = e_j0[order[0]];
    while (nxt < ne || na > 0) {
        if (na == 0 && e_j0[order[nxt]] > j) j = e_j0[order[nxt]];
        while (nxt < ne && e_j0[order[nxt]] == j) {
            const long t = order[nxt++], key = e_k[t];
            long b = na - 1;
            while (b >= 0 && a_k[b] > key) {
                a_k[b + 1] = a_k[b]; a_r[b + 1] = a_r[b]; a_q[b + 1] = a_q[b]; a_s[b + 1] = a_s[b];
                a_m[b + 1] = a_m[b]; a_w[b + 1] = a_w[b]; a_j1[b + 1] = a_j1[b];
                --b;
            }
            ++b;
            a_k[b] = key; a_r[b] = e_r[t]; a_q[b] = e_q[t]; a_s[b] = e_s[t];
            a_m[b] = e_m[t]; a_w[b] = e_w[t]; a_j1[b] = e_j1[t];
            ++na;
        }
        long count = 0, start = 0, t = 0;
        int inside = 0;
        while (t < na) {
            const long k = a_k[t];
            while (t < na && a_k[t] == k) { count += a_w[t]; ++t; }
            const int now = even_odd ? (count & 1) == 1 : count != 0;
            if (now && !inside) start = k;
            else if (inside && !now) {
                const long a = max(start, 0L), b = min(k, width);
                if (a < b) EMIT(j, a, b);
            }
            inside = now;
        }
        /* next row: drop edges past their top, step the rest exactly, keep sorted */
        long kept = 0;
        for (long t2 = 0; t2 < na; ++t2) {
            const long j1 = a_j1[t2];
            if (j1 <= j + 1) continue;
            const long q = a_q[t2], st = a_s[t2], m = a_m[t2], w = a_w[t2];
            long k = a_k[t2] + q, r = a_r[t2] - st;
            if (r < 0) { k += 1; r += m; }
            long b = kept - 1;
            while (b >= 0 && a_k[b] > k) {
                a_k[b + 1] = a_k[b]; a_r[b + 1] = a_r[b]; a_q[b + 1] = a_q[b]; a_s[b + 1] = a_s[b];
                a_m[b + 1] = a_m[b]; a_w[b + 1] = a_w[b]; a_j1[b + 1] = a_j1[b];
                --b;
            }
            ++b;
            a_k[b] = k; a_r[b] = r; a_q[b] = q; a_s[b] = st; a_m[b] = m; a_w[b] = w; a_j1[b] = j1;
            ++kept;
        }
        na = kept;
        ++j;
    }
    return n;
}

/* fill: one work item per polygon; its spans go to slot[p] (room for bound[p],
 * an upper bound computed on the host) and their number to counts[p].  The
 * edge records use the scratch slots of the polygon's own vertices. */
__kernel void fill_spans(__global const long *X, __global const long *Y,
                         __global const long *cs, __global const long *ps, __global const uchar *rule,
                         const long width, const long height,
                         __global long *scratch, const long stride,
                         __global const long *slot, __global long *counts,
                         __global long *o_p, __global long *o_j, __global long *o_a, __global long *o_b)
{
    const long p = get_global_id(0);
    const long o = slot[p];
    counts[p] = scan_polygon(p, X, Y, cs, ps, rule, width, 0, height, 1, scratch, stride, cs[ps[p]],
                             o_p + o, o_j + o, o_a + o, o_b + o, 0, 0, 0);
}

/* compact: polygon p's counts[p] spans from slot[p] to their final offset offs[p]. */
__kernel void compact(__global const long *slot, __global const long *offs, __global const long *counts,
                      __global const long *i_p, __global const long *i_j, __global const long *i_a,
                      __global const long *i_b, __global long *o_p, __global long *o_j,
                      __global long *o_a, __global long *o_b)
{
    const long p = get_global_id(0);
    const long s = slot[p], d = offs[p];
    for (long t = 0; t < counts[p]; ++t) {
        o_p[d + t] = i_p[s + t]; o_j[d + t] = i_j[s + t]; o_a[d + t] = i_a[s + t]; o_b[d + t] = i_b[s + t];
    }
}

/* draw: work item b owns rows [b rows, (b + 1) rows) and paints every polygon's
 * spans in that band, in polygon order (later polygons on top, plain stores).
 * jrange[2p], jrange[2p + 1]: the rows polygon p can cover (a quick rejection). */
__kernel void draw_bands(__global const long *X, __global const long *Y,
                         __global const long *cs, __global const long *ps, __global const uchar *rule,
                         __global const long *jrange, const long n_poly,
                         const long width, const long height, const long rows,
                         __global long *scratch, const long stride, const long max_edges,
                         __global uchar *fb, __global const uchar *cols, const int bpp)
{
    const long b = get_global_id(0);
    const long r0 = b * rows, r1 = min(r0 + rows, height);
    for (long p = 0; p < n_poly; ++p) {
        if (jrange[2 * p + 1] <= r0 || jrange[2 * p] >= r1) continue;
        scan_polygon(p, X, Y, cs, ps, rule, width, r0, r1, 2, scratch, stride, b * max_edges,
                     0, 0, 0, 0, fb, cols, bpp);
    }
}
