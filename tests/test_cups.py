"""Built-in cups and coffee machines: solid, standing on the table, the right capacity and wall
thickness; machines with nozzles over a cup that fits under them."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import trimesh

from coffeesim.geometry.cups import CUP_NAMES, builtin_cup, cup_catalogue, cup_profile
from coffeesim.geometry.machines import (
    MACHINE_NAMES,
    MACHINE_TITLES,
    NOZZLE_GAP,
    builtin_machine,
)
from coffeesim.geometry.meshes import container_capacity, is_closed, transform_matrix

MIN_WALL = 0.0025  # m, thinnest wall the liquid may touch
CUP_FOR = {"espresso": "espresso-cup", "drip": "mug"}


def _segment_distances(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance from each 2-D point to the nearest segment of polyline."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.einsum("pkd,kd->pk", points[:, None, :] - a[None], ab) / np.einsum("kd,kd->k", ab, ab)
    t = np.clip(t, 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1)


def _densify(polyline: np.ndarray, step: float = 2e-4) -> np.ndarray:
    out = []
    for a, b in itertools.pairwise(polyline):
        n = max(1, math.ceil(np.linalg.norm(b - a) / step))
        out.append(a + (b - a) * (np.arange(n)[:, None] / n))
    out.append(polyline[-1:])
    return np.vstack(out)


def _profile_volume(poly: np.ndarray) -> float:
    """Volume [m^3] of the solid of revolution of a closed (r, y) polygon (Pappus)."""
    r, y = poly[:, 0], poly[:, 1]
    r1, y1 = np.roll(r, -1), np.roll(y, -1)
    return abs(float(np.sum((r * y1 - r1 * y) * (r + r1)) * math.pi / 3.0))


def _analytic_capacity(name: str) -> float:
    """Brim-full volume [m^3] from the profile: the inner wall and bottom, and over the
    half-round rim up to its top."""
    p = cup_profile(name)
    closed, inner = p.closed, p.inner
    rim_start = int(np.nonzero((closed == inner[0]).all(axis=1))[0][0])
    arc = closed[:rim_start]  # outer part and rim arc up to the inner edge
    arc = arc[len(p.outer) :]
    crest = int(np.argmax(arc[:, 1])) if len(arc) else 0
    water = np.vstack([[(0.0, p.rim_height)], arc[crest:], inner])
    return _profile_volume(water)


@pytest.mark.parametrize("name", CUP_NAMES)
def test_cup_is_a_watertight_solid_on_the_table(name):
    cup = builtin_cup(name)
    m = cup.mesh
    assert m.is_watertight and m.is_winding_consistent and is_closed(m)
    assert m.volume > 0.0
    assert len(m.split(only_watertight=False)) == 1
    lo, hi = m.bounds
    assert abs(lo[1]) < 1e-9
    assert hi[1] == pytest.approx(cup.rim_height, abs=1e-9)
    # centred on the y axis (the mug's handle sticks out along +x only)
    assert abs(lo[2] + hi[2]) < 1e-6
    if name != "mug":
        assert abs(lo[0] + hi[0]) < 1e-6
    assert 0.02 < cup.inner_radius < hi[0]
    assert cup.description and "\n" not in cup.description


@pytest.mark.parametrize("name", CUP_NAMES)
def test_cup_capacity_is_its_nominal_volume(name):
    cup = builtin_cup(name)
    assert cup.capacity_ml == pytest.approx(cup.nominal_ml, rel=0.10)
    # the voxel flood agrees with the volume of revolution of the profile
    assert cup.capacity_ml * 1e-6 == pytest.approx(_analytic_capacity(name), rel=0.03)


@pytest.mark.parametrize("name", CUP_NAMES)
def test_cup_walls_are_thick_enough_where_the_liquid_touches(name):
    p = cup_profile(name)
    inner = _densify(p.inner)
    assert _segment_distances(inner, p.outer).min() >= MIN_WALL - 1e-6

    # The same on the mesh itself: from surface points on the wetted side, the distance
    # through the solid along the inward normal.
    m = builtin_cup(name).mesh
    pts, faces = trimesh.sample.sample_surface(m, 4000, seed=1)
    rad = np.hypot(pts[:, 0], pts[:, 2])
    wetted = _segment_distances(np.column_stack([rad, pts[:, 1]]), p.inner) < 2e-5
    pts, normals = pts[wetted], m.face_normals[faces[wetted]]
    assert len(pts) > 200
    origins = pts - 1e-6 * normals
    loc, ray_idx, _ = m.ray.intersects_location(origins, -normals, multiple_hits=True)
    dist = np.linalg.norm(loc - origins[ray_idx], axis=1)
    through = np.full(len(pts), np.inf)
    np.minimum.at(through, ray_idx, np.where(dist > 1e-5, dist, np.inf))
    assert through.min() >= MIN_WALL * 0.99


def test_mug_handle_is_part_of_the_one_volume():
    m = builtin_cup("mug").mesh
    assert len(m.split(only_watertight=False)) == 1
    hi = m.bounds[1]
    assert hi[0] - 0.0395 > 0.025  # the handle sticks out about 3 cm
    # the handle did not dent the cavity: a point just inside the wall on the handle side is
    # empty, one inside the wall is solid
    probe = np.array([[0.0355, 0.05, 0.0], [0.0378, 0.05, 0.0], [0.055, 0.05, 0.0]])
    assert m.contains(probe).tolist() == [False, True, False]


def test_unknown_cup_names_the_builtins():
    with pytest.raises(KeyError, match="espresso-cup"):
        builtin_cup("bucket")


def test_catalogues_name_each_builtin_model_for_a_picker():
    catalogue = cup_catalogue()
    assert [name for name, _, _ in catalogue] == list(CUP_NAMES)
    for name, title, ml in catalogue:
        assert title and "\n" not in title
        assert ml == builtin_cup(name).nominal_ml
    assert list(MACHINE_TITLES) == list(MACHINE_NAMES)


def test_cups_are_cached():
    assert builtin_cup("cup") is builtin_cup("cup")


# --------------------------------------------------------------------------------------------
# Machines


@pytest.mark.parametrize("name", MACHINE_NAMES)
def test_machine_is_closed_and_stands_on_the_table(name):
    mach = builtin_machine(name)
    assert is_closed(mach.mesh) and mach.mesh.volume > 0.0
    for part in mach.mesh.split(only_watertight=False):
        assert part.is_watertight
    assert abs(mach.mesh.bounds[0][1]) < 1e-9
    assert mach.description and "\n" not in mach.description


@pytest.mark.parametrize("name", MACHINE_NAMES)
def test_nozzles_point_down_over_the_cup_and_outside_the_solid(name):
    mach = builtin_machine(name)
    cup = builtin_cup(CUP_FOR[name])
    cx, cy, cz = mach.cup_position
    assert len(mach.nozzles) == (2 if name == "espresso" else 1)
    positions = np.array([nz.position for nz in mach.nozzles])
    for nz in mach.nozzles:
        assert nz.direction == pytest.approx((0.0, -1.0, 0.0))
        assert nz.position[1] > cy
        assert (0.003 <= nz.diameter <= 0.004) if name == "espresso" else nz.diameter == 0.005
        # inside the rim circle, seen from above, with room to spare
        off = math.hypot(nz.position[0] - cx, nz.position[2] - cz)
        assert cup.inner_radius - off - nz.diameter / 2 >= 0.005
        # clearance between the rim and the nozzle
        assert nz.position[1] - (cy + cup.rim_height) >= 0.01
    assert not mach.mesh.contains(positions).any()
    _, dist, _ = trimesh.proximity.closest_point(mach.mesh, positions)
    assert dist.min() >= 0.0005
    assert dist.max() <= NOZZLE_GAP + 1e-6  # right under the spout's tip
    if name == "espresso":
        gap = np.linalg.norm(positions[0] - positions[1])
        assert 0.025 <= gap <= 0.035
        tip = positions[:, 1].max() + NOZZLE_GAP
        assert 0.09 <= tip - cy <= 0.10


@pytest.mark.parametrize("name", MACHINE_NAMES)
def test_cup_stands_on_the_platform_and_fits_under_the_machine(name):
    mach = builtin_machine(name)
    cup = builtin_cup(CUP_FOR[name])
    placed = cup.mesh.copy()
    placed.apply_translation(mach.cup_position)
    # the platform is right under the cup's base, flat where the cup stands
    r = 0.8 * cup.inner_radius
    feet = np.array([[0, 0], [r, 0], [-r, 0], [0, r], [0, -r]], dtype=float)
    origins = np.column_stack(
        [feet[:, 0] + mach.cup_position[0], np.full(5, mach.cup_position[1] + 1e-4),
         feet[:, 1] + mach.cup_position[2]]
    )  # fmt: skip
    loc, idx, _ = mach.mesh.ray.intersects_location(origins, np.tile([0.0, -1.0, 0.0], (5, 1)))
    top = np.full(5, -np.inf)
    np.maximum.at(top, idx, loc[:, 1])
    assert top == pytest.approx(np.full(5, mach.cup_position[1]), abs=1e-9)
    # no part of the cup is inside the machine
    sample, _ = trimesh.sample.sample_surface(placed, 1500, seed=2)
    lifted = sample + np.array([0.0, 1e-4, 0.0])
    assert not mach.mesh.contains(lifted).any()


def test_transformed_machine_moves_its_nozzles_with_it():
    mach = builtin_machine("espresso")
    scale, rot, pos = 1.5, (0.0, 90.0, 0.0), (0.3, 0.1, -0.2)
    moved = mach.transformed(scale, rot, pos)
    m = transform_matrix(scale, rot, pos)

    def apply(p):
        return (m @ np.append(p, 1.0))[:3]

    assert moved.cup_position == pytest.approx(apply(mach.cup_position))
    for before, after in zip(mach.nozzles, moved.nozzles, strict=True):
        assert after.position == pytest.approx(apply(before.position))
        assert after.direction == pytest.approx((0.0, -1.0, 0.0))
        assert after.diameter == pytest.approx(1.5 * before.diameter)
    # the machine's front (+z) now faces +x
    assert moved.mesh.bounds[1][0] - pos[0] == pytest.approx(1.5 * mach.mesh.bounds[1][2])
    # nozzles keep their place relative to the (moved) solid
    _, dist, _ = trimesh.proximity.closest_point(moved.mesh, [n.position for n in moved.nozzles])
    assert dist == pytest.approx(np.full(2, 1.5 * NOZZLE_GAP), abs=1e-7)
    assert mach.mesh.bounds[0][1] == 0.0  # the cached original is untouched
    tilted = mach.transformed(1.0, (90.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert tilted.nozzles[0].direction == pytest.approx((0.0, 0.0, -1.0))


def test_unknown_machine_names_the_builtins():
    with pytest.raises(KeyError, match=r"espresso.*drip"):
        builtin_machine("french-press")


def test_capacity_of_a_cup_standing_under_a_machine_is_unchanged_by_moving_it():
    cup = builtin_cup("espresso-cup")
    moved = cup.mesh.copy()
    moved.apply_translation([0.3, 0.05, -0.1])
    assert container_capacity(moved) * 1e6 == pytest.approx(cup.capacity_ml, rel=0.02)
