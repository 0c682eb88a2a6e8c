"""The llvmpipe child of :class:`workbench.experiment.peers_gl3d.LlvmpipeServer`.

``python -m workbench.experiment.gl3d_child`` (started with the GL
environment of :data:`workbench.experiment.peers_gl.GL_ENV` and
``LP_NUM_THREADS`` set by the parent) creates one EGL surfaceless moderngl
context, checks that it renders with llvmpipe, answers ``ok {info}`` and
then serves one command per line on stdin, one answer per line on its
original stdout (anything else printed goes to stderr, so it cannot
corrupt the stream):

==================== ===========================================================
``load PATH``        load a :class:`~workbench.experiment.peers_gl3d.GLMesh` .npz;
                     build program, buffers, RGBA8 + 24-bit depth framebuffer
``frame``            clear, draw the indexed triangles, ``ctx.finish()``,
                     ``fbo.read_into`` a reused buffer; answers the wall
                     seconds ``t`` and process CPU seconds ``cpu`` of that
``noop``             answer at once (the parent times the IPC round trip)
``image PATH [ids]`` write the last frame (``rgb``) and, with ``ids``, the
                     primitive-id pass (``ids``, RGB = gl_PrimitiveID + 1) to PATH
``info``             renderer, GL version, LP_NUM_THREADS, depth bits
``sleep S``          sleep S seconds, then answer (for timeout tests)
``exit CODE``        end the process at once with status CODE (crash tests)
``quit``             answer and leave
==================== ===========================================================

Answers are ``ok JSON`` or ``error TEXT`` (one line; the loop keeps
serving after an error).  End of stdin ends the process.  The draw's
conventions (shaders, depth, culling, the id pass) are those of
:mod:`workbench.experiment.peers_gl3d`.  Complexity per frame: O(V + T + W H).
Degenerate input: an empty mesh draws nothing (the cleared frame).
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

# The lighting equation of workbench.stages.shade (Angel & Shreiner 5.3), eye space.
_LIGHTING = """
uniform int u_light_kind;      // 0 ambient only, 1 point, 3 distant
uniform vec3 u_light_pos, u_light_dir, u_La, u_Ld, u_Ls, u_att;
uniform vec3 u_ka, u_kd, u_ks, u_ke;
uniform float u_shininess;
uniform bool u_blinn;

vec3 lighting(vec3 p, vec3 n) {
    vec3 c = u_ke + u_ka * u_La;
    if (u_light_kind == 0) return c;
    vec3 l;
    float att = 1.0;
    if (u_light_kind == 3) {
        l = -u_light_dir;
    } else {
        vec3 tl = u_light_pos - p;
        float d = length(tl);
        if (!(d > 0.0)) return c;              // at the light: no diffuse or specular
        l = tl / d;
        att = 1.0 / (u_att.x + u_att.y * d + u_att.z * d * d);
    }
    float ln = dot(l, n);
    if (!(ln > 0.0)) return c;                 // facing away: ambient and emissive only
    float spec = 0.0;
    float de = length(p);
    if (de > 0.0) {                            // at the eye: no specular term
        vec3 v = -p / de;
        float s;
        if (u_blinn) {
            vec3 h = l + v;
            float hl = length(h);
            s = hl > 0.0 ? max(dot(n, h / hl), 0.0) : 0.0;
        } else {
            s = max(dot(2.0 * ln * n - l, v), 0.0);
        }
        spec = s > 0.0 ? pow(s, u_shininess) : (u_shininess == 0.0 ? 1.0 : 0.0);   // 0**0 = 1
    }
    return c + att * (u_kd * u_Ld * ln + u_ks * u_Ls * spec);
}
"""

_VS_GOURAUD = """
#version 330
invariant gl_Position;
uniform mat4 u_mvp, u_mv;
uniform mat3 u_nmat;
in vec3 in_pos;
in vec3 in_normal;
out vec3 v_colour;
""" + _LIGHTING + """
void main() {
    vec4 pe = u_mv * vec4(in_pos, 1.0);
    v_colour = lighting(pe.xyz / pe.w, normalize(u_nmat * in_normal));
    gl_Position = u_mvp * vec4(in_pos, 1.0);
}
"""

_FS_COLOUR = """
#version 330
in vec3 v_colour;
out vec4 f_colour;
void main() { f_colour = vec4(v_colour, 1.0); }
"""

_VS_PHONG = """
#version 330
invariant gl_Position;
uniform mat4 u_mvp, u_mv;
uniform mat3 u_nmat;
in vec3 in_pos;
in vec3 in_normal;
out vec3 v_eye;
out vec3 v_normal;
void main() {
    vec4 pe = u_mv * vec4(in_pos, 1.0);
    v_eye = pe.xyz / pe.w;
    v_normal = normalize(u_nmat * in_normal);
    gl_Position = u_mvp * vec4(in_pos, 1.0);
}
"""

_FS_PHONG = """
#version 330
in vec3 v_eye;
in vec3 v_normal;
out vec4 f_colour;
""" + _LIGHTING + """
void main() { f_colour = vec4(lighting(v_eye, normalize(v_normal)), 1.0); }
"""

_VS_PASSTHROUGH = """
#version 330
invariant gl_Position;
in vec4 in_clip;
in vec3 in_colour;
out vec3 v_colour;
void main() { v_colour = in_colour; gl_Position = in_clip; }
"""

_VS_ID_LIT = """
#version 330
invariant gl_Position;
uniform mat4 u_mvp;
in vec3 in_pos;
void main() { gl_Position = u_mvp * vec4(in_pos, 1.0); }
"""

_VS_ID_PASSTHROUGH = """
#version 330
invariant gl_Position;
in vec4 in_clip;
void main() { gl_Position = in_clip; }
"""

# gl_PrimitiveID + 1 as 24 bits of RGB; v / 255 converts back to v exactly in unorm8.
_FS_ID = """
#version 330
out vec4 f_colour;
void main() {
    uint id = uint(gl_PrimitiveID) + 1u;
    f_colour = vec4(float(id & 255u), float((id >> 8) & 255u), float((id >> 16) & 255u), 255.0) / 255.0;
}
"""

GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT = 0x8D40, 0x8D00
GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE = 0x8216


def _depth_bits() -> int:
    """Depth bits of the bound framebuffer's depth attachment (glGetFramebufferAttachmentParameteriv
    through EGL's proc address); -1 when it cannot be asked."""
    try:
        import ctypes
        import ctypes.util

        egl = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
        egl.eglGetProcAddress.restype = ctypes.c_void_p
        egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        addr = egl.eglGetProcAddress(b"glGetFramebufferAttachmentParameteriv")
        if not addr:
            return -1
        fn = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint, ctypes.POINTER(ctypes.c_int))(addr)
        v = ctypes.c_int(-1)
        fn(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE, ctypes.byref(v))
        return int(v.value)
    except Exception:
        return -1


def llvmpipe_context():
    """``(moderngl, ctx, renderer)``: a standalone EGL context, refused
    (RuntimeError) unless llvmpipe renders it.  Shared with gltex_child."""
    import moderngl

    ctx = moderngl.create_standalone_context(backend="egl")
    renderer = ctx.info.get("GL_RENDERER", "")
    if "llvmpipe" not in renderer:
        raise RuntimeError(f"the EGL context renders with {renderer!r}, not llvmpipe")
    return moderngl, ctx, renderer


class Renderer:
    """The context and the loaded mesh's GL objects."""

    def __init__(self):
        self.mgl, self.ctx, self.renderer = llvmpipe_context()
        self.fbo = self.id_fbo = self.vao = self.id_vao = None
        self.config: dict = {}
        self.buf = None
        self.drawn = False
        self.depth_bits = -1
        self._objects: list = []

    def info(self) -> dict:
        return dict(renderer=self.renderer, version=self.ctx.info.get("GL_VERSION", ""),
                    lp_num_threads=os.environ.get("LP_NUM_THREADS"), depth_bits=self.depth_bits, pid=os.getpid())

    def _release(self):
        for o in self._objects:
            try:
                o.release()
            except Exception:
                pass
        self._objects = []
        self.fbo = self.id_fbo = self.vao = self.id_vao = None

    def _framebuffer(self, w, h):
        colour = self.ctx.renderbuffer((w, h), components=4)
        depth = self.ctx.depth_renderbuffer((w, h))
        fbo = self.ctx.framebuffer(color_attachments=[colour], depth_attachment=depth)
        self._objects += [fbo, colour, depth]
        return fbo

    def load(self, path: str) -> dict:
        with np.load(path, allow_pickle=False) as z:
            verts = np.ascontiguousarray(z["vertices"], np.float32)
            tri = np.ascontiguousarray(z["triangles"], np.uint32)
            cfg = json.loads(str(z["config"]))
            uniforms = {k.partition(":")[2]: z[k] for k in z.files if k.startswith("uniform:")}
        self._release()
        self.config = cfg
        ctx = self.ctx
        w, h = int(cfg["width"]), int(cfg["height"])
        if cfg["mode"] == "passthrough":
            prog = ctx.program(vertex_shader=_VS_PASSTHROUGH, fragment_shader=_FS_COLOUR)
            id_prog = ctx.program(vertex_shader=_VS_ID_PASSTHROUGH, fragment_shader=_FS_ID)
            layout, names, id_layout, id_names = "4f 3f", ["in_clip", "in_colour"], "4f 12x", ["in_clip"]
        else:
            vs, fs = (_VS_PHONG, _FS_PHONG) if cfg["shading"] == "phong" else (_VS_GOURAUD, _FS_COLOUR)
            prog = ctx.program(vertex_shader=vs, fragment_shader=fs)
            id_prog = ctx.program(vertex_shader=_VS_ID_LIT, fragment_shader=_FS_ID)
            layout, names, id_layout, id_names = "3f 3f", ["in_pos", "in_normal"], "3f 12x", ["in_pos"]
            uniforms["u_light_kind"] = int(cfg["light_kind"])
            uniforms["u_blinn"] = cfg["reflection"] == "blinn"
            for p in (prog, id_prog):
                for name, value in uniforms.items():
                    if name not in p:
                        continue                       # optimised away in this program
                    if isinstance(value, (bool, int)):
                        p[name].value = value
                    else:
                        a = np.asarray(value, np.float32)
                        p[name].write((a.T if a.ndim == 2 else a).astype(np.float32).tobytes())   # GLSL: column-major
        self._objects += [prog, id_prog]
        if verts.shape[0] and tri.shape[0]:
            vbo = ctx.buffer(verts.tobytes())
            ibo = ctx.buffer(tri.tobytes())
            self.vao = ctx.vertex_array(prog, [(vbo, layout, *names)], index_buffer=ibo, index_element_size=4)
            self.id_vao = ctx.vertex_array(id_prog, [(vbo, id_layout, *id_names)], index_buffer=ibo,
                                           index_element_size=4)
            self._objects += [self.vao, self.id_vao, vbo, ibo]
        self.fbo = self._framebuffer(w, h)
        self.id_fbo = self._framebuffer(w, h)
        self.fbo.use()
        self.depth_bits = _depth_bits()
        self.buf = np.empty((h, w, 3), np.uint8)
        self.id_buf = np.empty((h, w, 3), np.uint8)
        self.drawn = False
        return dict(vertices=int(verts.shape[0]), triangles=int(tri.shape[0]), width=w, height=h,
                    depth_bits=self.depth_bits)

    def _state(self):
        mgl, ctx, cfg = self.mgl, self.ctx, self.config
        ctx.enable(mgl.DEPTH_TEST)
        ctx.depth_func = "<"
        ctx.front_face = "ccw"
        if cfg["cull"] == "off":
            ctx.disable(mgl.CULL_FACE)
        else:
            ctx.enable(mgl.CULL_FACE)
            ctx.cull_face = cfg["cull"]

    def _draw(self, fbo, vao, background, out):
        fbo.use()
        self.ctx.viewport = (0, 0, self.config["width"], self.config["height"])
        fbo.clear(*background, 1.0, depth=1.0)
        if vao is not None:
            vao.render(self.mgl.TRIANGLES)
        self.ctx.finish()
        fbo.read_into(out, components=3, alignment=1)

    def frame(self) -> dict:
        if self.fbo is None:
            raise RuntimeError("no mesh loaded (send 'load PATH' first)")
        self._state()
        c0, t0 = time.process_time(), time.perf_counter()
        self._draw(self.fbo, self.vao, self.config["background"], self.buf)
        t1, c1 = time.perf_counter(), time.process_time()
        self.drawn = True
        return dict(t=t1 - t0, cpu=c1 - c0)

    def image(self, arg: str) -> dict:
        path, _, flag = arg.partition(" ")
        if not self.drawn:
            self.frame()
        arrays = {"rgb": self.buf}
        if flag.strip() == "ids":
            self._state()
            self._draw(self.id_fbo, self.id_vao, (0.0, 0.0, 0.0), self.id_buf)
            arrays["ids"] = self.id_buf
        np.savez(path, **arrays)
        return {}


def serve(factory) -> int:
    """The child's command loop over stdin/stdout for the renderer that
    ``factory()`` makes (this module's :class:`Renderer`, or another peer's
    with the same methods): one reply line per command, ``ok <json>`` or
    ``error <message>``.  ``frame [ARG]`` passes ARG on when given."""
    out = os.fdopen(os.dup(1), "w", buffering=1, encoding="utf-8")
    os.dup2(2, 1)                      # stray prints (Mesa, numpy) go to stderr
    sys.stdout = sys.stderr

    def send(status: str, payload) -> None:
        text = json.dumps(payload) if status == "ok" else " ".join(str(payload).split())
        out.write(f"{status} {text}\n")
        out.flush()

    try:
        r = factory()
    except Exception as exc:
        send("error", f"no llvmpipe EGL context: {type(exc).__name__}: {exc}")
        return 2
    send("ok", r.info())
    for line in sys.stdin:
        cmd, _, arg = line.strip().partition(" ")
        try:
            if cmd == "frame":
                send("ok", r.frame(arg) if arg else r.frame())
            elif cmd == "noop":
                send("ok", {})
            elif cmd == "load":
                send("ok", r.load(arg))
            elif cmd == "image":
                send("ok", r.image(arg))
            elif cmd == "info":
                send("ok", r.info())
            elif cmd == "sleep":
                time.sleep(float(arg))
                send("ok", {})
            elif cmd == "exit":
                out.flush()
                os._exit(int(arg or 1))
            elif cmd == "quit":
                send("ok", {})
                break
            elif cmd:
                send("error", f"unknown command {cmd!r}")
        except Exception as exc:
            send("error", f"{type(exc).__name__}: {exc}")
    return 0


def main() -> int:
    return serve(Renderer)


if __name__ == "__main__":
    sys.exit(main())
