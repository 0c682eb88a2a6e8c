"""Contract checks for the ``hsr`` stage (run on every registered variant), and its named scenes.

Each check calls the variant through :func:`workbench.stages.hsr.visible`
with the exact NumPy rasterizer (:class:`workbench.exact.visibility.ExactRaster`,
so the checks do not depend on a raster variant) and raises
``AssertionError`` naming the failing input.  Which checks bind depends on
what the variant is: a z-buffer (``needs_depth_buffer`` true) must be
exact on overlaps and follow its depth precision on a z-fighting pair; a
depth sort (``needs_depth_buffer`` false) must be exact on a stack of
distinct constant-depth planes; a splitting depth sort (tag ``"splits"``)
must be exact on the cyclic and the penetrating scene up to
:data:`SPLIT_LINE_PIXELS` pixels and must shade pieces like their parent.

Named scenes (window space, usable by tests, studies and the scene files):

* :func:`cyclic_scene`: four bars in a pinwheel on a 64 x 64 canvas, each
  bar's start lying over the previous bar's end: A over D, B over A, C over
  B, D over C -- a cycle, with no two bars penetrating.  No painting order
  of whole bars is right.
* :func:`three_bar_cycle`: the classic three bars along a triangle's sides,
  each over the next at one corner and under the previous at the other.
* :func:`penetrating_scene`: two tilted quads piercing each other along a
  vertical line, on a 64 x 64 canvas.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..exact.visibility import ExactRaster, exact_visible, visible_source, visibility_error
from ..registry import Variant
from ..stages import hsr as stage
from ..stages.raster import SUBPIXEL_SCALE, DepthTest, Scissor, Visibility, WindowTriangles
from . import contract

#: Wrong pixels a splitting depth sort may show on the named scenes: centres
#: within 1/512 pixel of a split line can fall on either side after the new
#: vertices are snapped.  On the named scenes the split lines run where
#: nothing depends on them, so the bound is tight.
SPLIT_LINE_PIXELS = 0

RASTER = ExactRaster()
PRECISIONS = ("float32", "fixed24", "fixed16", "float64")


def _quad(p0, p1, p2, p3, z0, z1, z2, z3):
    """Two triangles (p0 p1 p2), (p0 p2 p3) of a planar quad."""
    return [[p0, p1, p2], [p0, p2, p3]], [[z0, z1, z2], [z0, z2, z3]]


def cyclic_scene() -> WindowTriangles:
    """Four bars (two triangles each, source = bar 0..3) overlapping cyclically on 64 x 64.

    Each bar's depth grows linearly along it from 0.3 to 0.7; where a bar's
    far end meets the next bar's near start, the next bar is in front.
    """
    xy, z = [], []
    lo, hi = 0.3, 0.7
    bars = [  # rectangle corners counter-clockwise, depth at each corner
        ([[8, 8], [48, 8], [48, 16], [8, 16]], [lo, hi, hi, lo]),       # A: bottom, left to right
        ([[40, 8], [48, 8], [48, 48], [40, 48]], [lo, lo, hi, hi]),     # B: right, bottom to top
        ([[8, 40], [48, 40], [48, 48], [8, 48]], [hi, lo, lo, hi]),     # C: top, right to left
        ([[8, 8], [16, 8], [16, 48], [8, 48]], [hi, hi, lo, lo]),       # D: left, top to bottom
    ]
    for corners, depth in bars:
        t, d = _quad(*corners, *depth)
        xy += t
        z += d
    return WindowTriangles.from_arrays(np.array(xy, float) + 0.25, z, source=np.repeat(np.arange(4), 2))


def three_bar_cycle(size: int = 64) -> WindowTriangles:
    """Three bars (source 0..2) along the sides of a triangle, crossing near its corners:
    each bar's depth grows from 0.3 to 0.7 along it, so at every corner the bar that
    starts there lies over the one that ends there -- 1 over 0, 2 over 1, 0 over 2."""
    c = size / 2
    ang = np.radians([90.0, 210.0, 330.0])
    corners = np.stack([c + 0.36 * size * np.cos(ang), c + 0.36 * size * np.sin(ang)], 1)
    xy, z = [], []
    for k in range(3):
        a, b = corners[k], corners[(k + 1) % 3]
        u = (b - a) / np.linalg.norm(b - a)
        nrm = np.array([-u[1], u[0]]) * (0.05 * size)
        s0, s1 = a - u * 0.12 * size, b + u * 0.12 * size
        t, d = _quad(s0 - nrm, s1 - nrm, s1 + nrm, s0 + nrm, 0.3, 0.7, 0.7, 0.3)
        xy += t
        z += d
    return WindowTriangles.from_arrays(np.array(xy), z, source=np.repeat(np.arange(3), 2))


def penetrating_scene() -> WindowTriangles:
    """Two quads (source 0 and 1) on 64 x 64 piercing each other along x = 32.25:
    quad 0 is nearer on the left, quad 1 on the right."""
    t0, d0 = _quad([6, 10], [58, 10], [58, 50], [6, 50], 0.2, 0.8, 0.8, 0.2)
    t1, d1 = _quad([10, 4], [54, 8], [54, 58], [10, 54], 0.8, 0.2, 0.2, 0.8)
    xy = np.array(t0 + t1, float) + 0.25
    z = np.array(d0 + d1, float)
    # make quad 1's depth a plane through x = 32.25 at depth 0.5, like quad 0's
    z[2:] = 0.5 - (xy[2:, :, 0] - 32.25) * (0.6 / 44)
    z[:2] = 0.5 + (xy[:2, :, 0] - 32.25) * (0.6 / 52)
    return WindowTriangles.from_arrays(xy, z, source=[0, 0, 1, 1])


def constant_depth_stack(n: int = 6, size: int = 32, seed: int = 0) -> WindowTriangles:
    """``n`` overlapping triangles in distinct planes z = const, in shuffled depth order."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, size, (n, 3, 2))
    xy[:, 0] = [size * 0.1, size * 0.1]
    z = np.repeat(rng.permutation(np.linspace(0.1, 0.9, n))[:, None], 3, axis=1)
    return WindowTriangles.from_arrays(xy, z)


def _visible(variant: Variant, tris, w, h, depth=None, scissor=None):
    impl = variant.implementation()
    scissor = Scissor.full(w, h) if scissor is None else scissor
    vis, shown = stage.visible(impl, tris, RASTER, scissor, w, h, depth)
    _check_shapes(variant, vis, shown, tris, w, h)
    return vis, shown


def _check_shapes(variant, vis, shown, tris, w, h):
    assert isinstance(vis, Visibility), f"{variant.id}: visible() must return a Visibility, got {type(vis)}"
    assert isinstance(shown, WindowTriangles), f"{variant.id}: the second result must be WindowTriangles"
    assert vis.tri.shape == (h, w) and vis.tri.dtype == np.int64, \
        f"{variant.id}: Visibility.tri must be int64 ({h}, {w}), got {vis.tri.dtype} {vis.tri.shape}"
    assert vis.b.shape == (h, w, 3) and vis.b.dtype == np.float64, f"{variant.id}: Visibility.b shape {vis.b.shape}"
    assert vis.z.shape == (h, w) and vis.z.dtype == np.float64, f"{variant.id}: Visibility.z shape {vis.z.shape}"
    assert vis.tri.min(initial=-1) >= -1 and vis.tri.max(initial=-1) < shown.n, \
        f"{variant.id}: Visibility.tri indexes outside the returned batch of {shown.n}"
    assert shown.attrs.shape[2] == tris.attrs.shape[2], f"{variant.id}: the returned batch lost its attributes"
    assert set(shown.source.tolist()) <= set(tris.source.tolist()), \
        f"{variant.id}: the returned batch has sources not in the input"


def _show(img: np.ndarray) -> str:
    chars = ".0123456789abcdefghijklmnopqrstuvwxyz"
    return "\n".join("".join(chars[v + 1] if -1 <= v < len(chars) - 1 else "?" for v in row) for row in img[::-1])


def _expect_exact(variant, name, tris, w, h, depth=None, allowed=0):
    vis, shown = _visible(variant, tris, w, h, depth)
    got = visible_source(vis, shown)
    ref = exact_visible(tris, None, w, h)
    err = visibility_error(got, ref)
    if err["wrong_pixels"] > allowed:
        raise AssertionError(f"{variant.id}: {name}: {err['wrong_pixels']} wrong pixels (allowed {allowed}) "
                             f"for xy={tris.xy.tolist()} z={tris.z.tolist()}\n"
                             f"got:\n{_show(got)}\nexact:\n{_show(ref)}")
    return vis, shown


def _is_zbuffer(variant) -> bool:
    return bool(getattr(variant.implementation(), "needs_depth_buffer", True))


@contract("hsr")
def check_shapes_and_indices(variant: Variant) -> None:
    """Shapes and dtypes; Visibility.tri indexes the returned batch; the empty
    batch, zero-area triangles and an empty scissor show nothing."""
    tris = WindowTriangles.from_arrays([[[1, 1], [9, 2], [3, 7]], [[0, 0], [5, 5], [10, 10]],
                                        [[2, 0], [11, 8], [0, 8]]], z=[[0.3, 0.5, 0.7], [0.2] * 3, [0.6] * 3],
                                       attrs=np.arange(27.0).reshape(3, 3, 3))
    _visible(variant, tris, 12, 9)
    for name, t in (("empty batch", WindowTriangles.empty(2)),
                    ("zero-area triangle", WindowTriangles.from_arrays([[[1, 1], [5, 5], [9, 9]]]))):
        vis, _ = _visible(variant, t, 12, 9)
        if (vis.tri != -1).any():
            raise AssertionError(f"{variant.id}: {name} must show nothing, got\n{_show(vis.tri)}")
    vis, _ = _visible(variant, tris, 12, 9, scissor=Scissor(3, 3, 3, 9))
    if (vis.tri != -1).any():
        raise AssertionError(f"{variant.id}: an empty scissor must show nothing")
    vis, _ = _visible(variant, tris, 12, 9, scissor=Scissor(2, 1, 7, 5))
    outside = np.ones((9, 12), bool)
    outside[1:5, 2:7] = False
    if (vis.tri[outside] != -1).any():
        raise AssertionError(f"{variant.id}: pixels outside the scissor (2, 1, 7, 5) were drawn:\n{_show(vis.tri)}")
    try:
        stage.visible(variant.implementation(), tris, RASTER, Scissor(0, 0, 13, 9), 12, 9, None)
    except InputError as exc:
        assert exc.argument == "scissor", f"{variant.id}: the error must name the scissor, got {exc}"
    else:
        raise AssertionError(f"{variant.id}: a scissor larger than the frame must raise InputError")


@contract("hsr")
def check_ties_keep_the_earlier(variant: Variant) -> None:
    """Coplanar triangles at the same constant depth: the earlier one shows (the z-buffer's tie rule,
    which the depth sorts' tie-breaking reproduces).  Z-buffers are checked at the quantised
    precisions: in float64 the interpolated depths of two coplanar triangles differ by rounding."""
    xy = [[[0.5, 0.5], [10.5, 1], [2, 8.5]], [[0.5, 0.5], [10.5, 1], [2, 8.5]], [[1, 0], [11, 8], [0, 8]]]
    tris = WindowTriangles.from_arrays(xy, z=[[0.4] * 3] * 3, source=[5, 6, 7])
    depths = [DepthTest(p) for p in PRECISIONS[:3]] if _is_zbuffer(variant) else [None]
    for d in depths:
        _expect_exact(variant, f"three coplanar triangles, depth {d}", tris, 12, 9, d)


@contract("hsr")
def check_zbuffer_exact_on_overlap(variant: Variant) -> None:
    """Z-buffer: two overlapping tilted triangles, nearer first and nearer second, every precision: exact."""
    if not _is_zbuffer(variant):
        return
    a = [[0.5, 0.5], [11.5, 2], [3, 8.5]]
    b = [[1, 7.5], [2, 0.3], [11, 6]]
    for order in ((0, 1), (1, 0)):
        pair = [a, b]
        z = [[0.2, 0.4, 0.3], [0.6, 0.1, 0.7]]
        tris = WindowTriangles.from_arrays([pair[k] for k in order], z=[z[k] for k in order])
        for p in PRECISIONS:
            _expect_exact(variant, f"two overlapping triangles (order {order}), {p}", tris, 12, 9, DepthTest(p))


@contract("hsr")
def check_zbuffer_precision_z_fighting(variant: Variant) -> None:
    """Z-buffer: a pair 1e-6 apart in depth, the far one first.  16-bit depth cannot
    tell them apart (both store 26214: the earlier, far one stays); 24-bit,
    float32 and float64 can (the near one shows)."""
    if not _is_zbuffer(variant):
        return
    xy = [[[0, 0], [12, 0], [0, 9]]] * 2
    tris = WindowTriangles.from_arrays(xy, z=[[0.400001] * 3, [0.4] * 3])
    for p, want in (("fixed16", 0), ("fixed24", 1), ("float32", 1), ("float64", 1)):
        vis, _ = _visible(variant, tris, 12, 9, DepthTest(p))
        covered = vis.tri >= 0
        if not covered.any() or (vis.tri[covered] != want).any():
            raise AssertionError(f"{variant.id}: z-fighting pair (z = 0.400001 then 0.4), precision {p}: "
                                 f"want triangle {want} everywhere, got\n{_show(vis.tri)}")
        if p == "fixed16" and not np.all(vis.z[covered] == 26214.0):
            raise AssertionError(f"{variant.id}: fixed16 must store rint(0.4 * 65535) = 26214")


@contract("hsr")
def check_depth_sort_stack(variant: Variant) -> None:
    """Depth sort: overlapping triangles in distinct planes z = const, given in
    shuffled order, equal the exact reference (so does every z-buffer)."""
    for seed in range(3):
        _expect_exact(variant, f"constant-depth stack (seed {seed})", constant_depth_stack(seed=seed), 32, 32,
                      DepthTest("float64") if _is_zbuffer(variant) else None)


@contract("hsr")
def check_splitting_cyclic_and_penetrating(variant: Variant) -> None:
    """Splitting depth sort (tag 'splits') and z-buffers: exact on the cyclic and the
    penetrating scene, up to SPLIT_LINE_PIXELS pixels for the depth sort."""
    zb = _is_zbuffer(variant)
    if not zb and "splits" not in variant.tags:
        return
    for name, tris in (("cyclic pinwheel", cyclic_scene()), ("three-bar cycle", three_bar_cycle()),
                       ("penetrating quads", penetrating_scene())):
        _expect_exact(variant, name, tris, 64, 64, DepthTest("float64") if zb else None,
                      0 if zb else SPLIT_LINE_PIXELS)


@contract("hsr")
def check_pieces_shade_like_parent(variant: Variant) -> None:
    """Perspective-correct attributes of the shown (possibly split) triangle at each
    pixel equal the input triangle's at that pixel, within 1e-6 (the scene's split
    points fall on the fixed-point grid, so snapping moves no vertex; the affine
    formula would be off by ~1e-3 here)."""
    tris = penetrating_scene()
    rng = np.random.default_rng(3)
    # per quad corner (so the two triangles of a quad agree on their diagonal)
    corner = [[0, 1, 2], [0, 2, 3]]
    cw, ca = rng.uniform(0.2, 2.0, (2, 4)), rng.uniform(0, 1, (2, 4, 2))
    inv_w = np.array([cw[t // 2, corner[t % 2]] for t in range(tris.n)])
    attrs = np.array([ca[t // 2, corner[t % 2]] for t in range(tris.n)])
    tris = WindowTriangles.from_arrays(tris.xy, tris.z, inv_w, tris.source, attrs)
    depth = DepthTest("float64") if _is_zbuffer(variant) else None
    vis, shown = _visible(variant, tris, 64, 64, depth)
    jj, ii = np.nonzero(vis.tri >= 0)
    k = vis.tri[jj, ii]
    b = vis.b[jj, ii]
    pw = b * shown.inv_w[k]
    got = np.einsum("fk,fka->fa", pw, shown.attrs[k]) / pw.sum(axis=1)[:, None]
    # the parent (input) triangle with this source that covers the centre, by its snapped vertices
    s = tris.snapped()
    px = ii * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
    py = jj * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
    err = np.full(got.shape[0], np.inf)  # smallest difference over the parents that cover the centre
    for t in range(tris.n):
        p = s[t]
        a2 = (p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[1, 1] - p[0, 1]) * (p[2, 0] - p[0, 0])
        e = np.stack([(p[(m + 2) % 3, 0] - p[(m + 1) % 3, 0]) * (py - p[(m + 1) % 3, 1])
                      - (p[(m + 2) % 3, 1] - p[(m + 1) % 3, 1]) * (px - p[(m + 1) % 3, 0]) for m in range(3)], 1)
        bt = e / a2
        sel = (shown.source[k] == tris.source[t]) & (bt.min(axis=1) >= -1e-9)
        q = bt[sel] * inv_w[t]
        want = q @ attrs[t] / q.sum(axis=1)[:, None]
        err[sel] = np.minimum(err[sel], np.abs(got[sel] - want).max(axis=1))
    bad = ~(err <= 1e-6)
    if bad.any():
        f = np.nonzero(bad)[0][0]
        raise AssertionError(f"{variant.id}: at pixel ({ii[f]}, {jj[f]}) the shown triangle's perspective-"
                             f"correct attributes {got[f].tolist()} differ from its parent's by {err[f]:g} "
                             f"(penetrating scene with random inv_w and attributes)")


def hsr_matches_exact(variant: Variant, hsettings, seed: int | None = None) -> None:
    """Shows exactly the exact reference's visible primitive on random scenes without cycles or
    penetration: overlapping triangles in distinct planes z = const, vertices on a 1/4-pixel grid
    (z-buffers at float64 and fixed24 depth, depth sorts as they are).

    A property check in the form :mod:`workbench.testing.properties` registers
    (``property_check("hsr")(hsr_matches_exact)``)."""
    from hypothesis import strategies as st

    from .properties import falsify

    w, h = 12, 10

    def body(coords, levels):
        n = min(len(coords) // 6, len(levels))
        xy = np.array(coords[:6 * n], dtype=np.float64).reshape(n, 3, 2) / 4.0
        z = np.repeat(np.array(levels[:n], np.float64)[:, None] / 1000.0, 3, axis=1)
        tris = WindowTriangles.from_arrays(xy, z)
        ref = exact_visible(tris, None, w, h)
        depths = [DepthTest("float64"), DepthTest("fixed24")] if _is_zbuffer(variant) else [None]
        for d in depths:
            vis, shown = _visible(variant, tris, w, h, d)
            got = visible_source(vis, shown)
            assert np.array_equal(got, ref), f"depth {d}\ngot:\n{_show(got)}\nexact:\n{_show(ref)}"

    falsify("hsr_matches_exact", body,
            {"coords": st.lists(st.integers(-8, 56), min_size=0, max_size=36),
             "levels": st.lists(st.integers(1, 999), min_size=0, max_size=6, unique=True)}, hsettings, seed)
