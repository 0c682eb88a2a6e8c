"""The results store: ``DIR/results.json`` (docs/results-schema.md), written atomically.

:func:`save` writes ``results.json.tmp``, flushes and fsyncs it, then
``os.replace``-s it over ``results.json`` (and fsyncs the folder), so a
crash or a kill at any moment leaves either the old complete file or the
new complete file, never a truncated one.  :func:`load` reads it back;
a missing file is an empty store, an unreadable one raises
:class:`~workbench.experiment.spec.ExperimentError` (it is never silently
overwritten).

Resume: every block stores its ``definition`` (stage, workload, size,
params, rows, repeats, warmup, time limit, seed, error limit, image flag).
:func:`reusable` tells whether a stored block may be kept for a new run:
it must be done and have the same definition (a block that failed as a
whole measured nothing, so it is simply run again).

>>> block_key("line", "random_segments", 1000)
'line|random_segments|1000'
"""

from __future__ import annotations

import json
import os
from pathlib import Path

SCHEMA = 1
RESULTS = "results.json"


def block_key(stage: str, workload: str, size: int) -> str:
    """The key of a block: ``stage|workload|size``."""
    return f"{stage}|{workload}|{size}"


def sweep_key(stage: str, workload: str, axis: str) -> str:
    """The key of a sweep: ``stage|workload|axis``."""
    return f"{stage}|{workload}|{axis}"


def load(out_dir) -> dict | None:
    """The stored results of ``out_dir``, or None when there are none."""
    from .spec import ExperimentError

    path = Path(out_dir) / RESULTS
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ExperimentError("--out", f"{path} exists but cannot be read as results ({exc}); "
                                       "move it away or choose another folder") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise ExperimentError("--out", f"{path} is not a schema-{SCHEMA} results store")
    return data


def save(out_dir, data: dict) -> Path:
    """Atomically (re)write ``out_dir/results.json`` with ``data``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RESULTS
    tmp = out / (RESULTS + ".tmp")
    text = json.dumps(_clean(data), indent=1, sort_keys=False, allow_nan=False, default=_jsonable)
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    try:
        fd = os.open(out, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:  # pragma: no cover - platforms without directory fsync
        pass
    return path


def _clean(obj):
    """A copy with non-finite floats (NaN, inf: not JSON) replaced by None."""
    if isinstance(obj, float):
        return obj if obj == obj and obj not in (float("inf"), float("-inf")) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def _jsonable(obj):
    """numpy scalars and tuples to JSON; anything else is a bug (TypeError)."""
    import numpy as np

    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


def reusable(stored: dict | None, definition: dict) -> bool:
    """May a stored block be kept instead of re-running ``definition``?"""
    return bool(stored) and stored.get("status") == "done" \
        and stored.get("definition") == json.loads(json.dumps(definition))
