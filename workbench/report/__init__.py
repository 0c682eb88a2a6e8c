"""``workbench report``: figures, an HTML index and a Markdown summary of measurements.

Reads the results store of ``workbench compare`` (``DIR/results.json``,
docs/results-schema.md) and, optionally, pytest-benchmark JSON files, and
writes a self-contained report folder::

    OUT/index.html             links everything; the run's machine, versions, git commit, settings
    OUT/summary.md             a table per block (variant, status, median, min, max, ratio, error, first call)
    OUT/gallery-BLOCK.html     per block with images: output, reference, difference heatmap
    OUT/figures/*.png          speed/error per stage, ratio bars per block, scaling per sweep,
                               difference heatmaps, ratio bars per benchmark group
    OUT/images/*.png           the rows' output images, copied

Modules: :mod:`.load` (reading and validating), :mod:`.analysis` (Pareto
fronts, ratios, image differences), :mod:`.peers` (the known semantic
differences of peers), :mod:`.figures`, :mod:`.markdown`, :mod:`.html`,
:mod:`.build` (:func:`build_report`), :mod:`.cli` (the subcommand).

Bad input raises :class:`ReportInputError` (an
:class:`~workbench.errors.InputError`) naming the file and the problem.
"""

from .build import Report, build_report
from .load import ReportInputError, load_benchmarks, load_results

__all__ = ["Report", "ReportInputError", "build_report", "load_benchmarks", "load_results"]
