"""The clip stage's public contract checks (workbench.testing.clip), run over
every registered clip variant, a third-party one included."""

from workbench.registry import get_registry
from workbench.testing import parametrize_with_checks


@parametrize_with_checks(get_registry().variants(stage="clip"))
def test_contract(variant, check):
    check(variant)
