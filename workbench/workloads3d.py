"""Seeded workloads of the 3D stages, shared by the benchmarks, the
experiment runner and the tests (one copy each).

* :func:`icosphere_clip` / :func:`icosphere_window`: the issue's benchmark
  sphere (icosahedron subdivided ``subdivisions`` times, 20 * 4**s
  triangles, radius 1) seen from distance 3 with fovy 40 degrees, in clip
  coordinates or in window coordinates of a ``size`` x ``size`` viewport;
* :func:`crossing_clip_triangles`: random clip-space triangles of which
  about half straddle a plane, the near plane and w = 0 included;
* :func:`bench_terrain`: a seeded height field of 2 (side - 1)^2 triangles;
* :func:`overlapping_window_triangles`: random window-space triangles at
  random depths, overlapping heavily (hidden-surface workloads).

Every generator accepts size 0 (an empty batch).  Complexity O(size).
"""

from __future__ import annotations

import functools

import numpy as np

from .errors import InputError
from .stages.raster import WindowTriangles
from .stages.tri_clip import ClipTriangles

#: The issue's benchmark camera: eye (0, 0, 3) looking at the origin, fovy 40, near 0.1, far 10.
EYE_DISTANCE = 3.0
FOVY = 40.0
NEAR, FAR = 0.1, 10.0


def camera_matrix(eye=(0.0, 0.0, EYE_DISTANCE), at=(0.0, 0.0, 0.0), fovy: float = FOVY,
                  near: float = NEAR, far: float = FAR) -> np.ndarray:
    """projection @ view of the benchmark camera (aspect 1)."""
    from .scene3d.camera import look_at, perspective

    return perspective(fovy, 1.0, near, far) @ look_at(eye, at, (0.0, 1.0, 0.0))


@functools.lru_cache(maxsize=8)
def icosphere_clip(subdivisions: int = 6, eye=(0.0, 0.0, EYE_DISTANCE), at=(0.0, 0.0, 0.0)) -> ClipTriangles:
    """The benchmark sphere in clip coordinates, its unit normals as the
    three attributes (cached: treat as read-only)."""
    from .scene3d.meshes import icosphere

    mesh = icosphere(int(subdivisions))
    clip = np.c_[mesh.positions, np.ones(len(mesh.positions))] @ camera_matrix(eye, at).T
    return ClipTriangles.from_arrays(clip[mesh.triangles], mesh.normals[mesh.triangles])


def clip_to_window(tris: ClipTriangles, size: int) -> WindowTriangles:
    """Perspective division and the viewport transform of a ``size`` x
    ``size`` viewport (the pipeline's, :func:`workbench.render3d.pipeline.to_window`)."""
    from .render3d.pipeline import to_window

    return to_window(tris, (0.0, 0.0, float(size), float(size)))


@functools.lru_cache(maxsize=8)
def icosphere_window(subdivisions: int = 6, size: int = 1024) -> WindowTriangles:
    """The benchmark sphere in window coordinates (all of it lies inside the
    view volume, so no clipping is needed), cached."""
    return clip_to_window(icosphere_clip(subdivisions), size)


def crossing_clip_triangles(n: int, seed: int = 0) -> ClipTriangles:
    """``n`` random clip-space triangles: centres with w in [-0.2, 2.5] and
    |x|, |y|, |z| up to 1.05 |w|, vertex offsets of scale 0.05-0.45, so about
    half straddle a plane (about a fifth the near plane, some w = 0)."""
    if n < 0:
        raise InputError("n", f"must be >= 0, got {n}")
    rng = np.random.default_rng(seed)
    w = rng.uniform(-0.2, 2.5, n)
    centre = np.column_stack([rng.uniform(-1.05, 1.05, (n, 3)) * np.abs(w)[:, None], w])
    scale = rng.uniform(0.05, 0.45, n)
    xyzw = centre[:, None, :] + rng.normal(size=(n, 3, 4)) * scale[:, None, None]
    return ClipTriangles.from_arrays(xyzw, rng.uniform(0, 1, (n, 3, 3)))


def overlapping_window_triangles(n: int, seed: int = 0, size: int = 512, radius: float = 40.0) -> WindowTriangles:
    """``n`` random triangles of about ``radius`` pixels in a ``size`` square,
    each in a random tilted plane with depth in (0.05, 0.95): heavy overlap
    and interpenetration, the z-buffer's workload.  inv_w = 1
    (orthographic)."""
    if n < 0:
        raise InputError("n", f"must be >= 0, got {n}")
    rng = np.random.default_rng(seed)
    c = rng.uniform(0, size, (n, 1, 2))
    xy = c + rng.normal(scale=radius, size=(n, 3, 2))
    z = np.clip(rng.uniform(0.2, 0.8, (n, 1)) + rng.normal(scale=0.1, size=(n, 3)), 0.05, 0.95)
    return WindowTriangles.from_arrays(np.clip(xy, -size, 2 * size), z)


def bench_terrain(side: int = 708, seed: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A seeded height field over [-1, 1]^2 (x, z), y up: ``side`` x ``side``
    vertices, 2 (side - 1)^2 triangles counter-clockwise seen from above.
    Heights are a sum of 6 octaves of three randomly oriented sinusoids
    each (amplitude halving, frequency doubling; within about +-0.3),
    normals their exact gradient (-h_x, 1, -h_z) normalised.  Returns
    positions (V, 3), normals (V, 3) float64 and triangles int64 (T, 3).
    ``side`` must be 2..4096."""
    n = int(side)
    if not 2 <= n <= 4096:
        raise InputError("side", f"must lie in 2..4096, got {side!r}")
    rng = np.random.default_rng(seed)
    g = np.linspace(-1.0, 1.0, n)
    x, z = np.meshgrid(g, g, indexing="xy")          # x varies along a row, z along rows
    h = np.zeros_like(x)
    hx = np.zeros_like(x)
    hz = np.zeros_like(x)
    for k in range(6):                                # octaves
        for theta, phase in rng.uniform(0, 2 * np.pi, (3, 2)):
            amp, freq = 0.07 * 0.5 ** k, 2.5 * 2.0 ** k
            fx, fz = freq * np.cos(theta), freq * np.sin(theta)
            arg = fx * x + fz * z + phase
            h += amp * np.sin(arg)
            c = amp * np.cos(arg)
            hx += c * fx
            hz += c * fz
    pos = np.column_stack([x.ravel(), h.ravel(), z.ravel()])  # arrays of their own (not views of a temporary):
    nrm = np.column_stack([-hx.ravel(), np.ones(h.size), -hz.ravel()])  # the renderer freezes them
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    idx = np.arange(n * n, dtype=np.int64).reshape(n, n)     # [row (z), column (x)]
    v00, v10 = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()   # v10: x + dx
    v01, v11 = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()     # v01: z + dz
    tri = np.stack([np.stack([v00, v01, v10], 1), np.stack([v10, v01, v11], 1)], 1).reshape(-1, 3)
    return pos, nrm, tri
