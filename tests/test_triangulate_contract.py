"""Contract checks (workbench.testing.triangulate) on every triangulate variant."""
from workbench.registry import get_registry
from workbench.testing import parametrize_with_checks


@parametrize_with_checks(get_registry().variants(stage="triangulate"))
def test_contract(variant, check):
    check(variant)
