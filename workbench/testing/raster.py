"""Contract checks for the ``raster`` stage (run on every registered variant).

Each check calls the variant through the stage boundary
(:func:`workbench.stages.raster.rasterize` / :func:`~workbench.stages.raster.resolve`)
and raises ``AssertionError`` naming the failing input.  Covered: the
fragments' shape and order (``Fragments3D.check``), coverage equal to the
exact reference (:mod:`workbench.exact.raster`, the polyfill crossing test)
on random and named hard triangles (both orientations, zero area, needles,
vertices on pixel centres and on pixel corners), watertightness of shared
edges, the scissor, the depth range [0, 1], barycentrics that reproduce the
centre, the fused ``resolve`` against ``rasterize`` + ``resolve_fragments``
for painter's order and every depth precision, the empty batch, and
triangles at ``MAX_WINDOW_COORD`` (no overflow).
"""

from __future__ import annotations

import numpy as np

from ..exact.raster import exact_coverage, exact_covers
from ..registry import Variant
from ..stages import raster as stage
from ..stages.raster import (DEPTH_PRECISIONS, MAX_WINDOW_COORD, DepthTest, Fragments3D, Scissor,
                             WindowTriangles, resolve_fragments)
from . import contract

W, H = 24, 20


def _show(mask: np.ndarray) -> str:
    return "\n".join("".join("#" if c else "." for c in row) for row in mask[::-1])


def _raster(variant: Variant, tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
    frags = stage.rasterize(variant.implementation(), tris, scissor)
    try:
        frags.check(tris, scissor)
    except AssertionError as exc:
        raise AssertionError(f"{variant.id}: malformed fragments for {tris.xy.tolist()} in {scissor}: {exc}") from None
    return frags


def _mask(frags: Fragments3D, t: int, width: int, height: int) -> np.ndarray:
    m = np.zeros((height, width), bool)
    sel = frags.tri == t
    m[frags.j[sel], frags.i[sel]] = True
    return m


def _expect_exact(variant: Variant, name: str, tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
    frags = _raster(variant, tris, scissor)
    for t in range(tris.n):
        want = exact_coverage(tris, t, scissor)
        got = _mask(frags, t, scissor.x1, scissor.y1)
        if not np.array_equal(got, want):
            raise AssertionError(f"{variant.id}: case {name!r}, triangle {tris.xy[t].tolist()} z {tris.z[t].tolist()} "
                                 f"in {scissor}\ngot:\n{_show(got)}\nexpected:\n{_show(want)}")
    return frags


def random_triangles(n: int, seed: int, width: int = W, height: int = H, grid: float = 0.0,
                     z_lo: float = 0.0, z_hi: float = 1.0) -> WindowTriangles:
    """n random triangles around the canvas (some beyond it), both
    orientations; ``grid`` > 0 rounds vertices to multiples of it (ties)."""
    rng = np.random.default_rng(seed)
    centre = rng.uniform([-2, -2], [width + 2, height + 2], (n, 1, 2))
    xy = centre + rng.normal(0, rng.uniform(0.5, 6, (n, 1, 1)), (n, 3, 2))
    if grid:
        xy = np.round(xy / grid) * grid
    return WindowTriangles.from_arrays(xy, rng.uniform(z_lo, z_hi, (n, 3)))


def named_cases() -> list[tuple[str, WindowTriangles]]:
    """Hard triangles every variant must rasterize exactly (canvas 24 x 20)."""
    def t(*tris):
        return WindowTriangles.from_arrays(np.array(tris, float))
    return [
        ("vertices on centres, ccw", t([[2.5, 1.5], [12.5, 1.5], [2.5, 11.5]])),
        ("vertices on centres, cw", t([[2.5, 1.5], [2.5, 11.5], [12.5, 1.5]])),
        ("vertices on centres, right angle at top", t([[12.5, 11.5], [2.5, 11.5], [12.5, 1.5]])),
        ("vertices on pixel corners", t([[1, 1], [9, 3], [4, 9]], [[10, 10], [20, 10], [10, 18]])),
        ("horizontal top and bottom through centres", t([[1.5, 2.5], [9.5, 2.5], [5.5, 8.5]],
                                                       [[13.5, 8.5], [21.5, 8.5], [17.5, 2.5]])),
        ("vertical edges through centres", t([[3.5, 1.2], [3.5, 12.7], [9.1, 6.3]],
                                             [[18.5, 1.2], [18.5, 12.7], [12.2, 6.3]])),
        ("needle", t([[0.3, 0.4], [23.7, 19.5], [23.71, 19.52]])),
        ("needle along a row of centres", t([[0.5, 5.5], [22.5, 5.5], [0.5, 5.51]])),
        ("tiny, around one centre", t([[4.4, 4.4], [4.6, 4.4], [4.5, 4.6]])),
        ("tiny, between centres", t([[4.6, 4.6], [5.4, 4.6], [5.0, 5.4]])),
        ("zero area: collinear", t([[1, 1], [5, 5], [9, 9]])),
        ("zero area: collinear through centres", t([[0.5, 0.5], [3.5, 3.5], [8.5, 8.5]])),
        ("zero area: repeated vertex", t([[2.5, 2.5], [2.5, 2.5], [9.5, 4.5]])),
        ("zero area: one point", t([[4.5, 4.5], [4.5, 4.5], [4.5, 4.5]])),
        ("zero area after snapping", t([[1.0, 1.0], [9.0, 1.0], [5.0, 1.001]])),
        ("partly outside", t([[-7.3, -4.1], [30.2, 2.7], [3.3, 29.9]])),
        ("covering the canvas", t([[-100, -100], [300, -100], [-100, 300]])),
        ("outside", t([[30, 2], [40, 8], [35, 15]], [[-10, -5], [-1, -5], [-5, -0.6]])),
    ]


@contract("raster")
def check_named_cases(variant: Variant) -> None:
    """Every named hard case equals the exact (crossing-test) coverage."""
    for name, tris in named_cases():
        _expect_exact(variant, name, tris, Scissor.full(W, H))


@contract("raster")
def check_random_matches_exact(variant: Variant) -> None:
    """Random triangles (floats, and on a quarter-pixel grid to provoke ties)
    equal the exact coverage; so do their reversed (clockwise) copies."""
    for seed, grid in ((1, 0.0), (2, 0.25), (3, 0.5)):
        tris = random_triangles(12, seed, grid=grid)
        f = _expect_exact(variant, f"random seed {seed} grid {grid}", tris, Scissor.full(W, H))
        rev = WindowTriangles.from_arrays(tris.xy[:, ::-1], tris.z[:, ::-1])
        g = _raster(variant, rev, Scissor.full(W, H))
        if not (np.array_equal(f.tri, g.tri) and np.array_equal(f.i, g.i) and np.array_equal(f.j, g.j)):
            raise AssertionError(f"{variant.id}: reversing the vertex order changes the coverage of "
                                 f"{tris.xy.tolist()}")
        if not np.allclose(f.b, g.b[:, ::-1], rtol=0, atol=1e-12):
            raise AssertionError(f"{variant.id}: reversed triangles' barycentrics are not the reversed weights")


@contract("raster")
def check_shared_edges_watertight(variant: Variant) -> None:
    """A fan around an interior point and a jittered grid: every centre inside
    the union is covered exactly once, none outside."""
    rng = np.random.default_rng(5)
    k = 9
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    rad = rng.uniform(5, 9, k)
    ring = np.stack([12.03 + rad * np.cos(ang), 10.01 + rad * np.sin(ang)], 1)
    centre = np.array([12.0, 10.0])  # on a pixel corner
    fan = np.stack([np.broadcast_to(centre, (k, 2)), ring, np.roll(ring, -1, 0)], 1)
    gx, gy = np.meshgrid(np.linspace(1, 22, 6), np.linspace(1, 18, 5))
    pts = np.stack([gx, gy], -1) + rng.uniform(-1, 1, (5, 6, 2)) * np.array([1.5, 1.5])
    pts[2, 2] = [9.5, 9.5]  # a vertex on a centre
    quads = []
    for a in range(4):
        for b in range(5):
            p00, p10, p01, p11 = pts[a, b], pts[a, b + 1], pts[a + 1, b], pts[a + 1, b + 1]
            quads += [[p00, p10, p11], [p00, p11, p01]] if (a + b) % 2 else [[p00, p10, p01], [p10, p11, p01]]
    for name, tri in (("fan", fan), ("grid", np.array(quads))):
        tris = WindowTriangles.from_arrays(tri)
        f = _raster(variant, tris, Scissor.full(W, H))
        count = np.zeros((H, W), int)
        np.add.at(count, (f.j, f.i), 1)
        union = np.zeros((H, W), bool)
        for t in range(tris.n):
            union |= exact_coverage(tris, t, Scissor.full(W, H))
        if count.max() > 1 or not np.array_equal(count == 1, union):
            raise AssertionError(f"{variant.id}: {name} {tri.tolist()} is not watertight; coverage counts:\n"
                                 + "\n".join("".join(str(c) for c in row) for row in count[::-1]))


@contract("raster")
def check_scissor(variant: Variant) -> None:
    """Only centres inside the scissor, and exactly those of the full canvas there."""
    tris = random_triangles(15, 7)
    full = _raster(variant, tris, Scissor.full(W, H))
    for sc in (Scissor(3, 2, 17, 13), Scissor(0, 5, 24, 6), Scissor(8, 8, 8, 12)):
        f = _raster(variant, tris, sc)
        inside = (full.i >= sc.x0) & (full.i < sc.x1) & (full.j >= sc.y0) & (full.j < sc.y1)
        for a in ("tri", "i", "j", "b", "z"):
            if not np.array_equal(getattr(full, a)[inside], getattr(f, a)):
                raise AssertionError(f"{variant.id}: scissor {sc} changes the fragments inside it ({a}) "
                                     f"for {tris.xy.tolist()}")


@contract("raster")
def check_depth_range_and_barycentrics(variant: Variant) -> None:
    """Depth lies in [0, 1] (fragments beyond are discarded, those inside kept:
    exact coverage with the exact depth range), z = b . z_k, and the weights
    reproduce the pixel centre from the snapped vertices."""
    tris = random_triangles(12, 11, z_lo=-0.6, z_hi=1.6)
    f = _expect_exact(variant, "depth crossing 0 and 1", tris, Scissor.full(W, H))
    if f.n:
        if f.z.min() < 0 or f.z.max() > 1:
            raise AssertionError(f"{variant.id}: depth outside [0, 1]: {f.z.min()} .. {f.z.max()}")
        zz = np.einsum("fk,fk->f", f.b, tris.z[f.tri])
        if not np.allclose(zz, f.z, rtol=0, atol=1e-12):
            raise AssertionError(f"{variant.id}: z is not sum b_k z_k")
        if f.b.min() < 0:
            raise AssertionError(f"{variant.id}: negative barycentric {f.b.min()} for a covered centre")
        p = np.einsum("fk,fkc->fc", f.b, tris.snapped()[f.tri] / 256.0)
        c = np.stack([f.i + 0.5, f.j + 0.5], 1)
        err = np.abs(p - c).max()
        if err > 1e-9:
            raise AssertionError(f"{variant.id}: barycentrics miss the centre by {err} px")


def _overlapping(seed: int, n: int = 40) -> WindowTriangles:
    """Overlapping triangles with depths on a coarse grid (many exact ties,
    equal in float32 and fixed16 but not in float64), some z beyond [0, 1]."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-3, [W + 3, H + 3], (n, 1, 2)) + rng.normal(0, 7, (n, 3, 2))
    z = np.round(rng.uniform(-0.1, 1.05, (n, 3)) * 8) / 8
    z[::3] += rng.uniform(0, 1e-7, (len(z[::3]), 3))
    z[1::7] = z[0]  # coplanar copies fight
    xy[1::7] = xy[0]
    return WindowTriangles.from_arrays(xy, z)


@contract("raster")
def check_fused_resolve(variant: Variant) -> None:
    """``resolve`` (the variant's fused path, when it has one) equals
    ``rasterize`` + ``resolve_fragments`` exactly, for painter's order and every
    depth precision, with a scissor inside a larger buffer."""
    impl = variant.implementation()
    for seed in (1, 2):
        tris = _overlapping(seed)
        for sc, w, h in ((Scissor.full(W, H), W, H), (Scissor(2, 3, 19, 15), W + 5, H + 2)):
            frags = _raster(variant, tris, sc)
            for depth in [None] + [DepthTest(p) for p in DEPTH_PRECISIONS]:
                want = resolve_fragments(frags, w, h, depth)
                got = stage.resolve(impl, tris, sc, w, h, depth)
                for a in ("tri", "b", "z"):
                    g, e = getattr(got, a), getattr(want, a)
                    if g.shape != e.shape or g.dtype != e.dtype or not np.array_equal(g, e):
                        bad = "shape/dtype" if g.shape != e.shape or g.dtype != e.dtype else \
                            f"{int((g != e).reshape(h, w, -1).any(-1).sum())} pixels"
                        raise AssertionError(f"{variant.id}: fused resolve differs from rasterize + "
                                             f"resolve_fragments in {a} ({bad}), depth {depth}, {sc} in {w}x{h}, "
                                             f"triangles {tris.xy.tolist()} z {tris.z.tolist()}")


@contract("raster")
def check_empty_batch(variant: Variant) -> None:
    """An empty batch gives no fragment and an empty visibility; a batch of
    only degenerate triangles too."""
    impl = variant.implementation()
    degenerate = WindowTriangles.from_arrays([[[1, 1], [5, 5], [9, 9]], [[3.5, 3.5]] * 3])
    for tris in (WindowTriangles.empty(), degenerate):
        f = _raster(variant, tris, Scissor.full(W, H))
        if f.n:
            raise AssertionError(f"{variant.id}: {tris.n} degenerate triangles gave {f.n} fragments")
        for depth in (None, DepthTest("fixed24")):
            v = stage.resolve(impl, tris, Scissor.full(W, H), W, H, depth)
            if v.covered().any() or v.tri.shape != (H, W):
                raise AssertionError(f"{variant.id}: resolve of {tris.n} degenerate triangles covers pixels")


@contract("raster")
def check_huge_coordinates(variant: Variant) -> None:
    """Triangles with vertices at +-MAX_WINDOW_COORD (the guard band's
    limit): no overflow; centres near the scissor match the exact test."""
    big = float(MAX_WINDOW_COORD)
    tris = WindowTriangles.from_arrays([
        [[-big, -big], [big, big], [-big, big]],           # above the diagonal y = x (through centres)
        [[-big, -big], [big, -big], [big, big]],           # below it: the pair shares the diagonal
        [[-big, 7.5], [big, 7.5 + 1e-3], [-big, 9.5]],     # nearly horizontal band through rows 7..9
        [[11.5, -big], [12.5, big], [11.5, big]],          # a nearly vertical sliver along column 11
    ], np.tile([[0.25, 0.5, 0.75]], (4, 1)))
    sc = Scissor(0, 0, 16, 12)
    f = _raster(variant, tris, sc)
    count = np.zeros((sc.y1, sc.x1), int)
    np.add.at(count, (f.j[f.tri < 2], f.i[f.tri < 2]), 1)
    if not np.all(count == 1):
        raise AssertionError(f"{variant.id}: two huge triangles sharing the diagonal y = x do not cover "
                             f"each centre once: {count[::-1].tolist()}")
    rng = np.random.default_rng(3)
    for t in range(tris.n):
        got = _mask(f, t, sc.x1, sc.y1)
        pts = {(int(i), int(j)) for i, j in rng.integers(0, [sc.x1, sc.y1], (20, 2))}
        pts |= {(0, 0), (15, 11), (11, 8), (12, 8), (0, 8), (15, 7)}
        for i, j in sorted(pts):
            want = exact_covers(tris, t, i, j)
            if got[j, i] != want:
                raise AssertionError(f"{variant.id}: huge triangle {tris.xy[t].tolist()} at centre ({i}, {j}): "
                                     f"got {bool(got[j, i])}, exact {want}")
