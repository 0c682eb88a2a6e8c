"""Exact reference and error metric for the ``hsr`` stage: the visible primitive per pixel centre.

What it computes
----------------
:func:`exact_visible` answers, for every pixel centre of a ``width x height``
frame buffer, which scene primitive (``WindowTriangles.source``) is visible
there, as the z-buffer would with infinite precision (docs/conventions.md,
"Hidden-surface removal"; Angel & Shreiner 6.11):

* **Coverage** is the exact integer half-open rule on the snapped vertices
  (:func:`workbench.stages.raster.rasterize_reference_free`, which decides
  coverage in int64; its float depth filter is bypassed here).
* **Depth** at a covered centre p is the plane through the three snapped
  vertices ``(X_k / 256, Y_k / 256, z_k)`` (the float ``z_k`` taken at
  their exact binary value): ``z(p) = sum_k E_k(p) z_k / (2 A)`` with the
  integer edge functions ``E_k`` and twice the area ``2 A`` -- a rational.
* **Depth test**: a fragment counts iff ``0 <= z < 1`` exactly (the depth
  range, and the buffer cleared to 1.0 with the test ``less``); the nearest
  wins, exact ties go to the earlier triangle of the batch.

Vectorised: the float depth ``b @ z`` is computed for every fragment and
the per-pixel winner found with one stable sort; only where the two nearest
float depths lie within ``1e-9`` (relative) ``+ 1e-12`` (absolute) of each
other, or a depth within ``1e-12`` of 0 or 1, is the decision redone in
:class:`fractions.Fraction` arithmetic over every candidate in that band.
The float depth is within a few ulp of the exact one (barycentrics in
[0, 1], depths in [0, 1]), far inside the band, so the answer is exact.

Error metric
------------
:func:`visibility_error` compares a variant's visible *source* per pixel
with the reference: ``wrong_pixels`` is the number of pixels where they
differ, ``pixels`` the number of pixels covered in *either* image (so a
pixel drawn by the variant and empty in the reference, or the reverse,
counts), ``wrong_fraction = wrong_pixels / max(pixels, 1)``.

Complexity: O(F log F) for F fragments, plus O(k) Fraction operations for
the k ambiguous candidates.  Degenerate input: zero-area triangles cover
nothing; an empty batch gives an all -1 image.

>>> from workbench.stages.raster import WindowTriangles
>>> t = WindowTriangles.from_arrays([[[0, 0], [4, 0], [0, 4]], [[0, 0], [4, 0], [4, 4]]],
...                                 z=[[0.5] * 3, [0.25] * 3], source=[7, 9])
>>> exact_visible(t, None, 4, 3)[::-1]
array([[ 7, -1,  9,  9],
       [ 7,  9,  9,  9],
       [ 9,  9,  9,  9]])
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import InputError
from ..stages.raster import (SUBPIXEL_SCALE, DepthTest, Scissor, Visibility, WindowTriangles,
                             rasterize_reference_free)

#: Relative and absolute width of the band in which float depths are re-decided exactly.
BAND_RELATIVE = 1e-9
BAND_ABSOLUTE = 1e-12


def _exact_depths(tris: WindowTriangles, t: np.ndarray, i: np.ndarray, j: np.ndarray,
                  snapped: np.ndarray | None = None) -> list[Fraction]:
    """The exact depth of triangle ``t[k]`` at the centre of pixel (i[k], j[k]):
    ``sum_k E_k z_k / (2 A)`` on the snapped vertices, as a Fraction."""
    s = tris.snapped() if snapped is None else snapped
    zf: dict[int, list[Fraction]] = {}
    out = []
    for tk, ik, jk in zip(t.tolist(), i.tolist(), j.tolist()):
        p = s[tk].tolist()
        if tk not in zf:
            zf[tk] = [Fraction(float(v)) for v in tris.z[tk]]
        px = ik * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
        py = jk * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
        a2 = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0])
        num = Fraction(0)
        for k in range(3):  # E_k: the edge opposite vertex k, oriented as the input
            a, b = p[(k + 1) % 3], p[(k + 2) % 3]
            e = (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])
            num += e * zf[tk][k]
        out.append(num / a2)
    return out


def exact_visible(tris: WindowTriangles, scissor: Scissor | None, width: int, height: int) -> np.ndarray:
    """The source id visible at each pixel centre, int64 (H, W), -1 for background.

    ``scissor`` limits the pixels considered (``None``: the whole frame).
    See the module docstring for the rule.  Zero-area triangles cover
    nothing; fragments outside the depth range [0, 1) are not visible.
    """
    if not isinstance(tris, WindowTriangles):
        raise InputError("triangles", f"must be WindowTriangles, got {type(tris).__name__}")
    width, height = int(width), int(height)
    if width < 0 or height < 0:
        raise InputError("width", f"frame size must be >= 0, got {width}x{height}")
    tris.checked()
    scissor = Scissor.full(width, height) if scissor is None else scissor
    if scissor.x1 > width or scissor.y1 > height:
        raise InputError("scissor", f"{scissor} exceeds the {width}x{height} frame buffer")
    out = np.full((height, width), -1, np.int64)
    if tris.n == 0:
        return out
    # Coverage only: depth 0.5 everywhere passes the rasterizer's depth filter.
    flat = WindowTriangles(tris.xy, np.full_like(tris.z, 0.5), tris.inv_w, tris.source, tris.attrs[:, :, :0])
    f = rasterize_reference_free(flat, scissor)
    if f.n == 0:
        return out
    z = np.einsum("fk,fk->f", f.b, tris.z[f.tri])
    # Candidates: inside the depth range, or within the band of its ends (re-decided exactly).
    near_end = (np.abs(z) <= BAND_ABSOLUTE) | (np.abs(z - 1.0) <= BAND_ABSOLUTE)
    if near_end.any():
        idx = np.nonzero(near_end)[0]
        ez = _exact_depths(tris, f.tri[idx], f.i[idx], f.j[idx])
        ok = np.array([0 <= e < 1 for e in ez])
        z[idx[ok]] = np.clip(z[idx[ok]], 0.0, np.nextafter(1.0, 0.0))
        z[idx[~ok]] = np.nan
    keep = np.nonzero((z >= 0.0) & (z < 1.0))[0]
    if keep.size == 0:
        return out
    pix = (f.j * width + f.i)[keep]
    zk = z[keep]
    order = np.lexsort((f.tri[keep], zk, pix))  # by pixel, then depth, then triangle order
    pix_s, z_s, k_s = pix[order], zk[order], keep[order]
    first = np.ones(order.size, bool)
    first[1:] = pix_s[1:] != pix_s[:-1]
    starts = np.nonzero(first)[0]
    winner = k_s[starts]
    # Pixels whose runner-up lies within the band of the winner: decide exactly.
    has_second = np.zeros(starts.size, bool)
    nxt = starts + 1
    has_second[:] = nxt < order.size
    has_second[has_second] &= ~first[nxt[has_second]]
    band = BAND_RELATIVE * np.abs(z_s[starts]) + BAND_ABSOLUTE
    close = np.zeros(starts.size, bool)
    close[has_second] = (z_s[nxt[has_second]] - z_s[starts[has_second]]) <= band[has_second]
    groups = np.nonzero(close)[0]
    if groups.size:
        ends = np.append(starts[1:], order.size)
        cands = []
        for g in groups.tolist():
            s0, s1 = starts[g], ends[g]
            cands.append(k_s[s0:s1][z_s[s0:s1] <= z_s[s0] + 2 * band[g]])
        flat_c = np.concatenate(cands)
        ez = _exact_depths(tris, f.tri[flat_c], f.i[flat_c], f.j[flat_c], tris.snapped())
        pos = 0
        for g, cand in zip(groups.tolist(), cands):
            best = min(range(len(cand)), key=lambda c: (ez[pos + c], f.tri[cand[c]]))
            winner[g] = cand[best]
            pos += len(cand)
    jj, ii = np.divmod(pix_s[starts], width)
    out[jj, ii] = tris.source[f.tri[winner]]
    return out


def visible_source(vis: Visibility, shown: WindowTriangles) -> np.ndarray:
    """A variant's answer as source ids: ``shown.source[vis.tri]``, -1 where empty."""
    src = np.full(vis.tri.shape, -1, np.int64)
    m = vis.tri >= 0
    src[m] = shown.source[vis.tri[m]]
    return src


def visibility_error(vis_source: np.ndarray, ref: np.ndarray) -> dict:
    """Compare two (H, W) source-id images (-1: empty).

    Returns ``wrong_pixels`` (pixels that differ), ``pixels`` (pixels covered
    in either image) and ``wrong_fraction = wrong_pixels / max(pixels, 1)``.

    >>> visibility_error(np.array([[0, 1, -1]]), np.array([[0, 2, 3]]))
    {'wrong_fraction': 0.6666666666666666, 'wrong_pixels': 2, 'pixels': 3}
    """
    a, b = np.asarray(vis_source), np.asarray(ref)
    if a.shape != b.shape:
        raise InputError("vis_source", f"shape {a.shape} differs from the reference's {b.shape}")
    covered = (a >= 0) | (b >= 0)
    wrong = int(((a != b) & covered).sum())
    pixels = int(covered.sum())
    return {"wrong_fraction": wrong / max(pixels, 1), "wrong_pixels": wrong, "pixels": pixels}


class ExactRaster:
    """The exact NumPy rasterizer as a raster implementation (no registry needed)."""

    def rasterize(self, tris, scissor):
        return rasterize_reference_free(tris, scissor)


def score(variant, tris: WindowTriangles, width: int, height: int, scissor: Scissor | None = None,
          raster=None, depth: DepthTest | None = None) -> dict:
    """Score an ``hsr`` variant (a Variant or an implementation) on ``tris``
    against :func:`exact_visible`.  ``raster`` is a raster implementation
    (default: the exact NumPy rasterizer), ``depth`` the depth test (default
    fixed24).  Returns :func:`visibility_error`'s keys."""
    from ..stages import hsr as stage

    impl = variant.implementation() if hasattr(variant, "implementation") else variant
    scissor = Scissor.full(width, height) if scissor is None else scissor
    vis, shown = stage.visible(impl, tris, raster or ExactRaster(), scissor, width, height, depth)
    return visibility_error(visible_source(vis, shown), exact_visible(tris, scissor, width, height))
