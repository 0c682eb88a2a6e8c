"""The tri_clip contract checks (workbench.testing.tri_clip) on every registered variant."""

from workbench.registry import get_registry
from workbench.testing import parametrize_with_checks


@parametrize_with_checks(get_registry().variants(stage="tri_clip"))
def test_contract(variant, check):
    check(variant)
