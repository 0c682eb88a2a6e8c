/* The lighting equation on OpenCL (Angel & Shreiner 5.3-5.4, 5.7: the
 * Phong reflection model, distance attenuation, spotlights, emissive term):
 * the kernel of _lighting_numba.py, statement for statement, one work item
 * per point.  Dot products and lengths are summed (x + y) + z as NumPy's
 * reductions, nothing is contracted (FP_CONTRACT OFF, no -cl-mad-enable),
 * double precision (cl_khr_fp64).  Powers differ in the last bits: integer
 * exponents up to 256 by squaring (spow), others by the device's pow().
 *
 * Invalid rows (a non-finite point, a zero-length or non-finite normal)
 * lower `bad` to their index (atom_min), so the host reports the first. */

#pragma OPENCL FP_CONTRACT OFF
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#pragma OPENCL EXTENSION cl_khr_int64_extended_atomics : enable

/* x**y for x >= 0, y >= 0 (0**0 = 1).  PoCL's double pow() is a slow library
 * routine (300-600 ns a call, measured; NumPy's 15-20 ns), so an integer
 * exponent up to 256 (shininess 40, spot exponents) is raised by squaring:
 * at most 2 log2(y) products, relative error below (y - 1) 2**-53 <= 3e-14,
 * well inside the stated 1e-12; other exponents go to pow(). */
inline double spow(double x, double y)
{
    if (y <= 256.0 && y == (double)(long)y) {   /* y in [0, 256]: the conversion is exact */
        long e = (long)y;
        double r = 1.0, b = x;
        while (e > 0) {
            if (e & 1) r = r * b;
            e >>= 1;
            if (e > 0) b = b * b;
        }
        return r;
    }
    return pow(x, y);
}

/* finite, by the exponent bits (isfinite() is a call in PoCL) */
inline int finite(double x) { return (as_ulong(x) & 0x7FF0000000000000UL) != 0x7FF0000000000000UL; }

inline void light_one(const long i, __global const double *points, __global const double *normals,
                       __global const long *material,
                       __global const double *m_ambient, __global const double *m_diffuse,
                       __global const double *m_specular, __global const double *m_emissive,
                       __global const double *m_shininess,
                       const long n_lights, __global const long *kind,
                       __global const double *l_ambient, __global const double *l_diffuse,
                       __global const double *l_specular, __global const double *l_position,
                       __global const double *l_direction, __global const double *cos_cutoff,
                       __global const double *exponent, __global const double *attenuation,
                       const int blinn, const long bands, const double threshold,
                       volatile __global long *bad, __global double *restrict out, const long n_materials)
{
    const double px = points[3 * i], py = points[3 * i + 1], pz = points[3 * i + 2];
    double nx = normals[3 * i], ny = normals[3 * i + 1], nz = normals[3 * i + 2];
    const double nn = sqrt((nx * nx + ny * ny) + nz * nz);
    const long m = material[i];
    /* a bad row (the host names it: the shade stage's checks_rows) is lit as 0, its index never used */
    if (!(finite(px) && finite(py) && finite(pz)) || !(nn > 0.0 && finite(nn)) || m < 0 || m >= n_materials) {
        atom_min(bad, i);
        out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = 0.0;
        return;
    }
    nx = nx / nn; ny = ny / nn; nz = nz / nn;
    /* the view vector v = -p / |p| (zero at the eye) */
    const double de = sqrt((px * px + py * py) + pz * pz);
    double vx = 0.0, vy = 0.0, vz = 0.0;
    if (de > 0.0) { vx = -px / de; vy = -py / de; vz = -pz / de; }
    const double alpha = m_shininess[m];
    double c0 = m_emissive[3 * m], c1 = m_emissive[3 * m + 1], c2 = m_emissive[3 * m + 2];
    for (long k = 0; k < n_lights; ++k) {
        c0 += m_ambient[3 * m] * l_ambient[3 * k];
        c1 += m_ambient[3 * m + 1] * l_ambient[3 * k + 1];
        c2 += m_ambient[3 * m + 2] * l_ambient[3 * k + 2];
        const long kk = kind[k];
        if (kk == 0) continue;
        int at_light = 0;
        double lx, ly, lz, att;
        if (kk == 3) {   /* distant: l is against the travel direction */
            lx = -l_direction[3 * k]; ly = -l_direction[3 * k + 1]; lz = -l_direction[3 * k + 2];
            att = 1.0;
        } else {
            const double tx = l_position[3 * k] - px, ty = l_position[3 * k + 1] - py;
            const double tz = l_position[3 * k + 2] - pz;
            const double d = sqrt((tx * tx + ty * ty) + tz * tz);
            lx = ly = lz = 0.0;
            if (d > 0.0) { lx = tx / d; ly = ty / d; lz = tz / d; }
            else at_light = 1;
            att = 1.0 / ((attenuation[3 * k] + attenuation[3 * k + 1] * d) + attenuation[3 * k + 2] * d * d);
            if (kk == 2 && cos_cutoff[k] > -1.0) {   /* spot (cutoff 180: a point light), edge inclusive */
                const double cos_t = -((lx * l_direction[3 * k] + ly * l_direction[3 * k + 1])
                                       + lz * l_direction[3 * k + 2]);
                if (cos_t >= cos_cutoff[k]) att = att * spow(max(cos_t, 0.0), exponent[k]);
                else att = att * 0.0;
            }
        }
        const double ln = (lx * nx + ly * ny) + lz * nz;
        if (!(ln > 0.0) || at_light) continue;   /* one-sided: ambient and emissive only */
        double s;
        if (blinn) {
            double hx = lx + vx, hy = ly + vy, hz = lz + vz;
            const double hn = sqrt((hx * hx + hy * hy) + hz * hz);
            if (hn > 0.0) { hx = hx / hn; hy = hy / hn; hz = hz / hn; }
            else { hx = hy = hz = 0.0; }
            s = max((nx * hx + ny * hy) + nz * hz, 0.0);
        } else {
            const double two_ln = 2.0 * ln;
            const double rx = two_ln * nx - lx, ry = two_ln * ny - ly, rz = two_ln * nz - lz;
            s = max((rx * vx + ry * vy) + rz * vz, 0.0);
        }
        double spec = de > 0.0 ? spow(s, alpha) : 0.0;
        double dl = ln;
        if (bands > 0) {
            dl = min(ceil((double)bands * ln), (double)bands) / (double)bands;
            spec = spec >= threshold ? 1.0 : 0.0;
        }
        c0 += att * (m_diffuse[3 * m] * l_diffuse[3 * k] * dl + m_specular[3 * m] * l_specular[3 * k] * spec);
        c1 += att * (m_diffuse[3 * m + 1] * l_diffuse[3 * k + 1] * dl
                     + m_specular[3 * m + 1] * l_specular[3 * k + 1] * spec);
        c2 += att * (m_diffuse[3 * m + 2] * l_diffuse[3 * k + 2] * dl
                     + m_specular[3 * m + 2] * l_specular[3 * k + 2] * spec);
    }
    out[3 * i] = c0; out[3 * i + 1] = c1; out[3 * i + 2] = c2;
}

/* Work item g lights the points [g per, min(n, (g + 1) per)): contiguous runs
 * (a work-group of one each), which PoCL runs as plain scalar loops. */
__kernel void lighting(__global const double *points, __global const double *normals,
                       __global const long *material,
                       __global const double *m_ambient, __global const double *m_diffuse,
                       __global const double *m_specular, __global const double *m_emissive,
                       __global const double *m_shininess,
                       const long n_lights, __global const long *kind,
                       __global const double *l_ambient, __global const double *l_diffuse,
                       __global const double *l_specular, __global const double *l_position,
                       __global const double *l_direction, __global const double *cos_cutoff,
                       __global const double *exponent, __global const double *attenuation,
                       const int blinn, const long bands, const double threshold,
                       volatile __global long *bad, __global double *restrict out, const long n, const long per,
                       const long n_materials)
{
    const long end = min(n, (long)(get_global_id(0) + 1) * per);
    for (long i = get_global_id(0) * per; i < end; ++i)
        light_one(i, points, normals, material, m_ambient, m_diffuse, m_specular, m_emissive, m_shininess,
                  n_lights, kind, l_ambient, l_diffuse, l_specular, l_position, l_direction, cos_cutoff,
                  exponent, attenuation, blinn, bands, threshold, bad, out, n_materials);
}
