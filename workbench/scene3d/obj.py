"""Wavefront OBJ files to :class:`~workbench.scene3d.model.Mesh` (polygonal
subset).

Supported statements (one per line; ``#`` starts a comment; a trailing
backslash continues a line):

* ``v x y z [w]``: a position (divided by w when given; w must be non-zero);
* ``vn x y z``: a normal; ``vt u [v [w]]``: a texture coordinate (u, v);
* ``f`` with corners ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn``: a polygon
  of 3 or more corners, fanned from its first corner into counter-
  clockwise-preserving triangles (v0, v_k, v_k+1) (OBJ faces are
  counter-clockwise seen from the front);
* ``l v1 v2 ...`` (``v/vt`` corners allowed): a polyline, one segment per
  consecutive pair; ``p v1 v2 ...``: points;
* indices are 1-based; negative indices count back from the latest
  element (-1 is the last ``v`` read so far);
* ``o``, ``g``, ``s``, ``mtllib``, ``usemtl`` are accepted and ignored
  (materials come from the scene file).

Each distinct (v, vt, vn) triple used by a face becomes one mesh vertex,
so seams in normals or texture coordinates split vertices.  Normals: when
every face corner names a ``vn`` they are used (normalised; a zero ``vn``
is an error); otherwise all normals are computed from the faces
(:func:`~workbench.scene3d.meshes.vertex_normals`).  Vertices used only by
``l`` and ``p`` statements get a zero normal.  ``uv`` is set when
every face corner names a ``vt``.

Errors are :class:`~workbench.errors.InputError` whose argument is
``FILE:LINE`` (e.g. ``cube.obj:12: face index 9 out of range (8
vertices)``): unknown statements (curves and surfaces are not supported),
malformed numbers, a face of fewer than 3 corners, an index of 0 or out of
range, mixing corner forms within one face.  An empty file (no faces,
lines or points) is an error too.  Complexity: O(file size); Python-level
parsing (OBJ files here are small; meshes that must be large are
generated).

>>> import tempfile, os
>>> with tempfile.NamedTemporaryFile("w", suffix=".obj", delete=False) as f:
...     _ = f.write("v 0 0 0\\nv 1 0 0\\nv 1 1 0\\nv 0 1 0\\nf 1 2 3 -1\\n")
>>> m = load_obj(f.name); os.unlink(f.name)
>>> m.triangles.tolist()
[[0, 1, 2], [0, 2, 3]]
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import InputError
from .meshes import vertex_normals
from .model import Mesh

__all__ = ["load_obj", "parse_obj"]

_IGNORED = {"o", "g", "s", "mtllib", "usemtl"}


def load_obj(path, name: str | None = None) -> Mesh:
    """Read an OBJ file (see the module docstring); errors name ``file:line``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(str(path), f"cannot read OBJ file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise InputError(str(path), f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return parse_obj(text, source=path.name, name=name or path.stem)


def _floats(fields, count_lo, count_hi, where, what):
    if not count_lo <= len(fields) <= count_hi:
        want = str(count_lo) if count_lo == count_hi else f"{count_lo} to {count_hi}"
        raise InputError(where, f"'{what}' needs {want} numbers, got {len(fields)}")
    try:
        vals = [float(x) for x in fields]
    except ValueError:
        raise InputError(where, f"'{what}': not a number in {' '.join(fields)!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise InputError(where, f"'{what}': numbers must be finite, got {' '.join(fields)!r}")
    return vals


def _index(token: str, count: int, where: str, what: str) -> int:
    try:
        k = int(token)
    except ValueError:
        raise InputError(where, f"{what} index {token!r} is not an integer") from None
    if k == 0:
        raise InputError(where, f"{what} index 0 is invalid (OBJ indices start at 1; negative count back)")
    i = k - 1 if k > 0 else count + k
    if not 0 <= i < count:
        raise InputError(where, f"{what} index {k} out of range ({count} {what}s so far)")
    return i


def parse_obj(text: str, source: str = "<obj>", name: str = "obj") -> Mesh:
    """Parse OBJ text; ``source`` names the file in errors."""
    v, vn, vt = [], [], []
    corners: dict[tuple[int, int, int], int] = {}
    keys: list[tuple[int, int, int]] = []
    tris: list[tuple[int, int, int]] = []
    segs: list[tuple[int, int]] = []
    pts: list[int] = []
    all_vn = all_vt = True
    lines = text.splitlines()
    lineno = 0
    while lineno < len(lines):
        first = lineno + 1
        raw = lines[lineno]
        lineno += 1
        while raw.rstrip().endswith("\\") and lineno < len(lines):
            raw = raw.rstrip()[:-1] + " " + lines[lineno]
            lineno += 1
        where = f"{source}:{first}"
        fields = raw.split("#", 1)[0].split()
        if not fields:
            continue
        kw, args = fields[0], fields[1:]
        if kw == "v":
            x = _floats(args, 3, 4, where, "v")
            if len(x) == 4:
                if x[3] == 0:
                    raise InputError(where, "'v' weight w must be non-zero")
                x = [x[0] / x[3], x[1] / x[3], x[2] / x[3]]
            v.append(x)
        elif kw == "vn":
            vn.append(_floats(args, 3, 3, where, "vn"))
        elif kw == "vt":
            t = _floats(args, 1, 3, where, "vt")
            vt.append((t + [0.0])[:2])
        elif kw in ("f", "l", "p"):
            minimum = {"f": 3, "l": 2, "p": 1}[kw]
            if len(args) < minimum:
                raise InputError(where, f"'{kw}' needs at least {minimum} corners, got {len(args)}")
            ids, form = [], None
            for tok in args:
                parts = tok.split("/")
                if len(parts) > 3 or parts[0] == "" or (kw != "f" and len(parts) == 3):
                    raise InputError(where, f"malformed corner {tok!r} in '{kw}'")
                shape = tuple(p != "" for p in parts)
                if form is None:
                    form = shape
                elif shape != form:
                    raise InputError(where, f"corner {tok!r} mixes forms with the face's first corner")
                vi = _index(parts[0], len(v), where, "vertex")
                ti = _index(parts[1], len(vt), where, "texture coordinate") if len(parts) > 1 and parts[1] else -1
                ni = _index(parts[2], len(vn), where, "normal") if len(parts) > 2 and parts[2] else -1
                if kw == "f":
                    all_vt &= ti >= 0
                    all_vn &= ni >= 0
                key = (vi, ti, ni)
                if key not in corners:
                    corners[key] = len(keys)
                    keys.append(key)
                ids.append(corners[key])
            if kw == "f":
                tris.extend((ids[0], ids[k], ids[k + 1]) for k in range(1, len(ids) - 1))
            elif kw == "l":
                segs.extend(zip(ids[:-1], ids[1:]))
            else:
                pts.extend(ids)
        elif kw in _IGNORED:
            continue
        else:
            raise InputError(where, f"unsupported OBJ statement {kw!r} (supported: v, vn, vt, f, l, p, "
                                    "o, g, s, mtllib, usemtl)")
    if not (tris or segs or pts):
        raise InputError(source, "no faces, lines or points")
    k = np.array(keys, dtype=np.int64).reshape(-1, 3)
    positions = np.array(v, dtype=np.float64).reshape(-1, 3)[k[:, 0]]
    triangles = np.array(tris, dtype=np.int64).reshape(-1, 3)
    normals = None
    if tris and all_vn:
        normals = np.zeros((len(k), 3))
        have = k[:, 2] >= 0
        normals[have] = np.array(vn, dtype=np.float64).reshape(-1, 3)[k[have, 2]]
        ln = np.linalg.norm(normals, axis=1)
        bad = np.flatnonzero(~(ln > 0) & have)
        if bad.size:
            raise InputError(source, f"normal vn {int(k[bad[0], 2]) + 1} has zero length")
        normals[have] /= ln[have, None]
    elif tris:
        normals = vertex_normals(positions, triangles)
    uv = None
    if tris and all_vt and vt:
        uv = np.zeros((len(k), 2))
        have = k[:, 1] >= 0
        uv[have] = np.array(vt, dtype=np.float64)[k[have, 1]]
    return Mesh(positions=positions, triangles=triangles,
                lines=np.array(segs, dtype=np.int64).reshape(-1, 2),
                points=np.array(pts, dtype=np.int64), normals=normals, uv=uv, name=name)
