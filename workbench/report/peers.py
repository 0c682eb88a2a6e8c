"""Where peers compute something different from the workbench's contract.

A peer row (OpenCV, shapely, pycairo ...) is timed on the same workload as
our variants, but it does not always do the same job: a ratio compares
costs, not outputs.  :data:`KNOWN_DIFFERENCES` lists the semantic
differences we know of (measured ones are in docs/benchmarks.md, "Where the
peers compute something else"); :func:`differences_for` picks the ones that
apply to a peer row by its id.

Matching: an entry applies when its ``peer`` name occurs in the row id
(case-insensitive) not followed or preceded by a letter or digit, so
``cv2.fillPoly`` matches ``cv2.fillPoly (one call)`` and
``peer:cv2.fillPoly`` but not ``cv2.fillConvexPoly``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class PeerDifference:
    """One known way a peer's output differs from the contract (docs/conventions.md)."""

    peer: str
    stages: tuple[str, ...]
    text: str

    def matches(self, row_id: str) -> bool:
        """True when ``row_id`` names this peer (see the module docstring)."""
        pat = r"(?<![A-Za-z0-9])" + re.escape(self.peer.lower()) + r"(?![A-Za-z0-9])"
        return re.search(pat, row_id.lower()) is not None


KNOWN_DIFFERENCES: tuple[PeerDifference, ...] = (
    PeerDifference("cv2.fillPoly", ("polyfill",),
                   "paints the outline as well as the interior, and applies the even-odd rule across all "
                   "polygons of one call (where polygons of one call overlap they cancel), where the contract "
                   "fills each polygon on its own with its fill rule and the half-open pixel-centre rule "
                   "(measured on {20/7} stars: per star it misses 15 % of the nonzero pixels and adds 5 %)."),
    PeerDifference("cv2.fillConvexPoly", ("polyfill",),
                   "paints the outline too, so it covers more pixels than the half-open pixel-centre rule "
                   "(16.8 % more on the random-triangle workload)."),
    PeerDifference("shapely.clip_by_rect", ("clip",),
                   "drops segments that only touch the window (a zero-length intersection), which the "
                   "closed window of the contract accepts."),
    PeerDifference("cv2.clipLine", ("clip",),
                   "works on integer points and an integer rectangle (x, y, width, height): fractional "
                   "endpoints are lost, and the closed window [256, 768]^2 is the rectangle (256, 256, 513, 513)."),
    PeerDifference("cv2.polylines", ("line", "line_aa"),
                   "draws every segment of one call in one colour and breaks ties (a midpoint exactly "
                   "between two pixels) by its own rule (11 of 1,036,696 pixels differ from Bresenham on "
                   "the 100,000-segment workload with one colour)."),
    PeerDifference("cv2.line", ("line", "line_aa"),
                   "rasterises with OpenCV's own tie rule (as cv2.polylines), one segment per Python call."),
    PeerDifference("cv2.floodFill", ("region_fill",),
                   "without a mask takes a faster in-place path; with a mask it also returns the region, "
                   "which is what flood_fill(..., return_mask=True) does."),
    PeerDifference("constrained_delaunay_triangles", ("triangulate",),
                   "computes a constrained Delaunay triangulation (GEOS): a different algorithm, so other "
                   "triangles for the same polygon (the same area)."),
    PeerDifference("pycairo", ("polyfill",),
                   "fills with antialiasing off by cairo's own coverage sampling: pixel centres, but edges "
                   "rounded in its 24.8 fixed point with its own tie rule, so edge pixels differ from the "
                   "half-open rule on the same snapped vertices (measured on 10,000 random triangles each "
                   "drawn alone: 3,475 of 3,098,021 pixels, 0.11 %, half added and half missed, in 29 % of "
                   "the triangles; 0.22 % on {20/7} stars, nonzero rule)."),
    PeerDifference("pycairo", ("line",),
                   "strokes one path of all segments (one colour) as 1-pixel-wide butt-capped rectangles "
                   "between the pixel centres, sampled with antialiasing off: not one pixel per major step "
                   "(on 2,000 segments of mean length 100, 40,399 of 182,469 pixels differ from the ideal "
                   "line, deviations up to 0.71 px, and no segment draws both endpoint pixels)."),
    PeerDifference("llvmpipe", ("polyfill",),
                   "Mesa's software OpenGL rasterizes triangles at pixel centres with GL's top-left rule "
                   "(in memory order, y down) on 8-bit subpixel vertices, which in GL's y-up window "
                   "coordinates is the contract's bottom-left half-open rule: measured 0 of 3,098,021 "
                   "pixels differ on 10,000 random triangles (0 also with vertices on pixel centres or "
                   "integers); it draws triangles only (no even-odd or nonzero polygons), and its time "
                   "includes glFinish and reading the frame buffer back."),
    PeerDifference("llvmpipe", ("line",),
                   "draws GL_LINES by the diamond-exit rule: the last pixel of every segment is left out, "
                   "so p0 -> p1 and p1 -> p0 differ (on 2,000 segments of mean length 100, 2,503 of "
                   "182,469 pixels differ from the ideal line, 2,000 of them the missing end pixels)."),
)


def differences_for(row_id: str, stage: str | None = None) -> list[PeerDifference]:
    """The known differences that apply to the peer row ``row_id`` (of ``stage``, when given).

    An unknown peer gives an empty list (the report then says nothing is known).

    >>> [d.peer for d in differences_for("cv2.fillPoly (one call)", "polyfill")]
    ['cv2.fillPoly']
    >>> differences_for("cv2.fillConvexPoly", "polyfill")[0].peer
    'cv2.fillConvexPoly'
    >>> differences_for("my.peer")
    []
    """
    return [d for d in KNOWN_DIFFERENCES if d.matches(row_id) and (stage is None or stage in d.stages)]
