"""The experiment runner: the grid of blocks, block workers, failures, resume, Dask.

Grid
    For every study (one stage), every workload and size is one **block**:
    all the study's variants (backend-``reference`` variants only at the
    study's ``reference_sizes``) and the peers that apply, timed in paired
    interleaved rounds (:mod:`workbench.experiment.child`) and scored
    against the stage's exact reference.  Every sweep point is a block
    too (no scoring, no images), stored under ``sweep_blocks`` and fitted
    into ``sweeps``.  A block's **reference row** is the stage's reference
    variant when it runs in the block; otherwise (sizes too large for the
    readable reference) the fastest backend of the reference's algorithm,
    else the first variant; ``ratio`` is relative to it and the block
    names it in ``reference``.

Failures
    Each block runs in a fresh child process (``python -m
    workbench.experiment.child``) that streams one event per call.  A row
    that raises is ``failed``, one whose output fails the stage's
    ``check()`` is ``malformed``; both drop out of the block, which goes
    on.  A call that passes ``time_limit_s`` (numba code cannot be
    interrupted) gets the child killed: the row is recorded as
    ``timeout`` and the block's other rows are re-run, from scratch so
    their rounds stay interleaved, in a fresh child without it.  A child
    that dies (a crash in native code) marks its running row ``failed``
    the same way.  A block whose input cannot be built is ``failed``.

Resume
    The store is rewritten atomically after every block
    (:mod:`workbench.experiment.store`).  A rerun with the same folder
    keeps every finished block whose definition is unchanged and runs the
    rest; blocks no longer in the experiment move to ``retired_blocks``.

Scale-out
    With ``workers=N`` a :class:`distributed.LocalCluster` (N one-thread
    worker processes) runs whole blocks, so ratios stay paired; with
    ``cluster=ADDRESS`` an existing scheduler does.  The client gathers
    block results as they complete and this process writes the store and
    the images; errors do not depend on where a block ran.
"""

from __future__ import annotations

import base64
import datetime as _dt
import json
import os
import platform
import selectors
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from . import store
from .adapters import adapter
from .timing import loglog_slope, ratio, summarise

#: Seconds a child may take before its first event and to build its input.
SETUP_LIMIT_S = 120.0


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def _block_reference(stage_ref: str, variants: list[str]) -> str | None:
    if not variants:
        return None
    if stage_ref in variants:
        return stage_ref
    algo = stage_ref.split("/", 1)[-1].split("@", 1)[0]
    same = [v for v in variants if v.split("/", 1)[-1].split("@", 1)[0] == algo]
    rank = {"numba": 0, "opencl": 1}
    same.sort(key=lambda v: rank.get(v.rsplit("@", 1)[-1], 2))
    return same[0] if same else variants[0]


def plan(experiment: dict, registry) -> tuple[list[dict], list[dict]]:
    """The block definitions and the sweep-point definitions of an experiment."""
    blocks, points = [], []
    common = {k: experiment[k] for k in ("warmup", "time_limit_s", "seed")}
    for st in experiment["studies"]:
        stage = st["stage"]
        ad = adapter(stage)
        ref = registry.stage(stage).reference
        for w in st["workloads"]:
            for size in w["sizes"]:
                variants = [v for v in st["variants"]
                            if size in w["reference_sizes"] or registry.get(v).backend != "reference"]
                peers = [p for p in st["peers"] if p in ad.available_peers(w["name"])]
                d = {"kind": "block", "key": store.block_key(stage, w["name"], size), "stage": stage,
                     "workload": w["name"], "size": size, "params": w["params"], "variants": variants,
                     "peers": peers, "repeats": experiment["repeats"], **common,
                     "error_limit": st["error_limit"], "image": size in w["image_sizes"],
                     "reference": _block_reference(ref, variants)}
                blocks.append(d)
    for sw in experiment["sweeps"]:
        skey = store.sweep_key(sw["stage"], sw["workload"], sw["axis"])
        for i, size in enumerate(sw["sizes"]):
            params = dict(sw["params"])
            label = str(size)
            if sw["param"]:
                params[sw["param"]] = sw["values"][i]
                label = f"{sw['param']}={sw['values'][i]}"
            points.append({"kind": "sweep", "key": f"{skey}|{label}", "sweep": skey, "stage": sw["stage"],
                           "workload": sw["workload"], "size": size, "params": params,
                           "variants": sw["variants"], "peers": [], "repeats": sw["repeats"], **common,
                           "error_limit": 0, "image": False, "reference": sw["variants"][0]})
    return blocks, points


# -- one block ----------------------------------------------------------------------

def _new_row(kind: str) -> dict:
    return {"kind": kind, "status": "ok", "message": "", "load_s": None, "first_call_s": None, "times_s": [],
            "median_s": None, "min_s": None, "max_s": None, "ratio": None, "error": None,
            "primary_error": None, "error_subsample": None, "image": None}


def _attempt(defn: dict, exclude: list[str], plugins, sys_path, rows: dict, info: dict) -> tuple[str, str | None, str]:
    """One child process over the block's rows not in ``exclude``.

    Fills ``rows`` and ``info`` from the events; returns (outcome, row, text):
    outcome "done", "timeout" (row ran past the limit), "died" (the child
    exited mid-call), or "block_failed"."""
    limit = float(defn["time_limit_s"])
    req = json.dumps({"block": defn, "exclude": exclude, "plugins": list(plugins), "sys_path": list(sys_path)})
    with tempfile.TemporaryFile() as err:
        proc = subprocess.Popen([sys.executable, "-m", "workbench.experiment.child"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=err,
                                start_new_session=True)  # Ctrl-C reaches the parent only; it kills us
        try:
            proc.stdin.write(req.encode())
            proc.stdin.close()
            fd = proc.stdout.fileno()
            sel = selectors.DefaultSelector()
            sel.register(fd, selectors.EVENT_READ)
            buf = b""
            deadline = time.monotonic() + SETUP_LIMIT_S + limit
            current: tuple[str, str] | None = None
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    proc.kill()
                    proc.wait()
                    if current is None:
                        return "block_failed", None, "building the block's input exceeded the setup limit"
                    return "timeout", current[0], (f"exceeded the time limit of {limit:g} s "
                                                   f"in its {current[1]} call")
                if not sel.select(left):
                    continue
                chunk = os.read(fd, 1 << 16)
                if not chunk:
                    break
                buf += chunk
                *lines, buf = buf.split(b"\n")
                for line in lines:
                    if not line.strip():
                        continue
                    ev = json.loads(line)
                    kind = ev["ev"]
                    deadline = time.monotonic() + limit
                    rid = ev.get("row")
                    if kind == "setup":
                        deadline = time.monotonic() + SETUP_LIMIT_S + limit
                        current = None
                    elif kind == "work":
                        info["work"] = ev["work"]
                    elif kind == "begin":
                        current = (rid, ev["phase"])
                    elif kind == "load":
                        rows[rid]["load_s"] = ev["t"]
                    elif kind == "first":
                        rows[rid]["first_call_s"] = ev["t"]
                    elif kind == "time":
                        rows[rid]["times_s"].append(ev["t"])
                    elif kind == "fail":
                        rows[rid].update(status=ev["status"], message=ev["message"])
                        current = None
                    elif kind == "error":
                        rows[rid].update(error=ev["error"], primary_error=ev["primary"],
                                         error_subsample=ev["subsample"])
                        info["error_subsample"] = ev["subsample"]
                    elif kind == "image":
                        rows[rid]["image_png"] = ev["png"]
                    elif kind == "image_failed":
                        rows[rid]["image_message"] = ev["message"]
                    elif kind == "block_failed":
                        _reap(proc)
                        return "block_failed", None, ev["message"]
                    elif kind == "done":
                        _reap(proc)
                        return "done", None, ""
            code = proc.wait()
            err.seek(0)
            tail = err.read().decode(errors="replace").strip().splitlines()[-3:]
            text = f"the worker process died (exit code {code})" + (": " + " | ".join(tail) if tail else "")
            if current is None:
                return "block_failed", None, text
            return "died", current[0], text + f" during its {current[1]} call"
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def failed_block(defn: dict, message: str, where: str) -> dict:
    """The stored form of a block that could not run at all (every row failed)."""
    rows = {rid: dict(_new_row(kind), status="failed", message=message)
            for kind, ids in (("variant", defn["variants"]), ("peer", defn["peers"])) for rid in ids}
    return {"stage": defn["stage"], "workload": defn["workload"], "size": defn["size"], "params": defn["params"],
            "status": "failed", "message": message, "reference": defn["reference"], "work": None,
            "where": where, "started": _now(), "finished": _now(), "wall_s": 0.0, "attempts": 0,
            "error_subsample": None, "definition": defn, "rows": rows}


def _reap(proc, grace_s: float = 10.0) -> None:
    """Wait for a worker that said it is finished; kill it if it lingers."""
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def execute(defn: dict, plugins=(), sys_path=(), where: str | None = None) -> dict:
    """Run one block (or sweep point) to completion and return its stored form.

    Rows that time out or kill their process are recorded and left out of a
    fresh attempt of the rest (see the module docstring).  Row images come
    back base64-encoded under ``image_png`` for the caller to write.
    """
    if where is None:
        try:
            from distributed import get_worker

            where = get_worker().address
        except (ImportError, ValueError):
            where = "local"
    started = _now()
    t0 = time.perf_counter()
    final: dict[str, dict] = {}
    attempts = 0
    info: dict = {}
    while True:
        attempts += 1
        rows = {rid: _new_row("variant") for rid in defn["variants"]}
        rows.update({p: _new_row("peer") for p in defn["peers"]})
        for rid, row in final.items():
            rows[rid] = row
        outcome, bad, text = _attempt(defn, sorted(final), plugins, sys_path, rows, info)
        # rows that failed or came out malformed in this attempt are final too
        for rid, row in rows.items():
            if row["status"] in ("failed", "malformed") and rid not in final:
                final[rid] = row
        if outcome in ("timeout", "died"):
            rows[bad].update(status="timeout" if outcome == "timeout" else "failed", message=text)
            final[bad] = rows[bad]
            if any(r not in final for r in rows):
                continue
        break
    block = {"stage": defn["stage"], "workload": defn["workload"], "size": defn["size"],
             "params": defn["params"], "status": "failed" if outcome == "block_failed" else "done",
             "message": text if outcome == "block_failed" else "", "reference": defn["reference"],
             "work": info.get("work"), "where": where, "started": started, "finished": _now(),
             "wall_s": time.perf_counter() - t0, "attempts": attempts,
             "error_subsample": info.get("error_subsample"), "definition": defn}
    for row in rows.values():
        row.update(summarise(row["times_s"]))
        if row["status"] == "ok" and outcome == "block_failed":
            row.update(status="failed", message=text)
    ref = rows.get(defn["reference"])
    ref_med = ref["median_s"] if ref and ref["status"] == "ok" else None
    for row in rows.values():
        row["ratio"] = ratio(row["median_s"], ref_med) if row["status"] == "ok" else None
    block["rows"] = rows
    return block


# -- the store around it --------------------------------------------------------------

def _versions() -> dict:
    from importlib import metadata

    import workbench

    dists = {"numpy": ["numpy"], "numba": ["numba"], "opencv": ["opencv-python-headless", "opencv-python"],
             "shapely": ["shapely"], "cairo": ["pycairo"], "skimage": ["scikit-image"],
             "dask": ["dask"], "distributed": ["distributed"], "pluggy": ["pluggy"],
             "moderngl": ["moderngl"]}
    out = {"workbench": workbench.__version__}
    for key, names in dists.items():
        out[key] = None
        for n in names:
            try:
                out[key] = metadata.version(n)
                break
            except metadata.PackageNotFoundError:
                continue
    return out


def _git_commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        r = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() or None if r.returncode == 0 else None


def _machine() -> dict:
    return {"hostname": socket.gethostname(), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "python": platform.python_version()}


def _image_name(key: str, rid: str) -> str:
    safe = lambda s: "".join(c if c.isalnum() or c in "_" else "-" for c in str(s))  # noqa: E731
    return "--".join(safe(p) for p in key.split("|")) + "--" + safe(rid) + ".png"


def _write_images(out: Path, key: str, block: dict) -> None:
    for rid, row in block["rows"].items():
        png = row.pop("image_png", None)
        if png is None:
            continue
        name = _image_name(key, rid)
        path = out / "images" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(name + ".tmp")
        tmp.write_bytes(base64.b64decode(png))
        os.replace(tmp, path)
        row["image"] = f"images/{name}"


def _decades(values) -> float | None:
    """log10(max / min) of the positive values: how many decades a sweep spans."""
    import math

    v = [x for x in values if x is not None and x > 0]
    return math.log10(max(v) / min(v)) if v else None


def fit_sweeps(data: dict) -> dict:
    """The ``sweeps`` section: points per variant, fitted log-log slopes of
    the median time against primitives and against pixels (None where an
    axis has fewer than two distinct positive values), and the decades
    each axis spans."""
    out = {}
    for sw in data["experiment"]["sweeps"]:
        skey = store.sweep_key(sw["stage"], sw["workload"], sw["axis"])
        entry = {"stage": sw["stage"], "workload": sw["workload"], "axis": sw["axis"], "param": sw["param"],
                 "points": {v: [] for v in sw["variants"]}, "slopes": {}}
        for b in data.get("sweep_blocks", {}).values():
            if b.get("definition", {}).get("sweep") != skey or b["status"] != "done":
                continue
            work = b.get("work") or {}
            for vid, row in b["rows"].items():
                if vid in entry["points"] and row["status"] == "ok":
                    entry["points"][vid].append({
                        "size": b["size"], "value": b["params"].get(sw["param"]) if sw["param"] else None,
                        "primitives": work.get("primitives"), "pixels": work.get("pixels"),
                        "median_s": row["median_s"]})
        entry["decades"] = {}
        for vid, pts in entry["points"].items():
            pts.sort(key=lambda p: (p["size"], p["value"] or 0))
            entry["slopes"][vid] = {ax: loglog_slope([p[ax] for p in pts], [p["median_s"] for p in pts])
                                    for ax in ("primitives", "pixels")}
            entry["decades"][vid] = {ax: _decades([p[ax] for p in pts]) for ax in ("primitives", "pixels")}
        out[skey] = entry
    return out


def run_experiment(experiment: dict, out_dir, *, registry=None, plugins=(), quiet: bool = False,
                   workers: int | None = None, cluster: str | None = None, after_block=None,
                   echo=print) -> dict:
    """Run (or resume) ``experiment`` into ``out_dir`` and return the results.

    ``plugins`` are extra plugin module names (importable here and in the
    block workers) whose variants the experiment may name; ``after_block``
    is called with each finished block's key after the store is written
    (tests use it to interrupt a run).  Raises KeyboardInterrupt through,
    with every finished block already stored.
    """
    from tqdm import tqdm

    from .child import registry_for

    reg = registry or registry_for(plugins)
    out = Path(out_dir)
    old = store.load(out) or {}
    blocks, points = plan(experiment, reg)
    data = {"schema": store.SCHEMA, "experiment": experiment, "machine": _machine(), "versions": _versions(),
            "git_commit": _git_commit(),
            "settings": {"threads": 1, "started": _now(), "cluster": cluster or (f"LocalCluster({workers})"
                                                                                 if workers else None),
                         "plugins": list(plugins), "runs": old.get("settings", {}).get("runs", 0) + 1,
                         "first_started": old.get("settings", {}).get("first_started")
                         or old.get("settings", {}).get("started") or _now()},
            "blocks": {}, "sweep_blocks": {}, "sweeps": {},
            "retired_blocks": dict(old.get("retired_blocks", {}))}
    pending = []
    for section, defs in (("blocks", blocks), ("sweep_blocks", points)):
        stored = old.get(section, {})
        keys = {d["key"] for d in defs}
        for d in defs:
            if store.reusable(stored.get(d["key"]), d):
                data[section][d["key"]] = stored[d["key"]]
            else:
                pending.append((section, d))
        for k, b in stored.items():
            if k not in keys:
                data["retired_blocks"][f"{section}:{k}"] = b
    data["sweeps"] = fit_sweeps(data)
    store.save(out, data)
    total = len(blocks) + len(points)
    sys_path = [p for p in sys.path if p]
    bar = tqdm(total=total, initial=total - len(pending), desc="blocks", unit="block", disable=quiet)

    if echo is not None and len(pending) < total and total:
        echo(f"resuming {out}: {total - len(pending)} of {total} blocks already finished")

    def finish(section: str, d: dict, block: dict) -> None:
        _write_images(out, d["key"], block)
        block["git_commit"] = data["git_commit"]
        data[section][d["key"]] = block
        if section == "sweep_blocks":
            data["sweeps"] = fit_sweeps(data)
        store.save(out, data)
        bar.set_postfix_str(d["key"], refresh=False)
        bar.update(1)
        if after_block is not None:
            after_block(d["key"])

    try:
        if workers or cluster:
            _run_dask(pending, finish, plugins, sys_path, workers, cluster)
        else:
            for section, d in pending:
                bar.set_postfix_str(d["key"])
                finish(section, d, execute(d, plugins, sys_path, where="local"))
    finally:
        bar.close()
    data["sweeps"] = fit_sweeps(data)
    data["settings"]["finished"] = _now()
    store.save(out, data)
    if echo is not None:
        echo(summary(data))
    return data


def _run_dask(pending, finish, plugins, sys_path, workers, cluster) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        from .spec import ExperimentError

        raise ExperimentError("--workers", "scale-out needs dask.distributed: pip install dask distributed") from None
    local = None
    if cluster:
        client = Client(cluster)
    else:
        local = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                             dashboard_address=None)
        client = Client(local)
    try:
        futs = {}
        for section, d in pending:
            f = client.submit(execute, d, list(plugins), list(sys_path), None, key=f"block-{d['key']}-{time.time_ns()}",
                              pure=False, retries=0)
            futs[f] = (section, d)
        for f in as_completed(list(futs)):
            section, d = futs[f]
            try:
                block = f.result()
            except Exception as exc:  # the worker itself broke (lost, killed): record, go on
                block = failed_block(d, f"the Dask task failed: {type(exc).__name__}: {exc}", "dask")
            finish(section, d, block)
    finally:
        client.close()
        if local is not None:
            local.close()


def summary(data: dict) -> str:
    """A few lines for the end of a run: block counts and the fitted slopes."""
    rows = [r for b in data["blocks"].values() for r in b["rows"].values()]
    bad = {s: sum(r["status"] == s for r in rows) for s in ("failed", "malformed", "timeout")}
    lines = [f"{len(data['blocks'])} blocks, {len(data['sweep_blocks'])} sweep points; rows: "
             f"{sum(r['status'] == 'ok' for r in rows)} ok, "
             + ", ".join(f"{v} {k}" for k, v in bad.items())]
    fmt = lambda s: "-" if s is None else f"{s:.2f}"  # noqa: E731
    for skey, sw in data.get("sweeps", {}).items():
        for vid, sl in sw["slopes"].items():
            lines.append(f"slope {skey:<40} {vid:<32} d log t / d log primitives = {fmt(sl['primitives'])}, "
                         f"/ d log pixels = {fmt(sl['pixels'])}")
    return "\n".join(lines)
