"""``workbench check-plugin``: run the public conformance suite on a third-party plugin.

    workbench check-plugin MODULE_OR_DISTRIBUTION [--max-examples N] [--seed N]
                           [--no-derandomize] [--no-properties] [-k TEXT] [--json]

MODULE_OR_DISTRIBUTION is one of

* a path to a ``.py`` file (imported under its file name, with its folder
  put on ``sys.path`` so that the variants' ``load`` strings resolve);
* an importable module name, registered the way ``WORKBENCH_PLUGINS`` does
  (:func:`workbench.registry.build_registry` with the module as an extra
  plugin), e.g. ``wb_example_plugin``;
* an installed distribution name, e.g. ``wb-example-plugin``, whose entry
  points in the group ``workbench`` are loaded, as pip-installed plugins are.

Every variant the plugin contributes (``Variant.plugin`` is the plugin's
name) is run through every contract check of its stage
(:mod:`workbench.testing`, the same checks the project runs on its own
variants) and every property check (:mod:`workbench.testing.properties`,
hypothesis with a bounded profile: ``--max-examples`` examples, default 100,
derandomised unless ``--seed`` or ``--no-derandomize`` is given).  The
result is a table, one row per (variant, check): PASS, FAIL (with the
failing input; for a property, hypothesis's minimal example) or SKIP (the
variant is unavailable, the property does not apply to it, or hypothesis is
not installed), followed by the full message of every failure.

Exit status: 0 when every check passes (skips allowed), 1 when any fails,
2 for bad input (no such file, module or distribution; a plugin that
contributes no variant), with one clear error line and no traceback.  A
plugin whose registration itself is broken (a duplicate id, an unknown
stage) is a failing plugin: status 1.

Cost: contract checks take well under 2 s each; a property takes about
``max_examples`` calls of the variant on small inputs plus the exact
references (rational arithmetic): seconds per variant.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import importlib.util
import json
import shutil
import sys
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path

from .errors import InputError, WorkbenchError
from .registry import Registry, Variant, build_registry

ARGUMENT = "MODULE_OR_DISTRIBUTION"
PASS, FAIL, SKIP = "PASS", "FAIL", "SKIP"


@dataclass
class Row:
    """One line of the table: a check (contract or property) on a variant."""

    variant: str
    check: str
    kind: str          # "contract" or "property"
    status: str        # PASS, FAIL or SKIP
    message: str = ""  # the failure (with its input) or why it was skipped
    seconds: float = 0.0
    example: str = ""  # a failed property's minimal failing input (hypothesis's shrunk example)

    def summary(self) -> str:
        """One line: the minimal example (if any), then the failure's first line without the variant id."""
        first = _first_line(self.message)
        if first.startswith(self.variant + ": "):
            first = first[len(self.variant) + 2:]
        if self.example:
            return f"minimal {_first_line(self.example)}; {first}"
        return first


@dataclass
class Plugin:
    """A resolved plugin: how it was found, its registry and its variants."""

    target: str
    how: str                   # "file", "module" or "distribution"
    names: list[str]           # plugin names in the registry (Variant.plugin)
    registry: Registry
    variants: list[Variant]


# -- resolving MODULE_OR_DISTRIBUTION ------------------------------------------------------
def _has_hooks(module) -> bool:
    """Does ``module`` implement a workbench hook (``@workbench.hookspecs.hookimpl``)?"""
    return any(hasattr(getattr(module, name, None), "workbench_impl")
               for name in ("workbench_variants", "workbench_stages"))


def _import_file(path: Path):
    """Import a ``.py`` file as the module named after it (reusing an already
    imported module from the same file), its folder first on ``sys.path``."""
    path = path.resolve()
    name = path.stem
    existing = sys.modules.get(name)
    if existing is not None and getattr(existing, "__file__", None) and Path(existing.__file__).resolve() == path:
        return existing
    if existing is not None:
        raise InputError(ARGUMENT, f"{path}: a different module named {name!r} is already imported "
                                   f"({getattr(existing, '__file__', '?')})")
    folder = str(path.parent)
    if folder not in sys.path:
        sys.path.insert(0, folder)
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise InputError(ARGUMENT, f"{path}: cannot be imported as a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[name]
        raise InputError(ARGUMENT, f"importing {path} failed: {_one_line(exc)}") from None
    return module


def _one_line(exc: BaseException) -> str:
    return "".join(traceback.format_exception_only(type(exc), exc)).strip().splitlines()[-1]


def _module_findable(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _distribution_plugins(name: str) -> list | None:
    """The loaded ``workbench`` entry points of distribution ``name`` (None if not installed)."""
    try:
        dist = importlib.metadata.distribution(name)
    except importlib.metadata.PackageNotFoundError:
        return None
    eps = [ep for ep in dist.entry_points if ep.group == "workbench"]
    if not eps:
        raise InputError(ARGUMENT, f"distribution {name!r} has no entry points in the group 'workbench'")
    out = []
    for ep in eps:
        try:
            out.append((ep.name, ep.load()))
        except Exception as exc:
            raise InputError(ARGUMENT, f"loading entry point {ep.name} = {ep.value} of {name!r} failed: "
                                       f"{_one_line(exc)}") from None
    return out


def find_plugin_objects(target: str) -> tuple[str, list[tuple[str, object]]]:
    """Resolve ``target`` to ("file" | "module" | "distribution", [(name, plugin object)]).

    Raises :class:`~workbench.errors.InputError` naming MODULE_OR_DISTRIBUTION
    when nothing of that name exists or it cannot be imported.
    """
    target = target.strip()
    if not target:
        raise InputError(ARGUMENT, "empty name")
    path = Path(target)
    if target.endswith(".py") or path.is_file():
        if not path.is_file():
            raise InputError(ARGUMENT, f"no such file: {target}")
        if path.suffix != ".py":
            raise InputError(ARGUMENT, f"{target}: a plugin file must be a .py file")
        module = _import_file(path)
        return "file", [(module.__name__, module)]
    module = None
    if all(part.isidentifier() for part in target.split(".")) and _module_findable(target):
        try:
            module = importlib.import_module(target)
        except Exception as exc:
            raise InputError(ARGUMENT, f"importing module {target!r} failed: {_one_line(exc)}") from None
        if _has_hooks(module):
            return "module", [(module.__name__, module)]
    dist = _distribution_plugins(target)
    if dist is not None:
        return "distribution", dist
    if module is not None:
        raise InputError(ARGUMENT, f"module {target!r} implements no workbench hook "
                                   "(workbench_variants / workbench_stages)")
    raise InputError(ARGUMENT, f"{target!r} is neither a .py file, an importable module nor an "
                               "installed distribution")


def resolve_plugin(target: str) -> Plugin:
    """Find the plugin, build a registry that includes it and list its variants.

    A plugin already registered (installed as an entry point, or named in
    ``WORKBENCH_PLUGINS``) is found in the ordinary registry; any other is
    added with :func:`~workbench.registry.build_registry`.  Raises
    InputError when the plugin contributes no variant; a broken
    registration raises the registry's WorkbenchError.
    """
    how, objects = find_plugin_objects(target)
    base = build_registry()
    extra = [obj for _, obj in objects if not base.pm.is_registered(obj)]
    registry = build_registry(extra) if extra else base
    names = [registry.pm.get_name(obj) for _, obj in objects]
    variants = [v for v in registry.variants() if v.plugin in names]
    if not variants:
        raise InputError(ARGUMENT, f"{target!r} ({how}) contributes no variants")
    return Plugin(target, how, names, registry, variants)


# -- running the suite --------------------------------------------------------------------
def contract_checks(registry: Registry, variant: Variant) -> list:
    """The contract checks of ``variant``'s stage (:func:`workbench.testing.checks_for`),
    found through ``registry`` (the one that includes the plugin, so a stage
    the plugin itself defines is known)."""
    from . import testing

    return testing.checks_for(variant, registry)


def _first_line(text: str) -> str:
    return text.strip().splitlines()[0] if text.strip() else ""


def run_suite(plugin: Plugin, max_examples: int = 100, derandomize: bool = True, seed: int | None = None,
              properties: bool = True, select: str = "", progress=None) -> list[Row]:
    """Run every contract and property check on every variant of ``plugin``; never raises for a failure.

    ``select``: only the checks whose ``VARIANT_ID::CHECK`` contains this text.
    """
    rows: list[Row] = []
    try:
        from .testing import properties as props
    except ImportError as exc:  # hypothesis is an optional (test) dependency
        props, why_no_props = None, f"property checks need hypothesis ({_one_line(exc)})"
    else:
        why_no_props = ""
    hsettings = None
    if props is not None and properties:
        hsettings = props.bounded_settings(max_examples=max_examples, derandomize=derandomize and seed is None)
    for v in plugin.variants:
        try:
            checks = [("contract", c.__name__, c) for c in contract_checks(plugin.registry, v)]
        except Exception as exc:  # noqa: BLE001 - a stage whose checks module cannot be imported
            rows.append(Row(v.id, "(contract checks)", "contract", FAIL,
                            f"importing the checks of stage {v.stage!r} failed: {_one_line(exc)}"))
            checks = []
        plist = props.properties_for(v) if props is not None else []
        if properties:
            checks += [("property", p.name, p) for p in plist]
        if not checks and not select:
            rows.append(Row(v.id, "(none)", "contract", SKIP, f"no checks are registered for stage {v.stage!r}"))
            continue
        checks = [c for c in checks if select in f"{v.id}::{c[1]}"]
        for kind, name, chk in checks:
            if progress:
                progress(v.id, name)
            if not v.available:
                rows.append(Row(v.id, name, kind, SKIP, f"unavailable: {v.unavailable_reason}"))
                continue
            if kind == "property":
                ok, why = props.applicable(chk, v)
                if not ok:
                    rows.append(Row(v.id, name, kind, SKIP, why))
                    continue
            t = time.perf_counter()
            try:
                if kind == "property":
                    chk.fn(v, hsettings, seed)
                else:
                    chk(v)
            except Exception as exc:  # noqa: BLE001 - report every failure and keep going
                msg = str(exc).strip() if isinstance(exc, AssertionError) else _one_line(exc)
                rows.append(Row(v.id, name, kind, FAIL, msg or type(exc).__name__, time.perf_counter() - t,
                                getattr(exc, "example", "")))
            else:
                rows.append(Row(v.id, name, kind, PASS, "", time.perf_counter() - t))
        if properties and props is None and select in f"{v.id}::(properties)":
            rows.append(Row(v.id, "(properties)", "property", SKIP, why_no_props))
    return rows


def format_table(plugin: Plugin, rows: list[Row], width: int | None = None) -> str:
    """The pass/fail table, a summary line, then every failure's full message.

    Messages in the table are cut to ``width`` columns (default: the
    terminal's, at least 100, or 200 when not writing to a terminal); the
    failures section below the table is complete.
    """
    if width is None:
        width = max(shutil.get_terminal_size((200, 24)).columns, 100) if sys.stdout.isatty() else 200
    lines = [f"check-plugin {plugin.target} ({plugin.how}; plugin {', '.join(plugin.names)}): "
             f"{len(plugin.variants)} variant(s): {', '.join(v.id for v in plugin.variants)}", ""]
    wv = max([len("variant")] + [len(r.variant) for r in rows])
    wc = max([len("check")] + [len(r.check) for r in rows])
    head = f"{'variant':<{wv}}  {'check':<{wc}}  {'kind':<8}  {'result':<6}  {'time':>6}  message"
    lines += [head, "-" * min(len(head) + 30, max(width, len(head)))]
    room = max(width - (wv + wc + 32), 40)
    for r in rows:
        msg = r.summary()
        if len(msg) > room:
            msg = msg[:room - 3] + "..."
        t = f"{r.seconds:5.2f}s" if r.status != SKIP else ""
        lines.append(f"{r.variant:<{wv}}  {r.check:<{wc}}  {r.kind:<8}  {r.status:<6}  {t:>6}  {msg}".rstrip())
    counts = {s: sum(r.status == s for r in rows) for s in (PASS, FAIL, SKIP)}
    lines += ["", f"{counts[PASS]} passed, {counts[FAIL]} failed, {counts[SKIP]} skipped"]
    failures = [r for r in rows if r.status == FAIL]
    if failures:
        lines += ["", "Failures:"]
        for r in failures:
            lines.append(f"\n{r.variant} :: {r.check} ({r.kind})")
            lines += ["    " + m for m in r.message.splitlines()]
    return "\n".join(lines)


def as_json(plugin: Plugin, rows: list[Row], settings: dict) -> str:
    """Machine-readable results: plugin, variants, settings, rows, summary, passed."""
    counts = {s.lower(): sum(r.status == s for r in rows) for s in (PASS, FAIL, SKIP)}
    return json.dumps({
        "target": plugin.target, "how": plugin.how, "plugins": plugin.names,
        "variants": [v.as_dict() for v in plugin.variants], "settings": settings,
        "results": [asdict(r) for r in rows], "summary": counts, "passed": counts["fail"] == 0,
    }, indent=2)


# -- command line ---------------------------------------------------------------------------
def cmd_check_plugin(args) -> int:
    """Run the suite on the plugin named by ``args.target``; 0 all pass, 1 any failure.

    Bad input raises InputError (the caller prints it and exits with 2).
    """
    if args.max_examples < 1:
        raise InputError("--max-examples", f"must be >= 1, got {args.max_examples}")
    plugin = resolve_plugin(args.target)
    progress = None
    if args.verbose:
        def progress(vid, name):
            print(f"  running {vid} :: {name}", file=sys.stderr, flush=True)
    rows = run_suite(plugin, max_examples=args.max_examples, derandomize=args.derandomize, seed=args.seed,
                     properties=args.properties, select=args.select, progress=progress)
    if not rows:
        raise InputError("--select", f"no check of {args.target!r} matches {args.select!r}")
    if args.json:
        print(as_json(plugin, rows, {"max_examples": args.max_examples, "seed": args.seed,
                                     "derandomize": args.derandomize and args.seed is None,
                                     "properties": args.properties, "select": args.select}))
    else:
        print(format_table(plugin, rows))
    return 1 if any(r.status == FAIL for r in rows) else 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``check-plugin`` sub-command to a ``workbench`` sub-parser set."""
    p = subparsers.add_parser(
        "check-plugin", help="run the conformance suite (contract and property checks) on a plugin",
        description="Run the public conformance suite (workbench.testing: contract checks and hypothesis "
                    "property checks) on every variant a third-party plugin contributes, and print a "
                    "pass/fail table with the failing inputs (hypothesis's minimal examples). "
                    "Exit status 0: all passed; 1: a check failed; 2: bad input.")
    p.add_argument("target", metavar=ARGUMENT,
                   help="a plugin module name (wb_example_plugin), an installed distribution "
                        "(wb-example-plugin: its 'workbench' entry points) or a path to a .py file")
    p.add_argument("--max-examples", type=int, default=100, metavar="N",
                   help="hypothesis examples per property check (default 100)")
    p.add_argument("--seed", type=int, default=None, metavar="N",
                   help="random seed for hypothesis (implies --no-derandomize)")
    p.add_argument("--derandomize", action=argparse.BooleanOptionalAction, default=True,
                   help="derandomised, repeatable examples (default); --no-derandomize draws fresh ones")
    p.add_argument("--no-properties", dest="properties", action="store_false",
                   help="run the contract checks only (no hypothesis)")
    p.add_argument("-k", "--select", default="", metavar="TEXT",
                   help="run only the checks whose VARIANT_ID::CHECK contains TEXT (e.g. -k line_ideal_set)")
    p.add_argument("--json", action="store_true", help="print the results as JSON instead of a table")
    p.add_argument("-v", "--verbose", action="store_true", help="print each check as it starts (to stderr)")
    p.set_defaults(func=cmd_check_plugin)
    return p


def main(argv: list[str] | None = None) -> int:
    """``python -m workbench.checkplugin ...``: the sub-command on its own."""
    parser = argparse.ArgumentParser(prog="workbench")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    add_parser(sub)
    args = parser.parse_args(["check-plugin"] + list(sys.argv[1:] if argv is None else argv))
    try:
        return args.func(args)
    except InputError as exc:
        print(f"workbench check-plugin: error: {exc}", file=sys.stderr)
        return 2
    except WorkbenchError as exc:
        print(f"workbench check-plugin: error: the plugin's registration is broken: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("workbench check-plugin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


__all__ = ["Plugin", "Row", "add_parser", "as_json", "cmd_check_plugin", "find_plugin_objects",
           "format_table", "main", "resolve_plugin", "run_suite"]
