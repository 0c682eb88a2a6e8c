"""Contract checks for stage ``line`` (every variant must pass them).

Each check takes a :class:`~workbench.registry.Variant`, runs its
implementation through :func:`workbench.stages.line.rasterize` /
:func:`~workbench.stages.line.draw` on small fixed inputs (well under a
second each), and raises ``AssertionError`` naming the failing segment.
The conventions checked are those of docs/conventions.md, "Lines": both
endpoints drawn, one pixel per major step, 8-connected in p0 -> p1 order,
zero-length segments draw one pixel, within half a pixel of the ideal line
on short lines, draw() equal to rasterize-then-scatter, and, for variants
tagged ``exact``, the ideal pixel set (either pixel of a tie).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..exact.line import ideal_pixels, is_x_major
from ..stages import line as stage
from . import contract

#: The 8 axis and diagonal directions plus every octant, both orders of
#: slope (|di| > |dj| and |dj| > |di|), from a centre with negative coordinates.
_DIRS = [(7, 0), (7, 7), (0, 7), (-7, 7), (-7, 0), (-7, -7), (0, -7), (7, -7)] + [
    (sx * a, sy * b) for a, b in ((7, 3), (3, 7), (6, 1), (1, 6), (4, 2), (2, 4))
    for sx in (1, -1) for sy in (1, -1)]
OCTANTS = np.array([[-3, -2, -3 + di, -2 + dj] for di, dj in _DIRS], dtype=np.int64)
#: Ties (the ideal line halfway between two centres) in every octant.
TIES = np.array([[0, 0, 2, 1], [0, 0, 1, 2], [0, 0, -2, 1], [0, 0, 2, -1], [0, 0, -1, -2],
                 [5, 5, 1, 3], [0, 0, 6, 1], [0, 0, 10, 5], [-4, 9, 4, 5]], dtype=np.int64)


def _mixed(seed: int = 7, n: int = 60, lo: int = -20, hi: int = 40) -> np.ndarray:
    rng = np.random.default_rng(seed)
    segs = rng.integers(lo, hi, (n, 4))
    return np.concatenate([OCTANTS, TIES, segs, [[3, 3, 3, 3], [-5, 8, -5, 8]]]).astype(np.int64)


def _run(variant, segments) -> tuple[stage.Segments, stage.Fragments]:
    segs = stage.Segments.from_array(segments)
    frags = stage.rasterize(variant.implementation(), segs)
    try:
        frags.check(segs.n)
    except InputError as exc:
        raise AssertionError(f"{variant.id}: malformed Fragments: {exc}") from None
    return segs, frags


def _per_segment(segs, frags):
    bounds = np.searchsorted(frags.prim, np.arange(segs.n + 1))
    for k in range(segs.n):
        sl = slice(bounds[k], bounds[k + 1])
        yield k, tuple(int(v) for v in segs.as_array()[k]), frags.i[sl], frags.j[sl]


def _geometry_of(variant, segments, deviation: bool = True) -> None:
    """Endpoints, one pixel per major step, order, 8-connectivity (and deviation)."""
    segs, frags = _run(variant, segments)
    for k, (i0, j0, i1, j1), fi, fj in _per_segment(segs, frags):
        where = f"{variant.id}: segment {k} ({i0}, {j0}) -> ({i1}, {j1})"
        big_a = max(abs(i1 - i0), abs(j1 - j0))
        assert fi.shape[0] == big_a + 1, f"{where}: {fi.shape[0]} pixels, expected {big_a + 1}"
        assert (fi[0], fj[0]) == (i0, j0), f"{where}: first pixel {(fi[0], fj[0])} is not p0"
        assert (fi[-1], fj[-1]) == (i1, j1), f"{where}: last pixel {(fi[-1], fj[-1])} is not p1"
        major = fi if is_x_major(i0, j0, i1, j1) else fj
        m0, m1 = (i0, i1) if is_x_major(i0, j0, i1, j1) else (j0, j1)
        s = 1 if m1 >= m0 else -1
        assert (major == m0 + s * np.arange(big_a + 1)).all(), \
            f"{where}: major coordinates {major.tolist()} are not one per step from p0 to p1"
        if big_a:
            cheb = np.maximum(np.abs(np.diff(fi)), np.abs(np.diff(fj)))
            assert (cheb == 1).all(), f"{where}: not 8-connected in order: {list(zip(fi.tolist(), fj.tolist()))}"
        if deviation and big_a:
            ideal = ideal_pixels(i0, j0, i1, j1)
            minor = fj if is_x_major(i0, j0, i1, j1) else fi
            for m, n in zip(major.tolist(), minor.tolist()):
                assert n in ideal[m], f"{where}: pixel at major {m} minor {n} is more than 0.5 from the line"


@contract("line")
def check_well_formed(variant):
    """rasterize returns well-formed Fragments with every segment's pixels in segment order."""
    segs, frags = _run(variant, _mixed())
    counts = np.bincount(frags.prim, minlength=segs.n)
    assert (counts == segs.fragment_counts()).all(), \
        f"{variant.id}: pixels per segment {counts.tolist()} != max(|di|, |dj|) + 1"
    assert frags.coverage is None or (frags.coverage == 1).all(), \
        f"{variant.id}: stage line fragments must have coverage None or 1"


@contract("line")
def check_all_octants(variant):
    """All octants and the 8 axis/diagonal directions: endpoints, one per step, order, connectivity."""
    _geometry_of(variant, OCTANTS)


@contract("line")
def check_random_short_lines(variant):
    """Random short lines (negative coordinates included) follow the geometry contract."""
    _geometry_of(variant, _mixed(seed=11, n=120))


@contract("line")
def check_zero_length(variant):
    """A zero-length segment draws its one pixel."""
    segs, frags = _run(variant, [[4, -2, 4, -2], [0, 0, 0, 0]])
    got = list(zip(frags.prim.tolist(), frags.i.tolist(), frags.j.tolist()))
    assert got == [(0, 4, -2), (1, 0, 0)], f"{variant.id}: zero-length segments drew {got}"


@contract("line")
def check_empty_batch(variant):
    """An empty batch gives empty Fragments."""
    _, frags = _run(variant, np.zeros((0, 4), dtype=np.int64))
    assert frags.n == 0, f"{variant.id}: empty batch gave {frags.n} fragments"


@contract("line")
def check_exact_variants_are_ideal(variant):
    """Variants tagged ``exact`` draw the ideal set (either pixel of a tie)."""
    if "exact" not in variant.tags:
        return
    segs, frags = _run(variant, _mixed(seed=3, n=150, lo=-60, hi=60))
    for k, seg, fi, fj in _per_segment(segs, frags):
        ideal = ideal_pixels(*seg)
        xm = is_x_major(*seg)
        for i, j in zip(fi.tolist(), fj.tolist()):
            m, n = (i, j) if xm else (j, i)
            assert m in ideal and n in ideal[m], \
                f"{variant.id}: segment {seg} drew ({i}, {j}), not in the ideal set {ideal}"


def assert_draw_matches_scatter(variant, stage_module, segs, frags, rng, cases) -> None:
    """``stage_module.draw`` equals ``scatter`` of the fragments on each (shape, dtype)
    buffer, from the same random start (shared by the line and line_aa checks)."""
    impl = variant.implementation()
    for shape, dtype in cases:
        cols = rng.integers(1, 250, (segs.n,) + shape[2:]).astype(dtype)
        fb = rng.integers(0, 250, shape).astype(dtype)
        want = fb.copy()
        stage_module.scatter(frags, want, cols)
        stage_module.draw(impl, segs, fb, cols)
        bad = np.argwhere(fb != want)
        assert bad.size == 0, (f"{variant.id}: draw differs from scatter(rasterize) on a {shape} "
                               f"{np.dtype(dtype)} buffer at [j, i(, c)] {bad[:5].tolist()}")


@contract("line")
def check_draw_matches_scatter(variant):
    """draw() equals rasterize-then-scatter, on buffers the segments partly leave."""
    impl = variant.implementation()
    segs = stage.Segments.from_array(_mixed(seed=5, n=80, lo=-15, hi=45))
    frags = stage.rasterize(impl, segs).check(segs.n)
    rng = np.random.default_rng(1)
    assert_draw_matches_scatter(variant, stage, segs, frags, rng,
                                (((23, 31, 3), np.uint8), ((29, 17), np.float32), ((20, 20, 4), np.uint16)))
    # a non-contiguous buffer (a view)
    base = np.zeros((30, 40, 3), dtype=np.uint8)
    view = base[::2, ::-1]
    want = view.copy()
    cols = rng.integers(1, 250, (segs.n, 3)).astype(np.uint8)
    stage.scatter(frags, want, cols)
    stage.draw(impl, segs, view, cols)
    assert (view == want).all(), f"{variant.id}: draw into a non-contiguous view differs from scatter"


@contract("line")
def check_later_segments_win(variant):
    """Colours go per segment; where segments overlap the later one wins."""
    impl = variant.implementation()
    fb = np.zeros((8, 8, 3), dtype=np.uint8)
    segs = [[0, 3, 7, 3], [3, 0, 3, 7], [0, 3, 7, 3]]
    cols = np.array([[10, 20, 30], [40, 50, 60], [70, 80, 90]], dtype=np.uint8)
    stage.draw(impl, segs, fb, cols)
    assert fb[3, 3].tolist() == [70, 80, 90], f"{variant.id}: overlap got {fb[3, 3].tolist()}, expected the last colour"
    assert fb[0, 3].tolist() == [40, 50, 60], f"{variant.id}: pixel (3, 0) got {fb[0, 3].tolist()}"
    stage.draw(impl, [[0, 0, 7, 7]], fb, [1, 2, 3])   # one colour broadcast
    assert fb[5, 5].tolist() == [1, 2, 3], f"{variant.id}: broadcast colour not drawn"


@contract("line")
def check_bad_input(variant):
    """Bad segments and colours raise InputError through the stage boundary."""
    impl = variant.implementation()
    for bad in ([[0.5, 0, 3, 3]], [[np.nan, 0, 1, 1]], [[np.inf, 0, 1, 1]], [[0, 0, 1]],
                np.array([["a", "b", "c", "d"]]), [[0, 0, 2 ** 24 + 1, 0]]):
        try:
            stage.rasterize(impl, bad)
        except InputError as exc:
            assert exc.argument == "segments", f"{variant.id}: {bad!r} refused naming {exc.argument!r}"
        else:
            raise AssertionError(f"{variant.id}: segments {bad!r} were accepted")
    fb = np.zeros((4, 4, 3), dtype=np.uint8)
    try:
        stage.draw(impl, [[0, 0, 3, 3], [0, 3, 3, 0]], fb, np.zeros((3, 3), dtype=np.uint8))
    except InputError as exc:
        assert exc.argument == "colours", f"{variant.id}: bad colours refused naming {exc.argument!r}"
    else:
        raise AssertionError(f"{variant.id}: colours of shape (3, 3) for 2 segments were accepted")
