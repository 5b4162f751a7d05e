"""The pressure a liquid starts with (coffeesim.sph.initial_pressure) and what it does for DFSPH.

- Liquid in a box open at the top starts with p = rho0 g depth (to 1e-6), two layers of
  different density with the weight of both; a drop in the air, or liquid leaning on a side wall
  with nothing under it, with none.
- Liquid filling a mug, whose curved walls stand off the lattice, starts with 0.85-1.0 of
  rho0 g depth below its top layers.
- A column with an open face (a dam break at the instant its gate is gone) matches the
  analytic impulsive pressure within 1.5 % of rho0 g H everywhere (0.7 % measured).
- A block of water set down at rest in a tank neither sags nor bounces: its mean height stays
  within 0.3 spacings of where it started (starting from no pressure it rose 1.25 spacings in
  its first 0.1 s).
"""

from __future__ import annotations

import numpy as np
import pytest

from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from coffeesim.sph.initial_pressure import initial_pressure
from scenes import scene_toml, tank_toml

G = np.array([0.0, -9.81, 0.0])
RHO = 998.0
S = 0.01


def lattice(nx, ny, nz):
    """Cell-centred lattice points of a block nx * ny * nz spacings from the origin."""
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    return (np.stack([i, j, k], axis=-1).reshape(-1, 3) + 0.5) * S


def walls_around(nx, ny, nz, floor=True, sides=(True, True, True, True)):
    """Wall points one spacing outside the block: the floor and the four sides (-x, +x, -z,
    +z), as a tank's wall particles lie next to its liquid."""
    pts = []
    big = lattice(nx + 2, ny + 2, nz + 2) - S
    inside = np.all((big > 0) & (big < np.array([nx, ny, nz]) * S), axis=1)
    x, y, z = big.T
    faces = [
        (y < 0) & floor,
        (x < 0) & sides[0],
        (x > nx * S) & sides[1],
        (z < 0) & sides[2],
        (z > nz * S) & sides[3],
    ]
    for face in faces:
        pts.append(big[face & ~inside])
    return np.concatenate(pts)


def test_liquid_in_an_open_box_starts_hydrostatic():
    x = lattice(6, 12, 5)
    p = initial_pressure(x, np.full(len(x), RHO), walls_around(6, 12, 5), S, G)
    depth = 12 * S - x[:, 1]  # the free surface half a spacing above the top layer
    assert p == pytest.approx(RHO * 9.81 * depth, rel=1e-6)


def test_two_layers_carry_the_weight_of_both():
    x = lattice(4, 10, 4)
    rho = np.where(x[:, 1] < 5 * S, 1030.0, RHO)  # the heavier liquid below
    p = initial_pressure(x, rho, walls_around(4, 10, 4), S, G)
    bottom = x[:, 1] < S
    expected = 9.81 * (5 * S * RHO + 4.5 * S * 1030.0)
    assert p[bottom] == pytest.approx(expected, rel=1e-3)
    top = x[:, 1] > 9 * S
    assert p[top] == pytest.approx(9.81 * RHO * 0.5 * S, rel=1e-3)


@pytest.mark.parametrize(
    "floor, sides", [(False, (False,) * 4), (False, (True, False, False, False))]
)
def test_liquid_with_nothing_under_it_starts_without_pressure(floor, sides):
    x = lattice(5, 5, 5)
    p = initial_pressure(x, np.full(len(x), RHO), walls_around(5, 5, 5, floor, sides), S, G)
    assert np.abs(p).max() < 1e-9 * RHO * 9.81 * 5 * S


def test_open_face_matches_the_impulsive_dam_break_pressure():
    """A column H = 20 spacings high and 3 H long on the floor, walled at x = 3 H and in z
    (a 2-D problem), open at x = 0. The analytic solution (p = 0 on the face and the top,
    dp/dy = -rho g on the floor) is p / (rho g H) = 1 - y/H - sum_n a_n exp(-k_n x)
    cos(k_n y), k_n = (2n+1) pi / (2H), a_n = 8 / ((2n+1) pi)^2."""
    nx, ny, nz = 60, 20, 2
    x = lattice(nx, ny, nz)
    walls = walls_around(nx, ny, nz, sides=(False, True, True, True))
    p = initial_pressure(x, np.full(len(x), RHO), walls, S, G)
    height = ny * S
    odd = 2 * np.arange(200) + 1
    k = odd * np.pi / (2 * height)
    a = 8 / (odd * np.pi) ** 2
    relief = (a * np.exp(-np.outer(x[:, 0], k)) * np.cos(np.outer(x[:, 1], k))).sum(axis=1)
    analytic = 1.0 - x[:, 1] / height - relief
    assert np.abs(p / (RHO * 9.81 * height) - analytic).max() < 0.015
    # and nowhere more than hydrostatic
    assert np.all(p <= RHO * 9.81 * (height - x[:, 1]) * (1 + 1e-9))


def test_a_block_set_down_at_rest_neither_sags_nor_bounces():
    spacing = 0.008
    sim = Simulation(
        loads_scene(
            tank_toml(
                (0.08, 0.24, 0.08),
                (0.08, 0.16, 0.08),
                simulation={"solver": "dfsph", "particle_spacing": spacing},
                liquid={"preset": "water"},
            )
        )
    )
    start = sim.state["x"][:, 1].mean()
    heights = []
    while sim.time < 0.2:
        sim.step()
        heights.append(sim.state["x"][:, 1].mean())
    assert np.abs(np.array(heights) - start).max() < 0.3 * spacing


def test_liquid_filling_a_mug_starts_near_hydrostatic():
    """In a cup the wall particles lie up to 1.5 cells from the empty cells next to the liquid
    (behind the wall's surface, and off the lattice at the curved walls): they still hold the
    liquid up. Below its top three layers the mug's liquid starts with 0.85-1.0 of rho0 g
    depth (0.93 median measured), and nowhere with more."""
    spacing = 0.003
    sim = Simulation(
        loads_scene(
            scene_toml(
                simulation={"particle_spacing": spacing},
                liquid={"preset": "water"},
                machine={"model": "none"},
                cup={"model": "mug", "fill": 0.7},
            )
        )
    )
    x = sim.state["x"]
    rho0 = sim.liquid.density
    p = initial_pressure(x, np.full(len(x), rho0), sim.boundary.positions, spacing, G)
    depth = x[:, 1].max() + spacing / 2 - x[:, 1]
    ratio = p / (rho0 * 9.81 * depth)
    deep = depth > 3 * spacing
    assert 0.85 < np.median(ratio[deep]) <= 1.0
    assert ratio.max() <= 1.0 + 1e-9
