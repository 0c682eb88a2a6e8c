"""Build a report folder from a results store and pytest-benchmark files.

:func:`build_report` reads the inputs (:mod:`.load`), copies each row's
output image into ``OUT/images/``, compares it with the reference's image
(:func:`~.analysis.image_difference`), draws the figures (:mod:`.figures`)
into ``OUT/figures/``, and writes ``OUT/summary.md`` (:mod:`.markdown`),
``OUT/index.html`` and one ``OUT/gallery-BLOCK.html`` per block with images
(:mod:`.html`).  Every link is relative, so the folder can be moved or
served as it is; every file is written atomically.

A missing or unreadable image does not stop the report: the gallery says
so and the problem is listed under "Warnings".  Cost: O(rows) figures plus
O(pixels) per image comparison.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import Slugger, copy_atomic
from .analysis import ImageDiff, block_ratios, image_difference
from .figures import bench_ratio_figure, diff_figure, ratio_figure, scaling_figure, speed_error_figure
from .load import BenchGroup, Block, ReportInputError, Results, Row, Sweep, load_benchmarks, load_results
from .peers import PeerDifference, differences_for


@dataclass
class GalleryEntry:
    """One row's image in a block's gallery, with its comparison to the reference's image."""

    row_id: str
    kind: str
    image: str | None = None            # relative to OUT
    problem: str = ""                   # why there is no image
    diff: ImageDiff | None = None
    diff_figure: str | None = None      # relative to OUT


@dataclass
class PeerNote:
    """What is known to differ for one peer row, and its measured pixel differences."""

    row_id: str
    differences: list[PeerDifference]
    diff: ImageDiff | None = None
    gallery: str | None = None


@dataclass
class BlockReport:
    """One block's part of the report."""

    block: Block
    ratios: dict[str, float]
    ratio_basis: str
    ratio_figure: str | None = None
    gallery_page: str | None = None
    reference_image: str | None = None
    gallery: list[GalleryEntry] = field(default_factory=list)
    peers: list[PeerNote] = field(default_factory=list)
    slug: str = ""

    def ratio_of(self, row: Row) -> float | None:
        """The row's ratio to the reference: the store's, else computed (None when the reference has no time)."""
        if row.ratio is not None:
            return row.ratio
        if self.ratio_basis.startswith("time / reference"):
            return self.ratios.get(row.id)
        return None


@dataclass
class StageReport:
    """One stage: its blocks and its speed-against-error figure."""

    stage: str
    blocks: list[BlockReport]
    speed_figure: str | None = None


@dataclass
class SweepReport:
    """One scaling sweep and its figure."""

    sweep: Sweep
    figure: str | None = None


@dataclass
class BenchReport:
    """One pytest-benchmark group: its rows' ratios and figure."""

    group: BenchGroup
    figure: str | None = None

    def ratio(self, row) -> float | None:
        """Median over the group's reference row's median."""
        base = self.group.reference.median_s
        return row.median_s / base if base > 0 else None

    def vs_fastest(self, row) -> float | None:
        """Median over the group's fastest median."""
        best = min(r.median_s for r in self.group.rows)
        return row.median_s / best if best > 0 else None


@dataclass
class Report:
    """Everything the Markdown and HTML writers render."""

    out: Path
    results: Results | None
    stages: list[StageReport]
    sweeps: list[SweepReport]
    benches: list[BenchReport]
    warnings: list[str] = field(default_factory=list)

    def failed_rows(self):
        """(block key, row id or '' for a whole block, status, message) for everything that did not run."""
        out = []
        for st in self.stages:
            for br in st.blocks:
                b = br.block
                if b.status != "done":
                    out.append((b.key, "", f"block {b.status}", b.message))
                for rid, r in b.rows.items():
                    if r.status != "ok":
                        out.append((b.key, rid, r.status, r.message))
        return out


def _read_image(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB") if im.mode not in ("L", "RGB", "RGBA") else im)


class _Builder:
    def __init__(self, out: Path):
        self.out = out
        self.slug = Slugger()
        self.warnings: list[str] = []

    def rel(self, path: Path | None) -> str | None:
        return None if path is None else path.relative_to(self.out).as_posix()

    def image(self, results: Results, br: BlockReport, row: Row):
        """Copy a row's image into OUT/images; (relative path, array) or (None, problem)."""
        src = Path(row.image)
        if not src.is_absolute():
            src = results.base / src
        if not src.is_file():
            msg = f"image not found: {row.image}"
            self.warnings.append(f"{br.block.key} / {row.id}: {msg}")
            return None, msg
        try:
            arr = _read_image(src)
        except Exception as exc:  # a corrupt PNG: say so, keep reporting
            msg = f"cannot read image {row.image}: {exc}"
            self.warnings.append(f"{br.block.key} / {row.id}: {msg}")
            return None, msg
        dst = self.out / "images" / f"{br.slug}--{self.slug(row.id)}.png"
        if src.suffix.lower() == ".png":
            copy_atomic(src, dst)
        else:  # another format PIL reads (schema 1 writes PNGs): store it as PNG
            from PIL import Image

            dst.parent.mkdir(parents=True, exist_ok=True)
            tmp = dst.with_name(dst.name + ".tmp")
            Image.fromarray(arr).save(tmp, format="PNG")
            os.replace(tmp, dst)
        return self.rel(dst), arr

    def block(self, results: Results, block: Block) -> BlockReport:
        ratios, basis = block_ratios(block)
        br = BlockReport(block=block, ratios=ratios, ratio_basis=basis, slug=self.slug(block.key))
        p = ratio_figure(block, self.out / "figures" / f"ratio--{br.slug}.png")
        br.ratio_figure = self.rel(p)
        arrays: dict[str, np.ndarray] = {}
        for rid, row in block.rows.items():
            if row.image:
                rel, arr = self.image(results, br, row)
                entry = GalleryEntry(row_id=rid, kind=row.kind)
                if rel is None:
                    entry.problem = arr
                else:
                    entry.image = rel
                    arrays[rid] = arr
                br.gallery.append(entry)
        ref_arr = arrays.get(block.reference) if block.reference else None
        if block.reference in arrays:
            br.reference_image = next(e.image for e in br.gallery if e.row_id == block.reference)
        for e in br.gallery:
            if e.image is None or ref_arr is None or e.row_id == block.reference:
                continue
            e.diff = image_difference(arrays[e.row_id], ref_arr)
            if e.diff.heat is not None:
                p = diff_figure(e.diff, f"{e.row_id} vs {block.reference}",
                                self.out / "figures" / f"diff--{br.slug}--{self.slug(e.row_id)}.png")
                e.diff_figure = self.rel(p)
        if br.gallery:
            br.gallery_page = f"gallery-{br.slug}.html"
        diffs = {e.row_id: e.diff for e in br.gallery}
        for rid, row in block.rows.items():
            if row.kind == "peer":
                br.peers.append(PeerNote(row_id=rid, differences=differences_for(rid, block.stage),
                                         diff=diffs.get(rid), gallery=br.gallery_page if rid in diffs else None))
        return br


def build_report(results=None, out="reports/report", benchmarks=()) -> Report:
    """Write a report folder and return what it holds.

    Parameters
    ----------
    results : str or Path or None
        A results store (``results.json`` or its folder); None for a report
        of benchmark files only.
    out : str or Path
        The report folder (created; files already there are overwritten).
    benchmarks : iterable of str or Path
        pytest-benchmark JSON files; each group becomes a table and a figure.

    Raises
    ------
    ReportInputError
        No input at all, a bad results or benchmark file (all inputs are
        read and validated before anything is written), or an output folder
        that cannot be created.
    """
    from .html import write_html
    from .markdown import write_markdown

    benchmarks = list(benchmarks or ())
    if results is None and not benchmarks:
        raise ReportInputError("RESULTS", "nothing to report: give a results store and/or --benchmarks files")
    res = load_results(results) if results is not None else None
    groups = [g for path in benchmarks for g in load_benchmarks(path)]
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportInputError(out, f"cannot create the output folder: {exc.strerror or exc}") from None
    if res is not None and out.resolve() == res.base.resolve():
        raise ReportInputError(out, "the output folder is the results folder; choose another --out")
    b = _Builder(out)
    stages, sweeps = [], []
    if res is not None:
        for stage in res.stages():
            blocks = [blk for blk in res.blocks.values() if blk.stage == stage]
            st = StageReport(stage=stage, blocks=[b.block(res, blk) for blk in blocks])
            st.speed_figure = b.rel(speed_error_figure(stage, blocks,
                                                       out / "figures" / f"speed-error--{b.slug(stage)}.png"))
            stages.append(st)
        for sw in res.sweeps.values():
            sweeps.append(SweepReport(sweep=sw, figure=b.rel(
                scaling_figure(sw, out / "figures" / f"scaling--{b.slug(sw.key)}.png"))))
    benches = []
    multi = len(benchmarks) > 1
    for g in groups:
        tag = f"{g.source.stem} {g.name}" if multi else g.name
        benches.append(BenchReport(group=g, figure=b.rel(
            bench_ratio_figure(g, out / "figures" / f"bench--{b.slug(tag)}.png"))))
    report = Report(out=out, results=res, stages=stages, sweeps=sweeps, benches=benches, warnings=b.warnings)
    write_markdown(report)
    write_html(report)
    return report
