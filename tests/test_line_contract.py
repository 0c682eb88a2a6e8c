"""Run the public contract checks (workbench.testing.line / line_aa) on every registered variant."""

from workbench.registry import get_registry
from workbench.testing import parametrize_with_checks


@parametrize_with_checks(get_registry().variants(stage="line"))
def test_contract(variant, check):
    check(variant)


@parametrize_with_checks(get_registry().variants(stage="line_aa"))
def test_contract_aa(variant, check):
    check(variant)
