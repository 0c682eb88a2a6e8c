"""3D scenes: the data model (:mod:`.model`), transforms and cameras
(:mod:`.transforms`, :mod:`.camera`), built-in meshes and OBJ files
(:mod:`.meshes`, :mod:`.obj`), and the TOML loader (:mod:`.loader`)."""

from .model import Animation, Camera, Light, Material, Mesh, Object, Scene, Shadow, Viewport

__all__ = ["Animation", "Camera", "Light", "Material", "Mesh", "Object", "Scene", "Shadow", "Viewport"]
