"""Stage ``polyfill``: polygons of several contours to the pixel spans they cover.

Conventions (docs/conventions.md, "Sampling rule"; textbook 6.10):

* Coverage is decided at pixel centres (i + 0.5, j + 0.5) only, exactly.
  Vertices are first snapped to a fixed-point grid of SUBPIXEL_BITS = 8 bits
  (x_fixed = rint(x * 256), ties to even); all decisions are made in
  integers on the snapped vertices.
* The crossing test: the ray from the centre (xc, yc) towards +x crosses the
  edge (x0, y0) -> (x1, y1) iff min(y0, y1) <= yc < max(y0, y1) and the
  crossing's x is > xc.  Odd-even: inside iff the number of crossings is
  odd.  Nonzero winding: each crossing adds +1 for an upward edge (y1 > y0)
  and -1 for a downward one; inside iff the sum is not 0.  This is the
  half-open (bottom-left) rule: a centre on a left edge or a bottom
  horizontal edge is in, on a right or top edge is out.
* Contours are closed implicitly (last vertex to first).  Contours of fewer
  than 3 vertices, and zero-area polygons, cover nothing.
* Spans are clipped to the canvas [0, W) x [0, H).

Data (struct of arrays):

================ ============ =============================================
Polygons         vertices     float64 (V, 2) window coordinates, finite,
                              |c| <= MAX_COORD
                 contour_start int64 (C + 1,): contour c is vertices[cs[c]:cs[c+1]]
                 polygon_start int64 (P + 1,): polygon p is contours ps[p]:ps[p+1]
                 rule         uint8 (P,): EVEN_ODD = 0, NONZERO = 1
Spans            prim j i0 i1 int64 (K,): polygon p covers row j, columns
                              i0 <= i < i1; sorted by (prim, j, i0), disjoint
                              and non-adjacent within a (prim, j) pair
================ ============ =============================================

Protocol: ``fill(polygons, width, height) -> Spans`` and optionally
``draw(polygons, framebuffer, colours)`` (polygon p painted with colours[p],
in order, later polygons on top).

>>> p = Polygons.from_contours([[[[1, 1], [5, 1], [1, 5]]]])
>>> (p.n_polygons, p.n_contours, p.vertices.shape)
(1, 1, (3, 2))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..validate import as_colours, as_float_array, as_framebuffer, as_image_size, as_int_array

SUBPIXEL_BITS = 8
SUBPIXEL_SCALE = 1 << SUBPIXEL_BITS
#: |coordinate| bound: keeps fixed-point products of coordinate differences
#: inside int64 (2 * 2**22 * 256 = 2**31 per difference, 2**62 per product).
MAX_COORD = 2 ** 22
EVEN_ODD = 0
NONZERO = 1
RULES = {"even-odd": EVEN_ODD, "evenodd": EVEN_ODD, "odd-even": EVEN_ODD, "nonzero": NONZERO}


def parse_rule(rule, argument: str = "rule") -> int:
    if isinstance(rule, (int, np.integer)) and not isinstance(rule, bool) and int(rule) in (EVEN_ODD, NONZERO):
        return int(rule)
    if isinstance(rule, str) and rule.lower() in RULES:
        return RULES[rule.lower()]
    raise InputError(argument, f"must be 'even-odd' or 'nonzero', got {rule!r}")


@dataclass(frozen=True)
class Polygons:
    vertices: np.ndarray
    contour_start: np.ndarray
    polygon_start: np.ndarray
    rule: np.ndarray

    @property
    def n_polygons(self) -> int:
        return int(self.polygon_start.shape[0] - 1)

    @property
    def n_contours(self) -> int:
        return int(self.contour_start.shape[0] - 1)

    # -- constructors ------------------------------------------------------
    @classmethod
    def from_arrays(cls, vertices, contour_start, polygon_start, rule=EVEN_ODD,
                    argument: str = "polygons") -> "Polygons":
        """Validate raw arrays (see the module docstring for their meaning)."""
        v = as_float_array(vertices, argument + ".vertices", (2,))
        if v.size and np.abs(v).max() > MAX_COORD:
            raise InputError(argument + ".vertices",
                             f"coordinates must satisfy |c| <= {MAX_COORD} (fixed-point range), "
                             f"found {np.abs(v).max():g}")
        cs = as_int_array(contour_start, argument + ".contour_start")
        ps = as_int_array(polygon_start, argument + ".polygon_start")
        if cs.ndim != 1 or cs.shape[0] < 1 or cs[0] != 0 or cs[-1] != v.shape[0] or (np.diff(cs) < 0).any():
            raise InputError(argument + ".contour_start",
                             "must be non-decreasing offsets from 0 to the number of vertices")
        if ps.ndim != 1 or ps.shape[0] < 1 or ps[0] != 0 or ps[-1] != cs.shape[0] - 1 or (np.diff(ps) < 0).any():
            raise InputError(argument + ".polygon_start",
                             "must be non-decreasing offsets from 0 to the number of contours")
        n = ps.shape[0] - 1
        if np.ndim(rule) == 0:
            r = np.full(n, parse_rule(rule, argument + ".rule"), dtype=np.uint8)
        elif isinstance(rule, np.ndarray) and rule.dtype == np.uint8:
            r = np.ascontiguousarray(rule)
            if r.shape != (n,):
                raise InputError(argument + ".rule", f"needs one rule per polygon ({n}), got {r.shape[0]}")
        else:
            r = np.array([parse_rule(x, argument + ".rule") for x in rule], dtype=np.uint8)
            if r.shape != (n,):
                raise InputError(argument + ".rule", f"needs one rule per polygon ({n}), got {r.shape[0]}")
        return cls(v, cs, ps, r)

    @classmethod
    def from_contours(cls, polygons, rule=EVEN_ODD, argument: str = "polygons") -> "Polygons":
        """From nested lists: polygons -> contours -> (x, y) vertices."""
        verts, cs, ps = [], [0], [0]
        if isinstance(polygons, (str, bytes)) or not hasattr(polygons, "__iter__"):
            raise InputError(argument, f"must be a sequence of polygons (each a sequence of contours), got {type(polygons).__name__}")
        for p, contours in enumerate(polygons):
            if isinstance(contours, (str, bytes)) or not hasattr(contours, "__iter__"):
                raise InputError(f"{argument}[{p}]", f"must be a sequence of contours, got {contours!r}")
            for c, contour in enumerate(contours):
                if not hasattr(contour, "__len__"):
                    raise InputError(f"{argument}[{p}][{c}]", f"must be a sequence of (x, y) vertices, got {contour!r}")
                a = as_float_array(contour, f"{argument}[{p}][{c}]", (2,)) if len(contour) else np.zeros((0, 2))
                verts.append(a)
                cs.append(cs[-1] + a.shape[0])
            ps.append(len(cs) - 1)
        v = np.concatenate(verts) if verts else np.zeros((0, 2))
        return cls.from_arrays(v, cs, ps, rule, argument)

    @classmethod
    def from_triangles(cls, triangles, rule=EVEN_ODD, argument: str = "triangles") -> "Polygons":
        """From a (T, 3, 2) array of triangles: one single-contour polygon each."""
        try:
            t = np.asarray(triangles, dtype=np.float64)
        except Exception as exc:
            raise InputError(argument, f"must be a (T, 3, 2) array of vertices ({exc})") from None
        if t.ndim != 3 or t.shape[1:] != (3, 2):
            raise InputError(argument, f"must have shape (T, 3, 2), got {t.shape}")
        n = t.shape[0]
        return cls.from_arrays(t.reshape(-1, 2), np.arange(0, 3 * n + 1, 3), np.arange(n + 1), rule, argument)

    # -- derived -----------------------------------------------------------
    def snapped(self) -> np.ndarray:
        """Vertices on the fixed-point grid: int64 (V, 2), x_fixed = rint(x * 256)."""
        return np.rint(self.vertices * SUBPIXEL_SCALE).astype(np.int64)

    def contours_of(self, p: int) -> range:
        return range(int(self.polygon_start[p]), int(self.polygon_start[p + 1]))

    def contour(self, c: int) -> np.ndarray:
        return self.vertices[self.contour_start[c]:self.contour_start[c + 1]]

    def polygon(self, p: int) -> "Polygons":
        """Polygon p alone, as a batch of one."""
        c0, c1 = int(self.polygon_start[p]), int(self.polygon_start[p + 1])
        v0, v1 = int(self.contour_start[c0]), int(self.contour_start[c1])
        return Polygons(self.vertices[v0:v1], self.contour_start[c0:c1 + 1] - v0,
                        np.array([0, c1 - c0], dtype=np.int64), self.rule[p:p + 1])

    def with_rule(self, rule) -> "Polygons":
        return Polygons(self.vertices, self.contour_start, self.polygon_start,
                        np.full(self.n_polygons, parse_rule(rule), dtype=np.uint8))

    def translated(self, dx: float, dy: float) -> "Polygons":
        """The batch moved by (dx, dy), validated again (the range may be left)."""
        return Polygons.from_arrays(self.vertices + np.array([dx, dy]), self.contour_start,
                                    self.polygon_start, self.rule)

    def checked(self, argument: str = "polygons") -> "Polygons":
        """Re-validate a batch that may have been built directly (a dataclass
        accepts anything): the same checks as :meth:`from_arrays`, O(V)."""
        if not isinstance(self.rule, np.ndarray) or self.rule.dtype != np.uint8:
            raise InputError(argument + ".rule", "must be a uint8 array (use Polygons.from_arrays)")
        out = Polygons.from_arrays(self.vertices, self.contour_start, self.polygon_start, self.rule, argument)
        if ((out.rule != EVEN_ODD) & (out.rule != NONZERO)).any():
            raise InputError(argument + ".rule", "must hold EVEN_ODD (0) or NONZERO (1)")
        return out


@dataclass(frozen=True)
class Spans:
    prim: np.ndarray
    j: np.ndarray
    i0: np.ndarray
    i1: np.ndarray

    @property
    def n(self) -> int:
        return int(self.prim.shape[0])

    @classmethod
    def empty(cls) -> "Spans":
        z = np.zeros(0, dtype=np.int64)
        return cls(z, z.copy(), z.copy(), z.copy())

    def check(self, n_prims: int, width: int, height: int, argument: str = "spans") -> "Spans":
        """Validate a variant's output (dtypes, ranges, order, disjointness)."""
        for name in ("prim", "j", "i0", "i1"):
            a = getattr(self, name)
            if not isinstance(a, np.ndarray) or a.dtype != np.int64 or a.shape != self.prim.shape:
                raise InputError(argument, f"{name} must be an int64 array like prim")
        if not self.n:
            return self
        if self.prim.min() < 0 or self.prim.max() >= n_prims:
            raise InputError(argument, "prim out of range")
        if self.j.min() < 0 or self.j.max() >= height or self.i0.min() < 0 or self.i1.max() > width:
            raise InputError(argument, "spans must lie inside the canvas")
        if not (self.i0 < self.i1).all():
            raise InputError(argument, "spans must be non-empty (i0 < i1)")
        key = np.lexsort((self.i0, self.j, self.prim))
        if not (key == np.arange(self.n)).all():
            raise InputError(argument, "spans must be sorted by (prim, j, i0)")
        same = (self.prim[1:] == self.prim[:-1]) & (self.j[1:] == self.j[:-1])
        if (same & (self.i0[1:] <= self.i1[:-1])).any():
            raise InputError(argument, "spans of one row must be disjoint and not adjacent (merge them)")
        return self

    def mask(self, width: int, height: int, prim: int | None = None) -> np.ndarray:
        """Boolean (H, W) coverage of one polygon (or of all, when prim is None).

        A difference array: +1 at each span's start, -1 at its end, summed
        along the rows; O(H W + K), no loop over spans."""
        sel = slice(None) if prim is None else (self.prim == prim)
        diff = np.zeros((height, width + 1), dtype=np.int64)
        np.add.at(diff, (self.j[sel], self.i0[sel]), 1)
        np.add.at(diff, (self.j[sel], self.i1[sel]), -1)
        return np.cumsum(diff, axis=1)[:, :width] > 0

    def pixels(self, start: int = 0, stop: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(prim, j, i) of every covered pixel of spans start:stop, in span order."""
        sl = slice(start, stop)
        prim, j, i0, i1 = self.prim[sl], self.j[sl], self.i0[sl], self.i1[sl]
        lengths = i1 - i0
        first = np.cumsum(lengths) - lengths
        offset = np.arange(int(lengths.sum()), dtype=np.int64) - np.repeat(first, lengths)
        return np.repeat(prim, lengths), np.repeat(j, lengths), np.repeat(i0, lengths) + offset

    @classmethod
    def from_masks(cls, masks) -> "Spans":
        """Spans of a sequence of (H, W) boolean masks, one per polygon."""
        prims, js, i0s, i1s = [], [], [], []
        for p, m in enumerate(masks):
            m = np.asarray(m, dtype=bool)
            padded = np.zeros((m.shape[0], m.shape[1] + 2), dtype=np.int8)
            padded[:, 1:-1] = m
            d = np.diff(padded, axis=1)
            rs, starts = np.nonzero(d == 1)
            re, ends = np.nonzero(d == -1)
            prims.append(np.full(rs.shape[0], p, dtype=np.int64))
            js.append(rs.astype(np.int64))
            i0s.append(starts.astype(np.int64))
            i1s.append(ends.astype(np.int64))
        if not prims:
            return cls.empty()
        return cls(*(np.concatenate(x) for x in (prims, js, i0s, i1s)))


def fill(impl, polygons: Polygons, width, height) -> Spans:
    """Validate the canvas and run ``impl.fill``."""
    if not isinstance(polygons, Polygons):
        raise InputError("polygons", f"must be a Polygons batch, got {type(polygons).__name__}")
    w, h = as_image_size(width, height)
    return impl.fill(polygons.checked(), w, h)


#: Pixels expanded at once by :func:`paint_spans` (bounds its memory to ~0.5 GB).
PAINT_CHUNK = 1 << 24


def paint_spans(spans: Spans, framebuffer: np.ndarray, colours: np.ndarray) -> None:
    """Paint spans in order (later polygons on top), vectorised.

    Spans are expanded to pixels in chunks of about PAINT_CHUNK pixels taken
    in span order; within a chunk only each pixel's last write is made, so
    the picture equals painting every span in turn.
    """
    from .line import last_writes

    if not spans.n:
        return
    w = framebuffer.shape[1]
    ends = np.cumsum(spans.i1 - spans.i0)
    start = 0
    while start < spans.n:
        base = int(ends[start - 1]) if start else 0
        stop = max(start + 1, int(np.searchsorted(ends, base + PAINT_CHUNK, side="right")))
        prim, j, i = spans.pixels(start, stop)
        keep = last_writes(j * w + i)
        framebuffer[j[keep], i[keep]] = colours[prim[keep]]
        start = stop


def draw(impl, polygons: Polygons, framebuffer, colours) -> None:
    """Fill every polygon into ``framebuffer`` with its colour, in order."""
    fb = as_framebuffer(framebuffer)
    if not isinstance(polygons, Polygons):
        raise InputError("polygons", f"must be a Polygons batch, got {type(polygons).__name__}")
    polygons = polygons.checked()
    cols = as_colours(colours, polygons.n_polygons, fb)
    if hasattr(impl, "draw"):
        impl.draw(polygons, fb, cols)
    else:
        h, w = fb.shape[:2]
        paint_spans(impl.fill(polygons, w, h), fb, cols)
