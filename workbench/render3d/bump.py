"""Bump mapping: a height map perturbs the normal in the per-fragment
(Phong) path (Blinn 1978; Angel & Shreiner 7.10 "Bump Mapping"; the
summary's 7.10, the brief's 7.8).

What it computes
----------------
A surface p(u, v) displaced along its unit normal n by a small height,
p'(u, v) = p(u, v) + d(u, v) n, has partial derivatives p'_u ~ p_u + d_u n
and p'_v ~ p_v + d_v n (Blinn drops the d n_u, d n_v terms: the bumps
are small), hence the normal

    N' = p'_u x p'_v ~ N + d_u (n x p_v) - d_v (n x p_u),  N = p_u x p_v,

and, dividing by |N|, the perturbed unit normal

    n' = normalise(n + sigma (d_u (n x p_v) - d_v (n x p_u)) / |p_u x p_v|).

* ``(u, v)`` are the texture coordinates (s, t) of the height map and
  ``d = scale * h`` with ``h`` the height map's **red channel** (RGBA8 read
  as value / 255): ``scale`` is the displacement, in eye-space length
  units, of a height of 1.
* ``p_u``, ``p_v`` (:func:`tangent_frames`) are constant per triangle: from
  its eye-space edges e1 = p1 - p0, e2 = p2 - p0 and uv deltas (du1, dv1),
  (du2, dv2), det = du1 dv2 - du2 dv1, p_u = (dv2 e1 - dv1 e2) / det,
  p_v = (du1 e2 - du2 e1) / det.  A clipped piece of a triangle has the same
  frame (its attributes are linear in the same plane).
* **Sign convention: bumps raise towards +n.**  sigma = sign(n . (p_u x
  p_v)) (+1 when n . N = 0), so a mirrored uv mapping (N pointing against
  the shading normal) still displaces along +n.  Consequence: where h grows
  along +p_u the normal tilts towards -p_u (the uphill side faces away).
* ``d_u``, ``d_v``: central differences of one level-0 texel on the
  sampled (bilinear) height, d_u = scale (h(u + 1/w, v) - h(u - 1/w, v)) w / 2,
  likewise d_v with the height h; the samples use the sampler given (a
  bilinear one; mipmapped samplers get zero derivatives, i.e. level 0) and
  the wrap modes given.  On a height that is linear over the five texels
  around (u, v) the differences are exact, and for a planar triangle the
  formula is then exact too (n x n = 0: no term was dropped).
* Division by |N|, not by |n|: n is unit here, and dividing by |p_u x p_v|
  is what makes the result independent of how the uv mapping is scaled.

Degenerate input (results, not errors): a triangle whose uv mapping has
det = 0 (all uvs equal or collinear) or whose frame is not finite gets
p_u = p_v = 0 and its normals are left unchanged; so are fragments with
|p_u x p_v| = 0 (a zero-area triangle).  Wherever the perturbation is zero
(a flat height map, zero scale, degenerate frames) the input normal is
returned bit for bit, unrenormalised.  P = 0 gives (0, 3).  Errors
(:class:`~workbench.errors.InputError`): wrong shapes, non-finite values, a
zero normal, a non-finite scale.

Complexity: O(M) frames, O(P) perturbation (four height samples per fragment).

References: J. F. Blinn, "Simulation of wrinkled surfaces", SIGGRAPH 1978;
Angel & Shreiner 7.10.

>>> import numpy as np
>>> tri = np.array([[[0.0, 0, -2], [2, 0, -2], [0, 2, -2]]])   # a square's half facing the eye
>>> uv = np.array([[[0.0, 0], [1, 0], [0, 1]]])
>>> dpdu, dpdv = tangent_frames(tri, uv)
>>> dpdu.tolist(), dpdv.tolist()
([[2.0, 0.0, 0.0]], [[0.0, 2.0, 0.0]])
>>> perturb_from_gradient(np.array([[0.0, 0, 1]]), dpdu, dpdv, np.array([1.0]), np.array([0.0])).round(6).tolist()
[[-0.447214, 0.0, 0.894427]]
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..stages import texture as tex_stage
from ..stages.texture import Texture

__all__ = ["tangent_frames", "height_gradient", "perturb_from_gradient", "perturb_normals", "bump_normals"]


def _array(a, name: str, shape_tail: tuple, lead: int | None = None) -> np.ndarray:
    x = np.asarray(a)
    if x.dtype.kind not in "fiu":
        raise InputError(name, f"must be a float array, got {x.dtype}")
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 + len(shape_tail) or x.shape[1:] != shape_tail or (lead is not None and x.shape[0] != lead):
        want = ("P" if lead is None else str(lead),) + tuple(str(s) for s in shape_tail)
        raise InputError(name, f"must have shape ({', '.join(want)}), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(name, "must be finite")
    return x


def tangent_frames(tri_eye, tri_uv) -> tuple[np.ndarray, np.ndarray]:
    """dp/du and dp/dv (M, 3) float64 of each triangle from its eye-space
    vertices ``tri_eye`` (M, 3, 3) and texture coordinates ``tri_uv`` (M, 3, 2)
    (see the module docstring).  det = 0 (a degenerate uv mapping) or a
    non-finite result gives zero vectors: no perturbation for that triangle."""
    p = _array(tri_eye, "tri_eye", (3, 3))
    t = _array(tri_uv, "tri_uv", (3, 2), p.shape[0])
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = det != 0
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)[:, None]
    with np.errstate(over="ignore", invalid="ignore"):
        dpdu = (d2[:, 1:2] * e1 - d1[:, 1:2] * e2) * inv
        dpdv = (d1[:, 0:1] * e2 - d2[:, 0:1] * e1) * inv
    bad = ~ok | ~np.all(np.isfinite(dpdu), axis=1) | ~np.all(np.isfinite(dpdv), axis=1)
    dpdu[bad] = 0.0
    dpdv[bad] = 0.0
    return dpdu, dpdv


def height_gradient(uv, height: Texture, scale: float, wrap="repeat", sampler_impl=None):
    """(d_u, d_v) float64 (P,) of the displacement d = scale * h at ``uv``
    (P, 2): central differences of one level-0 texel of the red channel
    sampled with ``sampler_impl`` (default: the registry's bilinear) and
    ``wrap``.  P = 0 gives empty arrays."""
    if not isinstance(height, Texture):
        raise InputError("height", f"must be a workbench.stages.texture.Texture, got {type(height).__name__}")
    uv = _array(uv, "uv", (2,))
    scale = float(scale)
    if not np.isfinite(scale):
        raise InputError("scale", f"must be finite, got {scale}")
    p = uv.shape[0]
    if p == 0:
        return np.zeros(0), np.zeros(0)
    if sampler_impl is None:
        from .envmap import default_sampler

        sampler_impl = default_sampler()
    w, h = height.width, height.height
    du, dv = 1.0 / w, 1.0 / h
    s = np.concatenate([uv[:, 0] + du, uv[:, 0] - du, uv[:, 0], uv[:, 0]])
    t = np.concatenate([uv[:, 1], uv[:, 1], uv[:, 1] + dv, uv[:, 1] - dv])
    derivs = np.zeros(4) if getattr(sampler_impl, "mipmapped", False) else None
    red = tex_stage.sample(sampler_impl, height, s, t, derivs, wrap, np.float32)[:, 0].astype(np.float64)
    d_u = scale * (red[:p] - red[p:2 * p]) * (w / 2.0)
    d_v = scale * (red[2 * p:3 * p] - red[3 * p:]) * (h / 2.0)
    return d_u, d_v


#: Largest |D| (the tangential perturbation of a unit normal) :func:`perturb_from_gradient` applies.
STEEPEST = 1e6


def perturb_from_gradient(nrm, dpdu, dpdv, d_u, d_v) -> np.ndarray:
    """Blinn's perturbed unit normals (P, 3) from unit normals ``nrm``,
    per-fragment frames ``dpdu``, ``dpdv`` (P, 3) and the displacement's
    derivatives ``d_u``, ``d_v`` (P,) (see the module docstring; rows with
    no perturbation are returned unchanged, bit for bit).  D is made
    tangential to n after rounding.  Degenerate input: a frame with no area
    leaves the normal unchanged; a nearly degenerate one (tangents of length
    1e-100, or a tangent along n) gives a perturbation limited to |D| =
    :data:`STEEPEST`, so the normal stays in n's hemisphere."""
    n = _array(nrm, "nrm", (3,))
    p = n.shape[0]
    pu = _array(dpdu, "dpdu", (3,), p)
    pv = _array(dpdv, "dpdv", (3,), p)
    du = _array(np.reshape(d_u, (-1,)), "d_u", (), p)
    dv = _array(np.reshape(d_v, (-1,)), "d_v", (), p)
    ln = np.linalg.norm(n, axis=1)
    if p and not np.all(ln > 0):
        raise InputError("nrm", f"row {int(np.flatnonzero(~(ln > 0))[0])} is a zero-length normal")
    if p == 0:
        return np.zeros((0, 3))
    nu = n / ln[:, None]
    big_n = np.cross(pu, pv)
    len_n = np.linalg.norm(big_n, axis=1)
    sigma = np.where(np.sum(nu * big_n, axis=1) < 0, -1.0, 1.0)
    scale = np.divide(sigma, len_n, out=np.zeros_like(len_n), where=len_n > 0)
    with np.errstate(over="ignore", invalid="ignore"):
        d = (du[:, None] * np.cross(nu, pv) - dv[:, None] * np.cross(nu, pu)) * scale[:, None]
    d[~np.all(np.isfinite(d), axis=1)] = 0.0
    # D is tangential (D . n = 0) but its rounding is not: a frame whose tangents (nearly) vanish, or
    # whose plane holds n, makes |D| huge and its rounding along n can then outweigh n and flip the
    # normal into the other hemisphere.  So D loses its component along n, and |D| is limited to
    # STEEPEST (the normal at least 1e-6 rad from the tangent plane; the rounding left along n is then
    # about 1e-10 against n's 1).
    big = np.abs(d).max(axis=1)  # rows scaled by their largest component first: no overflow on squaring
    steep = big > STEEPEST
    if steep.any():
        d[steep] /= big[steep, None]
    d -= np.sum(d * nu, axis=1)[:, None] * nu
    if steep.any():
        ds = d[steep]
        d[steep] = ds * (STEEPEST / np.maximum(np.linalg.norm(ds, axis=1), 1e-300))[:, None]
    moved = np.any(d != 0.0, axis=1)
    out = n.copy()
    if moved.any():
        q = nu[moved] + d[moved]
        out[moved] = q / np.linalg.norm(q, axis=1, keepdims=True)
    return out


def perturb_normals(nrm, dpdu, dpdv, uv, height: Texture, scale: float, wrap="repeat",
                    sampler_impl=None) -> np.ndarray:
    """Bump-mapped unit eye normals (P, 3): the height map ``height`` (red
    channel, displacement ``scale`` x h, wrap modes ``wrap``) sampled at the
    fragments' ``uv`` (P, 2) perturbs the unit normals ``nrm`` (P, 3) in the
    frames ``dpdu``, ``dpdv`` (P, 3) (:func:`tangent_frames`, indexed per
    fragment) by Blinn's formula; bumps raise towards +n.  A flat height
    map, scale 0 or a degenerate frame leaves the normal unchanged exactly."""
    n = _array(nrm, "nrm", (3,))
    uv = _array(uv, "uv", (2,), n.shape[0])
    d_u, d_v = height_gradient(uv, height, scale, wrap, sampler_impl)
    return perturb_from_gradient(n, dpdu, dpdv, d_u, d_v)


def bump_normals(nrm, uv, tri_eye, tri_uv, tri_index, height: Texture, scale: float, wrap="repeat",
                 sampler_impl=None) -> np.ndarray:
    """:func:`perturb_normals` for the renderer's fragment path: frames from
    the batch's triangles ``tri_eye`` (M, 3, 3), ``tri_uv`` (M, 3, 2), taken
    per fragment by ``tri_index`` (P,) into them (the preferred layout:
    M frames, not P)."""
    dpdu, dpdv = tangent_frames(tri_eye, tri_uv)
    idx = np.asarray(tri_index)
    if idx.dtype.kind not in "iu" or idx.ndim != 1 or (idx.size and (idx.min() < 0 or idx.max() >= dpdu.shape[0])):
        raise InputError("tri_index", f"must be integer indices (P,) into the {dpdu.shape[0]} triangles")
    return perturb_normals(nrm, dpdu[idx], dpdv[idx], uv, height, scale, wrap, sampler_impl)
