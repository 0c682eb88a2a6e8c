"""Contract checks for stage ``tri_clip`` (workbench.stages.tri_clip; docs/conventions.md "Clipping").

Each check calls the variant through the stage boundary
(:func:`workbench.stages.tri_clip.clip`), so validation is part of what is
checked, and raises ``AssertionError`` naming the failing input.  Two kinds
of variant are told apart by the tag ``guard_band``:

* full clippers (Sutherland-Hodgman): output inside the closed clip volume
  -w <= x, y, z <= w;
* guard-band clippers: output inside z >= -w, |x| <= gx w, |y| <= gy w (the
  far plane and the viewport sides are left to the rasterizer).

Both must output w > 0 with 1 / w finite, keep the input's order and
orientation, pass triangles inside the clip volume through unchanged,
drop triangles wholly outside one of its planes, and keep the visible
area: the area in NDC of the output clipped exactly to the real volume
equals the exact clip's (:mod:`workbench.exact.tri_clip`) within
``AREA_TOL`` = 1e-9 relative.

Tolerances: a vertex may lie outside its volume by ``TOL_ULPS`` = 16 ulp
of M (16 * 2**-52 * M, M the largest |coordinate| of its input triangle);
attributes equal to the position (and an affine function of it) must
come out equal to the output position within the same 16 ulp of M (a
clipped coordinate may be snapped onto its plane, a rounding-level move).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import InputError
from ..exact.tri_clip import clip_exact, clip_triangle_exact, ndc_area, orientation
from ..registry import Variant
from ..stages.tri_clip import ClipTriangles, GuardBand, clip
from . import contract

TOL_ULPS = 16
EPS = 2.0 ** -52
AREA_TOL = 1e-9
#: The band used by the checks: different widths catch x / y mix-ups.
GUARD = GuardBand(2.0, 3.0)


def banded(variant: Variant) -> bool:
    """Whether the variant clips to a guard band only (tag ``guard_band``)."""
    return "guard_band" in variant.tags


def run(variant: Variant, xyzw, attrs=None, source=None, guard: GuardBand = GUARD):
    """Validate the input, clip it with the variant, check the output's
    shapes, dtypes and finiteness; returns (input, output)."""
    tris = ClipTriangles.from_arrays(xyzw, attrs, source)
    out = clip(variant.implementation(), tris, guard)
    where = f"clip(xyzw={tris.xyzw.tolist()}, guard={guard})"
    assert isinstance(out, ClipTriangles), f"{where}: returned {type(out).__name__}, not ClipTriangles"
    t = out.xyzw.shape[0] if isinstance(out.xyzw, np.ndarray) else -1
    for name, arr, shape, dtype in (("xyzw", out.xyzw, (t, 3, 4), np.float64),
                                    ("attrs", out.attrs, (t, 3, tris.n_attrs), np.float64),
                                    ("source", out.source, (t,), np.int64)):
        assert isinstance(arr, np.ndarray) and arr.shape == shape and arr.dtype == dtype, \
            f"{where}: output {name} must be {dtype.__name__} {shape}, got {getattr(arr, 'dtype', None)} {getattr(arr, 'shape', None)}"
    assert np.isfinite(out.xyzw).all() and np.isfinite(out.attrs).all(), f"{where}: output holds NaN or inf"
    return tris, out


def _scale(tris: ClipTriangles) -> np.ndarray:
    """M per input triangle: its largest |coordinate| (at least 1e-300)."""
    return np.maximum(np.abs(tris.xyzw).max(axis=(1, 2), initial=0.0), 1e-300)


def assert_in_volume(variant, tris, out, guard=GUARD, where=""):
    """Every output vertex in the variant's volume within TOL_ULPS of M, and w > 0,
    1/w finite (inputs numbered 0..M-1 by their source)."""
    w = out.xyzw[..., 3]
    bad = np.flatnonzero(~(w > 0).all(axis=1) | ~np.isfinite(1.0 / np.where(w > 0, w, 1.0)).all(axis=1))
    assert bad.size == 0, f"{where}: piece {bad[0]} has w <= 0 or 1/w infinite: {out.xyzw[bad[0]].tolist()}"
    x, y, z = out.xyzw[..., 0], out.xyzw[..., 1], out.xyzw[..., 2]
    gx, gy = (guard.gx, guard.gy) if banded(variant) else (1.0, 1.0)
    excess = np.maximum.reduce([np.abs(x) - gx * w, np.abs(y) - gy * w, -z - w])
    if not banded(variant):
        excess = np.maximum(excess, z - w)
    src = out.source
    tol = TOL_ULPS * EPS * _scale(tris)[src]
    bad = np.flatnonzero((excess > tol[:, None]).any(axis=1))
    volume = f"guard band {guard}" if banded(variant) else "clip volume"
    assert bad.size == 0, (f"{where}: piece {bad[0]} {out.xyzw[bad[0]].tolist()} lies outside the {volume} "
                           f"by {excess[bad[0]].max():g} (input {tris.xyzw[src[bad[0]]].tolist()})")


def assert_area_kept(tris, out, where="", tol=AREA_TOL):
    """Per input, the NDC area of its pieces clipped exactly to the real volume
    equals the exact clip's area within ``tol`` relative (absolute below area 1);
    an input whose exact clip has an area above ``tol`` shows at least one piece."""
    exact = clip_exact(tris)
    for row, want in enumerate(exact):
        a_exact = ndc_area(want) if want else Fraction(0)
        a_got = Fraction(0)
        shown = False
        for p in np.flatnonzero(out.source == tris.source[row]):
            visible = clip_triangle_exact(out.xyzw[p].tolist())
            if visible:
                shown = True
                a_got += ndc_area(visible)
        ctx = f"{where}: input {tris.xyzw[row].tolist()}"
        if want and abs(a_exact) > tol:
            assert shown, f"{ctx}: nothing of it is visible, exact clip has area {float(a_exact)}"
        err = abs(a_got - a_exact)
        assert err <= Fraction(tol) * max(abs(a_exact), Fraction(1)), \
            f"{ctx}: visible NDC area {float(a_got)!r}, exact {float(a_exact)!r}"


@contract("tri_clip")
def check_output_well_formed(variant: Variant):
    """A random batch (inside, crossing, outside, behind the eye) with attributes gives a
    well-formed ClipTriangles inside the variant's volume, w > 0."""
    rng = np.random.default_rng(5)
    xyzw = rng.uniform(-2, 2, (60, 3, 4))
    attrs = rng.uniform(-1, 1, (60, 3, 2))
    tris, out = run(variant, xyzw, attrs)
    assert out.n > 0, "random batch: every triangle was dropped"
    assert_in_volume(variant, tris, out, where="random batch")


@contract("tri_clip")
def check_source_order_kept(variant: Variant):
    """Pieces come in input order and carry the input's source (pieces of a before those of b > a)."""
    rng = np.random.default_rng(6)
    xyzw = rng.uniform(-2, 2, (40, 3, 4))
    xyzw[::3, :, 3] = 1.0  # some certainly visible
    source = rng.permutation(1000)[:40] + 5
    tris, out = run(variant, xyzw, source=source)
    pos = {int(s): i for i, s in enumerate(source.tolist())}
    order = [pos.get(int(s), -1) for s in out.source.tolist()]
    assert -1 not in order, f"pieces carry sources {out.source.tolist()} not in the input's {source.tolist()}"
    assert order == sorted(order), f"pieces out of input order: input rows {order}"


@contract("tri_clip")
def check_trivially_inside_unchanged(variant: Variant):
    """Triangles inside the closed clip volume (on its faces, lying in a face, at a corner)
    come back as one piece each, bit for bit, attributes included."""
    xyzw = [[[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]],
            [[1, 1, 1, 1], [-1, -1, -1, 1], [1, -1, 0.25, 1]],
            [[2, 0, 0, 2], [2, 2, 0, 2], [3, -3, 3, 3]],          # in the plane x = w
            [[-0.5, 0.5, -2, 2], [1e-3, 0, 0, 1e-2], [4, 4, 4, 4]],
            [[0.1, 0.2, -1, 1], [0.3, -0.2, -1, 1], [0.2, 0.4, -1, 1]],  # on the near plane
            [[0.1, 0.2, 1, 1], [0.3, -0.2, 1, 1], [0.2, 0.4, 1, 1]]]     # on the far plane
    attrs = np.arange(len(xyzw) * 3 * 2, dtype=float).reshape(-1, 3, 2)
    tris, out = run(variant, xyzw, attrs)
    assert out.n == tris.n and np.array_equal(out.source, tris.source), \
        f"inside triangles {tris.xyzw.tolist()}: got {out.n} pieces with sources {out.source.tolist()}"
    assert np.array_equal(out.xyzw, tris.xyzw) and np.array_equal(out.attrs, tris.attrs), \
        f"inside triangles changed: {tris.xyzw.tolist()} -> {out.xyzw.tolist()}"


@contract("tri_clip")
def check_fully_outside_dropped(variant: Variant):
    """Triangles wholly outside one of the six planes, or wholly behind the eye, are dropped
    (guard-band variants included: their trivial reject uses the real planes)."""
    xyzw = [[[2, 0, 0, 1], [3, 1, 0, 1], [1.5, -1, 0.5, 1]],       # right of x = w
            [[-2, 0, 0, 1], [-3, 1, 0, 1], [-1.5, -1, 0.5, 1]],    # left
            [[0, 2, 0, 1], [1, 3, 0, 1], [-1, 1.5, 0.5, 1]],       # above
            [[0, -2, 0, 1], [1, -3, 0, 1], [-1, -1.5, 0.5, 1]],    # below
            [[0, 0, -2, 1], [0.5, 0, -3, 1], [0, 0.5, -1.5, 1]],   # in front of near
            [[0, 0, 2, 1], [0.5, 0, 3, 1], [0, 0.5, 1.5, 1]],      # beyond far
            [[0, 0, 0, -1], [0.1, 0.2, 0.3, -2], [0, 0.5, 0, -0.5]]]  # behind the eye
    tris, out = run(variant, xyzw)
    assert out.n == 0, f"outside triangles: got pieces of sources {out.source.tolist()}: {out.xyzw.tolist()}"


@contract("tri_clip")
def check_crossing_planes_area(variant: Variant):
    """Triangles crossing one, two or all of the planes keep the visible area (exact
    reference, 1e-9) and stay inside the variant's volume."""
    xyzw = [[[0, 0, 0, 1], [3, 0, 0, 1], [0, 0.5, 0, 1]],
            [[-3, -3, 0, 1], [3, -3, 0, 1], [0, 3, 0, 1]],          # larger than the viewport
            [[-9, -9, -9, 1], [9, -9, 9, 1], [0, 9, 0, 1]],
            [[0, 0, -3, 1], [0.5, 0, 3, 1], [0, 0.5, 0, 1]],        # through near and far
            [[-20, 0.25, 0, 1], [20, 0.25, 0, 1], [0, 0.5, 0.5, 1]],  # beyond the band
            [[-1.5, 1.5, 0, 1], [1.5, 1.5, 0, 1], [0, -0.5, 0, 1]]]
    tris, out = run(variant, xyzw)
    assert_in_volume(variant, tris, out, where="crossing")
    assert_area_kept(tris, out, where="crossing")


@contract("tri_clip")
def check_crossing_w0(variant: Variant):
    """Triangles with one or two vertices behind the eye (w < 0) are clipped before
    division: w > 0 out, inside the volume, the exact visible area."""
    xyzw = [[[0, 0, 0.5, 1], [0.5, 0, 0.5, 1], [0, 0.5, -2, -1]],       # one vertex behind
            [[0, 0, 0.5, 1], [0.5, 0.5, -1, -1], [-0.5, 0.5, -2, -1]],  # two behind
            [[-2, -2, -0.5, -0.5], [2, -2, 1.5, 1.5], [0, 2, 1, 1]],
            [[0.2, 0.1, -3, -3], [-0.3, 0.4, 2, 2], [0.1, -0.5, 0.9, 1]]]
    tris, out = run(variant, xyzw)
    assert out.n > 0, f"crossing w = 0: everything dropped for {tris.xyzw.tolist()}"
    assert_in_volume(variant, tris, out, where="crossing w = 0")
    assert_area_kept(tris, out, where="crossing w = 0")


@contract("tri_clip")
def check_attributes_linear(variant: Variant):
    """Attributes are interpolated linearly in clip space with the position's parameter:
    with attributes (x, y, z, w, 3x - 2y + z + w/2 + 1) the output's equal its own
    position (and that affine function of it) within 16 ulp of M."""
    rng = np.random.default_rng(8)
    xyzw = rng.uniform(-2, 2, (80, 3, 4))
    xyzw[:20, :, 3] = rng.uniform(0.5, 2, (20, 3))
    aff = lambda p: 3 * p[..., 0] - 2 * p[..., 1] + p[..., 2] + 0.5 * p[..., 3] + 1.0
    attrs = np.concatenate([xyzw, aff(xyzw)[..., None]], axis=2)
    tris, out = run(variant, xyzw, attrs)
    assert out.n > 0
    tol = TOL_ULPS * EPS * _scale(tris)[out.source]
    err_pos = np.abs(out.attrs[..., :4] - out.xyzw).max(axis=(1, 2))
    err_aff = np.abs(out.attrs[..., 4] - aff(out.xyzw)).max(axis=1)
    bad = np.flatnonzero((err_pos > tol) | (err_aff > 8 * tol + 16 * EPS))
    assert bad.size == 0, (f"attributes not linear in clip space: input {tris.xyzw[out.source[bad[0]]].tolist()} "
                           f"piece {out.xyzw[bad[0]].tolist()} attrs {out.attrs[bad[0]].tolist()}")


@contract("tri_clip")
def check_orientation_kept(variant: Variant):
    """Every piece of non-zero area keeps its input's orientation after division
    (both windings, inputs crossing w = 0 included)."""
    rng = np.random.default_rng(9)
    xyzw = rng.uniform(-2, 2, (60, 3, 4))
    xyzw = np.concatenate([xyzw, xyzw[:, ::-1]])
    tris, out = run(variant, xyzw)
    for p in range(out.n):
        v = out.xyzw[p]
        ndc = v[:, :2] / v[:, 3:4]
        area = (ndc[1, 0] - ndc[0, 0]) * (ndc[2, 1] - ndc[0, 1]) - (ndc[1, 1] - ndc[0, 1]) * (ndc[2, 0] - ndc[0, 0])
        if abs(area) < 1e-9:
            continue
        want = orientation(tris.xyzw[out.source[p]].tolist())
        assert want != 0 and (area > 0) == (want > 0), \
            f"orientation flipped: input {tris.xyzw[out.source[p]].tolist()} -> piece {v.tolist()}"


@contract("tri_clip")
def check_empty_batch(variant: Variant):
    """An empty batch gives an empty, well-formed result that keeps the attribute count."""
    for k in (0, 3):
        _, out = run(variant, np.zeros((0, 3, 4)), np.zeros((0, 3, k)))
        assert out.n == 0 and out.attrs.shape == (0, 3, k), f"empty batch with {k} attributes: {out}"


@contract("tri_clip")
def check_w_zero_and_apex(variant: Variant):
    """Geometry at w = 0: all three vertices at the apex, a triangle through the eye
    (edge-on), vertices at infinity: nothing with w <= 0 comes out, nothing visible is lost."""
    xyzw = [[[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
            [[0, 0, 0, 0], [0.5, 0, 0, 1], [0, 0.5, 0, 1]],        # through the apex: edge-on
            [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]],            # at infinity
            [[0, 0, 1, 0], [-0.5, -0.5, 0, 1], [0.5, -0.5, 0, 1]],  # one vertex at infinity
            [[0, 0, 0, 0], [1, 1, 1, 1], [-1, 1, 1, 1]]]
    tris, out = run(variant, xyzw)
    assert_in_volume(variant, tris, out, where="w = 0")
    assert_area_kept(tris, out, where="w = 0")


@contract("tri_clip")
def check_tiny_and_huge_coordinates(variant: Variant):
    """The same crossing triangles scaled by 1e30 and by 1e-300 (both are the same
    projective triangles) clip correctly: inside, exact visible area."""
    base = np.array([[[0, 0, 0.5, 1], [0.5, 0, 0.5, 1], [0, 0.5, -2, -1]],
                     [[-3, -3, 0, 1], [3, -3, 0, 1], [0, 3, 0, 1]],
                     [[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]]])
    for s in (1e30, 1e-300):
        tris, out = run(variant, base * s)
        assert out.n > 0, f"scaled by {s:g}: everything dropped"
        assert_in_volume(variant, tris, out, where=f"scaled by {s:g}")
        assert_area_kept(tris, out, where=f"scaled by {s:g}")


@contract("tri_clip")
def check_bad_input_errors(variant: Variant):
    """Non-finite coordinates name ``triangles.xyzw``; a guard-band variant refuses a
    band narrower than the viewport or not finite, naming ``guard``."""
    try:
        run(variant, [[[np.nan, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]]])
    except InputError as exc:
        assert exc.argument == "triangles.xyzw", f"NaN vertex: error names {exc.argument!r}"
    else:
        raise AssertionError("a NaN vertex was accepted")
    if banded(variant):
        for g in ((0.5, 2.0), (2.0, float("nan")), (float("inf"), 2.0)):
            # A bad band is refused where it is made (GuardBand validates itself) or, for a band
            # built around the validation, by the variant.
            bad = object.__new__(GuardBand)
            object.__setattr__(bad, "gx", g[0])
            object.__setattr__(bad, "gy", g[1])
            for make in (lambda: GuardBand(*g), lambda: bad):
                try:
                    run(variant, [[[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]]], guard=make())
                except InputError as exc:
                    assert exc.argument == "guard", f"{g}: error names {exc.argument!r}"
                else:
                    raise AssertionError(f"GuardBand{g} was accepted")
