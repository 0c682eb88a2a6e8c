from workbench.registry import get_registry


def test_core_stages_present():
    names = [s.name for s in get_registry().stages()]
    assert names[:6] == ["line", "line_aa", "clip", "polyfill", "triangulate", "region_fill"]
