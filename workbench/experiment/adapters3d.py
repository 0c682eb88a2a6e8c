"""Adapters of the 3D stages for the experiment runner (the protocol of
:mod:`workbench.experiment.adapters`): ``tri_clip``, ``raster``, ``hsr``
and ``shade``.

* ``tri_clip`` on ``crossing`` (random clip-space triangles, half of them
  straddling a plane; size = triangles) and ``icosphere`` (the benchmark
  sphere; size = triangles, rounded to 20 * 4**s), against the exact
  rational clip; primary error: accept/reject disagreements per triangle
  plus the largest relative error of a visible area.
* ``raster`` on ``random_window_triangles`` (size = triangles in a 256
  canvas) and ``icosphere_window`` (the sphere at 256 x 256); ``rasterize``
  timed; primary error: the fraction of pixels covered differently from
  the exact crossing rule.
* ``hsr`` on ``overlapping`` (size = triangles in 512 x 512, random depths
  and tilts); ``visible`` timed with the default raster variant; primary
  error: the fraction of pixels showing the wrong primitive (exact
  visibility of the scored subset).
* ``shade`` on ``lit_sphere`` (size = frame side): the whole pipeline renders
  a lit sphere with the variant as its shade stage, so flat, Gouraud and
  Phong show their frequency; primary error: RMSE in linear RGB against the
  exact per-fragment reference.

Degenerate input: size 0 gives an empty batch (``lit_sphere`` needs at
least 8).  Complexity: generation O(size); scoring bounded by the limit.
"""

from __future__ import annotations

import functools

import numpy as np

from ..errors import InputError
from .adapters import CANVAS, Adapter, Workload, _colours, _exact

HSR_CANVAS = 512
#: The raster stage's frame (its exact scorer decides every centre of every box exactly, in Python).
RASTER_CANVAS = 256


def _clip_crossing(n, seed=0):
    from ..workloads3d import crossing_clip_triangles

    return {"tris": crossing_clip_triangles(int(n), seed)}


def _subdivisions(n: int) -> int:
    s = 0
    while 20 * 4 ** (s + 1) <= n:
        s += 1
    return s


def _clip_icosphere(n, seed=0):
    from ..workloads3d import icosphere_clip

    return {"tris": icosphere_clip(_subdivisions(int(n))) if n else _clip_crossing(0)["tris"]}


class TriClipAdapter(Adapter):
    """``tri_clip``: ``clip(triangles, guard)`` with the guard band of a 1024 viewport."""

    stage = "tri_clip"
    workloads = {
        "crossing": Workload("crossing", _clip_crossing, {}, "random clip-space triangles, about half crossing "
                             "a plane (near plane and w = 0 included)"),
        "icosphere": Workload("icosphere", _clip_icosphere, {}, "the benchmark sphere in clip space (size rounded "
                              "down to 20 * 4**s triangles)"),
    }

    def run(self, impl, inputs):
        from ..stages.tri_clip import GuardBand, clip

        return clip(impl, inputs["tris"], GuardBand.for_viewport(CANVAS, CANVAS))

    def check(self, result, inputs):
        from ..stages.tri_clip import ClipTriangles

        if not isinstance(result, ClipTriangles):
            raise InputError("result", f"must be ClipTriangles, got {type(result).__name__}")
        if result.xyzw.shape != (result.n, 3, 4) or result.source.shape != (result.n,):
            raise InputError("result", f"malformed batch: xyzw {result.xyzw.shape}, source {result.source.shape}")
        if result.n and np.any(np.diff(result.source) < 0):
            raise InputError("result", "pieces are not in input order")

    def score(self, variant, inputs, limit):
        tris = inputs["tris"]
        k = min(limit, tris.n)
        err = _exact(self.stage, variant, tris.take(slice(0, k)))
        return err, "all" if k == tris.n else f"first {k} of {tris.n} triangles"

    def primary(self, error):
        return error["accept_disagreements"] / max(error["triangles"], 1) + float(error["max_area_rel_error"] or 0.0)

    def work(self, inputs):
        return {"primitives": int(inputs["tris"].n), "pixels": None}


def _window_random(n, seed=0, radius=12.0):
    from ..workloads3d import overlapping_window_triangles

    return {"tris": overlapping_window_triangles(int(n), seed, RASTER_CANVAS, radius)}


def _window_icosphere(n, seed=0):
    from ..workloads3d import icosphere_window

    tris = icosphere_window(_subdivisions(int(n)), RASTER_CANVAS) if n else _window_random(0)["tris"]
    return {"tris": tris}


def _area_sum(tris) -> int:
    if tris.n == 0:
        return 0
    a, b, c = tris.xy[:, 0], tris.xy[:, 1], tris.xy[:, 2]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    return int(round(float(np.abs(cross).sum()) / 2))


class RasterAdapter(Adapter):
    """``raster``: ``rasterize(triangles, scissor)`` in a 256 x 256 frame."""

    stage = "raster"
    workloads = {
        "random_window_triangles": Workload("random_window_triangles", _window_random, {"radius": 12.0},
                                            "random triangles of about 12 px at random depths, 256 canvas"),
        "icosphere_window": Workload("icosphere_window", _window_icosphere, {},
                                     "the benchmark sphere in window space (size rounded down to 20 * 4**s)"),
    }

    @staticmethod
    def _scissor():
        from ..stages.raster import Scissor

        return Scissor.full(RASTER_CANVAS, RASTER_CANVAS)

    def run(self, impl, inputs):
        from ..stages.raster import rasterize

        return rasterize(impl, inputs["tris"], self._scissor())

    def check(self, result, inputs):
        from ..stages.raster import Fragments3D

        if not isinstance(result, Fragments3D):
            raise InputError("result", f"must be Fragments3D, got {type(result).__name__}")
        try:
            result.check(inputs["tris"], self._scissor())
        except AssertionError as exc:
            raise InputError("result", str(exc)) from None

    def score(self, variant, inputs, limit):
        tris = inputs["tris"]
        k = min(limit, tris.n)
        err = _exact(self.stage, variant, tris.take(slice(0, k)), self._scissor())
        return err, "all" if k == tris.n else f"first {k} of {tris.n} triangles"

    def primary(self, error):
        return error["error_fraction"]

    def work(self, inputs):
        return {"primitives": int(inputs["tris"].n), "pixels": _area_sum(inputs["tris"])}

    def image(self, result, inputs):
        fb = np.zeros((RASTER_CANVAS, RASTER_CANVAS, 3), np.uint8)
        if result.n:
            fb[result.j, result.i] = _colours(inputs["tris"].n, inputs["seed"])[result.tri]
        return fb


def _overlapping(n, seed=0, radius=24.0):
    from ..workloads3d import overlapping_window_triangles

    return {"tris": overlapping_window_triangles(int(n), seed, HSR_CANVAS, radius)}


@functools.lru_cache(maxsize=1)
def _default_raster():
    from ..registry import get_registry

    return get_registry().default("raster").implementation()


class HsrAdapter(Adapter):
    """``hsr``: ``visible(triangles, raster, ...)`` in 512 x 512 with the default raster variant."""

    stage = "hsr"
    workloads = {"overlapping": Workload("overlapping", _overlapping, {"radius": 24.0},
                                         "random tilted triangles of about 24 px at random depths, 512 canvas: "
                                         "heavy overlap and interpenetration")}

    def run(self, impl, inputs):
        from ..stages.hsr import visible
        from ..stages.raster import DepthTest, Scissor

        return visible(impl, inputs["tris"], _default_raster(), Scissor.full(HSR_CANVAS, HSR_CANVAS),
                       HSR_CANVAS, HSR_CANVAS, DepthTest())

    def check(self, result, inputs):
        from ..stages.raster import Visibility, WindowTriangles

        vis, shown = result
        if not isinstance(vis, Visibility) or not isinstance(shown, WindowTriangles):
            raise InputError("result", "must be (Visibility, WindowTriangles)")
        if vis.tri.shape != (HSR_CANVAS, HSR_CANVAS) or (vis.tri.max() if vis.tri.size else -1) >= shown.n:
            raise InputError("result", "visibility indexes outside the returned batch")

    def score(self, variant, inputs, limit):
        tris = inputs["tris"]
        k = min(limit, tris.n)
        err = _exact(self.stage, variant, tris.take(slice(0, k)), HSR_CANVAS, HSR_CANVAS, None, _default_raster())
        return err, "all" if k == tris.n else f"the scene of the first {k} of {tris.n} triangles"

    def primary(self, error):
        return error["wrong_fraction"]

    def work(self, inputs):
        return {"primitives": int(inputs["tris"].n), "pixels": _area_sum(inputs["tris"])}

    def image(self, result, inputs):
        vis, shown = result
        fb = np.zeros((HSR_CANVAS, HSR_CANVAS, 3), np.uint8)
        on = vis.tri >= 0
        if on.any():
            fb[on] = _colours(inputs["tris"].n, inputs["seed"])[shown.source[vis.tri[on]]]
        return fb


def _lit_sphere(n, seed=0):
    from ..studies.shading import sphere_scene

    if n < 8:
        raise InputError("size", f"lit_sphere needs a frame side of at least 8, got {n}")
    return {"scene": sphere_scene(int(n), depth=3)}


@functools.lru_cache(maxsize=8)
def _variant_of(impl) -> str:
    from ..registry import get_registry

    for v in get_registry().variants(stage="shade", available=True):
        if v.implementation() is impl:
            return v.id.split("/", 1)[1]
    raise InputError("variant", "not a registered shade variant")


class ShadeAdapter(Adapter):
    """``shade``: the whole pipeline renders a lit sphere with the variant as its shade stage."""

    stage = "shade"
    workloads = {"lit_sphere": Workload("lit_sphere", _lit_sphere, {},
                                        "one lit sphere (octahedron subdivided 3 times), point light, "
                                        "specular highlight; size = frame side", min_size=8)}

    def _renderer(self, impl, inputs):
        from ..render3d.pipeline import Renderer

        key = ("renderer", id(impl))
        if key not in inputs:
            inputs[key] = Renderer(inputs["scene"], {"shade": _variant_of(impl)})
        return inputs[key]

    def run(self, impl, inputs):
        return self._renderer(impl, inputs).render()

    def check(self, result, inputs):
        from ..render3d.pipeline import Frame

        if not isinstance(result, Frame) or result.colour is None or not np.all(np.isfinite(result.colour)):
            raise InputError("result", "the render did not produce a finite linear-RGB frame")

    def score(self, variant, inputs, limit):
        impl = variant.implementation() if hasattr(variant, "implementation") else variant
        r = self._renderer(impl, inputs)
        got, ref = r.render(), r.render(exact_shading=True)
        covered = ref.source >= 0
        diff = np.abs(got.colour - ref.colour)[covered]
        err = {"rmse": float(np.sqrt(np.mean(diff ** 2))) if diff.size else 0.0,
               "max_abs": float(diff.max()) if diff.size else 0.0, "pixels": int(covered.sum())}
        return err, "all covered pixels"

    def primary(self, error):
        return error["rmse"]

    def work(self, inputs):
        side = inputs["scene"].viewport.width
        return {"primitives": int(len(inputs["scene"].objects[0].mesh.triangles)), "pixels": side * side}

    def image(self, result, inputs):
        return result.image


ADAPTERS_3D = (TriClipAdapter(), RasterAdapter(), HsrAdapter(), ShadeAdapter())
ERROR_LIMIT_3D = {"tri_clip": 400, "raster": 100, "hsr": 300, "shade": 1}
