/* Shared by bresenham.cl and dda.cl (prepended by the host): integer
 * helpers, and the ordered-write machinery of the draw kernels.
 *
 * Frame buffers are seen as bytes: a pixel is `bpp` = channels x itemsize
 * bytes, and a segment's colour is `bpp` bytes of the (N, C) colour array
 * in the buffer's dtype, so one kernel serves every dtype (uint8, float32,
 * bool ...) and writes exactly the bytes NumPy would.
 *
 * "Later segments overwrite earlier ones" is kept race-free in two ways:
 * bands (draw kernels that own a horizontal band of rows each, loop over
 * the segments in order and write only inside their band: plain stores,
 * no atomics), or an owner buffer (one int per pixel, atomic_max of the
 * segment index, then `resolve` copies each pixel's last segment's colour). */

#pragma OPENCL FP_CONTRACT OFF

/* floor(a / b) and ceil(a / b) for b > 0, as Python's // (C's / truncates). */
inline long floordiv(long a, long b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
inline long ceildiv(long a, long b) { return -floordiv(-a, b); }

inline void put_pixel(__global uchar *fb, __global const uchar *cols, long k, int bpp, long pix)
{
    __global uchar *dst = fb + pix * bpp;
    __global const uchar *src = cols + k * bpp;
    if (bpp == 3) { dst[0] = src[0]; dst[1] = src[1]; dst[2] = src[2]; }
    else if (bpp == 4) { *(__global uint *)dst = *(__global const uint *)src; }
    else { for (int b = 0; b < bpp; ++b) dst[b] = src[b]; }
}

/* One work item per pixel: the colour of the last segment that drew it. */
__kernel void resolve(__global const int *owner, __global uchar *fb, __global const uchar *cols, const int bpp)
{
    const size_t pix = get_global_id(0);
    const int k = owner[pix];
    if (k >= 0) put_pixel(fb, cols, k, bpp, pix);
}
