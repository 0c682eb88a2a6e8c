"""The lighting equation in Numba: one kernel shared by every Numba shade variant.

Computes what :func:`workbench.stages.shade.lighting` computes (Angel &
Shreiner 5.3, 5.4, 5.7: the Phong reflection model with distance
attenuation, spotlights and an emissive term), for a whole batch of points
in one ``prange`` loop (:func:`lighting_kernel`; batches under
:data:`PARALLEL_MIN` points run it on one thread).  Each point's colour is
independent of the others, so the result has the same bits on any number
of threads.  Per point and light, in the reference's order of operations:

* ``out = emissive``; per light ``out += ka La`` (every kind), then for
  point, spot and distant lights ``l``, the attenuation
  ``1 / ((a + b d) + (c d) d)`` (1 for distant lights), the spot factor
  ``max(cos t, 0) ** exponent`` inside the inclusive cone ``cos t >= cos
  cutoff`` (else 0), ``l.n``; when ``l.n > 0`` and the point is not at the
  light, ``out += att ((kd Ld) l.n + (ks Ls) spec)`` with
  ``spec = max(r.v, 0) ** a`` (Phong, ``r = (2 l.n) n - l``) or
  ``max(n.h, 0) ** a`` (Blinn-Phong, ``h = (l + v) / |l + v|``, 0 when
  ``l + v = 0``), and ``spec = 0`` for a point at the eye.  ``0 ** 0 = 1``.
* Dot products and lengths are summed ``(x + y) + z`` as NumPy's
  reductions do, and nothing is contracted into fused multiply-adds, so
  every decision (``l.n > 0``, the cone test, the toon bands) is taken on
  the same bits as the reference.  Two operations differ: NumPy's ``pow``
  (a SIMD routine) and LLVM's ``pow`` disagree in the last bit for about 5 %
  of arguments, and the spot's ``cos t`` is a BLAS dot product (with FMA)
  in the reference.  **Stated tolerance**: ``|got - want| <= 1e-12
  max(1, |want|)`` per channel (:data:`TOLERANCE`), for non-negative
  coefficients; measured differences are a few ulp.
* The kernel normalises the normal itself (``n / |n|``, the same operations
  as :func:`workbench.stages.shade.unit_normals`), after
  :func:`first_bad_row` has refused non-finite points and zero-length or
  non-finite normals.
* Toon mode (``bands > 0``, Lake et al. 2000): the diffuse factor ``l.n`` is
  replaced by ``min(ceil(bands l.n), bands) / bands`` and the specular
  factor by 1 if ``spec >= threshold`` else 0, exactly as
  ``workbench_plugins.shade.toon.toon_lighting``.

Complexity: O(N L) time, O(N) memory (the output), no temporaries.
Degenerate input: N = 0 returns an empty (0, 3) array; no lights gives the
emissive colour.

References: B. T. Phong, "Illumination for computer generated pictures",
CACM 18(6), 1975; J. F. Blinn, "Models of light reflection for computer
synthesized pictures", SIGGRAPH 1977; A. Lake et al., "Stylized rendering
techniques for scalable real-time 3D animation", NPAR 2000; Angel &
Shreiner 5.3-5.10.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from workbench.stages.shade import Lights, Materials

from ._common import point_error

#: Relative tolerance of the Numba lighting against the float64 reference.
TOLERANCE = 1e-12

#: Batches smaller than this run on one thread: waking the thread pool costs
#: more than it saves there (about 0.1 ms idle, and up to 0.1 s when other
#: processes keep the cores busy).  The bits are the same either way.
PARALLEL_MIN = 16384


@numba.njit(cache=True, nogil=True)
def first_bad_row(points, normals):
    """(row, what) of the first non-finite point (what 0) or zero-length /
    non-finite normal (what 1), or (-1, 0) when every row is valid."""
    for i in range(points.shape[0]):
        if not (math.isfinite(points[i, 0]) and math.isfinite(points[i, 1]) and math.isfinite(points[i, 2])):
            return i, 0
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        nn = math.sqrt((nx * nx + ny * ny) + nz * nz)
        if not (nn > 0.0 and math.isfinite(nn)):
            return i, 1
    return -1, 0


@numba.njit(cache=True, nogil=True, parallel=True)
def lighting_kernel(points, normals, material, m_ambient, m_diffuse, m_specular, m_emissive, m_shininess,
                    kind, l_ambient, l_diffuse, l_specular, l_position, l_direction, cos_cutoff, exponent,
                    attenuation, blinn, bands, threshold, out):
    """Light every point into ``out`` (N, 3), in parallel over the points;
    ``blinn`` selects n.h, ``bands > 0`` toon mode."""
    n_lights = kind.shape[0]
    for i in numba.prange(points.shape[0]):
        m = material[i]
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        nn = math.sqrt((nx * nx + ny * ny) + nz * nz)
        nx, ny, nz = nx / nn, ny / nn, nz / nn
        # the view vector v = -p / |p| (zero at the eye)
        de = math.sqrt((px * px + py * py) + pz * pz)
        vx = vy = vz = 0.0
        if de > 0.0:
            vx, vy, vz = -px / de, -py / de, -pz / de
        alpha = m_shininess[m]
        c0, c1, c2 = m_emissive[m, 0], m_emissive[m, 1], m_emissive[m, 2]
        for k in range(n_lights):
            c0 += m_ambient[m, 0] * l_ambient[k, 0]
            c1 += m_ambient[m, 1] * l_ambient[k, 1]
            c2 += m_ambient[m, 2] * l_ambient[k, 2]
            kk = kind[k]
            if kk == 0:
                continue
            at_light = False
            if kk == 3:  # distant: l is against the travel direction
                lx, ly, lz = -l_direction[k, 0], -l_direction[k, 1], -l_direction[k, 2]
                att = 1.0
            else:
                tx, ty, tz = l_position[k, 0] - px, l_position[k, 1] - py, l_position[k, 2] - pz
                d = math.sqrt((tx * tx + ty * ty) + tz * tz)
                lx = ly = lz = 0.0
                if d > 0.0:
                    lx, ly, lz = tx / d, ty / d, tz / d
                else:
                    at_light = True
                att = 1.0 / ((attenuation[k, 0] + attenuation[k, 1] * d) + attenuation[k, 2] * d * d)
                if kk == 2 and cos_cutoff[k] > -1.0:  # spot (cutoff 180: a point light): cos t = (-l).direction, the cone's edge inclusive
                    cos_t = -((lx * l_direction[k, 0] + ly * l_direction[k, 1]) + lz * l_direction[k, 2])
                    if cos_t >= cos_cutoff[k]:
                        att = att * (max(cos_t, 0.0) ** exponent[k])
                    else:
                        att = att * 0.0
            ln = (lx * nx + ly * ny) + lz * nz
            if not (ln > 0.0) or at_light:
                continue  # one-sided: only the ambient and emissive terms
            if blinn:
                hx, hy, hz = lx + vx, ly + vy, lz + vz
                hn = math.sqrt((hx * hx + hy * hy) + hz * hz)
                if hn > 0.0:
                    hx, hy, hz = hx / hn, hy / hn, hz / hn
                else:
                    hx = hy = hz = 0.0
                s = max((nx * hx + ny * hy) + nz * hz, 0.0)
            else:
                two_ln = 2.0 * ln
                rx, ry, rz = two_ln * nx - lx, two_ln * ny - ly, two_ln * nz - lz
                s = max((rx * vx + ry * vy) + rz * vz, 0.0)
            spec = s ** alpha if de > 0.0 else 0.0
            dl = ln
            if bands > 0:
                dl = min(math.ceil(bands * ln), float(bands)) / bands
                spec = 1.0 if spec >= threshold else 0.0
            c0 += att * (m_diffuse[m, 0] * l_diffuse[k, 0] * dl + m_specular[m, 0] * l_specular[k, 0] * spec)
            c1 += att * (m_diffuse[m, 1] * l_diffuse[k, 1] * dl + m_specular[m, 1] * l_specular[k, 1] * spec)
            c2 += att * (m_diffuse[m, 2] * l_diffuse[k, 2] * dl + m_specular[m, 2] * l_specular[k, 2] * spec)
        out[i, 0] = c0
        out[i, 1] = c1
        out[i, 2] = c2


def _f64(a):
    return np.ascontiguousarray(a, dtype=np.float64)


def numba_lighting(points, normals, material, materials: Materials, lights: Lights, reflection: str,
                   bands: int = 0, threshold: float = 0.5) -> np.ndarray:
    """Validate the rows, then run :func:`lighting_kernel`; returns (N, 3) float64.

    ``points`` and ``normals`` (N, 3) float64, ``material`` (N,) int64 as the
    stage boundary passes them; normals need not be unit (they are
    normalised in the kernel).  A non-finite point or a zero-length normal
    raises ``InputError`` naming ``points`` or ``normals``.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    material = np.ascontiguousarray(material, dtype=np.int64)
    out = np.empty((points.shape[0], 3), dtype=np.float64)
    if points.shape[0] == 0:
        return out
    bad, what = first_bad_row(points, normals)
    if bad >= 0:
        raise point_error(points, normals, int(bad), int(what))
    m, L = materials, lights
    threads = numba.get_num_threads()
    if points.shape[0] < PARALLEL_MIN and threads > 1:
        numba.set_num_threads(1)  # this thread's setting only; restored below
    try:
        lighting_kernel(points, normals, material,
                        _f64(m.ambient), _f64(m.diffuse), _f64(m.specular), _f64(m.emissive), _f64(m.shininess),
                        np.ascontiguousarray(L.kind, dtype=np.int64), _f64(L.ambient), _f64(L.diffuse),
                        _f64(L.specular), _f64(L.position), _f64(L.direction), _f64(L.cos_cutoff),
                        _f64(L.exponent), _f64(L.attenuation).reshape(-1, 3),
                        reflection == "blinn", int(bands), float(threshold), out)
    finally:
        if numba.get_num_threads() != threads:
            numba.set_num_threads(threads)
    return out


class NumbaLighting:
    """Base of the Numba shade variants: ``light`` runs the shared kernel.

    Subclasses set ``frequency``; toon sets ``bands`` and ``threshold``.
    ``tolerance`` is :data:`TOLERANCE`; ``reference_lighting`` is the readable
    function the output matches (the stage's ``lighting``).
    """

    frequency = "fragment"
    tolerance = TOLERANCE
    bands = 0
    threshold = 0.5

    @property
    def reference_lighting(self):
        from workbench.stages.shade import lighting

        return lighting

    def light(self, points, normals, material, materials: Materials, lights: Lights,
              reflection: str = "phong") -> np.ndarray:
        return numba_lighting(points, normals, material, materials, lights, reflection, self.bands,
                              self.threshold)
