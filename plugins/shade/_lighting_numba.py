"""The lighting equation in Numba: one kernel shared by every Numba shade variant.

Computes what :func:`workbench.stages.shade.lighting` computes (Angel &
Shreiner 5.3, 5.4, 5.7: the Phong reflection model with distance
attenuation, spotlights and an emissive term), for a whole batch of points
in one ``prange`` loop (:func:`lighting_kernel`; batches under
``workbench.render3d._kernels.PARALLEL_MIN`` points run it on one thread).  Each point's colour is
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
  of arguments (and an integer shininess up to 128 is raised by repeated
  squaring, :func:`_power`: within about n ulp; not in toon mode), and the
  spot's ``cos t`` is a BLAS dot product (with FMA) in the reference.  **Stated tolerance**: ``|got - want| <= 1e-12
  max(1, |want|)`` per channel (:data:`TOLERANCE`), for non-negative
  coefficients; measured differences are below 1e-13 (shininess 32: 1.3e-14,
  mostly the amplification of r.v's last bit by the exponent).
* The kernel normalises the normal itself (``n / |n|``, the same operations
  as :func:`workbench.stages.shade.unit_normals`), after
  :func:`first_bad_row` has found no non-finite point, zero-length or
  non-finite normal or material index out of range (the variants set
  ``checks_rows``: ``light`` returns None and the stage boundary names the
  argument).
* Toon mode (``bands > 0``, Lake et al. 2000): the diffuse factor ``l.n`` is
  replaced by ``min(ceil(bands l.n), bands) / bands`` and the specular
  factor by 1 if ``spec >= threshold`` else 0, exactly as
  ``workbench_plugins.shade.toon.toon_lighting``.

* :func:`light_point` is the equation at one point, inlined both into
  :func:`lighting_kernel` and into the raster backend's fused per-tile
  shading (``edge_function_numba.resolve_image``), so the two give the
  same bits; :meth:`NumbaLighting.lighting_arrays` hands a fused kernel its
  arguments.  Without a specular colour (ks Ls = 0, Lambert) neither the
  view vector nor the power is computed (the term is 0 either way).
* :func:`sun_lighting` is :func:`light_point` for the commonest case, one
  distant light, Phong's r.v, no bands and one integer shininess
  (:func:`one_sun` decides), written as passes over a batch of points with
  selects instead of branches (the same operations in the same order: the
  same bits, tested in tests/test_render3d_fastpaths.py), so consecutive
  points' square roots and divisions overlap instead of forming one
  dependency chain per point: :func:`sun_lighting_kernel` (per vertex,
  about 0.82 -> 0.57 ms for 41k vertices) and the raster backend's Phong
  tiles use it.

Complexity: O(N L) time, O(N) memory (the output), no temporaries
(sun_lighting_kernel: O(1) scratch per chunk of SUN_CHUNK points).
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


#: Relative tolerance of the Numba lighting against the float64 reference.
TOLERANCE = 1e-12

#: Integer shininess up to this is raised by repeated squaring (:func:`_power`)
#: rather than by ``pow`` (not in toon mode, whose highlight threshold is
#: decided on the reference's bits).
POWER_BY_SQUARING_MAX = 128.0

@numba.njit(cache=True, nogil=True)
def first_bad_row(points, normals, material, n_materials):
    """(row, what) of the first non-finite point (what 0), zero-length /
    non-finite normal (what 1) or material index outside [0, n_materials)
    (what 2), or (-1, 0) when every row is valid."""
    for i in range(points.shape[0]):
        if not (math.isfinite(points[i, 0]) and math.isfinite(points[i, 1]) and math.isfinite(points[i, 2])):
            return i, 0
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        nn = math.sqrt((nx * nx + ny * ny) + nz * nz)
        if not (nn > 0.0 and math.isfinite(nn)):
            return i, 1
        if not (0 <= material[i] < n_materials):
            return i, 2
    return -1, 0


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _power(x, n):
    """x ** n for an integer n >= 0 by repeated squaring (0 ** 0 = 1): a
    few multiplications instead of a call to pow.  Relative error at most
    about n ulp (n <= :data:`POWER_BY_SQUARING_MAX`: below 3e-14), within
    :data:`TOLERANCE`."""
    result = 1.0
    while n:
        if n & 1:
            result *= x
        x *= x
        n >>= 1
    return result


@numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")
def light_point(px, py, pz, nx, ny, nz, m, m_ambient, m_diffuse, m_specular, m_emissive, m_shininess,
                kind, l_ambient, l_diffuse, l_specular, l_position, l_direction, cos_cutoff, exponent,
                attenuation, blinn, bands, threshold):
    """The lighting equation at one point p with normal n (any non-zero
    length: normalised here) and material m: (r, g, b).  Shared by
    :func:`lighting_kernel` and the fused raster-and-shade kernel
    (``workbench_plugins.raster.edge_function_numba``), so both give the same bits."""
    n_lights = kind.shape[0]
    nn = math.sqrt((nx * nx + ny * ny) + nz * nz)
    nx, ny, nz = nx / nn, ny / nn, nz / nn
    # the view vector v = -p / |p| (zero at the eye), computed when a specular term needs it
    de = vx = vy = vz = 0.0
    have_v = False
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
        ks0, ks1, ks2 = m_specular[m, 0] * l_specular[k, 0], m_specular[m, 1] * l_specular[k, 1], \
            m_specular[m, 2] * l_specular[k, 2]
        # no specular colour (Lambert): no view vector, no power; (ks Ls) spec is 0 either way, spec being finite
        spec = 0.0
        if ks0 != 0.0 or ks1 != 0.0 or ks2 != 0.0:
            if not have_v:
                de = math.sqrt((px * px + py * py) + pz * pz)
                if de > 0.0:
                    vx, vy, vz = -px / de, -py / de, -pz / de
                have_v = True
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
            if de > 0.0:
                if bands == 0 and alpha == math.floor(alpha) and 0.0 <= alpha <= POWER_BY_SQUARING_MAX:
                    spec = _power(s, np.int64(alpha))
                else:
                    spec = s ** alpha
        dl = ln
        if bands > 0:
            dl = min(math.ceil(bands * ln), float(bands)) / bands
            spec = 1.0 if spec >= threshold else 0.0
        c0 += att * (m_diffuse[m, 0] * l_diffuse[k, 0] * dl + ks0 * spec)
        c1 += att * (m_diffuse[m, 1] * l_diffuse[k, 1] * dl + ks1 * spec)
        c2 += att * (m_diffuse[m, 2] * l_diffuse[k, 2] * dl + ks2 * spec)
    return c0, c1, c2


@numba.njit(cache=True, nogil=True, error_model="numpy")
def sun_lighting(gx, gy, gz, fnx, fny, fnz, mat, n, m_ambient, m_diffuse, m_specular, m_emissive, power_n, sun,
                 scratch, c, unit=False):
    """:func:`light_point` for rows 0..n-1 (eye-space points g, normals n of
    any non-zero length, material index ``mat``) under one distant light,
    Phong's r.v, no toon bands and every material's shininess the integer
    ``power_n`` (see :func:`one_sun`; ``sun``: -direction, ambient, diffuse,
    specular of the light): the colours into c (3, >= n).  The same
    arithmetic in the same order, as passes without data-dependent branches
    (an unselected branch's value is computed and dropped), so consecutive
    rows' square roots and divisions overlap (and LLVM may vectorise them);
    the power by squaring takes one pass per squaring.  ``scratch``
    (4, >= n) float64.  ``unit`` (the fused Phong raster's call): the normals
    are unit already and are not normalised again, and the view vector is
    ``p * (-1 / |p|)`` (one division instead of three): the same up to the
    last bit, not the same bits.  With one material (``m_ambient`` of one
    row: every valid index is 0, ``mat`` is not read) its terms are taken
    out of the last pass, which then has no gathers and vectorises: the
    same bits, the fused Phong kernel on the 1024^2 icosphere 30.1 -> 27.0
    ms on one thread."""
    lx, ly, lz = sun[0], sun[1], sun[2]
    fln, fsb, fpw, fok = scratch[0], scratch[1], scratch[2], scratch[3]
    for p in range(n):  # up to the specular base s = max(r.v, 0)
        nx, ny, nz = fnx[p], fny[p], fnz[p]
        if not unit:
            nn = math.sqrt((nx * nx + ny * ny) + nz * nz)
            nx, ny, nz = nx / nn, ny / nn, nz / nn
        px, py, pz = gx[p], gy[p], gz[p]
        ln = (lx * nx + ly * ny) + lz * nz
        de = math.sqrt((px * px + py * py) + pz * pz)
        has_v = de > 0.0
        if unit:
            ide = -1.0 / de if has_v else 0.0
            vx, vy, vz = px * ide, py * ide, pz * ide
        else:
            vx = -px / de if has_v else 0.0
            vy = -py / de if has_v else 0.0
            vz = -pz / de if has_v else 0.0
        two_ln = 2.0 * ln
        rx, ry, rz = two_ln * nx - lx, two_ln * ny - ly, two_ln * nz - lz
        fln[p] = ln
        fsb[p] = max((rx * vx + ry * vy) + rz * vz, 0.0)
        fpw[p] = 1.0
        fok[p] = 1.0 if has_v else 0.0
    k = power_n  # _power, one step for every row at a time
    while k:
        if k & 1:
            for p in range(n):
                fpw[p] *= fsb[p]
        for p in range(n):
            fsb[p] *= fsb[p]
        k >>= 1
    if m_ambient.shape[0] == 1:  # one material (every valid index is 0): its terms once, a pass LLVM vectorises
        c0 = m_emissive[0, 0] + m_ambient[0, 0] * sun[3]
        c1 = m_emissive[0, 1] + m_ambient[0, 1] * sun[4]
        c2 = m_emissive[0, 2] + m_ambient[0, 2] * sun[5]
        ks0, ks1, ks2 = m_specular[0, 0] * sun[9], m_specular[0, 1] * sun[10], m_specular[0, 2] * sun[11]
        kd0, kd1, kd2 = m_diffuse[0, 0] * sun[6], m_diffuse[0, 1] * sun[7], m_diffuse[0, 2] * sun[8]
        any_s = ks0 != 0.0 or ks1 != 0.0 or ks2 != 0.0
        for p in range(n):
            ln = fln[p]
            spec = fpw[p] if any_s and fok[p] != 0.0 else 0.0
            d0 = c0 + 1.0 * (kd0 * ln + ks0 * spec)
            d1 = c1 + 1.0 * (kd1 * ln + ks1 * spec)
            d2 = c2 + 1.0 * (kd2 * ln + ks2 * spec)
            lit_side = ln > 0.0
            c[0, p] = d0 if lit_side else c0
            c[1, p] = d1 if lit_side else c1
            c[2, p] = d2 if lit_side else c2
        return
    for p in range(n):
        m = mat[p]
        ln = fln[p]
        c0 = m_emissive[m, 0] + m_ambient[m, 0] * sun[3]
        c1 = m_emissive[m, 1] + m_ambient[m, 1] * sun[4]
        c2 = m_emissive[m, 2] + m_ambient[m, 2] * sun[5]
        ks0, ks1, ks2 = m_specular[m, 0] * sun[9], m_specular[m, 1] * sun[10], m_specular[m, 2] * sun[11]
        has_s = (ks0 != 0.0 or ks1 != 0.0 or ks2 != 0.0) and fok[p] != 0.0
        spec = fpw[p] if has_s else 0.0
        d0 = c0 + 1.0 * (m_diffuse[m, 0] * sun[6] * ln + ks0 * spec)
        d1 = c1 + 1.0 * (m_diffuse[m, 1] * sun[7] * ln + ks1 * spec)
        d2 = c2 + 1.0 * (m_diffuse[m, 2] * sun[8] * ln + ks2 * spec)
        lit_side = ln > 0.0
        c[0, p] = d0 if lit_side else c0
        c[1, p] = d1 if lit_side else c1
        c[2, p] = d2 if lit_side else c2


#: Rows per chunk of :func:`sun_lighting_kernel` (its scratch stays in L1/L2).
SUN_CHUNK = 1024


@numba.njit(cache=True, nogil=True, parallel=True)
def sun_lighting_kernel(points, normals, material, m_ambient, m_diffuse, m_specular, m_emissive, power_n, sun,
                        out):
    """:func:`lighting_kernel` (the same bits) for the lighting :func:`one_sun`
    accepts, by :func:`sun_lighting` over chunks of :data:`SUN_CHUNK` rows."""
    n_all = points.shape[0]
    for ch in numba.prange((n_all + SUN_CHUNK - 1) // SUN_CHUNK):
        r0 = ch * SUN_CHUNK
        n = min(SUN_CHUNK, n_all - r0)
        g = np.empty((7, n))
        for p in range(n):
            for a in range(3):
                g[a, p] = points[r0 + p, a]
                g[3 + a, p] = normals[r0 + p, a]
        c = np.empty((3, n))
        sun_lighting(g[0], g[1], g[2], g[3], g[4], g[5], material[r0:r0 + n], n, m_ambient, m_diffuse, m_specular,
                     m_emissive, power_n, sun, np.empty((4, n)), c)
        for p in range(n):
            out[r0 + p, 0], out[r0 + p, 1], out[r0 + p, 2] = c[0, p], c[1, p], c[2, p]


@numba.njit(cache=True, nogil=True, parallel=True)
def sun_diffuse_kernel(points, normals, material, m_ambient, m_diffuse, m_specular, m_emissive, sun, out):
    """:func:`sun_lighting_kernel` (the same bits) when no material has a
    specular part under the light (every ``m_specular * sun[9:12]`` is 0:
    Lambert, as the Gouraud benchmark scenes): the specular term is
    ``ks * 0.0`` whatever r.v is, so the view vector, r.v and its power are
    not computed (one square root and three divisions a row instead of two
    and six, no power passes).  Checks the rows as it goes: returns how
    many :func:`first_bad_row` would refuse (then ``out`` is invalid), so
    valid input takes one pass instead of two (material indices included:
    one out of range is counted and material 0 used in its place)."""
    lx, ly, lz = sun[0], sun[1], sun[2]
    n_materials = m_ambient.shape[0]
    bad = 0
    for p in numba.prange(points.shape[0]):
        nx, ny, nz = normals[p, 0], normals[p, 1], normals[p, 2]
        nn = math.sqrt((nx * nx + ny * ny) + nz * nz)
        m = material[p]
        in_range = 0 <= m < n_materials
        if not (math.isfinite(points[p, 0]) and math.isfinite(points[p, 1]) and math.isfinite(points[p, 2])
                and nn > 0.0 and math.isfinite(nn) and in_range):
            bad += 1
        m = m if in_range else 0
        nx, ny, nz = nx / nn, ny / nn, nz / nn
        ln = (lx * nx + ly * ny) + lz * nz
        c0 = m_emissive[m, 0] + m_ambient[m, 0] * sun[3]
        c1 = m_emissive[m, 1] + m_ambient[m, 1] * sun[4]
        c2 = m_emissive[m, 2] + m_ambient[m, 2] * sun[5]
        ks0, ks1, ks2 = m_specular[m, 0] * sun[9], m_specular[m, 1] * sun[10], m_specular[m, 2] * sun[11]
        spec = 0.0
        d0 = c0 + 1.0 * (m_diffuse[m, 0] * sun[6] * ln + ks0 * spec)
        d1 = c1 + 1.0 * (m_diffuse[m, 1] * sun[7] * ln + ks1 * spec)
        d2 = c2 + 1.0 * (m_diffuse[m, 2] * sun[8] * ln + ks2 * spec)
        lit_side = ln > 0.0
        out[p, 0] = d0 if lit_side else c0
        out[p, 1] = d1 if lit_side else c1
        out[p, 2] = d2 if lit_side else c2
    return bad


def one_sun(light: tuple) -> tuple[int, np.ndarray]:
    """(power_n, sun) of :func:`sun_lighting` for the :func:`lighting_arrays`
    tuple ``light``: the shininess n and (-direction, ambient, diffuse,
    specular) (12,) of its one distant light when the lighting is Phong's
    r.v with no toon bands and every material's shininess is one integer in
    [0, POWER_BY_SQUARING_MAX] (light_point then uses _power), else (-1, zeros)."""
    shininess, kind, l_ambient, l_diffuse, l_specular, l_direction = (light[4], light[5], light[6], light[7],
                                                                      light[8], light[10])
    blinn, bands = light[14], light[15]
    sun = np.zeros(12)
    if kind.shape[0] != 1 or kind[0] != 3 or blinn or bands != 0 or shininess.size == 0:
        return -1, sun
    alpha = float(shininess[0])
    if not (np.all(shininess == alpha) and alpha == np.floor(alpha) and 0.0 <= alpha <= POWER_BY_SQUARING_MAX):
        return -1, sun
    sun[0:3] = -l_direction[0]
    sun[3:6], sun[6:9], sun[9:12] = l_ambient[0], l_diffuse[0], l_specular[0]
    return int(alpha), sun


@numba.njit(cache=True, nogil=True, parallel=True)
def lighting_kernel(points, normals, material, m_ambient, m_diffuse, m_specular, m_emissive, m_shininess,
                    kind, l_ambient, l_diffuse, l_specular, l_position, l_direction, cos_cutoff, exponent,
                    attenuation, blinn, bands, threshold, out):
    """Light every point into ``out`` (N, 3), in parallel over the points;
    ``blinn`` selects n.h, ``bands > 0`` toon mode."""
    for i in numba.prange(points.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = light_point(
            points[i, 0], points[i, 1], points[i, 2], normals[i, 0], normals[i, 1], normals[i, 2], material[i],
            m_ambient, m_diffuse, m_specular, m_emissive, m_shininess, kind, l_ambient, l_diffuse, l_specular,
            l_position, l_direction, cos_cutoff, exponent, attenuation, blinn, bands, threshold)


def _f64(a):
    return np.ascontiguousarray(a, dtype=np.float64)


def lighting_arrays(materials: Materials, lights: Lights, reflection: str, bands: int = 0,
                    threshold: float = 0.5) -> tuple:
    """The material, light and model arguments of :func:`light_point` (and
    :func:`lighting_kernel`) after the point's own, as contiguous arrays and scalars."""
    m, L = materials, lights
    return (_f64(m.ambient), _f64(m.diffuse), _f64(m.specular), _f64(m.emissive), _f64(m.shininess),
            np.ascontiguousarray(L.kind, dtype=np.int64), _f64(L.ambient), _f64(L.diffuse),
            _f64(L.specular), _f64(L.position), _f64(L.direction), _f64(L.cos_cutoff),
            _f64(L.exponent), _f64(L.attenuation).reshape(-1, 3),
            reflection == "blinn", int(bands), float(threshold))


def numba_lighting(points, normals, material, materials: Materials, lights: Lights, reflection: str,
                   bands: int = 0, threshold: float = 0.5) -> np.ndarray | None:
    """Check the rows, then run :func:`lighting_kernel`; returns (N, 3) float64,
    or None when a row is invalid (the stage boundary then names it: the
    variants set ``checks_rows``).

    ``points`` and ``normals`` (N, 3) float64, ``material`` (N,) int64 as the
    stage boundary passes them; normals need not be unit (they are
    normalised in the kernel).  Invalid rows: a non-finite point, a normal
    of zero or non-finite length, a material index outside
    ``[0, materials.n)`` (never used to index).  The diffuse-only kernel
    checks them in its own pass; the others after one :func:`first_bad_row` pass.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    material = np.ascontiguousarray(material, dtype=np.int64)
    out = np.empty((points.shape[0], 3), dtype=np.float64)
    if points.shape[0] == 0:
        return out
    arrays = lighting_arrays(materials, lights, reflection, bands, threshold)
    power_n, sun = one_sun(arrays)
    diffuse_only = power_n >= 0 and not np.any(arrays[2] * sun[9:12])  # one distant light, no specular part
    if not diffuse_only:  # (the diffuse kernel checks the rows itself)
        bad, what = first_bad_row(points, normals, material, materials.n)
        if bad >= 0:
            return None
    from workbench.render3d._kernels import threads_for  # small batches on one thread

    with threads_for(points.shape[0]):
        if diffuse_only:
            if sun_diffuse_kernel(points, normals, material, *arrays[:4], sun, out):
                return None
        elif power_n >= 0:  # one distant light: the branch-free passes, the same bits
            sun_lighting_kernel(points, normals, material, *arrays[:4], power_n, sun, out)
        else:
            lighting_kernel(points, normals, material, *arrays, out)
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
    #: The rows are checked in the kernel's pass (``light`` returns None on an
    #: invalid one), not by the stage boundary's NumPy scans (about 5 ms for
    #: the terrain's 500k vertices): see workbench.stages.shade.
    checks_rows = True

    @property
    def reference_lighting(self):
        from workbench.stages.shade import lighting

        return lighting

    def light(self, points, normals, material, materials: Materials, lights: Lights,
              reflection: str = "phong") -> np.ndarray | None:
        """The colours (N, 3), or None when a row is invalid (``checks_rows``:
        the boundary then raises the InputError naming it)."""
        return numba_lighting(points, normals, material, materials, lights, reflection, self.bands,
                              self.threshold)

    def lighting_arrays(self, materials: Materials, lights: Lights, reflection: str = "phong") -> tuple:
        """The arguments of :func:`light_point` after the point's own, for a
        fused kernel that lights fragments itself (the same bits as :meth:`light`)."""
        return lighting_arrays(materials, lights, reflection, self.bands, self.threshold)
