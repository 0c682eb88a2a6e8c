"""The HTML pages of a report: ``OUT/index.html`` and one gallery page per block with images.

The index links every figure, every gallery page and the Markdown summary,
and shows the run (machine, versions, git commit, settings), the failed rows
with their messages, a table per block, the peers' known semantic
differences, the scaling slopes and the pytest-benchmark groups.  All links
are relative and all text is escaped.

Each page ends with a small script that, once the page has loaded, writes
``"<images loaded>/<images>"`` into ``document.body.dataset.imagesLoaded``
(the ``data-images-loaded`` attribute); a headless browser test reads it
(tests/test_report_browser.py).  It changes nothing a reader sees.
"""

from __future__ import annotations

import json
from html import escape

from ._io import write_text_atomic
from .analysis import fmt_error, fmt_ratio, fmt_time
from .figures import sweep_series
from .markdown import short_message

CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.failed td { background: #fdecea; }
tr.ref td:first-child { font-weight: bold; }
.status-ok { color: #2e7d32; } .status-bad { color: #c62828; font-weight: bold; }
img.fig { max-width: 100%; }
td.diff img.fig { width: 360px; max-width: none; }
img.px { image-rendering: pixelated; width: 256px; border: 1px solid #ccc; }
pre { white-space: pre-wrap; margin: 0; font-size: 0.85em; }
nav a { margin-right: 1em; }
.note { color: #555; font-size: 0.9em; }
"""

LOAD_CHECK = """<script>
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (im) { return im.complete && im.naturalWidth > 0; }).length;
  document.body.dataset.imagesLoaded = ok + "/" + imgs.length;
});
</script>"""


def e(text) -> str:
    """Escaped text (quotes included), for element content and attribute values."""
    return escape(str(text), quote=True)


def page(title: str, body: list[str]) -> str:
    """A complete HTML page around ``body`` (already escaped HTML fragments)."""
    return "\n".join(["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
                      f"<title>{e(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>",
                      *body, LOAD_CHECK, "</body>", "</html>", ""])


def figure(src: str | None, alt: str) -> str:
    """A linked figure image, or nothing when the figure was not drawn."""
    if not src:
        return ""
    return f'<p><a href="{e(src)}"><img class="fig" src="{e(src)}" alt="{e(alt)}"></a></p>'


def _status(status: str) -> str:
    cls = "status-ok" if status in ("ok", "done") else "status-bad"
    return f'<span class="{cls}">{e(status)}</span>'


def _kv_table(d: dict) -> str:
    rows = "".join(f"<tr><th>{e(k)}</th><td>{e(json.dumps(v) if isinstance(v, (dict, list)) else v)}</td></tr>"
                   for k, v in d.items())
    return f"<table>{rows}</table>" if rows else '<p class="note">(not recorded)</p>'


def run_section(res) -> list[str]:
    """The machine, versions, git commit, settings and experiment block."""
    exp = {k: v for k, v in res.experiment.items() if k not in ("studies", "sweeps")}
    out = ['<h2 id="run">Run</h2>', f'<p>Results file: <code>{e(res.path.name)}</code>; '
           f'git commit: <code>{e(res.git_commit or "unknown")}</code></p>']
    for title, d in (("Experiment", exp), ("Machine", res.machine), ("Versions", res.versions),
                     ("Settings", res.settings)):
        out += [f"<h3>{title}</h3>", _kv_table(d)]
    studies = res.experiment.get("studies") or []
    if studies:
        out.append("<h3>Studies</h3><table><tr><th>stage</th><th>variants</th><th>workloads</th><th>peers</th></tr>")
        for s in studies:
            if isinstance(s, dict):
                variants = ", ".join(map(str, s.get("variants") or []))
                out.append(f"<tr><td>{e(s.get('stage', ''))}</td><td>{e(variants)}</td>"
                           f"<td>{e(json.dumps(s.get('workloads') or []))}</td>"
                           f"<td>{e(', '.join(map(str, s.get('peers') or [])))}</td></tr>")
        out.append("</table>")
    return out


def block_table(br) -> str:
    """The HTML table of one block."""
    head = ("<tr><th>variant</th><th>kind</th><th>status</th><th>median</th><th>min</th><th>max</th>"
            "<th>ratio</th><th>primary error</th><th>first call</th><th>message</th></tr>")
    rows = []
    for rid, r in br.block.rows.items():
        cls = "ref" if rid == br.block.reference else ("failed" if r.status != "ok" else "")
        name = e(rid) + (" (reference)" if rid == br.block.reference else "")
        rows.append(f'<tr class="{cls}"><td>{name}</td><td>{e(r.kind)}</td><td>{_status(r.status)}</td>'
                    f'<td class="n">{fmt_time(r.median_s)}</td><td class="n">{fmt_time(r.min_s)}</td>'
                    f'<td class="n">{fmt_time(r.max_s)}</td><td class="n">{fmt_ratio(br.ratio_of(r))}</td>'
                    f'<td class="n">{fmt_error(r.primary_error)}</td><td class="n">{fmt_time(r.first_call_s)}</td>'
                    f'<td>{e(short_message(r.message, 160))}</td></tr>')
    return "<table>" + head + "".join(rows) + "</table>"


def peer_section(br, link_gallery: bool = True) -> list[str]:
    """The peers' known semantic differences and measured pixel differences for one block."""
    if not br.peers:
        return []
    out = ["<h4>Where the peers compute something different</h4>", "<ul>"]
    for note in br.peers:
        items = [f"<code>{e(note.row_id)}</code> {e(d.text)}" for d in note.differences] or [
            f"<code>{e(note.row_id)}</code>: no semantic difference on record for this peer."]
        d = note.diff
        if d is not None and d.same_shape:
            link = f' (<a href="{e(note.gallery)}">gallery</a>)' if note.gallery and link_gallery else ""
            items.append(f"measured here: {d.pixels_differing} pixels differ from the reference's image "
                         f"({100 * d.fraction:.2f} %): {d.only_here} painted only by the peer, "
                         f"{d.only_reference} only by the reference{link}.")
        out += [f"<li>{i}</li>" for i in items]
    out.append("</ul>")
    return out


def gallery_page(report, br) -> str:
    """The gallery of one block: each row's image, the reference's, and the difference heatmap."""
    b = br.block
    body = [f"<h1>Gallery: {e(b.key)}</h1>",
            '<nav><a href="index.html">report index</a><a href="summary.md">summary (Markdown)</a></nav>',
            f'<p class="note">Images are upright (row 0 of the frame buffer at the bottom). The heatmap is the '
            f'per-pixel maximum over channels of |image - reference image|; reference: '
            f'<code>{e(b.reference or "none")}</code>.</p>',
            "<table><tr><th>row</th><th>output</th><th>reference</th><th>difference</th><th>pixels</th></tr>"]
    for g in br.gallery:
        out_cell = (f'<a href="{e(g.image)}"><img class="px" src="{e(g.image)}" alt="{e(g.row_id)}"></a>'
                    if g.image else f'<span class="status-bad">{e(g.problem)}</span>')
        if g.row_id == b.reference:
            ref_cell, diff_cell, stats = "(this is the reference)", "", ""
        else:
            ref_cell = (f'<img class="px" src="{e(br.reference_image)}" alt="reference">'
                        if br.reference_image else "(no reference image)")
            diff_cell = figure(g.diff_figure, f"difference {g.row_id}") if g.diff_figure else ""
            d = g.diff
            if d is None:
                stats = ""
            elif not d.same_shape:
                stats = f"shape {e(d.shape)} vs {e(d.reference_shape)}: not compared"
            else:
                stats = (f"{d.pixels_differing} differ ({100 * d.fraction:.2f} %), max {d.max_difference}; "
                         f"{d.only_here} only here, {d.only_reference} only in the reference")
        body.append(f"<tr><td><code>{e(g.row_id)}</code> ({e(g.kind)})</td><td>{out_cell}</td>"
                    f'<td>{ref_cell}</td><td class="diff">{diff_cell}</td><td>{stats}</td></tr>')
    body.append("</table>")
    body += peer_section(br, link_gallery=False)
    return page(f"gallery {b.key}", body)


def index_page(report) -> str:
    """The report's index page."""
    res = report.results
    title = (res.experiment.get("name") if res else None) or "benchmarks"
    nav = ['<a href="summary.md">summary (Markdown)</a>']
    if res is not None:
        nav += ['<a href="#run">run</a>', '<a href="#failed">failed rows</a>']
    nav += [f'<a href="#stage-{e(st.stage)}">{e(st.stage)}</a>' for st in report.stages]
    if report.sweeps:
        nav.append('<a href="#scaling">scaling</a>')
    if report.benches:
        nav.append('<a href="#benchmarks">benchmark groups</a>')
    body = [f"<h1>workbench report: {e(title)}</h1>", "<nav>" + "".join(nav) + "</nav>",
            '<p class="note">Ratio = median / the block reference\'s median (below 1: faster than the '
            "reference). Primary error: lower is better, 0 = exact. Times are medians of interleaved repeats; "
            "the first call (JIT compilation) is timed apart.</p>"]
    if res is not None:
        body += run_section(res)
    if report.warnings:
        body += ["<h2>Warnings</h2>", "<ul>"] + [f"<li>{e(w)}</li>" for w in report.warnings] + ["</ul>"]
    if res is not None:
        failed = report.failed_rows()
        body.append('<h2 id="failed">Failed rows</h2>')
        if failed:
            body.append("<table><tr><th>block</th><th>row</th><th>status</th><th>message</th></tr>")
            body += [f'<tr class="failed"><td>{e(b)}</td><td>{e(r or "(whole block)")}</td><td>{_status(s)}</td>'
                     f"<td><pre>{e(m or '-')}</pre></td></tr>" for b, r, s, m in failed]
            body.append("</table>")
        else:
            body.append("<p>None: every row ran.</p>")
    for st in report.stages:
        body += [f'<h2 id="stage-{e(st.stage)}">{e(st.stage)}</h2>', figure(st.speed_figure, f"{st.stage} speed/error")]
        for br in st.blocks:
            b = br.block
            body.append(f"<h3>{e(b.key)}</h3>")
            facts = [f"workload {e(b.workload)}", f"size {e(b.size)}", f"status {_status(b.status)}"]
            if b.params:
                facts.append(f"params {e(json.dumps(b.params))}")
            if b.work:
                facts.append(f"work {e(json.dumps(b.work))}")
            if b.where:
                facts.append(f"ran on {e(b.where)}")
            body.append(f"<p>{'; '.join(facts)}</p>")
            if b.message:
                body.append(f"<pre>{e(b.message)}</pre>")
            if b.rows:
                body.append(block_table(br))
            if br.ratio_basis and not br.ratio_basis.startswith("time / reference"):
                body.append(f'<p class="note">Bars: {e(br.ratio_basis)}.</p>')
            body.append(figure(br.ratio_figure, f"ratios {b.key}"))
            if br.gallery_page:
                body.append(f'<p><a href="{e(br.gallery_page)}">Gallery: images, reference, differences</a></p>')
            body += peer_section(br)
    if report.sweeps:
        body += ['<h2 id="scaling">Scaling</h2>',
                 "<table><tr><th>sweep</th><th>variant</th><th>points</th><th>fitted slopes</th></tr>"]
        for sr in report.sweeps:
            series = sweep_series(sr.sweep)
            for vid, pts in sr.sweep.points.items():
                slopes = dict(sr.sweep.slopes.get(vid, {}))
                if sr.sweep.axis not in slopes and vid in series and series[vid][2] is not None:
                    slopes[sr.sweep.axis] = series[vid][2]
                body.append(f"<tr><td>{e(sr.sweep.key)}</td><td>{e(vid)}</td><td class='n'>{len(pts)}</td>"
                            f"<td>{e(', '.join(f'{m} {s:.2f}' for m, s in slopes.items()) or '-')}</td></tr>")
        body.append("</table>")
        body += [figure(sr.figure, f"scaling {sr.sweep.key}") for sr in report.sweeps]
    if report.benches:
        body += ['<h2 id="benchmarks">pytest-benchmark groups</h2>',
                 '<p class="note">Ratio = median / the group\'s reference row (its name contains '
                 "'@reference', else the first row); vs fastest = median / the fastest median.</p>"]
        for bench in report.benches:
            g = bench.group
            src = f"from {g.source.name}" + (f", commit {g.commit.get('id', '')[:12]}" if g.commit.get("id") else "")
            body += [f"<h3>{e(g.name)}</h3>", f'<p class="note">{e(src)}</p>',
                     "<table><tr><th>benchmark</th><th>median</th><th>min</th><th>max</th><th>rounds</th>"
                     "<th>ratio</th><th>vs fastest</th></tr>"]
            for row in g.rows:
                cls = "ref" if row is g.reference else ""
                body.append(f'<tr class="{cls}"><td>{e(row.name)}</td>'
                            f'<td class="n">{fmt_time(row.stats["median"])}</td>'
                            f'<td class="n">{fmt_time(row.stats["min"])}</td>'
                            f'<td class="n">{fmt_time(row.stats["max"])}</td>'
                            f'<td class="n">{int(row.stats.get("rounds", 0))}</td>'
                            f'<td class="n">{fmt_ratio(bench.ratio(row))}</td>'
                            f'<td class="n">{fmt_ratio(bench.vs_fastest(row))}</td></tr>')
            body.append("</table>")
            body.append(figure(bench.figure, f"benchmark group {g.name}"))
    return page(f"workbench report: {title}", [b for b in body if b])


def write_html(report) -> list[str]:
    """Write the index and the gallery pages atomically; returns their paths relative to OUT."""
    written = []
    for st in report.stages:
        for br in st.blocks:
            if br.gallery_page:
                write_text_atomic(report.out / br.gallery_page, gallery_page(report, br))
                written.append(br.gallery_page)
    write_text_atomic(report.out / "index.html", index_page(report))
    return ["index.html"] + written
