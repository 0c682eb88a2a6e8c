"""Contract checks for the ``interp`` stage: agreement with the variant's
formula, the two variants' agreement when all w are equal, reproduction of
a clip-space-linear attribute (perspective-correct only), vertices and the
empty batch."""

from __future__ import annotations

import numpy as np

from ..registry import Variant
from ..stages import interp as stage
from . import contract


def _case(seed=0, n=200):
    rng = np.random.default_rng(seed)
    b = rng.dirichlet([1, 1, 1], n)
    inv_w = rng.uniform(0.05, 2.0, (n, 3))
    attrs = rng.normal(size=(n, 3, 4))
    return b, inv_w, attrs


def _perspective(variant: Variant) -> bool:
    return variant.algorithm != "affine"


@contract("interp")
def check_weights_and_interpolate_agree(variant: Variant) -> None:
    impl = variant.implementation()
    b, inv_w, attrs = _case()
    lam = stage.weights(impl, b, inv_w)
    assert lam.shape == b.shape and np.allclose(lam.sum(axis=1), 1), f"{variant.id}: weights do not sum to 1"
    want = np.einsum("pk,pkc->pc", lam, attrs)
    got = stage.interpolate(impl, b, inv_w, attrs)
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12), f"{variant.id}: interpolate != sum(weights * attrs)"
    if _perspective(variant):
        assert np.allclose(lam, stage.perspective_weights(b, inv_w), rtol=1e-12), \
            f"{variant.id}: weights are not b/w renormalised"
    else:
        assert np.allclose(lam, b, rtol=0, atol=0), f"{variant.id}: affine weights must be b itself"


@contract("interp")
def check_equal_w_and_vertices(variant: Variant) -> None:
    impl = variant.implementation()
    b, _, attrs = _case(1)
    same = np.full_like(b, 0.37)
    got = stage.interpolate(impl, b, same, attrs)
    assert np.allclose(got, np.einsum("pk,pkc->pc", b, attrs), rtol=1e-12, atol=1e-12), \
        f"{variant.id}: with equal w every variant must be screen-linear"
    eye3 = np.eye(3)
    got = stage.interpolate(impl, eye3, np.array([[1.0, 0.1, 3.0]] * 3), attrs[:3])
    want = np.stack([attrs[k, k] for k in range(3)])
    assert np.allclose(got, want, rtol=1e-12, atol=1e-15), f"{variant.id}: a vertex must get its own attribute"
    e = stage.interpolate(impl, np.zeros((0, 3)), np.ones((0, 3)), np.zeros((0, 3, 2)))
    assert e.shape == (0, 2), f"{variant.id}: empty batch gave {e.shape}"


@contract("interp")
def check_clip_linear_attribute(variant: Variant) -> None:
    # Attribute = clip-space x of a point on a 3D segment; the screen position of that point is
    # x/w.  Perspective-correct interpolation recovers x exactly; affine does not (and must not).
    w = np.array([1.0, 4.0, 1.0])
    x = np.array([0.0, 4.0, 0.0])
    t = 0.5  # the clip-space midpoint of vertices 0 and 1
    xc, wc = (1 - t) * x[0] + t * x[1], (1 - t) * w[0] + t * w[1]
    s = (xc / wc - x[0] / w[0]) / (x[1] / w[1] - x[0] / w[0])  # its screen-space parameter
    b = np.array([[1 - s, s, 0.0]])
    got = stage.interpolate(variant.implementation(), b, (1 / w)[None, :], x[None, :, None])[0, 0]
    if _perspective(variant):
        assert abs(got - xc) < 1e-12, f"{variant.id}: perspective-correct gave {got}, want {xc}"
    else:
        assert abs(got - xc) > 0.1, f"{variant.id}: the affine variant should show the perspective error"


@contract("interp")
def check_indexed_path(variant: Variant) -> None:
    impl = variant.implementation()
    rng = np.random.default_rng(3)
    inv_w = rng.uniform(0.1, 2, (7, 3))
    attrs = rng.normal(size=(7, 3, 5))
    tri = rng.integers(0, 7, 100)
    b = rng.dirichlet([1, 1, 1], 100)
    got = stage.interpolate_indexed(impl, tri, b, inv_w, attrs)
    want = stage.interpolate(impl, b, inv_w[tri], attrs[tri])
    assert np.array_equal(got, want), f"{variant.id}: interpolate_indexed differs from the gathered path"


@contract("interp")
def check_visible_path(variant: Variant) -> None:
    from ..stages.raster import Scissor, Visibility, WindowTriangles, resolve_fragments, rasterize_reference_free

    impl = variant.implementation()
    rng = np.random.default_rng(4)
    xy = rng.uniform(0, 12, (6, 3, 2))
    tris = WindowTriangles.from_arrays(xy, rng.uniform(0, 1, (6, 3)), rng.uniform(0.2, 2, (6, 3)),
                                       attrs=rng.normal(size=(6, 3, 3)))
    vis = resolve_fragments(rasterize_reference_free(tris, Scissor(0, 0, 12, 10)), 12, 10, None)
    assert (vis.tri >= 0).sum() > 10
    lazy = Visibility(vis.tri, None, vis.z, tris)
    on = vis.tri >= 0
    want = stage.interpolate(impl, lazy.b[on], tris.inv_w[vis.tri[on]], tris.attrs[vis.tri[on]])
    for v, what in ((vis, "stored barycentrics"), (Visibility(vis.tri, None, vis.z, tris), "lazy barycentrics")):
        out = np.full((10, 12, 3), 9.0)
        stage.interpolate_visible(impl, v, tris.inv_w, tris.attrs, out)
        assert np.allclose(out[on], want, rtol=1e-12, atol=1e-12), f"{variant.id}: interpolate_visible ({what}) " \
            "differs from interpolate"
        assert np.all(out[~on] == 9.0), f"{variant.id}: interpolate_visible wrote a pixel showing nothing"
    out1, out2 = np.zeros((10, 12, 3)), np.zeros((10, 12, 3))
    stage.interpolate_visible(impl, Visibility(vis.tri, lazy.b, vis.z), tris.inv_w, tris.attrs, out1)
    stage.interpolate_visible(impl, Visibility(vis.tri, None, vis.z, tris), tris.inv_w, tris.attrs, out2)
    assert np.array_equal(out1, out2), f"{variant.id}: lazy and stored barycentrics give different bits"
    img = np.zeros((10, 12, 3), np.uint8)
    bg = np.array([7, 8, 9], np.uint8)
    stage.interpolate_visible_image(impl, Visibility(vis.tri, None, vis.z, tris), tris.inv_w, tris.attrs, bg, img)
    want_img = np.where(on[:, :, None], np.rint(np.clip(out1, 0, 1) * 255).astype(np.uint8), bg)
    assert np.array_equal(img, want_img), f"{variant.id}: interpolate_visible_image differs from interpolate + convert"
    pix = np.flatnonzero(on.ravel())[::2]
    got1 = stage.interpolate_at(impl, Visibility(vis.tri, lazy.b, vis.z), pix, tris.inv_w, tris.attrs)
    got2 = stage.interpolate_at(impl, Visibility(vis.tri, None, vis.z, tris), pix, tris.inv_w, tris.attrs)
    assert np.array_equal(got1, got2) and np.array_equal(got1, out1.reshape(-1, 3)[pix]), \
        f"{variant.id}: interpolate_at differs from interpolate_visible"
