"""Plugin triangulate: to be written."""
from workbench.hookspecs import hookimpl


@hookimpl
def workbench_variants():
    return []
