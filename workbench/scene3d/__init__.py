"""3D scenes: the data model (:mod:`.model`), transforms and cameras
(:mod:`.transforms`, :mod:`.camera`), built-in meshes and OBJ files
(:mod:`.meshes`, :mod:`.obj`), projected shadows (:mod:`.shadow`) and the
TOML loader (:mod:`.loader`, format in docs/scenes3d.md)."""

from .model import Animation, Camera, Light, Material, Mesh, Object, Scene, Shadow, Viewport

__all__ = ["Animation", "Camera", "Light", "Material", "Mesh", "Object", "Scene", "Shadow", "Viewport",
           "load_scene", "parse_scene", "load_obj"]


def __getattr__(name):
    """``load_scene``, ``parse_scene`` and ``load_obj`` on first use (the
    model stays importable without the loader's imports)."""
    if name in ("load_scene", "parse_scene"):
        from . import loader

        return getattr(loader, name)
    if name == "load_obj":
        from .obj import load_obj

        return load_obj
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
