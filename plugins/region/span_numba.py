"""Scan-line (span) seed fill: the Numba backend.

The algorithm of :mod:`workbench_plugins.region.span` (Smith 1979; Heckbert,
Graphics Gems I): fill a whole run of interior pixels, then scan windows
``(y, a, b, dy)`` of the rows above and below, with the one-pixel diagonal
extension for 8-connectivity and "leak" windows where a span overhangs its
parent.  The interior test compares the per-pixel class keys of
:func:`workbench_plugins.region.flood_numba.class_key` (multi-channel
pixels as one integer; NaN equals NaN).

Stack: four int64 per window in one array that starts at 4 * (H + W) + 64
windows and doubles when full (the window loop returns to its caller to
grow it, pushing its unfinished window back); it is bounded by 2 + 3 * H * ceil(W / 2)
windows (see the reference module), so the growth always ends.
In-place :meth:`Numba.fill` writes the new value while filling
(C-contiguous 2D integer and bool images; others go through the mask).

Complexity: O(H * W) time; the stack is O(number of spans) in the worst
case, typically O(H + W).  Degenerate input: as the reference.

References: A. R. Smith, "Tint Fill", SIGGRAPH 1979; P. S. Heckbert, "A
Seed Fill Algorithm", Graphics Gems I (1990); Angel & Shreiner 6.10.
"""

from __future__ import annotations

import numba
import numpy as np

from .flood_numba import class_key, fill_in_place


@numba.njit(cache=True, nogil=True)
def _grow(stack):
    """The window stack, doubled (the rare path)."""
    bigger = np.empty(2 * stack.shape[0], np.int64)
    bigger[:stack.shape[0]] = stack
    return bigger


@numba.njit(cache=True, nogil=True)
def _seed_span(key, si, sj, e, stack):
    """Find the seed's run (pixels equal to the seed's key; nothing is filled yet),
    push its two windows (stack top 8) and return the run's ends (left, right)."""
    h, w = key.shape
    target = key[sj, si]
    left = si
    while left > 0 and key[sj, left - 1] == target:
        left -= 1
    right = si
    while right < w - 1 and key[sj, right + 1] == target:
        right += 1
    stack[0], stack[1], stack[2], stack[3] = sj + 1, left - e, right + e, 1
    stack[4], stack[5], stack[6], stack[7] = sj - 1, left - e, right + e, -1
    return left, right


@numba.njit(cache=True, nogil=True)
def _span_windows(key, target, mask, e, stack, top):
    """Process windows until the stack is empty (returns 0) or nearly full
    (returns the stack top, with the unfinished window pushed back).

    Kept apart from the stack's reallocation: a stack array that the hot
    loop may replace slows the loop several times over."""
    h, w = key.shape
    cap = stack.shape[0]
    while top > 0:
        top -= 4
        y = stack[top]
        a = stack[top + 1]
        b = stack[top + 2]
        dy = stack[top + 3]
        if y < 0 or y >= h:
            continue
        x = max(a, 0)
        xend = min(b, w - 1)
        while x <= xend:
            if mask[y, x] != 0 or key[y, x] != target:
                x += 1
                continue
            if top + 16 > cap:
                # no room for three more windows: push back the rest of this one
                # (its known-filled parent columns shrink to [x + e, b - e]: still true)
                stack[top], stack[top + 1], stack[top + 2], stack[top + 3] = y, x, b, dy
                return top + 4
            mask[y, x] = 1                  # fill the run while finding its ends
            left = x
            while left > 0 and mask[y, left - 1] == 0 and key[y, left - 1] == target:
                left -= 1
                mask[y, left] = 1
            right = x
            while right < w - 1 and mask[y, right + 1] == 0 and key[y, right + 1] == target:
                right += 1
                mask[y, right] = 1
            stack[top], stack[top + 1], stack[top + 2], stack[top + 3] = y + dy, left - e, right + e, dy
            top += 4
            if left - e < a + e:            # overhang on the left: back into the parent row
                stack[top], stack[top + 1], stack[top + 2], stack[top + 3] = \
                    y - dy, left - e, min(right + e, a + e - 1), -dy
                top += 4
            if right + e > b - e:           # overhang on the right
                stack[top], stack[top + 1], stack[top + 2], stack[top + 3] = \
                    y - dy, max(left - e, b - e + 1), right + e, -dy
                top += 4
            x = right + 2
    return 0


@numba.njit(cache=True, nogil=True)
def span_region_kernel(key, si, sj, conn, mask, capacity):
    """Mark in ``mask`` (uint8, zeros) the region of key[sj, si], a span at a time.

    ``capacity``: the initial number of windows the stack holds (it grows)."""
    h, w = key.shape
    e = 0 if conn == 4 else 1
    stack = np.empty(4 * max(capacity, 2), np.int64)
    left, right = _seed_span(key, si, sj, e, stack)
    mask[sj, left:right + 1] = 1
    top = _span_windows(key, key[sj, si], mask, e, stack, 8)
    while top > 0:
        stack = _grow(stack)
        top = _span_windows(key, key[sj, si], mask, e, stack, top)


@numba.njit(cache=True, nogil=True)
def _span_windows_in_place(img, old, new, e, stack, top):
    """:func:`_span_windows` for the in-place fill: free pixels are those == old."""
    h, w = img.shape
    cap = stack.shape[0]
    while top > 0:
        top -= 4
        y = stack[top]
        a = stack[top + 1]
        b = stack[top + 2]
        dy = stack[top + 3]
        if y < 0 or y >= h:
            continue
        x = max(a, 0)
        xend = min(b, w - 1)
        while x <= xend:
            if img[y, x] != old:
                x += 1
                continue
            if top + 16 > cap:
                stack[top], stack[top + 1], stack[top + 2], stack[top + 3] = y, x, b, dy
                return top + 4
            img[y, x] = new                 # fill the run while finding its ends
            left = x
            while left > 0 and img[y, left - 1] == old:
                left -= 1
                img[y, left] = new
            right = x
            while right < w - 1 and img[y, right + 1] == old:
                right += 1
                img[y, right] = new
            stack[top], stack[top + 1], stack[top + 2], stack[top + 3] = y + dy, left - e, right + e, dy
            top += 4
            if left - e < a + e:
                stack[top], stack[top + 1], stack[top + 2], stack[top + 3] = \
                    y - dy, left - e, min(right + e, a + e - 1), -dy
                top += 4
            if right + e > b - e:
                stack[top], stack[top + 1], stack[top + 2], stack[top + 3] = \
                    y - dy, max(left - e, b - e + 1), right + e, -dy
                top += 4
            x = right + 2
    return 0


@numba.njit(cache=True, nogil=True)
def span_fill_kernel(img, si, sj, conn, new, capacity):
    """Replace the region of img[sj, si] by ``new`` in place (old != new), a span at a time.

    ``capacity``: the initial number of windows the stack holds (it grows)."""
    h, w = img.shape
    e = 0 if conn == 4 else 1
    old = img[sj, si]
    stack = np.empty(4 * max(capacity, 2), np.int64)
    left, right = _seed_span(img, si, sj, e, stack)
    img[sj, left:right + 1] = new
    top = _span_windows_in_place(img, old, new, e, stack, 8)
    while top > 0:
        stack = _grow(stack)
        top = _span_windows_in_place(img, old, new, e, stack, top)


def initial_capacity(image) -> int:
    """Windows the stack starts with: 4 * (H + W) + 64."""
    return 4 * (image.shape[0] + image.shape[1]) + 64


def _fill_kernel(img, si, sj, conn, new):
    span_fill_kernel(img, si, sj, conn, new, initial_capacity(img))


def _region_kernel(key, si, sj, conn, mask):
    span_region_kernel(key, si, sj, conn, mask, initial_capacity(key))


class Numba:
    """Span (scan-line) seed fill (Numba backend)."""

    def region(self, image, seed_i, seed_j, connectivity=4) -> np.ndarray:
        """Bool (H, W) mask of the seed's ``connectivity``-connected region."""
        key = class_key(image, seed_i, seed_j)
        mask = np.zeros(key.shape, dtype=np.uint8)
        span_region_kernel(key, seed_i, seed_j, connectivity, mask, initial_capacity(key))
        return mask.view(bool)

    def fill(self, image, seed_i, seed_j, connectivity, value) -> None:
        """Write ``value`` into the seed's region of ``image``, in place."""
        fill_in_place(_fill_kernel, _region_kernel, image, seed_i, seed_j, connectivity, value)
