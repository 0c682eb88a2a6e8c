"""The public property checks (workbench.testing.properties) pass on every registered variant.

Parametrised over the registry, so a third-party variant on the plugin path
is checked too.  The hypothesis budget is the active profile's (tests/conftest.py)
capped at 25 examples per property, so the whole file stays well under a
minute; the stage test files run the same strategies harder.  Also checked:
a failing property reports hypothesis's minimal example, and a property
that does not apply to a variant passes it trivially.
"""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest
from hypothesis import settings

from workbench.registry import Variant, get_registry
from workbench.stages.line import Fragments
from workbench.testing import properties as props

#: The active profile (ci: 30 derandomised examples) capped at 25 examples.
BOUNDED = settings(settings.default, max_examples=min(settings.default.max_examples, 25),
                   deadline=None, report_multiple_bugs=False)


def _params():
    out = []
    for v in get_registry().variants():
        for p in props.properties_for(v):
            ok, why = props.applicable(p, v)
            marks = ()
            if not v.available:
                marks = (pytest.mark.skip(reason=f"{v.id}: {v.unavailable_reason}"),)
            elif not ok:
                marks = (pytest.mark.skip(reason=f"{p.name}: {why}"),)
            out.append(pytest.param(v, p, id=f"{v.id}-{p.name}", marks=marks))
    return out


@pytest.mark.parametrize("variant, prop", _params())
def test_property(variant, prop):
    prop.fn(variant, BOUNDED)


def test_every_builtin_stage_has_properties():
    stages = {s.name for s in get_registry().stages()}
    assert stages <= set(props.PROPERTIES), stages - set(props.PROPERTIES)


class OffByOne:
    """A line implementation that draws every pixel after the first one row too high."""

    def rasterize(self, segments):
        from wb_example_plugin import ExactRounding   # on sys.path through tests/conftest.py

        good = ExactRounding().rasterize(segments)
        first = np.r_[True, good.prim[1:] != good.prim[:-1]] if good.n else np.zeros(0, bool)
        return Fragments(good.prim, good.i, good.j + (~first).astype(np.int64))


def test_failure_reports_the_minimal_example(monkeypatch):
    module = types.ModuleType("wb_off_by_one_for_test")
    module.OffByOne = OffByOne
    monkeypatch.setitem(sys.modules, module.__name__, module)
    v = Variant(stage="line", algorithm="off_by_one_for_test", backend="numpy", name="Off by one",
                load="wb_off_by_one_for_test:OffByOne")
    with pytest.raises(props.PropertyFailure) as info:
        props.PROPERTIES["line"][0].fn(v, props.bounded_settings(max_examples=50))
    assert "Falsifying example (minimal): segs=" in str(info.value)
    # shrunk: one segment of one step at the origin
    assert info.value.example in ("segs=[[0, 0, 1, 0]]", "segs=[[0, 0, 0, 1]]"), info.value.example


def test_property_that_does_not_apply_passes_trivially():
    ideal = next(p for p in props.PROPERTIES["line"] if p.name == "line_ideal_set")
    v = Variant(stage="line", algorithm="never_run", backend="numpy", name="x", load="nowhere:Nothing",
                tags={"float32"})
    assert props.applicable(ideal, v)[0] is False
    ideal.fn(v, props.bounded_settings(max_examples=5))   # never loads the (missing) implementation


def test_show_is_compact():
    assert props.show(np.array([[0, 0, 3, 1]], dtype=np.int64)) == "[[0, 0, 3, 1]]"
    assert props.show((1, "a")) == "(1, 'a')"
    assert "nan" in props.show(np.array([np.nan, 0.5]))
