"""Studies: small experiments that produce a figure and a table
(``workbench study NAME``): shading error, hidden surfaces, depth precision."""

from __future__ import annotations


def one_per_algorithm(stage: str, order=()) -> list:
    """Each available algorithm of ``stage`` once, on its fastest CPU
    backend (Numba when available, else the reference), in ``order`` first
    and then by name."""
    from ..registry import get_registry

    rank = {"numba": 0, "reference": 1}
    best = {}
    for v in get_registry().variants(stage=stage, available=True):
        if v.algorithm not in best or rank.get(v.backend, 2) < rank.get(best[v.algorithm].backend, 2):
            best[v.algorithm] = v
    pos = {a: k for k, a in enumerate(order)}
    return sorted(best.values(), key=lambda v: (pos.get(v.algorithm, len(pos)), v.algorithm))
