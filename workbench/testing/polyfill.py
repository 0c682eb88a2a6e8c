"""Contract checks for the ``polyfill`` stage (run on every registered variant).

Each check calls the variant through the stage boundary
(:func:`workbench.stages.polyfill.fill` / :func:`~workbench.stages.polyfill.draw`)
and raises ``AssertionError`` naming the failing input.  The checks cover the
half-open (bottom-left) rule on edges through pixel centres, the two fill
rules, nested and self-intersecting contours, degenerate polygons, clipping,
the empty batch, watertightness of a shared edge, extreme coordinates and
``draw`` against ``fill``.  Expected results are either written out by hand
or computed by the exact reference :mod:`workbench.exact.polyfill`.
"""

from __future__ import annotations

import numpy as np

from ..exact.polyfill import exact_mask
from ..registry import Variant
from ..stages import polyfill as stage
from ..stages.polyfill import MAX_COORD, Polygons, Spans
from ..workloads import star_polygon
from . import contract

W, H = 12, 10


def _show(mask: np.ndarray) -> str:
    """A mask as text, top row first ('#' covered)."""
    return "\n".join("".join("#" if c else "." for c in row) for row in mask[::-1])


def _fill(variant: Variant, polygons: Polygons, width: int = W, height: int = H) -> Spans:
    spans = stage.fill(variant.implementation(), polygons, width, height)
    try:
        spans.check(polygons.n_polygons, width, height)
    except Exception as exc:
        raise AssertionError(f"{variant.id}: malformed spans for {_describe(polygons)}: {exc}") from None
    return spans


def _describe(polygons: Polygons) -> str:
    parts = []
    for p in range(polygons.n_polygons):
        rule = "nonzero" if polygons.rule[p] else "even-odd"
        parts.append(f"[{rule}] " + "; ".join(str(polygons.contour(c).tolist()) for c in polygons.contours_of(p)))
    return " | ".join(parts) or "(empty batch)"


def _expect(variant: Variant, name: str, polygons: Polygons, p: int, got: np.ndarray, want: np.ndarray):
    if not np.array_equal(got, want):
        raise AssertionError(
            f"{variant.id}: case {name!r}, polygon {p} = {_describe(polygons.polygon(p))}\n"
            f"got:\n{_show(got)}\nexpected:\n{_show(want)}")


def _square(x0, y0, x1, y1, ccw=True):
    pts = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    return pts if ccw else pts[::-1]


def named_cases() -> list[tuple[str, Polygons]]:
    """The named polygons every variant must fill exactly (canvas W x H = 12 x 10)."""
    star = star_polygon(5.5, 4.5, 4.4, 5, 2).tolist()
    cases = [
        ("rectangle, edges through centres", [[_square(1.5, 1.5, 4.5, 3.5)]], "even-odd"),
        ("triangle, vertices on centres", [[[[2.5, 1.5], [8.5, 1.5], [2.5, 7.5]]]], "even-odd"),
        ("triangle, vertex on centre, clockwise", [[[[6.5, 8.5], [10.5, 0.5], [1.5, 2.0]]]], "nonzero"),
        ("horizontal edges at centre height", [[[[1.0, 2.5], [6.0, 2.5], [9.0, 5.5], [3.0, 5.5]]]], "even-odd"),
        ("pentagram even-odd", [[star]], "even-odd"),
        ("pentagram nonzero", [[star]], "nonzero"),
        ("square with hole, same orientation, even-odd",
         [[_square(1, 1, 10, 9), _square(3.5, 3.5, 7.5, 6.5)]], "even-odd"),
        ("square with hole, same orientation, nonzero",
         [[_square(1, 1, 10, 9), _square(3.5, 3.5, 7.5, 6.5)]], "nonzero"),
        ("square with hole, opposite orientation, even-odd",
         [[_square(1, 1, 10, 9), _square(3.5, 3.5, 7.5, 6.5, ccw=False)]], "even-odd"),
        ("square with hole, opposite orientation, nonzero",
         [[_square(1, 1, 10, 9), _square(3.5, 3.5, 7.5, 6.5, ccw=False)]], "nonzero"),
        ("bow-tie even-odd", [[[[1, 1], [10.5, 8.5], [10.5, 1], [1, 8.5]]]], "even-odd"),
        ("bow-tie nonzero", [[[[1, 1], [10.5, 8.5], [10.5, 1], [1, 8.5]]]], "nonzero"),
        ("overlapping contours nonzero", [[_square(1, 1, 7, 7), _square(4, 3, 11, 9)]], "nonzero"),
        ("partly outside the canvas", [[[[-5.3, -4.1], [15.2, 2.7], [3.3, 14.9]]]], "nonzero"),
    ]
    return [(name, Polygons.from_contours(polys, rule)) for name, polys, rule in cases]


def degenerate_cases() -> list[tuple[str, Polygons]]:
    """Polygons that cover nothing."""
    cases = [
        ("collinear vertices", [[[[1, 1], [5, 4], [9, 7]]]]),
        ("collinear through centres", [[[[0.5, 0.5], [3.5, 3.5], [8.5, 8.5], [2.5, 2.5]]]]),
        ("repeated vertices", [[[[2.5, 2.5], [2.5, 2.5], [7.5, 2.5], [7.5, 2.5]]]]),
        ("one point", [[[[4.5, 4.5], [4.5, 4.5], [4.5, 4.5]]]]),
        ("vertical segment there and back", [[[[3.5, 1], [3.5, 8], [3.5, 4]]]]),
        ("two-vertex contour", [[[[1, 1], [9, 8]]]]),
        ("one-vertex contour", [[[[4.5, 4.5]]]]),
        ("empty contour", [[[]]]),
        ("polygon without contours", [[]]),
        ("fully outside, right", [[_square(20, 2, 30, 8)]]),
        ("fully outside, below", [[_square(2, -8, 9, -0.6)]]),
        ("fully outside, left", [[_square(-9, 1, -0.5, 9)]]),
        ("below, top edge through row 0's centres", [[_square(2, -5, 9, 0.5)]]),
        ("right of the canvas, left edge through column W's centres", [[_square(12.5, 1, 20, 9)]]),
    ]
    return [(name, Polygons.from_contours(polys, "nonzero")) for name, polys in cases]


@contract("polyfill")
def check_half_open_rectangle(variant: Variant) -> None:
    """A rectangle whose edges pass through pixel centres: left and bottom
    edges are in, right and top edges out."""
    polys = Polygons.from_contours([[_square(1.5, 1.5, 4.5, 3.5)]])
    want = np.zeros((H, W), dtype=bool)
    want[1:3, 1:4] = True  # centres x in {1.5, 2.5, 3.5}, y in {1.5, 2.5}
    _expect(variant, "rectangle, edges through centres", polys, 0, _fill(variant, polys).mask(W, H, 0), want)
    # The same with the opposite orientation and as a triangle pair's hull.
    rev = Polygons.from_contours([[_square(1.5, 1.5, 4.5, 3.5, ccw=False)]], "nonzero")
    _expect(variant, "rectangle, clockwise", rev, 0, _fill(variant, rev).mask(W, H, 0), want)


@contract("polyfill")
def check_named_cases_match_exact(variant: Variant) -> None:
    """Every named case equals the exact mask (Fractions on the snapped vertices)."""
    for name, polys in named_cases():
        spans = _fill(variant, polys)
        _expect(variant, name, polys, 0, spans.mask(W, H, 0), exact_mask(polys, 0, W, H))


@contract("polyfill")
def check_fill_rules(variant: Variant) -> None:
    """Pentagram: centre outside for odd-even, inside for nonzero; a square
    hole is outside for odd-even, and for nonzero only when oriented oppositely."""
    star = star_polygon(6.5, 4.5, 4.4, 5, 2).tolist()  # its centre is pixel (6, 4)'s centre
    for rule, want in (("even-odd", False), ("nonzero", True)):
        polys = Polygons.from_contours([[star]], rule)
        m = _fill(variant, polys).mask(W, H, 0)
        if m[4, 6] != want or not m[8, 6] or m[0, 0]:
            raise AssertionError(f"{variant.id}: pentagram {rule}: centre covered={m[4, 6]} (want {want})\n{_show(m)}")
    for ccw_hole in (True, False):
        for rule in ("even-odd", "nonzero"):
            polys = Polygons.from_contours([[_square(1, 1, 10, 9), _square(3.5, 3.5, 7.5, 6.5, ccw=ccw_hole)]], rule)
            m = _fill(variant, polys).mask(W, H, 0)
            want_hole = rule == "nonzero" and ccw_hole
            if m[4, 5] != want_hole or not m[1, 1] or not m[8, 9]:
                raise AssertionError(f"{variant.id}: square with hole ({'same' if ccw_hole else 'opposite'} "
                                     f"orientation, {rule}): hole covered={m[4, 5]} (want {want_hole})\n{_show(m)}")


@contract("polyfill")
def check_degenerate_cover_nothing(variant: Variant) -> None:
    """Zero-area polygons, contours of < 3 vertices and polygons off the canvas
    give no spans; the empty batch gives empty spans."""
    for name, polys in degenerate_cases():
        spans = _fill(variant, polys)
        if spans.n:
            raise AssertionError(f"{variant.id}: {name} {_describe(polys)} must cover nothing, got\n"
                                 f"{_show(spans.mask(W, H))}")
    empty = Polygons.from_contours([])
    spans = _fill(variant, empty)
    if spans.n or not all(isinstance(a, np.ndarray) and a.dtype == np.int64 for a in
                          (spans.prim, spans.j, spans.i0, spans.i1)):
        raise AssertionError(f"{variant.id}: the empty batch must give empty int64 spans, got {spans}")


@contract("polyfill")
def check_batch_equals_single(variant: Variant) -> None:
    """Polygons are filled independently: the batch's spans of polygon p are
    those of polygon p alone, in (prim, j, i0) order; degenerate ones add none."""
    cases = named_cases() + degenerate_cases()
    batch = Polygons.from_arrays(
        np.concatenate([c.vertices for _, c in cases]),
        np.concatenate([[0]] + [c.contour_start[1:] + sum(d.vertices.shape[0] for _, d in cases[:k])
                                for k, (_, c) in enumerate(cases)]),
        np.concatenate([[0]] + [c.polygon_start[1:] + sum(d.n_contours for _, d in cases[:k])
                                for k, (_, c) in enumerate(cases)]),
        np.concatenate([c.rule for _, c in cases]))
    spans = _fill(variant, batch)
    for p, (name, single) in enumerate(cases):
        one = _fill(variant, single)
        sel = spans.prim == p
        if not (np.array_equal(spans.j[sel], one.j) and np.array_equal(spans.i0[sel], one.i0)
                and np.array_equal(spans.i1[sel], one.i1)):
            raise AssertionError(f"{variant.id}: case {name!r} differs inside a batch (polygon {p}) "
                                 f"from alone: {_describe(single)}")


@contract("polyfill")
def check_watertight_shared_edge(variant: Variant) -> None:
    """Two triangles sharing a diagonal through pixel centres cover every centre
    of their square exactly once: no gap, no double hit."""
    a, b, c, d = [1.5, 0.5], [9.5, 0.5], [9.5, 8.5], [1.5, 8.5]  # edges through centres
    want = np.zeros((H, W), dtype=np.int64)
    want[0:8, 1:9] = 1
    for name, tris in (("diagonal", [[a, b, c], [a, c, d]]), ("anti-diagonal", [[a, b, d], [b, c, d]]),
                       ("diagonal, mixed orientation", [[a, b, c], [a, d, c]]),
                       ("fan of four", [[a, b, [5.5, 4.5]], [b, c, [5.5, 4.5]], [c, d, [5.5, 4.5]],
                                        [d, a, [5.5, 4.5]]])):
        polys = Polygons.from_triangles(np.array(tris, dtype=float))
        spans = _fill(variant, polys)
        hits = sum(spans.mask(W, H, p).astype(np.int64) for p in range(polys.n_polygons))
        if not np.array_equal(hits, want):
            raise AssertionError(f"{variant.id}: triangles {name} {tris} are not watertight; hit counts "
                                 f"(top row first):\n" + "\n".join("".join(str(v) for v in row)
                                                                  for row in hits[::-1]))


@contract("polyfill")
def check_extreme_coordinates(variant: Variant) -> None:
    """Vertices at +-MAX_COORD: no overflow; a huge square covers the canvas and
    a huge triangle matches the exact mask."""
    m = float(MAX_COORD)
    polys = Polygons.from_contours([[_square(-m, -m, m, m)]], "nonzero")
    spans = _fill(variant, polys)
    if not spans.mask(W, H, 0).all():
        raise AssertionError(f"{variant.id}: the square of side 2 MAX_COORD must cover the canvas:\n"
                             f"{_show(spans.mask(W, H, 0))}")
    for tri in ([[-m, -m], [m, -m + 3.0], [4.25, m]], [[m, m], [-m, 5.5], [m, -m]],
                [[-m, 4.5], [m, 4.5 + 1 / 256], [m, 4.5 + 2 / 256]]):
        polys = Polygons.from_contours([[tri]])
        _expect(variant, "extreme triangle", polys, 0, _fill(variant, polys).mask(W, H, 0),
                exact_mask(polys, 0, W, H))


@contract("polyfill")
def check_draw_matches_fill(variant: Variant) -> None:
    """draw() paints what painting fill()'s spans paints, later polygons on top,
    for an RGB uint8 and a single-channel float frame buffer."""
    contours = [[_square(0.5, 0.5, 8, 7)], [[[2, 2], [11, 3], [6, 9.5]]],
                [_square(4.5, 1.5, 6.5, 8.5), _square(5, 4, 6, 5)], [[[-4, -4], [30, 2], [-3, 40]]]]
    rules = ["even-odd", "nonzero", "even-odd", "nonzero"]
    impl = variant.implementation()
    rgb = np.array([[200, 10, 10], [10, 200, 10], [10, 10, 200], [7, 7, 7]], dtype=np.uint8)
    for fb0, cols in ((np.full((H, W, 3), 33, dtype=np.uint8), rgb),
                      (np.full((H, W), -1.0), np.array([0.25, 0.5, 0.75, 1.0]))):
        for n in (4, 3):  # with and without the last polygon, which covers everything
            polys = Polygons.from_contours(contours[:n], rules[:n])
            got = fb0.copy()
            stage.draw(impl, polys, got, cols[:n])
            want = fb0.copy()
            stage.paint_spans(_fill(variant, polys), want, cols[:n])
            if not np.array_equal(got, want):
                bad = np.argwhere(got != want)[0]
                raise AssertionError(f"{variant.id}: draw() differs from painting fill()'s spans at "
                                     f"[j, i] = {bad[:2].tolist()} (frame buffer {fb0.dtype}{fb0.shape}, "
                                     f"{n} polygons): {_describe(polys)}")
    # drawing nothing leaves the frame buffer alone
    fb = np.full((H, W, 3), 5, dtype=np.uint8)
    stage.draw(impl, Polygons.from_contours([]), fb, np.zeros((0, 3), dtype=np.uint8))
    if (fb != 5).any():
        raise AssertionError(f"{variant.id}: drawing an empty batch changed the frame buffer")
