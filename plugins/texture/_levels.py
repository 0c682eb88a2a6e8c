"""Texture level layouts shared by the Numba and OpenCL samplers (NumPy only).

:func:`u8_level_words` is every level of an RGBA8 texture as RGBA8 words, the
layout both trilinear backends read for uint8 output: level 0 as it is,
level k >= 1 its float32 means (workbench.stages.texture: exact 2 x 2 means)
rounded to the nearest level, ``floor(255 x + 1/2)``, so within 1/2 level,
at 4 bytes a texel (a quarter of float32 RGBA, half of 16-bit copies: fewer
cache misses under minification).  The samplers' error budget: 1/2 level
from this rounding plus float32 blending (about 1e-5 level) and lambda's
float32 rounding (under 1e-3 level through the level weight), under 0.51
level before the final rounding, so within the stage's one-level tolerance.

:func:`pair_words` is level 0 of an RGBA8 texture with power-of-two sides
and column 0 repeated after the last, the layout from which both bilinear
backends load a row's two texels at once.
"""

from __future__ import annotations

import numpy as np


def u8_level_words(texture) -> tuple[np.ndarray, np.ndarray]:
    """``(words, woff)``: int32 words (little-endian RGBA: R in the low byte)
    of every level concatenated, texel (u, v) of level k at ``woff[k] + v
    w_k + u``.  ``texture`` must be RGBA8 (levels[0] uint8); a 1 x 1 texture
    gives one word.  O(texels)."""
    words = [np.ascontiguousarray(texture.levels[0]).view("<i4").reshape(-1)]
    for lv in texture.levels[1:]:
        q = np.clip(np.floor(lv.astype(np.float32) * np.float32(255.0) + np.float32(0.5)), 0, 255)
        words.append(np.ascontiguousarray(q.astype(np.uint8)).view("<i4").reshape(-1))
    woff = np.zeros(len(words), np.int64)
    woff[1:] = np.cumsum([wd.size for wd in words])[:-1]
    return np.ascontiguousarray(np.concatenate(words)).astype(np.int32, copy=False), woff


def pair_words(texture) -> tuple[np.ndarray, int] | None:
    """``(words, stride)``: level 0 of an RGBA8 ``texture`` as (h, w + 1) int32
    texel words flattened (little-endian RGBA), the extra column a copy of
    column 0, so that for every column i the texels i and i + 1 that
    repeat-wrapping pairs are adjacent words (clamping needs no pad: the
    samplers clamp the left column to [0, w - 2] and weight the edge texel
    alone); ``stride = w + 1``.  None where the layout does not apply: a
    float texture, a side not a power of two, 2**31 words or more, a
    big-endian machine.  4 (w + 1) h bytes; O(texels)."""
    import sys

    lv = texture.levels[0]
    h, w = lv.shape[:2]
    if (lv.dtype != np.uint8 or sys.byteorder != "little" or w & (w - 1) or h & (h - 1)
            or h * (w + 1) >= 2 ** 31):
        return None
    words = np.empty((h, w + 1), np.int32)
    words[:, :w] = np.ascontiguousarray(lv).view("<i4").reshape(h, w)
    words[:, w] = words[:, 0]
    return words.reshape(-1), w + 1
