"""Stage ``raster``: triangles in window space to the pixel centres they cover.

Conventions (docs/conventions.md, "Sampling rule" and "Triangles";
Angel & Shreiner 6.9-6.11 and 12.x on rasterization; Pineda 1988 for edge
functions):

* Window space: x in [0, W], y in [0, H], y up; pixel (i, j) is the square
  [i, i+1) x [j, j+1) with centre (i + 0.5, j + 0.5).  Depth z in [0, 1].
* Vertices are snapped to the fixed-point grid of ``SUBPIXEL_BITS = 8``
  bits (``rint(x * 256)``, ties to even), the same grid as the polyfill
  stage, so a triangle drawn here covers exactly the centres the polyfill
  stage's crossing test covers for it.  All coverage decisions are made in
  int64 on the snapped vertices: the edge function of the directed edge
  a -> b at centre p is ``E(p) = (bx - ax)(py - ay) - (by - ay)(px - ax)``.
* The half-open rule: a centre strictly inside is covered; a centre exactly
  on an edge is covered only if the edge is a *left* edge (the interior is
  to its right) or a horizontal *bottom* edge (the interior is above it).
  For a counter-clockwise triangle (positive area, y up) an edge
  a -> b is such an edge iff ``dy < 0 or (dy == 0 and dx > 0)`` with
  ``(dx, dy) = b - a``; a clockwise triangle is rasterized as its
  counter-clockwise reordering.  Hence meshes are watertight: a centre
  inside a closed fan or grid is covered exactly once.
* Zero-area triangles (on the snapped grid) cover nothing.
* Scissor: only pixels inside the ``Scissor`` rectangle (half-open, in
  pixels) are emitted, so guard-band clipped triangles never write outside
  the viewport.  Fragments whose interpolated depth lies outside [0, 1] are
  discarded (the depth-range part of clipping; it matters only after
  guard-band clipping, which does not clip against the far plane).
* Barycentric weights: ``b_k = E_k(p) / (2 A)`` from the integer edge
  functions (E_k the edge opposite vertex k), so b0 + b1 + b2 = 1 up to one
  rounding; depth is the screen-linear ``z = sum b_k z_k`` (window depth is
  affine in screen space, so this is exact up to rounding).  Weights are
  screen-space; the ``interp`` stage makes them perspective-correct.

Data (struct of arrays):

================ ============================================================
WindowTriangles  xy float64 (M, 3, 2) window x, y; z float64 (M, 3) depth;
                 inv_w float64 (M, 3) 1 / w_clip (> 0); source int64 (M,)
                 the scene primitive each triangle came from (clipping and
                 splitting keep it); attrs float64 (M, 3, K) per-vertex
                 attributes, clip-space linear (K may be 0)
Fragments3D      tri int64 (F,) index into the batch; i, j int64 (F,)
                 pixel; b float64 (F, 3) screen barycentrics; z float64 (F,)
Visibility       tri int64 (H, W), -1 where nothing is visible; b float64
                 (H, W, 3); z float64 (H, W) the stored depth (quantised to
                 the depth precision when there is a depth buffer)
================ ============================================================

Fragments come in triangle order; within a triangle in any order.

Protocol of an implementation (``Variant.load()`` returns it):

``rasterize(tris: WindowTriangles, scissor: Scissor) -> Fragments3D``
    Every covered centre of every triangle, inside the scissor rectangle.
``resolve(tris, scissor, width, height, depth: DepthTest | None) -> Visibility`` (optional)
    The fused fast path into a ``width x height`` buffer (the scissor lies
    inside it): rasterize and keep, per pixel, the fragment that
    wins the depth test (``depth``) or the last one in triangle order
    (``depth is None``: painter's order, used by depth sort).  When
    missing, :func:`resolve` runs ``rasterize`` and then
    :func:`resolve_fragments`; both paths must agree exactly.

>>> t = WindowTriangles.from_arrays([[[0, 0], [4, 0], [0, 4]]])
>>> f = rasterize_reference_free(t, Scissor(0, 0, 4, 4))
>>> sorted(zip(f.j.tolist(), f.i.tolist()))  # the hypotenuse's centres are on a right edge: out
[(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (2, 0)]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..validate import as_float_array, as_int_array
from .line import last_writes

SUBPIXEL_BITS = 8
SUBPIXEL_SCALE = 1 << SUBPIXEL_BITS
#: Largest |window coordinate| a triangle may have after clipping.  Keeps the
#: fixed-point edge-function products inside int64: differences up to
#: 2 * 2**21 * 256 = 2**30, products up to 2**60, sums of two up to 2**61.
MAX_WINDOW_COORD = 2 ** 21

#: Depth precisions of the z-buffer (the ``precision`` of :class:`DepthTest`).
DEPTH_PRECISIONS = ("float32", "fixed24", "fixed16", "float64")


@dataclass(frozen=True)
class Scissor:
    """The half-open pixel rectangle [x0, x1) x [y0, y1) fragments may land in."""

    x0: int
    y0: int
    x1: int
    y1: int

    def __post_init__(self):
        for name in ("x0", "y0", "x1", "y1"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise InputError("scissor", f"{name} must be an integer, got {v!r}")
            object.__setattr__(self, name, int(v))
        if self.x0 < 0 or self.y0 < 0 or self.x1 < self.x0 or self.y1 < self.y0:
            raise InputError("scissor", f"must satisfy 0 <= x0 <= x1 and 0 <= y0 <= y1, got {self}")

    @classmethod
    def full(cls, width: int, height: int) -> "Scissor":
        return cls(0, 0, int(width), int(height))

    @property
    def width(self) -> int:
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        return self.y1 - self.y0


@dataclass(frozen=True)
class WindowTriangles:
    """M triangles in window space with their per-vertex attributes."""

    xy: np.ndarray
    z: np.ndarray
    inv_w: np.ndarray
    source: np.ndarray
    attrs: np.ndarray

    @property
    def n(self) -> int:
        return int(self.xy.shape[0])

    @property
    def n_attrs(self) -> int:
        return int(self.attrs.shape[2])

    @classmethod
    def from_arrays(cls, xy, z=None, inv_w=None, source=None, attrs=None,
                    argument: str = "triangles") -> "WindowTriangles":
        """Validate and build a batch.  Missing z is 0.5, inv_w 1, source
        0..M-1, attrs none (K = 0).  Errors name the offending array."""
        xy = as_float_array(xy, f"{argument}.xy", (3, 2))
        m = xy.shape[0]
        z = np.full((m, 3), 0.5) if z is None else as_float_array(z, f"{argument}.z", (3,))
        inv_w = np.ones((m, 3)) if inv_w is None else as_float_array(inv_w, f"{argument}.inv_w", (3,))
        source = (np.arange(m, dtype=np.int64) if source is None
                  else as_int_array(source, f"{argument}.source"))
        if attrs is None:
            attrs = np.zeros((m, 3, 0))
        else:
            attrs = as_float_array(attrs, f"{argument}.attrs")
            if attrs.ndim != 3 or attrs.shape[1] != 3:
                raise InputError(f"{argument}.attrs", f"must have shape (M, 3, K), got {attrs.shape}")
        for name, arr in (("z", z), ("inv_w", inv_w), ("source", source), ("attrs", attrs)):
            if arr.shape[0] != m:
                raise InputError(f"{argument}.{name}", f"has {arr.shape[0]} rows, xy has {m}")
        if source.ndim != 1:
            raise InputError(f"{argument}.source", f"must be 1-D, got shape {source.shape}")
        return cls(xy, z, inv_w, source, attrs).checked(argument)

    def checked(self, argument: str = "triangles") -> "WindowTriangles":
        """Refuse coordinates beyond MAX_WINDOW_COORD and non-positive inv_w."""
        if self.n:
            big = float(np.max(np.abs(self.xy)))
            if big > MAX_WINDOW_COORD:
                raise InputError(f"{argument}.xy", f"|window coordinate| {big:g} exceeds {MAX_WINDOW_COORD} "
                                 "(clip triangles to the view volume or a guard band first)")
            if not np.all(self.inv_w > 0):
                raise InputError(f"{argument}.inv_w", "1/w must be > 0 (clip against w > 0 first)")
        return self

    def snapped(self) -> np.ndarray:
        """Vertices on the fixed-point grid: int64 (M, 3, 2), rint(x * 256)."""
        return np.rint(self.xy * SUBPIXEL_SCALE).astype(np.int64)

    def take(self, index) -> "WindowTriangles":
        """The sub-batch of rows ``index`` (an index array or boolean mask)."""
        return WindowTriangles(self.xy[index], self.z[index], self.inv_w[index],
                               self.source[index], self.attrs[index])

    @classmethod
    def empty(cls, n_attrs: int = 0) -> "WindowTriangles":
        return cls(np.zeros((0, 3, 2)), np.zeros((0, 3)), np.ones((0, 3)),
                   np.zeros(0, np.int64), np.zeros((0, 3, n_attrs)))

    @classmethod
    def concatenate(cls, parts: list["WindowTriangles"], n_attrs: int = 0) -> "WindowTriangles":
        parts = [p for p in parts if p.n]
        if not parts:
            return cls.empty(n_attrs)
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                     ("xy", "z", "inv_w", "source", "attrs")))


def signed_area2(tris: WindowTriangles) -> np.ndarray:
    """Twice the signed area of each snapped triangle, int64 (M,), in
    fixed-point units squared; > 0 for counter-clockwise (y up), 0 for
    degenerate.  Exact (integers)."""
    s = tris.snapped()
    ax, ay = s[:, 0, 0], s[:, 0, 1]
    return (s[:, 1, 0] - ax) * (s[:, 2, 1] - ay) - (s[:, 1, 1] - ay) * (s[:, 2, 0] - ax)


#: Face culling modes (OpenGL glCullFace with the default front face, CCW).
CULL_MODES = ("off", "back", "front")


def cull(tris: WindowTriangles, mode: str = "back") -> WindowTriangles:
    """Back-face culling in window space (Angel & Shreiner 6.10.1; OpenGL 4.6
    14.6.1): a triangle is front-facing iff its snapped window-space signed
    area is positive (counter-clockwise, y up).  ``"back"`` keeps front
    faces, ``"front"`` keeps back faces, ``"off"`` keeps all.  Decided
    exactly on the snapped vertices; zero-area triangles are neither front
    nor back, so any culling mode drops them (they cover nothing anyway).

    >>> t = WindowTriangles.from_arrays([[[0, 0], [4, 0], [0, 4]], [[0, 0], [0, 4], [4, 0]]])
    >>> cull(t, "back").source.tolist(), cull(t, "front").source.tolist()
    ([0], [1])
    """
    if mode not in CULL_MODES:
        raise InputError("cull", f"unknown mode {mode!r}; choose one of {', '.join(CULL_MODES)}")
    if mode == "off" or tris.n == 0:
        return tris
    a2 = signed_area2(tris)
    return tris.take(a2 > 0 if mode == "back" else a2 < 0)


@dataclass(frozen=True)
class DepthTest:
    """The z-buffer's depth test: ``less`` against a buffer cleared to 1.0.

    ``precision``: ``float32`` (depth rounded to float32), ``fixed24`` /
    ``fixed16`` (OpenGL's unsigned normalised fixed point:
    ``rint(clamp(z, 0, 1) * (2**b - 1))``, OpenGL 4.6 2.3.5.1), or
    ``float64`` (no rounding: the exact test up to interpolation).  A fragment
    passes iff its quantised depth is strictly less than the stored one, so
    ties keep the earlier primitive and a fragment exactly on the far plane
    (z = 1) is not drawn.
    """

    precision: str = "fixed24"

    def __post_init__(self):
        if self.precision not in DEPTH_PRECISIONS:
            raise InputError("depth.precision", f"unknown precision {self.precision!r}; "
                             f"choose one of {', '.join(DEPTH_PRECISIONS)}")

    @property
    def code(self) -> int:
        """Small integer for kernels: 0 float32, 1 fixed24, 2 fixed16, 3 float64."""
        return DEPTH_PRECISIONS.index(self.precision)

    def quantize(self, z) -> np.ndarray:
        """The stored value of depth ``z`` as float64 (exact for every precision)."""
        return quantize_depth(np.asarray(z, dtype=np.float64), self.code)


def quantize_depth(z: np.ndarray, code: int) -> np.ndarray:
    """Depth z quantised to precision ``code`` (see :class:`DepthTest`),
    returned as float64.  Fixed-point values are returned as integers
    stored in float64 (exact below 2**53), the clear value being 2**b - 1."""
    if code == 0:
        return z.astype(np.float32).astype(np.float64)
    if code == 3:
        return z.astype(np.float64)
    bits = 24 if code == 1 else 16
    return np.rint(np.clip(z, 0.0, 1.0) * float((1 << bits) - 1))


def depth_clear_value(code: int) -> float:
    """The quantised value of the clear depth 1.0."""
    return float(quantize_depth(np.array([1.0]), code)[0])


@dataclass(frozen=True)
class Fragments3D:
    """The covered centres of a triangle batch (struct of arrays)."""

    tri: np.ndarray
    i: np.ndarray
    j: np.ndarray
    b: np.ndarray
    z: np.ndarray

    @property
    def n(self) -> int:
        return int(self.tri.shape[0])

    @classmethod
    def empty(cls) -> "Fragments3D":
        e = np.zeros(0, np.int64)
        return cls(e, e.copy(), e.copy(), np.zeros((0, 3)), np.zeros(0))

    def check(self, tris: WindowTriangles, scissor: Scissor, argument: str = "fragments") -> "Fragments3D":
        """Validate a variant's output: shapes, dtypes, order, scissor, and
        the barycentric identity.  Raises AssertionError naming the problem."""
        n = self.n
        for name in ("tri", "i", "j"):
            a = getattr(self, name)
            assert isinstance(a, np.ndarray) and a.dtype == np.int64 and a.shape == (n,), \
                f"{argument}.{name}: want int64 ({n},), got {getattr(a, 'dtype', type(a))} {getattr(a, 'shape', '')}"
        assert self.b.dtype == np.float64 and self.b.shape == (n, 3), f"{argument}.b: want float64 ({n}, 3)"
        assert self.z.dtype == np.float64 and self.z.shape == (n,), f"{argument}.z: want float64 ({n},)"
        if n:
            assert np.all(np.diff(self.tri) >= 0), f"{argument}: fragments not in triangle order"
            assert self.tri[0] >= 0 and self.tri[-1] < tris.n, f"{argument}.tri out of range"
            assert (self.i.min() >= scissor.x0 and self.i.max() < scissor.x1
                    and self.j.min() >= scissor.y0 and self.j.max() < scissor.y1), \
                f"{argument}: a fragment lies outside the scissor {scissor}"
            assert np.allclose(self.b.sum(axis=1), 1.0, atol=1e-9), f"{argument}.b: weights do not sum to 1"
            key = self.tri * (1 << 44) + self.j * (1 << 22) + self.i
            assert np.unique(key).size == n, f"{argument}: a triangle covers a centre twice"
        return self


class Visibility:
    """What each pixel shows: triangle index ``tri`` (-1: background), its
    screen barycentrics ``b`` and its stored depth ``z``.

    ``b`` may be left to be computed on first use (pass ``b=None`` and the
    batch ``tris`` that ``tri`` indexes): the fused resolve then writes only
    ``tri`` and ``z`` (16 of 40 bytes per pixel), and :meth:`edge_setup`
    lets a consumer evaluate the barycentrics where it needs them.  Computed
    barycentrics are bit-identical to the rasterizer's: ``b_k = float(E_k) *
    (1 / |2A|)`` from the exact integer edge function E_k at the centre.
    Uncovered pixels have b = 0.

    ``z`` may be left to be computed too (``z=None``, with ``tris``), for the
    raw depths of a resolve without a depth test (the painter's last write,
    nothing quantised): ``(b0 z0 + b1 z1) + b2 z2`` with the triangle's
    window depths z_k at covered pixels, 1.0 (the clear value) elsewhere,
    the rasterizer's expression in its order, so the same bits as a stored
    ``z`` (the fused painter then writes only ``tri``: 8 of 40 bytes).
    """

    __slots__ = ("tri", "_b", "_z", "tris", "_setup")

    def __init__(self, tri: np.ndarray, b: np.ndarray | None, z: np.ndarray | None,
                 tris: "WindowTriangles | None" = None):
        if (b is None or z is None) and tris is None:
            raise InputError("visibility", "without barycentrics or depths it needs the triangle batch to "
                             "compute them")
        self.tri, self._b, self._z, self.tris, self._setup = tri, b, z, tris, None

    @property
    def z(self) -> np.ndarray:
        if self._z is None:
            self._z = raw_depths(self.tri, self.tris, self._b, self.edge_setup)
        return self._z

    @z.setter
    def z(self, value: np.ndarray) -> None:
        self._z = value

    @property
    def has_b(self) -> bool:
        """Whether the barycentrics are stored (else computed on first use)."""
        return self._b is not None

    @property
    def has_z(self) -> bool:
        """Whether the depths are stored (else computed on first use)."""
        return self._z is not None

    @property
    def b(self) -> np.ndarray:
        if self._b is None:
            self._b = barycentrics(self.tri, self.tris)
        return self._b

    def edge_setup(self) -> tuple[np.ndarray, np.ndarray]:
        """Per triangle of ``tris``: the snapped vertices int64 (M, 6) (x0, y0,
        x1, y1, x2, y2 in 1/256 pixel) and ``rs`` float64 (M,) = sign(2A) /
        |2A| (0 for zero area), so that ``b_k = float(E_k) * rs`` with E_k the
        counter-clockwise-order edge function of the edge opposite vertex k
        (p[k+1] -> p[k+2]).  Cached."""
        if self._setup is None:
            s = self.tris.snapped().reshape(-1, 6)
            a2 = (s[:, 2] - s[:, 0]) * (s[:, 5] - s[:, 1]) - (s[:, 3] - s[:, 1]) * (s[:, 4] - s[:, 0])
            rs = np.zeros(a2.shape[0])
            nz = a2 != 0
            rs[nz] = np.sign(a2[nz]) * (1.0 / np.abs(a2[nz]).astype(np.float64))
            self._setup = (np.ascontiguousarray(s), rs)
        return self._setup

    @classmethod
    def empty(cls, width: int, height: int, clear_depth: float = 1.0) -> "Visibility":
        return cls(np.full((height, width), -1, np.int64), np.zeros((height, width, 3)),
                   np.full((height, width), clear_depth))

    def covered(self) -> np.ndarray:
        """Boolean (H, W) mask of pixels showing a triangle."""
        return self.tri >= 0

    def __repr__(self) -> str:
        return (f"Visibility({self.tri.shape[1]}x{self.tri.shape[0]}, b {'stored' if self.has_b else 'lazy'}, "
                f"z {'stored' if self.has_z else 'lazy'})")


def barycentrics(tri2d: np.ndarray, tris: "WindowTriangles") -> np.ndarray:
    """Screen barycentrics (H, W, 3) of the centres of the pixels showing
    triangle ``tri2d[j, i]`` of ``tris`` (zeros elsewhere), exactly as the
    rasterizer computes them (:meth:`Visibility.edge_setup`).  O(H W)."""
    out = np.zeros(tri2d.shape + (3,))
    on = tri2d >= 0
    if not on.any():
        return out
    jj, ii = np.nonzero(on)
    s, rs = Visibility(tri2d, out, tri2d, tris).edge_setup()
    out[jj, ii] = barycentrics_at(s, rs, tri2d[jj, ii], ii, jj)
    return out


def raw_depths(tri2d: np.ndarray, tris: "WindowTriangles", b: np.ndarray | None = None,
               edge_setup=None) -> np.ndarray:
    """Unquantised depths (H, W) of the pixels showing triangle ``tri2d[j,
    i]`` of ``tris``: ``(b0 z0 + b1 z1) + b2 z2`` with the triangle's window
    depths z_k and screen barycentrics b (``b`` (H, W, 3) when stored, else
    evaluated at the covered pixels only, :func:`barycentrics_at` on
    ``edge_setup()`` (a :meth:`Visibility.edge_setup`)), in the rasterizer's
    order (no fused multiply-add), so the bits a painter's resolve stores;
    1.0 (the clear value) elsewhere.  O(H W)."""
    out = np.ones(tri2d.shape)
    on = tri2d >= 0
    if not on.any():
        return out
    t = tri2d[on]
    if b is not None:
        bb = b[on]
    else:
        jj, ii = np.nonzero(on)
        s, rs = edge_setup() if edge_setup is not None else Visibility(tri2d, out, tri2d, tris).edge_setup()
        bb = barycentrics_at(s, rs, t, ii, jj)
    zt = np.asarray(tris.z, dtype=np.float64)[t]
    out[on] = (bb[:, 0] * zt[:, 0] + bb[:, 1] * zt[:, 1]) + bb[:, 2] * zt[:, 2]
    return out


def barycentrics_at(s: np.ndarray, rs: np.ndarray, tri: np.ndarray, ii: np.ndarray, jj: np.ndarray,
                    gradients: bool = False):
    """Screen barycentrics (P, 3) of triangle ``tri[p]`` at pixel centre
    ``(ii[p], jj[p])`` from an edge setup ``(s, rs)`` (:meth:`Visibility.edge_setup`):
    ``b_k = float(E_k) * rs`` with E_k the exact integer edge function of the
    edge opposite vertex k.  With ``gradients`` also ``db/dx`` and ``db/dy``
    (P, 3) per pixel (constant over a triangle: ``-(y_b - y_a)`` and ``x_b -
    x_a`` of that edge, in pixels, times rs)."""
    st, r = s[tri], rs[tri]
    px = np.asarray(ii, dtype=np.int64) * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
    py = np.asarray(jj, dtype=np.int64) * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
    b = np.empty((st.shape[0], 3))
    bx, by = (np.empty((st.shape[0], 3)), np.empty((st.shape[0], 3))) if gradients else (None, None)
    for k in range(3):  # the edge opposite vertex k runs p[k+1] -> p[k+2]
        a, c = (k + 1) % 3, (k + 2) % 3
        ax, ay, cx, cy = st[:, 2 * a], st[:, 2 * a + 1], st[:, 2 * c], st[:, 2 * c + 1]
        b[:, k] = ((cx - ax) * (py - ay) - (cy - ay) * (px - ax)).astype(np.float64) * r
        if gradients:
            bx[:, k] = -(cy - ay).astype(np.float64) * SUBPIXEL_SCALE * r
            by[:, k] = (cx - ax).astype(np.float64) * SUBPIXEL_SCALE * r
    return (b, bx, by) if gradients else b


def resolve_fragments(frags: Fragments3D, width: int, height: int,
                      depth: DepthTest | None) -> Visibility:
    """Keep one fragment per pixel: the depth-test winner (``depth``: less,
    ties to the earlier fragment, buffer cleared to 1.0) or, with
    ``depth=None``, the last fragment in order (painter's algorithm).

    Vectorised with a stable sort; O(F log F).  Empty input gives an empty
    visibility.  ``Visibility.z`` holds the quantised stored depth with a
    depth test, else the interpolated depth.
    """
    if depth is None:
        vis = Visibility.empty(width, height)
        if frags.n:
            pix = frags.j * width + frags.i
            k = last_writes(pix)  # the last write wins
            _scatter(vis, frags, k, pix[k], width, frags.z[k])
        return vis
    code = depth.code
    clear = depth_clear_value(code)
    vis = Visibility.empty(width, height, clear)
    if frags.n:
        zq = quantize_depth(frags.z, code)
        keep = zq < clear
        idx = np.nonzero(keep)[0]
        if idx.size:
            pix = (frags.j * width + frags.i)[idx]
            order = np.lexsort((idx, zq[idx], pix))  # by pixel, then depth, then order
            pix_sorted = pix[order]
            first = np.ones(order.size, bool)
            first[1:] = pix_sorted[1:] != pix_sorted[:-1]
            k = idx[order[first]]
            _scatter(vis, frags, k, pix_sorted[first], width, zq[k])
    return vis


def _scatter(vis: Visibility, frags: Fragments3D, k, pix, width, zvals) -> None:
    jj, ii = np.divmod(pix, width)
    vis.tri[jj, ii] = frags.tri[k]
    vis.b[jj, ii] = frags.b[k]
    vis.z[jj, ii] = zvals


def rasterize(impl, tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
    """Stage boundary: validate once, then call the implementation."""
    if not isinstance(tris, WindowTriangles):
        raise InputError("triangles", f"must be WindowTriangles, got {type(tris).__name__}")
    if not isinstance(scissor, Scissor):
        raise InputError("scissor", f"must be a Scissor, got {type(scissor).__name__}")
    tris.checked()
    if tris.n == 0 or scissor.width == 0 or scissor.height == 0:
        return Fragments3D.empty()
    return impl.rasterize(tris, scissor)


def resolve(impl, tris: WindowTriangles, scissor: Scissor, width: int, height: int,
            depth: DepthTest | None) -> Visibility:
    """Stage boundary of the fused path: the implementation's ``resolve`` if it
    has one, else rasterize + :func:`resolve_fragments`.  ``width, height``
    is the frame buffer (the scissor lies inside it)."""
    if scissor.x1 > width or scissor.y1 > height:
        raise InputError("scissor", f"{scissor} exceeds the {width}x{height} frame buffer")
    if depth is not None and not isinstance(depth, DepthTest):
        raise InputError("depth", f"must be a DepthTest or None, got {type(depth).__name__}")
    fused = getattr(impl, "resolve", None)
    if fused is not None and tris.n and scissor.width and scissor.height:
        tris.checked()
        return fused(tris, scissor, width, height, depth)
    frags = rasterize(impl, tris, scissor)
    return resolve_fragments(frags, width, height, depth)


def rasterize_reference_free(tris: WindowTriangles, scissor: Scissor) -> Fragments3D:
    """A vectorised NumPy rasterizer of the rule above, for doctests and as
    the oracle's fast path: for each triangle, every centre of its clipped
    bounding box, tested with integer edge functions.  O(sum of bounding-box
    areas) memory per triangle; not a registry variant."""
    s = tris.snapped()
    out = []
    for t in range(tris.n):
        p = s[t]
        a2 = int((p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[1, 1] - p[0, 1]) * (p[2, 0] - p[0, 0]))
        if a2 == 0:
            continue
        order = [0, 1, 2] if a2 > 0 else [0, 2, 1]
        q = p[order]
        lo = np.floor(q.min(axis=0) / SUBPIXEL_SCALE - 0.5).astype(np.int64)
        hi = np.ceil(q.max(axis=0) / SUBPIXEL_SCALE - 0.5).astype(np.int64)
        i0, j0 = max(lo[0], scissor.x0), max(lo[1], scissor.y0)
        i1, j1 = min(hi[0] + 1, scissor.x1), min(hi[1] + 1, scissor.y1)
        if i0 >= i1 or j0 >= j1:
            continue
        jj, ii = np.mgrid[j0:j1, i0:i1]
        px = ii.ravel() * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
        py = jj.ravel() * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
        e = np.empty((3, px.size), np.int64)
        inside = np.ones(px.size, bool)
        for k in range(3):  # edge opposite vertex k runs q[k+1] -> q[k+2]
            a, b = q[(k + 1) % 3], q[(k + 2) % 3]
            dx, dy = b[0] - a[0], b[1] - a[1]
            e[k] = dx * (py - a[1]) - dy * (px - a[0])
            inclusive = dy < 0 or (dy == 0 and dx > 0)
            inside &= (e[k] >= 0) if inclusive else (e[k] > 0)
        if not inside.any():
            continue
        w = e[:, inside].T.astype(np.float64) / abs(a2)
        b = np.empty_like(w)
        b[:, order] = w  # back to the input vertex order
        z = b @ tris.z[t]
        ok = (z >= 0.0) & (z <= 1.0)
        n = int(ok.sum())
        out.append((np.full(n, t, np.int64), ii.ravel()[inside][ok], jj.ravel()[inside][ok], b[ok], z[ok]))
    if not out:
        return Fragments3D.empty()
    return Fragments3D(*(np.concatenate([o[k] for o in out]) for k in range(5)))
