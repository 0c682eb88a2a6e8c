"""The report's matplotlib figures (Agg canvas, no pyplot, no display).

* :func:`speed_error_figure`: per stage, one panel per block: median time
  (log x) against ``primary_error`` (symlog y, so exact rows at 0 show),
  every point labelled, the Pareto front (:func:`~.analysis.pareto_front`)
  ringed and joined by a step line.
* :func:`ratio_figure`: per block, time over the reference's (log x) as
  horizontal bars; failed, timed-out and malformed rows keep their bar slot
  and say so in red.
* :func:`scaling_figure`: per sweep, median time against the sweep's work
  measure (log-log), the fitted slopes in the legend.
* :func:`diff_figure`: the per-pixel max channel difference against the
  reference as a heatmap with a colour bar.
* :func:`bench_ratio_figure`: per pytest-benchmark group, median over the
  group's reference row (log x).

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas,
so importing this module changes no global matplotlib state, and saved
atomically.  Each function returns the written path, or None when there is
nothing to draw.  Cost: O(rows) artists per figure; the heatmap is
max-pooled to at most 512 px a side so single-pixel differences stay
visible in big images.
"""

from __future__ import annotations

import math

import numpy as np

from ._io import save_figure_atomic
from .analysis import block_ratios, fit_slope, pareto_front

FAILED_COLOUR = "#c62828"
KIND_COLOURS = {"variant": "#1f77b4", "peer": "#ff7f0e", "reference": "#616161"}


def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _short(row_id: str, stage: str) -> str:
    """``line/bresenham@numba`` -> ``bresenham@numba`` inside a stage's figure."""
    prefix = stage + "/"
    return row_id[len(prefix):] if row_id.startswith(prefix) else row_id


def _block_title(block) -> str:
    return f"{block.workload}, size {block.size}"


def speed_error_figure(stage: str, blocks, path):
    """Speed against error for the blocks of one stage (a panel per block); None if no row is plottable."""
    panels = []
    for b in blocks:
        pts = [(rid, r) for rid, r in b.rows.items() if r.ok and r.primary_error is not None and r.median_s > 0]
        if pts:
            panels.append((b, pts))
    if not panels:
        return None
    ncols = min(2, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig = _figure(6.4 * ncols, 4.4 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    for ax, (b, pts) in zip(axes, panels):
        times = [r.median_s for _, r in pts]
        errs = [r.primary_error for _, r in pts]
        front = pareto_front(list(zip(times, errs)))
        positive = [e for e in errs if e > 0]
        # The linear band of symlog ends at the decade below the smallest non-zero error,
        # so exact rows (0) sit one decade under it.
        linthresh = 10.0 ** math.floor(math.log10(min(positive))) if positive else 1e-3
        for k, (rid, r) in enumerate(pts):
            kind = "reference" if rid == b.reference else r.kind
            ax.scatter([r.median_s], [r.primary_error], color=KIND_COLOURS[kind], zorder=3,
                       marker="s" if r.kind == "peer" else "o", s=36)
            ax.annotate(_short(rid, stage), (r.median_s, r.primary_error), textcoords="offset points",
                        xytext=(5, 5), fontsize=8)
        fx = [times[i] for i in front]
        fy = [errs[i] for i in front]
        ax.scatter(fx, fy, s=160, facecolors="none", edgecolors="#2e7d32", linewidths=1.6, zorder=4,
                   label="Pareto front")
        if len(front) > 1:
            ax.step(fx, fy, where="post", color="#2e7d32", linewidth=1, alpha=0.7, zorder=2)
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=linthresh, linscale=1.0)
        top = max(errs)
        ax.set_ylim(-0.3 * linthresh, (top * 3 if top > 0 else linthresh * 3))
        lo, hi = min(times), max(times)
        ax.set_xlim(lo / 1.8, hi * 2.5)
        ax.set_xlabel("median time (s, log)")
        ax.set_ylabel("primary error (symlog; 0 = exact)")
        failed = [_short(rid, stage) for rid, r in b.rows.items() if not r.ok]
        unscored = [_short(rid, stage) for rid, r in b.rows.items() if r.ok and r.primary_error is None]
        title = _block_title(b)
        if failed:
            title += f"\nnot plotted (no time): {', '.join(failed)}"
        if unscored:
            title += f"\nnot plotted (no error score): {', '.join(unscored)}"
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{stage}: speed against error (lower left is better; ringed: Pareto front)")
    save_figure_atomic(fig, path)
    return path


def ratio_figure(block, path):
    """Ratio bars of one block (log x), failed rows shown as failed; None for a block with no rows."""
    if not block.rows:
        return None
    ratios, what = block_ratios(block)
    ids = list(block.rows)
    fig = _figure(7.5, 0.9 + 0.42 * len(ids))
    ax = fig.subplots()
    ys = np.arange(len(ids))[::-1]
    timed = [v for v in ratios.values() if v > 0]
    lo = min(timed + [1.0]) / 2.5
    hi = max(timed + [1.0]) * 6.0
    for y, rid in zip(ys, ids):
        r = block.rows[rid]
        if rid in ratios and ratios[rid] > 0:
            kind = "reference" if rid == block.reference else r.kind
            ax.barh(y, ratios[rid] - lo, left=lo, color=KIND_COLOURS[kind], height=0.6)
            v = ratios[rid]
            ax.text(v * 1.08, y, f"{v:.3g}x" + (f" ({1 / v:.3g}x faster)" if v < 1 else ""), va="center", fontsize=8)
        else:
            ax.barh(y, hi - lo, left=lo, color="none", edgecolor=FAILED_COLOUR, hatch="//", height=0.6)
            label = r.status.upper() if r.status != "ok" else "NO TIME"
            ax.text(lo * 1.15, y, label, va="center", fontsize=8, color=FAILED_COLOUR, fontweight="bold",
                    bbox={"facecolor": "white", "edgecolor": "none", "pad": 1})
    ax.axvline(1.0, color="black", linewidth=0.8)
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.set_yticks(ys)
    ax.set_yticklabels([_short(rid, block.stage) + (" (peer)" if block.rows[rid].kind == "peer" else "")
                        for rid in ids], fontsize=8)
    ax.set_xlabel((what or "no row has a time") + ", log scale; lower is faster")
    ax.set_title(f"{block.stage}: {_block_title(block)}", fontsize=10)
    ax.grid(True, axis="x", which="both", alpha=0.25)
    save_figure_atomic(fig, path)
    return path


def sweep_series(sweep):
    """Per variant: (x values, median times, slope) along the sweep's axis.

    The x value of a point is its ``axis`` measure (e.g. ``primitives``),
    else its ``size``.  The slope is the sweep's fitted one for the axis,
    else a least-squares fit here.  Variants without a point are left out.
    """
    out = {}
    for vid, pts in sweep.points.items():
        xs = [p.get(sweep.axis, p.get("size")) for p in pts]
        ys = [p["median_s"] for p in pts]
        keep = [(x, y) for x, y in zip(xs, ys) if isinstance(x, (int, float)) and x > 0 and y > 0]
        if not keep:
            continue
        xs, ys = map(list, zip(*keep))
        slope = sweep.slopes.get(vid, {}).get(sweep.axis)
        if slope is None:
            slope = fit_slope(xs, ys)
        out[vid] = (xs, ys, slope)
    return out


def scaling_figure(sweep, path):
    """Scaling curves of one sweep (log-log) with the fitted slopes in the legend; None if empty."""
    series = sweep_series(sweep)
    if not series:
        return None
    fig = _figure(7.0, 4.6)
    ax = fig.subplots()
    for vid, (xs, ys, slope) in series.items():
        extra = [f"{m} {s:.2f}" for m, s in sweep.slopes.get(vid, {}).items() if m != sweep.axis]
        label = _short(vid, sweep.stage) + (f"  slope {slope:.2f}" if slope is not None else "  (one point)")
        if extra:
            label += f" ({', '.join(extra)})"
        ax.plot(xs, ys, marker="o", label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"{sweep.axis} (log)")
    ax.set_ylabel("median time (s, log)")
    ax.set_title(f"{sweep.stage}: {sweep.workload}, scaling with {sweep.axis}\n"
                 "slope = fitted exponent of time against the measure (1 = linear)", fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8)
    save_figure_atomic(fig, path)
    return path


def _max_pool(heat: np.ndarray, limit: int = 512) -> tuple[np.ndarray, int]:
    h, w = heat.shape
    k = max(1, math.ceil(max(h, w) / limit))
    if k == 1:
        return heat, 1
    ph, pw = math.ceil(h / k) * k, math.ceil(w / k) * k
    padded = np.zeros((ph, pw), heat.dtype)
    padded[:h, :w] = heat
    return padded.reshape(ph // k, k, pw // k, k).max(axis=(1, 3)), k


def diff_figure(diff, title: str, path):
    """The heatmap of ``diff.heat`` (max channel |difference|) with a colour bar; None without a heatmap."""
    if diff.heat is None:
        return None
    heat, k = _max_pool(diff.heat)
    fig = _figure(4.6, 4.0)
    ax = fig.subplots()
    im = ax.imshow(heat, cmap="magma", vmin=0, vmax=max(1, int(heat.max())), interpolation="nearest")
    fig.colorbar(im, ax=ax, label="max channel |difference|")
    note = f" (max over {k}x{k} blocks)" if k > 1 else ""
    ax.set_title(f"{title}\n{diff.pixels_differing} pixels differ{note}", fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    save_figure_atomic(fig, path)
    return path


def bench_ratio_figure(group, path):
    """Ratio bars of one pytest-benchmark group: median over the reference row's (log x)."""
    if not group.rows:
        return None
    base = group.reference.median_s
    names = [r.name for r in group.rows]
    fig = _figure(8.0, 0.9 + 0.42 * len(names))
    ax = fig.subplots()
    ys = np.arange(len(names))[::-1]
    ratios = [r.median_s / base if base > 0 else float("nan") for r in group.rows]
    finite = [v for v in ratios if math.isfinite(v) and v > 0] or [1.0]
    lo, hi = min(finite + [1.0]) / 2.5, max(finite + [1.0]) * 4.0
    for y, row, v in zip(ys, group.rows, ratios):
        colour = KIND_COLOURS["reference"] if row is group.reference else (
            KIND_COLOURS["peer"] if "peer" in row.name else KIND_COLOURS["variant"])
        if math.isfinite(v) and v > 0:
            ax.barh(y, v - lo, left=lo, color=colour, height=0.6)
            ax.text(v * 1.08, y, f"{v:.3g}x", va="center", fontsize=8)
    ax.axvline(1.0, color="black", linewidth=0.8)
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.set_yticks(ys)
    ax.set_yticklabels(names, fontsize=7)
    ax.set_xlabel(f"median / median of {group.reference.name} (log; lower is faster)", fontsize=8)
    ax.set_title(f"benchmark group {group.name}", fontsize=10)
    ax.grid(True, axis="x", which="both", alpha=0.25)
    save_figure_atomic(fig, path)
    return path
