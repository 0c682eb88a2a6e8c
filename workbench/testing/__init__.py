"""The public conformance suite: contract checks that every variant of a stage passes.

Modelled on scikit-learn's ``parametrize_with_checks``.  A plugin author runs
the same checks the project runs on its built-in variants::

    # test_my_plugin.py
    from workbench.registry import get_registry
    from workbench.testing import parametrize_with_checks

    @parametrize_with_checks(get_registry().variants(stage="line"))
    def test_contract(variant, check):
        check(variant)

or, without pytest, ``run_checks(variant)`` which returns one
:class:`CheckResult` per check.  Each stage's checks live in
``workbench.testing.<stage>`` (or the module a plugin's StageSpec names) and
are registered with :func:`contract`.  A check takes the
:class:`~workbench.registry.Variant` and raises ``AssertionError`` (with the
failing input in the message) when the variant breaks the contract.
"""

from __future__ import annotations

import importlib
import traceback
from dataclasses import dataclass
from typing import Callable, Iterable

from ..registry import Variant, get_registry

Check = Callable[[Variant], None]
_CHECKS: dict[str, list[Check]] = {}


def contract(stage: str) -> Callable[[Check], Check]:
    """Register a contract check for every variant of ``stage``."""

    def deco(fn: Check) -> Check:
        _CHECKS.setdefault(stage, []).append(fn)
        return fn

    return deco


def checks_for(variant: Variant, registry=None) -> list[Check]:
    """The contract checks that apply to ``variant`` (importing its stage's check module).

    ``registry`` is the registry that knows the variant's stage (default: the
    process-wide one); a plugin that defines its own stage passes its own."""
    spec = (registry or get_registry()).stage(variant.stage)
    importlib.import_module(spec.checks_module)
    return list(_CHECKS.get(variant.stage, []))


def parametrize_with_checks(variants: Iterable[Variant]):
    """A ``pytest.mark.parametrize("variant, check", ...)`` over every (variant, check) pair.

    Unavailable variants are included and skipped with their reason, so a
    missing dependency shows up in the test report instead of vanishing.
    """
    import pytest

    params = []
    for v in variants:
        for chk in checks_for(v):
            marks = () if v.available else (pytest.mark.skip(reason=f"{v.id}: {v.unavailable_reason}"),)
            params.append(pytest.param(v, chk, id=f"{v.id}-{chk.__name__}", marks=marks))
    return pytest.mark.parametrize("variant, check", params)


@dataclass
class CheckResult:
    variant: str
    check: str
    passed: bool
    message: str = ""


def run_checks(variant: Variant) -> list[CheckResult]:
    """Run every contract check on ``variant``; never raises for a failing check."""
    out = []
    for chk in checks_for(variant):
        try:
            chk(variant)
        except Exception as exc:  # noqa: BLE001 - report every failure, keep going
            msg = "".join(traceback.format_exception_only(type(exc), exc)).strip()
            out.append(CheckResult(variant.id, chk.__name__, False, msg))
        else:
            out.append(CheckResult(variant.id, chk.__name__, True))
    return out
