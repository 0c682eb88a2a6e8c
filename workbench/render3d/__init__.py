"""The 3D pipeline: composes the stages from a scene and the chosen variants."""
