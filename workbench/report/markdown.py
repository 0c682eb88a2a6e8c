"""The Markdown summary of a report (``OUT/summary.md``).

Per block a table with one line per row: variant, kind, status, median,
min, max, ratio to the reference, primary error and first-call time; then
the failed rows with their messages, the peers' known semantic differences,
the scaling slopes, and the pytest-benchmark groups.  Figures are linked
relatively (``figures/...``), so the summary renders where it lies.
"""

from __future__ import annotations

import json

from ._io import write_text_atomic
from .analysis import fmt_error, fmt_ratio, fmt_time

TABLE_HEADER = ("| variant | kind | status | median | min | max | ratio | primary error | first call |\n"
                "|---|---|---|---:|---:|---:|---:|---:|---:|")


def cell(text) -> str:
    """Text safe inside a Markdown table cell: one line, pipes escaped.

    >>> cell("a|b\\nc")
    'a\\\\|b c'
    """
    return " ".join(str(text).split()).replace("|", "\\|")


def short_message(text: str, limit: int = 300) -> str:
    """The message on one line, cut to ``limit`` characters.

    >>> short_message("one   two three", limit=10)
    'one two...'
    """
    one = " ".join(str(text).split())
    return one if len(one) <= limit else one[: limit - 3] + "..."


def block_table(br) -> list[str]:
    """The Markdown table of one block (a line per row, the reference marked)."""
    lines = [TABLE_HEADER]
    for rid, r in br.block.rows.items():
        name = f"**{rid}** (reference)" if rid == br.block.reference else rid
        lines.append("| " + " | ".join([
            cell(name), r.kind, r.status, fmt_time(r.median_s), fmt_time(r.min_s), fmt_time(r.max_s),
            fmt_ratio(br.ratio_of(r)), fmt_error(r.primary_error), fmt_time(r.first_call_s)]) + " |")
    return lines


def run_lines(res) -> list[str]:
    """Machine, versions, git commit and settings as a bullet list."""
    lines = []
    exp = res.experiment
    if exp:
        keys = ("name", "repeats", "warmup", "time_limit_s", "seed")
        lines.append("- experiment: " + ", ".join(f"{k} {exp[k]}" for k in keys if k in exp))
    for title, d in (("machine", res.machine), ("versions", res.versions), ("settings", res.settings)):
        if d:
            lines.append(f"- {title}: " + ", ".join(f"{k} {cell(json.dumps(v) if isinstance(v, (dict, list)) else v)}"
                                                    for k, v in d.items()))
    lines.append(f"- git commit: {res.git_commit or 'unknown'}")
    return lines


def render_markdown(report) -> str:
    """The summary as Markdown text."""
    res = report.results
    title = (res.experiment.get("name") if res else None) or "benchmarks"
    lines = [f"# workbench report: {title}", "",
             "Times are medians of the repeats (min and max beside them); ratio = median / the block "
             "reference's median (below 1: faster than the reference); primary error: lower is better, "
             "0 = exact (docs/results-schema.md).  [HTML report](index.html)", ""]
    if res is not None:
        lines += ["## Run", ""] + run_lines(res) + [""]
    if report.warnings:
        lines += ["## Warnings", ""] + [f"- {cell(w)}" for w in report.warnings] + [""]
    failed = report.failed_rows()
    if res is not None:
        lines += ["## Failed rows", ""]
        if failed:
            lines += ["| block | row | status | message |", "|---|---|---|---|"]
            lines += [f"| {cell(b)} | {cell(r or '(whole block)')} | {s} | {cell(short_message(m) or '-')} |"
                      for b, r, s, m in failed]
        else:
            lines.append("None: every row ran.")
        lines.append("")
    for st in report.stages:
        lines += [f"## {st.stage}", ""]
        if st.speed_figure:
            lines += [f"![{st.stage}: speed against error]({st.speed_figure})", ""]
        for br in st.blocks:
            b = br.block
            lines += [f"### {cell(b.key)}", "",
                      f"Workload {b.workload}, size {b.size}"
                      + (f", params {json.dumps(b.params)}" if b.params else "")
                      + (f", work {json.dumps(b.work)}" if b.work else "")
                      + f"; block status {b.status}" + (f": {cell(short_message(b.message))}" if b.message else "")
                      + ".", ""]
            if b.rows:
                lines += block_table(br) + [""]
            if br.ratio_figure:
                lines += [f"![ratios]({br.ratio_figure})", ""]
            if br.gallery_page:
                lines += [f"Images, reference and differences: [gallery]({br.gallery_page})", ""]
            if br.peers:
                lines += ["Where the peers compute something different:", ""]
                for note in br.peers:
                    lines += peer_lines(note)
                lines.append("")
    if report.sweeps:
        lines += ["## Scaling", "", "| sweep | variant | points | fitted slopes |", "|---|---|---:|---|"]
        from .figures import sweep_series

        for sr in report.sweeps:
            sw = sr.sweep
            series = sweep_series(sw)
            for vid, pts in sw.points.items():
                slopes = dict(sw.slopes.get(vid, {}))
                if sw.axis not in slopes and vid in series and series[vid][2] is not None:
                    slopes[sw.axis] = series[vid][2]
                text = ", ".join(f"{m} {s:.2f}" for m, s in slopes.items()) or "-"
                lines.append(f"| {cell(sw.key)} | {cell(vid)} | {len(pts)} | {text} |")
        lines.append("")
        lines += [f"![scaling {sr.sweep.key}]({sr.figure})" for sr in report.sweeps if sr.figure] + [""]
    if report.benches:
        lines += ["## pytest-benchmark groups", "",
                  "Ratio = median / the group's reference row's median (the row whose name contains "
                  "'@reference', else the first row); vs fastest = median / the fastest median.", ""]
        for bench in report.benches:
            g = bench.group
            lines += [f"### {cell(g.name)}", "", f"From `{g.source.name}`"
                      + (f", commit {g.commit.get('id', '')[:12]}" if g.commit.get("id") else "")
                      + (f", {g.datetime}" if g.datetime else "") + ".", "",
                      "| benchmark | median | min | max | rounds | ratio | vs fastest |",
                      "|---|---:|---:|---:|---:|---:|---:|"]
            for row in g.rows:
                name = f"**{row.name}** (reference)" if row is g.reference else row.name
                lines.append(f"| {cell(name)} | {fmt_time(row.stats['median'])} | {fmt_time(row.stats['min'])} | "
                             f"{fmt_time(row.stats['max'])} | {int(row.stats.get('rounds', 0))} | "
                             f"{fmt_ratio(bench.ratio(row))} | {fmt_ratio(bench.vs_fastest(row))} |")
            lines.append("")
            if bench.figure:
                lines += [f"![{cell(g.name)}]({bench.figure})", ""]
    return "\n".join(lines).rstrip() + "\n"


def peer_lines(note) -> list[str]:
    """Bullets for one peer row: its known differences and measured pixel differences."""
    out = []
    if note.differences:
        out += [f"- `{note.row_id}` {d.text}" for d in note.differences]
    else:
        out.append(f"- `{note.row_id}`: no semantic difference on record for this peer.")
    d = note.diff
    if d is not None and d.same_shape:
        out.append(f"  - measured here: {d.pixels_differing} pixels differ from the reference's image "
                   f"({100 * d.fraction:.2f} %); {d.only_here} painted only by the peer, "
                   f"{d.only_reference} only by the reference (see the gallery).")
    elif d is not None:
        out.append(f"  - its image is {d.shape}, the reference's {d.reference_shape}: not compared.")
    return out


def write_markdown(report) -> str:
    """Write ``OUT/summary.md`` atomically; returns its path relative to OUT."""
    write_text_atomic(report.out / "summary.md", render_markdown(report))
    return "summary.md"
