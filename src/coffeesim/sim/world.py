"""The coffee world of a scene: its cup and machine as placed meshes, and the nozzles its pours
come out of.

Models are built-in names (``coffeesim.geometry.cups``, ``coffeesim.geometry.machines``),
``"none"``, or mesh files: a path (relative to the scene file's folder) or a bare name looked
up in the ``[assets]`` folder with the extensions trimesh reads. A cup without a position
stands on the machine's cup platform, under its spouts (or at the origin with no machine).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..geometry.cups import CUP_NAMES, builtin_cup
from ..geometry.machines import MACHINE_NAMES, MachineModel, Nozzle, builtin_machine
from ..geometry.meshes import (
    MESH_SUFFIXES,
    MeshError,
    check_size,
    container_capacity,
    is_closed,
    load_mesh,
    place,
)
from ..geometry.solids import SceneObject
from ..scene import Scene

CUP_EXTENT = (0.01, 1.0)
"""Smallest and largest extent [m] a cup may have: outside it, a model is in the wrong unit."""
MACHINE_EXTENT = (0.02, 3.0)


class WorldError(ValueError):
    """A cup, machine or pour that cannot be built as given (one line, names the key or file)."""


@dataclass(frozen=True)
class PlacedObject:
    """A cup or machine in scene coordinates: its mesh [m] and wall material."""

    role: str  # "cup" | "machine"
    model: str  # the scene's model value
    mesh: trimesh.Trimesh
    closed: bool  # a watertight solid (False: an open or thin shell)
    restitution: float
    friction: float
    capacity_ml: float | None = None  # cups: liquid held brim-full
    material: str = "ceramic"  # how it looks: a geometry.solids.MATERIALS name


@dataclass(frozen=True)
class World:
    cup: PlacedObject | None
    machine: PlacedObject | None
    nozzles: tuple[Nozzle, ...]  # the machine's spouts, placed

    @property
    def objects(self) -> list[PlacedObject]:
        return [o for o in (self.cup, self.machine) if o is not None]


def resolve_model_path(model: str, scene: Scene, base_dir: Path) -> Path:
    """The file a non-built-in model names: a path relative to base_dir (the scene file's
    folder), or a bare name in the [assets] folder; MeshError naming what was tried."""
    given = Path(model).expanduser()
    path = given if given.is_absolute() else base_dir / given
    if path.suffix or path.exists():
        return path
    assets = Path(scene.assets.dir).expanduser()
    assets = assets if assets.is_absolute() else base_dir / assets
    for ext in MESH_SUFFIXES:  # the types load_mesh reads
        candidate = assets / f"{model}{ext}"
        if candidate.is_file():
            return candidate
    raise MeshError(
        f"{model!r} is neither a built-in model nor a file: no {path} and no "
        f"{assets / model}.{{obj,stl,ply,glb}} ([assets] dir)"
    )


def build_world(scene: Scene, base_dir: str | Path | None = None) -> World:
    """The cup, machine and nozzles of a scene; WorldError for a model that cannot be used."""
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    machine, nozzles = _machine(scene, base)
    cup = _cup(scene, base)
    return World(cup, machine, nozzles)


def default_cup_position(scene: Scene) -> tuple[float, float, float]:
    """Where the cup stands when its position is unset [m]: on a built-in machine's tray or
    plate, under its spouts; at a user's machine's own position; at the origin with no
    machine."""
    s = scene.machine
    if s is None or s.model == "none":
        return (0.0, 0.0, 0.0)
    position = s.position if s.position is not None else (0.0, 0.0, 0.0)
    if s.model in MACHINE_NAMES:
        return builtin_machine(s.model).transformed(s.scale, s.rotation, position).cup_position
    return tuple(position)


def _user_model(role: str, settings, scene: Scene, base: Path, position, extent):
    """The user's mesh file, read, placed (scale, rotation, position) and checked for a size
    that fits the role (a cup of 80 m is a file in millimetres: say so before sampling it)."""
    try:
        path = resolve_model_path(settings.model, scene, base)
        mesh = place(load_mesh(path, what=role), settings.scale, settings.rotation, position)
        check_size(mesh, role, str(path), *extent)
    except MeshError as exc:
        raise WorldError(f"[{role}] model: {exc}") from None
    return mesh


def _machine(scene: Scene, base: Path):
    """The placed machine (or None) and its placed nozzles."""
    s = scene.machine
    if s is None or s.model == "none":
        return None, ()
    position = s.position if s.position is not None else (0.0, 0.0, 0.0)
    if s.model in MACHINE_NAMES:
        m: MachineModel = builtin_machine(s.model).transformed(s.scale, s.rotation, position)
        mesh, closed, nozzles = m.mesh, True, m.nozzles
    else:
        mesh = _user_model("machine", s, scene, base, position, MACHINE_EXTENT)
        closed, nozzles = is_closed(mesh), ()
    material = "metal" if s.material == "auto" else s.material
    obj = PlacedObject("machine", s.model, mesh, closed, s.restitution, s.friction, None, material)
    return obj, tuple(nozzles)


def _cup(scene: Scene, base: Path) -> PlacedObject | None:
    s = scene.cup
    if s is None or s.model == "none":
        return None
    position = s.position if s.position is not None else default_cup_position(scene)
    if s.model in CUP_NAMES:
        model = builtin_cup(s.model)
        mesh = place(model.mesh, s.scale, s.rotation, position)
        closed = True
        if any(s.rotation):
            capacity = container_capacity(mesh) * 1e6  # a tilted cup holds less
        else:
            capacity = model.capacity_ml * s.scale**3
    else:
        mesh = _user_model("cup", s, scene, base, position, CUP_EXTENT)
        closed = is_closed(mesh)
        capacity = container_capacity(mesh) * 1e6
    material = s.material
    if material == "auto":
        material = "glass" if s.model == "glass" else "ceramic"
    return PlacedObject("cup", s.model, mesh, closed, s.restitution, s.friction, capacity, material)


TABLE_THICKNESS = 0.02
"""Thickness [m] of the table top drawn and exported (the simulation's table is a plane)."""


def scene_objects(scene: Scene, world: World) -> list[SceneObject]:
    """Every solid of the scene as a surface mesh [m], for the run folder's objects/: the
    cup and machine as placed, the table top (a slab under y = 0) and the tank (its walls as
    an open or closed box surface)."""
    out = [
        SceneObject(o.role, o.model, o.material, np.asarray(o.mesh.vertices, dtype=np.float64),
                    np.asarray(o.mesh.faces, dtype=np.int64))
        for o in world.objects
    ]  # fmt: skip
    if scene.table.enabled:
        sx, sz = scene.table.size
        slab = trimesh.creation.box(
            extents=(sx, TABLE_THICKNESS, sz),
            transform=trimesh.transformations.translation_matrix((0, -TABLE_THICKNESS / 2, 0)),
        )
        out.append(SceneObject("table", "plane", "wood", slab.vertices, slab.faces))
    tank = scene.tank
    if tank is not None:
        lo, hi = np.asarray(tank.min), np.asarray(tank.max)
        box = trimesh.creation.box(
            extents=hi - lo,
            transform=trimesh.transformations.translation_matrix((lo + hi) / 2),
        )
        faces = box.faces
        if tank.open_top:
            top = box.vertices[faces].min(axis=1)[:, 1] > hi[1] - 1e-9 * max(1.0, abs(hi[1]))
            faces = faces[~top]
        out.append(SceneObject("tank", "box", "glass", box.vertices, faces))
    return out


__all__ = [
    "PlacedObject",
    "World",
    "WorldError",
    "build_world",
    "default_cup_position",
    "resolve_model_path",
    "scene_objects",
]
