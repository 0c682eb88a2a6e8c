"""Built-in meshes and primitive conversions (Angel & Shreiner 2.10, 3.6,
4.9, 5.6): the colour cube, spheres by recursive subdivision, the 3D
Sierpinski gasket, a height-field terrain, a plane; vertex normals; OpenGL
strips, fans and loops converted to index arrays.

Conventions: every mesh is a :class:`~workbench.scene3d.model.Mesh` in
object coordinates with counter-clockwise front faces seen from outside
(the right-hand rule of 3.6: the normal ``(b - a) x (c - a)`` points out).
Built-ins are centred at the origin; y is up (terrain and plane lie in the
xz plane, facing +y).  Everything is built by whole-array NumPy operations:
each subdivision level is one pass over all triangles (no recursion, no
Python loop over primitives), so the icosphere of 81,920 triangles
(icosahedron, 6 subdivisions) builds in milliseconds and a 1M-triangle
terrain in a fraction of a second.

Degenerate input: sizes and depths out of range are InputErrors naming the
parameter; empty index lists convert to empty arrays; strips and fans drop
triangles with a repeated index (the zero-area "stitching" triangles that
join strips; they cover nothing); :func:`vertex_normals` gives a vertex
that belongs to no triangle of non-zero area a zero normal (see there).

>>> m = sphere(1, base="octahedron")
>>> m.positions.shape, m.triangles.shape           # 6 + 12 vertices, 8 * 4 faces
((18, 3), (32, 3))
>>> strip_to_triangles([0, 1, 2, 3]).tolist()       # the odd one reversed, as OpenGL
[[0, 1, 2], [2, 1, 3]]
>>> fan_to_triangles([0, 1, 2, 3]).tolist()
[[0, 1, 2], [0, 2, 3]]
>>> loop_to_lines([0, 1, 2]).tolist()
[[0, 1], [1, 2], [2, 0]]
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..errors import InputError
from .model import Mesh

__all__ = ["colour_cube", "sphere", "icosphere", "gasket3d", "terrain", "plane", "vertex_normals",
           "face_normals", "strip_to_triangles", "fan_to_triangles", "strip_to_lines", "loop_to_lines",
           "validate_mesh", "SPHERE_BASES", "MAX_TRIANGLES", "value_noise_fbm"]

#: Largest triangle count a generator builds (the memory guard: 2**24 triangles
#: are about 400 MB of float64 positions).
MAX_TRIANGLES = 2 ** 24


def _int_param(v, name: str, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise InputError(name, f"must be an integer, got {v!r}")
    if not lo <= int(v) <= hi:
        raise InputError(name, f"must lie in [{lo}, {hi}], got {v}")
    return int(v)


def _pos_param(v, name: str) -> float:
    if isinstance(v, bool):
        raise InputError(name, f"must be a positive number, got {v!r}")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise InputError(name, f"must be a positive number, got {v!r}") from None
    if not (math.isfinite(f) and f > 0):
        raise InputError(name, f"must be a positive finite number, got {v!r}")
    return f


def _orient_outward(pos: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Reverse the triangles of a centred convex polyhedron whose normal points inwards."""
    a, b, c = pos[tris[:, 0]], pos[tris[:, 1]], pos[tris[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) < 0
    tris = tris.copy()
    tris[inward] = tris[inward][:, [0, 2, 1]]
    return tris


def _faces_by_edge(pos: np.ndarray, edge: float) -> np.ndarray:
    """The triangular faces of a regular polyhedron: vertex triples that are pairwise ``edge`` apart."""
    tri = [t for t in itertools.combinations(range(len(pos)), 3)
           if all(abs(np.linalg.norm(pos[i] - pos[j]) - edge) < 1e-9 for i, j in itertools.combinations(t, 2))]
    return _orient_outward(pos, np.array(tri, dtype=np.int64))


def _base(name: str) -> tuple[np.ndarray, np.ndarray]:
    if name == "tetrahedron":   # the textbook's tetrahedron (5.6), on the unit sphere
        s2, s6 = math.sqrt(2.0), math.sqrt(6.0)
        pos = np.array([[0, 0, 1], [0, 2 * s2 / 3, -1 / 3], [-s6 / 3, -s2 / 3, -1 / 3], [s6 / 3, -s2 / 3, -1 / 3]])
        return pos, _orient_outward(pos, np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]], dtype=np.int64))
    if name == "octahedron":
        pos = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
        return pos, _faces_by_edge(pos, math.sqrt(2.0))
    phi = (1 + math.sqrt(5.0)) / 2      # icosahedron: cyclic permutations of (0, +-1, +-phi)
    pts = [p for s1 in (-1, 1) for s2 in (-1, 1) for p in ((0, s1, s2 * phi), (s1, s2 * phi, 0), (s2 * phi, 0, s1))]
    pos = np.array(pts, dtype=np.float64)
    tris = _faces_by_edge(pos, 2.0)
    return pos / np.linalg.norm(pos, axis=1, keepdims=True), tris


SPHERE_BASES = {"tetrahedron": 4, "octahedron": 8, "icosahedron": 20}


def _subdivide(pos: np.ndarray, tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One level of the textbook's subdivision (5.6) for a whole batch: each
    triangle (a, b, c) becomes (a, ab, ca), (ab, b, bc), (ca, bc, c),
    (ab, bc, ca), with the midpoints pushed out to the unit sphere.  Each
    edge's midpoint is made once (edges found with np.unique), so
    neighbouring triangles share it and the mesh stays closed."""
    V, T = len(pos), len(tris)
    edges = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    lo, hi = edges.min(axis=1), edges.max(axis=1)
    keys, inverse = np.unique(lo * V + hi, return_inverse=True)
    mid = pos[keys // V] + pos[keys % V]
    pos = np.concatenate([pos, mid / np.linalg.norm(mid, axis=1, keepdims=True)])
    m = V + inverse.reshape(3, T)
    ab, bc, ca = m[0], m[1], m[2]
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    new = np.stack([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1),
                    np.stack([ca, bc, c], 1), np.stack([ab, bc, ca], 1)], axis=1)
    return pos, new.reshape(-1, 3)


def sphere(depth: int = 3, base: str = "icosahedron", radius: float = 1.0, name: str | None = None,
           uv: bool = False) -> Mesh:
    """A sphere of ``radius`` about the origin by recursive subdivision of a
    regular ``base`` polyhedron (tetrahedron, octahedron or icosahedron)
    ``depth`` times (5.6).

    Every vertex lies on the sphere; shared vertices are merged, so the
    mesh is closed and consistently oriented (every edge in exactly two
    triangles, Euler characteristic V - E + F = 2).  Triangles: base faces
    * 4**depth (icosahedron, depth 6: 81,920); vertices 2 + F / 2.  Normals
    are exact (p / radius); ``exact_normal = ("sphere", (0, 0, 0), radius)``;
    ``convex = True``.  Errors: an unknown base names ``base``; a depth
    below 0 or past 2**24 triangles names ``depth``.

    ``uv=True`` adds texture coordinates by longitude and latitude (s =
    atan2(x, z) / 2 pi + 1/2, t = acos(-y / r) / pi, so t = 0 at the south
    pole): the vertices of triangles that straddle the seam s = 0 = 1 are
    duplicated with s + 1, so no triangle interpolates across the seam,
    and each triangle at a pole gets its own pole vertex at the mean s of
    its other two (the mesh then has more vertices than 2 + F / 2 and is no longer
    closed by index, though still closed in space).
    """
    if base not in SPHERE_BASES:
        raise InputError("base", f"unknown base {base!r}; choose one of {', '.join(SPHERE_BASES)}")
    max_depth = int(math.log(MAX_TRIANGLES / SPHERE_BASES[base], 4))
    depth = _int_param(depth, "depth", 0, max_depth)
    r = _pos_param(radius, "radius")
    pos, tris = _base(base)
    for _ in range(depth):
        pos, tris = _subdivide(pos, tris)
    tris = tris.astype(np.int64)
    tex = None
    if uv:
        pos, tris, tex = _sphere_uv(pos, tris)
    return Mesh(positions=pos * r, triangles=tris, normals=pos.copy(), uv=tex,
                exact_normal=("sphere", (0.0, 0.0, 0.0), r), convex=True,
                name=name or f"sphere({base}, depth {depth})")


def _sphere_uv(pos: np.ndarray, tris: np.ndarray):
    """Longitude-latitude texture coordinates of unit-sphere points, with the
    seam's triangles given their own vertices at s + 1 (see :func:`sphere`)."""
    s = np.arctan2(pos[:, 0], pos[:, 2]) / (2.0 * np.pi) + 0.5
    t = np.arccos(np.clip(-pos[:, 1], -1.0, 1.0)) / np.pi
    su = s[tris]
    wraps = (su.max(axis=1) - su.min(axis=1)) > 0.5
    fix = wraps[:, None] & (su < 0.5)
    old = tris[fix]
    new = len(pos) + np.arange(old.size, dtype=np.int64)
    tris = tris.copy()
    tris[fix] = new
    pos = np.concatenate([pos, pos[old]])
    s = np.concatenate([s, s[old] + 1.0])
    t = np.concatenate([t, t[old]])
    # A pole has no longitude: each triangle gets its own pole vertex at the mean s of its other two.
    pole = np.abs(pos[tris][:, :, 1]) >= 1.0 - 1e-12
    rows, cols = np.nonzero(pole)
    if rows.size:
        others = s[tris[rows]].sum(axis=1) - s[tris[rows, cols]]
        new = len(pos) + np.arange(rows.size, dtype=np.int64)
        pos = np.concatenate([pos, pos[tris[rows, cols]]])
        t = np.concatenate([t, t[tris[rows, cols]]])
        s = np.concatenate([s, others / 2.0])
        tris[rows, cols] = new
    return pos, tris, np.stack([s, t], axis=1)


def icosphere(subdivisions: int = 3, radius: float = 1.0) -> Mesh:
    """The icosahedron subdivided ``subdivisions`` times: 20 * 4**n
    triangles (n = 6: 81,920, the benchmark's sphere)."""
    return sphere(subdivisions, "icosahedron", radius, name=f"icosphere({subdivisions})")


# The textbook's colour cube (3.6): vertices and colours in its order.
_CUBE_VERTICES = np.array([[-1, -1, 1], [-1, 1, 1], [1, 1, 1], [1, -1, 1],
                           [-1, -1, -1], [-1, 1, -1], [1, 1, -1], [1, -1, -1]], dtype=np.float64)
_CUBE_COLOURS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],      # black, red, yellow, green
                          [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],     # blue, magenta, white, cyan
                         dtype=np.float64)
_CUBE_QUADS = np.array([[1, 0, 3, 2], [2, 3, 7, 6], [3, 0, 4, 7], [6, 5, 1, 2], [4, 5, 6, 7], [5, 4, 0, 1]],
                       dtype=np.int64)


def colour_cube(size: float = 2.0, faceted: bool = False) -> Mesh:
    """The textbook's colour cube (3.6): the cube [-size/2, size/2]^3
    (default [-1, 1]^3), its eight vertices coloured black, red, yellow,
    green, blue, magenta, white, cyan in the textbook's vertex order, six
    faces ``quad(a, b, c, d)`` each split into (a, b, c), (a, c, d): 12
    counter-clockwise outward triangles; ``convex = True``.

    ``faceted=False``: 8 shared vertices, normals the mean of the three
    faces' normals (the diagonals p / |p|; smooth shading looks rounded).
    These are set explicitly: :func:`vertex_normals` weights by triangle
    area, and a quad's two triangles meet a corner once or twice, which
    would tilt the corner normals off the diagonal.
    ``faceted=True``: 24 vertices, four per face, carrying the face normal,
    so Gouraud and Phong shading show sharp edges; same colours; each face
    has texture coordinates covering [0, 1]^2.
    """
    h = _pos_param(size, "size") / 2.0
    quads = _CUBE_QUADS
    if not faceted:
        tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
        pos = _CUBE_VERTICES * h
        return Mesh(positions=pos, triangles=tris, normals=_CUBE_VERTICES / math.sqrt(3.0),
                    colours=_CUBE_COLOURS.copy(), convex=True, name="colour cube")
    corner = quads.reshape(-1)                              # 24 vertices, face by face
    pos = _CUBE_VERTICES[corner] * h
    k = np.arange(6)[:, None] * 4
    tris = np.concatenate([k + [0, 1, 2], k + [0, 2, 3]])
    normals = np.repeat(face_normals(pos, tris[:6], unit=True), 4, axis=0)
    uv = np.tile([[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], (6, 1))  # each face's quad a, b, c, d
    return Mesh(positions=pos, triangles=tris.astype(np.int64), normals=normals, colours=_CUBE_COLOURS[corner],
                uv=uv, convex=True, name="colour cube (faceted)")


#: Face colours of the 3D gasket's tetrahedra: red, green, blue, yellow (the
#: textbook's fourth face is black, which disappears on a black background).
GASKET_COLOURS = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0]], dtype=np.float64)


def gasket3d(depth: int = 3, size: float = 1.0) -> Mesh:
    """The 3D Sierpinski gasket (2.10): the textbook's tetrahedron (radius
    ``size``) divided ``depth`` times into the four half-size tetrahedra at
    its corners (the middle octahedron is removed), all at once per level.

    Result: 4**depth tetrahedra, 4 faces each (4**(depth + 1) outward
    triangles), with 3 vertices per face so every face has its own flat
    normal and one colour (:data:`GASKET_COLOURS`, one per face
    orientation).  Tetrahedra only touch at corners, so the mesh is not
    closed as a whole and not convex.  depth in [0, 11].
    """
    depth = _int_param(depth, "depth", 0, 11)
    s = _pos_param(size, "size")
    pos, faces = _base("tetrahedron")
    tet = (pos * s)[None]                                 # (K, 4, 3)
    for _ in range(depth):
        a, b, c, d = (tet[:, k] for k in range(4))
        ab, ac, ad, bc, bd, cd = (a + b) / 2, (a + c) / 2, (a + d) / 2, (b + c) / 2, (b + d) / 2, (c + d) / 2
        tet = np.stack([np.stack(t, 1) for t in ((a, ab, ac, ad), (ab, b, bc, bd),
                                                  (ac, bc, c, cd), (ad, bd, cd, d))], axis=1).reshape(-1, 4, 3)
    # faces of the base are outward; every sub-tetrahedron is a scaled, translated copy
    positions = tet[:, faces].reshape(-1, 3)              # (K * 4 * 3, 3)
    tris = np.arange(len(positions), dtype=np.int64).reshape(-1, 3)
    normals = np.repeat(face_normals(positions, tris, unit=True), 3, axis=0)
    colours = np.tile(np.repeat(GASKET_COLOURS, 3, axis=0), (len(tet), 1))
    return Mesh(positions=positions, triangles=tris, normals=normals, colours=colours,
                name=f"gasket3d(depth {depth})")


def _grid(n: int, size: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid coordinates (n + 1 per side over [-size/2, size/2]) and the
    2 n^2 counter-clockwise (seen from +y) triangles of the n x n cells."""
    c = np.linspace(-size / 2.0, size / 2.0, n + 1)
    r, q = np.divmod(np.arange(n * n, dtype=np.int64), n)           # cell row (z) and column (x)
    v00 = r * (n + 1) + q
    v01, v10 = v00 + 1, v00 + n + 1
    v11 = v10 + 1
    tris = np.stack([np.stack([v00, v10, v01], 1), np.stack([v01, v10, v11], 1)], axis=1).reshape(-1, 3)
    return c, c.copy(), tris


def value_noise_fbm(n: int, seed: int, octaves: int, base_frequency: int = 2) -> np.ndarray:
    """Fractional Brownian motion of value noise on an (n + 1) x (n + 1)
    grid over the unit square: octave k is a lattice of
    ``base_frequency * 2**k`` cells of uniform random values in [-1, 1]
    (from ``numpy.random.default_rng(seed)``), sampled with smoothstep
    interpolation, weighted 2**-k; the sum is divided by the sum of the
    weights, so the result lies in [-1, 1].  Deterministic for a seed."""
    rng = np.random.default_rng(seed)
    u = np.linspace(0.0, 1.0, n + 1)
    total = np.zeros((n + 1, n + 1))
    weight = 0.0
    for k in range(octaves):
        f = base_frequency * 2 ** k
        lattice = rng.uniform(-1.0, 1.0, size=(f + 1, f + 1))
        x = u * f
        i = np.minimum(np.floor(x).astype(np.int64), f - 1)
        t = x - i
        s = t * t * (3.0 - 2.0 * t)                      # smoothstep
        a, b = lattice[i[:, None], i[None, :]], lattice[i[:, None], i[None, :] + 1]
        c, d = lattice[i[:, None] + 1, i[None, :]], lattice[i[:, None] + 1, i[None, :] + 1]
        sx, sz = s[None, :], s[:, None]                  # rows are z, columns x
        total += 0.5 ** k * ((1 - sz) * (a + sx * (b - a)) + sz * (c + sx * (d - c)))
        weight += 0.5 ** k
    return total / weight


def terrain(n: int = 64, seed: int = 0, size: float = 10.0, height: float = 1.0, octaves: int = 5) -> Mesh:
    """A height-field terrain (4.9): an n x n grid of cells over
    [-size/2, size/2]^2 in the xz plane, y = height * fBm(x, z) from
    :func:`value_noise_fbm` (so |y| <= height), 2 n^2 counter-clockwise
    triangles facing +y, (n + 1)^2 vertices.

    Vertex normals come from the height field itself (central differences,
    one-sided at the border: n = normalize(-dy/dx, 1, -dy/dz)), not from the
    triangles; vertex colours by height (green valleys, brown slopes, white
    peaks).  n in [1, 2896] (2 n^2 <= 2**24); octaves in [1, 12]; seed a
    non-negative integer.  Vectorised: about 0.2 s for n = 707 (1M triangles).
    """
    n = _int_param(n, "n", 1, int(math.isqrt(MAX_TRIANGLES // 2)))
    seed = _int_param(seed, "seed", 0, 2 ** 63 - 1)
    octaves = _int_param(octaves, "octaves", 1, 12)
    size = _pos_param(size, "size")
    if isinstance(height, bool) or not isinstance(height, (int, float, np.floating, np.integer)) \
            or not math.isfinite(float(height)):
        raise InputError("height", f"must be a finite number, got {height!r}")
    xs, zs, tris = _grid(n, size)
    y = float(height) * value_noise_fbm(n, seed, octaves)
    step = size / n
    dy_dz, dy_dx = np.gradient(y, step, step)
    nrm = np.column_stack([-dy_dx.ravel(), np.ones(y.size), -dy_dz.ravel()])  # its own array, not a view
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    pos = np.empty(((n + 1) ** 2, 3))
    pos[:, 0] = np.broadcast_to(xs[None, :], y.shape).reshape(-1)
    pos[:, 1] = y.reshape(-1)
    pos[:, 2] = np.broadcast_to(zs[:, None], y.shape).reshape(-1)
    t = (y.reshape(-1) / float(height) + 1.0) / 2.0 if height else np.full(len(pos), 0.5)
    stops = [0.0, 0.45, 0.7, 1.0]
    palette = np.array([[0.15, 0.45, 0.15], [0.3, 0.6, 0.2], [0.5, 0.4, 0.3], [0.95, 0.95, 0.95]])
    colours = np.stack([np.interp(t, stops, palette[:, k]) for k in range(3)], axis=1)
    uv = np.stack([pos[:, 0] / size + 0.5, 0.5 - pos[:, 2] / size], axis=1)  # as plane(): [0, 1]^2
    return Mesh(positions=pos, triangles=tris, normals=nrm, colours=colours, uv=uv,
                name=f"terrain({n}, seed {seed})")


def plane(size: float = 2.0, divisions: int = 1, uv_scale: float = 1.0) -> Mesh:
    """The square [-size/2, size/2]^2 in the plane y = 0, facing +y (normal
    (0, 1, 0)), as a grid of ``divisions`` x ``divisions`` cells: 2 d^2
    counter-clockwise triangles, (d + 1)^2 vertices.  divisions in [1, 2896].
    Texture coordinates s = uv_scale (x / size + 1/2), t = uv_scale (1/2 -
    z / size): a texture repeats ``uv_scale`` times across the plane, t
    growing toward -z (away from a default camera)."""
    d = _int_param(divisions, "divisions", 1, int(math.isqrt(MAX_TRIANGLES // 2)))
    size = _pos_param(size, "size")
    k = _pos_param(uv_scale, "uv_scale")
    xs, zs, tris = _grid(d, size)
    X, Z = np.meshgrid(xs, zs)
    pos = np.stack([X.reshape(-1), np.zeros(X.size), Z.reshape(-1)], axis=1)
    normals = np.tile([0.0, 1.0, 0.0], (len(pos), 1))
    uv = np.stack([k * (pos[:, 0] / size + 0.5), k * (0.5 - pos[:, 2] / size)], axis=1)
    return Mesh(positions=pos, triangles=tris, normals=normals, uv=uv, convex=True, name="plane")


def face_normals(positions, triangles, unit: bool = False) -> np.ndarray:
    """(T, 3) face normals ``(b - a) x (c - a)`` (length twice the area),
    normalised when ``unit`` (a zero-area face then keeps a zero normal)."""
    p = np.asarray(positions, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    n = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    if unit:
        ln = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.divide(n, ln, out=np.zeros_like(n), where=ln > 0)
    return n


def vertex_normals(positions, triangles) -> np.ndarray:
    """Area-weighted vertex normals: at each vertex, the normalised sum of
    the face normals ``(b - a) x (c - a)`` of the triangles that use it
    (each weighted by twice its area, so small slivers barely count).
    O(V + T), vectorised with ``np.bincount``.

    Degenerate input: a vertex used by no triangle, or only by zero-area
    ones (or whose face normals cancel), gets the **zero normal**.  That is
    harmless where the vertex is not lit (unlit meshes, lines, points);
    where it is lit, the shade stage refuses it with an InputError naming
    the vertex (a zero-length normal has no direction), so the problem is
    reported, never drawn as garbage.
    """
    p = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    fn = face_normals(p, t)
    idx = t.reshape(-1)
    w = np.repeat(fn, 3, axis=0)
    acc = np.stack([np.bincount(idx, weights=w[:, k], minlength=len(p)) for k in range(3)], axis=1)
    ln = np.linalg.norm(acc, axis=1, keepdims=True)
    return np.divide(acc, ln, out=np.zeros_like(acc), where=ln > 0)


def _indices(indices, argument: str) -> np.ndarray:
    a = np.asarray(indices if len(indices) else np.zeros(0, np.int64))
    if a.dtype.kind not in "iu" or a.ndim != 1:
        if a.dtype.kind == "f" and a.ndim == 1 and np.all(a == np.round(a)):
            a = a.astype(np.int64)
        else:
            raise InputError(argument, f"must be a flat list of vertex indices, got {indices!r}")
    if a.size and a.min() < 0:
        raise InputError(argument, f"indices must be >= 0, found {int(a.min())}")
    return a.astype(np.int64)


def _drop_repeated(tris: np.ndarray) -> np.ndarray:
    keep = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 2] != tris[:, 0])
    return tris[keep]


def strip_to_triangles(indices, argument: str = "triangle_strip") -> np.ndarray:
    """A triangle strip v0 v1 v2 ... as OpenGL draws it: triangle k is
    (v_k, v_k+1, v_k+2) for even k and (v_k+1, v_k, v_k+2) for odd k, so all
    keep the orientation of the first.  Fewer than 3 indices: no triangles;
    triangles with a repeated index are dropped.  (T, 3) int64."""
    v = _indices(indices, argument)
    if len(v) < 3:
        return np.zeros((0, 3), np.int64)
    k = np.arange(len(v) - 2)
    odd = k % 2 == 1
    tris = np.stack([np.where(odd, v[k + 1], v[k]), np.where(odd, v[k], v[k + 1]), v[k + 2]], axis=1)
    return _drop_repeated(tris)


def fan_to_triangles(indices, argument: str = "triangle_fan") -> np.ndarray:
    """A triangle fan v0 v1 v2 ...: triangles (v0, v_k, v_k+1).  Fewer than
    3 indices: none; triangles with a repeated index are dropped."""
    v = _indices(indices, argument)
    if len(v) < 3:
        return np.zeros((0, 3), np.int64)
    k = np.arange(1, len(v) - 1)
    return _drop_repeated(np.stack([np.full(len(k), v[0]), v[k], v[k + 1]], axis=1))


def strip_to_lines(indices, argument: str = "line_strip") -> np.ndarray:
    """A line strip (polyline) v0 v1 ...: segments (v_k, v_k+1); fewer than
    2 indices give none (as OpenGL).  (S, 2) int64."""
    v = _indices(indices, argument)
    if len(v) < 2:
        return np.zeros((0, 2), np.int64)
    return np.stack([v[:-1], v[1:]], axis=1)


def loop_to_lines(indices, argument: str = "line_loop") -> np.ndarray:
    """A closed line loop: the strip plus the closing segment (v_n-1, v0).
    Fewer than 2 indices give none; 2 indices give the segment twice, as
    OpenGL draws it."""
    s = strip_to_lines(indices, argument)
    if not len(s):
        return s
    return np.concatenate([s, [[s[-1, 1], s[0, 0]]]]).astype(np.int64)


def validate_mesh(mesh: Mesh, where: str = "mesh") -> Mesh:
    """Check a mesh's arrays (shapes, dtypes, finite, indices in range,
    unit-length optional normals are not required) and return it with
    canonical dtypes.  Errors name ``where.positions``, ``where.triangles``..."""
    from ..validate import as_float_array, as_int_array

    pos = as_float_array(mesh.positions, f"{where}.positions", (3,))
    V = len(pos)

    def idx(a, key, tail):
        arr = as_int_array(np.asarray(a).reshape((-1,) + tail) if np.asarray(a).size == 0 else a,
                           f"{where}.{key}", tail)
        if arr.size and (arr.min() < 0 or arr.max() >= V):
            bad = int(arr.min()) if arr.min() < 0 else int(arr.max())
            raise InputError(f"{where}.{key}", f"index {bad} out of range for {V} vertices")
        return arr

    tris = idx(mesh.triangles, "triangles", (3,))
    lines = idx(mesh.lines, "lines", (2,))
    pts = as_int_array(np.asarray(mesh.points).reshape(-1), f"{where}.points")
    if pts.ndim != 1:
        raise InputError(f"{where}.points", f"must be a flat array of indices, got shape {pts.shape}")
    if pts.size and (pts.min() < 0 or pts.max() >= V):
        raise InputError(f"{where}.points", f"index out of range for {V} vertices")
    out = {}
    for key, tail in (("normals", 3), ("colours", 3), ("uv", 2)):
        a = getattr(mesh, key)
        if a is not None:
            a = as_float_array(a, f"{where}.{key}", (tail,))
            if len(a) != V:
                raise InputError(f"{where}.{key}", f"must have one row per vertex ({V}), got {len(a)}")
        out[key] = a
    return Mesh(positions=pos, triangles=tris, lines=lines, points=pts, normals=out["normals"],
                colours=out["colours"], uv=out["uv"], exact_normal=mesh.exact_normal, convex=mesh.convex,
                name=mesh.name)
