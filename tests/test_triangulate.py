"""Property tests for every triangulate variant (parametrised over the registry)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, strategies as st

from workbench.errors import InputError
from workbench.registry import get_registry
from workbench.stages.polyfill import Polygons
from workbench.stages.triangulate import triangulate
from workbench.testing.triangulate import check_triangulation, spiral_polygon

VARIANTS = get_registry().variants(stage="triangulate")
ALL = [pytest.param(v, id=v.id, marks=() if v.available else pytest.mark.skip(reason=v.unavailable_reason))
       for v in VARIANTS]


@st.composite
def star_shaped(draw):
    """A simple polygon star-shaped about its centre: vertices by increasing angle
    (every angular gap < pi), random radii; sometimes on an integer grid
    (collinear and repeated vertices), sometimes clockwise."""
    n = draw(st.integers(3, 40))
    weights = np.array(draw(st.lists(st.integers(1, 10), min_size=n, max_size=n)), dtype=float)
    assume(weights.max() < weights.sum() / 2)
    ang = draw(st.floats(0, 2 * np.pi)) + np.cumsum(weights) / weights.sum() * 2 * np.pi
    radii = np.array(draw(st.lists(st.floats(0.5, 30.0), min_size=n, max_size=n)))
    pts = np.stack([40 + radii * np.cos(ang), 40 + radii * np.sin(ang)], axis=1)
    if draw(st.booleans()):
        pts = pts[::-1]
    return np.ascontiguousarray(pts)


@st.composite
def orthogonal(draw):
    """An x-monotone orthogonal polygon: columns whose bottom and top follow random
    walks (overlapping neighbours keep it simple); flat steps give collinear and
    repeated vertices."""
    m = draw(st.integers(1, 12))
    widths = draw(st.lists(st.integers(1, 3), min_size=m, max_size=m))
    b, t = [0], [draw(st.integers(1, 4))]
    for _ in range(m - 1):
        nb = b[-1] + draw(st.integers(-2, 2))
        nt = max(t[-1] + draw(st.integers(-2, 2)), nb + 1)
        if max(nb, b[-1]) >= min(nt, t[-1]):
            nb, nt = b[-1], t[-1]
        b.append(nb)
        t.append(nt)
    x = np.concatenate([[0], np.cumsum(widths)])
    pts = []
    for k in range(m):
        pts += [(x[k], b[k]), (x[k + 1], b[k])]
    for k in range(m - 1, -1, -1):
        pts += [(x[k + 1], t[k]), (x[k], t[k])]
    scale = draw(st.sampled_from([1.0, 2.0, 0.75, 3.3]))
    pts = np.array(pts, dtype=float) * scale + 5.0
    if draw(st.booleans()):
        pts = pts[::-1]
    return np.ascontiguousarray(pts)


def _batch(contours):
    return Polygons.from_contours([[c] for c in contours])


@pytest.mark.parametrize("variant", ALL)
@given(polys=st.lists(star_shaped(), min_size=1, max_size=4))
def test_star_shaped_polygons(variant, polys):
    batch = _batch(polys)
    try:
        t = triangulate(variant.implementation(), batch)
    except InputError as exc:
        # only possible when snapping to 1/256 pixel merged or crossed vertices
        assume("not simple" not in str(exc))
        raise
    check_triangulation(variant.id, batch, t, f"star-shaped polygons {polys}")


@pytest.mark.parametrize("variant", ALL)
@given(polys=st.lists(orthogonal(), min_size=1, max_size=4))
def test_orthogonal_polygons(variant, polys):
    batch = _batch(polys)
    t = triangulate(variant.implementation(), batch)
    check_triangulation(variant.id, batch, t, f"orthogonal polygons {polys}")


def _outcome(variant, batch):
    try:
        t = triangulate(variant.implementation(), batch)
    except InputError as exc:
        return ("error", str(exc))
    return ("ok", t.tri.tolist(), t.prim.tolist())


@given(polys=st.lists(st.one_of(star_shaped(), orthogonal(),
                                st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=0, max_size=8)
                                .map(lambda p: np.array(p, dtype=float).reshape(-1, 2))),
                      min_size=0, max_size=4))
def test_backends_agree_bit_for_bit(polys):
    """Identical triangles, or the identical error, on every backend (random small
    integer contours are often not simple)."""
    batch = _batch(polys)
    outs = [(v.id, _outcome(v, batch)) for v in VARIANTS if v.available]
    for vid, out in outs[1:]:
        assert out == outs[0][1], (vid, outs[0][0], polys)
    if outs and outs[0][1][0] == "ok":
        t = triangulate(VARIANTS[0].implementation(), batch)
        check_triangulation(VARIANTS[0].id, batch, t, f"random small contours {polys}")


@pytest.mark.parametrize("variant", ALL)
def test_large_spiral_and_batch(variant):
    polys = _batch([spiral_polygon(turns, step=3.0 + turns, thickness=1.0 + 0.3 * turns) for turns in (1, 2, 4, 8)])
    t = triangulate(variant.implementation(), polys)
    check_triangulation(variant.id, polys, t, "spirals of 1, 2, 4, 8 turns")


def test_reversed_contour_gives_same_area_pixels():
    """Orientation does not matter: a contour and its reverse cover the same pixels."""
    from workbench.exact.triangulate import coverage

    c = spiral_polygon(3)
    for v in VARIANTS:
        if not v.available:
            continue
        for contour in (c, c[::-1].copy()):
            batch = _batch([contour])
            t = triangulate(v.implementation(), batch)
            assert not any(coverage(batch, t.tri, t.prim).values())
