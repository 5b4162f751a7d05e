"""The energy budget (coffeesim.sph.energy_budget): its terms add up to the change of the
liquid's mechanical energy, step by step, for every solver; each term is what it says.

Tolerances: the closure of a step is rounding, below 1e-9 of the energy the liquid can
release; a lone particle's integration term is -m dt^2 |g|^2 / 2 per step to 1e-12 relative,
and its other terms are rounding (below 1e-9 of it).
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmark_scripts import load_benchmark
from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from coffeesim.sph.energy_budget import TERMS, mechanical_energy, releasable_energy
from scenes import SOLVERS, scene_toml, tank_toml


def drop_scene(solver: str, surface_tension: float = 0.0) -> str:
    """A 4 cm block of water at 1 cm spacing dropped 6 cm into a 10 cm open tank (0.3 m
    high); surface tension in N/m."""
    return tank_toml(
        (0.1, 0.3, 0.1),
        (0.04, 0.04, 0.04),
        (0.05, 0.08, 0.05),
        simulation={"solver": solver, "particle_spacing": 0.01},
        liquid={"preset": "water", "surface_tension": surface_tension},
    )


@pytest.mark.parametrize("solver", SOLVERS)
def test_terms_add_up_to_the_change_of_energy(solver):
    sim = Simulation(loads_scene(drop_scene(solver, surface_tension=0.072)))
    budget = sim.attach_budget()
    st = sim.state
    release = releasable_energy(st["mass"], st["x"], sim.params.gravity, 0.0)
    e0 = mechanical_energy(st["mass"], st["x"], st["v"], sim.params.gravity)
    while sim.time < 0.2:
        sim.step()
    assert len(budget.steps) == sim.steps
    closures = np.array([abs(s.closure) for s in budget.steps])
    assert closures.max() < 1e-9 * release
    e1 = mechanical_energy(st["mass"], st["x"], st["v"], sim.params.gravity)
    assert sum(budget.totals.values()) == pytest.approx(e1 - e0, abs=1e-9 * release)
    assert budget.steps[-1].energy == pytest.approx(e1, abs=1e-12 * release)
    assert budget.time == pytest.approx(sim.time)
    # The drop hit the floor: pressure and walls did work, and the solver's terms are there.
    assert budget.totals["wall_pressure"] != 0.0
    assert budget.totals["pressure"] != 0.0
    assert budget.totals["surface_tension"] != 0.0
    # Viscosity and friction only take energy out.
    assert budget.totals["viscosity"] < 0.0
    assert budget.totals["wall_friction"] <= 0.0
    assert set(budget.totals) == set(TERMS)


def test_a_budget_does_not_change_the_run():
    """Recording takes the forces apart but applies the same velocities (to rounding)."""
    a = Simulation(loads_scene(drop_scene("dfsph", surface_tension=0.072)))
    b = Simulation(loads_scene(drop_scene("dfsph", surface_tension=0.072)))
    b.attach_budget()
    for _ in range(30):
        a.step()
        b.step()
    assert a.time == b.time
    np.testing.assert_allclose(b.state["x"], a.state["x"], rtol=0, atol=1e-9)


def test_a_lone_falling_particle_has_only_the_integration_term():
    sim = Simulation(
        loads_scene(
            tank_toml(
                (0.5, 1.0, 0.5),
                (0.01, 0.01, 0.01),
                (0.0, 0.5, 0.0),
                tank_min=(-0.5, -2.0, -0.5),
                simulation={"particle_spacing": 0.01, "max_time_step": 0.002},
                liquid={"preset": "water", "surface_tension": 0.0},
            )
        )
    )
    assert len(sim.state) == 1
    budget = sim.attach_budget()
    for _ in range(20):
        sim.step()
    m = float(sim.state["mass"][0])
    g2 = 9.81**2
    for step in budget.steps:
        expected = -0.5 * m * step.dt**2 * g2
        assert step.work["integration"] == pytest.approx(expected, rel=1e-12)
        others = [v for k, v in step.work.items() if k != "integration"]
        assert max(abs(v) for v in others) < 1e-9 * abs(expected)  # rounding


def test_removal_and_inflow_are_booked():
    """A pour books the energy of the particles it adds; a particle leaving the domain takes
    its energy with it."""
    sim = Simulation(
        loads_scene(
            scene_toml(
                simulation={"particle_spacing": 0.004},
                liquid={"preset": "water", "surface_tension": 0.0},
                table={"enabled": False},
                tank={"min": [-0.05, 0.0, -0.05], "max": [0.05, 0.2, 0.05]},
                pour=[
                    {
                        "position": [0.0, 0.15, 0.0],
                        "direction": [0.0, -1.0, 0.0],
                        "diameter": 0.01,
                        "flow_rate": 1.0e-5,
                        "stop": 0.05,
                    }
                ],
            )
        )
    )
    budget = sim.attach_budget()
    while sim.time < 0.06:
        sim.step()
    assert budget.totals["inflow"] > 0.0
    st = sim.state
    e = mechanical_energy(st["mass"], st["x"], st["v"], sim.params.gravity)
    assert sum(budget.totals.values()) == pytest.approx(e, rel=1e-9)
    # Put one particle far above the domain: it leaves, with its (large) potential energy.
    st["x"][0] = (0.0, 50.0, 0.0)
    st["v"][0] = 0.0
    if "inflow_end" in st:
        st["inflow_end"][0] = 0.0
    m0 = float(st["mass"][0])
    sim.step()
    assert sim.summary.escaped == 1
    assert budget.totals["removal"] == pytest.approx(-m0 * 9.81 * 50.0, rel=1e-3)


def test_releasable_energy():
    m = np.array([1.0, 2.0])
    x = np.array([[0.0, 1.0, 0.0], [5.0, 0.5, 0.0]])
    assert releasable_energy(m, x, (0.0, -10.0, 0.0), 0.5) == pytest.approx(5.0)
    assert releasable_energy(m, x, (0.0, 0.0, 0.0), 0.0) == 0.0


def test_per_particle_shares_add_up_to_the_totals():
    """Each particle's share, booked by id through the Z-order reorderings, sums to the term."""
    sim = Simulation(loads_scene(drop_scene("dfsph")))
    budget = sim.attach_budget(keep_steps=False, per_particle=True)
    while sim.steps < 60:  # past two reorderings (every 25 steps)
        sim.step()
    release = releasable_energy(sim.state["mass"], sim.state["x"], sim.params.gravity, 0.0)
    for term, per_id in budget.by_id.items():
        assert per_id.sum() == pytest.approx(budget.totals[term], abs=1e-12 * release), term
    assert budget.by_id["wall_pressure"].sum() != 0.0
    assert len(budget.by_id["pressure"]) >= len(sim.state)


def _benchmark():
    return load_benchmark("energy_budget")


def test_the_benchmark_prints_a_budget(capsys, write_scene):
    scene = write_scene(drop_scene("dfsph"), "drop.toml")
    assert _benchmark().main([str(scene), "--duration", "0.03", "--interval", "0.01"]) == 0
    out = capsys.readouterr().out
    assert "Totals over 0.030 s" in out
    assert "wall_pressure" in out and "Where" in out


def test_the_benchmark_refuses_a_missing_scene(tmp_path, capsys):
    assert _benchmark().main([str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "none.toml" in err
    assert "Traceback" not in err
