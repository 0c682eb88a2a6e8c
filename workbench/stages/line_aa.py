"""Stage ``line_aa``: antialiased lines, pixels with fractional coverage.

Same input as stage ``line`` (:class:`workbench.stages.line.Segments`), same
output type (:class:`workbench.stages.line.Fragments`) with ``coverage`` set.

Definition (Xiaolin Wu, "An efficient antialiasing technique", SIGGRAPH 1991;
textbook 6.12 area averaging): for an x-major segment, in each column i from
i0 to i1 the ideal line between the pixel centres has minor coordinate y
(in pixel-centre units, so pixel j's centre is j).  The two pixels
j = floor(y) and j + 1 get coverage 1 - frac(y) and frac(y); a pixel of zero
coverage is not emitted.  y-major lines swap roles.  With integer endpoints
both endpoint pixels get coverage 1.  The exact reference is this
definition in rational arithmetic; a variant states its tolerance.

Protocol: ``rasterize(segments) -> Fragments`` (coverage in (0, 1]) and
optionally ``draw(segments, framebuffer, colours)`` which blends
``c * colour + (1 - c) * destination``.
"""

from . import line as _line
from .line import Fragments, Segments, check_fragment_budget, scatter  # noqa: F401

#: An antialiased line emits at most two pixels per major-axis step.
PER_STEP = 2


def rasterize(impl, segments) -> Fragments:
    """Validate ``segments`` once (with the two-pixels-per-step budget) and rasterize."""
    return _line.rasterize(impl, segments, per_step=PER_STEP)


def draw(impl, segments, framebuffer, colours) -> None:
    """Validate once and draw (blend) the segments into ``framebuffer``."""
    _line.draw(impl, segments, framebuffer, colours, per_step=PER_STEP)
