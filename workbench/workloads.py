"""Seeded workload generators shared by the benchmarks, tests and the experiment runner.

Every generator is deterministic in its ``seed`` and returns stage input
types (or plain arrays documented below), so a benchmark row and an
experiment cell of the same name measure the same work.

>>> s = random_segments(1000, mean_length=300, size=1024, seed=1)
>>> s.n
1000
"""

from __future__ import annotations

import functools

import numpy as np

from .stages.line import Segments
from .stages.polyfill import Polygons


def random_segments(n: int, mean_length: float = 300.0, size: int = 1024, seed: int = 0) -> Segments:
    """``n`` segments with integer endpoints inside a size x size canvas.

    Directions are uniform, Euclidean lengths uniform in
    [mean_length / 3, 5 mean_length / 3] (capped at 0.9 size), and each start
    point is uniform among those that keep the whole segment in the canvas.
    """
    rng = np.random.default_rng(seed)
    ang = rng.uniform(0, 2 * np.pi, n)
    length = np.minimum(rng.uniform(mean_length / 3, 5 * mean_length / 3, n), 0.9 * size)
    d = np.stack([np.cos(ang), np.sin(ang)], axis=1) * length[:, None]
    lo = np.maximum(0.0, -d)
    hi = np.minimum(size, size - d)
    p0 = lo + rng.uniform(0, 1, (n, 2)) * (hi - lo)
    p1 = np.clip(p0 + d, 0, size - 1e-9)
    p0 = np.clip(p0, 0, size - 1e-9)
    return Segments.from_array(np.floor(np.concatenate([p0, p1], axis=1)).astype(np.int64))


def random_clip_segments(n: int, window=(256.0, 256.0, 768.0, 768.0), extent: float = 1024.0,
                         seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` float segments with endpoints uniform in [0, extent]^2: a mix of
    inside, outside and crossing segments for the default window (about
    6 % fully inside, 75 % crossing or touching, the rest rejected)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(0, extent, (n, 2)), rng.uniform(0, extent, (n, 2))


def random_homogeneous_segments(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` homogeneous segments (N, 4), w in [-0.5, 2]: some cross w = 0."""
    rng = np.random.default_rng(seed)
    def pts():
        w = rng.uniform(-0.5, 2.0, n)
        xyz = rng.uniform(-2.0, 2.0, (n, 3))
        return np.column_stack([xyz, w])
    return pts(), pts()


def random_triangles(n: int, size: int = 1024, radius: float = 32.0, seed: int = 0) -> Polygons:
    """``n`` triangles whose vertices lie within ``radius`` of a uniform centre
    (mean area about 0.3 radius^2, i.e. ~300 px for the default)."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(radius, size - radius, (n, 1, 2))
    v = c + rng.uniform(-radius, radius, (n, 3, 2))
    return Polygons.from_triangles(v)


def star_polygon(cx: float, cy: float, r: float, points: int = 5, step: int = 2, phase: float = 0.0) -> np.ndarray:
    """The star polygon {points/step}: one self-intersecting contour (5/2 is a pentagram)."""
    k = (np.arange(points) * step) % points
    ang = phase + 2 * np.pi * k / points + np.pi / 2
    return np.stack([cx + r * np.cos(ang), cy + r * np.sin(ang)], axis=1)


def random_stars(n: int, points: int = 20, size: int = 1024, radius: float = 48.0, seed: int = 0,
                 rule="nonzero") -> Polygons:
    """``n`` star polygons of ``points`` vertices ({points/7} for 20 points:
    self-intersecting, with nested winding numbers), random centres and phases."""
    rng = np.random.default_rng(seed)
    step = 7 if points == 20 else max(2, points // 2 - 1)
    while np.gcd(points, step) != 1:
        step -= 1
    cx = rng.uniform(radius, size - radius, n)
    cy = rng.uniform(radius, size - radius, n)
    r = rng.uniform(radius / 2, radius, n)
    ph = rng.uniform(0, 2 * np.pi, n)
    # star_polygon for every star at once: (n, points) angles, same arithmetic
    k = (np.arange(points) * step) % points
    ang = ph[:, None] + 2 * np.pi * k / points + np.pi / 2
    v = np.stack([cx[:, None] + r[:, None] * np.cos(ang), cy[:, None] + r[:, None] * np.sin(ang)],
                 axis=-1).reshape(-1, 2)
    return Polygons.from_arrays(v, np.arange(0, points * n + 1, points), np.arange(n + 1), rule)


def star_shaped_polygons(n: int, vertices: int = 50, size: float = 1024.0, radius: float = 40.0,
                         seed: int = 0) -> Polygons:
    """``n`` simple star-shaped polygons of ``vertices`` vertices (angles increasing
    with jitter about a random centre, radii uniform in [0.3 R, R]: concave,
    about half the vertices reflex), for triangulation.  ``n = 0`` gives an
    empty batch."""
    rng = np.random.default_rng(seed)
    k = np.arange(vertices)
    ang = (k[None, :] + rng.uniform(0.0, 0.8, (n, vertices))) * (2 * np.pi / vertices) \
        + rng.uniform(0, 2 * np.pi, (n, 1))
    r = rng.uniform(0.3 * radius, radius, (n, vertices))
    c = rng.uniform(radius, size - radius, (n, 1, 2))
    v = c + np.stack([r * np.cos(ang), r * np.sin(ang)], axis=2)
    return Polygons.from_arrays(v.reshape(-1, 2), np.arange(0, vertices * n + 1, vertices), np.arange(n + 1))


@functools.lru_cache(maxsize=8)
def _maze_cells(cells_w: int, cells_h: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Randomised depth-first search (iterative) over a grid of cells: a
    perfect maze.  Returns the two boolean arrays open_east, open_north."""
    rng = np.random.default_rng(seed)
    east = np.zeros((cells_h, cells_w), dtype=bool)
    north = np.zeros((cells_h, cells_w), dtype=bool)
    seen = np.zeros((cells_h, cells_w), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    rand = rng.random(cells_w * cells_h * 4).tolist()
    r = 0
    while stack:
        cx, cy = stack[-1]
        nbrs = []
        if cx + 1 < cells_w and not seen[cy, cx + 1]:
            nbrs.append((cx + 1, cy))
        if cx > 0 and not seen[cy, cx - 1]:
            nbrs.append((cx - 1, cy))
        if cy + 1 < cells_h and not seen[cy + 1, cx]:
            nbrs.append((cx, cy + 1))
        if cy > 0 and not seen[cy - 1, cx]:
            nbrs.append((cx, cy - 1))
        if not nbrs:
            stack.pop()
            continue
        nx, ny = nbrs[int(rand[r % len(rand)] * len(nbrs))]
        r += 1
        if nx != cx:
            east[cy, min(cx, nx)] = True
        else:
            north[min(cy, ny), cx] = True
        seen[ny, nx] = True
        stack.append((nx, ny))
    return east, north


def maze(size: int = 2048, corridor: int = 3, seed: int = 0) -> np.ndarray:
    """A size x size uint8 image of a perfect maze: corridors 0, walls 255.

    Cells are ``corridor`` pixels wide with 1-pixel walls; every corridor
    pixel is 4-connected to pixel (1, 1) (a flood fill from the corner fills
    the whole maze, walking its full length).
    """
    from .errors import InputError

    if isinstance(corridor, bool) or not isinstance(corridor, int) or corridor < 1:
        raise InputError("corridor", f"must be a positive integer, got {corridor!r}")
    if isinstance(size, bool) or not isinstance(size, int) or size < corridor + 2:
        raise InputError("size", f"must be an integer >= corridor + 2 = {corridor + 2}, got {size!r}")
    pitch = corridor + 1
    cw = ch = (size - 1) // pitch
    east, north = _maze_cells(cw, ch, seed)
    img = np.full((size, size), 255, dtype=np.uint8)
    # cell interiors: pixels 1 + c * pitch + [0, corridor) along each axis
    t = np.arange(size) - 1
    inside = (t >= 0) & (t % pitch < corridor) & (t // pitch < cw)
    img[np.ix_(inside, inside)] = 0
    run = np.arange(corridor)
    ey, ex = np.nonzero(east)   # open east walls: one column of `corridor` pixels
    img[(1 + ey * pitch)[:, None] + run, (1 + ex * pitch + corridor)[:, None]] = 0
    ny, nx = np.nonzero(north)  # open north walls: one row of `corridor` pixels
    img[(1 + ny * pitch + corridor)[:, None], (1 + nx * pitch)[:, None] + run] = 0
    return img
