"""Heat (coffeesim.sph.heat_cleary1999): conduction between two blocks against the analytic
solution, exact conservation of heat without losses, exponential cooling of a lumped block at
the set heat-transfer coefficient, the contact areas, the temperature laws and scene keys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coffeesim.runfolder import open_cache
from coffeesim.scene import SceneError, loads_scene
from coffeesim.scene.model import LiquidSettings
from coffeesim.sim.simulation import Simulation
from coffeesim.sph.liquid_properties import viscosity_at, water_density, water_viscosity
from periodic_lattice import SPACING, PeriodicSlab
from scenes import scene_toml, tank_toml

erf = np.vectorize(math.erf)


def conduct(slab, k, cp, t, t_end, steps=200):
    """Explicit Euler of m c dT/dt = sum_j w_ij (T_j - T_i) on the slab; returns sum m c T."""
    dt = t_end / steps
    real = slice(0, slab.n)
    capacity = slab.m * cp
    u = t.reshape(-1, 1)
    for _ in range(steps):
        rate, diagonal = slab.exchange(k, u)
        assert dt * float((diagonal / capacity).max()) < 1.0
        u[real, 0] += dt * rate[real, 0] / capacity[real]
        slab.sync(u)
    return u[real, 0]


@pytest.mark.parametrize("pair", ["water|water", "espresso|milk"])
def test_two_blocks_conduct_as_the_analytic_solution_says(pair):
    left, right = (LiquidSettings(preset=p).resolve() for p in pair.split("|"))
    slab = PeriodicSlab(nx=40)
    x0 = 20 * SPACING
    on_left = slab.x[:, 0] < x0
    slab.rho = np.where(on_left, left.density, right.density)
    slab.m = slab.rho * slab.mass_per_density
    k = np.where(on_left, left.thermal_conductivity, right.thermal_conductivity)
    cp = np.where(on_left, left.heat_capacity, right.heat_capacity)
    t1, t2 = 90.0, 5.0  # °C: hot espresso against cold milk
    t = np.where(on_left, t1, t2)
    alpha = k / (slab.rho * cp)
    t_end = 9.0 * SPACING**2 / float(alpha.max())  # a diffusion length of about 3 spacings
    real = slice(0, slab.n)
    heat0 = float((slab.m * cp * t)[real].sum())
    result = conduct(slab, k, cp, t.copy(), t_end)
    # Two semi-infinite bodies: the contact stays at the effusivity-weighted mean.
    e = np.sqrt(k * slab.rho * cp)
    e1, e2 = float(e[on_left][0]), float(e[~on_left][0])
    contact = (e1 * t1 + e2 * t2) / (e1 + e2)
    xi = (slab.x_axis - x0) / (2.0 * np.sqrt(alpha[real] * t_end))
    exact = np.where(
        on_left[real], contact + (t1 - contact) * erf(-xi), contact + (t2 - contact) * erf(xi)
    )
    error = float(np.abs(result - exact).max()) / (t1 - t2)
    assert error < 0.05, error
    assert float(np.abs(result - t[real]).max()) > 0.1 * (t1 - t2)  # heat did flow
    heat = float((slab.m[real] * cp[real] * result).sum())
    assert heat == pytest.approx(heat0, rel=1e-13, abs=0)  # no losses: conserved


BLOCK = """
[simulation]
particle_spacing = 0.002
gravity = [0.0, 0.0, 0.0]
[liquid]
preset = "water"
temperature = 90.0
[table]
enabled = {table}
[[spawn]]
center = [0.0, 0.008, 0.0]
size = [0.016, 0.016, 0.016]
"""


def block(table: bool) -> Simulation:
    sim = Simulation(loads_scene(BLOCK.format(table=str(table).lower())))
    sim.solver.compute_density(sim.state)
    return sim


def heat_content(sim: Simulation) -> float:
    """sum_i m_i c_i (T_i - T_air) [J]."""
    st = sim.state
    _, cp = sim.mix.thermal(st)
    return float((st["mass"] * cp * (st["temperature"] - sim.heat.air_temperature)).sum())


def test_contact_areas_of_a_block_on_the_table():
    sim = block(table=True)
    area_wall, cup_share, area_air, _ = sim.heat.contact(sim.state, sim.solver)
    face = 0.016**2
    assert area_wall.sum() == pytest.approx(face, rel=0.03)  # the bottom face
    assert (cup_share == 0.0).all()  # the table is not a cup: a bath at the air temperature
    # Five faces in the air; the estimate is calibrated on flat faces and counts the edges
    # of so small a block (8 particles a side) about a fifth too much.
    assert 5 * face < area_air.sum() < 1.25 * 5 * face


def test_heat_is_conserved_without_losses_and_decays_at_the_set_rate_with_them():
    sim = block(table=False)
    st, heat = sim.state, sim.heat
    # A hot core: conduction must move heat around while the total stays.
    core = np.linalg.norm(st["x"] - st["x"].mean(axis=0), axis=1) < 0.005
    st["temperature"][core] = 95.0
    heat.air_heat_transfer = 0.0
    before = heat_content(sim)
    for _ in range(20):
        heat.advance(st, sim.solver, 0.05)
    assert heat_content(sim) == pytest.approx(before, rel=1e-13, abs=0)
    assert st["temperature"][core].min() < 95.0 - 0.05  # heat left the core

    # Lumped block: k raised a thousandfold (Biot number h L / k = 0.016) so it stays uniform.
    sim = block(table=False)
    st, heat = sim.state, sim.heat
    sim.mix.conductivity[:] = 1000.0
    heat.air_heat_transfer = 1000.0  # W/(m^2 K)
    _, _, area_air, _ = heat.contact(st, sim.solver)
    q0 = heat_content(sim)
    capacity = float((st["mass"] * sim.mix.heat_capacity[0]).sum())
    tau = capacity / (heat.air_heat_transfer * float(area_air.sum()))
    dt, steps = 0.1, round(tau / 0.1)
    for _ in range(steps):
        heat.advance(st, sim.solver, dt)
    q = heat_content(sim)
    assert q / q0 == pytest.approx(math.exp(-steps * dt / tau), rel=0.02)
    assert q + heat.lost == pytest.approx(q0, rel=1e-12)  # what was lost went to the air


def test_temperature_laws():
    assert water_density(4.0) == pytest.approx(999.97, abs=0.01)
    assert water_density(20.0) == pytest.approx(998.21, abs=0.01)  # IAPWS-95
    assert water_density(90.0) == pytest.approx(965.31, abs=0.3)
    assert water_viscosity(20.0) == pytest.approx(1.0016e-3, rel=0.01)  # IAPWS 2008
    assert water_viscosity(80.0) == pytest.approx(0.3543e-3, rel=0.02)
    milk = LiquidSettings(preset="milk").resolve()
    # Bakshi & Smith (1984): ln(mPa s) = -8.9 + 0.1 fat% + 2721.5 / T at 3.5 % fat.
    fit = math.exp(-8.9 + 0.35 + 2721.5 / (60.0 + 273.15)) * 1e-3
    mu = viscosity_at(milk.viscosity, milk.temperature, milk.viscosity_activation, 60.0)
    assert mu == pytest.approx(fit, rel=2e-3)  # the preset rounds the fit to 2.08 mPa s


def test_scene_keys_of_heat():
    assert not loads_scene("[liquid]\npreset = 'espresso'").heat_on  # no temperature given
    assert loads_scene("[liquid]\ntemperature = 90.0").heat_on  # hotter than the air
    assert not loads_scene("[liquid]\ntemperature = 20.0").heat_on  # nothing to exchange
    assert loads_scene("[physics]\nheat = true").heat_on
    cup = loads_scene("[liquid]\ntemperature = 20.0\n[cup]\ntemperature = 60.0")
    assert cup.heat_on and cup.temperatures()[1] == 60.0
    pour = loads_scene(
        "[liquid]\ntemperature = 90.0\n[[pour]]\nposition = [0, 0.1, 0]\ndiameter = 0.005\n"
        "liquid = 'milk'\ntemperature = 60.0"
    )
    assert pour.temperatures() == [90.0, 60.0, 20.0]
    with pytest.raises(SceneError, match=r"\[liquid\] temperature"):
        loads_scene("[liquid]\ntemperature = 150.0")
    with pytest.raises(SceneError, match=r"\[physics\] air_heat_transfer"):
        loads_scene("[physics]\nair_heat_transfer = -1.0")


def test_hot_espresso_in_a_tank_cools_into_the_walls_and_the_frames(tmp_path):
    scene = loads_scene(
        tank_toml(
            (0.02, 0.06, 0.02),
            (0.036, 0.02, 0.036),
            (0.0, 0.01, 0.0),
            tank_min=(-0.02, 0.0, -0.02),
            simulation={"particle_spacing": 0.004, "duration": 0.2, "fps": 10},
            liquid={"preset": "espresso", "temperature": 90.0},
            physics={"wall_heat_transfer": 2000.0},
        )
    )
    sim = Simulation(scene)
    q0 = heat_content(sim)
    assert sim.run(tmp_path / "run").status == "finished"
    q = heat_content(sim)
    assert q < q0 and q + sim.heat.lost == pytest.approx(q0, rel=1e-12)
    st = sim.state
    assert st["temperature"].min() < 89.0  # next to the walls
    assert st["temperature"].max() == pytest.approx(90.0, abs=0.5)  # inside
    # Each particle's rest density follows its temperature (espresso: 1020 kg/m^3 at 45 °C).
    expected = 1020.0 * water_density(st["temperature"]) / water_density(45.0)
    np.testing.assert_allclose(st["rest_density"], expected, rtol=1e-12)
    assert expected.max() < 1000.0  # hot espresso is lighter than cold
    frame = open_cache(tmp_path / "run")[-1]
    order = np.argsort(st["id"])
    np.testing.assert_array_equal(frame.extra["temperature"], st["temperature"][order].astype("f4"))


def mug_scene(air: float, fill: float, **simulation) -> str:
    """Coffee at 80 °C, at 6 mm spacing, filling the built-in mug (at 20 °C, standing at the
    origin, no machine) to fill of its capacity; air the heat-transfer coefficient to the air
    in W/(m^2 K); further [simulation] keys (duration in s, fps) as keywords."""
    return scene_toml(
        simulation={"particle_spacing": 0.006, **simulation},
        liquid={"preset": "coffee", "temperature": 80.0},
        machine={"model": "none"},
        cup={"model": "mug", "position": [0.0, 0.0, 0.0], "fill": fill, "temperature": 20.0},
        physics={"air_heat_transfer": air},
    )


def mug(air: float, fill: float = 0.5) -> Simulation:
    """The mug of mug_scene as a simulation, its densities computed."""
    sim = Simulation(loads_scene(mug_scene(air, fill)))
    sim.solver.compute_density(sim.state)
    return sim


def test_the_cup_is_one_body_of_heat_that_the_liquid_warms():
    from coffeesim.sph.heat_cleary1999 import cup_heat_capacity

    sim = mug(air=0.0)
    st, heat, cup = sim.state, sim.heat, sim.heat.cup
    # The built-in mug: 120.8 cm³ of porcelain, 2,400 kg/m³ x 1,050 J/(kg K) = 304 J/K.
    assert cup.heat_capacity == pytest.approx(304.4, rel=0.01)
    assert cup_heat_capacity(sim.world.cup.mesh, "glass") < cup.heat_capacity
    area_wall, cup_share, _, _ = heat.contact(st, sim.solver)
    wet = area_wall > 0
    assert wet.sum() > 50 and cup_share[wet].min() > 0.99  # the liquid touches only the mug

    def total():  # J above the air temperature, in the liquid and in the mug
        return heat_content(sim) + cup.heat_capacity * (cup.temperature - 20.0)

    before = total()
    for _ in range(20):
        heat.advance(st, sim.solver, 0.5)
    assert total() == pytest.approx(before, rel=1e-12)  # no air: the heat stays
    assert 20.5 < cup.temperature < 80.0 and st["temperature"].max() <= 80.0

    # Well stirred (conductivity raised) and firmly in contact, liquid and mug meet at the
    # temperature the two heat capacities weigh: sum m c T + C T_cup kept. (A shallow layer:
    # the explicit conduction's cost grows with the square of the depth in particles.)
    sim = mug(air=0.0, fill=0.12)
    st, heat, cup = sim.state, sim.heat, sim.heat.cup
    sim.mix.conductivity[:] = 1000.0
    heat.wall_heat_transfer = 1e5
    c_liquid = float((st["mass"] * sim.mix.heat_capacity[0]).sum())
    expected = (c_liquid * 80.0 + cup.heat_capacity * 20.0) / (c_liquid + cup.heat_capacity)
    for _ in range(60):
        heat.advance(st, sim.solver, 1.0)
    assert cup.temperature == pytest.approx(expected, abs=0.05)
    assert st["temperature"] == pytest.approx(expected, abs=0.05)


def test_a_warm_empty_mug_cools_in_the_air_at_the_set_rate():
    # With a few particles that hardly touch it, the mug's own loss through its outside
    # (h_a, half its mesh's area) sets its cooling: tau = C / (h_a A_out).
    sim = mug(air=10.0, fill=0.05)
    st, heat, cup = sim.state, sim.heat, sim.heat.cup
    heat.wall_heat_transfer = 0.0
    cup.temperature = 60.0
    tau = cup.heat_capacity / (10.0 * cup.outer_area)
    assert cup.outer_area == pytest.approx(0.5 * sim.world.cup.mesh.area)
    for _ in range(100):
        heat.advance(st, sim.solver, tau / 100)
    assert cup.temperature - 20.0 == pytest.approx(40.0 * math.exp(-1.0), rel=0.01)


def test_the_cup_temperature_travels_in_the_checkpoint(tmp_path):
    scene = loads_scene(mug_scene(10.0, 0.2, duration=0.1, fps=20))
    whole = Simulation(scene)
    whole.run(tmp_path / "whole")
    parts = Simulation(scene)
    assert parts.run(tmp_path / "parts", cancel=lambda: parts.time > 0.05).status == "cancelled"
    assert "heat_cup_temperature" in open_cache(tmp_path / "parts").state(-1)
    resumed = Simulation(scene)
    assert resumed.run(tmp_path / "parts", resume=True).status == "finished"
    assert resumed.heat.cup.temperature == whole.heat.cup.temperature > 20.0
