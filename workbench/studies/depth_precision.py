"""Study: z-fighting error of each z-buffer precision as the near/far ratio grows.

The scene (Angel & Shreiner 6.11 z-buffer; 4.7 perspective projection)
---------------------------------------------------------------------
A tilted wall filling the view -- a planar quad running from eye distance
20 (bottom of the image) to 200 (top) -- and a "decal": the same quad moved
``delta`` (default 0.02 eye units) towards the eye.  The wall is drawn
first, then the decal, so wherever the depth buffer cannot tell them apart
the earlier wall stays (ties keep the earlier primitive) and the pixel is
wrong: the exact answer (:func:`workbench.exact.visibility.exact_visible`)
is the decal everywhere.

The projection is OpenGL's perspective matrix (``fovy`` 60 degrees, square
aspect) with the far plane fixed at ``far`` = 1000 and the near plane
``near = far / ratio`` for ratio = 1e2 ... 1e6; window depth is
``z_w = (z_ndc + 1) / 2``.  Window depth separates the two surfaces by
about ``near delta / d^2`` at eye distance d, so the error grows as near
shrinks, and each precision fails where that falls below its step (fixed16:
1.5e-5; fixed24: 6e-8; float32: its spacing near 1, 6e-8, since window
depth crowds towards 1 -- so float32 is no better than fixed24 here).

Output: ``depth_precision.json`` (the table) and ``depth_precision.png``
(error vs near/far ratio, log x, one line per precision).  The error is the
fraction of pixels showing the wrong primitive, over pixels covered in
either image (:func:`workbench.exact.visibility.visibility_error`).

Cost: one exact reference per ratio (most pixels at the largest ratios
fall inside the float band and are decided in Fractions: a few seconds at
256 x 256) plus one z-buffer pass per precision.

>>> table = run(None, size=24, ratios=(1e2, 1e6), precisions=("fixed16", "float64"))
>>> [round(e, 2) for e in table["error"]["float64"]], table["error"]["fixed16"][1] > 0.5
([0.0, 0.0], True)
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..exact.visibility import ExactRaster, exact_visible, visibility_error, visible_source
from ..stages import hsr as hsr_stage
from ..stages.raster import DepthTest, Scissor, WindowTriangles

RATIOS = (1e2, 1e3, 1e4, 1e5, 1e6)
PRECISIONS = ("fixed16", "fixed24", "float32", "float64")

#: The wall's corners in eye space (x, y, z), counter-clockwise seen from the eye.
WALL = np.array([[-14.0, -12.0, -20.0], [14.0, -12.0, -20.0], [140.0, 120.0, -200.0], [-140.0, 120.0, -200.0]])


def perspective(fovy_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL's perspective projection (Angel & Shreiner 4.7; gluPerspective)."""
    c = 1.0 / math.tan(math.radians(fovy_degrees) / 2)
    return np.array([[c / aspect, 0, 0, 0], [0, c, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]])


def scene(size: int, near: float, far: float = 1000.0, delta: float = 0.02,
          fovy: float = 60.0) -> WindowTriangles:
    """The wall (source 0, drawn first) and the decal ``delta`` nearer (source 1), as window triangles."""
    proj = perspective(fovy, 1.0, near, far)
    quads = [WALL, WALL + np.array([0.0, 0.0, delta])]
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    corners = np.concatenate([q[tri] for q in quads])                       # (4, 3, 3) eye space
    clip = np.concatenate([corners, np.ones(corners.shape[:2] + (1,))], axis=2) @ proj.T
    w = clip[..., 3]
    ndc = clip[..., :3] / w[..., None]
    xy = (ndc[..., :2] + 1.0) * 0.5 * size
    z = (ndc[..., 2] + 1.0) * 0.5
    return WindowTriangles.from_arrays(xy, z, 1.0 / w, source=[0, 0, 1, 1])


def _zbuffer():
    from ..registry import get_registry

    reg = get_registry()
    for vid in ("hsr/zbuffer@numba", "hsr/zbuffer@reference"):
        try:
            v = reg.get(vid)
        except KeyError:
            continue
        if v.available:
            return v.implementation(), vid
    raise RuntimeError("no z-buffer variant of the hsr stage is available")


def run(out_dir, size: int = 256, ratios=RATIOS, precisions=PRECISIONS, far: float = 1000.0,
        delta: float = 0.02, zbuffer=None) -> dict:
    """Run the study; write ``depth_precision.json`` and ``.png`` into ``out_dir``
    (``None``: write nothing) and return the table: ``ratios``, ``near``,
    ``error[precision]`` (wrong fraction per ratio), ``wrong_pixels[precision]``."""
    impl, vid = (zbuffer, getattr(zbuffer, "__class__", type(zbuffer)).__name__) if zbuffer else _zbuffer()
    raster = ExactRaster()
    table = {"study": "depth_precision", "variant": vid, "size": size, "far": far, "delta": delta,
             "fovy": 60.0, "wall_eye_distance": [20.0, 200.0], "ratios": [float(r) for r in ratios],
             "near": [far / r for r in ratios], "error": {p: [] for p in precisions},
             "wrong_pixels": {p: [] for p in precisions}}
    scissor = Scissor.full(size, size)
    for ratio in ratios:
        tris = scene(size, far / ratio, far, delta)
        ref = exact_visible(tris, scissor, size, size)
        for p in precisions:
            vis, shown = hsr_stage.visible(impl, tris, raster, scissor, size, size, DepthTest(p))
            err = visibility_error(visible_source(vis, shown), ref)
            table["error"][p].append(err["wrong_fraction"])
            table["wrong_pixels"][p].append(err["wrong_pixels"])
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "depth_precision.json").write_text(json.dumps(table, indent=2))
        _plot(table, out / "depth_precision.png")
    return table


def _plot(table: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    styles = {"fixed16": "-", "fixed24": "-", "float32": "--", "float64": ":"}
    for p, errs in table["error"].items():
        ax.plot(table["ratios"], errs, styles.get(p, "-"), marker="o", label=p)
    ax.set_xscale("log")
    ax.set_xlabel("far / near (far = %g)" % table["far"])
    ax.set_ylabel("fraction of pixels wrong")
    ax.set_title("Z-fighting: decal %g in front of a wall at 20..200" % table["delta"])
    ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
