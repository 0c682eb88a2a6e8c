"""Helpers shared by the ``hsr`` variants: argument checks the stage boundary leaves to them.

:func:`workbench.stages.hsr.visible` validates the triangles and the depth
test; the scissor and the frame size are checked here, once per call, with
the same :class:`~workbench.errors.InputError` messages as
:func:`workbench.stages.raster.resolve`.
"""

from __future__ import annotations

from workbench.errors import InputError
from workbench.stages.raster import Scissor


def check_frame(scissor, width: int, height: int) -> None:
    """Refuse a non-Scissor, a negative frame size, or a scissor outside the frame."""
    if not isinstance(scissor, Scissor):
        raise InputError("scissor", f"must be a Scissor, got {type(scissor).__name__}")
    if width < 0 or height < 0:
        raise InputError("width", f"frame size must be >= 0, got {width}x{height}")
    if scissor.x1 > width or scissor.y1 > height:
        raise InputError("scissor", f"{scissor} exceeds the {width}x{height} frame buffer")
