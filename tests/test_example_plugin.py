"""The example third-party plugin (tests/example_plugin) is listed,
contract-tested and benchmarked without any test or benchmark naming it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from workbench.registry import get_registry
from workbench.testing import run_checks

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE_ID = "line/exact_rounding@numpy"


def test_listed_by_the_cli():
    out = subprocess.run([sys.executable, "-m", "workbench.cli", "list", "--json"],
                         capture_output=True, text=True, env=os.environ.copy(), check=True)
    rows = {r["id"]: r for r in json.loads(out.stdout)}
    assert rows[EXAMPLE_ID]["available"] and rows[EXAMPLE_ID]["plugin"] == "wb_example_plugin"


def test_passes_the_public_contract_suite():
    results = run_checks(get_registry().get(EXAMPLE_ID))
    assert results, "no contract checks ran"
    failed = [r for r in results if not r.passed]
    assert not failed, failed


def test_contract_tests_are_collected_for_it():
    out = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q",
                          str(ROOT / "tests" / "test_line_contract.py")],
                         capture_output=True, text=True, env=os.environ.copy(), cwd=ROOT)
    assert EXAMPLE_ID in out.stdout, out.stdout[-2000:]


def test_benchmarked():
    """The line benchmarks run it (as one plain round, --benchmark-disable)."""
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          str(ROOT / "benchmarks" / "bench_line.py"), "--benchmark-disable",
                          "-k", "small and exact_rounding", "-rA"],
                         capture_output=True, text=True, env=os.environ.copy(), cwd=ROOT)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert EXAMPLE_ID in out.stdout and " passed" in out.stdout


def test_docs_worked_example_is_this_plugin():
    """docs/plugins.md shows this plugin's source verbatim; the suite runs it."""
    doc = (ROOT / "docs" / "plugins.md").read_text()
    src = (ROOT / "tests" / "example_plugin" / "wb_example_plugin.py").read_text()
    assert src.strip() in doc


def test_example_plugin_doctest():
    import doctest

    import wb_example_plugin

    assert doctest.testmod(wb_example_plugin).failed == 0
