"""Variants of the ``vertex`` stage (placeholder until its variants land)."""

from workbench.hookspecs import hookimpl


@hookimpl
def workbench_variants():
    return []
