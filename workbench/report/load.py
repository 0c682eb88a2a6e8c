"""Read and validate the inputs of a report.

Two kinds of input:

* the results store of ``workbench compare`` (``DIR/results.json``, schema 1,
  docs/results-schema.md), read by :func:`load_results`;
* pytest-benchmark JSON files (``pytest benchmarks --benchmark-json=F``),
  read by :func:`load_benchmarks` and mapped to (group, name, stats) rows.

Validation is structural and strict where the report depends on a field
(block and row shapes, statuses, times of ``ok`` rows), lenient elsewhere:
optional sections (``machine``, ``versions``, ``sweeps`` ...) default to
empty, unknown keys are kept and ignored, so a newer runner that adds fields
still reports.  Any problem raises :class:`ReportInputError` (an
:class:`~workbench.errors.InputError`) naming the file and the dotted key,
never a ``KeyError`` or ``TypeError`` traceback.

Cost: one JSON parse and a pass over every row, O(rows + repeats).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import InputError

ROW_STATUSES = ("ok", "failed", "timeout", "malformed")
ROW_KINDS = ("variant", "peer")
BLOCK_STATUSES = ("done", "failed")
SCHEMA = 1


class ReportInputError(InputError):
    """A results or benchmark file that the report cannot read.

    ``argument`` is the file's path; ``problem`` names the key (dotted, e.g.
    ``blocks["line|random_segments|1000"].rows["line/dda@numba"].median_s``)
    and what is wrong with it.
    """

    def __init__(self, path, problem: str, key: str | None = None):
        self.path = str(path)
        self.key = key
        super().__init__(self.path, f"{key}: {problem}" if key else problem)


# --------------------------------------------------------------------------- data


@dataclass
class Row:
    """One row of a block: a variant or a peer measured on the block's workload."""

    id: str
    kind: str
    status: str
    message: str = ""
    first_call_s: float | None = None
    times_s: list[float] = field(default_factory=list)
    median_s: float | None = None
    min_s: float | None = None
    max_s: float | None = None
    ratio: float | None = None
    error: dict[str, Any] = field(default_factory=dict)
    primary_error: float | None = None
    image: str | None = None

    @property
    def ok(self) -> bool:
        """True when the row ran and has a median time."""
        return self.status == "ok" and self.median_s is not None


@dataclass
class Block:
    """One (stage, workload, size) block: the unit of paired timing."""

    key: str
    stage: str
    workload: str
    size: Any
    status: str
    reference: str | None
    rows: dict[str, Row]
    params: dict[str, Any] = field(default_factory=dict)
    work: dict[str, Any] = field(default_factory=dict)
    where: str = ""
    finished: str = ""
    message: str = ""

    @property
    def reference_row(self) -> Row | None:
        """The reference's row, or None where the block has none."""
        return self.rows.get(self.reference) if self.reference else None


@dataclass
class Sweep:
    """A scaling sweep: per variant, (size, measures..., median_s) points and fitted slopes."""

    key: str
    stage: str
    workload: str
    axis: str
    points: dict[str, list[dict[str, Any]]]
    slopes: dict[str, dict[str, float]]


@dataclass
class Results:
    """A validated results store; ``base`` is the folder image paths are relative to."""

    path: Path
    base: Path
    experiment: dict[str, Any]
    machine: dict[str, Any]
    versions: dict[str, Any]
    git_commit: str | None
    settings: dict[str, Any]
    blocks: dict[str, Block]
    sweeps: dict[str, Sweep]

    def stages(self) -> list[str]:
        """The stages of the blocks, in first-seen order."""
        return list(dict.fromkeys(b.stage for b in self.blocks.values()))


@dataclass
class BenchRow:
    """One pytest-benchmark benchmark: a (group, name, stats) row."""

    group: str
    name: str
    fullname: str
    stats: dict[str, float]
    extra_info: dict[str, Any] = field(default_factory=dict)

    @property
    def median_s(self) -> float:
        """The median of the timed rounds, in seconds."""
        return self.stats["median"]


@dataclass
class BenchGroup:
    """The rows of one benchmark group, in the file's order, and where they came from."""

    name: str
    source: Path
    rows: list[BenchRow]
    machine: dict[str, Any] = field(default_factory=dict)
    commit: dict[str, Any] = field(default_factory=dict)
    datetime: str = ""

    @property
    def reference(self) -> BenchRow:
        """The group's reference row: the first whose name contains '@reference', else the first row."""
        for row in self.rows:
            if "@reference" in row.name:
                return row
        return self.rows[0]


# --------------------------------------------------------------------------- helpers


def _read_json(path: Path, what: str) -> Any:
    if not path.exists():
        raise ReportInputError(path, f"no such {what} file")
    if not path.is_file():
        raise ReportInputError(path, f"not a file (expected a {what} JSON file)")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ReportInputError(path, f"cannot read: {exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ReportInputError(path, f"not valid JSON: line {exc.lineno} column {exc.colno}: {exc.msg}") from None


class _Checker:
    """Type checks that raise ReportInputError with the file and dotted key."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, problem: str):
        raise ReportInputError(self.path, problem, key)

    def obj(self, value, key: str, optional: bool = False) -> dict:
        if value is None and optional:
            return {}
        if not isinstance(value, dict):
            self.fail(key, f"expected an object, got {_describe(value)}")
        return value

    def text(self, value, key: str, optional: bool = False) -> str | None:
        if value is None and optional:
            return None
        if not isinstance(value, str):
            self.fail(key, f"expected a string, got {_describe(value)}")
        return value

    def number(self, value, key: str, optional: bool = True, nonnegative: bool = False) -> float | None:
        if value is None and optional:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(key, f"expected a finite number{' or null' if optional else ''}, got {_describe(value)}")
        if nonnegative and value < 0:
            self.fail(key, f"expected a number >= 0, got {value!r}")
        return float(value)

    def choice(self, value, key: str, choices) -> str:
        if value not in choices:
            self.fail(key, f"expected one of {', '.join(map(repr, choices))}, got {_describe(value)}")
        return value


def _describe(value) -> str:
    text = repr(value)
    return f"{type(value).__name__} {text if len(text) <= 40 else text[:37] + '...'}"


def _key(prefix: str, name: str) -> str:
    return f"{prefix}[{json.dumps(name)}]"


# --------------------------------------------------------------------------- results


def resolve_results_path(path) -> Path:
    """``path`` itself, or ``path/results.json`` when ``path`` is a folder."""
    path = Path(path)
    return path / "results.json" if path.is_dir() else path


def load_results(path) -> Results:
    """Read and validate a results store (schema 1).

    Parameters
    ----------
    path : str or Path
        ``results.json`` or the folder holding it (``workbench compare --out DIR``).

    Returns
    -------
    Results
        Blocks and rows as dataclasses; image paths stay relative to
        ``Results.base`` (the file's folder).

    Raises
    ------
    ReportInputError
        Missing file, invalid JSON, another schema, or a malformed block,
        row or sweep (the message names the key).  A store with no blocks is
        valid (an experiment that has not finished a block yet).
    """
    path = resolve_results_path(path)
    data = _read_json(path, "results")
    c = _Checker(path)
    c.obj(data, "(top level)")
    if "schema" not in data:
        c.fail("schema", "missing: not a results store of `workbench compare`")
    if data["schema"] != SCHEMA:
        c.fail("schema", f"unsupported schema {data['schema']!r} (this report reads schema {SCHEMA})")
    experiment = c.obj(data.get("experiment"), "experiment", optional=True)
    machine = c.obj(data.get("machine"), "machine", optional=True)
    versions = c.obj(data.get("versions"), "versions", optional=True)
    settings = c.obj(data.get("settings"), "settings", optional=True)
    git_commit = c.text(data.get("git_commit"), "git_commit", optional=True)
    if "blocks" not in data:
        c.fail("blocks", "missing")
    blocks = {}
    for bkey, raw in c.obj(data["blocks"], "blocks").items():
        blocks[bkey] = _block(c, bkey, raw)
    sweeps = {}
    for skey, raw in c.obj(data.get("sweeps"), "sweeps", optional=True).items():
        sweeps[skey] = _sweep(c, skey, raw)
    return Results(path=path, base=path.parent, experiment=experiment, machine=machine, versions=versions,
                   git_commit=git_commit, settings=settings, blocks=blocks, sweeps=sweeps)


def _block(c: _Checker, bkey: str, raw) -> Block:
    k = _key("blocks", bkey)
    raw = c.obj(raw, k)
    for name in ("stage", "workload", "status"):
        if name not in raw:
            c.fail(f"{k}.{name}", "missing")
    stage = c.text(raw["stage"], f"{k}.stage")
    workload = c.text(raw["workload"], f"{k}.workload")
    status = c.choice(raw["status"], f"{k}.status", BLOCK_STATUSES)
    reference = c.text(raw.get("reference"), f"{k}.reference", optional=True)
    rows = {}
    for rid, rraw in c.obj(raw.get("rows"), f"{k}.rows", optional=True).items():
        rows[rid] = _row(c, f"{k}.rows[{json.dumps(rid)}]", rid, rraw)
    return Block(key=bkey, stage=stage, workload=workload, size=raw.get("size"), status=status,
                 reference=reference, rows=rows,
                 params=c.obj(raw.get("params"), f"{k}.params", optional=True),
                 work=c.obj(raw.get("work"), f"{k}.work", optional=True),
                 where=str(raw.get("where") or ""), finished=str(raw.get("finished") or ""),
                 message=str(raw.get("message") or ""))


def _row(c: _Checker, k: str, rid: str, raw) -> Row:
    raw = c.obj(raw, k)
    if "status" not in raw:
        c.fail(f"{k}.status", "missing")
    status = c.choice(raw["status"], f"{k}.status", ROW_STATUSES)
    kind = c.choice(raw.get("kind", "variant"), f"{k}.kind", ROW_KINDS)
    times = raw.get("times_s") or []
    if not isinstance(times, list):
        c.fail(f"{k}.times_s", f"expected a list of numbers, got {_describe(times)}")
    times = [c.number(t, f"{k}.times_s[{i}]", optional=False, nonnegative=True) for i, t in enumerate(times)]
    lenient = {}
    for name in ("first_call_s", "ratio", "primary_error"):
        v = raw.get(name)
        # NaN or infinity where the runner could not compute a value: read as null (not timed/scored).
        lenient[name] = None if isinstance(v, float) and not math.isfinite(v) else v
    num = {name: c.number(lenient[name] if name in lenient else raw.get(name), f"{k}.{name}", nonnegative=True)
           for name in ("first_call_s", "median_s", "min_s", "max_s", "ratio", "primary_error")}
    if status == "ok" and num["median_s"] is None:
        if not times:
            c.fail(f"{k}.median_s", "missing for a row with status 'ok' (and no times_s to compute it from)")
        srt = sorted(times)
        n = len(srt)
        num["median_s"] = srt[n // 2] if n % 2 else 0.5 * (srt[n // 2 - 1] + srt[n // 2])
    if num["median_s"] is not None:
        if num["min_s"] is None:
            num["min_s"] = min(times) if times else num["median_s"]
        if num["max_s"] is None:
            num["max_s"] = max(times) if times else num["median_s"]
    image = c.text(raw.get("image"), f"{k}.image", optional=True)
    error = c.obj(raw.get("error"), f"{k}.error", optional=True)
    message = c.text(raw.get("message") or "", f"{k}.message")
    return Row(id=rid, kind=kind, status=status, message=message, times_s=times, error=error,
               image=image or None, **num)


def _sweep(c: _Checker, skey: str, raw) -> Sweep:
    k = _key("sweeps", skey)
    raw = c.obj(raw, k)
    points = {}
    for vid, pts in c.obj(raw.get("points"), f"{k}.points", optional=True).items():
        pk = f"{k}.points[{json.dumps(vid)}]"
        if not isinstance(pts, list):
            c.fail(pk, f"expected a list of points, got {_describe(pts)}")
        clean = []
        for i, p in enumerate(pts):
            p = c.obj(p, f"{pk}[{i}]")
            if p.get("median_s") is None:
                continue  # a size that failed or timed out: no point to plot
            c.number(p["median_s"], f"{pk}[{i}].median_s", optional=False, nonnegative=True)
            clean.append(p)
        points[vid] = clean
    slopes = {}
    for vid, s in c.obj(raw.get("slopes"), f"{k}.slopes", optional=True).items():
        sk = f"{k}.slopes[{json.dumps(vid)}]"
        s = c.obj(s, sk, optional=True)
        slopes[vid] = {m: v for m, v in ((m, c.number(v, f"{sk}.{m}")) for m, v in s.items()) if v is not None}
    return Sweep(key=skey, stage=str(raw.get("stage") or skey.split("|")[0]),
                 workload=str(raw.get("workload") or ""), axis=str(raw.get("axis") or "size"),
                 points=points, slopes=slopes)


# --------------------------------------------------------------------------- pytest-benchmark


def load_benchmarks(path) -> list[BenchGroup]:
    """Read a pytest-benchmark JSON file into groups of (group, name, stats) rows.

    Benchmarks without a group go to the group ``"(no group)"``; groups keep
    the file's order.  A file with an empty ``benchmarks`` list gives no
    groups.

    Raises
    ------
    ReportInputError
        Missing file, invalid JSON, no ``benchmarks`` list, or a benchmark
        without a name or with non-numeric ``stats`` min/median/max.
    """
    path = Path(path)
    data = _read_json(path, "pytest-benchmark")
    c = _Checker(path)
    c.obj(data, "(top level)")
    if not isinstance(data.get("benchmarks"), list):
        c.fail("benchmarks", "missing or not a list: not a pytest-benchmark JSON file "
                             "(write one with `pytest benchmarks --benchmark-json=FILE`)")
    groups: dict[str, BenchGroup] = {}
    machine = data.get("machine_info") if isinstance(data.get("machine_info"), dict) else {}
    commit = data.get("commit_info") if isinstance(data.get("commit_info"), dict) else {}
    for i, raw in enumerate(data["benchmarks"]):
        k = f"benchmarks[{i}]"
        raw = c.obj(raw, k)
        name = c.text(raw.get("name"), f"{k}.name")
        group = c.text(raw.get("group"), f"{k}.group", optional=True) or "(no group)"
        stats = c.obj(raw.get("stats"), f"{k}.stats")
        clean = {}
        for s in ("min", "max", "median", "mean", "stddev", "iqr", "rounds", "iterations", "ops"):
            if s in stats:
                v = c.number(stats[s], f"{k}.stats.{s}", optional=s not in ("min", "max", "median"))
                if v is not None:
                    clean[s] = v
        for s in ("min", "max", "median"):
            if s not in clean:
                c.fail(f"{k}.stats.{s}", "missing")
        extra = raw.get("extra_info") if isinstance(raw.get("extra_info"), dict) else {}
        if group not in groups:
            groups[group] = BenchGroup(name=group, source=path, rows=[], machine=machine, commit=commit,
                                       datetime=str(data.get("datetime") or ""))
        groups[group].rows.append(BenchRow(group=group, name=name, fullname=str(raw.get("fullname") or name),
                                           stats=clean, extra_info=extra))
    return list(groups.values())
