"""Stage ``texture``: texture sampling (Angel & Shreiner 7.4-7.5; OpenGL 4.6
8.14-8.15).

A :class:`Texture` is an image with its mip chain; a sampler turns
texture coordinates ``(s, t)`` (and, for the mipmapped samplers, the
screen-space derivatives of the coordinates) into RGBA samples.

Conventions (docs/conventions.md "Textures", from CONVENTIONS):

* Texel ``(u, v)`` of a ``w x h`` level covers ``[u/w, (u+1)/w) x [v/h,
  (v+1)/h)`` of ``(s, t)`` space and has its centre at ``((u + 0.5) / w,
  (v + 0.5) / h)``.  Arrays are indexed ``[v, u]``: row 0 is ``t`` near 0
  (the bottom of an upright image, as everywhere in the workbench).
* Wrap modes (OpenGL 8.14.2) act on integer texel indices:
  ``repeat`` (``i mod n``; ``s = 1.0`` is texel 0), ``clamp_to_edge``
  (``clamp(i, 0, n - 1)``) and ``mirrored_repeat`` (``(n - 1) -
  mirror((i mod 2n) - n)`` with ``mirror(a) = a if a >= 0 else -(1 + a)``).
* Point sampling takes texel ``(floor(s w), floor(t h))`` wrapped.
  Bilinear takes ``i0 = floor(s w - 0.5)``, ``a = frac(s w - 0.5)``, the
  four texels ``i0, i0 + 1`` (each wrapped) x the same in ``t``, weighted
  ``(1 - a)(1 - b), a(1 - b), (1 - a) b, a b``.
* Mip chain: level k + 1 has sides ``max(1, floor(n_k / 2))``; its texel
  ``(u, v)`` is the exact mean of level-k texels ``2u..2u+1 x 2v..2v+1``
  (a side of size 1 contributes its one texel; the last row or column of
  an odd side is dropped).  Means are computed in float64 and stored as
  float32.
* Level of detail (OpenGL 8.14.1, the "rho = max of the two lengths"
  form): ``lambda = log2(max(|d(u, v)/dx|, |d(u, v)/dy|))`` with ``u = s
  w_0``, ``v = t h_0`` in level-0 texel units and Euclidean lengths.
  ``lambda <= 0`` magnifies (level 0, the sampler's magnification
  filter: nearest for ``point``, bilinear for the others); zero
  derivatives give ``lambda = -inf`` (magnification), never NaN.
  Nearest-mip takes level ``d = ceil(lambda + 1/2) - 1`` (ties ``lambda =
  k + 1/2`` round down to k), clamped to the last level; trilinear blends
  bilinear samples of levels ``floor(lambda)`` and ``floor(lambda) + 1``
  (clamped) by ``frac(lambda)``.

Storage: ``levels[0]`` is the source image, uint8 for an RGBA8 texture or
float32 for a float one, shape ``(h, w, 4)``; ``levels[k > 0]`` are
float32.  Samples are float32 RGBA with RGBA8 texels read as ``value /
255``; the optional uint8 output is ``floor(255 x + 0.5)`` clamped to
[0, 255], computed from the float32 sample.

Protocol of an implementation::

    mipmapped: bool                      # needs derivatives
    checks_finite: bool                  # optional, default False (see below)
    sample(texture, s, t, derivs, wrap, out) -> None | bool

``s``, ``t`` float32 or float64 (P,); ``derivs`` float32/float64 (P, 4)
or (1, 4) (one row for every sample) holding ``ds/dx, dt/dx, ds/dy,
dt/dy``, or None for samplers that are not mipmapped; ``wrap`` a pair of
wrap-mode names (for s and for t); ``out`` float32 (P, 4) or uint8 (P, 4),
written completely.  The stage boundary :func:`sample` validates once;
backends of one algorithm agree within ``TOLERANCE x max(1, max |texel|)``
(float32 output: blending is float32, so the bound scales with the texel
values of a float texture) or 1 level (uint8 output).

Finiteness: the boundary rejects non-finite coordinates and derivatives.
By default it scans them before sampling (a min and a max per array,
about 2.5 ms per 4M coordinates and 9 ms for (4M, 4) derivatives on
this machine).  An implementation that sets ``checks_finite = True``
takes that scan over: it must stay memory-safe on any value (a
non-finite one is sampled as some texel) and return True when it met a
value that may be non-finite; the boundary then runs its exact scan,
which raises :class:`~workbench.errors.InputError` naming the argument
(a false alarm, e.g. an overflow of a finite sum, leaves the samples as
they are).  The output is a fresh array, so nothing of the caller's is
written when the call raises.

Ties of the nearest level: for k >= 1 a footprint rho = fl(2^k sqrt 2)
gives lambda == k + 1/2 exactly (log2's excess of about 1e-16 is below the
float spacing near k + 1/2), so the tie rule is tested there; for k = 0 no
float64 rho has log2(rho) == 0.5, so that tie is tested at its two
neighbouring values.

>>> import numpy as np
>>> tex = Texture.from_array(np.arange(16, dtype=np.float32).reshape(2, 2, 4))
>>> [lvl.shape for lvl in tex.levels]
[(2, 2, 4), (1, 1, 4)]
>>> tex.levels[1][0, 0].tolist()  # the mean of the four texels
[6.0, 7.0, 8.0, 9.0]
>>> wrap_index(np.array([-1, 0, 2, 3]), 2, "mirrored_repeat").tolist()
[0, 0, 1, 0]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

WRAP_MODES = ("repeat", "clamp_to_edge", "mirrored_repeat")
#: Tolerance between backends of one sampler on float32 output, times max(1, max |texel|).
TOLERANCE = 1e-5
#: Largest number of probes the anisotropic sampler takes (GL's max anisotropy).
MAX_ANISOTROPY = 16


def wrap_index(i: np.ndarray, n: int, mode: str) -> np.ndarray:
    """Integer texel indices ``i`` wrapped into ``[0, n)`` by ``mode``
    (OpenGL 4.6 table 8.20).  Any integer is valid input."""
    i = np.asarray(i, dtype=np.int64)
    if mode == "repeat":
        return np.mod(i, n)
    if mode == "clamp_to_edge":
        return np.clip(i, 0, n - 1)
    if mode == "mirrored_repeat":
        a = np.mod(i, 2 * n) - n
        return (n - 1) - np.where(a >= 0, a, -(1 + a))
    raise InputError("wrap", f"unknown wrap mode {mode!r}; choose one of {', '.join(WRAP_MODES)}")


def mip_chain(base: np.ndarray) -> list[np.ndarray]:
    """The mip levels below ``base`` (h, w, C): level k + 1 is the exact
    mean of 2x2 blocks of level k (one texel along a side of size 1; the
    last row or column of an odd side dropped), down to 1 x 1.  Means in
    float64 of the texel values (RGBA8 read as value / 255), stored
    float32.  A 1 x 1 base has no levels below it."""
    scale = 1.0 / 255.0 if base.dtype == np.uint8 else 1.0
    cur = np.asarray(base, dtype=np.float64) * scale
    out = []
    while cur.shape[0] > 1 or cur.shape[1] > 1:
        h, w = cur.shape[:2]
        h2, w2 = max(1, h // 2), max(1, w // 2)
        rows = [cur[0:2 * h2:2], cur[1:2 * h2:2]] if h > 1 else [cur[:1]]
        nxt = np.zeros((h2, w) + cur.shape[2:])
        for r in rows:
            nxt += r
        nxt /= len(rows)
        cols = [nxt[:, 0:2 * w2:2], nxt[:, 1:2 * w2:2]] if w > 1 else [nxt[:, :1]]
        cur = sum(cols) / len(cols)
        out.append(cur.astype(np.float32))
    return out


@dataclass(frozen=True)
class Texture:
    """An RGBA texture and its mip chain (see the module docstring).

    ``levels[0]`` uint8 or float32 (h, w, 4), C-contiguous; ``levels[k]``
    float32 (max(1, h >> k) ..., 4) built by :func:`mip_chain`.
    ``scale`` is 1/255 for uint8 texels, else 1.  ``name`` says where it
    came from (a file, a procedural generator)."""

    levels: tuple
    name: str = "texture"
    scale: float = field(default=1.0)

    @classmethod
    def from_array(cls, image, name: str = "texture", mipmaps: bool = True) -> "Texture":
        """A texture from an (h, w), (h, w, 1), (h, w, 3) or (h, w, 4)
        uint8 or floating array, row 0 at t = 0.  Grey is repeated into
        RGB, a missing alpha is 1 (255).  Floating images must be finite.
        Errors name the problem: an empty image, a wrong shape or dtype."""
        a = np.asarray(image)
        if a.ndim == 2:
            a = a[:, :, None]
        if a.ndim != 3 or a.shape[2] not in (1, 3, 4):
            raise InputError("texture", f"must be (h, w[, 1|3|4]), got shape {np.shape(image)}")
        if a.shape[0] < 1 or a.shape[1] < 1:
            raise InputError("texture", f"must have at least one texel, got {a.shape[1]}x{a.shape[0]}")
        if a.dtype == np.uint8:
            one, dt = 255, np.uint8
        elif a.dtype.kind == "f":
            if not np.all(np.isfinite(a)):
                raise InputError("texture", "texel values must be finite")
            one, dt = 1.0, np.float32
        else:
            raise InputError("texture", f"texels must be uint8 (RGBA8) or floating (float32), got {a.dtype}")
        if a.shape[2] == 1:
            a = np.repeat(a, 3, axis=2)
        if a.shape[2] == 3:
            a = np.concatenate([a, np.full(a.shape[:2] + (1,), one, a.dtype)], axis=2)
        base = np.ascontiguousarray(a, dtype=dt)
        levels = (base, *mip_chain(base)) if mipmaps else (base,)
        return cls(tuple(levels), name, 1.0 / 255.0 if dt == np.uint8 else 1.0)

    @property
    def width(self) -> int:
        return int(self.levels[0].shape[1])

    @property
    def height(self) -> int:
        return int(self.levels[0].shape[0])

    @property
    def n_levels(self) -> int:
        return len(self.levels)

    def level_f32(self, k: int) -> np.ndarray:
        """Level ``k`` as float32 values (level 0 of an RGBA8 texture scaled by 1/255)."""
        lv = self.levels[k]
        return lv.astype(np.float32) * np.float32(self.scale) if lv.dtype == np.uint8 else lv


def lod(texture: Texture, derivs: np.ndarray) -> np.ndarray:
    """Level of detail ``lambda`` (float64, (P,)) from ``derivs`` (P, 4)
    = ds/dx, dt/dx, ds/dy, dt/dy (see the module docstring); zero
    derivatives give -inf."""
    d = np.asarray(derivs, dtype=np.float64)
    w, h = texture.width, texture.height
    rx = np.hypot(d[:, 0] * w, d[:, 1] * h)
    ry = np.hypot(d[:, 2] * w, d[:, 3] * h)
    with np.errstate(divide="ignore"):
        return np.log2(np.maximum(rx, ry))


def nearest_level(lam: np.ndarray, n_levels: int) -> np.ndarray:
    """Nearest-mip level: 0 for ``lambda <= 1/2``, else ``ceil(lambda + 1/2)
    - 1`` (ties round down), clamped to ``n_levels - 1``."""
    lam = np.asarray(lam, dtype=np.float64)
    d = np.where(lam > 0.5, np.ceil(lam + 0.5) - 1.0, 0.0)
    return np.minimum(d, n_levels - 1).astype(np.int64)


def _coords(name, a, p=None, scan=True):
    a = np.asarray(a)
    if a.dtype not in (np.float32, np.float64):
        if a.dtype.kind in "iu" or a.dtype.kind == "f":
            a = a.astype(np.float64)
        else:
            raise InputError(name, f"must be a float array, got {a.dtype}")
    a = np.ascontiguousarray(a)
    if a.ndim != 1 or (p is not None and a.shape[0] != p):
        raise InputError(name, f"must be 1-D with {p if p is not None else 'P'} entries, got shape {a.shape}")
    if scan:
        _require_finite(name, a)
    return a


def _require_finite(name, a, what="texture coordinates") -> None:
    if a is not None and a.size and not (np.isfinite(a.min()) and np.isfinite(a.max())):  # NaN, inf show here
        raise InputError(name, f"{what} must be finite")


def check_wrap(wrap) -> tuple[str, str]:
    """``wrap`` as a pair (s, t) of wrap-mode names; one name means both."""
    pair = (wrap, wrap) if isinstance(wrap, str) else tuple(wrap)
    if len(pair) != 2 or any(m not in WRAP_MODES for m in pair):
        raise InputError("wrap", f"must be one of {', '.join(WRAP_MODES)} or a pair of them, got {wrap!r}")
    return pair


def sample(impl, texture: Texture, s, t, derivs=None, wrap="repeat", dtype=np.float32) -> np.ndarray:
    """Sample ``texture`` at ``(s[p], t[p])`` with sampler ``impl``: the
    stage boundary.  ``derivs`` (P, 4) or (4,) (one footprint for every
    sample) is required by mipmapped samplers and ignored by the others.
    ``dtype`` float32 (values) or uint8 (rounded, see the module docstring).
    Returns (P, 4).  Degenerate input: P = 0 gives a (0, 4) array.  Errors
    (:class:`~workbench.errors.InputError`) name the argument: non-finite
    or mismatched coordinates, a bad wrap mode, missing derivatives."""
    if not isinstance(texture, Texture):
        raise InputError("texture", f"must be a workbench.stages.texture.Texture, got {type(texture).__name__}")
    scan = not getattr(impl, "checks_finite", False)
    s = _coords("s", s, scan=scan)
    t = _coords("t", t, s.shape[0], scan=scan)
    wrap = check_wrap(wrap)
    dtype = np.dtype(dtype)
    if dtype not in (np.float32, np.uint8):
        raise InputError("dtype", f"must be float32 or uint8, got {dtype}")
    if getattr(impl, "mipmapped", False):
        if derivs is None:
            raise InputError("derivs", "this sampler is mipmapped and needs ds/dx, dt/dx, ds/dy, dt/dy")
        d = np.asarray(derivs)
        if d.dtype not in (np.float32, np.float64):
            d = d.astype(np.float64)
        d = np.ascontiguousarray(d.reshape(1, 4) if d.shape == (4,) else d)
        if d.ndim != 2 or d.shape[1] != 4 or d.shape[0] not in (1, s.shape[0]):
            raise InputError("derivs", f"must be (P, 4) with P = {s.shape[0]}, or (4,), got {np.shape(derivs)}")
        if scan or d.shape[0] == 1:
            _require_finite("derivs", d, "derivatives")
    else:
        d = None
    out = np.empty((s.shape[0], 4), dtype)
    if s.shape[0]:
        flagged = impl.sample(texture, s, t, d, wrap, out)
        if flagged and not scan:  # the implementation met a value that may be non-finite: name it
            _require_finite("s", s)
            _require_finite("t", t)
            _require_finite("derivs", d, "derivatives")
    return out


def to_u8(values: np.ndarray) -> np.ndarray:
    """float32 samples to the uint8 output: floor(255 x + 0.5) clamped."""
    v = np.floor(np.asarray(values, dtype=np.float32) * np.float32(255.0) + np.float32(0.5))
    return np.clip(v, 0, 255).astype(np.uint8)
