"""Flood fill with an explicit, preallocated stack: the Numba backend.

Same algorithm and result as :mod:`workbench_plugins.region.flood` (Angel &
Shreiner 6.10): pixels are marked when pushed, so a preallocated stack of
H * W flat pixel indices (int64; 8 bytes a pixel, touched only as far as
it is used) can never overflow, and nothing recurses.

Multi-channel images and the interior test
------------------------------------------
The kernels compare one unsigned integer "class key" per pixel
(:func:`class_key`), never floats:

* integer and bool images are viewed (no copy) as the unsigned integer of
  the same size; float images are canonicalised first (-0.0 -> +0.0, every
  NaN -> one NaN) and then viewed, so "equal keys" is exactly the
  reference's "equal values, NaN equals NaN";
* (H, W, C) images whose pixel is 1, 2, 4 or 8 contiguous bytes are viewed
  as one integer per pixel (RGBA uint8 -> uint32); other pixel sizes (RGB
  uint8, float RGB) fall back to the reference's vectorised interior test,
  giving a 0/1 uint8 key.

In-place :meth:`Numba.fill` writes the new value while filling (the "not
yet filled" test is then ``image == old``) for C-contiguous 2D integer and
bool images; other images go through the mask.

Complexity: O(H * W) time, H * W * 8 bytes of stack address space.
Degenerate input: as the reference (1 x 1 image: its pixel).

References: A. R. Smith, "Tint Fill", SIGGRAPH 1979; Angel & Shreiner 6.10.
"""

from __future__ import annotations

import numba
import numpy as np

from .flood import interior

_UNSIGNED = {1: np.uint8, 2: np.uint16, 4: np.uint32, 8: np.uint64}


def class_key(image: np.ndarray, seed_i: int, seed_j: int) -> np.ndarray:
    """A C-contiguous (H, W) unsigned array in which two pixels have equal
    keys iff they are equal in every channel (NaN equals NaN), or, for pixel
    sizes other than 1, 2, 4, 8 bytes, the 0/1 interior mask of the seed."""
    img = image
    if img.dtype.kind == "f":
        img = np.where(np.isnan(img), np.array(np.nan, img.dtype), img + img.dtype.type(0))
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[:, :, 0]
    if img.ndim == 2:
        return np.ascontiguousarray(img).view(_UNSIGNED[img.dtype.itemsize])
    nbytes = img.shape[2] * img.dtype.itemsize
    if nbytes in _UNSIGNED:
        img = np.ascontiguousarray(img)
        return img.view(_UNSIGNED[nbytes]).reshape(img.shape[:2])
    return interior(image, seed_i, seed_j).view(np.uint8)


@numba.njit(cache=True, nogil=True)
def flood_region_kernel(key, si, sj, conn, mask):
    """Mark in ``mask`` (uint8, zeros) the region of key[sj, si]."""
    h, w = key.shape
    target = key[sj, si]
    stack = np.empty(h * w, np.int64)
    mask[sj, si] = 1
    stack[0] = sj * w + si
    top = 1
    while top > 0:
        top -= 1
        p = stack[top]
        j = p // w
        i = p - j * w
        # the 4 edge neighbours, then (8-connected) the 4 corners
        if i + 1 < w and mask[j, i + 1] == 0 and key[j, i + 1] == target:
            mask[j, i + 1] = 1
            stack[top] = p + 1
            top += 1
        if i > 0 and mask[j, i - 1] == 0 and key[j, i - 1] == target:
            mask[j, i - 1] = 1
            stack[top] = p - 1
            top += 1
        if j + 1 < h and mask[j + 1, i] == 0 and key[j + 1, i] == target:
            mask[j + 1, i] = 1
            stack[top] = p + w
            top += 1
        if j > 0 and mask[j - 1, i] == 0 and key[j - 1, i] == target:
            mask[j - 1, i] = 1
            stack[top] = p - w
            top += 1
        if conn == 8:
            for dj in (-1, 1):
                nj = j + dj
                if nj < 0 or nj >= h:
                    continue
                for di in (-1, 1):
                    ni = i + di
                    if 0 <= ni < w and mask[nj, ni] == 0 and key[nj, ni] == target:
                        mask[nj, ni] = 1
                        stack[top] = nj * w + ni
                        top += 1


@numba.njit(cache=True, nogil=True)
def flood_fill_kernel(img, si, sj, conn, new):
    """Replace the region of img[sj, si] by ``new`` in place (old != new)."""
    h, w = img.shape
    old = img[sj, si]
    stack = np.empty(h * w, np.int64)
    img[sj, si] = new
    stack[0] = sj * w + si
    top = 1
    while top > 0:
        top -= 1
        p = stack[top]
        j = p // w
        i = p - j * w
        # the 4 edge neighbours, then (8-connected) the 4 corners
        if i + 1 < w and img[j, i + 1] == old:
            img[j, i + 1] = new
            stack[top] = p + 1
            top += 1
        if i > 0 and img[j, i - 1] == old:
            img[j, i - 1] = new
            stack[top] = p - 1
            top += 1
        if j + 1 < h and img[j + 1, i] == old:
            img[j + 1, i] = new
            stack[top] = p + w
            top += 1
        if j > 0 and img[j - 1, i] == old:
            img[j - 1, i] = new
            stack[top] = p - w
            top += 1
        if conn == 8:
            for dj in (-1, 1):
                nj = j + dj
                if nj < 0 or nj >= h:
                    continue
                for di in (-1, 1):
                    ni = i + di
                    if 0 <= ni < w and img[nj, ni] == old:
                        img[nj, ni] = new
                        stack[top] = nj * w + ni
                        top += 1


def fill_in_place(kernel, region_kernel, image, seed_i, seed_j, connectivity, value) -> None:
    """Shared ``fill``: the in-place kernel where the image allows it, else the mask."""
    if image.ndim == 2 and image.dtype.kind in "biu" and image.flags.c_contiguous:
        u = _UNSIGNED[image.dtype.itemsize]
        bits = image.view(u)
        new = np.asarray(value).astype(image.dtype).reshape(()).view(u)[()]   # cast as flood_fill does
        if bits[seed_j, seed_i] != new:      # old == new: the fill changes nothing
            kernel(bits, seed_i, seed_j, connectivity, new)
        return
    key = class_key(image, seed_i, seed_j)
    mask = np.zeros(key.shape, dtype=np.uint8)
    region_kernel(key, seed_i, seed_j, connectivity, mask)
    image[mask.view(bool)] = value


class Numba:
    """Stack-based flood fill (Numba backend)."""

    def region(self, image, seed_i, seed_j, connectivity=4) -> np.ndarray:
        """Bool (H, W) mask of the seed's ``connectivity``-connected region."""
        key = class_key(image, seed_i, seed_j)
        mask = np.zeros(key.shape, dtype=np.uint8)
        flood_region_kernel(key, seed_i, seed_j, connectivity, mask)
        return mask.view(bool)

    def fill(self, image, seed_i, seed_j, connectivity, value) -> None:
        """Write ``value`` into the seed's region of ``image``, in place."""
        fill_in_place(flood_fill_kernel, flood_region_kernel, image, seed_i, seed_j, connectivity, value)
