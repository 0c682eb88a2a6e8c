"""The ``workbench report`` subcommand.

    workbench report [RESULTS] [--benchmarks B.json ...] --out DIR

RESULTS is a results store of ``workbench compare`` (``results.json`` or
its folder); ``--benchmarks`` adds pytest-benchmark JSON files.  At least
one of the two is needed.  A missing or malformed input raises
:class:`~workbench.report.ReportInputError`, which ``workbench``'s main
turns into one error line and exit status 2 (:func:`main` here does the
same for ``python -m workbench.report``).
"""

from __future__ import annotations

import argparse
import sys

from ..errors import InputError, WorkbenchError

DESCRIPTION = (
    "Write a report folder from a results store of `workbench compare` and/or pytest-benchmark JSON "
    "files: DIR/index.html (links everything), DIR/summary.md (a table per block), per-block image "
    "galleries with difference heatmaps, and figures (speed against error with the Pareto front per "
    "stage, ratio bars per block, scaling curves with fitted slopes, ratio bars per benchmark group). "
    "All links are relative: the folder can be moved.")


def cmd_report(args) -> int:
    """Build the report; print where it is.  Raises ReportInputError on bad input."""
    from .build import build_report
    from .load import ReportInputError

    try:
        report = build_report(args.results, args.out, args.benchmarks or ())
    except OSError as exc:  # the output folder is not writable, the disk is full ...
        raise ReportInputError(args.out, f"cannot write the report: {exc}") from None
    n_blocks = sum(len(st.blocks) for st in report.stages)
    print(f"wrote {report.out / 'index.html'} and {report.out / 'summary.md'} "
          f"({n_blocks} blocks, {len(report.sweeps)} sweeps, {len(report.benches)} benchmark groups)")
    for w in report.warnings:
        print(f"warning: {w}", file=sys.stderr)
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``report`` subcommand to an ``argparse`` subparsers object; returns its parser."""
    p = subparsers.add_parser("report", help="write figures, an HTML index and a Markdown summary of results",
                              description=DESCRIPTION)
    p.add_argument("results", nargs="?", metavar="RESULTS",
                   help="results.json of `workbench compare`, or the folder holding it")
    p.add_argument("--benchmarks", action="extend", nargs="+", metavar="B.json", default=[],
                   help="pytest-benchmark JSON files (`pytest benchmarks --benchmark-json=B.json`) "
                        "whose groups become tables and ratio figures (repeatable)")
    p.add_argument("--out", required=True, metavar="DIR", help="the report folder to write")
    p.set_defaults(func=cmd_report)
    return p


def main(argv: list[str] | None = None) -> int:
    """``python -m workbench.report``: the subcommand on its own, with the CLI's exit statuses."""
    parser = argparse.ArgumentParser(prog="workbench")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    add_parser(sub)
    args = parser.parse_args(["report", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.func(args)
    except InputError as exc:
        print(f"workbench report: error: {exc}", file=sys.stderr)
        return 2
    except WorkbenchError as exc:
        print(f"workbench report: error: {exc}", file=sys.stderr)
        return 1
