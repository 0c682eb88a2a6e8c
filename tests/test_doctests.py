"""Run the doctests of every module of the core and the built-in plugins
(the runnable examples in docstrings, in the style of skimage.draw)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import workbench
import workbench_plugins


def _modules():
    names = []
    for pkg in (workbench, workbench_plugins):
        names.append(pkg.__name__)
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            names.append(info.name)
    return sorted(names)


@pytest.mark.parametrize("name", _modules())
def test_doctests(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} doctest(s) failed in {name}"
