"""Built-in cups: procedural porcelain and glass solids with real dimensions and wall thickness.

Each cup is a watertight solid made by revolving a closed 2-D wall profile (radius r, height y)
about the y axis: the flat base with a rounded foot, the outer wall, a rim rounded to a
half-round as thick as the wall, the inner wall, a filleted inner corner and the inner bottom.
The base centre sits on the origin, standing on the table (y = 0), opening up. The mug's
handle is a torus section unioned on with manifold3d, so the mug is still one closed volume.

Where the dimensions come from:

- ``espresso-cup``: the Italian espresso cup (the Istituto Nazionale Espresso Italiano's
  certified-espresso specification: white porcelain, a narrow, rounded bottom and thick walls
  that hold the heat; 50-100 ml brim-full). Made here 5.5 cm across inside at the rim
  (6.4 cm outside), 5.7 cm tall, 4.5 mm walls, 70 ml.
- ``cup``: a cappuccino cup as sold with espresso cups (150-200 ml, a wide bowl about 9 cm
  across at the rim and 6-6.5 cm tall, 4 mm walls), 180 ml.
- ``mug``: the common 11-12 oz ceramic mug (8 cm across, 9.5 cm tall, 3.5-4 mm walls, a loop
  handle about 3 cm deep), 350 ml.
- ``glass``: a latte macchiato glass (tall, slightly flared, 7 cm across, 2.8 mm glass wall,
  a heavy 1.2 cm base), 300 ml.

Capacities are computed from the meshes with ``container_capacity`` (brim-full, up to the top
of the rim); the dimensions were tuned until each is within a few percent of the nominal value.
Walls are at least 2.5 mm everywhere the liquid touches, more than the 1.5-2 mm particle
spacing the simulation uses. All lengths in metres.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import trimesh

from .meshes import container_capacity, union_solids

CUP_NAMES: tuple[str, ...] = ("espresso-cup", "cup", "mug", "glass")

SECTIONS = 96
"""Sections of the revolution: 2.6 mm arcs on the mug's outer wall (r = 39.5 mm)."""

MAX_SEGMENT = 0.003
"""Longest profile segment [m], so that triangles stay a few millimetres."""


@dataclass(frozen=True)
class CupShape:
    """The parameters of a revolved cup profile (all in metres).

    The inner wall is a straight line from (bottom_radius, inner_bottom) up to
    (rim_radius, y) where the half-round rim starts; the outer wall is that line offset by
    ``wall`` outwards. The rim's half-round has diameter ``wall`` and its top is at
    ``height``. The inner bottom (a plane at y = inner_bottom) meets the inner wall in a
    fillet of radius ``inner_fillet``; the base (y = 0) meets the outer wall in a fillet of
    radius ``outer_fillet``.
    """

    height: float
    rim_radius: float
    bottom_radius: float
    inner_bottom: float
    wall: float
    inner_fillet: float
    outer_fillet: float


@dataclass(frozen=True)
class CupProfile:
    """A cup's closed profile (r, y) [m] and its parts: ``outer`` runs from the base centre
    out and up the outer wall to where the rim starts, ``inner`` from the inner edge of the
    rim down the wall and across the bottom to the axis (the surface the liquid touches)."""

    closed: np.ndarray
    outer: np.ndarray
    inner: np.ndarray
    rim_height: float
    inner_radius: float


@dataclass(frozen=True)
class CupModel:
    """A built-in cup: a watertight solid [m], standing on y = 0, centred on the y axis."""

    name: str
    description: str
    mesh: trimesh.Trimesh
    nominal_ml: float
    rim_height: float
    inner_radius: float

    @property
    def capacity_ml(self) -> float:
        """Brim-full capacity [ml] computed from the mesh (cached per built-in name)."""
        if self.name in _SPECS and builtin_cup(self.name) is self:
            return _capacity_ml(self.name)
        return container_capacity(self.mesh) * 1e6


@dataclass(frozen=True)
class _Spec:
    title: str
    description: str
    nominal_ml: float
    shape: CupShape
    handle: bool = False


_SPECS: dict[str, _Spec] = {
    "espresso-cup": _Spec(
        "Espresso cup",
        "Italian espresso cup, 70 ml: porcelain, 5.5 cm inside at the rim, 5.7 cm tall",
        70.0,
        CupShape(
            height=0.057,
            rim_radius=0.0275,
            bottom_radius=0.0165,
            inner_bottom=0.011,
            wall=0.0045,
            inner_fillet=0.012,
            outer_fillet=0.007,
        ),
    ),
    "cup": _Spec(
        "Cup",
        "cappuccino cup, 180 ml: porcelain bowl, 8.4 cm inside at the rim, 6.2 cm tall",
        180.0,
        CupShape(
            height=0.062,
            rim_radius=0.042,
            bottom_radius=0.024,
            inner_bottom=0.009,
            wall=0.004,
            inner_fillet=0.018,
            outer_fillet=0.010,
        ),
    ),
    "mug": _Spec(
        "Mug",
        "ceramic mug, 350 ml: 8 cm across, 9.5 cm tall, with a handle",
        350.0,
        CupShape(
            height=0.095,
            rim_radius=0.036,
            bottom_radius=0.036,
            inner_bottom=0.008,
            wall=0.0035,
            inner_fillet=0.006,
            outer_fillet=0.004,
        ),
        handle=True,
    ),
    "glass": _Spec(
        "Latte glass",
        "latte macchiato glass, 300 ml: 2.8 mm glass, 11.7 cm tall, heavy base",
        300.0,
        CupShape(
            height=0.117,
            rim_radius=0.0325,
            bottom_radius=0.028,
            inner_bottom=0.012,
            wall=0.0028,
            inner_fillet=0.006,
            outer_fillet=0.003,
        ),
    ),
}


def _line(p0, p1) -> np.ndarray:
    """Points from p0 to p1 (p0 included, p1 not), MAX_SEGMENT apart at most."""
    p0, p1 = np.asarray(p0, dtype=np.float64), np.asarray(p1, dtype=np.float64)
    n = max(1, math.ceil(np.linalg.norm(p1 - p0) / MAX_SEGMENT))
    s = np.arange(n)[:, None] / n
    return p0 + s * (p1 - p0)


def _arc(centre, radius, a0, a1) -> np.ndarray:
    """Points on an arc from angle a0 to a1 [rad] (a0 included, a1 not), at most
    MAX_SEGMENT or 10 degrees apart."""
    span = a1 - a0
    n = max(2, math.ceil(abs(span) * radius / MAX_SEGMENT), math.ceil(abs(span) / math.radians(10)))
    a = a0 + span * np.arange(n) / n
    return np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)])


def _fillet_centre(base_point, normal, offset, y, radius) -> np.ndarray:
    """Centre of the circle of radius tangent to the horizontal line at height y (above it)
    and to the wall line {p: (p - base_point) . normal = offset} (on its -normal side)."""
    cy = y + radius
    cr = base_point[0] + (offset - radius - (cy - base_point[1]) * normal[1]) / normal[0]
    return np.array([cr, cy])


def cup_profile_of(shape: CupShape) -> CupProfile:
    """The closed (r, y) profile of a revolved cup with these parameters."""
    t = shape.wall
    bottom = np.array([shape.bottom_radius, shape.inner_bottom])
    # The wall's top point depends on its slope (the half-round's top is at height); two
    # fixed-point passes settle it to rounding error.
    top = np.array([shape.rim_radius, shape.height - t])
    for _ in range(4):
        d = (top - bottom) / np.linalg.norm(top - bottom)
        normal = np.array([d[1], -d[0]])  # outwards, away from the axis
        top = np.array([shape.rim_radius, shape.height - 0.5 * t - 0.5 * t * normal[1]])
    d = (top - bottom) / np.linalg.norm(top - bottom)
    normal = np.array([d[1], -d[0]])

    ci = _fillet_centre(bottom, normal, 0.0, shape.inner_bottom, shape.inner_fillet)
    co = _fillet_centre(bottom, normal, t, 0.0, shape.outer_fillet)
    wall_angle = math.atan2(normal[1], normal[0])
    rim_centre = top + 0.5 * t * normal
    outer_top = top + t * normal
    outer_foot = co + shape.outer_fillet * normal

    outer = np.vstack(
        [
            _line((0.0, 0.0), (co[0], 0.0)),
            _arc(co, shape.outer_fillet, -0.5 * math.pi, wall_angle),
            _line(outer_foot, outer_top),
            [outer_top],
        ]
    )
    rim = _arc(rim_centre, 0.5 * t, wall_angle, wall_angle + math.pi)[1:]
    inner_foot = ci + shape.inner_fillet * normal
    inner = np.vstack(
        [
            _line(top, inner_foot),
            _arc(ci, shape.inner_fillet, wall_angle, -0.5 * math.pi),
            _line((ci[0], shape.inner_bottom), (0.0, shape.inner_bottom)),
            [(0.0, shape.inner_bottom)],
        ]
    )
    closed = np.vstack([outer, rim, inner, [(0.0, 0.0)]])
    return CupProfile(
        closed=closed,
        outer=outer,
        inner=inner,
        rim_height=float(closed[:, 1].max()),
        inner_radius=float(top[0]),
    )


def cup_profile(name: str) -> CupProfile:
    """The (r, y) profile of a built-in cup (KeyError for an unknown name)."""
    return cup_profile_of(_spec(name).shape)


def _revolve(profile: np.ndarray) -> trimesh.Trimesh:
    """Revolve a closed (r, y) profile about the y axis into a watertight solid."""
    mesh = trimesh.creation.revolve(profile, sections=SECTIONS)
    # revolve turns about z; (x, y, z) -> (x, z, -y) is a proper rotation that stands it up
    # on y exactly (no rounding of the base to -1e-18).
    v = mesh.vertices
    mesh = trimesh.Trimesh(np.column_stack([v[:, 0], v[:, 2], -v[:, 1]]), mesh.faces)
    if mesh.volume < 0.0:
        mesh.invert()
    return mesh


def _handle(shape: CupShape) -> trimesh.Trimesh:
    """A mug's loop handle: half a torus (11 mm tube, 3 cm deep, ~6 cm tall) on the +x side,
    its cut ends buried in the wall."""
    outer_radius = shape.rim_radius + shape.wall
    tube = 0.0055
    loop = 0.026  # major radius in x; y stretched by 1.2 into an upright oval
    # The cut plane x = cut lies inside the wall across the whole tube (|z| <= tube): beyond
    # the inner surface (so the cavity stays round) and short of the outer surface.
    cut = shape.rim_radius + 0.6 * shape.wall
    assert math.sqrt(outer_radius**2 - tube**2) > cut > shape.rim_radius
    torus = trimesh.creation.torus(loop, tube, major_sections=64, minor_sections=24)
    torus.apply_scale([1.0, 1.2, 1.0])
    torus.apply_translation([cut, 0.52 * shape.height, 0.0])
    keep = trimesh.creation.box(
        bounds=[[cut, -1.0, -1.0], [cut + 1.0, 1.0, 1.0]],
    )
    return trimesh.boolean.intersection([torus, keep], engine="manifold")


def _spec(name: str) -> _Spec:
    try:
        return _SPECS[name]
    except KeyError:
        raise KeyError(f"unknown cup {name!r}; built-in cups: {', '.join(CUP_NAMES)}") from None


def cup_catalogue() -> tuple[tuple[str, str, float], ...]:
    """The built-in cups as a person picks them, without building their meshes: (name, title,
    nominal capacity [ml]) in CUP_NAMES order."""
    return tuple((name, _SPECS[name].title, _SPECS[name].nominal_ml) for name in CUP_NAMES)


@functools.cache
def builtin_cup(name: str) -> CupModel:
    """The built-in cup called name (one of CUP_NAMES); KeyError listing the names."""
    spec = _spec(name)
    profile = cup_profile_of(spec.shape)
    mesh = _revolve(profile.closed)
    if spec.handle:
        mesh = union_solids([mesh, _handle(spec.shape)])
    return CupModel(
        name=name,
        description=spec.description,
        mesh=mesh,
        nominal_ml=spec.nominal_ml,
        rim_height=profile.rim_height,
        inner_radius=profile.inner_radius,
    )


@functools.cache
def _capacity_ml(name: str) -> float:
    return container_capacity(builtin_cup(name).mesh) * 1e6
