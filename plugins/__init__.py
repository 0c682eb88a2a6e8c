"""The built-in variants, installed as the import package ``workbench_plugins``.

Each subpackage is one plugin registered through the entry-point group
``workbench`` (see pyproject.toml), exactly as a third-party plugin is; the
core never imports these modules.  A subpackage's ``__init__`` only
describes its variants; implementations are imported on first use.
"""
