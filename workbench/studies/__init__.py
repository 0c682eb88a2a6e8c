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


def timed_render(renderer, repeats: int = 3):
    """(last frame, median seconds) of ``repeats`` renders after one untimed
    warm-up render (JIT compilation)."""
    import time

    import numpy as np

    frame = renderer.render()
    times = []
    for _ in range(max(1, int(repeats))):
        t = time.perf_counter()
        frame = renderer.render()
        times.append(time.perf_counter() - t)
    return frame, float(np.median(times))
