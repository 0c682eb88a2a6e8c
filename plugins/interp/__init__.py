"""Variants of the ``interp`` stage: perspective-correct and affine
attribute interpolation (Angel & Shreiner 5.6, 7.5.4; Heckbert & Moreton
1991), each on NumPy and Numba."""

from workbench.hookspecs import hookimpl
from workbench.registry import Variant


@hookimpl
def workbench_variants():
    out = []
    for algo, title, desc in (
            ("perspective", "Perspective-correct", "Interpolates a/w and 1/w linearly in screen space, then divides."),
            ("affine", "Affine (screen-linear)", "Interpolates attributes linearly in screen space: wrong under "
                                                 "perspective, kept as the named error case.")):
        out.append(Variant(stage="interp", algorithm=algo, backend="reference", name=f"{title} (NumPy)",
                           load=f"workbench_plugins.interp.{algo}:Reference",
                           tags={"exact"} if algo == "perspective" else set(), description=desc))
        out.append(Variant(stage="interp", algorithm=algo, backend="numba", name=f"{title} (Numba)",
                           load=f"workbench_plugins.interp.{algo}_numba:Numba", requires=("numba",),
                           tags={"exact"} if algo == "perspective" else set(), description=desc))
    return out
