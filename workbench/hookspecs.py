"""The hook specifications: the whole plugin API of the workbench.

A plugin is any module (or object) that implements some of these hooks with
``@workbench.hookimpl``.  Built-in variants live in the ``workbench_plugins``
package and are found exactly as a third-party plugin is: through the
entry-point group ``workbench`` in the distribution's metadata, e.g.::

    [project.entry-points.workbench]
    my_lines = "my_package.lines"

Modules named in the environment variable ``WORKBENCH_PLUGINS`` (comma
separated) are loaded too, the way ``PYTEST_PLUGINS`` works; the test suite
uses this for its example plugin.

pluggy is used for discovery only: the hooks run once, when the registry is
built, never per primitive or per pixel.  Registering must be cheap: a hook
returns descriptions, it compiles nothing, imports no heavy dependency and
opens no OpenCL context.  Implementations are imported only when a variant
is first used (``Variant.load()``).
"""

from __future__ import annotations

import pluggy

PROJECT = "workbench"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def workbench_stages():
    """Return the pipeline stages this plugin defines, as a list of
    :class:`workbench.registry.StageSpec`.

    The core defines the built-in stages (``line``, ``line_aa``, ``clip``,
    ``polyfill``, ``triangulate``, ``region_fill``) through its own built-in
    plugin, ``workbench.stages``.  A stage names the module holding its
    contract: the data types it exchanges, the protocol an implementation
    satisfies, and its exact reference.  Two plugins defining the same stage
    name is an error.
    """


@hookspec
def workbench_variants():
    """Return the stage variants this plugin provides, as a list of
    :class:`workbench.registry.Variant`.

    Each variant names its stage, algorithm and backend (its id is
    ``stage/algorithm@backend``), a readable name, the importable modules it
    requires (``("numba",)``, ``("pyopencl",)``) and its tags (``"exact"``
    when it must equal the stage's exact reference; ``"antialiased"``...).
    ``load`` is a ``"module:attribute"`` string naming the implementation,
    imported on first use only.  A variant whose requirements cannot be found
    is still listed, as unavailable, with the reason.  Ids must be unique
    across all plugins.
    """
