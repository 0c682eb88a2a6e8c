"""Numbers behind the report: Pareto fronts, ratios, slopes, image differences.

* :func:`pareto_front`: the rows that no other row dominates on (time, error).
* :func:`block_ratios`: each row's time relative to the block's reference
  (or to the fastest row where the reference has no time).
* :func:`fit_slope`: the log-log slope of time against a work measure.
* :func:`image_difference`: per-pixel max channel absolute difference of two
  images, and the pixels that one covers and the other does not.

All are O(n log n) in the rows or O(pixels) in the images.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def pareto_front(points) -> list[int]:
    """Indices of the non-dominated points among ``(time, error)`` pairs.

    A point is dominated when another is at least as fast and at most as
    wrong, and strictly better in one of the two (faster, or less wrong).
    Lower is better on both axes.  Equal points do not dominate each other,
    so duplicates are all on the front.  Points with a non-finite coordinate
    (a failed row, an unscored peer) are never on the front.  An empty list
    gives an empty front.

    Returns the indices in increasing time (ties: increasing error).

    >>> pareto_front([(1.0, 0.5), (2.0, 0.0), (3.0, 0.1), (0.5, 0.9), (1.0, 0.6)])
    [3, 0, 1]
    >>> pareto_front([])
    []
    """
    items = [(float(t), float(e), i) for i, (t, e) in enumerate(points)
             if t is not None and e is not None and math.isfinite(t) and math.isfinite(e)]
    items.sort()
    front = []
    best = math.inf  # the smallest error among strictly faster points
    k = 0
    while k < len(items):
        j = k
        while j < len(items) and items[j][0] == items[k][0]:
            j += 1
        group = items[k:j]  # same time, sorted by error
        lowest = group[0][1]
        if lowest < best:
            # Within a time tie only the lowest error survives (others are dominated
            # by it: as fast and strictly less wrong); duplicates of it survive too.
            front += [i for t, e, i in group if e == lowest]
            best = lowest
        k = j
    return front


def block_ratios(block) -> tuple[dict[str, float], str]:
    """Each timed row's median over a baseline's, and the baseline's description.

    The baseline is the block's reference row; where that has no time (it
    failed), the fastest timed row.  Rows without a time are absent from the
    dict.  A block with no timed row gives ``({}, "")``.
    """
    timed = {rid: r.median_s for rid, r in block.rows.items() if r.ok}
    if not timed:
        return {}, ""
    ref = block.reference_row
    if ref is not None and ref.ok and ref.median_s > 0:
        base, what = ref.median_s, f"time / reference ({block.reference})"
    else:
        fastest = min(timed, key=timed.get)
        base, what = timed[fastest], f"time / fastest row ({fastest}; the reference has no time)"
    if base <= 0:
        return {}, ""
    return {rid: t / base for rid, t in timed.items()}, what


def fit_slope(xs, ys) -> float | None:
    """Least-squares slope of log(y) against log(x); None for fewer than two usable points.

    >>> round(fit_slope([10, 100, 1000], [1e-3, 1e-2, 1e-1]), 6)
    1.0
    >>> fit_slope([10], [1.0]) is None
    True
    """
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys)
           if x is not None and y is not None and x > 0 and y > 0]
    if len({p[0] for p in pts}) < 2:
        return None
    lx, ly = np.array(pts).T
    return float(np.polyfit(lx, ly, 1)[0])


@dataclass
class ImageDiff:
    """How an output image differs from the reference's.

    ``heat`` is the per-pixel max channel absolute difference (H, W), or None
    when the shapes differ.  ``only_here`` / ``only_reference`` count pixels
    that differ from the background (the reference's most common colour) in
    this image only / in the reference only.
    """

    shape: tuple
    reference_shape: tuple
    heat: np.ndarray | None
    pixels_differing: int
    only_here: int
    only_reference: int
    max_difference: int

    @property
    def same_shape(self) -> bool:
        """True when the two images can be compared pixel by pixel."""
        return self.heat is not None

    @property
    def fraction(self) -> float:
        """Pixels differing over all pixels (0 for an empty image)."""
        n = self.heat.size if self.heat is not None else 0
        return self.pixels_differing / n if n else 0.0


def _as_rgb(img: np.ndarray) -> np.ndarray:
    img = np.asarray(img)
    if img.ndim == 2:
        img = img[:, :, None]
    if img.shape[2] == 1:
        img = np.repeat(img, 3, axis=2)
    return img[:, :, :3].astype(np.int16)


def _background(img: np.ndarray) -> np.ndarray:
    packed = (img[..., 0].astype(np.int64) << 16) | (img[..., 1].astype(np.int64) << 8) | img[..., 2]
    values, counts = np.unique(packed.ravel(), return_counts=True)
    v = int(values[np.argmax(counts)])
    return np.array([(v >> 16) & 255, (v >> 8) & 255, v & 255], dtype=np.int16)


def image_difference(image: np.ndarray, reference: np.ndarray) -> ImageDiff:
    """Compare two images (uint8, (H, W) or (H, W, C); alpha is ignored).

    Grey images are compared as RGB.  Different shapes give
    ``heat=None`` and zero counts (nothing to compare pixel by pixel).

    >>> a = np.zeros((2, 3, 3), np.uint8); b = a.copy(); b[0, 1] = (0, 200, 7)
    >>> d = image_difference(b, a)
    >>> d.pixels_differing, d.max_difference, d.only_here, d.only_reference
    (1, 200, 1, 0)
    """
    a, r = _as_rgb(image), _as_rgb(reference)
    if a.shape != r.shape or a.size == 0:
        return ImageDiff(tuple(np.shape(image)), tuple(np.shape(reference)), None if a.shape != r.shape
                         else np.zeros(a.shape[:2], np.int16), 0, 0, 0, 0)
    heat = np.abs(a - r).max(axis=2)
    bg = _background(r)
    here = (a != bg).any(axis=2)
    there = (r != bg).any(axis=2)
    return ImageDiff(tuple(np.shape(image)), tuple(np.shape(reference)), heat,
                     int((heat > 0).sum()), int((here & ~there).sum()), int((there & ~here).sum()),
                     int(heat.max()))


def fmt_time(seconds) -> str:
    """A time in seconds with a readable unit; '-' for None.

    >>> fmt_time(0.0123), fmt_time(4.2e-6), fmt_time(61.0), fmt_time(None)
    ('12.3 ms', '4.20 us', '61.0 s', '-')
    """
    if seconds is None or not math.isfinite(seconds):
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if abs(seconds) >= scale or unit == "ns":
            v = seconds / scale
            return f"{v:.0f} {unit}" if v >= 100 else f"{v:.1f} {unit}" if v >= 10 else f"{v:.2f} {unit}"
    return "-"  # pragma: no cover


def fmt_ratio(ratio) -> str:
    """A ratio as '1.23x'; '-' for None.

    >>> fmt_ratio(2.0), fmt_ratio(0.0456), fmt_ratio(None)
    ('2.00x', '0.0456x', '-')
    """
    if ratio is None or not math.isfinite(ratio):
        return "-"
    return f"{ratio:.3g}x" if ratio < 0.1 else f"{ratio:.2f}x"


def fmt_error(value) -> str:
    """A primary error: '0' when exact, 4 significant digits otherwise, '-' for None.

    >>> fmt_error(0.0), fmt_error(0.000123456), fmt_error(None)
    ('0', '0.0001235', '-')
    """
    if value is None or not math.isfinite(value):
        return "-"
    return "0" if value == 0 else f"{value:.4g}"
