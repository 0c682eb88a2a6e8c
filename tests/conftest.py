"""Test configuration: hypothesis profiles and the example third-party plugin.

Profiles (choose with HYPOTHESIS_PROFILE, default "ci" when CI is set, else "dev"):

* ``ci``: bounded and derandomised, so CI is repeatable and fast.
* ``dev``: the default locally (the README's test command), 200 examples,
  derandomised: every fresh machine runs the same examples and gets the same
  answer.  (Randomised, three runs of the README's command in a row each
  found one new counter-example, all three float32 or tolerance edge cases
  now named hard cases; a command that must work on a fresh machine should
  not depend on the draw.)
* ``thorough``: 5,000 random examples per property, for hunting
  counter-examples (``HYPOTHESIS_PROFILE=thorough pytest``).
"""

from __future__ import annotations

import os

# OpenMP worker threads sleep instead of spinning while they wait: on a shared 2-core machine the
# spin-wait made two-thread Numba frames 2.5-3x slower.  Set before Numba starts its threads.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=30, derandomize=True, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
                          print_blob=True)
settings.register_profile("dev", max_examples=200, derandomize=True, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow], print_blob=True)
settings.register_profile("thorough", max_examples=5000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev"))

# The example third-party plugin (tests/example_plugin) is a distribution of
# its own.  When it is not pip-installed, load it the way a user would point
# the workbench at an uninstalled plugin: through WORKBENCH_PLUGINS.  This
# happens before any test builds the registry, so every registry-parametrised
# test and benchmark picks it up without naming it.
EXAMPLE_PLUGIN_DIR = Path(__file__).parent / "example_plugin"
EXAMPLE_PLUGIN = "wb_example_plugin"
if EXAMPLE_PLUGIN_DIR.is_dir():
    sys.path.insert(0, str(EXAMPLE_PLUGIN_DIR))
    names = [n for n in os.environ.get("WORKBENCH_PLUGINS", "").split(",") if n]
    if EXAMPLE_PLUGIN not in names:
        os.environ["WORKBENCH_PLUGINS"] = ",".join(names + [EXAMPLE_PLUGIN])
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(EXAMPLE_PLUGIN_DIR)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])


def pytest_collection_modifyitems(config, items):
    if os.environ.get("CI") and not os.environ.get("WORKBENCH_SLOW"):
        skip = pytest.mark.skip(reason="slow test: set WORKBENCH_SLOW=1 to run it in CI")
        for item in items:
            if "slow" in item.keywords:
                item.add_marker(skip)


@pytest.fixture(scope="session")
def registry():
    from workbench.registry import get_registry

    return get_registry()
