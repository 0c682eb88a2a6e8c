"""Input validation shared by the stage boundaries.

Each helper converts its input to the stage's canonical dtype and shape or
raises :class:`workbench.errors.InputError` naming the argument.  Stages call
these once, when a batch enters the stage; variants receive validated data.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError


def as_float_array(value, argument: str, shape_tail: tuple[int, ...] | None = None,
                   finite: bool = True) -> np.ndarray:
    """Return ``value`` as a C-contiguous float64 array.

    ``shape_tail`` fixes the trailing dimensions, e.g. ``(2,)`` for an (N, 2)
    array of points.  Booleans, strings and objects are refused; NaN and inf
    are refused when ``finite``.
    """
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise InputError(argument, f"cannot be read as an array ({exc})") from None
    if arr.dtype.kind not in "iuf":
        raise InputError(argument, f"must hold real numbers, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    _check_shape(arr, argument, shape_tail)
    if finite:
        max_abs(arr, argument)
    return arr


def max_abs(arr: np.ndarray, argument: str) -> float:
    """The largest |element| of a float array, refusing NaN and inf.

    Two reductions (min and max, which propagate NaN) and no temporary
    array: validation stays a small fraction of a stage's cost on large
    batches.  The slow search for the offending index runs only on error.
    """
    if not arr.size:
        return 0.0
    lo, hi = float(arr.min()), float(arr.max())
    if not (np.isfinite(lo) and np.isfinite(hi)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise InputError(argument, f"must be finite, found {arr[tuple(bad)]} at index {tuple(int(b) for b in bad)}")
    return max(-lo, hi)


def as_int_array(value, argument: str, shape_tail: tuple[int, ...] | None = None,
                 bound: int | None = None) -> np.ndarray:
    """Return ``value`` as a C-contiguous int64 array.

    Integer dtypes pass; float arrays pass only if every element is an
    integer value (so ``[1.0, 2.0]`` is fine, ``[1.5]`` and NaN are errors).
    ``bound`` refuses elements with ``abs(x) > bound``.
    """
    try:
        arr = np.asarray(value)
    except Exception as exc:
        raise InputError(argument, f"cannot be read as an array ({exc})") from None
    if arr.dtype.kind == "O":
        raise InputError(argument, "must be a rectangular array of integers (ragged or mixed input)")
    if arr.dtype.kind == "f":
        if arr.size and not np.isfinite(arr).all():
            raise InputError(argument, "must be finite integers, found NaN or inf")
        if arr.size and not (arr == np.round(arr)).all():
            raise InputError(argument, "must hold integer values (pixel indices), found a fraction")
        if arr.size and np.abs(arr).max() >= 2.0 ** 62:
            raise InputError(argument, "integers out of the int64 range")
    elif arr.dtype.kind not in "iu":
        raise InputError(argument, f"must hold integers, got dtype {arr.dtype}")
    if arr.dtype.kind == "u" and arr.size and arr.max() >= 2 ** 62:
        raise InputError(argument, "integers out of the int64 range")
    arr = np.ascontiguousarray(arr, dtype=np.int64)
    _check_shape(arr, argument, shape_tail)
    if bound is not None and arr.size:
        lo, hi = int(arr.min()), int(arr.max())  # no abs(): abs(-2**63) overflows int64
        if lo < -bound or hi > bound:
            worst = lo if -lo > hi else hi
            raise InputError(argument, f"coordinates must satisfy |c| <= {bound}, found {worst}")
    return arr


def _check_shape(arr: np.ndarray, argument: str, shape_tail: tuple[int, ...] | None) -> None:
    if shape_tail is None:
        return
    want = len(shape_tail) + 1
    if arr.ndim != want or tuple(arr.shape[1:]) != tuple(shape_tail):
        tail = ", ".join(str(s) for s in shape_tail)
        raise InputError(argument, f"must have shape (N, {tail}), got {arr.shape}")


def as_image_size(width, height) -> tuple[int, int]:
    """Validate a canvas size: positive integers up to 2**15 on each side."""
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InputError(name, f"must be an integer, got {v!r}")
        if not 1 <= int(v) <= 32768:
            raise InputError(name, f"must lie in [1, 32768], got {v}")
    return int(width), int(height)


#: Frame-buffer and image dtypes the stages accept: native byte order, at most 8 bytes.
SUPPORTED_KINDS = "biuf"


def check_pixel_dtype(dtype: np.dtype, argument: str) -> None:
    """Refuse dtypes the compiled backends cannot address: byte-swapped
    (big-endian on this machine), float16 and extended precision (> 8 bytes)."""
    if dtype.kind not in SUPPORTED_KINDS:
        raise InputError(argument, f"must have a numeric or bool dtype, got {dtype}")
    if not dtype.isnative:
        raise InputError(argument, f"dtype {dtype} is not in native byte order; convert with .astype({dtype.newbyteorder('=').str!r})")
    if dtype.itemsize > 8 or (dtype.kind == "f" and dtype.itemsize < 4):
        raise InputError(argument, f"dtype {dtype} is not supported; use float32 or float64")


def as_framebuffer(framebuffer, argument: str = "framebuffer") -> np.ndarray:
    """Check a frame buffer: a writeable numpy array of shape (H, W) or (H, W, C)
    with a native bool, integer, float32 or float64 dtype."""
    if not isinstance(framebuffer, np.ndarray):
        raise InputError(argument, f"must be a numpy array, got {type(framebuffer).__name__}")
    if framebuffer.ndim not in (2, 3) or framebuffer.shape[0] < 1 or framebuffer.shape[1] < 1:
        raise InputError(argument, f"must have shape (H, W) or (H, W, C), got {framebuffer.shape}")
    if not framebuffer.flags.writeable:
        raise InputError(argument, "must be writeable")
    check_pixel_dtype(framebuffer.dtype, argument)
    return framebuffer


def as_pixel_values(values, dtype: np.dtype, argument: str) -> np.ndarray:
    """Convert colour / fill values to a buffer's dtype, refusing what would
    wrap or truncate: NaN and inf always; for integer buffers, fractions and
    values outside the dtype's range; for bool buffers, anything but 0 and 1."""
    try:
        arr = np.asarray(values)
    except Exception as exc:
        raise InputError(argument, f"cannot be read as numbers ({exc})") from None
    if arr.dtype.kind not in "biuf":
        raise InputError(argument, f"must be numeric, got {arr.dtype} ({values!r})")
    if not arr.size:
        return arr.astype(dtype)
    if arr.dtype.kind == "f" and not np.isfinite(arr).all():
        raise InputError(argument, "must be finite")
    if dtype.kind in "iub":
        if arr.dtype.kind == "f" and not (arr == np.round(arr)).all():
            raise InputError(argument, f"must be whole numbers for a {dtype} buffer, found {arr[arr != np.round(arr)].flat[0]}")
        lo, hi = (0, 1) if dtype.kind == "b" else (np.iinfo(dtype).min, np.iinfo(dtype).max)
        if arr.min() < lo or arr.max() > hi:
            raise InputError(argument, f"must lie in [{lo}, {hi}] for a {dtype} buffer, found {arr.min() if arr.min() < lo else arr.max()}")
    return arr.astype(dtype)


def as_colours(colours, n: int, framebuffer: np.ndarray, argument: str = "colours") -> np.ndarray:
    """Colours for ``n`` primitives, broadcast to (n, C) (or (n,) for a (H, W) buffer)
    in the frame buffer's dtype.  One colour broadcasts to every primitive.
    Values that the buffer's dtype cannot hold exactly are refused (see
    :func:`as_pixel_values`), never wrapped."""
    arr = as_pixel_values(colours, framebuffer.dtype, argument)
    channels = () if framebuffer.ndim == 2 else (framebuffer.shape[2],)
    if arr.ndim == len(channels):
        try:
            arr = np.broadcast_to(arr, (n,) + channels)
        except ValueError:
            raise InputError(argument, f"one colour must have shape {channels}, got {arr.shape}") from None
    if arr.shape != (n,) + channels:
        raise InputError(argument, f"must have shape {(n,) + channels} (one colour per primitive), got {arr.shape}")
    return np.ascontiguousarray(arr)
