"""2D scenes: a TOML description of a canvas, lines, polygons and seed fills.

A 2D scene is drawn item by item, in file order, into one frame buffer; the
stages it uses are resolved once from the items it holds (a scene without
fills never loads a region-fill variant; no depth buffer is ever allocated).

Format (every key is checked; an error names the key, e.g. ``items[2].rule``)::

    [canvas]
    width = 256                 # pixels, 1..32768
    height = 256
    background = [255, 255, 255]   # RGB 0..255, or "#rrggbb"

    [clip]                      # optional: lines are clipped to this window
    window = [8, 8, 248, 248]   # xmin, ymin, xmax, ymax (default: the canvas)

    [[items]]                   # a polygon of one or more contours
    type = "polygon"
    contours = [[[10, 10], [100, 10], [50, 90]]]
    rule = "nonzero"            # or "even-odd" (default)
    colour = [200, 30, 30]

    [[items]]                   # line segments, or a polyline through points
    type = "lines"
    segments = [[0, 0, 100, 50]]   # x0, y0, x1, y1 window coordinates
    # points = [[0, 0], [10, 5], [20, 0]]; closed = false
    antialiased = false
    colour = "#000000"

    [[items]]                   # seed (flood) fill of the region under the seed
    type = "fill"
    seed = [128, 128]           # pixel (i, j), row 0 at the bottom
    connectivity = 4            # or 8
    colour = [0, 0, 255]

Generators expand to polygons or lines:

* ``type = "gasket"``: the Sierpinski gasket by recursive subdivision of a
  triangle (textbook 2.2 / 2.10): ``vertices`` (3 points), ``depth`` 0..10.
* ``type = "star"``: the star polygon {points/step}: ``centre``, ``radius``,
  ``points``, ``step``, ``rule``, optional ``phase`` (radians).
* ``type = "maze"``: the walls of a perfect maze as line segments:
  ``origin``, ``cells`` = [nx, ny], ``cell`` (pixel pitch), ``seed``.

Coordinates are window coordinates (x right, y up; pixel (i, j) is the
square [i, i+1) x [j, j+1)).  Line endpoints map to the pixel containing
them after clipping.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError, SceneError

ITEM_TYPES = ("polygon", "lines", "fill", "gasket", "star", "maze")


@dataclass
class Item:
    kind: str  # "polygon", "lines" or "fill" after generators are expanded
    colour: tuple[int, int, int]
    key: str
    polygons: list[list[np.ndarray]] = field(default_factory=list)
    triangles: np.ndarray | None = None  # a (T, 3, 2) batch (generators), instead of polygons
    rule: str = "even-odd"
    p0: np.ndarray | None = None
    p1: np.ndarray | None = None
    antialiased: bool = False
    seed: tuple[int, int] = (0, 0)
    connectivity: int = 4


@dataclass
class Scene2D:
    width: int
    height: int
    background: tuple[int, int, int]
    window: tuple[float, float, float, float]
    items: list[Item]
    source: str = "<scene>"

    def stages(self) -> list[str]:
        """The stages this scene needs, in pipeline order (model only what it needs)."""
        kinds = {(it.kind, it.antialiased) for it in self.items}
        need = []
        if any(k == "lines" for k, _ in kinds):
            need.append("clip")
        if ("lines", False) in kinds:
            need.append("line")
        if ("lines", True) in kinds:
            need.append("line_aa")
        if any(k == "polygon" for k, _ in kinds):
            need.append("polyfill")
        if any(k == "fill" for k, _ in kinds):
            need.append("region_fill")
        return need


# -- parsing ----------------------------------------------------------------

def read_toml(path) -> dict:
    """The table of a TOML scene file; an unreadable, non-UTF-8 or invalid
    file is a :class:`SceneError` naming ``scene`` and the reason (2D and 3D
    scenes alike)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneError("scene", f"cannot read {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise SceneError("scene", f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError("scene", f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise SceneError("scene", f"{path}: arrays or tables nested too deeply") from None


def load_scene(path) -> Scene2D:
    """Read and validate a 2D scene file; errors are :class:`SceneError` naming the key."""
    path = Path(path)
    scene = parse_scene(read_toml(path))
    scene.source = str(path)
    return scene


def parse_scene(data: dict[str, Any]) -> Scene2D:
    """Validate a scene given as a dict (the parsed TOML, or built in Python)."""
    if not isinstance(data, dict):
        raise SceneError("scene", "must be a table")
    _only(data, "", {"canvas", "clip", "items"})
    canvas = _table(data, "canvas", required=True)
    _only(canvas, "canvas.", {"width", "height", "background"})
    width = _int(canvas, "canvas.width", 1, 32768, required=True)
    height = _int(canvas, "canvas.height", 1, 32768, required=True)
    background = _colour(canvas.get("background", [0, 0, 0]), "canvas.background")
    clip = _table(data, "clip")
    _only(clip, "clip.", {"window"})
    if "window" in clip:
        window = tuple(_numbers(clip["window"], "clip.window", 4))
        if window[0] > window[2] or window[1] > window[3]:
            raise SceneError("clip.window", f"inverted window {list(window)}: need xmin <= xmax and ymin <= ymax")
    else:
        window = (0.0, 0.0, float(width), float(height))
    raw_items = data.get("items", [])
    if not isinstance(raw_items, list):
        raise SceneError("items", "must be an array of tables ([[items]])")
    items: list[Item] = []
    for k, raw in enumerate(raw_items):
        key = f"items[{k}]"
        if not isinstance(raw, dict):
            raise SceneError(key, "must be a table")
        kind = raw.get("type")
        if kind not in ITEM_TYPES:
            raise SceneError(key + ".type", f"must be one of {', '.join(ITEM_TYPES)}, got {kind!r}")
        items.append(_PARSERS[kind](raw, key, width, height))
    return Scene2D(width, height, background, window, items)


def _polygon(raw, key, w, h) -> Item:
    _only(raw, key + ".", {"type", "contours", "rule", "colour"})
    contours_raw = raw.get("contours")
    if not isinstance(contours_raw, list) or not contours_raw:
        raise SceneError(key + ".contours", "must be a non-empty array of contours")
    contours = [_points(c, f"{key}.contours[{c_i}]") for c_i, c in enumerate(contours_raw)]
    return Item("polygon", _colour(raw.get("colour", [255, 255, 255]), key + ".colour"), key,
                polygons=[contours], rule=_rule(raw, key))


def _lines(raw, key, w, h) -> Item:
    _only(raw, key + ".", {"type", "segments", "points", "closed", "antialiased", "colour"})
    if ("segments" in raw) == ("points" in raw):
        raise SceneError(key, "give exactly one of 'segments' or 'points'")
    if "segments" in raw:
        segs = raw["segments"]
        if not isinstance(segs, list):
            raise SceneError(key + ".segments", "must be an array of [x0, y0, x1, y1]")
        arr = np.array([_numbers(s, f"{key}.segments[{n}]", 4) for n, s in enumerate(segs)], dtype=np.float64).reshape(-1, 4)
        p0, p1 = arr[:, :2], arr[:, 2:]
    else:
        pts = _points(raw["points"], key + ".points", minimum=1)
        closed = _bool(raw, key + ".closed", False)
        if closed and len(pts) > 2:
            pts = np.concatenate([pts, pts[:1]])
        if len(pts) == 1:
            p0 = p1 = pts
        else:
            p0, p1 = pts[:-1], pts[1:]
    return Item("lines", _colour(raw.get("colour", [255, 255, 255]), key + ".colour"), key,
                p0=p0, p1=p1, antialiased=_bool(raw, key + ".antialiased", False))


def _fill(raw, key, w, h) -> Item:
    _only(raw, key + ".", {"type", "seed", "connectivity", "colour"})
    seed = raw.get("seed")
    if (not isinstance(seed, list) or len(seed) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in seed)):
        raise SceneError(key + ".seed", f"must be an integer pixel [i, j], got {seed!r}")
    if not (0 <= seed[0] < w and 0 <= seed[1] < h):
        raise SceneError(key + ".seed", f"pixel {seed} is outside the {w}x{h} canvas")
    conn = raw.get("connectivity", 4)
    if not isinstance(conn, int) or isinstance(conn, bool) or conn not in (4, 8):
        raise SceneError(key + ".connectivity", f"must be 4 or 8, got {conn!r}")
    return Item("fill", _colour(raw.get("colour", [255, 255, 255]), key + ".colour"), key,
                seed=(seed[0], seed[1]), connectivity=conn)


def _gasket(raw, key, w, h) -> Item:
    _only(raw, key + ".", {"type", "vertices", "depth", "colour"})
    verts = _points(raw.get("vertices"), key + ".vertices", minimum=3)
    if len(verts) != 3:
        raise SceneError(key + ".vertices", f"needs exactly 3 vertices, got {len(verts)}")
    depth = _int(raw, key + ".depth", 0, 10, required=True)
    return Item("polygon", _colour(raw.get("colour", [255, 255, 255]), key + ".colour"), key,
                triangles=sierpinski_triangles(verts, depth))


def _star(raw, key, w, h) -> Item:
    _only(raw, key + ".", {"type", "centre", "radius", "points", "step", "rule", "phase", "colour"})
    cx, cy = _numbers(raw.get("centre"), key + ".centre", 2)
    radius = _number(raw, key + ".radius", required=True)
    if radius <= 0:
        raise SceneError(key + ".radius", f"must be positive, got {radius}")
    points = _int(raw, key + ".points", 3, 1000, required=True)
    step = _int(raw, key + ".step", 1, points - 1, required=False, default=1)
    phase = _number(raw, key + ".phase", default=0.0)
    from .workloads import star_polygon

    return Item("polygon", _colour(raw.get("colour", [255, 255, 255]), key + ".colour"), key,
                polygons=[[star_polygon(cx, cy, radius, points, step, phase)]], rule=_rule(raw, key))


def _maze(raw, key, w, h) -> Item:
    _only(raw, key + ".", {"type", "origin", "cells", "cell", "seed", "colour"})
    ox, oy = _numbers(raw.get("origin", [0, 0]), key + ".origin", 2)
    cells = raw.get("cells")
    if (not isinstance(cells, list) or len(cells) != 2
            or not all(isinstance(c, int) and not isinstance(c, bool) and 1 <= c <= 4096 for c in cells)):
        raise SceneError(key + ".cells", f"must be [nx, ny] integers in 1..4096, got {cells!r}")
    pitch = _int(raw, key + ".cell", 2, 4096, required=True)
    seed = _int(raw, key + ".seed", 0, 2 ** 31, default=0)
    p0, p1 = maze_walls(ox, oy, cells[0], cells[1], pitch, seed)
    return Item("lines", _colour(raw.get("colour", [255, 255, 255]), key + ".colour"), key, p0=p0, p1=p1)


_PARSERS = {"polygon": _polygon, "lines": _lines, "fill": _fill, "gasket": _gasket, "star": _star, "maze": _maze}


# -- generators ---------------------------------------------------------------

def sierpinski_triangles(vertices, depth: int) -> np.ndarray:
    """The 3**depth corner triangles of the Sierpinski gasket by recursive
    subdivision (textbook 2.10: divide each triangle at its edge midpoints and
    keep the three corner triangles), as a (3**depth, 3, 2) array.  Each level
    subdivides the whole batch at once; nothing recurses."""
    tris = np.asarray(vertices, dtype=np.float64).reshape(1, 3, 2)
    for _ in range(depth):
        a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tris = np.stack([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1), np.stack([ca, bc, c], 1)],
                        axis=1).reshape(-1, 3, 2)
    return tris


def maze_walls(ox: float, oy: float, nx: int, ny: int, pitch: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Wall segments of a perfect maze of nx x ny cells (randomised depth-first
    search), cells ``pitch`` pixels apart, with the entrance at the bottom-left
    and the exit at the top-right left open.  Walls run through pixel centres
    (x + 0.5) so they rasterize to solid 1-pixel lines."""
    from .workloads import _maze_cells

    east, north = _maze_cells(nx, ny, seed)
    cy, cx = np.mgrid[0:ny, 0:nx]
    x = ox + 0.5 + cx * pitch
    y = oy + 0.5 + cy * pitch
    last = (cx == nx - 1) & (cy == ny - 1)               # the exit stays open
    walls = [  # (which cells, x0, y0, x1, y1) for the walls of every cell at once
        (((cx == nx - 1) | ~east) & ~last, x + pitch, y, x + pitch, y + pitch),    # east
        ((cy == ny - 1) | ~north, x, y + pitch, x + pitch, y + pitch),             # north
        ((cx == 0) & (cy != 0), x, y, x, y + pitch),                               # west border
        (cy == 0, x, y, x + pitch, y),                                             # south border
    ]
    segs = np.concatenate([np.stack([x0[m], y0[m], x1[m], y1[m]], axis=1) for m, x0, y0, x1, y1 in walls])
    a = segs.astype(np.float64).reshape(-1, 4)
    return a[:, :2], a[:, 2:]


# -- small validators ---------------------------------------------------------

def _only(table: dict, prefix: str, allowed: set[str]) -> None:
    for k in table:
        if k not in allowed:
            raise SceneError(prefix + k, f"unknown key; allowed here: {', '.join(sorted(allowed))}")


def _table(data, key, required=False) -> dict:
    if key not in data:
        if required:
            raise SceneError(key, "missing table")
        return {}
    if not isinstance(data[key], dict):
        raise SceneError(key, "must be a table")
    return data[key]


def _int(table, key, lo, hi, required=False, default=None) -> int:
    name = key.rsplit(".", 1)[-1]
    if name not in table:
        if required:
            raise SceneError(key, "missing")
        return default
    v = table[name]
    if isinstance(v, bool) or not isinstance(v, int):
        raise SceneError(key, f"must be an integer, got {v!r}")
    if not lo <= v <= hi:
        raise SceneError(key, f"must lie in [{lo}, {hi}], got {v}")
    return v


def _number(table, key, required=False, default=None) -> float:
    name = key.rsplit(".", 1)[-1]
    if name not in table:
        if required:
            raise SceneError(key, "missing")
        return default
    v = table[name]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SceneError(key, f"must be a finite number, got {v!r}")
    return float(v)


def _bool(table, key, default) -> bool:
    name = key.rsplit(".", 1)[-1]
    v = table.get(name, default)
    if not isinstance(v, bool):
        raise SceneError(key, f"must be true or false, got {v!r}")
    return v


def _numbers(v, key, n) -> list[float]:
    if not isinstance(v, list) or len(v) != n:
        raise SceneError(key, f"must be an array of {n} numbers, got {v!r}")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise SceneError(key, f"must hold finite numbers, got {x!r}")
        out.append(float(x))
    return out


def _points(v, key, minimum=1) -> np.ndarray:
    if not isinstance(v, list) or len(v) < minimum:
        raise SceneError(key, f"must be an array of at least {minimum} [x, y] points")
    return np.array([_numbers(p, f"{key}[{n}]", 2) for n, p in enumerate(v)], dtype=np.float64)


def _colour(v, key) -> tuple[int, int, int]:
    if isinstance(v, str):
        s = v.lstrip("#")
        if len(s) != 6 or any(c not in "0123456789abcdefABCDEF" for c in s):
            raise SceneError(key, f"must be '#rrggbb' or [r, g, b], got {v!r}")
        return (int(s[0:2], 16), int(s[2:4], 16), int(s[4:6], 16))
    if (not isinstance(v, list) or len(v) != 3
            or not all(isinstance(c, int) and not isinstance(c, bool) and 0 <= c <= 255 for c in v)):
        raise SceneError(key, f"must be [r, g, b] integers in 0..255 or '#rrggbb', got {v!r}")
    return (v[0], v[1], v[2])


def _rule(raw, key) -> str:
    from .stages.polyfill import RULES

    rule = raw.get("rule", "even-odd")
    if not isinstance(rule, str) or rule.lower() not in RULES:
        raise SceneError(key + ".rule", f"must be 'even-odd' or 'nonzero', got {rule!r}")
    return rule.lower()


# -- drawing --------------------------------------------------------------------

def resolve_variants(scene: Scene2D, choices: dict[str, str] | None = None, registry=None) -> dict:
    """Resolve, once, the variant of every stage the scene needs.

    ``choices`` maps a stage to ``ALGORITHM``, ``ALGORITHM@BACKEND`` or a full
    id; other stages get the registry default.  Choices for stages the scene
    does not use are an error (so a typo never silently does nothing).
    """
    from .registry import get_registry

    reg = registry or get_registry()
    choices = dict(choices or {})
    for stage in choices:
        reg.stage(stage)
    chain = {}
    for stage in scene.stages():
        v = reg.resolve(stage, choices.pop(stage)) if stage in choices else reg.default(stage)
        if not v.available:
            raise InputError("--use", f"variant {v.id} is unavailable: {v.unavailable_reason}")
        chain[stage] = v
    if choices:
        raise InputError("--use", f"the scene does not use stage(s) {', '.join(choices)} "
                                  f"(it uses: {', '.join(scene.stages()) or 'none'})")
    return chain


def render_scene(scene: Scene2D, chain: dict) -> np.ndarray:
    """Draw every item in order into a new (H, W, 3) uint8 frame buffer."""
    from .image import new_framebuffer
    from .stages import clip as clip_stage
    from .stages import line as line_stage
    from .stages import line_aa as line_aa_stage
    from .stages import polyfill as poly_stage
    from .stages import region_fill as region_stage
    from .stages.line import Segments
    from .stages.polyfill import Polygons

    fb = new_framebuffer(scene.width, scene.height, scene.background)
    for item in scene.items:
        colour = np.array(item.colour, dtype=np.uint8)
        if item.kind == "polygon":
            polys = (Polygons.from_triangles(item.triangles, item.rule, argument=item.key)
                     if item.triangles is not None
                     else Polygons.from_contours(item.polygons, item.rule, argument=item.key))
            poly_stage.draw(chain["polyfill"].implementation(), polys, fb, colour)
        elif item.kind == "lines":
            res = clip_stage.clip_window(chain["clip"].implementation(), item.p0, item.p1, scene.window)
            acc = res.accepted
            if acc.any():
                segs = Segments.from_window(res.p0[acc], res.p1[acc], argument=item.key)
                if item.antialiased:
                    line_aa_stage.draw(chain["line_aa"].implementation(), segs, fb, colour)
                else:
                    line_stage.draw(chain["line"].implementation(), segs, fb, colour)
        elif item.kind == "fill":
            region_stage.flood_fill(chain["region_fill"].implementation(), fb, item.seed, colour,
                                    item.connectivity, return_mask=False)
    return fb
