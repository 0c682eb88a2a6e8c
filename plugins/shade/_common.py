"""Helpers shared by the shade variants: the checks every ``light`` makes first.

The stage boundary (:func:`workbench.stages.shade.light`) checks shapes and
material indices; the shared conventions add two rules that it leaves to
the variants: "normals are normalised before use; a zero-length normal is
an error", and bad input (a non-finite point) is refused, never answered
with NaN.  :func:`prepared_normals` does both for the readable references
(O(N), NumPy); the Numba backends make the same checks in a kernel and
normalise inside the lighting kernel (see ``_lighting_numba``).

References: Angel & Shreiner 5.4 (computation of vectors: "we first
normalize both l and n").
"""

from __future__ import annotations

import numpy as np

from workbench.errors import InputError
from workbench.stages.shade import unit_normals


def check_points(points: np.ndarray) -> None:
    """Refuse a non-finite eye-space point with an ``InputError`` naming ``points``.

    Empty input passes.
    """
    if points.size and not np.isfinite(points).all():
        k = int(np.flatnonzero(~np.isfinite(points).all(axis=1))[0])
        raise InputError("points", f"point {k} is not finite: {points[k].tolist()}")


def prepared_normals(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Check ``points`` and return ``normals`` normalised (``unit_normals``).

    A zero-length or non-finite normal raises ``InputError("normals", ...)``;
    an already unit normal may change in its last bit (n / |n|).
    """
    check_points(points)
    return unit_normals(normals)


def point_error(points: np.ndarray, normals: np.ndarray, bad: int, what: int) -> InputError:
    """The ``InputError`` for row ``bad`` found by a kernel: ``what`` 0 = point, 1 = normal.

    Built with the references' messages, so both backends refuse alike.
    """
    if what == 0:
        return InputError("points", f"point {bad} is not finite: {points[bad].tolist()}")
    return InputError("normals", f"normal {bad} has zero or non-finite length: {normals[bad].tolist()}")


class LightingReference:
    """Base of the readable shade references: ``light`` is the stage's
    float64 ``lighting`` on normalised normals; subclasses set ``frequency``.

    ``reference_lighting`` names the readable function the output must match
    and ``tolerance`` the relative tolerance (0: these are that function).
    """

    frequency = "fragment"
    tolerance = 0.0

    @property
    def reference_lighting(self):
        from workbench.stages.shade import lighting

        return lighting

    def light(self, points, normals, material, materials, lights, reflection="phong"):
        from workbench.stages.shade import lighting

        return lighting(points, prepared_normals(points, normals), material, materials, lights, reflection)
