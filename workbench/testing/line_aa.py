"""Contract checks for stage ``line_aa`` (antialiased lines; every variant must pass them).

Definition checked: :mod:`workbench.stages.line_aa` (Wu 1991).  Coverage
in (0, 1]; both endpoint pixels have coverage 1; along the major axis the
coverages of each step sum to 1 and every step lies between p0 and p1, in
order; coverage within 1e-6 of the exact rational definition
(:func:`workbench.exact.line.exact_wu`); zero-length segments give one
pixel of coverage 1; empty batches give empty Fragments; draw() equals
rasterize-then-scatter (blending c * colour + (1 - c) * dst, rounded to
nearest for integer buffers), later segments blended over earlier ones.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..exact.line import exact_wu, is_x_major
from ..stages import line_aa as stage
from . import contract
from .line import OCTANTS, TIES, _mixed, _per_segment, assert_draw_matches_scatter

#: Largest coverage error a variant may have against the exact definition.
TOLERANCE = 1e-6


def _run(variant, segments):
    segs = stage.Segments.from_array(segments)
    frags = stage.rasterize(variant.implementation(), segs)
    try:
        frags.check(segs.n)
    except InputError as exc:
        raise AssertionError(f"{variant.id}: malformed Fragments: {exc}") from None
    assert frags.coverage is not None, f"{variant.id}: antialiased fragments need coverage"
    return segs, frags


def _cov_per_segment(segs, frags):
    bounds = np.searchsorted(frags.prim, np.arange(segs.n + 1))
    for k, seg, fi, fj in _per_segment(segs, frags):
        yield k, seg, fi, fj, frags.coverage[bounds[k]:bounds[k + 1]]


@contract("line_aa")
def check_coverage_sums(variant):
    """Coverage in (0, 1], endpoints 1, per major step the coverage sums to 1, steps in p0 -> p1 order."""
    segs, frags = _run(variant, _mixed(seed=13, n=100))
    for k, (i0, j0, i1, j1), fi, fj, c in _cov_per_segment(segs, frags):
        where = f"{variant.id}: segment {k} ({i0}, {j0}) -> ({i1}, {j1})"
        assert ((c > 0) & (c <= 1)).all(), f"{where}: coverage outside (0, 1]: {c.tolist()}"
        pix = {}
        for i, j, cc in zip(fi.tolist(), fj.tolist(), c.tolist()):
            pix[(i, j)] = pix.get((i, j), 0.0) + cc
        for p in ((i0, j0), (i1, j1)):
            assert abs(pix.get(p, 0.0) - 1.0) <= TOLERANCE, f"{where}: endpoint {p} has coverage {pix.get(p)}"
        xm = is_x_major(i0, j0, i1, j1)
        major = fi if xm else fj
        m0, m1 = (i0, i1) if xm else (j0, j1)
        s = 1 if m1 >= m0 else -1
        t = s * (major - m0)
        big_a = abs(m1 - m0)
        assert ((t >= 0) & (t <= big_a)).all(), f"{where}: pixels outside the major range"
        assert (np.diff(t) >= 0).all(), f"{where}: major steps not in p0 -> p1 order: {major.tolist()}"
        sums = np.bincount(t, weights=c, minlength=big_a + 1)
        assert np.abs(sums - 1).max() <= TOLERANCE, f"{where}: coverage per major step sums to {sums.tolist()}"


@contract("line_aa")
def check_matches_exact(variant):
    """Coverage within 1e-6 of the exact definition, same pixels, octants and ties included."""
    segs, frags = _run(variant, np.concatenate([OCTANTS, TIES, _mixed(seed=17, n=60)]))
    for k, seg, fi, fj, c in _cov_per_segment(segs, frags):
        exact = exact_wu(seg)
        got = {}
        for i, j, cc in zip(fi.tolist(), fj.tolist(), c.tolist()):
            got[(i, j)] = got.get((i, j), 0.0) + cc
        extra = set(got) - set(exact)
        missing = set(exact) - set(got)
        assert not extra and not missing, f"{variant.id}: segment {seg}: extra pixels {extra}, missing {missing}"
        err = max(abs(got[p] - float(exact[p])) for p in exact)
        assert err <= TOLERANCE, f"{variant.id}: segment {seg}: coverage error {err} > {TOLERANCE}"


@contract("line_aa")
def check_zero_length_and_empty(variant):
    """A zero-length segment is one pixel of coverage 1; an empty batch is empty."""
    segs, frags = _run(variant, [[4, -2, 4, -2]])
    got = list(zip(frags.i.tolist(), frags.j.tolist(), frags.coverage.tolist()))
    assert got == [(4, -2, 1.0)], f"{variant.id}: zero-length segment gave {got}"
    segs, frags = _run(variant, np.zeros((0, 4), dtype=np.int64))
    assert frags.n == 0, f"{variant.id}: empty batch gave {frags.n} fragments"


@contract("line_aa")
def check_draw_matches_scatter(variant):
    """draw() blends exactly like scatter(rasterize()), buffers partly left by the segments."""
    impl = variant.implementation()
    segs = stage.Segments.from_array(_mixed(seed=19, n=60, lo=-15, hi=45))
    frags = stage.rasterize(impl, segs).check(segs.n)
    rng = np.random.default_rng(2)
    assert_draw_matches_scatter(variant, stage, segs, frags, rng,
                                (((23, 31, 3), np.uint8), ((29, 17), np.float64), ((20, 20, 2), np.int16)))
    fb = np.zeros((4, 4, 3), dtype=np.uint8)
    try:
        stage.draw(impl, [[0, 0, 3, 3]], fb, np.zeros((2, 3), dtype=np.uint8))
    except InputError as exc:
        assert exc.argument == "colours", f"{variant.id}: bad colours refused naming {exc.argument!r}"
    else:
        raise AssertionError(f"{variant.id}: 2 colours for 1 segment were accepted")
