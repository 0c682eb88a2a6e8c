"""Property tests for every triangulate variant (parametrised over the registry)."""

from __future__ import annotations

import numpy as np

from workbench.testing.properties import orthogonal, star_shaped  # noqa: E402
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


# ``star_shaped`` and ``orthogonal`` are public in workbench.testing.properties.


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
