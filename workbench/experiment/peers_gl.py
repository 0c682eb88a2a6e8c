"""Peer rows on Mesa's llvmpipe (OpenGL in software) through moderngl and EGL.

Two peers of :mod:`workbench.experiment.adapters` use the OpenGL pipeline
(Angel & Shreiner 2.8 and 6.8-6.10: the same rasterization stage, in a
real GL implementation):

* ``llvmpipe.triangles`` (stage ``polyfill``, triangle workloads): every
  triangle of the batch in one vertex buffer, drawn with one
  ``GL_TRIANGLES`` call, a flat colour per triangle, into an offscreen
  RGBA8 framebuffer of the canvas size.
* ``llvmpipe.lines`` (stage ``line``): every segment in one ``GL_LINES``
  call, width 1, endpoints at the pixel centres (i + 0.5, j + 0.5), a flat
  colour per segment.

Conventions.  The vertex shader maps window coordinates to normalised
device coordinates with x_ndc = 2x/W - 1, y_ndc = 2y/H - 1, so the viewport
transform gives back exactly x and y (W and H are powers of two here, and
the vertices are already on the 1/256 grid, exact in float32).  GL's
window y goes up and ``fbo.read`` returns row 0 first, the bottom row:
our frame-buffer convention (row 0 at the bottom), so no flip.  GL samples
coverage at pixel centres too, with its own tie rule on edges through a
centre, and snaps vertices to llvmpipe's 8 subpixel bits; lines follow
GL's diamond-exit rule (the last pixel of a segment is not drawn), not
Bresenham's both-endpoints rule.

Context.  One EGL surfaceless context per process, made on first use with
``EGL_PLATFORM=surfaceless``, ``LIBGL_ALWAYS_SOFTWARE=1`` and
``LP_NUM_THREADS=1`` (one rasterizer thread, like every other row) and
cached; a renderer other than llvmpipe counts as unavailable.
:func:`unavailable_reason` probes this in a short child process, so a
broken driver can neither crash nor slow the caller, and caches the answer.

Timing: a prepared :class:`GLDraw` called is the draw, ``ctx.finish()`` and the read-back
(``fbo.read``); the context, program, vertex buffer and framebuffer are
built in ``prepare`` (untimed).  Complexity: O(primitives + pixels) for the
draw, O(W H) for the read-back.

Degenerate input: an empty batch draws nothing (the cleared framebuffer
comes back); zero-area triangles and zero-length segments draw what GL
draws for them (nothing, for both).
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys

import numpy as np

from ..errors import InputError

#: Environment set before the EGL context is created.
GL_ENV = {"EGL_PLATFORM": "surfaceless", "LIBGL_ALWAYS_SOFTWARE": "1", "LP_NUM_THREADS": "1"}

_VERTEX = """
#version 330
uniform vec2 canvas;
in vec2 in_pos;
in vec3 in_col;
flat out vec3 v_col;
void main() {
    gl_Position = vec4(2.0 * in_pos.x / canvas.x - 1.0, 2.0 * in_pos.y / canvas.y - 1.0, 0.0, 1.0);
    v_col = in_col;
}
"""
_FRAGMENT = """
#version 330
flat in vec3 v_col;
out vec4 f_col;
void main() { f_col = vec4(v_col, 1.0); }
"""

_STATE: dict = {}

_PROBE = ("import moderngl\n"
          "ctx = moderngl.create_standalone_context(backend='egl')\n"
          "print(ctx.info['GL_RENDERER'])\n")


def _create():
    import moderngl

    os.environ.update({k: v for k, v in GL_ENV.items() if k != "LP_NUM_THREADS" or k not in os.environ})
    ctx = moderngl.create_standalone_context(backend="egl")
    renderer = ctx.info.get("GL_RENDERER", "")
    if "llvmpipe" not in renderer:
        ctx.release()
        raise RuntimeError(f"the EGL context renders with {renderer!r}, not llvmpipe")
    prog = ctx.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
    return ctx, prog


def context():
    """The process's (moderngl context, program), created once; RuntimeError when EGL fails."""
    if "ctx" not in _STATE:
        try:
            _STATE["ctx"] = _create()
        except Exception as exc:
            raise RuntimeError(f"no llvmpipe EGL context: {type(exc).__name__}: {exc}") from None
    return _STATE["ctx"]


@functools.lru_cache(maxsize=1)
def unavailable_reason() -> str:
    """Why the llvmpipe peers cannot run here ('' when they can); probed once per process.

    The probe creates a context in a child process (30 s limit) with
    :data:`GL_ENV`, so a missing library or a crashing driver only makes the
    peers unavailable."""
    try:
        import importlib.util

        if importlib.util.find_spec("moderngl") is None:
            return "module moderngl is not installed (pip install moderngl)"
    except (ImportError, ValueError):
        return "module moderngl is not importable"
    env = dict(os.environ, **GL_ENV)
    try:
        r = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"the EGL probe did not finish: {exc}"
    if r.returncode != 0:
        tail = (r.stderr.strip().splitlines() or ["exit code %d" % r.returncode])[-1]
        return f"no EGL surfaceless context: {tail}"
    if "llvmpipe" not in r.stdout:
        return f"the EGL context renders with {r.stdout.strip()!r}, not llvmpipe"
    return ""


def _framebuffer(width: int, height: int):
    ctx, _ = context()
    key = ("fbo", width, height)
    if key not in _STATE:
        _STATE[key] = ctx.simple_framebuffer((width, height), components=4)
    return _STATE[key]


def _vertex_array(points: np.ndarray, colours: np.ndarray, per: int):
    """A vertex array of ``points`` (float (V, 2), window coordinates) with
    each primitive's colour (uint8 (V // per, 3)) repeated on its vertices."""
    ctx, prog = context()
    data = np.empty((points.shape[0], 5), np.float32)
    data[:, :2] = points
    data[:, 2:] = np.repeat(colours.astype(np.float32) / np.float32(255.0), per, axis=0)
    if data.shape[0] == 0:
        return None, None
    vbo = ctx.buffer(data.tobytes())
    return vbo, ctx.vertex_array(prog, [(vbo, "2f 3f", "in_pos", "in_col")])


class GLDraw:
    """A prepared draw: one vertex array, one mode, one framebuffer (see the module docstring)."""

    def __init__(self, points, colours, per: int, mode: str, width: int, height: int):
        import moderngl

        ctx, prog = context()
        self.ctx, self.prog = ctx, prog
        self.width, self.height = int(width), int(height)
        self.fbo = _framebuffer(self.width, self.height)
        points = np.asarray(points, np.float32).reshape(-1, 2)
        self.vbo, self.vao = _vertex_array(points, np.asarray(colours), per)
        self.mode = moderngl.TRIANGLES if mode == "triangles" else moderngl.LINES
        self.count = int(points.shape[0])
        self.per = per

    def __call__(self) -> np.ndarray:
        """Draw everything, finish, read back: uint8 (H, W, 3), row 0 at the bottom."""
        self.fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        self.fbo.clear(0.0, 0.0, 0.0, 1.0)
        if self.vao is not None:
            self.prog["canvas"].value = (float(self.width), float(self.height))
            self.ctx.line_width = 1.0
            self.vao.render(self.mode, vertices=self.count)
        self.ctx.finish()
        data = self.fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(self.height, self.width, 3)

    def coverage(self, k: int, box) -> np.ndarray:
        """Boolean mask of primitive ``k`` drawn alone, over ``box`` = (i0, j0, w, h) (rows from j0 up)."""
        i0, j0, w, h = box
        self.fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        self.fbo.clear(0.0, 0.0, 0.0, 1.0, viewport=box)
        self.prog["canvas"].value = (float(self.width), float(self.height))
        self.vao.render(self.mode, vertices=self.per, first=self.per * k)
        data = self.fbo.read(viewport=box, components=1, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(h, w) > 0


# -- the peers' callables ---------------------------------------------------------

def _triangle_points(polys) -> np.ndarray:
    """Snapped vertices (the 1/256 grid of the contract) of a batch of triangles, float (3T, 2)."""
    if polys.n_polygons and not ((np.diff(polys.polygon_start) == 1).all()
                                 and (np.diff(polys.contour_start) == 3).all()):
        raise InputError("polygons", "the llvmpipe peer draws triangles only (one 3-vertex contour each)")
    return polys.snapped().astype(np.float64) / 256.0


def prepare_triangles(inputs, colours) -> GLDraw:
    """The ``llvmpipe.triangles`` draw of a polyfill block (untimed)."""
    return GLDraw(_triangle_points(inputs["polygons"]), colours, 3, "triangles", inputs["width"],
                  inputs["height"])


def prepare_lines(inputs, colours) -> GLDraw:
    """The ``llvmpipe.lines`` draw of a line block (untimed): endpoints at pixel centres."""
    a = inputs["segments"].as_array().astype(np.float64).reshape(-1, 2) + 0.5
    c = inputs["canvas"]
    return GLDraw(a, colours, 2, "lines", c, c)
