"""The hsr contract checks (workbench.testing.hsr) on every registered variant."""

from workbench.registry import get_registry
from workbench.testing import parametrize_with_checks


@parametrize_with_checks(get_registry().variants(stage="hsr"))
def test_contract(variant, check):
    check(variant)
