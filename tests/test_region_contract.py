"""Contract checks (workbench.testing.region_fill) on every region_fill variant."""
from workbench.registry import get_registry
from workbench.testing import parametrize_with_checks


@parametrize_with_checks(get_registry().variants(stage="region_fill"))
def test_contract(variant, check):
    check(variant)
