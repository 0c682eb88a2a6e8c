"""workbench: the classic raster-graphics pipeline as swappable, measured stages.

Every stage of the pipeline of Angel & Shreiner's *Interactive Computer
Graphics* (vertex processing, clipping, rasterization, fragment processing)
has interchangeable variants shipped as plugins; the core defines what each
stage computes (``workbench.stages``), the exact references and error metrics
(``workbench.exact``), the registry that discovers variants
(``workbench.registry``) and the public conformance suite
(``workbench.testing``).  The core imports no plugin module.

>>> from workbench.registry import get_registry
>>> "line" in [s.name for s in get_registry().stages()]
True
"""

__version__ = "0.1.0"
