"""Test-only plugin for the experiment runner: deliberately broken ``line`` variants.

Registered only by tests/test_experiment*.py (``plugins=[...]`` of the
runner, i.e. ``build_registry(extra_plugins=...)`` in the runner and in its
block workers), never through WORKBENCH_PLUGINS, so the normal registry
that every other test parametrises over does not see them.

* ``line/fails@test``: ``rasterize`` raises RuntimeError.
* ``line/malformed@test``: returns int32 fragments (Fragments.check refuses them).
* ``line/hangs@test``: never returns (a Python sleep loop; the runner's
  per-call time limit must kill its worker).
* ``line/crashes@test``: kills its own process (``os._exit``), like a crash
  in native code.
"""

import os
import time

import numpy as np

from workbench.hookspecs import hookimpl
from workbench.registry import Variant
from workbench.stages.line import Fragments


class Fails:
    def rasterize(self, segments):
        raise RuntimeError("deliberate failure")


class Malformed:
    def rasterize(self, segments):
        z = np.zeros(segments.n, dtype=np.int32)
        return Fragments(z, z.copy(), z.copy())


class Hangs:
    def rasterize(self, segments):
        while True:
            time.sleep(0.1)


class Crashes:
    def rasterize(self, segments):
        os._exit(3)


@hookimpl
def workbench_variants():
    mod = __name__
    return [Variant(stage="line", algorithm=name, backend="test", name=f"{name} (test)",
                    load=f"{mod}:{cls}", tags={"test"}, description="deliberately broken, for the runner's tests")
            for name, cls in (("fails", "Fails"), ("malformed", "Malformed"), ("hangs", "Hangs"),
                              ("crashes", "Crashes"))]
