"""Stage ``interp``: attribute interpolation across a triangle (Angel &
Shreiner 5.6 and 7.5.4; Heckbert & Moreton 1991 on perspective-correct
interpolation).

The rasterizer gives screen-space barycentric weights ``b`` at each pixel
centre.  Attributes are linear in clip space, not in screen space, so the
perspective-correct weights are ``b_k / w_k`` renormalised:
``lambda_k = (b_k inv_w_k) / sum_j (b_j inv_w_j)``.  The affine variant
(textbook's warning case, and what early hardware did) uses ``b`` itself;
the two agree when all three w are equal (orthographic projection).

Protocol: ``weights(b (P, 3), inv_w (P, 3)) -> (P, 3)`` and
``interpolate(b, inv_w, attrs (P, 3, K)) -> (P, K)``; optionally the
gather-free fast path ``interpolate_indexed(tri (P,), b (P, 3), inv_w
(M, 3), attrs (M, 3, K)) -> (P, K)`` for pixels showing triangle ``tri[p]``
of a batch (:func:`interpolate_indexed` falls back to gathering), and
``interpolate_visible(tri (H, W), b (H, W, 3), inv_w (M, 3), attrs (M, 3,
K), out (H, W, K))`` writing every pixel with ``tri >= 0`` and leaving the
others, and ``interpolate_visible_edges`` that evaluates the barycentrics
itself (see :func:`interpolate_visible`, which falls back to the indexed
path).  Both are exact
functions of their inputs; backends agree within 1e-12 relative.
Degenerate input: P = 0 gives empty arrays; inv_w must be > 0 (clipping
guarantees it).

>>> import numpy as np
>>> perspective_weights(np.array([[0.5, 0.5, 0.0]]), np.array([[1.0, 0.5, 1.0]])).round(4).tolist()
[[0.6667, 0.3333, 0.0]]
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError


def perspective_weights(b: np.ndarray, inv_w: np.ndarray) -> np.ndarray:
    """Perspective-correct weights (readable form, used by references)."""
    q = b * inv_w
    return q / q.sum(axis=1, keepdims=True)


def _check(b, inv_w, attrs=None):
    b = np.ascontiguousarray(b, dtype=np.float64)
    inv_w = np.ascontiguousarray(inv_w, dtype=np.float64)
    if b.ndim != 2 or b.shape[1] != 3 or inv_w.shape != b.shape:
        raise InputError("b", f"b and inv_w must both be (P, 3), got {b.shape} and {inv_w.shape}")
    if b.shape[0] and not np.all(inv_w > 0):
        raise InputError("inv_w", "must be > 0 (clip against w > 0 first)")
    if attrs is not None:
        attrs = np.ascontiguousarray(attrs, dtype=np.float64)
        if attrs.ndim != 3 or attrs.shape[:2] != b.shape:
            raise InputError("attrs", f"must be (P, 3, K) with P = {b.shape[0]}, got {attrs.shape}")
    return b, inv_w, attrs


def weights(impl, b, inv_w) -> np.ndarray:
    b, inv_w, _ = _check(b, inv_w)
    return impl.weights(b, inv_w)


def interpolate(impl, b, inv_w, attrs) -> np.ndarray:
    b, inv_w, attrs = _check(b, inv_w, attrs)
    return impl.interpolate(b, inv_w, attrs)


def interpolate_indexed(impl, tri, b, inv_w, attrs) -> np.ndarray:
    """Interpolate the attributes of triangle ``tri[p]`` (rows of the batch
    arrays ``inv_w`` (M, 3) and ``attrs`` (M, 3, K)) at the pixels' screen
    barycentrics ``b`` (P, 3).  Uses the implementation's fast path when it
    has one; both paths must agree exactly."""
    fast = getattr(impl, "interpolate_indexed", None)
    tri = np.ascontiguousarray(tri, dtype=np.int64)
    if tri.shape[0] and (tri.min() < 0 or tri.max() >= inv_w.shape[0]):
        raise InputError("tri", f"indices must lie in [0, {inv_w.shape[0]})")
    if fast is not None:
        return fast(tri, np.ascontiguousarray(b, dtype=np.float64), np.ascontiguousarray(inv_w, dtype=np.float64),
                    np.ascontiguousarray(attrs, dtype=np.float64))
    return interpolate(impl, b, inv_w[tri], attrs[tri])


def interpolate_visible(impl, vis, inv_w, attrs, out) -> None:
    """Write into ``out`` (H, W, K) the attributes of every pixel showing a
    triangle of the :class:`~workbench.stages.raster.Visibility` ``vis``;
    other pixels are left as they are.  ``inv_w`` (M, 3) and ``attrs``
    (M, 3, K) are the rows of the batch ``vis.tri`` indexes.

    Fast paths of an implementation, in order: ``interpolate_visible_edges(tri,
    S, rs, inv_w, attrs, out)`` when the visibility stores no barycentrics
    (it evaluates them from :meth:`~workbench.stages.raster.Visibility.edge_setup`,
    bit-identically), ``interpolate_visible(tri, b, inv_w, attrs, out)``;
    else the indexed path."""
    tri2d = vis.tri
    if out.shape[:2] != tri2d.shape or out.shape[2] != attrs.shape[2] or attrs.shape[0] != inv_w.shape[0]:
        raise InputError("out", f"shapes disagree: tri {tri2d.shape}, attrs {attrs.shape}, inv_w {inv_w.shape}, "
                         f"out {out.shape}")
    inv_w = np.ascontiguousarray(inv_w, dtype=np.float64)
    attrs = np.ascontiguousarray(attrs, dtype=np.float64)
    edges = getattr(impl, "interpolate_visible_edges", None)
    if edges is not None and not vis.has_b:
        s, rs = vis.edge_setup()
        edges(tri2d, s, rs, inv_w, attrs, out)
        return
    fast = getattr(impl, "interpolate_visible", None)
    if fast is not None:
        fast(tri2d, vis.b, inv_w, attrs, out)
        return
    flat = np.flatnonzero(tri2d.ravel() >= 0)
    vals = interpolate_indexed(impl, tri2d.ravel()[flat], vis.b.reshape(-1, 3)[flat], inv_w, attrs)
    out.reshape(-1, out.shape[2])[flat] = vals


def interpolate_at(impl, vis, pixels, inv_w, attrs) -> np.ndarray:
    """The attributes (P, K) at the flat pixel indices ``pixels`` (P,)
    (j * W + i) of pixels showing a triangle of ``vis``.  Uses the
    implementation's ``interpolate_pixels_edges(pixels, tri, S, rs, width,
    inv_w, attrs)`` when the visibility stores no barycentrics, else the
    indexed path; the two agree bit for bit."""
    tri = vis.tri.ravel()[pixels]
    if tri.size and tri.min() < 0:
        raise InputError("pixels", "a pixel shows no triangle")
    inv_w = np.ascontiguousarray(inv_w, dtype=np.float64)
    attrs = np.ascontiguousarray(attrs, dtype=np.float64)
    edges = getattr(impl, "interpolate_pixels_edges", None)
    if edges is not None and not vis.has_b:
        s, rs = vis.edge_setup()
        return edges(np.ascontiguousarray(pixels, dtype=np.int64), np.ascontiguousarray(tri), s, rs,
                     vis.tri.shape[1], inv_w, attrs)
    return interpolate_indexed(impl, tri, vis.b.reshape(-1, 3)[pixels], inv_w, attrs)


def interpolate_visible_image(impl, vis, inv_w, attrs, background, out) -> None:
    """The 8-bit image ``out`` (H, W, 3) of colours interpolated at every
    visible pixel (attrs K = 3, linear RGB clamped to [0, 1], scaled by 255
    and rounded half to even) and ``background`` (3,) uint8 elsewhere: the
    frame buffer's write fused with :func:`interpolate_visible` when the
    implementation has ``interpolate_visible_image(tri, S, rs, inv_w, attrs,
    background, out)`` and the visibility stores no barycentrics; else the
    float path then the conversion.  Both give the same bytes."""
    if attrs.shape[2] != 3 or out.shape != vis.tri.shape + (3,) or out.dtype != np.uint8:
        raise InputError("out", f"needs uint8 (H, W, 3) and 3 attributes, got {out.dtype} {out.shape}, "
                         f"attrs {attrs.shape}")
    background = np.ascontiguousarray(background, dtype=np.uint8)
    fast = getattr(impl, "interpolate_visible_image", None)
    if fast is not None and not vis.has_b:
        s, rs = vis.edge_setup()
        fast(vis.tri, s, rs, np.ascontiguousarray(inv_w, dtype=np.float64),
             np.ascontiguousarray(attrs, dtype=np.float64), background, out)
        return
    colour = np.empty(out.shape)
    colour[:] = background / 255.0
    interpolate_visible(impl, vis, inv_w, attrs, colour)
    on = vis.tri >= 0
    out[:] = background
    out[on] = np.rint(np.clip(colour[on], 0.0, 1.0) * 255.0).astype(np.uint8)
