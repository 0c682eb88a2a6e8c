"""The report's HTML pages in a real browser: every image loads, every local link exists.

Each page the report writes ends with a script that, on ``load``, sets
``data-images-loaded="<loaded>/<total>"`` on <body> (workbench/report/html.py).
Headless Chromium loads the page from disk (``--dump-dom`` after a virtual
time budget) and the test reads that attribute back.  Skipped, with the
reason, where no Chromium is installed (Debian: ``apt-get install -y
chromium chromium-driver``; or point WORKBENCH_CHROMIUM at a binary).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from workbench.report import build_report

from test_report import BENCH, RESULTS, local_targets, page_links

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome")


def find_browser() -> str | None:
    """The Chromium binary: $WORKBENCH_CHROMIUM, else the first of BROWSERS on PATH."""
    env = os.environ.get("WORKBENCH_CHROMIUM")
    if env:
        return env if Path(env).exists() else shutil.which(env)
    return next((p for p in map(shutil.which, BROWSERS) if p), None)


BROWSER = find_browser()
pytestmark = pytest.mark.skipif(
    BROWSER is None, reason="no Chromium binary found (apt-get install -y chromium chromium-driver, "
                            "or set WORKBENCH_CHROMIUM)")


def loaded_images(page: Path) -> tuple[int, int]:
    """(images loaded, images) as the page's own load-check script reports them in Chromium."""
    with tempfile.TemporaryDirectory() as profile:
        out = subprocess.run(
            [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-extensions",
             f"--user-data-dir={profile}", "--virtual-time-budget=5000", "--dump-dom", page.resolve().as_uri()],
            capture_output=True, text=True, timeout=90)
    m = re.search(r'data-images-loaded="(\d+)/(\d+)"', out.stdout)
    assert m, f"no load result in the DOM of {page.name} (exit {out.returncode}): {out.stderr[-2000:]}"
    return int(m.group(1)), int(m.group(2))


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    return build_report(RESULTS, tmp_path_factory.mktemp("browser-report"), [BENCH]).out


def test_every_image_loads_in_chromium(report_dir):
    pages = sorted(report_dir.glob("*.html"))
    assert {p.name for p in pages} >= {"index.html"} and len(pages) >= 3
    for page in pages:
        n_img = len(page_links(page).images)
        ok, total = loaded_images(page)
        assert total == n_img and total > 0, (page.name, ok, total, n_img)
        assert ok == total, f"{page.name}: only {ok} of {total} images loaded"
        for target in local_targets(page):
            assert target.is_file(), f"{page.name} links a missing file {target}"


def test_a_broken_image_is_caught(report_dir, tmp_path):
    """The check can fail: a truncated PNG in a copy of the report is reported as not loaded."""
    copy = tmp_path / "copy"
    shutil.copytree(report_dir, copy)
    victim = next((copy / "figures").glob("ratio--*.png"))
    victim.write_bytes(victim.read_bytes()[:40])
    ok, total = loaded_images(copy / "index.html")
    assert ok == total - 1
