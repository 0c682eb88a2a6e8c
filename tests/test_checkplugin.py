"""``workbench check-plugin``: the conformance suite run on third-party plugins.

The example plugin (tests/example_plugin) passes everything with status 0;
the deliberately broken plugin (tests/broken_plugin, never on the normal
plugin path) fails with status 1 and a table naming the failing checks and
hypothesis's minimal failing input; unknown names give status 2 and one
clear line; ``--json`` parses; ``--help`` works.  The command is run as
``python -m workbench.checkplugin`` (the sub-command on its own), in a
subprocess like a user would, and in-process for the resolution rules.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from workbench.checkplugin import find_plugin_objects, format_table, resolve_plugin, run_suite
from workbench.errors import InputError
from workbench.registry import get_registry

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE_DIR = ROOT / "tests" / "example_plugin"
BROKEN_FILE = ROOT / "tests" / "broken_plugin" / "wb_broken_plugin.py"
EXAMPLE_ID = "line/exact_rounding@numpy"


def check_plugin(*argv, extra_path=()):
    """Run ``python -m workbench.checkplugin ARGV`` with the example plugin's folder on PYTHONPATH."""
    env = os.environ.copy()
    env["PYTHONPATH"] = os.pathsep.join([str(EXAMPLE_DIR), *map(str, extra_path)]
                                        + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return subprocess.run([sys.executable, "-m", "workbench.checkplugin", *argv],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)


def test_example_plugin_passes_everything():
    out = check_plugin("wb_example_plugin", "--max-examples", "50")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert EXAMPLE_ID in out.stdout
    assert " FAIL " not in out.stdout and "0 failed" in out.stdout
    # every contract check of the stage and every property check is listed
    from workbench.testing import checks_for
    from workbench.testing.properties import properties_for

    v = get_registry().get(EXAMPLE_ID)
    for name in [c.__name__ for c in checks_for(v)] + [p.name for p in properties_for(v)]:
        assert name in out.stdout, name
    assert out.stderr == ""


def test_broken_plugin_fails_with_minimal_examples():
    out = check_plugin(str(BROKEN_FILE), "--max-examples", "100")
    assert out.returncode == 1, out.stdout[-3000:] + out.stderr[-2000:]
    rows = {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[2] in ("contract", "property") and parts[3] in ("PASS", "FAIL", "SKIP"):
            rows[(parts[0], parts[1])] = parts[3]
    assert rows[("line/truncating@numpy", "line_ideal_set")] == "FAIL"
    assert rows[("line/truncating@numpy", "check_exact_variants_are_ideal")] == "FAIL"
    assert rows[("line/truncating@numpy", "line_geometry")] == "PASS"   # it is connected, just misplaced
    assert rows[("polyfill/closed_right@numpy", "check_half_open_rectangle")] == "FAIL"
    assert rows[("polyfill/closed_right@numpy", "polyfill_matches_exact")] == "FAIL"
    # the table row of the failed property shows hypothesis's minimal example: one short segment
    row = next(line for line in out.stdout.splitlines()
               if line.startswith("line/truncating@numpy") and " line_ideal_set " in line)
    assert "minimal segs=[[" in row, row
    assert "Falsifying example (minimal): segs=[[" in out.stdout
    example = out.stdout.split("Falsifying example (minimal): segs=")[1].splitlines()[0]
    segs = json.loads(example)
    assert len(segs) == 1 and max(abs(c) for c in segs[0]) <= 3, segs     # shrunk to a tiny segment
    assert "Traceback" not in out.stdout + out.stderr


def test_broken_plugin_as_module_name_and_json():
    out = check_plugin("wb_broken_plugin", "--json", "--max-examples", "30", "--no-properties",
                       extra_path=[BROKEN_FILE.parent])
    assert out.returncode == 1, out.stderr[-2000:]
    doc = json.loads(out.stdout)
    assert doc["how"] == "module" and doc["plugins"] == ["wb_broken_plugin"] and doc["passed"] is False
    assert {v["id"] for v in doc["variants"]} == {"line/truncating@numpy", "polyfill/closed_right@numpy"}
    assert {r["kind"] for r in doc["results"]} == {"contract"}
    failed = [r for r in doc["results"] if r["status"] == "FAIL"]
    assert failed and all(r["message"] for r in failed)
    assert doc["summary"]["fail"] == len(failed)


def test_json_output_of_the_example_plugin():
    out = check_plugin("wb_example_plugin", "--json", "--max-examples", "10", "--seed", "7")
    assert out.returncode == 0, out.stderr[-2000:]
    doc = json.loads(out.stdout)
    assert doc["passed"] is True and doc["summary"]["fail"] == 0
    assert doc["settings"] == {"max_examples": 10, "seed": 7, "derandomize": False, "properties": True,
                               "select": ""}
    assert [v["id"] for v in doc["variants"]] == [EXAMPLE_ID]
    kinds = {r["kind"] for r in doc["results"]}
    assert kinds == {"contract", "property"}
    for r in doc["results"]:
        assert set(r) >= {"variant", "check", "kind", "status", "message", "seconds", "example"}


def test_json_carries_the_minimal_example():
    out = check_plugin(str(BROKEN_FILE), "--json", "-k", "line_ideal_set")
    assert out.returncode == 1, out.stderr[-2000:]
    doc = json.loads(out.stdout)
    (row,) = doc["results"]
    assert (row["variant"], row["check"], row["kind"], row["status"]) == \
        ("line/truncating@numpy", "line_ideal_set", "property", "FAIL")
    assert row["example"].startswith("segs=[[") and row["example"] in row["message"]


@pytest.mark.parametrize("target, words", [
    ("no_such_plugin_module_xyz", "neither a .py file, an importable module nor an installed distribution"),
    ("tests/no_such_file.py", "no such file"),
    ("json", "implements no workbench hook"),
])
def test_unknown_target_exits_2_with_a_clear_message(target, words):
    out = check_plugin(target)
    assert out.returncode == 2, out.stdout + out.stderr
    assert words in out.stderr and "Traceback" not in out.stderr
    assert out.stderr.startswith("workbench check-plugin: error: MODULE_OR_DISTRIBUTION:")
    assert len(out.stderr.strip().splitlines()) == 1


def test_bad_max_examples_exits_2():
    out = check_plugin("wb_example_plugin", "--max-examples", "0")
    assert out.returncode == 2 and "--max-examples" in out.stderr


def test_help():
    out = check_plugin("--help")
    assert out.returncode == 0 and "usage: workbench check-plugin" in out.stdout
    for word in ("MODULE_OR_DISTRIBUTION", "--max-examples", "--seed", "--json", "--no-derandomize"):
        assert word in out.stdout, word


def test_wired_into_the_workbench_cli():
    """Once the lead adds the sub-command to workbench.cli, it behaves the same there."""
    from workbench.cli import build_parser

    try:
        build_parser().parse_args(["check-plugin", "x"])
    except SystemExit:
        pytest.skip("check-plugin is not wired into workbench.cli yet")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(EXAMPLE_DIR), os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-m", "workbench.cli", "check-plugin", "wb_example_plugin",
                          "--max-examples", "5"], capture_output=True, text=True, env=env, cwd=ROOT)
    assert out.returncode == 0 and EXAMPLE_ID in out.stdout, out.stderr
    out = subprocess.run([sys.executable, "-m", "workbench.cli", "check-plugin", "no_such_plugin_xyz"],
                         capture_output=True, text=True, env=env, cwd=ROOT)
    assert out.returncode == 2 and "Traceback" not in out.stderr


# -- resolution rules (in process) --------------------------------------------------------------
def test_distribution_name_loads_its_entry_points():
    """The installed distribution 'workbench' registers its built-in plugins as entry points;
    the module 'workbench' implements no hook, so the distribution is used."""
    how, objects = find_plugin_objects("workbench")
    assert how == "distribution"
    assert {name for name, _ in objects} >= {"line", "clip", "polyfill"}


def test_already_registered_plugin_is_found_in_the_registry():
    """conftest.py puts the example plugin in WORKBENCH_PLUGINS: it is not registered twice."""
    plugin = resolve_plugin("wb_example_plugin")
    assert [v.id for v in plugin.variants] == [EXAMPLE_ID] and plugin.how == "module"


def test_file_plugin_in_process_and_its_table():
    plugin = resolve_plugin(str(BROKEN_FILE))
    assert plugin.how == "file" and plugin.names == ["wb_broken_plugin"]
    assert "wb_broken_plugin" not in {v.plugin for v in get_registry().variants()}   # not in the normal registry
    rows = run_suite(plugin, properties=False)
    table = format_table(plugin, rows, width=120)
    assert "FAIL" in table and "Failures:" in table
    assert "line/truncating@numpy :: check_exact_variants_are_ideal (contract)" in table
    again = resolve_plugin(str(BROKEN_FILE))        # the same file is imported once
    assert [v.id for v in again.variants] == [v.id for v in plugin.variants]


def test_plugin_without_variants_is_bad_input(tmp_path):
    path = tmp_path / "wb_empty_plugin_for_test.py"
    path.write_text('"""A plugin with a hook and no variants."""\nfrom workbench.hookspecs import hookimpl\n\n'
                    "@hookimpl\ndef workbench_variants():\n    return []\n")
    with pytest.raises(InputError, match="contributes no variants"):
        resolve_plugin(str(path))


def test_unavailable_variant_is_skipped(tmp_path):
    path = tmp_path / "wb_ghost_plugin_for_test.py"
    path.write_text('"""A plugin whose variant needs a module that is not installed."""\n'
                    "from workbench.hookspecs import hookimpl\nfrom workbench.registry import Variant\n\n"
                    "@hookimpl\ndef workbench_variants():\n"
                    "    return [Variant(stage='line', algorithm='ghost_for_test', backend='opencl', name='Ghost',\n"
                    "                    load='nowhere:Nothing', requires=('no_such_module_xyz',))]\n")
    plugin = resolve_plugin(str(path))
    rows = run_suite(plugin, max_examples=5)
    assert rows and all(r.status == "SKIP" and "no_such_module_xyz" in r.message for r in rows)


def test_plugin_defining_its_own_stage_runs_its_checks(tmp_path):
    """A plugin may add a stage with its own checks module; check-plugin finds and runs those checks."""
    path = tmp_path / "wb_toy_stage_for_test.py"
    path.write_text('''"""A plugin adding stage 'toy_for_test' (double a number) with its own contract check."""
from workbench.hookspecs import hookimpl
from workbench.registry import StageSpec, Variant
from workbench.testing import contract


class Doubler:
    def double(self, x):
        return 2 * x + (x == 3)   # wrong at 3


@contract("toy_for_test")
def check_doubles(variant):
    impl = variant.implementation()
    for x in range(5):
        assert impl.double(x) == 2 * x, f"{variant.id}: double({x}) = {impl.double(x)}"


@hookimpl
def workbench_stages():
    return [StageSpec(name="toy_for_test", title="Toy", description="Doubles numbers.",
                      contract="wb_toy_stage_for_test", reference="toy_for_test/doubler@numpy",
                      checks="wb_toy_stage_for_test")]


@hookimpl
def workbench_variants():
    return [Variant(stage="toy_for_test", algorithm="doubler", backend="numpy", name="Doubler",
                    load="wb_toy_stage_for_test:Doubler")]
''')
    plugin = resolve_plugin(str(path))
    rows = run_suite(plugin, max_examples=5)
    assert [(r.check, r.status) for r in rows] == [("check_doubles", "FAIL")]
    assert "double(3) = 7" in rows[0].message
