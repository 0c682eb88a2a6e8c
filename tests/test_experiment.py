"""Tests of the experiment runner (``workbench compare``) on tiny grids.

The deliberately broken variants live in tests/experiment_plugins and are
registered only here (through the runner's ``plugins`` argument), so the
registry other tests parametrise over never sees them.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import pytest

from workbench.experiment import ExperimentError, load_experiment, parse_experiment, run_experiment
from workbench.experiment import store
from workbench.experiment.adapters import ADAPTERS
from workbench.experiment.child import registry_for
from workbench.experiment.cli import add_parser
from workbench.experiment.runner import plan
from workbench.experiment.timing import loglog_slope, summarise
from workbench.errors import InputError
from workbench.registry import get_registry

PLUGIN_DIR = str(Path(__file__).parent / "experiment_plugins")
PLUGIN = "wb_experiment_test_plugin"


@pytest.fixture(scope="module")
def test_registry():
    if PLUGIN_DIR not in sys.path:
        sys.path.insert(0, PLUGIN_DIR)
    return registry_for([PLUGIN])


def _line_study(variants, sizes=(20,), peers=()):
    return {"stage": "line", "variants": list(variants), "peers": list(peers),
            "workloads": [{"name": "random_segments", "sizes": list(sizes), "params": {"mean_length": 20}}]}


def _tiny(**kw):
    exp = {"name": "tiny", "repeats": 2, "warmup": 0, "time_limit_s": 20.0, "seed": 0,
           "studies": [_line_study(["bresenham@reference", "bresenham@numba"], sizes=(10, 20)),
                       {"stage": "region_fill", "variants": ["flood@reference", "span@numba"],
                        "workloads": [{"name": "maze", "sizes": [32]}]}]}
    exp.update(kw)
    return exp


def test_failing_malformed_hanging_and_crashing_variants_are_recorded(tmp_path, test_registry):
    exp = parse_experiment({"repeats": 2, "warmup": 0, "time_limit_s": 2.0, "studies": [_line_study(
        ["bresenham@reference", "bresenham@numba", "fails@test", "malformed@test", "hangs@test",
         "crashes@test"])]}, test_registry)
    data = run_experiment(exp, tmp_path, registry=test_registry, plugins=[PLUGIN], quiet=True, echo=None)
    block = data["blocks"]["line|random_segments|20"]
    rows = block["rows"]
    assert block["status"] == "done"
    assert rows["line/fails@test"]["status"] == "failed"
    assert "deliberate failure" in rows["line/fails@test"]["message"]
    assert rows["line/malformed@test"]["status"] == "malformed"
    assert "int64" in rows["line/malformed@test"]["message"]
    assert rows["line/hangs@test"]["status"] == "timeout"
    assert "time limit of 2 s" in rows["line/hangs@test"]["message"]
    assert rows["line/crashes@test"]["status"] == "failed"
    assert "died" in rows["line/crashes@test"]["message"]
    assert block["attempts"] == 3                      # fresh workers after the hang and the crash
    for vid in ("line/bresenham@reference", "line/bresenham@numba"):
        r = rows[vid]
        assert r["status"] == "ok" and len(r["times_s"]) == 2 and r["first_call_s"] > 0 and r["load_s"] >= 0
        assert r["median_s"] == pytest.approx(sum(r["times_s"]) / 2)
        assert r["error"]["pixels_differing"] == 0 and r["primary_error"] == 0.0
        assert (tmp_path / r["image"]).is_file()
    assert rows["line/bresenham@reference"]["ratio"] == 1.0
    assert rows["line/hangs@test"]["ratio"] is None
    assert block["error_subsample"] == "all"
    stored = json.loads((tmp_path / "results.json").read_text())
    assert stored["blocks"]["line|random_segments|20"]["rows"]["line/hangs@test"]["status"] == "timeout"
    for key in ("machine", "versions", "git_commit", "settings", "experiment"):
        assert key in stored


def test_resume_skips_finished_blocks_and_reruns_changed_ones(tmp_path):
    reg = get_registry()
    exp = parse_experiment(_tiny(), reg)

    def interrupt(key):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_experiment(exp, tmp_path, quiet=True, after_block=interrupt, echo=None)
    first = store.load(tmp_path)
    assert list(first["blocks"]) == ["line|random_segments|10"]
    finished = first["blocks"]["line|random_segments|10"]["finished"]
    data = run_experiment(exp, tmp_path, quiet=True, echo=None)
    assert set(data["blocks"]) == {"line|random_segments|10", "line|random_segments|20", "region_fill|maze|32"}
    assert data["blocks"]["line|random_segments|10"]["finished"] == finished
    assert data["settings"]["runs"] == 2
    # change one workload's sizes: 10 kept, 20 retired, 30 new; region block kept
    region_finished = data["blocks"]["region_fill|maze|32"]["finished"]
    changed = _tiny()
    changed["studies"][0] = _line_study(["bresenham@reference", "bresenham@numba"], sizes=(10, 30))
    data = run_experiment(parse_experiment(changed, reg), tmp_path, quiet=True, echo=None)
    assert data["blocks"]["line|random_segments|10"]["finished"] == finished
    assert data["blocks"]["region_fill|maze|32"]["finished"] == region_finished
    assert "line|random_segments|30" in data["blocks"]
    assert "blocks:line|random_segments|20" in data["retired_blocks"]
    # a changed parameter re-runs the block
    changed["studies"][1]["workloads"][0]["params"] = {"corridor": 2}
    data = run_experiment(parse_experiment(changed, reg), tmp_path, quiet=True, echo=None)
    assert data["blocks"]["region_fill|maze|32"]["finished"] != region_finished
    assert data["blocks"]["line|random_segments|10"]["finished"] == finished


def test_store_write_is_atomic(tmp_path, monkeypatch):
    store.save(tmp_path, {"schema": 1, "blocks": {"a": 1}})
    before = (tmp_path / "results.json").read_text()

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        store.save(tmp_path, {"schema": 1, "blocks": {"a": 1, "b": float("nan")}})
    assert (tmp_path / "results.json").read_text() == before
    assert json.loads(before)["blocks"] == {"a": 1}
    monkeypatch.undo()
    store.save(tmp_path, {"schema": 1, "x": float("nan")})
    assert store.load(tmp_path)["x"] is None          # NaN is stored as null, never invalid JSON


def test_unreadable_store_is_refused(tmp_path):
    (tmp_path / "results.json").write_text("{not json")
    with pytest.raises(ExperimentError, match="--out"):
        store.load(tmp_path)


@pytest.mark.parametrize("data, key", [
    ({"studies": [{"stage": "line", "variants": ["bresenham@numba", "dda", "nope@numba"],
                   "workloads": [{"name": "random_segments", "sizes": [1]}]}]}, "studies[0].variants[2]"),
    ({"studies": [{"stage": "lines", "workloads": []}]}, "studies[0].stage"),
    ({"studies": [{"stage": "line", "workloads": [{"name": "maze", "sizes": [1]}]}]}, "studies[0].workloads[0].name"),
    ({"studies": [{"stage": "line", "workloads": [{"name": "random_segments", "sizes": [1, -2]}]}]},
     "studies[0].workloads[0].sizes[1]"),
    ({"studies": [{"stage": "line", "workloads": [{"name": "random_segments", "sizes": [1],
                                                   "params": {"colour": 1}}]}]}, "studies[0].workloads[0].params.colour"),
    ({"studies": [{"stage": "line", "colour": 1, "workloads": [{"name": "random_segments", "sizes": [1]}]}]},
     "studies[0].colour"),
    ({"studies": [{"stage": "line", "peers": ["cv2.nope"], "workloads": [{"name": "random_segments", "sizes": [1]}]}]},
     "studies[0].peers[0]"),
    ({"studies": [{"stage": "region_fill", "workloads": [{"name": "maze", "sizes": [64, 3]}]}]},
     "studies[0].workloads[0].sizes[1]"),
    ({"repeats": 0}, "repeats"),
    ({"time_limit_s": -1}, "time_limit_s"),
    ({"sweeps": [{"stage": "polyfill", "variants": ["scanline@numba"], "workload": "random_triangles",
                  "axis": "pixels", "size": 10, "param": "radius", "values": [1]}]}, "sweeps[0].values"),
    ({"sweeps": [{"stage": "polyfill", "workload": "random_triangles", "axis": "area", "sizes": [1]}]}, "sweeps[0].axis"),
])
def test_experiment_errors_name_the_key(data, key):
    with pytest.raises(ExperimentError) as info:
        parse_experiment(data, get_registry())
    assert info.value.argument == key
    assert str(info.value).startswith(key + ":")


def test_bad_toml_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("repeats = = 3\n")
    with pytest.raises(ExperimentError, match="not valid TOML"):
        load_experiment(p)
    with pytest.raises(ExperimentError, match="cannot read"):
        load_experiment(tmp_path / "missing.toml")


def test_default_experiment_covers_every_available_variant():
    reg = get_registry()
    exp = load_experiment(None, reg)
    studied = {s["stage"]: s for s in exp["studies"]}
    for spec in reg.stages():
        if spec.name not in ADAPTERS:
            continue
        avail = [v.id for v in reg.variants(stage=spec.name, available=True)]
        assert set(studied[spec.name]["variants"]) == set(avail), spec.name
        assert studied[spec.name]["variants"][0] == spec.reference
        for w in studied[spec.name]["workloads"]:
            assert w["image_sizes"] == [min(w["sizes"])], spec.name
    blocks, points = plan(exp, reg)
    # references only at their small sizes; every block has a reference row
    for b in blocks:
        assert b["reference"] in b["variants"]
    axes = {(s["stage"], s["axis"]) for s in exp["sweeps"]}
    assert ("polyfill", "primitives") in axes and ("polyfill", "pixels") in axes
    assert all(len(p) >= 1 for p in points)


def test_default_experiment_is_registry_driven(test_registry):
    exp = load_experiment(None, test_registry)
    line = next(s for s in exp["studies"] if s["stage"] == "line")
    assert "line/hangs@test" in line["variants"]
    assert "line/hangs@test" not in [v.id for v in get_registry().variants(stage="line")]


def test_timing_helpers():
    assert summarise([]) == {"median_s": None, "min_s": None, "max_s": None}
    assert loglog_slope([1, 10, 100, 1000], [2, 20, 200, 2000]) == pytest.approx(1.0)
    assert loglog_slope([10, 100, 1000], [5, 50 ** 2, 500 ** 2]) == pytest.approx(2.0, rel=0.2)
    assert loglog_slope([10, 10], [1, 2]) is None
    assert loglog_slope([10, None, 0], [1, 2, 3]) is None


def _parser():
    p = argparse.ArgumentParser(prog="workbench")
    sub = p.add_subparsers(dest="command")
    add_parser(sub)
    return p


def test_cli_help_and_run(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        _parser().parse_args(["compare", "--help"])
    assert e.value.code == 0
    assert "--workers" in capsys.readouterr().out
    toml = tmp_path / "exp.toml"
    toml.write_text('repeats = 1\nwarmup = 0\n[[studies]]\nstage = "clip"\nvariants = ["liang_barsky@numba"]\n'
                    '[[studies.workloads]]\nname = "random_clip_segments"\nsizes = [30]\n'
                    '[[sweeps]]\nstage = "clip"\nvariants = ["liang_barsky@numba"]\n'
                    'workload = "random_clip_segments"\nsizes = [10, 100, 1000]\n')
    args = _parser().parse_args(["compare", str(toml), "--out", str(tmp_path / "out"), "--quiet"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "slope clip|random_clip_segments|primitives" in out
    data = store.load(tmp_path / "out")
    assert data["experiment"]["name"] == "exp"
    row = data["blocks"]["clip|random_clip_segments|30"]["rows"]["clip/liang_barsky@numba"]
    assert row["status"] == "ok" and row["error"]["accept_disagreements"] == 0
    assert data["sweeps"]["clip|random_clip_segments|primitives"]["slopes"]["clip/liang_barsky@numba"][
        "primitives"] is not None
    bad = _parser().parse_args(["compare", str(toml), "--out", str(tmp_path / "o2"), "--workers", "0"])
    with pytest.raises(InputError, match="--workers"):
        bad.func(bad)


def test_dask_local_cluster_matches_local_run(tmp_path):
    pytest.importorskip("distributed")
    exp = parse_experiment({"repeats": 1, "warmup": 0, "studies": [
        _line_study(["bresenham@reference", "dda_float32@numba"], sizes=(10, 40)),
        {"stage": "polyfill", "variants": ["crossing@reference", "scanline@numba"], "peers": [],
         "workloads": [{"name": "random_stars", "sizes": [3]}]}]}, get_registry())
    local = run_experiment(exp, tmp_path / "local", quiet=True, echo=None)
    dist = run_experiment(exp, tmp_path / "dask", quiet=True, workers=2, echo=None)
    assert set(local["blocks"]) == set(dist["blocks"])
    for key, b in local["blocks"].items():
        d = dist["blocks"][key]
        assert d["where"] != "local" and d["where"].startswith("tcp://")
        assert d["work"] == b["work"]
        for rid, row in b["rows"].items():
            assert d["rows"][rid]["status"] == row["status"]
            assert d["rows"][rid]["error"] == row["error"]
            assert d["rows"][rid]["primary_error"] == row["primary_error"]
    assert dist["settings"]["cluster"] == "LocalCluster(2)"


def test_block_that_cannot_start_is_failed_and_rerun_on_resume(tmp_path):
    from workbench.experiment.runner import execute

    exp = parse_experiment(_tiny(), get_registry())
    blocks, _ = plan(exp, get_registry())
    defn = dict(blocks[0], variants=["line/no_such@numba"], reference="line/no_such@numba")
    b = execute(defn)
    assert b["status"] == "failed" and "no_such" in b["message"]
    assert b["rows"]["line/no_such@numba"]["status"] == "failed"
    assert not store.reusable(b, defn)               # nothing measured: resume runs it again
    from workbench.experiment.runner import failed_block

    lost = failed_block(blocks[0], "worker lost", "dask")
    assert lost["status"] == "failed" and not store.reusable(lost, blocks[0])
    assert {r["status"] for r in lost["rows"].values()} == {"failed"}
    ok = execute(blocks[0])
    assert ok["status"] == "done" and store.reusable(ok, blocks[0])


def test_killed_run_resumes(tmp_path):
    """kill -9 of the runner mid-run: the store stays valid, the rerun keeps its blocks."""
    import signal
    import subprocess
    import time

    toml = tmp_path / "exp.toml"
    toml.write_text('repeats = 2\nwarmup = 0\n[[studies]]\nstage = "region_fill"\n'
                    'variants = ["flood@reference", "span@numba"]\npeers = []\n'
                    '[[studies.workloads]]\nname = "maze"\nsizes = [16, 24, 32, 40, 48, 56]\n')
    out = tmp_path / "out"
    code = ("import argparse, sys\nfrom workbench.experiment.cli import add_parser\n"
            "p = argparse.ArgumentParser(); s = p.add_subparsers(); add_parser(s)\n"
            "a = p.parse_args(sys.argv[1:]); sys.exit(a.func(a))\n")
    proc = subprocess.Popen([sys.executable, "-c", code, "compare", str(toml), "--out", str(out), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 40
    done = {}
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
        try:
            done = store.load(out) or {}
        except ExperimentError:
            continue
        if len(done.get("blocks", {})) >= 2:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    kept = {k: b["finished"] for k, b in store.load(out)["blocks"].items()}
    assert kept, "the run finished no block before the kill"
    args = _parser().parse_args(["compare", str(toml), "--out", str(out), "--quiet"])
    assert args.func(args) == 0
    data = store.load(out)
    assert len(data["blocks"]) == 6
    assert all(data["blocks"][k]["finished"] == f for k, f in kept.items())


def test_dask_existing_scheduler(tmp_path):
    distributed = pytest.importorskip("distributed")
    exp = parse_experiment({"repeats": 1, "warmup": 0, "studies": [
        {"stage": "region_fill", "variants": ["span@numba"], "peers": [],
         "workloads": [{"name": "maze", "sizes": [16, 32]}]}]}, get_registry())
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        data = run_experiment(exp, tmp_path, quiet=True, cluster=cluster.scheduler_address, echo=None)
    assert data["settings"]["cluster"].startswith("tcp://")
    assert {b["status"] for b in data["blocks"].values()} == {"done"}
    assert all(b["where"].startswith("tcp://") for b in data["blocks"].values())
