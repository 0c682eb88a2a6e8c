"""The ``compare`` subcommand of the ``workbench`` command line.

    workbench compare [EXPERIMENT.toml] --out DIR [--quiet] [--workers N | --cluster ADDRESS]

Wire it into :func:`workbench.cli.build_parser` with::

    from .experiment.cli import add_parser as add_compare_parser
    add_compare_parser(sub)

Without an experiment file the built-in default experiment runs (every
stage, every available variant, small and medium sizes, scaling sweeps;
a few minutes on two cores).  Rerunning with the same ``--out`` resumes:
finished blocks whose definition did not change are kept.
"""

from __future__ import annotations

import argparse
import signal

from ..errors import InputError


def cmd_compare(args) -> int:
    """Run (or resume) the experiment; print the summary and where the results are."""
    from .runner import run_experiment
    from .spec import load_experiment

    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", f"must be >= 1, got {args.workers}")
    if args.workers and args.cluster:
        raise InputError("--cluster", "give either --workers or --cluster, not both")
    plugins = [p for p in (args.plugin or []) if p]
    from .child import registry_for

    reg = registry_for(plugins)
    exp = load_experiment(args.experiment, reg)
    if args.time_limit is not None:
        if not args.time_limit > 0:
            raise InputError("--time-limit", f"must be positive, got {args.time_limit}")
        exp["time_limit_s"] = float(args.time_limit)
    previous = _stop_on_sigterm()
    try:
        run_experiment(exp, args.out, registry=reg, plugins=plugins, quiet=args.quiet,
                       workers=args.workers, cluster=args.cluster)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    print(f"wrote {args.out}/results.json")
    return 0


def _stop_on_sigterm():
    """Make SIGTERM (``kill PID``) stop the run like Ctrl-C: the running block's
    worker is killed and every finished block is already stored.  Returns the
    previous handler (None off the main thread, where nothing is changed)."""
    def stop(signum, frame):
        raise KeyboardInterrupt

    try:
        return signal.signal(signal.SIGTERM, stop)
    except ValueError:  # not the main thread
        return None


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``compare`` to the ``workbench`` subparsers and return its parser."""
    p = subparsers.add_parser(
        "compare", help="run an experiment: time and score every variant against the exact references",
        description="Run an experiment (TOML; default: the built-in one covering every stage and variant): "
                    "paired interleaved timings, errors against the exact references, output images and "
                    "scaling sweeps, written to DIR/results.json (docs/results-schema.md). An interrupted "
                    "run resumes when rerun with the same --out.")
    p.add_argument("experiment", nargs="?", default=None,
                   help="the experiment file (.toml); default: workbench/experiment/default.toml")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (results.json and images/)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="run blocks on a local Dask cluster of N one-thread worker processes")
    p.add_argument("--cluster", default=None, metavar="ADDRESS",
                   help="run blocks on an existing Dask scheduler (e.g. tcp://host:8786)")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="override the experiment's per-call time limit (seconds)")
    p.add_argument("--plugin", action="append", metavar="MODULE",
                   help="extra plugin module to register (importable; repeatable)")
    p.set_defaults(func=cmd_compare)
    return p
