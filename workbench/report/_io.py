"""File helpers of the report: atomic writes and file-name slugs.

Every file of a report is written to ``NAME.tmp`` in the same folder and
renamed with :func:`os.replace`, so a reader (or an interrupted run) never
sees a half-written page or PNG.  File names are ASCII slugs of block keys
and variant ids, made unique within one report.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def copy_atomic(src: Path, dst: Path) -> Path:
    """Copy ``src`` to ``dst`` through a temporary file and ``os.replace``."""
    dst = Path(dst)
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = dst.with_name(dst.name + ".tmp")
    shutil.copyfile(src, tmp)
    os.replace(tmp, dst)
    return dst


def save_figure_atomic(fig, path: Path, dpi: int = 100) -> Path:
    """Save a matplotlib Figure as PNG through a temporary file and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    fig.savefig(tmp, format="png", dpi=dpi)  # the figures use constrained layout
    os.replace(tmp, path)
    return path


def slug(text: str) -> str:
    """An ASCII file-name fragment for ``text`` (runs of other characters become '-').

    >>> slug("line|random_segments|1000")
    'line-random_segments-1000'
    >>> slug("line/bresenham@reference")
    'line-bresenham-reference'
    >>> slug("")
    'x'
    """
    out = _UNSAFE.sub("-", text).strip("-.")
    return out or "x"


class Slugger:
    """Unique slugs: the same text always gets the same slug, different texts never share one.

    >>> s = Slugger()
    >>> s("a b"), s("a/b"), s("a b")
    ('a-b', 'a-b-2', 'a-b')
    """

    def __init__(self):
        self._by_text: dict[str, str] = {}
        self._used: set[str] = set()

    def __call__(self, text: str) -> str:
        if text in self._by_text:
            return self._by_text[text]
        base = slug(text)
        out, n = base, 1
        while out.lower() in self._used:
            n += 1
            out = f"{base}-{n}"
        self._used.add(out.lower())
        self._by_text[text] = out
        return out
