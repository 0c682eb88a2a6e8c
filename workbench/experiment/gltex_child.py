"""The llvmpipe child of :class:`workbench.experiment.peers_gltex.LlvmpipeTextureServer`.

``python -m workbench.experiment.gltex_child`` (started with the GL
environment of :data:`workbench.experiment.peers_gl.GL_ENV` and
``LP_NUM_THREADS`` set by the parent) creates one EGL surfaceless moderngl
context, checks that it renders with llvmpipe, answers ``ok {info}`` and
serves one command per line on stdin, one answer per line on its original
stdout (anything else printed goes to stderr):

===================== ==========================================================
``load PATH``         load a :class:`~workbench.experiment.peers_gltex.GLTextureJob`
                      .npz: the RGBA8 texture and its mip levels, the coordinate
                      texture (RG32F), the derivatives (RGBA32F per pixel, or one
                      uniform), the RGBA8 framebuffer; build the programs
``frame FILTER [D]``  set the texture's filter, ``ctx.finish()`` (untimed), then
                      draw the full-screen triangle and ``ctx.finish()``: answers
                      the wall seconds ``t`` and process CPU seconds ``cpu``; D
                      (``grad`` or ``implicit``, default the job's) picks the
                      derivatives of the mipmapped filters
``image PATH FILTER [D]`` draw so and write the RGBA8 frame (``rgba``) to PATH
``noop``              answer at once (the parent times the IPC round trip)
``info``              renderer, GL version, LP_NUM_THREADS
``quit``              answer and leave
===================== ==========================================================

Answers are ``ok JSON`` or ``error TEXT``; the loop keeps serving after an
error; end of stdin ends the process.

The draw: one triangle covering the ``grid x grid`` viewport; the fragment
at pixel (i, j) fetches its coordinates ``(s, t)`` with ``texelFetch`` from
the coordinate texture at (i, j) (so GL samples exactly our float32
coordinates) and samples the RGBA8 texture with

* ``textureLod(tex, st, 0)`` for the filters without mipmaps (``nearest``,
  ``linear``: GL_NEAREST, GL_LINEAR; the level of detail plays no part),
* ``textureGrad(tex, st, (ds/dx, dt/dx), (ds/dy, dt/dy))`` with our
  derivatives (a uniform for the affine sets, texelFetch from the RGBA32F
  derivative texture for the per-quad ones) for the mipmapped filters
  (``linear_mipmap_nearest``, ``linear_mipmap_linear``), or, with
  ``implicit``, ``texture(tex, st)`` (GL's own per-quad derivatives of the
  fetched coordinates).  Both programs are built at ``load``.

The texture's mip levels are ours (the exact means of
:func:`workbench.stages.texture.mip_chain`, rounded to 8 bits), written over
the levels ``glGenerateMipmap`` allocated.  Complexity per frame: O(grid^2)
fragments.  Degenerate input: none reaches the child (the parent validates).
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

_VS = """
#version 330
void main() {
    // one triangle covering the viewport: (-1, -1), (3, -1), (-1, 3)
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
"""

_FS = """
#version 330
uniform sampler2D u_tex;
uniform sampler2D u_coords;
uniform sampler2D u_derivs;
uniform vec4 u_deriv;
out vec4 f_colour;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec2 st = texelFetch(u_coords, p, 0).xy;
#if MODE == 0
    f_colour = textureLod(u_tex, st, 0.0);
#elif MODE == 1
    vec4 d = PER_PIXEL ? texelFetch(u_derivs, p, 0) : u_deriv;
    f_colour = textureGrad(u_tex, st, d.xy, d.zw);
#else
    f_colour = texture(u_tex, st);
#endif
}
"""


class Renderer:
    """The context, the loaded job's textures, programs and framebuffer."""

    def __init__(self):
        from workbench.experiment.gl3d_child import llvmpipe_context

        self.mgl, self.ctx, self.renderer = llvmpipe_context()
        self.config: dict = {}
        self._objects: list = []
        self.fbo = None
        self.filters = {"nearest": (self.mgl.NEAREST, self.mgl.NEAREST, False),
                        "linear": (self.mgl.LINEAR, self.mgl.LINEAR, False),
                        "linear_mipmap_nearest": (self.mgl.LINEAR_MIPMAP_NEAREST, self.mgl.LINEAR, True),
                        "linear_mipmap_linear": (self.mgl.LINEAR_MIPMAP_LINEAR, self.mgl.LINEAR, True)}

    def info(self) -> dict:
        return dict(renderer=self.renderer, version=self.ctx.info.get("GL_VERSION", ""),
                    lp_num_threads=os.environ.get("LP_NUM_THREADS"), pid=os.getpid())

    def _release(self):
        for o in self._objects:
            try:
                o.release()
            except Exception:
                pass
        self._objects = []
        self.fbo = None

    def _program(self, mode: int, per_pixel: bool):
        fs = _FS.replace("#version 330", f"#version 330\n#define MODE {mode}\n"
                         f"#define PER_PIXEL {'true' if per_pixel else 'false'}", 1)
        prog = self.ctx.program(vertex_shader=_VS, fragment_shader=fs)
        for name, unit in (("u_tex", 0), ("u_coords", 1), ("u_derivs", 2)):
            if name in prog:
                prog[name].value = unit
        if "u_deriv" in prog:
            prog["u_deriv"].value = tuple(float(v) for v in self.deriv_uniform)
        vao = self.ctx.vertex_array(prog, [])
        self._objects += [vao, prog]
        return vao

    def load(self, path: str) -> dict:
        ctx, mgl = self.ctx, self.mgl
        with np.load(path, allow_pickle=False) as z:
            cfg = json.loads(str(z["config"]))
            levels = [np.ascontiguousarray(z[f"level{k}"], np.uint8) for k in range(int(cfg["n_levels"]))]
            coords = np.ascontiguousarray(z["coords"], np.float32)
            derivs = np.ascontiguousarray(z["derivs"], np.float32)
        self._release()
        self.config = cfg
        h, w = levels[0].shape[:2]
        tex = ctx.texture((w, h), 4, levels[0].tobytes(), alignment=1)
        if len(levels) > 1:
            tex.build_mipmaps(0, len(levels) - 1)           # allocates the levels; ours overwrite them
            for k, lv in enumerate(levels[1:], start=1):
                tex.write(lv.tobytes(), level=k, alignment=1)
        tex.repeat_x = cfg["wrap"][0] == "repeat"
        tex.repeat_y = cfg["wrap"][1] == "repeat"
        grid = int(cfg["grid"])
        ctex = ctx.texture((grid, grid), 2, coords.tobytes(), dtype="f4", alignment=1)
        ctex.filter = (mgl.NEAREST, mgl.NEAREST)
        self._objects += [tex, ctex]
        per_pixel = derivs.ndim == 3
        self.deriv_uniform = (0.0, 0.0, 0.0, 0.0) if per_pixel else tuple(derivs.reshape(4).tolist())
        if per_pixel:
            dtex = ctx.texture((grid, grid), 4, derivs.tobytes(), dtype="f4", alignment=1)
            dtex.filter = (mgl.NEAREST, mgl.NEAREST)
            self._objects.append(dtex)
            dtex.use(location=2)
        self.tex = tex
        tex.use(location=0)
        ctex.use(location=1)
        self.vao_lod0 = self._program(0, per_pixel)
        self.vao_mip = {"grad": self._program(1, per_pixel), "implicit": self._program(2, per_pixel)}
        colour = ctx.renderbuffer((grid, grid), components=4)
        self.fbo = ctx.framebuffer(color_attachments=[colour])
        self._objects += [self.fbo, colour]
        self.buf = np.empty((grid, grid, 4), np.uint8)
        ctx.disable(mgl.DEPTH_TEST | mgl.BLEND | mgl.CULL_FACE)
        ctx.finish()
        return dict(grid=grid, width=w, height=h, n_levels=len(levels), per_pixel_derivs=per_pixel,
                    derivatives=cfg["derivatives"])

    def _setup(self, arg: str):
        name, _, mode = arg.strip().partition(" ")
        mode = mode.strip() or self.config["derivatives"]
        if self.fbo is None:
            raise RuntimeError("no job loaded (send 'load PATH' first)")
        if name not in self.filters:
            raise RuntimeError(f"unknown filter {name!r}; choose one of {', '.join(self.filters)}")
        if mode not in self.vao_mip:
            raise RuntimeError(f"unknown derivatives {mode!r}; choose grad or implicit")
        mn, mg, mip = self.filters[name]
        self.tex.filter = (mn, mg)
        self.fbo.use()
        grid = int(self.config["grid"])
        self.ctx.viewport = (0, 0, grid, grid)
        return self.vao_mip[mode] if mip else self.vao_lod0

    def frame(self, name: str) -> dict:
        vao = self._setup(name)
        self.ctx.finish()
        c0, t0 = time.process_time(), time.perf_counter()
        vao.render(self.mgl.TRIANGLES, vertices=3)
        self.ctx.finish()
        t1, c1 = time.perf_counter(), time.process_time()
        return dict(t=t1 - t0, cpu=c1 - c0)

    def image(self, arg: str) -> dict:
        path, _, rest = arg.partition(" ")
        vao = self._setup(rest)
        vao.render(self.mgl.TRIANGLES, vertices=3)
        self.ctx.finish()
        self.fbo.read_into(self.buf, components=4, alignment=1)
        np.savez(path, rgba=self.buf)
        return {}


def main() -> int:
    from workbench.experiment.gl3d_child import serve

    return serve(Renderer)


if __name__ == "__main__":
    sys.exit(main())
