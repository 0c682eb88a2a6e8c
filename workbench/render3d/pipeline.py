"""The 3D pipeline: a scene through the resolved chain of stages to an image.

The chain (Angel & Shreiner 2.8 and ch. 6; OpenGL 4.6 ch. 12-14), each
step a whole batch:

1. ``vertex``: object -> eye -> clip coordinates per object (and normals by
   the normal matrix when lighting needs them).
2. Lighting at the shade variant's frequency: per vertex (Gouraud) before
   clipping, per source polygon (flat) at its centroid, or per fragment
   (Phong) after hidden-surface removal.
3. Primitive assembly: indexed triangles of every object (and of every
   projected shadow, textbook 4.10) into one :class:`ClipTriangles` batch
   with the attributes the plan asks for; ``source`` numbers the scene's
   triangles.
4. ``tri_clip`` in homogeneous clip space; perspective division and the
   viewport transform (window z = (z_ndc + 1) / 2); culling by window-space
   orientation.  Triangles that need no clipping are culled already at
   assembly, with the same exact test (so the clipper sees only triangles
   that may survive).
5. ``hsr`` (with the ``raster`` stage inside): what each pixel shows.
   Shading only visible pixels is exact for opaque surfaces: it gives the
   same image as shading every fragment and depth-testing afterwards.
6. ``interp`` + ``shade`` at the visible pixels; lines and points (unlit:
   vertex colour or the material's diffuse + emissive) drawn afterwards
   through the ``clip`` (homogeneous) and ``line`` stages, with the depth
   test when there is a depth buffer; silhouette edges the same way.
7. The frame buffer: linear RGB, clamped to [0, 1] and rounded to 8 bits.

Decisions (docs/conventions.md): lines and points are unlit; vertex
colours are used unlit (lit objects use their material); shadows are drawn
unlit in the shadow colour; a silhouette edge is drawn with a depth bias of
``SILHOUETTE_BIAS`` in window depth so it wins over the faces it bounds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..registry import Registry
from ..scene3d.model import Object, Scene
from ..scene3d.transforms import rotate
from ..stages import clip as clip_stage
from ..stages import hsr as hsr_stage
from ..stages import interp as interp_stage
from ..stages import line as line_stage
from ..stages import shade as shade_stage
from ..stages import tri_clip as clip3_stage
from ..stages import vertex as vertex_stage
from ..stages.raster import WindowTriangles, quantize_depth, Visibility
from ..stages.shade import Lights, Materials
from ..stages.tri_clip import ClipTriangles, GuardBand
from .plan import Plan, plan as make_plan
from .translucent import draw_translucent, is_translucent

#: Window-depth bias that lets silhouette edges win over their own faces.
SILHOUETTE_BIAS = 1e-4


@dataclass
class Frame:
    """One rendered frame.

    ``colour`` float64 (H, W, 3) linear RGB, unclamped (None when the
    renderer was made with ``linear=False``); ``image`` uint8
    (H, W, 3), row 0 at the bottom; ``visibility`` what each pixel shows
    (``tri`` indexes ``triangles``); :attr:`source` the scene triangle each
    pixel shows; ``timings`` seconds per step.
    """

    colour: np.ndarray | None
    image: np.ndarray
    visibility: Visibility
    triangles: WindowTriangles
    overlay: np.ndarray | None = None  # bool (H, W): pixels last written by a line or point
    hsr_input: WindowTriangles | None = None  # the batch given to hidden-surface removal
    timings: dict[str, float] = field(default_factory=dict)
    stats: dict[str, int] = field(default_factory=dict)

    @property
    def source(self) -> np.ndarray:
        """int64 (H, W): the scene triangle each pixel shows, -1 for the
        background, -2 where a line or point was drawn last."""
        if getattr(self, "_source", None) is None:
            tri = self.visibility.tri
            src = np.full(tri.shape, -1, np.int64)
            on = tri >= 0
            src[on] = self.triangles.source[tri[on]]
            if self.overlay is not None:
                src[self.overlay] = -2
            self._source = src
        return self._source


def to_image_reference(colour: np.ndarray) -> np.ndarray:
    """Linear RGB to 8 bits: clamp to [0, 1], scale by 255, round half to even."""
    return np.rint(np.clip(colour, 0.0, 1.0) * 255.0).astype(np.uint8)


def to_image(colour: np.ndarray) -> np.ndarray:
    """:func:`to_image_reference` in one parallel pass (Numba)."""
    from ._kernels import to_image as kernel

    colour = np.ascontiguousarray(colour, dtype=np.float64)
    out = np.empty(colour.shape, np.uint8)
    if colour.size:
        kernel(colour, out)
    return out


def shadow_points(matrix: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """(N, 3) points through a 4x4, possibly projective, matrix with the
    perspective division (the shadow projection of Angel & Shreiner 4.10).
    A point with w <= 0 (at or beyond the light) casts no shadow on the plane;
    it is an error naming it."""
    h = np.concatenate([positions, np.ones((positions.shape[0], 1))], axis=1) @ matrix.T
    if h.shape[0] and not np.all(h[:, 3] > 0):
        k = int(np.flatnonzero(~(h[:, 3] > 0))[0])
        raise InputError("shadows", f"vertex {k} of a shadow caster is not between the light and the plane")
    return h[:, :3] / h[:, 3:4]


def check_mesh(mesh, where: str = "mesh") -> None:
    """Refuse a mesh whose arrays disagree: positions not finite (V, 3),
    indices outside [0, V), per-vertex arrays of the wrong length."""
    pos = np.asarray(mesh.positions)
    if pos.ndim != 2 or pos.shape[1] != 3 or not np.all(np.isfinite(pos)):
        raise InputError(f"{where}.positions", f"must be finite (V, 3), got shape {pos.shape}")
    v = pos.shape[0]
    for name, width in (("triangles", 3), ("lines", 2), ("points", None)):
        idx = np.asarray(getattr(mesh, name))
        if idx.size == 0:
            continue
        if idx.dtype.kind not in "iu" or (width and (idx.ndim != 2 or idx.shape[1] != width)):
            raise InputError(f"{where}.{name}", f"must be integer indices of shape (N, {width or ''}), "
                             f"got {idx.dtype} {idx.shape}")
        if idx.min() < 0 or idx.max() >= v:
            raise InputError(f"{where}.{name}", f"indices must lie in [0, {v}), got {idx.min()}..{idx.max()}")
    for name, width in (("normals", 3), ("colours", 3), ("uv", 2)):
        a = getattr(mesh, name)
        if a is not None and np.asarray(a).shape != (v, width):
            raise InputError(f"{where}.{name}", f"must have shape ({v}, {width}), got {np.asarray(a).shape}")


def _freeze(*arrays) -> None:
    """Make the float64 (V, 3) ``arrays`` (None skipped) read-only where they
    own their data: the renderer reads mesh positions and normals frame
    after frame, and the vertex stage scans a read-only array for NaN and
    infinities only once (:func:`workbench.stages.vertex.is_frozen`).  A
    view is left as it is (freezing it would take freezing the array it
    views, which may hold other data of the caller's): it is scanned every
    frame."""
    for a in arrays:
        if (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 2 and a.shape[-1] == 3
                and a.base is None):
            a.flags.writeable = False


def _value_key(value):
    """A hashable, comparable snapshot of nested dicts, lists, tuples,
    arrays and scalars (arrays as their dtype, shape and bytes)."""
    if isinstance(value, dict):
        return tuple((k, _value_key(v)) for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return (type(value).__name__,) + tuple(_value_key(v) for v in value)
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, np.generic):
        return value.item()
    return value


def _unlit_colours(obj: Object) -> np.ndarray:
    """Per-vertex unlit colours: the mesh's colours or the material's
    diffuse + emissive."""
    m = obj.mesh
    if m.colours is not None and obj.material.use_vertex_colours:
        return np.asarray(m.colours, dtype=np.float64)
    c = np.asarray(obj.material.diffuse, dtype=np.float64) + np.asarray(obj.material.emissive, dtype=np.float64)
    return np.broadcast_to(c, (len(m.positions), 3))


def _vertex_normals(mesh) -> np.ndarray:
    if mesh.normals is not None:
        return np.asarray(mesh.normals, dtype=np.float64)
    from ..scene3d.meshes import vertex_normals

    return vertex_normals(mesh.positions, mesh.triangles)


@dataclass
class _Item:
    """One object (or shadow copy) to draw this frame."""

    obj: Object
    model: np.ndarray
    material: int
    constant: np.ndarray | None  # shadow colour, drawn unlit
    positions: np.ndarray | None = None  # object-space positions when not the mesh's (shadows)

    @property
    def points(self) -> np.ndarray:
        return self.obj.mesh.positions if self.positions is None else self.positions

    def vertex_colours(self) -> np.ndarray | None:
        """The colours that replace ambient and diffuse (colour material), if any."""
        m = self.obj.mesh
        if self.constant is None and m.colours is not None and self.obj.material.use_vertex_colours:
            return np.asarray(m.colours, dtype=np.float64)
        return None


def colour_materials(materials: Materials, index: np.ndarray, colours: np.ndarray) -> Materials:
    """One material per row: row n is ``materials[index[n]]`` with its ambient
    and diffuse replaced by ``colours[n]`` (glColorMaterial's
    GL_AMBIENT_AND_DIFFUSE)."""
    c = np.ascontiguousarray(colours, dtype=np.float64)
    return Materials(c, c, materials.specular[index], materials.emissive[index], materials.shininess[index])


def face_lighting(shade_impl, eye, tris, material: int, materials: Materials, lights: Lights, reflection: str,
                  vcol=None) -> np.ndarray:
    """Flat shading (Angel & Shreiner 5.5): the lighting equation once per
    triangle ``tris`` (T, 3) at its centroid of the eye positions ``eye``,
    with its face normal; a zero-area face (it covers nothing) gets +z.  With
    per-vertex colours ``vcol`` their centroid mean is the colour material."""
    e = eye[tris]
    fn = np.cross(e[:, 1] - e[:, 0], e[:, 2] - e[:, 0])
    fn[np.linalg.norm(fn, axis=1) == 0] = (0.0, 0.0, 1.0)
    nt = len(tris)
    mats, idx = materials, np.full(nt, material, np.int64)
    if vcol is not None:
        mats, idx = colour_materials(materials, idx, vcol[tris].mean(axis=1)), np.arange(nt)
    return shade_stage.light(shade_impl, e.mean(axis=1), fn / np.linalg.norm(fn, axis=1)[:, None],
                             idx, mats, lights, reflection)


def vertex_lighting(shade_impl, out, material: int, materials: Materials, lights: Lights, reflection: str,
                    vcol=None, index=None) -> np.ndarray:
    """Gouraud's per-vertex lighting (5.6) of a vertex-stage output ``out``
    (eye positions and normals), material ``material`` or, with ``vcol``,
    the vertex colours as colour material.  ``index``: the (V,) int64
    array full of ``material`` when the caller keeps one, else made here."""
    nv = len(out.eye)
    idx = np.full(nv, material, np.int64) if index is None else index
    mats = materials
    if vcol is not None:
        mats, idx = colour_materials(materials, idx, vcol), np.arange(nv)
    return shade_stage.light(shade_impl, out.eye, out.normals, idx, mats, lights, reflection)


def fragment_materials(materials: Materials, index: np.ndarray, colours: np.ndarray, use: np.ndarray):
    """Per-fragment materials: ``materials[index]`` with ambient and diffuse
    replaced by the interpolated ``colours`` where ``use`` (colour material);
    returns (materials, index into them)."""
    u = np.asarray(use)[:, None]
    m = Materials(np.where(u, colours, materials.ambient[index]), np.where(u, colours, materials.diffuse[index]),
                  materials.specular[index], materials.emissive[index], materials.shininess[index])
    return m, np.arange(index.size)


class Renderer:
    """Render ``scene`` through the chain resolved by :func:`plan`.

    The meshes' float64 (V, 3) positions and normals that own their data
    are made read-only: the scene's geometry is fixed once a renderer
    draws it (the vertex stage then validates each array once, not every
    frame; writing into one afterwards raises NumPy's ValueError; change a
    mesh by giving it new arrays).  Views are left writable and validated
    every frame.

    >>> from workbench.scene3d.model import Camera, Mesh, Object, Scene, Viewport
    >>> tri = Mesh(np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    >>> s = Scene(Camera(), Viewport(8, 8), [Object(tri)], cull="off")
    >>> f = Renderer(s).render()
    >>> int((f.source >= 0).sum())  # the NDC triangle (0,0) (1,0) (0,1) covers 6 of the 64 centres
    6
    """

    def __init__(self, scene: Scene, use: dict[str, str] | None = None, size: tuple[int, int] | None = None,
                 registry: Registry | None = None, linear: bool = True):
        #: Keep the float64 linear-RGB frame (Frame.colour), converted to 8 bits at the end; with
        #: False the 8-bit frame buffer is written directly and Frame.colour is None (faster).
        self.linear = bool(linear)
        self.registry = registry
        #: Order of the translucent pass (workbench.render3d.translucent.ORDERS).
        self.translucent_order = "back_to_front"
        self.plan: Plan = make_plan(scene, use, size, registry)
        self.plan.linear = self.linear or self.plan.post_passes
        self.impl = {s: v.implementation() for s, v in self.plan.variants.items()}
        self._normals: dict[int, np.ndarray] = {}
        for n, o in enumerate(scene.objects):
            check_mesh(o.mesh, f"objects[{n}] ({o.name})")
            _freeze(o.mesh.positions, o.mesh.normals)

    # -- per-frame geometry -------------------------------------------------------
    def _items(self, frame: int) -> list[_Item]:
        sc = self.plan.scene
        items = []
        for k, o in enumerate(sc.objects):
            model = np.asarray(o.model, dtype=np.float64)
            if sc.animation is not None and frame:
                centre = model[:3, :3] @ o.mesh.positions.mean(axis=0) + model[:3, 3] \
                    if len(o.mesh.positions) else np.zeros(3)
                model = rotate(sc.animation.degrees_per_frame * frame, sc.animation.axis, centre) @ model
            items.append(_Item(o, model, k, None))
        base = list(items)
        for s in sc.shadows:
            for it in base:
                if it.obj.casts_shadow:
                    # The shadow matrix is projective for a point light: apply it (with the division)
                    # to the caster's world positions; the shadow is drawn unlit with no model matrix.
                    world = shadow_points(np.asarray(s.matrix, dtype=np.float64) @ it.model, it.obj.mesh.positions)
                    items.append(_Item(it.obj, np.eye(4), it.material, np.asarray(s.colour, dtype=np.float64),
                                       world))
        return items

    def _constant(self, n: int, value, dtype) -> np.ndarray:
        """np.full(n, value, dtype), kept from frame to frame (the per-source
        arrays of an unchanged scene: 18 MB a frame for the 1M-triangle
        terrain).  Shared, hence read-only."""
        cache = self.__dict__.setdefault("_constants", {})
        key = (int(n), np.dtype(dtype).str, value.item() if isinstance(value, np.generic) else value)
        a = cache.get(key)
        if a is None:
            if len(cache) > 64:
                cache.clear()
            a = cache[key] = np.full(n, value, dtype)
            a.flags.writeable = False  # shared from frame to frame: nobody may write it
        return a

    def _normals_of(self, obj: Object) -> np.ndarray:
        key = id(obj.mesh)
        if key not in self._normals:
            self._normals[key] = _vertex_normals(obj.mesh)
            _freeze(self._normals[key])  # validated once by the vertex stage, then trusted
        return self._normals[key]

    def materials(self) -> Materials:
        """The scene's materials (one per object), validated; the same object
        while the materials' values stay the same (kept from frame to frame)."""
        items = [dict(ambient=o.material.ambient, diffuse=o.material.diffuse, specular=o.material.specular,
                      emissive=o.material.emissive, shininess=o.material.shininess)
                 for o in self.plan.scene.objects] or [{}]
        return self._kept("materials", _value_key(items), lambda: Materials.from_list(items))

    def lights(self) -> Lights:
        """The scene's lights in eye space, validated; the same object while
        the lights and the view stay the same (kept from frame to frame)."""
        sc = self.plan.scene
        items = [l.as_dict() for l in sc.lights]
        view = np.asarray(sc.camera.view, dtype=np.float64)
        return self._kept("lights", (_value_key(items), view.tobytes()),
                          lambda: Lights.from_list(items).transformed(view))

    def _kept(self, name: str, key, make):
        """``make()``, kept while ``key`` stays equal (an error is never
        kept); its arrays are made read-only, as it is shared."""
        kept = self.__dict__.setdefault("_kept_values", {})
        if name in kept and kept[name][0] == key:
            return kept[name][1]
        value = make()
        for a in vars(value).values():
            if isinstance(a, np.ndarray):
                a.flags.writeable = False
        kept[name] = (key, value)
        return value

    # -- the chain ----------------------------------------------------------------
    def render(self, frame: int = 0, exact_shading: bool = False) -> Frame:
        """Render frame ``frame`` (the animation's k-th step).  With
        ``exact_shading`` the shading is the reference's: per-fragment
        float64 lighting with the surface's exact normal where the mesh
        knows it (a sphere), else the interpolated one.

        Degenerate input: a scene with no objects, or none in view, gives
        the background; zero-area triangles and triangles wholly behind the
        eye cover nothing; an object without triangles draws only its lines
        and points.  A vertex whose clip coordinates overflow to infinity,
        a zero-length lit normal, or a shadow caster beyond its light is an
        :class:`~workbench.errors.InputError` naming it.  Cost: O(V + T + W H)
        per frame."""
        p, impl = self.plan, self.impl
        sc = p.scene
        t = {}
        clock = time.perf_counter
        t0 = clock()
        frequency = "fragment" if exact_shading and p.lit else p.frequency
        attributes = p.attributes if not exact_shading or not p.lit else [("eye", 3), ("normal", 3)] + [
            a for a in p.attributes if a[0] in ("colour", "uv")]
        k_attr = sum(w for _, w in attributes)
        materials, lights = self.materials(), self.lights()
        shade_impl = impl["shade"]
        if exact_shading:
            shade_impl = _ReferenceLighting()
        view, proj = sc.camera.view, sc.camera.projection

        chunks, src_const, src_colour, src_material, src_item, src_vcol = [], [], [], [], [], []
        items = self._items(frame)
        # clippers that say which triangles they copy unchanged (or reject) let those bypass them
        bypass = getattr(impl["tri_clip"], "bypass_planes", None)
        direct = [] if bypass is not None else None
        _BYPASS[:] = [] if bypass is None else [bypass(GuardBand.for_viewport(*p.viewport[2:]))]
        from .buffers import BufferPool

        pool = self.__dict__.setdefault("_pool", BufferPool())  # buffers reused from frame to frame
        _POOL[:] = [pool]
        tv = tl = tw = 0.0
        n_src = 0
        for n_item, it in enumerate(items):
            m = it.obj.mesh
            tris = np.asarray(m.triangles, dtype=np.int64)
            if it.obj.polygon_mode != "fill" or len(tris) == 0 or (p.translucent and is_translucent(it)):
                continue
            mv = view @ it.model
            need_n = frequency in ("vertex", "fragment") and it.constant is None
            vcol = it.vertex_colours() if p.lit else None
            nv = len(it.points)
            a = clock()
            out = vertex_stage.transform(impl["vertex"], it.points, mv, proj,
                                         self._normals_of(it.obj) if need_n else None)
            tv += clock() - a
            nt = len(tris)
            const = it.constant is not None or frequency == "primitive" or (
                frequency == "unlit" and "colour" not in dict(attributes))
            # one colour per triangle, read only where the source is constant: else a zero view, no 2 MB array
            colour = np.zeros((nt, 3)) if const else np.broadcast_to(_NO_COLOUR, (nt, 3))
            a = clock()
            if it.constant is not None:
                colour[:] = it.constant
            elif frequency == "primitive":
                colour = face_lighting(shade_impl, out.eye, tris, it.material, materials, lights, p.reflection, vcol)
            elif frequency == "unlit" and "colour" not in dict(attributes):
                colour[:] = _unlit_colours(it.obj)[0] if nv else 0.0
            vc = lit_vc = None
            if "colour" in dict(attributes):
                if it.constant is not None:
                    vc = np.broadcast_to(it.constant, (nv, 3))
                elif frequency == "vertex":
                    vc = lit_vc = vertex_lighting(shade_impl, out, it.material, materials, lights, p.reflection,
                                                  vcol, self._constant(nv, it.material, np.int64))
                else:
                    vc = _unlit_colours(it.obj)
            if k_attr == 3 and isinstance(lit_vc, np.ndarray) and lit_vc.dtype == np.float64 \
                    and lit_vc.shape == (nv, 3) and lit_vc.flags.c_contiguous:
                attrs = lit_vc  # the lit colours are the only attribute: this frame's own array, no copy
            else:
                names = dict(attributes)
                filled = {"colour"} if vc is not None else set()
                if "eye" in names:
                    filled |= {"eye", "normal"} if out.normals is not None else {"eye"}
                if "uv" in names and m.uv is not None and it.constant is None:
                    filled.add("uv")
                # every column written below: touched memory of the pool (2 MB a frame of fresh pages for
                # Phong's 41k-vertex icosphere otherwise), else zeros for the columns left unwritten
                attrs = pool.empty("vertex_attrs", (nv, k_attr)) if set(names) <= filled else np.zeros((nv, k_attr))
            if vc is not None and attrs is not lit_vc:
                attrs[:, _slice(attributes, "colour")] = vc
            if "eye" in dict(attributes):
                if out.normals is not None and _packable(attrs, out.eye, out.normals):
                    from ._kernels import pack_eye_normals, threads_for

                    with threads_for(nv):
                        pack_eye_normals(out.eye, out.normals, attrs, _slice(attributes, "eye").start,
                                         _slice(attributes, "normal").start)
                else:
                    attrs[:, _slice(attributes, "eye")] = out.eye
                    if out.normals is not None:
                        attrs[:, _slice(attributes, "normal")] = out.normals
            if "uv" in dict(attributes) and m.uv is not None and it.constant is None:
                attrs[:, _slice(attributes, "uv")] = m.uv
            tl += clock() - a
            a = clock()
            if direct is not None:  # the window pass checks the clip coordinates too (see _vertex_window)
                _vertex_window(out.clip, p)
                finite = _VERTEX_WINDOW[3] == 0
            else:
                finite = _all_finite(out.clip)
            if not finite:
                for cache in (_VERTEX_WINDOW, _CLASSES, _BYPASS, _POOL):
                    cache.clear()  # (module-level state of this frame)
                raise InputError("clip coordinates", f"objects: a vertex of {it.obj.name!r} has non-finite clip "
                                 "coordinates (a position or matrix entry too large)")
            kept = _early_cull(out.clip, tris, p, direct is None) if p.cull != "off" else None
            if direct is not None:
                chunks.append(_direct_split(out.clip, attrs, tris, kept, n_src, p, direct))
            elif kept is None:
                chunks.append(_assemble(out.clip, attrs, tris) + (n_src + np.arange(nt, dtype=np.int64),))
            else:
                chunks.append(_assemble(out.clip, attrs, tris[kept]) + (n_src + kept,))
            tw += clock() - a
            n_src += nt
            src_const.append(self._constant(nt, const, bool))
            src_colour.append(colour)
            src_material.append(self._constant(nt, it.material, np.int64))
            src_vcol.append(self._constant(nt, vcol is not None and frequency == "fragment", bool))
            src_item.append(self._constant(nt, n_item, np.int64))
        _VERTEX_WINDOW.clear(), _CLASSES.clear()  # the early cull's per-mesh caches
        t["vertex"] = tv
        t["lighting (per vertex / polygon)"] = tl
        t["window+early cull"] = tw  # the per-vertex window pass, the early cull and the direct split
        a = clock()
        if len(chunks) == 1:
            xyzw, attrs, source = chunks[0]
        elif chunks:
            xyzw, attrs, source = (np.concatenate([c[k] for c in chunks]) for k in range(3))
        else:
            xyzw, attrs, source = np.zeros((0, 3, 4)), np.zeros((0, 3, k_attr)), np.zeros(0, np.int64)
        src_const, src_colour, src_material, src_item, src_vcol = (  # one item: its arrays, no copies
            (c[0] if len(c) == 1 else np.concatenate(c)) if c else np.zeros((0,) + shape, dt)
            for c, shape, dt in ((src_const, (), bool), (src_colour, (3,), np.float64), (src_material, (), np.int64),
                                 (src_item, (), np.int64), (src_vcol, (), bool)))
        ct = ClipTriangles(xyzw, attrs, source)
        t["assembly"] = clock() - a

        a = clock()
        x0, y0, vw, vh = p.viewport
        clipped = clip3_stage.clip(impl["tri_clip"], ct, GuardBand.for_viewport(vw, vh))
        t["tri_clip"] = clock() - a
        a = clock()
        wt = to_window(clipped, p.viewport, p.cull)
        n_direct, n_rejected, setup = 0, 0, None
        _BYPASS.clear(), _POOL.clear()
        if direct:
            # an indexed batch (IndexedWindowTriangles) where the fused raster reads it at its vertices
            names = {n for n, _ in attributes}
            indexed = not (self.linear or exact_shading or p.post_passes or p.bumped) and \
                (names <= {"colour"} or (frequency == "fragment" and names <= {"eye", "normal"})) and \
                getattr(impl["raster"], "indexed_batches", False)
            wt, (n_direct, n_rejected), setup = _merge_direct(direct, wt, p, pool, indexed)
        t["divide+viewport+cull"] = clock() - a
        a = clock()
        fused = None  # raster, hsr and shading in one pass per tile when the chain allows (_fused_shading)
        if not (self.linear or exact_shading or p.post_passes):
            fused = _fused_shading(p, impl, wt, src_const, src_colour, src_material, src_vcol, materials, lights,
                                   setup, pool)
        if fused is not None:
            vis, shown, fused = fused
        elif p.depth is not None or not getattr(impl["hsr"], "needs_depth_buffer", True):
            vis, shown = hsr_stage.visible(impl["hsr"], wt, impl["raster"], p.scissor, p.width, p.height,
                                           p.depth)
        else:  # nothing can occlude: draw in order
            vis, shown = _painter(impl, wt, p)
        t["raster+hsr"] = clock() - a

        a = clock()
        any_const = bool(src_const.any())
        # linear: keep the float64 linear-RGB buffer (Frame.colour) and convert at the end; else
        # write the 8-bit frame buffer directly (the renderer's fast path, what `render` writes).
        linear = self.linear or exact_shading or p.post_passes
        background = np.asarray(sc.background, dtype=np.float64)
        # frame-sized outputs from the pool: memory touched before, never an array an earlier Frame still holds
        if linear:
            colour = pool.empty("colour", (p.height, p.width, 3))
            colour[:] = background
            target = colour.reshape(-1, 3)
            image = None
        else:
            colour = None
            image = fused if fused is not None else pool.empty("image", (p.height, p.width, 3), np.uint8)
            target = image.reshape(-1, 3)
        bg8 = to_image_reference(background.reshape(1, 1, 3))[0, 0]
        cs = _slice(attributes, "colour") if "colour" in dict(attributes) else None
        if fused is not None:
            image = fused  # written by the fused pass
        elif frequency in ("vertex", "unlit") and not src_const.all():
            # Interpolate straight from the visibility buffer.
            if linear:
                interp_stage.interpolate_visible(impl["interp"], vis, shown.inv_w, shown.attrs[:, :, cs], colour)
            else:
                interp_stage.interpolate_visible_image(impl["interp"], vis, shown.inv_w, shown.attrs[:, :, cs],
                                                       bg8, image)
        elif not linear:
            image[:] = bg8
        if fused is None and (any_const or frequency == "fragment"):
            from ._kernels import scatter_rows, scatter_rows_u8, split_renormalise, visible_pixels

            pix, tri, src, cpix, csrc = visible_pixels(vis.tri, np.ascontiguousarray(shown.source), src_const)
            if cpix.size:
                target[cpix] = src_colour[csrc] if linear else to_image_reference(src_colour[csrc][None])[0]
            if frequency == "fragment" and pix.size:
                attr = shown.attrs
                eye_n = interp_stage.interpolate_at(  # eye position and normal in one pass
                    impl["interp"], vis, pix, shown.inv_w,
                    attr[:, :, _slice(attributes, "eye").start:_slice(attributes, "normal").stop])
                pts, nrm = np.empty((pix.size, 3)), np.empty((pix.size, 3))
                split_renormalise(eye_n, pts, nrm)  # Phong shading renormalises (5.6.3)
                if exact_shading:
                    split_renormalise(np.concatenate([pts, self._exact_normals(pts, nrm, src_item[src], items)], 1),
                                      pts, nrm)
                if p.bumped:
                    self._bump(items, vis, shown, attributes, pix, src_item[src], nrm)
                mats, idx = materials, src_material[src]
                if src_vcol.any():  # colour material at the pixels of objects with vertex colours
                    vc = interp_stage.interpolate_at(impl["interp"], vis, pix, shown.inv_w,
                                                     attr[:, :, _slice(attributes, "colour")])
                    mats, idx = fragment_materials(materials, idx, vc, src_vcol[src])
                lit = np.ascontiguousarray(shade_stage.light(shade_impl, pts, nrm, idx, mats, lights, p.reflection))
                if p.environment:
                    self._reflect(frame, items, src_item[src], pts, nrm, lit)
                (scatter_rows if linear else scatter_rows_u8)(target, pix, lit)
        t["interp+shade"] = clock() - a

        if p.textured:
            a = clock()
            self._texture_pass(items, vis, shown, attributes, target, src_item)
            t["texture"] = clock() - a
        if p.translucent:
            a = clock()
            trans = [it for it in items if is_translucent(it)]
            if trans:
                draw_translucent(self, trans, vis, colour if linear else image, self.translucent_order)
            t["translucent"] = clock() - a

        a = clock()
        overlay = None
        if p.has_lines or p.has_points:
            overlay = np.zeros((p.height, p.width), bool)
            self._lines_and_points(items, vis, colour, overlay)
        if image is None:
            image = to_image(colour)
        t["lines+frame buffer"] = clock() - a
        t["total"] = clock() - t0
        return Frame(colour, image, vis, shown, overlay, wt, t,
                     dict(triangles=int(n_src), after_early_cull=int(ct.n) + n_direct + n_rejected,
                          clipped=int(clipped.n) + n_direct,
                          rasterized=int(wt.n)))

    def _bump(self, items, vis, shown, attributes, pix, item_ids, nrm) -> None:
        """Bump mapping (Angel & Shreiner 7.10; workbench.render3d.bump): the
        height map's gradient perturbs the normals of bump-mapped objects at
        their visible pixels, before lighting."""
        from .bump import bump_normals

        uvs = _slice(attributes, "uv")
        tri = vis.tri.reshape(-1)[pix]
        for k, it in enumerate(items):
            m = it.obj.material
            if it.constant is not None or m.bump is None:
                continue
            sel = np.flatnonzero(item_ids == k)
            if sel.size == 0:
                continue
            uv = interp_stage.interpolate_at(self.impl["interp"], vis, pix[sel], shown.inv_w, shown.attrs[:, :, uvs])
            nrm[sel] = bump_normals(nrm[sel], uv, shown.attrs[:, :, _slice(attributes, "eye")], shown.attrs[:, :, uvs],
                                    tri[sel], m.bump, m.bump_scale, m.texture_wrap, self.impl["texture"])

    def _reflect(self, frame, items, item_ids, pts, nrm, lit) -> None:
        """Environment mapping (7.8; workbench.render3d.envmap): mix the
        environment seen along the reflected view ray into the lit colour of
        reflective objects, (1 - k) lit + k env with k the reflectivity.  The
        map is rendered for this frame (six passes without the object)."""
        from .envmap import environment_colours, environment_map

        sc = self.plan.scene
        for k, it in enumerate(items[:len(sc.objects)]):
            m = it.obj.material
            if m.environment == "none" or m.reflectivity <= 0:
                continue
            sel = np.flatnonzero(item_ids == k)
            if sel.size == 0:
                continue
            env = environment_map(self, frame, k, sampler_impl=self.impl["texture"])
            e = environment_colours(env, m.environment, pts[sel], nrm[sel], sc.camera.view, self.impl["texture"])
            lit[sel] = (1.0 - m.reflectivity) * lit[sel] + m.reflectivity * e

    def _texture_pass(self, items, vis, shown, attributes, target, src_item) -> None:
        from .texturing import apply_textures, interpolation_form

        textured = [k for k, it in enumerate(items) if it.constant is None and it.obj.material.texture is not None]
        if textured:
            apply_textures(self.impl["texture"], interpolation_form(self.impl["interp"]), vis, shown,
                           _slice(attributes, "uv"), target, src_item, items, textured)

    def _exact_normals(self, pts, nrm, item_ids, items):
        """Replace interpolated normals by the exact ones of analytic
        surfaces (a sphere's normal at p is p - centre, in object space,
        carried to eye space by the normal matrix)."""
        view = self.plan.scene.camera.view
        nrm = nrm.copy()
        for k in np.unique(item_ids):
            it = items[int(k)]
            ex = it.obj.mesh.exact_normal
            if not ex or ex[0] != "sphere":
                continue
            sel = item_ids == k
            mv = view @ it.model
            inv = np.linalg.inv(mv)
            p_obj = pts[sel] @ inv[:3, :3].T + inv[:3, 3]
            n_obj = p_obj - np.asarray(ex[1], dtype=np.float64)
            nrm[sel] = n_obj @ vertex_stage.normal_matrix(mv).T
        return nrm

    # -- lines and points -------------------------------------------------------------
    def _lines_and_points(self, items, vis: Visibility, colour: np.ndarray, overlay: np.ndarray) -> None:
        p, impl = self.plan, self.impl
        sc = p.scene
        view, proj = sc.camera.view, sc.camera.projection
        seg0, seg1, seg_c = [], [], []
        pts, pts_c, pts_size = [], [], []
        for it in items:
            m = it.obj.mesh
            if not len(it.points):
                continue
            mv = view @ it.model
            out = vertex_stage.transform(impl["vertex"], it.points, mv, proj)
            vc = _unlit_colours(it.obj) if it.constant is None else np.broadcast_to(it.constant, (len(it.points), 3))
            edges = [np.asarray(m.lines, dtype=np.int64).reshape(-1, 2)]
            tris = np.asarray(m.triangles, dtype=np.int64).reshape(-1, 3)
            if it.obj.polygon_mode != "fill" and len(tris) and p.cull != "off":
                tris = tris[_facing(out.clip, tris, p.cull)]  # culling applies in every polygon mode
            if it.obj.polygon_mode == "line" and len(tris):
                e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
                edges.append(np.unique(np.sort(e, axis=1), axis=0))
            if sc.silhouette is not None and it.constant is None and it.obj.polygon_mode == "fill" and len(tris):
                from ..silhouette import silhouette_edges

                sil = silhouette_edges(out.eye, tris)
                if len(sil):
                    seg0.append(out.clip[sil[:, 0]])
                    seg1.append(out.clip[sil[:, 1]])
                    seg_c.append(np.broadcast_to(np.asarray(sc.silhouette, dtype=np.float64), (len(sil), 3)))
            e = np.concatenate(edges)
            if len(e):
                seg0.append(out.clip[e[:, 0]])
                seg1.append(out.clip[e[:, 1]])
                seg_c.append(vc[e[:, 0]])
            pidx = np.asarray(m.points, dtype=np.int64)
            if it.obj.polygon_mode == "point" and len(tris):
                pidx = np.union1d(pidx, tris.ravel())
            if len(pidx):
                pts.append(out.clip[pidx])
                pts_c.append(vc[pidx])
                pts_size.append(np.full(len(pidx), float(it.obj.point_size)))
        zbuf = vis.z if p.depth is not None else None
        code = p.depth.code if p.depth is not None else None
        if seg0:
            p0, p1, cs = np.concatenate(seg0), np.concatenate(seg1), np.concatenate(seg_c)
            res = clip_stage.clip_homogeneous(impl["clip"], p0, p1)
            acc = np.flatnonzero(res.accepted)
            if acc.size:
                w0 = _ndc_to_window(res.p0[acc], p.viewport)
                w1 = _ndc_to_window(res.p1[acc], p.viewport)
                segs = line_stage.Segments.from_window(w0[:, :2], w1[:, :2])
                fr = line_stage.rasterize(impl["line"], segs)
                # Window depth along the segment at the major-axis parameter of each pixel.
                d = np.abs(segs.i1 - segs.i0) >= np.abs(segs.j1 - segs.j0)
                k = fr.prim
                span = np.where(d[k], segs.i1[k] - segs.i0[k], segs.j1[k] - segs.j0[k]).astype(np.float64)
                step = np.where(d[k], fr.i - segs.i0[k], fr.j - segs.j0[k]).astype(np.float64)
                tt = np.divide(step, span, out=np.zeros_like(step), where=span != 0)
                z = w0[k, 2] + tt * (w1[k, 2] - w0[k, 2]) - SILHOUETTE_BIAS
                _write(fr.i, fr.j, z, cs[acc][k], p, zbuf, code, colour, overlay)
        if pts:
            cp, cc, cs = np.concatenate(pts), np.concatenate(pts_c), np.concatenate(pts_size)
            x, y, z, w = cp.T
            inside = (w > 0) & (np.abs(x) <= w) & (np.abs(y) <= w) & (np.abs(z) <= w)
            win = _ndc_to_window(cp[inside], p.viewport)
            cc, cs = cc[inside], cs[inside]
            ii, jj, zz, col = [], [], [], []
            for s in np.unique(cs):
                sel = cs == s
                # Square of side s centred on the point: centres in [x - s/2, x + s/2).
                lo = np.ceil(win[sel, :2] - s / 2 - 0.5).astype(np.int64)
                n = int(np.ceil(s))
                for dj in range(n + 1):
                    for di in range(n + 1):
                        ci = lo[:, 0] + di
                        cj = lo[:, 1] + dj
                        ok = ((ci + 0.5 >= win[sel, 0] - s / 2) & (ci + 0.5 < win[sel, 0] + s / 2)
                              & (cj + 0.5 >= win[sel, 1] - s / 2) & (cj + 0.5 < win[sel, 1] + s / 2))
                        ii.append(ci[ok]), jj.append(cj[ok]), zz.append(win[sel, 2][ok]), col.append(cc[sel][ok])
            if ii:
                _write(np.concatenate(ii), np.concatenate(jj), np.concatenate(zz), np.concatenate(col), p, zbuf,
                       code, colour, overlay)


def _facing(clip: np.ndarray, tris: np.ndarray, mode: str) -> np.ndarray:
    """Which triangles survive culling ``mode`` by their orientation after
    division (counter-clockwise = front, as :func:`workbench.stages.raster.cull`,
    here in NDC without snapping: a polygon in line or point mode is not
    rasterized as a triangle).  A triangle with a vertex at w <= 0 is kept."""
    c = clip[tris]
    w = c[:, :, 3]
    ok = np.all(w > 0, axis=1)
    xy = np.divide(c[:, :, :2], w[:, :, None], out=np.zeros_like(c[:, :, :2]), where=w[:, :, None] > 0)
    a2 = ((xy[:, 1, 0] - xy[:, 0, 0]) * (xy[:, 2, 1] - xy[:, 0, 1])
          - (xy[:, 1, 1] - xy[:, 0, 1]) * (xy[:, 2, 0] - xy[:, 0, 0]))
    keep = a2 > 0 if mode == "back" else a2 < 0
    return keep | ~ok


def _write(i, j, z, c, p: Plan, zbuf, code, colour, overlay) -> None:
    """Write fragments in order: scissored, depth-tested against ``zbuf``
    (quantised, less) and written into it when there is one, else the last
    write wins.  Vectorised: the sequential less-test keeps, per pixel, the
    first fragment of least depth among those nearer than the buffer."""
    sc = p.scissor
    ok = (i >= sc.x0) & (i < sc.x1) & (j >= sc.y0) & (j < sc.y1) & (z >= 0) & (z <= 1)
    i, j, z, c = i[ok], j[ok], z[ok], c[ok]
    if i.size == 0:
        return
    pix = j * p.width + i
    if zbuf is None:
        k = line_stage.last_writes(pix)
    else:
        zq = quantize_depth(z, code)
        cand = np.flatnonzero(zq < zbuf.ravel()[pix])
        order = cand[np.lexsort((cand, zq[cand], pix[cand]))]
        first = np.ones(order.size, bool)
        first[1:] = pix[order][1:] != pix[order][:-1]
        k = order[first]
        zbuf.ravel()[pix[k]] = zq[k]
    colour.reshape(-1, 3)[pix[k]] = c[k]
    overlay.ravel()[pix[k]] = True


def _packable(attrs: np.ndarray, *columns: np.ndarray) -> bool:
    """Whether :func:`workbench.render3d._kernels.pack_eye_normals` may write
    ``columns`` into ``attrs``: C-contiguous float64, (V, K) and (V, 3) each."""
    return all(isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 2 and a.flags.c_contiguous
               for a in (attrs,) + columns) and all(c.shape == (attrs.shape[0], 3) for c in columns)


def _all_finite(a: np.ndarray) -> bool:
    """Whether every entry of ``a`` is finite (one pass, no temporary)."""
    from ._kernels import all_finite

    return bool(all_finite(np.ascontiguousarray(a, dtype=np.float64).reshape(-1).view(np.int64)))


def _vertex_window(clip: np.ndarray, p: Plan):
    """Per-vertex window coordinates, snapped (x, y) and the clipper's
    outcodes (:func:`workbench.render3d._kernels.vertex_window`, with the
    planes in :data:`_BYPASS`), computed once per clip array (the last one
    is remembered, by identity, with the number of vertices whose clip
    coordinates are not all finite: :data:`_VERTEX_WINDOW`)."""
    from ..stages.raster import SUBPIXEL_SCALE
    from ._kernels import threads_for, vertex_window, vertex_window6

    if _VERTEX_WINDOW and _VERTEX_WINDOW[0] is clip and _VERTEX_WINDOW[1] == p.viewport:
        return _VERTEX_WINDOW[2]
    v = clip.shape[0]
    pool = _POOL[0] if _POOL else None
    if pool is None:
        win, snap = np.empty((v, 4)), np.empty((v, 2), np.int64)
        rcode, ccode = np.empty(v, np.uint8), np.empty(v, np.uint8)
    else:  # one set per frame (several meshes: the later ones fresh)
        win, snap = pool.empty("win", (v, 4)), pool.empty("snap", (v, 2), np.int64)
        rcode, ccode = pool.empty("rcode", v, np.uint8), pool.empty("ccode", v, np.uint8)
    planes = _BYPASS[0] if _BYPASS else _FRUSTUM
    bad = 0
    if v:
        x0, y0, vw, vh = (float(q) for q in p.viewport)
        kernel = vertex_window6 if planes[0].shape[0] <= 6 and planes[3].shape[0] <= 6 else vertex_window
        with threads_for(v):
            bad = kernel(np.ascontiguousarray(clip), x0, y0, vw / 2.0, vh / 2.0, float(SUBPIXEL_SCALE),
                         2.0 ** -1022, *planes[:6], win, snap, rcode, ccode)
    _VERTEX_WINDOW[:] = [clip, p.viewport, (win, snap, rcode, ccode, planes[6]), int(bad)]
    return _VERTEX_WINDOW[2]


_VERTEX_WINDOW: list = []  # (clip, viewport, result, non-finite vertices) of the last _vertex_window call
_NO_COLOUR = np.zeros(3)  # the per-triangle colour of a source that is not constant (never read)
#: The clip volume's planes scale w + sign x_axis >= 0 (near, far, left, right, bottom, top) as clip and
#: reject planes: the trivial tests every clipper shares (a triangle inside is copied unchanged).
_AXIS, _SIGN = np.array([2, 2, 0, 0, 1, 1], np.int64), np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
_FRUSTUM = (_AXIS, _SIGN, np.ones(6), _AXIS, _SIGN, np.ones(6), True)
#: The current clipper's bypass_planes (set by Renderer.render for the frame), else empty.
_BYPASS: list = []
#: The renderer's BufferPool while Renderer.render assembles a frame, else empty.
_POOL: list = []


def _early_cull(clip: np.ndarray, tris: np.ndarray, p: Plan, indices: bool = True) -> np.ndarray:
    """Indices of the triangles to keep after the early cull (exactly the
    later cull's decision for triangles the clipper copies unchanged):
    class 0 of :func:`workbench.render3d._kernels.classify`, whose classes
    the direct path (:func:`_direct_split`) then reuses.  ``indices``
    False (the direct path, which reads the classes instead): the marker
    :data:`_CLASSIFIED` rather than the indices (a pass over a 1M-triangle
    mesh's classes saved)."""
    from ._kernels import classify, threads_for

    n = tris.shape[0]
    cls = np.empty(n, np.int8)
    if n:
        _, snap, rcode, ccode, same = _vertex_window(clip, p)
        with threads_for(n):
            classify(np.ascontiguousarray(clip), np.ascontiguousarray(tris), np.empty(0, np.int64), snap, rcode,
                     ccode, same, {"off": 0, "back": 1, "front": 2}[p.cull], cls)
    _CLASSES[:] = [tris, clip, cls]
    return np.flatnonzero(cls != 0) if indices else _CLASSIFIED


_CLASSES: list = []  # (tris, clip, classes) of the last _early_cull call
_CLASSIFIED = np.zeros(0, np.int64)  # _early_cull's answer for the direct path: see _CLASSES


def _direct_split(clip, attrs, tris, kept, n_src: int, p: Plan, direct: list):
    """The direct path (for clippers with ``bypass_planes``): of the
    triangles ``tris[kept]`` (all when ``kept`` is None) those the clipper
    would copy unchanged are culled now or kept for :func:`_merge_direct`,
    which writes their window coordinates straight from the per-vertex
    arrays (no (T, 3, 4) copy, no clipper pass); those it would reject are
    dropped; the rest are assembled for the clipper.  Appends the record to
    ``direct``; returns the clipper's chunk."""
    from ._kernels import classify

    win, snap, rcode, ccode, same = _vertex_window(clip, p)
    early = bool(_CLASSES) and _CLASSES[0] is tris and _CLASSES[1] is clip and kept is not None  # by _early_cull
    if kept is _CLASSIFIED and not early:  # (never: _early_cull ran just before) the indices after all
        kept = _early_cull(clip, tris, p)
        win, snap, rcode, ccode, same = _vertex_window(clip, p)
        early = True
    clip, tris = np.ascontiguousarray(clip), np.ascontiguousarray(tris)
    ids = np.empty(0, np.int64) if kept is None or early else np.ascontiguousarray(kept, dtype=np.int64)
    if early:
        cls = _CLASSES[2]  # over every triangle; class 0: removed by the early cull
    else:
        cls = np.empty(tris.shape[0] if kept is None else ids.size, np.int8)
        if cls.size:
            classify(clip, tris, ids, snap, rcode, ccode, same, {"off": 0, "back": 1, "front": 2}[p.cull], cls)
    _VERTEX_WINDOW.clear()
    _CLASSES.clear()
    need = np.flatnonzero(cls == 2)
    if ids.size:
        need = ids[need]
    direct.append(((win, snap), np.ascontiguousarray(attrs), tris, ids, cls, n_src, early))
    return _assemble(clip, attrs, tris[need]) + (n_src + need,)


def _merge_direct(direct: list, clipped: WindowTriangles, p: Plan, pool,
                  indexed: bool = False) -> tuple[WindowTriangles, int]:
    """The batch the full path gives: the direct triangles of
    :func:`_direct_split` and the clipped, windowed, culled ones merged in
    source order, in arrays of ``pool`` (a :class:`._kernels.BufferPool`).
    Returns it, the numbers of triangles that bypassed the clipper (culled
    later or not) and that it would have rejected, and the rasterizer's setup of the batch (snapped vertices,
    boxes, 1 / 2A: the ``setup`` of ``resolve_image``).  With ``indexed``, one
    mesh and nothing clipped, the batch is an :class:`IndexedWindowTriangles`
    (vertex ids; its setup without 1 / 2A, None)."""
    from ._kernels import fill_direct, fill_indexed, merge_positions, scatter_window, threads_for

    dst = pool.empty("dst", sum(d[4].size for d in direct), np.int64)
    cdst = pool.empty("cdst", clipped.n, np.int64)
    csrc = np.ascontiguousarray(clipped.source, dtype=np.int64)
    m, kc, o = 0, 0, 0
    n_inside = n_rejected = 0
    for n, d in enumerate(direct):  # one pass per chunk, in source order
        counts = np.zeros(4, np.int64)
        m, kc = merge_positions(d[4], d[3], d[5], csrc, dst[o:o + d[4].size], cdst, m, kc, n == len(direct) - 1,
                                counts)
        o += d[4].size
        # past the clipper without it: class 1, and class 0 where it was culled after the early cull
        n_inside += int(counts[1]) + (0 if d[6] else int(counts[0]))
        n_rejected += int(counts[3])  # given to the clipper before, and dropped by it
    sc = (p.scissor.x0, p.scissor.y0, p.scissor.x1, p.scissor.y1)
    if indexed and len(direct) == 1 and clipped.n == 0 and direct[0][0][0].shape[0] < 2 ** 31:
        (win, snap), attrs, tris, ids, c, n_src, _ = direct[0]
        vid, source = pool.empty("vid", (m, 3), np.int32), pool.empty("source", m, np.int64)
        setup = (pool.empty("S", (m, 6), np.int32), pool.empty("box", (m, 4), np.int32), None)
        if c.size:
            with threads_for(c.size):
                fill_indexed(snap, tris, ids, c, dst[:c.size], n_src, vid, source, *sc, *setup[:2])
        return IndexedWindowTriangles(win, attrs, vid, source), (n_inside, n_rejected), setup
    k = clipped.attrs.shape[2]
    out = WindowTriangles(pool.empty("xy", (m, 3, 2)), pool.empty("z", (m, 3)), pool.empty("inv_w", (m, 3)),
                          pool.empty("source", m, np.int64), pool.empty("attrs", (m, 3, k)))
    setup = (pool.empty("S", (m, 6), np.int32), pool.empty("box", (m, 4), np.int32), pool.empty("rs", m))
    o = 0
    for (win, snap), attrs, tris, ids, c, n_src, _ in direct:
        if c.size:
            with threads_for(c.size):
                fill_direct(win, snap, attrs, tris, ids, c, dst[o:o + c.size], n_src, out.xy, out.z, out.inv_w,
                            out.source, out.attrs, *sc, *setup)
        o += c.size
    if clipped.n:
        with threads_for(clipped.n):
            scatter_window(cdst, np.ascontiguousarray(clipped.xy), np.ascontiguousarray(clipped.z),
                           np.ascontiguousarray(clipped.inv_w), np.ascontiguousarray(clipped.source),
                           np.ascontiguousarray(clipped.attrs), out.xy, out.z, out.inv_w, out.source, out.attrs,
                           *sc, *setup)
    return out, (n_inside, n_rejected), setup


class IndexedWindowTriangles(WindowTriangles):
    """A :class:`WindowTriangles` batch held as vertex ids into per-vertex
    arrays (what :func:`_merge_direct` makes for one mesh none of whose
    triangles was clipped): ``vertex_ids`` int32 (M, 3), ``vertex_window``
    (V, 4) window x, y, z, 1/w, ``vertex_attrs`` (V, K), and ``source``
    (M,).  The fused rasterizer reads it at the vertices (``raster``
    variants with ``indexed_batches``); the gathered ``xy``, ``z``,
    ``inv_w`` and ``attrs`` arrays are made on first use
    (:func:`workbench.render3d._kernels.gather_indexed`), with the values
    the gathered batch of :func:`_merge_direct` holds, so any other reader
    sees the same batch.  For the 1M-triangle terrain it writes 52 bytes a
    triangle instead of 224."""

    def __init__(self, win: np.ndarray, attrs: np.ndarray, vid: np.ndarray, source: np.ndarray):
        for name, value in (("vertex_window", win), ("vertex_attrs", attrs), ("vertex_ids", vid),
                            ("source", source)):
            object.__setattr__(self, name, value)  # (a frozen dataclass)

    def __getattr__(self, name):  # only for attributes not set: the gathered arrays
        if name not in ("xy", "z", "inv_w", "attrs"):
            raise AttributeError(name)
        from ._kernels import gather_indexed

        m, k = self.vertex_ids.shape[0], self.vertex_attrs.shape[1]
        xy, z, inv_w, attrs = np.empty((m, 3, 2)), np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3, k))
        if m:
            gather_indexed(self.vertex_window, self.vertex_attrs, self.vertex_ids, xy, z, inv_w, attrs)
        for key, value in (("xy", xy), ("z", z), ("inv_w", inv_w), ("attrs", attrs)):
            object.__setattr__(self, key, value)
        return object.__getattribute__(self, name)

    @property
    def n(self) -> int:
        return int(self.vertex_ids.shape[0])

    @property
    def n_attrs(self) -> int:
        return int(self.vertex_attrs.shape[1])


def _assemble(clip, attrs, tris):
    """(T, 3, 4) clip coordinates and (T, 3, K) attributes of indexed triangles."""
    from ._kernels import assemble

    t = tris.shape[0]
    xyzw, at = np.empty((t, 3, 4)), np.empty((t, 3, attrs.shape[1]))
    if t:
        assemble(np.ascontiguousarray(clip), np.ascontiguousarray(attrs), np.ascontiguousarray(tris), xyzw, at)
    return xyzw, at


def _slice(attributes, name) -> slice:
    k = 0
    for n, w in attributes:
        if n == name:
            return slice(k, k + w)
        k += w
    raise KeyError(name)


def _ndc_to_window(clip: np.ndarray, viewport) -> np.ndarray:
    """Perspective division and the viewport transform of (N, 4) clip
    points: (x, y, z) window with z = (z_ndc + 1) / 2."""
    x0, y0, vw, vh = viewport
    w = clip[:, 3]
    out = np.empty((clip.shape[0], 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        out[:, 0] = x0 + (clip[:, 0] / w + 1.0) * (vw / 2.0)
        out[:, 1] = y0 + (clip[:, 1] / w + 1.0) * (vh / 2.0)
        out[:, 2] = (clip[:, 2] / w + 1.0) / 2.0
    return out


def to_window(tris: ClipTriangles, viewport, cull_mode: str = "off") -> WindowTriangles:
    """Perspective division and viewport transform of clipped triangles
    (OpenGL 4.6 13.8): x_w = x0 + (x/w + 1) vw / 2, likewise y, z_w =
    (z/w + 1) / 2; inv_w = 1 / w; then culling by window-space orientation
    (:func:`workbench.stages.raster.cull`, computed in the same pass).
    Vertices with w <= 0 cannot reach here (clipping removed them); if one
    does, it is an error naming the clipper."""
    from ..stages.raster import CULL_MODES, SUBPIXEL_SCALE
    from ._kernels import compact, window_orientation

    if cull_mode not in CULL_MODES:
        raise InputError("cull", f"unknown mode {cull_mode!r}; choose one of {', '.join(CULL_MODES)}")
    w = tris.xyzw[:, :, 3]
    if w.size and not np.all(w > 0):
        raise InputError("tri_clip output", "a clipped vertex has w <= 0: the clipper let it through")
    m = tris.n
    xy, z, inv_w = np.empty((m, 3, 2)), np.empty((m, 3)), np.empty((m, 3))
    sign = np.zeros(m, np.int8)
    if m:
        x0, y0, vw, vh = (float(v) for v in viewport)
        window_orientation(np.ascontiguousarray(tris.xyzw), x0, y0, vw / 2.0, vh / 2.0, float(SUBPIXEL_SCALE),
                           xy, z, inv_w, sign)
    if cull_mode == "off":
        return WindowTriangles(xy, z, inv_w, tris.source, tris.attrs)
    index = np.flatnonzero(sign > 0 if cull_mode == "back" else sign < 0)
    n, k = index.size, tris.attrs.shape[2]
    out = WindowTriangles(np.empty((n, 3, 2)), np.empty((n, 3)), np.empty((n, 3)), np.empty(n, np.int64),
                          np.empty((n, 3, k)))
    if n:
        compact(index, xy, z, inv_w, np.ascontiguousarray(tris.source), np.ascontiguousarray(tris.attrs),
                out.xy, out.z, out.inv_w, out.source, out.attrs)
    return out


def _fused_shading(p: Plan, impl, wt: WindowTriangles, src_const, src_colour, src_material, src_vcol,
                   materials: Materials, lights: Lights, setup=None, pool=None):
    """Rasterization, hidden-surface removal and the 8-bit frame buffer's
    write in one pass per tile, when the chain offers it: the raster
    variant's optional ``resolve_image`` (through the hsr variant's optional
    ``visible_image`` with a depth buffer), an interpolation variant with
    ``fused_perspective`` and, for per-fragment shading, a shade variant with
    ``lighting_arrays`` (no colour material, no bump maps); ``setup``: the
    rasterizer's setup of ``wt`` when :func:`_merge_direct` made it; ``pool``: the
    renderer's ``BufferPool`` the image is taken from (else a fresh array).  Returns (vis,
    shown, image) with the bytes of the unfused path, or None when the chain
    has no fused path."""
    names = {n for n, _ in p.attributes}
    persp = getattr(impl["interp"], "fused_perspective", None)
    if persp is None or not names <= {"colour", "eye", "normal"} or p.bumped:
        return None
    colour8 = to_image_reference(src_colour) if src_const.any() else np.zeros((1, 3), np.uint8)  # read where const
    kw = dict(perspective=persp, source_const=src_const, source_colour8=colour8,
              source_material=src_material, setup=setup,
              background=to_image_reference(np.asarray(p.scene.background, dtype=np.float64).reshape(1, 3))[0])
    if p.frequency == "fragment":
        arrays = getattr(impl["shade"], "lighting_arrays", None)
        if arrays is None or src_vcol.any():
            return None
        kw.update(eye_at=_slice(p.attributes, "eye").start, normal_at=_slice(p.attributes, "normal").start,
                  lighting=arrays(materials, lights, p.reflection))
    elif "colour" in names:
        kw.update(colour_at=_slice(p.attributes, "colour").start)
    elif not src_const.all():
        return None
    # (a fresh 3 MB image each frame cost about 1.2 ms of page faults on the 1024^2 icosphere: malloc
    # returns the heap's top to the system when the previous frame's image is freed)
    shape = (p.height, p.width, 3)
    image = np.empty(shape, np.uint8) if pool is None else pool.empty("image", shape, np.uint8)
    if p.depth is not None:
        fast = getattr(impl["hsr"], "visible_image", None)
        out = fast(wt, impl["raster"], p.scissor, p.width, p.height, p.depth, image, kw) if fast else None
        return None if out is None else out + (image,)
    if not getattr(impl["hsr"], "needs_depth_buffer", True) or getattr(impl["raster"], "resolve_image", None) is None:
        return None
    return impl["raster"].resolve_image(wt, p.scissor, p.width, p.height, None, image, **kw), wt, image


def _painter(impl, wt: WindowTriangles, p: Plan):
    """No depth buffer: draw in order, the last write wins."""
    from ..stages.raster import resolve

    return resolve(impl["raster"], wt, p.scissor, p.width, p.height, None), wt


class _ReferenceLighting:
    """The readable float64 lighting equation, as a shade implementation."""

    frequency = "fragment"

    def light(self, points, normals, material, materials, lights, reflection):
        return shade_stage.lighting(points, normals, material, materials, lights, reflection)
