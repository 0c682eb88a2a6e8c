"""The raster contract checks (workbench.testing.raster) on every registered variant."""

from workbench.registry import get_registry
from workbench.testing import parametrize_with_checks


@parametrize_with_checks(get_registry().variants(stage="raster"))
def test_contract(variant, check):
    check(variant)
