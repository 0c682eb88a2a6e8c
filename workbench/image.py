"""Frame buffers and PNG output.

Frame buffers are numpy arrays of shape (H, W[, C]) indexed [j, i] with row 0
at the **bottom** (y up, docs/conventions.md "Spaces").  Exported images are
flipped vertically so they look upright in a viewer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError


def new_framebuffer(width: int, height: int, background=(0, 0, 0), channels: int = 3) -> np.ndarray:
    """A (H, W, channels) uint8 buffer filled with ``background``."""
    fb = np.empty((height, width, channels), dtype=np.uint8)
    fb[...] = np.asarray(background, dtype=np.uint8)
    return fb


def to_upright(framebuffer: np.ndarray) -> np.ndarray:
    """The buffer as an image array with row 0 at the top (a vertical flip)."""
    return np.ascontiguousarray(framebuffer[::-1])


def save_png(framebuffer: np.ndarray, path) -> Path:
    """Write a uint8 (H, W), (H, W, 3) or (H, W, 4) buffer as an upright PNG.

    The file is written to a temporary name and renamed, so an interrupted
    write never leaves a truncated PNG behind.
    """
    from PIL import Image

    fb = np.asarray(framebuffer)
    if fb.dtype != np.uint8:
        if fb.dtype.kind == "f":
            fb = np.clip(np.rint(fb * 255.0), 0, 255).astype(np.uint8)
        elif fb.dtype == np.bool_:
            fb = fb.astype(np.uint8) * 255
        else:
            raise InputError("framebuffer", f"cannot save dtype {fb.dtype} as PNG")
    if fb.ndim == 3 and fb.shape[2] not in (1, 3, 4):
        raise InputError("framebuffer", f"cannot save {fb.shape[2]} channels as PNG")
    if fb.ndim == 3 and fb.shape[2] == 1:
        fb = fb[:, :, 0]
    path = Path(path)
    if path.is_dir():
        raise InputError("output", f"{path} is a folder; give a file name such as {path / 'out.png'}")
    tmp = path.with_name(path.name + ".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(to_upright(fb)).save(tmp, format="PNG")
        tmp.replace(path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise InputError("output", f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def save_gif(frames: list[np.ndarray], path, fps: float = 10.0) -> Path:
    """Write uint8 (H, W, 3) frame buffers as an upright animated GIF that
    loops forever, ``fps`` frames per second (written to a temporary name
    and renamed, like :func:`save_png`).  An empty list is an error."""
    from PIL import Image

    if not frames:
        raise InputError("frames", "no frames to write")
    if not (fps > 0):
        raise InputError("fps", f"must be > 0, got {fps}")
    path = Path(path)
    if path.is_dir():
        raise InputError("output", f"{path} is a folder; give a file name such as {path / 'out.gif'}")
    images = [Image.fromarray(to_upright(np.asarray(f, dtype=np.uint8))) for f in frames]
    tmp = path.with_name(path.name + ".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(round(1000 / fps)), loop=0)
        tmp.replace(path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise InputError("output", f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def load_png(path) -> np.ndarray:
    """Read a PNG into a buffer with row 0 at the bottom (the inverse of save_png)."""
    from PIL import Image

    with Image.open(path) as im:
        arr = np.asarray(im)
    return np.ascontiguousarray(arr[::-1])
