"""Mixing of liquids (coffeesim.sph.mixing_cleary1999): the SPH diffusion of the fractions
against the analytic error-function profile, exact conservation of each liquid's mass, the
mixing rules, the scene keys, and a milk pour into espresso that carries its fractions into
the frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coffeesim.runfolder import open_cache
from coffeesim.scene import SceneError, loads_scene
from coffeesim.scene.model import LiquidSettings
from coffeesim.sim.simulation import Simulation
from coffeesim.sph.mixing_cleary1999 import LiquidMix, liquid_array_names
from periodic_lattice import SPACING, PeriodicSlab
from scenes import frame_bytes, tank_toml

MILK = LiquidSettings(preset="milk").resolve()
ESPRESSO = LiquidSettings(preset="espresso").resolve()


def test_slab_of_milk_against_coffee_follows_the_erf_profile_and_keeps_each_mass():
    slab = PeriodicSlab(nx=40)
    x0 = 20 * SPACING  # the interface: milk (liquid 1) left of it, coffee right
    c = np.zeros((len(slab.x), 2))
    c[:, 1] = slab.x[:, 0] < x0
    c[:, 0] = 1.0 - c[:, 1]
    d = 1e-6  # m^2/s
    t_end = 9.0 * SPACING**2 / d  # diffusion length sqrt(D t) = 3 spacings
    steps = 200
    dt = t_end / steps
    cond = slab.rho * d
    real = slice(0, slab.n)
    mass0 = (slab.m[real, None] * c[real]).sum(axis=0)
    for _ in range(steps):
        rate, diagonal = slab.exchange(cond, c)
        assert dt * float((diagonal / slab.m).max()) < 1.0  # explicit Euler stays monotone
        c[real] += (dt / slab.m[real])[:, None] * rate[real]
        slab.sync(c)
    exact = 0.5 * np.vectorize(math.erfc)((slab.x_axis - x0) / (2.0 * math.sqrt(d * t_end)))
    error = float(np.abs(c[real, 1] - exact).max())  # relative to the jump of 1
    assert error < 0.05, error
    assert error > 1e-4  # the profile did change: this is a comparison, not a copy
    mass = (slab.m[real, None] * c[real]).sum(axis=0)
    np.testing.assert_allclose(mass, mass0, rtol=1e-13, atol=0)
    np.testing.assert_allclose(c[real].sum(axis=1), 1.0, rtol=0, atol=1e-14)


def test_mixing_rules_for_density_viscosity_and_colour():
    mix = LiquidMix([ESPRESSO, MILK], temperature_laws=False)
    c = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    props = mix.properties(c, None)
    rho = props["rest_density"]
    assert rho[0] == pytest.approx(ESPRESSO.density, rel=1e-14)
    assert rho[1] == pytest.approx(MILK.density, rel=1e-14)
    # Volumes add: half a kg of each makes 0.5/1020 + 0.5/1030 m^3 per kg.
    assert rho[2] == pytest.approx(1.0 / (0.5 / ESPRESSO.density + 0.5 / MILK.density))
    phi = props["phi"][2]
    assert phi.sum() == pytest.approx(1.0) and phi[0] > 0.5  # espresso is the lighter one
    mu = props["viscosity"][2]
    assert mu == pytest.approx(ESPRESSO.viscosity ** phi[0] * MILK.viscosity ** phi[1])
    # Colour: pure liquids keep theirs; a mix follows Kubelka-Munk (absorption and scattering
    # add by volume), so espresso browns milk far more than averaging the colours would.
    colour = props["color"]
    np.testing.assert_allclose(colour[0], ESPRESSO.color, rtol=1e-5)
    np.testing.assert_allclose(colour[1], MILK.color, rtol=1e-5)
    linear = phi[0] * np.array(ESPRESSO.color) + phi[1] * np.array(MILK.color)
    # Browner than the average: the blue is absorbed, the red scattered back.
    assert colour[2][2] < linear[2] and colour[2][0] - colour[2][2] > linear[0] - linear[2]
    assert colour[2][0] > colour[2][1] > colour[2][2]


def test_kubelka_munk_colour_mixing():
    from coffeesim.colors import km_absorption, km_mix, km_reflectance, linear_to_srgb8

    r = np.linspace(0.001, 1.0, 200)
    np.testing.assert_allclose(km_reflectance(km_absorption(r)), r, rtol=1e-9)
    assert km_absorption(1.0) == 0.0 and km_reflectance(0.0) == 1.0  # white stays white
    colors = np.array([ESPRESSO.color, MILK.color])
    scattering = np.array([ESPRESSO.scattering, MILK.scattering])
    espresso = np.linspace(0.0, 1.0, 11)
    mixes = km_mix(np.stack([espresso, 1.0 - espresso], axis=1), colors, scattering)
    assert (np.diff(mixes, axis=0) < 0).all()  # more espresso, darker in every channel
    # A latte (a quarter espresso) is a light tan, sRGB about (225, 199, 161), not a grey.
    latte = linear_to_srgb8(km_mix(np.array([[0.25, 0.75]]), colors, scattering))[0].astype(int)
    assert latte[0] - latte[2] > 50 and 120 < latte.min() and latte.max() < 235, latte
    # Equal scattering reduces to the single-constant rule, K/S adding by volume.
    same = km_mix(np.array([[0.3, 0.7]]), colors, np.ones(2))
    expected = km_reflectance(0.3 * km_absorption(colors[0]) + 0.7 * km_absorption(colors[1]))
    np.testing.assert_allclose(same[0], expected, rtol=1e-12)


def test_liquid_array_names_are_identifiers():
    skim = LiquidSettings(preset="skimmed-milk").resolve()
    thick = LiquidSettings(preset="milk", viscosity=0.01).resolve()
    names = liquid_array_names([ESPRESSO, skim, MILK, thick])
    assert names == [
        "fraction_espresso",
        "fraction_skimmed_milk",
        "fraction_milk",
        "fraction_milk_2",
    ]
    assert all(n.isidentifier() for n in names)


def test_scene_keys_of_mixing():
    one = loads_scene("[liquid]\npreset = 'espresso'")
    assert len(one.liquids()) == 1 and not one.mixing_on
    pour = "[[pour]]\nposition = [0, 0.1, 0]\ndiameter = 0.005\n"
    two = loads_scene("[liquid]\npreset = 'espresso'\n" + pour + "liquid = 'milk'")
    assert [liq.name for liq in two.liquids()] == ["espresso", "milk"] and two.mixing_on
    same = loads_scene("[liquid]\npreset = 'milk'\n" + pour + "liquid = 'milk'")
    assert len(same.liquids()) == 1
    table = loads_scene(pour + "[pour.liquid]\npreset = 'milk'\nviscosity = 0.003")
    assert table.liquids()[1].viscosity == 0.003
    off = loads_scene(pour + "liquid = 'milk'\n[physics]\nmixing = false")
    assert not off.mixing_on
    with pytest.raises(SceneError, match=r"\[\[pour\]\] #1 liquid: unknown preset \"mlk\""):
        loads_scene(pour + "liquid = 'mlk'")
    with pytest.raises(SceneError, match=r"\[physics\] mixing_diffusivity"):
        loads_scene("[physics]\nmixing_diffusivity = -1.0")


def test_one_liquid_scene_carries_no_mixing_fields():
    scene = loads_scene(
        "[simulation]\nparticle_spacing = 0.02\n[[spawn]]\ncenter = [0, 0.1, 0]\n"
        "size = [0.06, 0.06, 0.06]"
    )
    sim = Simulation(scene)
    assert sim.mix is None and sim.solver.transport == ()
    for name in ("fractions", "temperature", "rest_density", "viscosity"):
        assert name not in sim.state
    assert not any(k.startswith("fraction") or k == "temperature" for k in sim.frame_arrays())


def milk_into_espresso(duration: float = 0.25, **milk) -> str:
    """Espresso 2.4 cm deep, at 4 mm spacing, in a 6 x 10 x 6 cm tank centred on the origin,
    and milk poured into it from 6 cm up through a 12 mm nozzle at 3e-5 m^3/s, for duration
    (s) at 20 frames per second; the mixing diffusivity raised to 1e-4 m^2/s so that the
    liquids mix within the run. Further keys of the milk's [[pour]] (temperature in °C) as
    keywords."""
    return tank_toml(
        (0.03, 0.1, 0.03),
        (0.056, 0.024, 0.056),
        (0.0, 0.012, 0.0),
        tank_min=(-0.03, 0.0, -0.03),
        simulation={"particle_spacing": 0.004, "duration": duration, "fps": 20},
        liquid={"preset": "espresso"},
        pour=[
            {
                "position": [0.0, 0.06, 0.0],
                "diameter": 0.012,
                "flow_rate": 3e-5,
                "liquid": "milk",
                **milk,
            }
        ],
        physics={"mixing_diffusivity": 1e-4},
    )


POUR_SCENE = milk_into_espresso()


def test_milk_poured_into_espresso_carries_conserved_fractions_into_the_frames(tmp_path):
    sim = Simulation(loads_scene(POUR_SCENE))
    assert sim.warnings == []
    summary = sim.run(tmp_path / "run")
    assert summary.status == "finished" and summary.escaped == 0 and summary.emitted > 0
    st = sim.state
    c, m = st["fractions"], st["mass"]
    m_milk = sim.solver.particle_mass(MILK.density)
    m_espresso = sim.solver.particle_mass(ESPRESSO.density)
    spawned = len(st) - summary.emitted
    np.testing.assert_allclose((m * c[:, 1]).sum(), summary.emitted * m_milk, rtol=1e-12)
    np.testing.assert_allclose((m * c[:, 0]).sum(), spawned * m_espresso, rtol=1e-12)
    assert abs(c.sum(axis=1) - 1.0).max() < 1e-12
    mixed = (c[:, 1] > 0.01) & (c[:, 1] < 0.99)
    assert mixed.sum() > 20  # the raised diffusivity mixed milk into the espresso it met
    # A mixed particle's rest density lies between the two liquids'.
    rest = st["rest_density"][mixed]
    assert (rest > ESPRESSO.density).all() and (rest < MILK.density).all()
    frame = open_cache(tmp_path / "run")[-1]
    assert {"fraction_espresso", "fraction_milk"} <= set(frame.extra)
    assert "temperature" not in frame.extra  # no temperature given: heat stays off
    order = np.argsort(st["id"])
    np.testing.assert_array_equal(frame.extra["fraction_milk"], c[order, 1].astype(np.float32))
    first = open_cache(tmp_path / "run")[0]
    assert (first.extra["fraction_espresso"] == 1.0).all()
    # The frames' colours are the mix: lighter than espresso where milk got in.
    assert frame.colors[c[order, 1] > 0.5, 0].min() > ESPRESSO.color[0]


def test_a_mixing_and_heat_run_resumes_byte_identically(tmp_path):
    scene = loads_scene(
        POUR_SCENE + "[[pour]]\nposition = [0.01, 0.06, 0.0]\ndiameter = 0.008\n"
        "flow_rate = 1e-5\nliquid = 'milk'\ntemperature = 60.0\n"
    )
    assert scene.mixing_on and scene.heat_on
    Simulation(scene).run(tmp_path / "whole")
    stopped = Simulation(scene)
    assert stopped.run(tmp_path / "parts", cancel=lambda: stopped.time > 0.1).status == "cancelled"
    state = open_cache(tmp_path / "parts").state(-1)
    for name in ("fractions", "temperature", "rest_density", "viscosity", "mass", "color"):
        assert f"p_{name}" in state  # every particle field travels in the checkpoint
    assert Simulation(scene).run(tmp_path / "parts", resume=True).status == "finished"
    assert frame_bytes(tmp_path / "parts") == frame_bytes(tmp_path / "whole")


def test_mix_and_temperature_reach_the_exports(tmp_path):
    # A real mixing-and-heat run: its fractions and temperatures come out of the PLY points
    # (plyfile) and the VTK files (pyvista) under their frame names, equal to the frames.
    import pyvista as pv
    from plyfile import PlyData

    from coffeesim.export.driver import export_run

    scene = loads_scene(milk_into_espresso(0.1, temperature=60.0))
    assert scene.mixing_on and scene.heat_on
    Simulation(scene).run(tmp_path / "run")
    export_run(tmp_path / "run", tmp_path / "export", ["ply", "vtk"])
    frame = open_cache(tmp_path / "run")[-1]
    names = ("fraction_espresso", "fraction_milk", "temperature")
    assert set(names) <= set(frame.extra)
    # milk poured at 60 °C into espresso at its preset 45 °C
    assert frame.extra["temperature"].max() > 59.0 > 46.0 > frame.extra["temperature"].min()
    ply = PlyData.read(str(tmp_path / "export" / "ply" / f"frame_{frame.index:06d}.ply"))
    vtp = pv.read(tmp_path / "export" / "vtk" / f"frame_{frame.index:06d}.vtp")
    for name in names:
        np.testing.assert_array_equal(ply["vertex"][name], frame.extra[name])
        np.testing.assert_array_equal(vtp.point_data[name], frame.extra[name])


# --- Density contrast (Solenthaler & Pajarola 2008 number-density form) ---------------------


def contrast_tank(density: float, select) -> tuple[Simulation, np.ndarray]:
    """A tank of water (a block 8 x 16 x 8 cm at 8 mm spacing, standing in a tank 8 x 20 x 8
    cm) whose particles where select(x) is true are made of a second liquid of the given
    density [kg/m^3] (with that liquid's particle mass); returns the simulation and those
    particles' ids. The fractions diffuse at the molecular default, which moves nothing in a
    second."""
    second = {"preset": "water", "density": density, "viscosity": 0.001}
    text = tank_toml(
        (0.08, 0.2, 0.08),
        (0.08, 0.16, 0.08),
        simulation={"particle_spacing": 0.008, "max_time_step": 0.001, "duration": 1.0},
        liquid={"preset": "water"},
        # only brings the second liquid into the scene: it starts after the test's time
        pour=[{"position": [0.04, 0.19, 0.04], "diameter": 0.01, "start": 0.9, "liquid": second}],
        physics={"mixing": True},
    )
    sim = Simulation(loads_scene(text))
    st = sim.state
    chosen = select(st["x"])
    st["fractions"][chosen] = sim.mix.pure(1, int(chosen.sum()))
    st["mass"][chosen] = sim.solver.particle_mass(density)
    sim.mix.advance(st, sim.solver, 0.0)
    return sim, st["id"][chosen].copy()


def test_a_lattice_of_two_liquids_at_rest_has_each_ones_rest_density():
    # Every other particle is 10 % lighter: the density of each is its own rest density (the
    # usual sum_j m_j W_ij would read its neighbours' masses: 4 % off at this contrast).
    s = 0.008
    sim, _ = contrast_tank(900.0, lambda x: np.round(x / s - 0.5).astype(int).sum(axis=1) % 2 == 1)
    st = sim.state
    rho = sim.solver.compute_density(st)
    rest = st["rest_density"]
    assert set(np.round(np.unique(rest), 2)) == {900.0, 998.21}
    x = st["x"]
    interior = np.all((x > 2 * s) & (x < [0.08 - 2 * s, 0.16 - 2 * s, 0.08 - 2 * s]), axis=1)
    assert interior.sum() > 100
    np.testing.assert_allclose(rho[interior], rest[interior], rtol=1e-9)
    near_wall = ~interior & (x[:, 1] < 0.16 - 2 * s)  # beside a wall, not at the surface
    assert np.abs(rho[near_wall] / rest[near_wall] - 1.0).max() < 0.01

    # Let go, it starts like a tank of water alone (which falls until its pressure builds up):
    # with the usual form the misread compression threw it apart at 2.9 m/s within 5 ms.
    water, _ = contrast_tank(998.21, lambda x: np.zeros(len(x), dtype=bool))
    for tank in (sim, water):
        for _ in range(10):
            tank.step()
    assert sim.time == pytest.approx(water.time)
    fastest = [float(np.linalg.norm(t.state["v"], axis=1).max()) for t in (sim, water)]
    assert fastest[0] < 1.25 * fastest[1], fastest


@pytest.mark.parametrize(("density", "direction"), [(900.0, 1), (1100.0, -1)])
def test_a_lighter_liquid_rises_and_a_heavier_one_sinks_in_water(density, direction):
    # A 3 x 3 x 3 cm blob in the middle of the water column, 10 % lighter or heavier.
    centre = np.array([0.04, 0.08, 0.04])
    sim, ids = contrast_tank(density, lambda x: np.all(np.abs(x - centre) < 0.015, axis=1))
    assert len(ids) == 64

    def heights():
        blob = np.isin(sim.state["id"], ids)
        return sim.state["x"][blob, 1].mean(), sim.state["x"][~blob, 1].mean()

    blob0, water0 = heights()
    errors = []
    while sim.time < 0.8:
        errors.append(sim.step().density_error)
    blob1, water1 = heights()
    # Archimedes: the blob moves up (down) through the water by more than a spacing, while
    # the water as a whole stays put. (A blob of water marked the same way moves 2 mm: the
    # lattice the tank starts from settles and stirs; see the README's known limitations.)
    moved = (blob1 - blob0) - (water1 - water0)
    assert direction * moved > 0.008, moved
    assert abs(water1 - water0) < 0.002
    assert max(errors) <= 0.001 + 1e-12  # the pressure solve met its tolerance throughout
