"""Built-in coffee machines: procedural solids with real dimensions, their nozzles and cup spot.

Each machine is a union (manifold3d) of boxes and cylinders, so its mesh is one watertight
solid. Its frame: the footprint stands on the table (y = 0), the front faces +z, the platform
the cup stands on is at the front, and the nozzles point straight down above ``cup_position``
(the point where a cup's base centre sits on the platform).

Where the dimensions come from:

- ``espresso``: a single-group home espresso machine (about 24 cm wide, 33 cm deep and 34 cm
  tall, like the common prosumer machines), a group head and a 58 mm portafilter (the usual
  commercial basket size) with a handle and a double spout: two pegs 3 cm apart, each leaving
  a 3.5 mm stream. The spout tips are 9.6 cm above the drip tray, the usual cup clearance,
  so the 5.7 cm espresso cup fits under them with 3.9 cm to spare.
- ``drip``: a 10-cup filter coffee machine (20 cm wide, 27 cm deep, 32 cm tall) with a
  size-4 cone filter basket (12 cm across at the top) whose single 5 mm outlet is 12.3 cm above
  the hot plate: room for the 9.5 cm mug with 2.8 cm to spare.

Nozzle ``position`` is the centre of the exit opening, 1 mm below the tip of the spout peg, so
liquid emitted there never starts inside the machine. All lengths in metres.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
import trimesh

from .meshes import transform_matrix, union_solids

MACHINE_NAMES: tuple[str, ...] = ("espresso", "drip")
MACHINE_TITLES: dict[str, str] = {"espresso": "Espresso machine", "drip": "Filter machine"}
"""What a person calls each built-in machine (the name for a picker), by MACHINE_NAMES."""

NOZZLE_GAP = 0.001
"""Distance [m] from a spout's solid tip down to its nozzle position."""


@dataclass(frozen=True)
class Nozzle:
    """Where a stream leaves a machine: exit centre [m], unit direction, opening diameter [m]."""

    position: tuple[float, float, float]
    direction: tuple[float, float, float]
    diameter: float


@dataclass(frozen=True)
class MachineModel:
    """A coffee machine: its solid [m], its nozzles and where a cup's base centre sits [m].

    The mesh of a built-in machine is shared (cached): treat it as read-only; ``transformed``
    and ``meshes.place`` return moved copies.
    """

    name: str
    description: str
    mesh: trimesh.Trimesh
    nozzles: tuple[Nozzle, ...]
    cup_position: tuple[float, float, float]

    def transformed(self, scale=1.0, rotation_deg=(0.0, 0.0, 0.0), position=(0.0, 0.0, 0.0)):
        """This machine moved by meshes.transform_matrix(scale, rotation_deg, position): the
        mesh, the nozzle positions and directions and the cup position together.

        Nozzle diameters follow the stream's cross-section: d * sqrt(|det L| / |L u|) for the
        linear part L and stream direction u, which is d * scale for a uniform scale.
        """
        m = transform_matrix(scale, rotation_deg, position)
        lin = m[:3, :3]
        det = abs(float(np.linalg.det(lin)))

        def point(p) -> tuple[float, float, float]:
            q = lin @ np.asarray(p, dtype=np.float64) + m[:3, 3]
            return (float(q[0]), float(q[1]), float(q[2]))

        nozzles = []
        for nz in self.nozzles:
            d = lin @ np.asarray(nz.direction, dtype=np.float64)
            length = float(np.linalg.norm(d))
            u = d / length
            nozzles.append(
                Nozzle(
                    position=point(nz.position),
                    direction=(float(u[0]), float(u[1]), float(u[2])),
                    diameter=nz.diameter * math.sqrt(det / length),
                )
            )
        mesh = self.mesh.copy()
        mesh.apply_transform(m)
        return replace(
            self, mesh=mesh, nozzles=tuple(nozzles), cup_position=point(self.cup_position)
        )


def _box(lo, hi) -> trimesh.Trimesh:
    return trimesh.creation.box(bounds=[lo, hi])


def _revolve_y(profile, centre_xz, sections: int = 64) -> trimesh.Trimesh:
    """A solid of revolution about the vertical line through centre_xz; profile is a closed
    (r, y) polyline."""
    mesh = trimesh.creation.revolve(np.asarray(profile, dtype=np.float64), sections=sections)
    v = mesh.vertices  # revolve turns about z: stand it up with (x, y, z) -> (x, z, -y)
    mesh = trimesh.Trimesh(
        np.column_stack([v[:, 0] + centre_xz[0], v[:, 2], -v[:, 1] + centre_xz[1]]), mesh.faces
    )
    if mesh.volume < 0.0:
        mesh.invert()
    return mesh


def _cylinder_y(centre_xz, y0: float, y1: float, radius: float, sections: int = 48):
    """Upright cylinder of radius [m] from y0 to y1 [m] about the vertical through centre_xz."""
    profile = [(0.0, y0), (radius, y0), (radius, y1), (0.0, y1), (0.0, y0)]
    return _revolve_y(profile, centre_xz, sections)


def _frustum_y(centre_xz, y0: float, r0: float, y1: float, r1: float, sections: int = 64):
    """Upright truncated cone: radius r0 at y0, r1 at y1 [m]."""
    profile = [(0.0, y0), (r0, y0), (r1, y1), (0.0, y1), (0.0, y0)]
    return _revolve_y(profile, centre_xz, sections)


def _cylinder_z(x: float, y: float, z0: float, z1: float, radius: float, sections: int = 32):
    """Cylinder of radius [m] along z from z0 to z1 [m] through (x, y)."""
    cyl = trimesh.creation.cylinder(radius=radius, height=z1 - z0, sections=sections)
    cyl.apply_translation([x, y, 0.5 * (z0 + z1)])
    return cyl


def _espresso() -> MachineModel:
    cz = 0.035  # z of the group's axis and of the cup: in front of the body, over the tray
    tray_top = 0.035
    tip = tray_top + 0.096  # 9.6 cm of cup clearance
    spout_dx = 0.015  # nozzles 3 cm apart
    parts = [
        _box((-0.12, 0.0, -0.22), (0.12, 0.02, 0.11)),  # base
        _box((-0.10, 0.015, -0.03), (0.10, tray_top, 0.10)),  # drip tray: the cup platform
        _box((-0.12, 0.01, -0.22), (0.12, 0.34, -0.02)),  # body: boiler, pump, tank
        _box((-0.12, 0.25, -0.03), (0.12, 0.34, 0.075)),  # head housing over the tray
        _cylinder_y((0.0, cz), 0.205, 0.255, 0.037),  # group head
        _cylinder_y((0.0, cz), 0.168, 0.21, 0.036),  # portafilter (58 mm basket inside)
        _frustum_y((0.0, cz), 0.150, 0.018, 0.172, 0.030),  # portafilter's tapered bottom
        _box((-0.021, 0.140, cz - 0.008), (0.021, 0.155, cz + 0.008)),  # double-spout bridge
        _cylinder_z(0.0, 0.19, cz + 0.03, cz + 0.10, 0.008),  # handle stem
        _cylinder_z(0.0, 0.19, cz + 0.09, cz + 0.19, 0.013),  # handle grip
    ]
    for dx in (-spout_dx, spout_dx):
        parts.append(_cylinder_y((dx, cz), tip, 0.143, 0.0025, sections=24))  # spout pegs
    nozzles = tuple(
        Nozzle(position=(dx, tip - NOZZLE_GAP, cz), direction=(0.0, -1.0, 0.0), diameter=0.0035)
        for dx in (-spout_dx, spout_dx)
    )
    return MachineModel(
        name="espresso",
        description="espresso machine: portafilter with a double spout, 9.6 cm cup clearance",
        mesh=union_solids(parts),
        nozzles=nozzles,
        cup_position=(0.0, tray_top, cz),
    )


def _drip() -> MachineModel:
    cz = -0.03  # z of the basket's axis and of the cup, in front of the water tank
    plate_top = 0.03
    tip = plate_top + 0.123  # room for a 9.5 cm mug and 2.8 cm of fall
    parts = [
        _box((-0.10, 0.0, -0.20), (0.10, 0.025, 0.07)),  # base with the heater
        _cylinder_y((0.0, cz), 0.02, plate_top, 0.065),  # hot plate
        _box((-0.10, 0.01, -0.20), (0.10, 0.32, -0.10)),  # water tank column
        _box((-0.10, 0.21, -0.11), (0.10, 0.32, 0.05)),  # top housing (shower head)
        _frustum_y((0.0, cz), 0.17, 0.022, 0.215, 0.06),  # cone filter basket
    ]
    parts.append(_cylinder_y((0.0, cz), tip, 0.173, 0.0045, sections=24))  # outlet peg
    nozzle = Nozzle(
        position=(0.0, tip - NOZZLE_GAP, cz), direction=(0.0, -1.0, 0.0), diameter=0.005
    )
    return MachineModel(
        name="drip",
        description="filter coffee machine: cone basket, one 5 mm outlet, 12.3 cm over the plate",
        mesh=union_solids(parts),
        nozzles=(nozzle,),
        cup_position=(0.0, plate_top, cz),
    )


_BUILDERS = {"espresso": _espresso, "drip": _drip}


@functools.cache
def builtin_machine(name: str) -> MachineModel:
    """The built-in machine called name (one of MACHINE_NAMES); KeyError listing the names."""
    try:
        build = _BUILDERS[name]
    except KeyError:
        raise KeyError(
            f"unknown machine {name!r}; built-in machines: {', '.join(MACHINE_NAMES)}"
        ) from None
    return build()
