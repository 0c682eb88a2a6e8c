"""Experiment definitions: parse and validate an experiment TOML file.

An experiment names what to measure (docs/results-schema.md, "experiment")::

    name = "mine"
    repeats = 5            # timed interleaved rounds per block
    warmup = 1             # untimed rounds after the first call
    time_limit_s = 60.0    # per call; a call past it is recorded as "timeout"
    seed = 0               # workload seed

    [[studies]]
    stage = "line"
    variants = "all"                   # or ["bresenham@numba", "line/dda@reference", "wu"]
    peers = "all"                      # or ["cv2.polylines"], or [] (default "all")
    error_limit = 2000                 # largest subsample scored exactly (default per stage)
    [[studies.workloads]]
    name = "random_segments"
    sizes = [1000, 10000]
    params = {mean_length = 300}
    reference_sizes = [1000]           # sizes where backend-"reference" variants run (default: all)
    image_sizes = [1000]               # sizes that save output images (default: the smallest)

    [[sweeps]]                         # scaling: cost against primitives / pixels
    stage = "polyfill"
    variants = ["scanline@numba"]
    workload = "random_triangles"
    axis = "primitives"                # sizes are counts
    sizes = [100, 1000, 10000, 100000]
    [[sweeps]]
    stage = "polyfill"
    variants = ["scanline@numba"]
    workload = "random_triangles"
    axis = "pixels"                    # a fixed count, a workload parameter varied
    size = 1000
    param = "radius"
    values = [2, 8, 32, 128]

``reference_sizes`` and ``image_sizes`` may also be given once for the
whole study (a workload's own value wins).  Workloads (size = number of
primitives, except ``maze``: the image side, at least 8, and
``lit_sphere``: the frame side) and their parameters, defaults filled in:
``line``, ``line_aa``: ``random_segments`` (mean_length, canvas); ``clip``:
``random_clip_segments``, ``random_homogeneous_segments``; ``polyfill``:
``random_triangles`` (radius), ``random_stars`` (points, radius, rule);
``triangulate``: ``star_shaped`` (vertices, radius); ``region_fill``:
``maze`` (corridor); ``tri_clip``: ``crossing``, ``icosphere`` (rounded
down to 20 * 4**s triangles); ``raster``: ``random_window_triangles``
(radius), ``icosphere_window``; ``hsr``: ``overlapping`` (radius);
``shade``: ``lit_sphere`` (the whole pipeline renders it).
Peers: :mod:`workbench.experiment.adapters`.

Variants are full ids, ``ALGORITHM@BACKEND`` or ``ALGORITHM`` (the fastest
available backend), or ``"all"`` (every available variant of the stage,
registry-driven; unavailable ones are listed in ``unavailable``).  The
stage's reference variant is put first.  Every error is an
:class:`ExperimentError` whose ``argument`` is the dotted key, e.g.
``studies[0].variants[2]: unknown variant ...``.

>>> from workbench.registry import get_registry
>>> e = parse_experiment({"studies": [{"stage": "line", "variants": ["bresenham@numba"],
...     "workloads": [{"name": "random_segments", "sizes": [10]}]}]}, get_registry())
>>> e["studies"][0]["variants"], e["repeats"]
(['line/bresenham@numba'], 5)
>>> parse_experiment({"repeats": 0}, get_registry())
Traceback (most recent call last):
...
workbench.experiment.spec.ExperimentError: repeats: must be an integer >= 1, got 0
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from ..errors import InputError, UnknownVariantError
from .adapters import ADAPTERS, ERROR_LIMIT

_TOP = {"name", "repeats", "warmup", "time_limit_s", "seed", "studies", "sweeps", "description"}
_STUDY = {"stage", "variants", "peers", "workloads", "reference_sizes", "image_sizes", "error_limit"}
_WORKLOAD = {"name", "sizes", "params", "reference_sizes", "image_sizes"}
_SWEEP = {"stage", "variants", "workload", "axis", "sizes", "params", "size", "param", "values", "repeats"}


class ExperimentError(InputError):
    """An experiment definition is malformed; ``argument`` is the dotted key."""


def _unknown_keys(d: dict, allowed: set, where: str) -> None:
    for k in d:
        if k not in allowed:
            raise ExperimentError(f"{where}{'.' if where else ''}{k}",
                                  f"unknown key; expected one of {', '.join(sorted(allowed))}")


def _int(d: dict, key: str, where: str, default=None, minimum: int = 0) -> int:
    v = d.get(key, default)
    name = f"{where}.{key}" if where else key
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise ExperimentError(name, f"must be an integer >= {minimum}, got {v!r}")
    return v


def _float(d: dict, key: str, where: str, default=None) -> float:
    v = d.get(key, default)
    name = f"{where}.{key}" if where else key
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
        raise ExperimentError(name, f"must be a positive number, got {v!r}")
    return float(v)


def _sizes(v, where: str, minimum: int = 0) -> list[int]:
    if not isinstance(v, list) or not v:
        raise ExperimentError(where, f"must be a non-empty list of integers, got {v!r}")
    for k, s in enumerate(v):
        if isinstance(s, bool) or not isinstance(s, int) or s < minimum:
            raise ExperimentError(f"{where}[{k}]", f"must be an integer >= {minimum}, got {s!r}")
    return list(v)


def _min_size(stage: str, workload: str) -> int:
    return ADAPTERS[stage].workloads[workload].min_size


def _table(v, where: str) -> dict:
    if not isinstance(v, dict):
        raise ExperimentError(where, f"must be a table, got {v!r}")
    return v


def _variants(reg, stage: str, spec, where: str) -> tuple[list[str], list[dict]]:
    """Variant ids (reference first) and the unavailable ones skipped by "all"."""
    unavailable = []
    if spec == "all":
        ids = []
        for v in reg.variants(stage=stage):
            if v.available:
                ids.append(v.id)
            else:
                unavailable.append({"id": v.id, "reason": v.unavailable_reason})
        if not ids:
            raise ExperimentError(where, f"stage {stage!r} has no available variant")
    elif isinstance(spec, list) and spec:
        ids = []
        for k, item in enumerate(spec):
            key = f"{where}[{k}]"
            if not isinstance(item, str):
                raise ExperimentError(key, f"must be a variant id string, got {item!r}")
            try:
                v = reg.resolve(stage, item)
            except UnknownVariantError as exc:
                raise ExperimentError(key, str(exc)) from None
            if not v.available:
                raise ExperimentError(key, f"variant {v.id} is unavailable: {v.unavailable_reason}")
            if v.id in ids:
                raise ExperimentError(key, f"variant {v.id} listed twice")
            ids.append(v.id)
    else:
        raise ExperimentError(where, f"must be \"all\" or a non-empty list of variant ids, got {spec!r}")
    ref = reg.stage(stage).reference
    if ref in ids:
        ids.remove(ref)
        ids.insert(0, ref)
    return ids, unavailable


def _stage(reg, d: dict, where: str) -> str:
    stage = d.get("stage")
    if not isinstance(stage, str):
        raise ExperimentError(f"{where}.stage", f"must be a stage name, got {stage!r}")
    try:
        reg.stage(stage)
    except UnknownVariantError as exc:
        raise ExperimentError(f"{where}.stage", str(exc)) from None
    if stage not in ADAPTERS:
        raise ExperimentError(f"{where}.stage", f"no experiment adapter for stage {stage!r}; "
                                                f"known: {', '.join(ADAPTERS)}")
    return stage


def _workload_name(stage: str, name, where: str) -> str:
    known = ADAPTERS[stage].workloads
    if name not in known:
        raise ExperimentError(where, f"unknown workload {name!r} for stage {stage!r}; known: {', '.join(known)}")
    return name


def _params(stage: str, workload: str, v, where: str) -> dict:
    p = _table(v if v is not None else {}, where)
    allowed = set(ADAPTERS[stage].workloads[workload].params)
    for k, val in p.items():
        if k not in allowed:
            raise ExperimentError(f"{where}.{k}", f"unknown parameter of workload {workload!r}; "
                                                  f"known: {', '.join(sorted(allowed)) or '(none)'}")
        if isinstance(val, bool) or not isinstance(val, (int, float, str)):
            raise ExperimentError(f"{where}.{k}", f"must be a number or string, got {val!r}")
    out = dict(ADAPTERS[stage].workloads[workload].params)   # defaults filled in
    out.update(p)
    return out


def parse_experiment(data: dict, registry) -> dict:
    """Validate a parsed TOML table and return the normalised experiment
    (every default filled in, variants resolved to ids).  An empty table is
    a valid experiment with nothing to run."""
    _table(data, "experiment")
    _unknown_keys(data, _TOP, "")
    name = data.get("name", "experiment")
    if not isinstance(name, str) or not name:
        raise ExperimentError("name", f"must be a non-empty string, got {name!r}")
    exp = {"name": name, "repeats": _int(data, "repeats", "", 5, 1), "warmup": _int(data, "warmup", "", 1, 0),
           "time_limit_s": _float(data, "time_limit_s", "", 60.0), "seed": _int(data, "seed", "", 0, 0),
           "studies": [], "sweeps": []}
    studies = data.get("studies", [])
    if not isinstance(studies, list):
        raise ExperimentError("studies", "must be an array of tables ([[studies]])")
    for s, st in enumerate(studies):
        where = f"studies[{s}]"
        st = _table(st, where)
        _unknown_keys(st, _STUDY, where)
        stage = _stage(registry, st, where)
        ids, unavailable = _variants(registry, stage, st.get("variants", "all"), f"{where}.variants")
        ad = ADAPTERS[stage]
        wls = st.get("workloads")
        if not isinstance(wls, list) or not wls:
            raise ExperimentError(f"{where}.workloads", "must be a non-empty array of tables ([[studies.workloads]])")
        workloads = []
        for w, wd in enumerate(wls):
            ww = f"{where}.workloads[{w}]"
            wd = _table(wd, ww)
            _unknown_keys(wd, _WORKLOAD, ww)
            wname = _workload_name(stage, wd.get("name"), f"{ww}.name")
            entry = {"name": wname, "sizes": _sizes(wd.get("sizes"), f"{ww}.sizes", _min_size(stage, wname)),
                     "params": _params(stage, wname, wd.get("params"), f"{ww}.params")}
            for key in ("reference_sizes", "image_sizes"):
                if key in wd:
                    entry[key] = _sizes(wd[key], f"{ww}.{key}")
                elif key in st:
                    entry[key] = _sizes(st[key], f"{where}.{key}")
                else:  # references everywhere; images at the workload's smallest size
                    entry[key] = list(entry["sizes"]) if key == "reference_sizes" else [min(entry["sizes"])]
            workloads.append(entry)
        peers_spec = st.get("peers", "all")
        if peers_spec == "all":
            peers = [p for p in ad.peers]
        elif isinstance(peers_spec, list):
            peers = []
            for k, p in enumerate(peers_spec):
                if p not in ad.peers:
                    raise ExperimentError(f"{where}.peers[{k}]", f"unknown peer {p!r} for stage {stage!r}; "
                                                                 f"known: {', '.join(ad.peers) or '(none)'}")
                peers.append(p)
        else:
            raise ExperimentError(f"{where}.peers", f"must be \"all\" or a list of peer names, got {peers_spec!r}")
        study = {"stage": stage, "variants": ids, "workloads": workloads, "peers": peers,
                 "error_limit": _int(st, "error_limit", where, ERROR_LIMIT[stage], 0)}
        # Peers that cannot run here (module or EGL missing) are listed with the reason.
        missing = {u["id"]: u for w in workloads for u in ad.unavailable_peers(w["name"]) if u["id"] in peers}
        unavailable = unavailable + list(missing.values())
        if unavailable:
            study["unavailable"] = unavailable
        exp["studies"].append(study)
    sweeps = data.get("sweeps", [])
    if not isinstance(sweeps, list):
        raise ExperimentError("sweeps", "must be an array of tables ([[sweeps]])")
    for s, sw in enumerate(sweeps):
        where = f"sweeps[{s}]"
        sw = _table(sw, where)
        _unknown_keys(sw, _SWEEP, where)
        stage = _stage(registry, sw, where)
        ids, _ = _variants(registry, stage, sw.get("variants", "all"), f"{where}.variants")
        wname = _workload_name(stage, sw.get("workload"), f"{where}.workload")
        axis = sw.get("axis", "primitives")
        params = _params(stage, wname, sw.get("params"), f"{where}.params")
        entry = {"stage": stage, "variants": ids, "workload": wname, "axis": axis, "params": params,
                 "repeats": _int(sw, "repeats", where, 3, 1)}
        if axis == "primitives":
            for k in ("size", "param", "values"):
                if k in sw:
                    raise ExperimentError(f"{where}.{k}", "only for axis = \"pixels\" (use sizes)")
            entry["sizes"] = _sizes(sw.get("sizes"), f"{where}.sizes", _min_size(stage, wname))
            entry["values"] = None
            entry["param"] = None
        elif axis == "pixels":
            if "sizes" in sw:
                raise ExperimentError(f"{where}.sizes", "axis \"pixels\" takes size, param and values")
            size = _int(sw, "size", where, None, _min_size(stage, wname))
            param = sw.get("param")
            if param not in ADAPTERS[stage].workloads[wname].params:
                raise ExperimentError(f"{where}.param", f"must name a parameter of workload {wname!r}: "
                                                        f"{', '.join(ADAPTERS[stage].workloads[wname].params)}")
            values = sw.get("values")
            if not isinstance(values, list) or len(values) < 2 or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and x > 0 for x in values):
                raise ExperimentError(f"{where}.values", f"must be a list of at least 2 positive numbers, got {values!r}")
            entry.update(sizes=[size] * len(values), param=param, values=list(values))
        else:
            raise ExperimentError(f"{where}.axis", f"must be \"primitives\" or \"pixels\", got {axis!r}")
        exp["sweeps"].append(entry)
    return exp


def default_path() -> Path:
    """The built-in default experiment (workbench/experiment/default.toml)."""
    return Path(str(resources.files("workbench.experiment").joinpath("default.toml")))


def load_experiment(path=None, registry=None) -> dict:
    """Read and validate an experiment file (None: the built-in default)."""
    from ..registry import get_registry

    reg = registry or get_registry()
    p = Path(path) if path is not None else default_path()
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ExperimentError("experiment", f"cannot read {p}: {exc.strerror or exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ExperimentError("experiment", f"{p}: not valid TOML: {exc}") from None
    data.setdefault("name", p.stem)
    return parse_experiment(data, reg)
