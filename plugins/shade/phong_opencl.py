"""Phong shading, OpenCL backend, and the OpenCL lighting shared by every OpenCL shade variant (issue 5).

Phong shading (Angel & Shreiner 5.5, 5.10; frequency ``"fragment"``):
eye positions and normals interpolated by the pipeline, the normal
renormalised and the lighting equation evaluated per fragment.  Flat
(:mod:`.flat_opencl`) and Gouraud (:mod:`.gouraud_opencl`) use the same
kernel at their frequencies.

The kernel (``lighting.cl``) restates ``_lighting_numba.lighting_kernel``
in OpenCL C, one work item per point, in the reference's order of
operations (:func:`workbench.stages.shade.lighting`): ambient (never
attenuated), diffuse ``max(l.n, 0)``, specular Phong ``max(r.v, 0)**a``
or Blinn-Phong ``max(n.h, 0)**a`` (zero when ``l.n <= 0``, ``0**0 = 1``),
attenuation ``1 / ((a + b d) + (c d) d)``, the spot factor
``max(cos t, 0)**e`` inside the inclusive cone, emissive term; no diffuse
or specular term for a point at the light, no specular at the eye.  Dot
products are summed ``(x + y) + z``; the source has ``#pragma OPENCL
FP_CONTRACT OFF`` and is built without ``-cl-mad-enable`` or fast-math, in
double precision (``cl_khr_fp64``; a device without it is refused).

**Stated tolerance**: ``|got - want| <= 1e-12 max(1, |want|)`` per channel
against the reference (``tolerance``), the Numba twin's.  Everything but
the powers is the same operations on the same bits.  Powers: PoCL's double
``pow()`` is a slow library routine (300-600 ns a call, measured, against
NumPy's 15-20 ns; it made this kernel 3-5x slower than the Numba twin), so
integer exponents up to 256 (shininess 40, most spot exponents) are raised
by repeated squaring, relative error below ``(y - 1) 2**-53 <= 3e-14``;
other exponents use ``pow()``.  Measured on 200k random points with five
lights: 96-98 % of the channels equal the Numba twin's bit for bit, the
rest within 10 ulp (largest relative difference 7e-16).

Bad input: the kernel flags a non-finite point or a zero-length /
non-finite normal by ``atom_min`` of its row into one counter, and the host
raises the references' ``InputError`` naming ``points`` or ``normals`` for
the first such row.  Degenerate input: N = 0 returns (0, 3) without
touching OpenCL; no lights gives the emissive colour.

Complexity: O(N L) work, O(N) memory.  References: B. T. Phong,
"Illumination for computer generated pictures", CACM 18(6), 1975; J. F.
Blinn, "Models of light reflection for computer synthesized pictures",
SIGGRAPH 1977; Angel & Shreiner 5.3-5.10.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from workbench import opencl as ocl
from workbench.errors import VariantUnavailableError
from workbench.stages.shade import Lights, Materials


_HERE = Path(__file__).resolve().parent

#: Relative tolerance of the OpenCL lighting against the float64 reference.
TOLERANCE = 1e-12
#: Fewest points per work item (each work item lights a contiguous run).
RUN = 1024


def _f64(a):
    return np.ascontiguousarray(a, dtype=np.float64)


class OpenCLLighting:
    """Base of the OpenCL shade variants: ``light`` runs ``lighting.cl``.

    Subclasses set ``frequency``.  ``tolerance`` is :data:`TOLERANCE`;
    ``reference_lighting`` is the readable function the output matches.
    """

    frequency = "fragment"
    tolerance = TOLERANCE
    bands = 0
    threshold = 0.5
    #: The kernel checks every row (finite point, normal of finite non-zero
    #: length, material index in range) in its own pass and ``light``
    #: returns None on a bad one: the stage boundary skips its NumPy scans
    #: and names the argument only then (workbench.stages.shade).
    checks_rows = True

    def __init__(self):
        self.kernels = ocl.Kernels(_HERE / "lighting.cl")
        self._first = True

    @property
    def name(self) -> str:
        return f"shade/{type(self).__module__.rsplit('.', 1)[-1].replace('_opencl', '')}@opencl"

    @property
    def reference_lighting(self):
        from workbench.stages.shade import lighting

        return lighting

    def light(self, points, normals, material, materials: Materials, lights: Lights,
              reflection: str = "phong") -> np.ndarray | None:
        """(N, 3) unclamped linear RGB of the lighting equation at every point,
        or None when a row is invalid (``checks_rows``: the stage boundary
        then raises the InputError naming it)."""
        points = np.ascontiguousarray(points, dtype=np.float64)
        normals = np.ascontiguousarray(normals, dtype=np.float64)
        material = np.ascontiguousarray(material, dtype=np.int64)
        n = points.shape[0]
        out = np.empty((n, 3), dtype=np.float64)
        if n == 0:
            return out
        t0 = time.perf_counter()
        k = self.kernels
        ctx, queue = k.context, k.queue
        for need in ("cl_khr_fp64", "cl_khr_int64_extended_atomics"):
            if need not in k.device.extensions:
                raise VariantUnavailableError(f"the OpenCL device lacks {need} (double precision lighting, "
                                              "64-bit atomics for the bad-row report)")
        m, L = materials, lights
        host = [points, normals, material, _f64(m.ambient), _f64(m.diffuse), _f64(m.specular),
                _f64(m.emissive), _f64(m.shininess)]
        lh = [np.ascontiguousarray(L.kind, dtype=np.int64), _f64(L.ambient), _f64(L.diffuse),
              _f64(L.specular), _f64(L.position), _f64(L.direction), _f64(L.cos_cutoff),
              _f64(L.exponent), _f64(L.attenuation).reshape(-1, 3)]
        bad = np.array([n], dtype=np.int64)
        bufs = [ocl.wrap_host(ctx, a, writable=False) for a in host]
        lbufs = [ocl.wrap_host(ctx, a, writable=False) for a in lh]
        badb, outb = ocl.wrap_host(ctx, bad), ocl.wrap_host(ctx, out)
        items = max(1, min(16 * int(k.device.max_compute_units), -(-n // RUN)))
        per = -(-n // items)
        ocl.run(k.lighting, queue, -(-n // per), *bufs, np.int64(L.n), *lbufs, np.int32(reflection == "blinn"),
                np.int64(self.bands), np.float64(self.threshold), badb, outb, np.int64(n), np.int64(per),
                np.int64(m.n), local=1)
        ocl.sync_host(queue, badb, bad)
        ocl.sync_host(queue, outb, out)
        if bad[0] < n:
            return None  # the stage boundary runs its scans and raises, naming the argument
        if self._first:
            ocl.COUNTERS.first_calls[self.name] = time.perf_counter() - t0
            self._first = False
        del host, lh
        return out


class OpenCL(OpenCLLighting):
    """Phong shading (frequency "fragment") on the OpenCL lighting kernel."""

    frequency = "fragment"
