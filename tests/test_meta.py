"""Meta tests: the project's structure keeps its promises.

* every plugin module is documented and reachable from a registered variant;
* every package folder is installed (listed in pyproject.toml);
* the core imports no plugin module;
* building the registry imports no implementation, numba or OpenCL;
* every hook specification is documented; every stage has an available reference.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from workbench import hookspecs
from workbench.registry import get_registry

ROOT = Path(__file__).resolve().parent.parent
PLUGIN_MODULES = sorted(p for p in (ROOT / "plugins").rglob("*.py"))


@pytest.mark.parametrize("path", PLUGIN_MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_plugin_module_has_docstring(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    doc = ast.get_docstring(tree)
    assert doc and len(doc) > 40, f"{path} needs a module docstring (what, conventions, complexity, references)"


def test_every_plugin_module_is_registered():
    loads = {v.load.partition(":")[0] for v in get_registry().variants()}
    missing = []
    for path in PLUGIN_MODULES:
        rel = path.relative_to(ROOT / "plugins").with_suffix("")
        parts = rel.parts
        if parts[-1] == "__init__" or parts[-1].startswith("_"):
            continue  # registration modules and private helpers
        name = "workbench_plugins." + ".".join(parts)
        if name not in loads:
            missing.append(name)
    assert not missing, f"plugin modules that no registered variant loads: {missing}"


def test_every_package_is_listed_in_pyproject():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = set()
    for base, name in (("workbench", "workbench"), ("plugins", "workbench_plugins")):
        for init in (ROOT / base).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / base).parts
            found.add(".".join((name,) + rel))
    assert found <= listed, f"packages missing from pyproject.toml: {sorted(found - listed)}"


def test_every_entry_point_package_exists():
    eps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"]["workbench"]
    for name, module in eps.items():
        rel = module.replace("workbench_plugins", "plugins").replace(".", "/")
        assert (ROOT / rel / "__init__.py").exists() or (ROOT / (rel + ".py")).exists(), (name, module)


def test_core_imports_no_plugin():
    offenders = []
    for path in (ROOT / "workbench").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [f"{path.relative_to(ROOT)}: {n}" for n in names if n.split(".")[0] in ("workbench_plugins", "plugins")]
    assert not offenders, offenders


def test_registry_is_cheap():
    """Registering imports no implementation: no numba, no pyopencl, no plugin backend module
    (availability by ``requires`` is decided with find_spec)."""
    code = (
        "import sys, json\n"
        "from workbench.registry import get_registry\n"
        "r = get_registry(); [v.available for v in r.variants() if not v.check]\n"
        "mods = [m for m in sys.modules if m.split('.')[0] in ('numba', 'pyopencl', 'llvmlite', 'cv2')"
        " or (m.startswith('workbench_plugins.') and m.count('.') >= 2)]\n"
        "print(json.dumps(mods))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_availability_checks_import_only_their_backend_package():
    """A variant's ``check`` (the OpenCL platform probe) may import pyopencl, never numba, cv2
    or a plugin's backend module."""
    code = (
        "import sys, json\n"
        "from workbench.registry import get_registry\n"
        "r = get_registry(); [v.available for v in r.variants()]\n"
        "mods = [m for m in sys.modules if m.split('.')[0] in ('numba', 'llvmlite', 'cv2')"
        " or (m.startswith('workbench_plugins.') and m.count('.') >= 2)]\n"
        "print(json.dumps(mods))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_hookspecs_documented():
    for name in ("workbench_stages", "workbench_variants"):
        fn = getattr(hookspecs, name)
        assert fn.__doc__ and len(fn.__doc__) > 100, name


def test_every_stage_has_an_available_reference():
    reg = get_registry()
    for spec in reg.stages():
        v = reg.get(spec.reference)
        assert v.stage == spec.name and v.backend == "reference" and v.available, spec


def test_unknown_variant_error_lists_known():
    from workbench.errors import UnknownVariantError

    with pytest.raises(UnknownVariantError, match="line/bresenham@reference"):
        get_registry().get("line/nope@numba")
    with pytest.raises(UnknownVariantError, match="known stages"):
        get_registry().stage("nope")


def test_unavailable_variant_is_listed_with_reason():
    from workbench.errors import VariantUnavailableError
    from workbench.hookspecs import hookimpl
    from workbench.registry import Variant, build_registry

    class Plugin:
        @hookimpl
        def workbench_variants(self):
            return [Variant(stage="line", algorithm="ghost", backend="opencl", name="Ghost",
                            load="nowhere:Nothing", requires=("no_such_module_xyz",))]

    reg = build_registry([Plugin()])
    v = reg.get("line/ghost@opencl")
    assert not v.available and "no_such_module_xyz" in v.unavailable_reason
    assert v in reg.variants(stage="line", available=False)
    with pytest.raises(VariantUnavailableError, match="no_such_module_xyz"):
        v.implementation()


def test_duplicate_variant_id_is_an_error():
    from workbench.errors import WorkbenchError
    from workbench.hookspecs import hookimpl
    from workbench.registry import Variant, build_registry

    class Plugin:
        @hookimpl
        def workbench_variants(self):
            v = Variant(stage="line", algorithm="twice", backend="numpy", name="x", load="m:a")
            return [v, v]

    with pytest.raises(WorkbenchError, match="twice"):
        build_registry([Plugin()])
