"""The solids a run places (cup, machine, table, tank) as surface meshes: what the run folder
stores in ``objects/``, the renderer draws and the exports carry."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MATERIALS", "SceneObject"]

MATERIALS = ("ceramic", "glass", "metal", "plastic", "wood")
"""How a solid may look (the renderer's and the exports' material names)."""


@dataclass(frozen=True, eq=False)
class SceneObject:
    """A solid of the scene as a run placed it: what the renderer draws and exports carry."""

    name: str  # "cup", "machine", "table", "tank": also its file name in objects/
    model: str  # the scene's model value ("espresso-cup", "models/tumbler.obj", "box", ...)
    material: str  # one of MATERIALS: how it looks
    vertices: np.ndarray  # m, (v, 3), scene coordinates (stored as float32: 0.1 µm at 1 m)
    faces: np.ndarray  # (f, 3) int64 triangle vertex indices

    def __post_init__(self) -> None:
        # The name becomes a file name in objects/: an ASCII identifier cannot leave the folder.
        if not (self.name.isascii() and self.name.isidentifier()):
            raise ValueError(f"object name {self.name!r} must be a Python identifier")
        if self.material not in MATERIALS:
            raise ValueError(f"object material must be one of {', '.join(MATERIALS)}")

    def to_trimesh(self):
        import trimesh

        return trimesh.Trimesh(self.vertices, self.faces, process=False)
