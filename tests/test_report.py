"""``workbench report``: the report folder from a results store and pytest-benchmark files.

The fixture tests/data/results_fixture.json follows docs/results-schema.md:
three stages, several variants, failed, timed-out and malformed rows, a
failed block, peer rows with images, and a scaling sweep.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from html import escape
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.report import ReportInputError, build_report, load_benchmarks, load_results
from workbench.report.analysis import block_ratios, fit_slope, image_difference, pareto_front
from workbench.report.peers import differences_for

DATA = Path(__file__).resolve().parent / "data"
RESULTS = DATA / "results_fixture.json"
BENCH = DATA / "benchmark_fixture.json"


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links: list[str] = []
        self.images: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img" and a.get("src"):
            self.images.append(a["src"])
        if tag == "a" and a.get("href"):
            self.links.append(a["href"])


def page_links(path: Path) -> _Links:
    """The <a href> and <img src> of one HTML page."""
    p = _Links()
    p.feed(path.read_text(encoding="utf-8"))
    return p


def local_targets(page: Path) -> list[Path]:
    """Every local file an HTML page links or embeds (fragments and anchors dropped); asserts they are relative."""
    links = page_links(page)
    out = []
    for url in links.links + links.images:
        u = urlparse(url)
        if u.scheme in ("http", "https", "mailto"):
            continue
        assert not u.scheme and not url.startswith("/"), f"{page.name}: non-relative link {url!r}"
        if not u.path:
            continue  # "#section"
        out.append((page.parent / unquote(u.path)))
    return out


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return build_report(RESULTS, out, [BENCH])


# --------------------------------------------------------------------------- the report folder


def test_expected_files_exist(report):
    out = report.out
    for name in ("index.html", "summary.md", "gallery-line-random_segments-1000.html",
                 "gallery-polyfill-random_triangles-1000.html",
                 "figures/speed-error--line.png", "figures/speed-error--polyfill.png",
                 "figures/speed-error--clip.png", "figures/ratio--clip-random_segments-100000.png",
                 "figures/scaling--polyfill-random_triangles-primitives.png",
                 "figures/bench--clip-window-small.png", "figures/bench--clip-homogeneous-small.png",
                 "figures/diff--polyfill-random_triangles-1000--cv2.fillConvexPoly.png",
                 "images/line-random_segments-1000--line-bresenham-reference.png"):
        assert (out / name).is_file(), name
    res = load_results(RESULTS)
    for key, block in res.blocks.items():
        if block.rows:
            assert any(out.glob(f"figures/ratio--*{key.split('|')[-1]}.png")), key
    assert not list(out.rglob("*.tmp")), "a temporary file was left behind"
    assert report.warnings == []


def test_every_link_resolves_and_is_relative(report):
    pages = sorted(report.out.glob("*.html"))
    assert len(pages) == 3
    for page in pages:
        for target in local_targets(page):
            assert target.is_file(), f"{page.name} links a missing file {target}"
    index = page_links(report.out / "index.html")
    linked = {unquote(u) for u in index.links + index.images}
    assert "summary.md" in linked
    for page in pages[1:] if pages[0].name == "index.html" else pages:
        if page.name != "index.html":
            assert page.name in linked, f"index does not link {page.name}"
    figures = {f"figures/{p.name}" for p in (report.out / "figures").glob("*.png") if not p.name.startswith("diff--")}
    assert figures <= linked, f"figures not linked from the index: {sorted(figures - linked)}"


def test_folder_can_be_moved(report, tmp_path):
    moved = tmp_path / "elsewhere" / "r"
    shutil.copytree(report.out, moved)
    for page in moved.glob("*.html"):
        for target in local_targets(page):
            assert target.is_file() and moved in target.resolve().parents


def _table_rows(md: str, block_key: str) -> list[str]:
    """The table lines of one block's section in the Markdown summary."""
    head = "### " + block_key.replace("|", "\\|")
    section = md.split(head + "\n", 1)[1].split("\n### ", 1)[0].split("\n## ", 1)[0]
    lines = [ln for ln in section.splitlines() if ln.startswith("| ")]
    return lines[1:]  # drop the header line (the |---| line starts with "|-")


def test_markdown_has_a_row_per_result_row(report):
    md = (report.out / "summary.md").read_text(encoding="utf-8")
    res = load_results(RESULTS)
    for key, block in res.blocks.items():
        rows = _table_rows(md, key)
        assert len(rows) == len(block.rows), (key, rows)
        for rid, row, line in zip(block.rows, block.rows.values(), rows):
            assert rid in line and f"| {row.status} |" in line
    assert "| variant | kind | status | median | min | max | ratio | primary error | first call |" in md
    ref_line = next(ln for ln in _table_rows(md, "line|random_segments|1000") if "bresenham@reference" in ln)
    assert "41.2 ms" in ref_line and "1.00x" in ref_line


def test_failed_rows_appear_with_messages(report):
    md = (report.out / "summary.md").read_text(encoding="utf-8")
    html = (report.out / "index.html").read_text(encoding="utf-8")
    res = load_results(RESULTS)
    failed = [(k, rid, r) for k, b in res.blocks.items() for rid, r in b.rows.items() if r.status != "ok"]
    assert {r.status for _, _, r in failed} == {"failed", "timeout", "malformed"}
    for _, rid, r in failed:
        first_words = " ".join(r.message.split()[:4])
        assert first_words in md, rid
        assert escape(first_words) in html, rid
    assert "KilledWorker" in md and "KilledWorker" in html  # the failed block
    ratio_fig = report.out / "figures/ratio--line-random_segments-1000.png"
    assert ratio_fig.stat().st_size > 1000


def test_run_block_and_peer_differences(report):
    html = (report.out / "index.html").read_text(encoding="utf-8")
    for text in ("570c98fb97d4a58c9e29cd1f08379874d0c4f05b", "Intel(R) Xeon(R) Processor", "0.60.0",
                 "tcp://10.0.0.2:8786", "time_limit_s"):
        assert text in html, text
    md = (report.out / "summary.md").read_text(encoding="utf-8")
    for peer, phrase in (("cv2.fillConvexPoly", "paints the outline"), ("shapely.clip_by_rect", "only touch"),
                         ("cv2.clipLine", "integer"), ("cv2.polylines", "one colour")):
        assert re.search(re.escape(f"`{peer}` ") + ".*" + phrase, md), peer
        assert phrase in html
    # The measured pixel differences of the peer with an image (outline pixels only the peer paints).
    poly = next(b for st in report.stages for b in st.blocks if b.block.key == "polyfill|random_triangles|1000")
    note = next(n for n in poly.peers if n.row_id == "cv2.fillConvexPoly")
    assert note.diff.only_here > 0 and note.diff.only_reference == 0
    assert f"{note.diff.only_here} painted only by the peer" in md


def test_sweep_slopes_in_summary(report):
    md = (report.out / "summary.md").read_text(encoding="utf-8")
    assert "primitives 0.98, pixels 1.01" in md and "primitives 1.03" in md


def test_gallery_shows_output_reference_and_diff(report):
    page = report.out / "gallery-polyfill-random_triangles-1000.html"
    imgs = page_links(page).images
    assert any("cv2.fillConvexPoly" in s and s.startswith("images/") for s in imgs)
    assert any("polyfill-crossing-reference" in s for s in imgs)
    assert any(s.startswith("figures/diff--") for s in imgs)


# --------------------------------------------------------------------------- benchmark import


def test_benchmark_import_groups_and_reference():
    groups = load_benchmarks(BENCH)
    assert [g.name for g in groups] == ["clip-window-small", "clip-homogeneous-small"]
    for g in groups:
        assert len(g.rows) == 4 and "@reference" in g.reference.name
        assert all(r.stats["min"] <= r.stats["median"] <= r.stats["max"] for r in g.rows)


def test_benchmark_reference_falls_back_to_first(tmp_path):
    data = {"benchmarks": [
        {"group": "g", "name": "fast@numba", "stats": {"min": 1.0, "median": 1.0, "max": 1.0, "rounds": 3}},
        {"group": "g", "name": "slow@numba", "stats": {"min": 4.0, "median": 4.0, "max": 5.0, "rounds": 3}},
        {"group": "h", "name": "x@numba", "stats": {"min": 2.0, "median": 2.0, "max": 2.0}},
        {"group": "h", "name": "x@reference", "stats": {"min": 8.0, "median": 8.0, "max": 8.0}},
        {"group": None, "name": "loose", "stats": {"min": 1.0, "median": 1.0, "max": 1.0}}]}
    path = tmp_path / "b.json"
    path.write_text(json.dumps(data))
    g, h, loose = load_benchmarks(path)
    assert g.reference.name == "fast@numba" and h.reference.name == "x@reference" and loose.name == "(no group)"
    rep = build_report(None, tmp_path / "out", [path])
    md = (rep.out / "summary.md").read_text(encoding="utf-8")
    assert "| slow@numba | 4.00 s | 4.00 s | 5.00 s | 3 | 4.00x | 4.00x |" in md
    assert "| x@numba | 2.00 s | 2.00 s | 2.00 s | 0 | 0.25x | 1.00x |" in md
    assert len(list((rep.out / "figures").glob("bench--*.png"))) == 3


def test_results_and_benchmarks_together(report):
    md = (report.out / "summary.md").read_text(encoding="utf-8")
    assert "### clip-window-small" in md and "test_clip_window[small-clip/liang_barsky@numba]" in md


# --------------------------------------------------------------------------- analysis


def test_pareto_front_hand_made():
    pts = [(1.0, 0.5),            # 0 front
           (2.0, 0.0),            # 1 front
           (3.0, 0.1),            # 2 dominated by 1
           (0.5, 0.9),            # 3 front (fastest)
           (1.0, 0.6),            # 4 dominated by 0 (as fast, more wrong)
           (2.0, 0.0),            # 5 duplicate of 1: front
           (4.0, 0.0),            # 6 dominated by 1 (slower, as wrong)
           (float("nan"), 0.0),   # 7 no time: never on the front
           (0.7, float("inf")),   # 8 no error: never on the front
           (0.9, 0.9)]            # 9 dominated by 3
    assert pareto_front(pts) == [3, 0, 1, 5]
    assert pareto_front([(1.0, 1.0)]) == [0]


def _dominated(p, q):
    return q[0] <= p[0] and q[1] <= p[1] and (q[0] < p[0] or q[1] < p[1])


@given(st.lists(st.tuples(st.integers(1, 6), st.integers(0, 6)), max_size=25))
def test_pareto_front_matches_brute_force(pts):
    front = set(pareto_front(pts))
    brute = {i for i, p in enumerate(pts) if not any(_dominated(p, q) for q in pts)}
    assert front == brute


def test_block_ratios_fall_back_to_fastest_when_reference_failed():
    res = load_results(RESULTS)
    block = res.blocks["line|random_segments|1000"]
    ratios, basis = block_ratios(block)
    assert basis.startswith("time / reference") and ratios["line/bresenham@reference"] == 1.0
    block.rows["line/bresenham@reference"].status = "failed"
    ratios, basis = block_ratios(block)
    assert "fastest" in basis and min(ratios.values()) == 1.0
    assert "line/bresenham@reference" not in ratios and "cv2.line" not in ratios


def test_fit_slope_and_image_difference():
    assert math.isclose(fit_slope([1, 10, 100], [2, 20, 200]), 1.0)
    assert fit_slope([5, 5], [1, 2]) is None
    import numpy as np

    a = np.zeros((4, 5, 3), np.uint8)
    b = a.copy()
    b[1, 2] = (10, 40, 0)
    d = image_difference(b, a)
    assert d.pixels_differing == 1 and d.max_difference == 40 and d.heat.shape == (4, 5)
    assert not image_difference(a[:3], a).same_shape


def test_peer_differences_lookup():
    assert [d.peer for d in differences_for("cv2.fillPoly", "polyfill")] == ["cv2.fillPoly"]
    assert [d.peer for d in differences_for("cv2.fillConvexPoly", "polyfill")] == ["cv2.fillConvexPoly"]
    assert differences_for("cv2.fillPoly", "clip") == []
    assert differences_for("somebody.else") == []


# --------------------------------------------------------------------------- bad input


def _write(tmp_path, data, name="results.json"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return path


def _fixture():
    return json.loads(RESULTS.read_text(encoding="utf-8"))


BLOCK = "line|random_segments|1000"
ROW = "line/dda@numba"


def _bad_schema(d):
    d["schema"] = 2


def _no_blocks(d):
    del d["blocks"]


def _block_no_stage(d):
    del d["blocks"][BLOCK]["stage"]


def _bad_status(d):
    d["blocks"][BLOCK]["rows"][ROW]["status"] = "great"


def _bad_median(d):
    d["blocks"][BLOCK]["rows"][ROW]["median_s"] = "fast"


def _ok_without_time(d):
    d["blocks"][BLOCK]["rows"][ROW].update(median_s=None, times_s=[])


def _bad_sweep(d):
    d["sweeps"]["polyfill|random_triangles|primitives"]["points"]["polyfill/scanline@numba"] = 3


@pytest.mark.parametrize("mutate, needle", [
    (_bad_schema, "unsupported schema 2"),
    (_no_blocks, "blocks: missing"),
    (_block_no_stage, f'blocks["{BLOCK}"].stage: missing'),
    (_bad_status, f'rows["{ROW}"].status: expected one of'),
    (_bad_median, f'rows["{ROW}"].median_s: expected a finite number'),
    (_ok_without_time, "missing for a row with status 'ok'"),
    (_bad_sweep, "expected a list of points"),
])
def test_malformed_results_name_file_and_key(tmp_path, mutate, needle):
    d = _fixture()
    mutate(d)
    path = _write(tmp_path, d)
    with pytest.raises(ReportInputError) as info:
        load_results(path)
    assert isinstance(info.value, InputError)
    assert str(path) in str(info.value) and needle in str(info.value), str(info.value)


@pytest.mark.parametrize("text, needle", [
    ("{not json", "not valid JSON: line 1 column 2"),
    ("[1, 2]", "expected an object"),
    ('{"blocks": {}}', "schema: missing"),
    ("\udcff", "cannot read"),
])
def test_unreadable_results(tmp_path, text, needle):
    path = tmp_path / "results.json"
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    with pytest.raises(ReportInputError, match=re.escape(needle)):
        load_results(path)


def test_missing_results_and_folder_input(tmp_path):
    with pytest.raises(ReportInputError, match="no such results file"):
        load_results(tmp_path / "nope.json")
    with pytest.raises(ReportInputError, match="no such results file"):
        load_results(tmp_path)  # a folder without results.json
    shutil.copy(RESULTS, tmp_path / "results.json")
    assert load_results(tmp_path).blocks


@pytest.mark.parametrize("data, needle", [
    ({"machine_info": {}}, "benchmarks: missing or not a list"),
    ({"benchmarks": [{"name": "x", "stats": {"min": 1, "max": 2}}]}, "benchmarks[0].stats.median: missing"),
    ({"benchmarks": [{"name": "x", "stats": {"min": 1, "median": "a", "max": 2}}]}, "stats.median: expected"),
    ({"benchmarks": [{"stats": {}}]}, "benchmarks[0].name: expected a string"),
])
def test_malformed_benchmarks(tmp_path, data, needle):
    path = _write(tmp_path, data, "b.json")
    with pytest.raises(ReportInputError, match=re.escape(needle)):
        load_benchmarks(path)


def test_nan_scores_read_as_null_and_out_is_a_file(tmp_path):
    d = _fixture()
    d["blocks"][BLOCK]["rows"][ROW].update(primary_error=float("nan"), ratio=float("inf"))
    row = load_results(_write(tmp_path, d)).blocks[BLOCK].rows[ROW]
    assert row.primary_error is None and row.ratio is None and row.median_s == 0.00108
    (tmp_path / "file").write_text("x")
    with pytest.raises(ReportInputError, match="cannot create the output folder"):
        build_report(None, tmp_path / "file", [BENCH])


def test_nothing_to_report_and_missing_image(tmp_path):
    with pytest.raises(ReportInputError, match="nothing to report"):
        build_report(None, tmp_path / "out")
    d = _fixture()
    d["blocks"] = {BLOCK: d["blocks"][BLOCK]}
    d["sweeps"] = {}
    d["blocks"][BLOCK]["rows"][ROW]["image"] = "images/gone.png"
    shutil.copytree(DATA / "images", tmp_path / "images")
    rep = build_report(_write(tmp_path, d), tmp_path / "out")
    assert any("image not found: images/gone.png" in w for w in rep.warnings)
    page = (rep.out / "gallery-line-random_segments-1000.html").read_text(encoding="utf-8")
    assert "image not found" in page


# --------------------------------------------------------------------------- command line


def _subcommand_wired() -> bool:
    from workbench.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return "report" in sub.choices


def test_module_cli_errors_exit_2_without_traceback(tmp_path):
    bad = _write(tmp_path, "{oops")
    for argv in ([str(tmp_path / "missing.json")], [str(bad)], ["--benchmarks", str(bad)], []):
        out = subprocess.run([sys.executable, "-m", "workbench.report", *argv, "--out", str(tmp_path / "o")],
                             capture_output=True, text=True)
        assert out.returncode == 2, (argv, out.stderr)
        assert "Traceback" not in out.stderr and "error:" in out.stderr, out.stderr


def test_module_cli_help():
    out = subprocess.run([sys.executable, "-m", "workbench.report", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "usage: workbench report" in out.stdout and "--benchmarks" in out.stdout


def test_module_cli_writes_report(tmp_path, capsys):
    from workbench.report.cli import main

    assert main(["--benchmarks", str(BENCH), "--out", str(tmp_path / "r")]) == 0
    assert "index.html" in capsys.readouterr().out and (tmp_path / "r" / "index.html").is_file()


@pytest.mark.skipif(not _subcommand_wired(), reason="`report` is not wired into workbench/cli.py yet")
def test_workbench_cli(tmp_path, capsys):
    from workbench.cli import main

    assert main(["report", str(tmp_path / "missing.json"), "--out", str(tmp_path / "o")]) == 2
    assert "no such results file" in capsys.readouterr().err
    assert main(["report", str(RESULTS), "--out", str(tmp_path / "o")]) == 0
