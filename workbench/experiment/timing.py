"""Timing statistics of paired, interleaved runs and log-log scaling fits.

The calls themselves are made in the block worker
(:mod:`workbench.experiment.child`): within a block every row (variant or
peer) is called once per round, A B C A B C ..., in one process, so slow
drifts of the machine (frequency, other load) hit every row alike and the
ratios to the stage's reference stay valid.  This module summarises them.

>>> summarise([0.3, 0.1, 0.2])
{'median_s': 0.2, 'min_s': 0.1, 'max_s': 0.3}
>>> round(loglog_slope([10, 100, 1000], [0.001, 0.01, 0.1]), 6)
1.0
"""

from __future__ import annotations

import math
import statistics


def summarise(times: list[float]) -> dict:
    """Median, min and max of the repeats; all None for no repeats."""
    if not times:
        return {"median_s": None, "min_s": None, "max_s": None}
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times)}


def ratio(median: float | None, reference_median: float | None) -> float | None:
    """``median / reference_median``; None when either is missing or the reference is 0."""
    if median is None or not reference_median:
        return None
    return median / reference_median


def loglog_slope(x, y) -> float | None:
    """Least-squares slope of log10(y) against log10(x).

    Points with x or y missing or not positive are left out; None when fewer
    than two points with distinct x remain (no slope can be fitted).
    """
    pts = [(math.log10(a), math.log10(b)) for a, b in zip(x, y)
           if a is not None and b is not None and a > 0 and b > 0]
    if len({p[0] for p in pts}) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    sxy = sum((p[0] - mx) * (p[1] - my) for p in pts)
    return sxy / sxx
