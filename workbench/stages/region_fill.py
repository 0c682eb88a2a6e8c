"""Stage ``region_fill``: seed fill of the connected region of the seed's value.

Conventions (docs/conventions.md, "Region fill"; textbook 6.10 flood fill):

* The region is the set of pixels equal (in every channel) to the seed
  pixel's value and connected to the seed through such pixels, 4-connected
  (edge neighbours) by default, 8-connected (with diagonals) on request.
* Implementations must not recurse on the Python or native stack: a
  4096 x 4096 region must work.
* The image is (H, W) or (H, W, C) of any numeric or bool dtype, indexed
  [j, i]; the seed is a pixel (i, j) inside it (outside: InputError).

Protocol: ``region(image, seed_i, seed_j, connectivity) -> mask``: a bool
(H, W) array of the region.  Implementations may also provide
``fill(image, seed_i, seed_j, connectivity, value)`` which writes ``value``
into the region in place (the mask is then implied; :func:`flood_fill` uses it when no mask is
asked for).

:func:`flood_fill` is the convenience entry: validate, find the region,
write the new value, return the mask.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..validate import as_pixel_values


def check_seed_image(image, seed, connectivity) -> tuple[np.ndarray, int, int, int]:
    if not isinstance(image, np.ndarray):
        raise InputError("image", f"must be a numpy array, got {type(image).__name__}")
    if image.ndim not in (2, 3) or image.shape[0] < 1 or image.shape[1] < 1:
        raise InputError("image", f"must have shape (H, W) or (H, W, C), got {image.shape}")
    if image.dtype.kind not in "biuf" or image.dtype.itemsize > 8:
        raise InputError("image", f"must have a numeric or bool dtype of at most 8 bytes, got {image.dtype}")
    try:
        si, sj = seed
    except (TypeError, ValueError):
        raise InputError("seed", f"must be a pixel (i, j), got {seed!r}") from None
    for name, v in (("i", si), ("j", sj)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InputError("seed", f"{name} must be an integer pixel index, got {v!r}")
    h, w = image.shape[:2]
    if not (0 <= si < w and 0 <= sj < h):
        raise InputError("seed", f"pixel ({si}, {sj}) is outside the {w}x{h} image")
    if connectivity not in (4, 8) or isinstance(connectivity, bool):
        raise InputError("connectivity", f"must be 4 or 8, got {connectivity!r}")
    return image, int(si), int(sj), int(connectivity)


def region(impl, image, seed, connectivity: int = 4) -> np.ndarray:
    """Validate once and return the region mask found by ``impl``."""
    img, si, sj, conn = check_seed_image(image, seed, connectivity)
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[:, :, 0]
    return impl.region(img, si, sj, conn)


def flood_fill(impl, image, seed, value, connectivity: int = 4, return_mask: bool = True):
    """Fill the seed's region of ``image`` with ``value`` in place.

    Returns the region mask, or None when ``return_mask`` is False: then a
    variant with an in-place ``fill`` writes the region directly, without
    building a mask (the fast path the benchmarks and the renderer use).
    A value equal to the seed's value leaves the image unchanged.
    """
    img, si, sj, conn = check_seed_image(image, seed, connectivity)
    if not img.flags.writeable:
        raise InputError("image", "must be writeable")
    chans = () if img.ndim == 2 else (img.shape[2],)
    val = as_pixel_values(value, img.dtype, "value") if img.dtype.kind != "f" else _float_value(value, img.dtype)
    try:
        val = np.broadcast_to(val, chans)
    except ValueError:
        raise InputError("value", f"must broadcast to {chans or 'a scalar'}, got shape {val.shape}") from None
    work = img[:, :, 0] if img.ndim == 3 and img.shape[2] == 1 else img
    if not return_mask and hasattr(impl, "fill"):
        impl.fill(work, si, sj, conn, val.reshape(work.shape[2:]) if work.ndim == 3 else val.reshape(()))
        return None
    mask = impl.region(work, si, sj, conn)
    img[mask] = val
    return mask


def _float_value(value, dtype) -> np.ndarray:
    """Fill values for float images: any real number, NaN and inf included
    (they are legitimate float pixels), never a string or an object."""
    try:
        arr = np.asarray(value)
    except Exception as exc:
        raise InputError("value", f"cannot be read as numbers ({exc})") from None
    if arr.dtype.kind not in "biuf":
        raise InputError("value", f"must be numeric, got {arr.dtype} ({value!r})")
    return arr.astype(dtype)
