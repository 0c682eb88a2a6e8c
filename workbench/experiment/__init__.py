"""Experiments: ``workbench compare [EXPERIMENT.toml] --out DIR``.

The runner measures a grid of (workload x variant x size) for the stages
under study, in **blocks** (one stage on one workload at one size, every
variant and peer of it timed in paired interleaved rounds in one process,
and scored against the stage's exact reference), plus scaling **sweeps**
fitted on log-log axes.  Results go to ``DIR/results.json``
(docs/results-schema.md), rewritten atomically after every block so an
interrupted run resumes where it stopped.

Modules: :mod:`.spec` (the TOML definition and its validation),
:mod:`.adapters` (per stage: inputs, calls, checks, scores, images, peers),
:mod:`.child` (the block worker process), :mod:`.timing` (statistics and
fits), :mod:`.store` (the atomic JSON store), :mod:`.runner` (grid,
failures, time limits, resume, Dask) and :mod:`.cli` (the ``compare``
subcommand).  ``default.toml`` is the built-in experiment.
"""

from .runner import execute, plan, run_experiment
from .spec import ExperimentError, load_experiment, parse_experiment

__all__ = ["ExperimentError", "execute", "load_experiment", "parse_experiment", "plan", "run_experiment"]
