"""sim/build.py: a scene becomes a frozen Model and its liquid at the start, with the warnings
returned; what a run changes stays with the Simulation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from coffeesim.scene import loads_scene
from coffeesim.sim.build import build
from coffeesim.sim.simulation import Simulation
from scenes import half_full_espresso_cup, scene_toml


def test_a_scene_builds_to_a_frozen_model_and_the_simulation_starts_from_it():
    scene = loads_scene(half_full_espresso_cup(0.004, 0.1))
    model, state, warnings = build(scene)
    assert warnings == []
    assert [w.name for w in model.walls] == ["table", "cup"]
    assert model.mix is None and model.heat is None  # one liquid, no temperature given
    assert len(state) > 100 and np.array_equal(state["id"][np.argsort(state["id"])],
                                               np.arange(len(state)))  # fmt: skip
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.walls = ()
    sim = Simulation(scene)
    assert sim.world is sim.model.world and sim.params == model.params
    for name, values in state.fields.items():
        np.testing.assert_array_equal(sim.state[name], values)


def test_warnings_come_back_from_each_build_alike():
    # A block reaching 5 mm below the table top: one warning, from every build of the scene.
    scene = loads_scene(
        scene_toml(spawn=[{"center": [0.0, 0.005, 0.0], "size": [0.02, 0.02, 0.02]}])
    )
    first = build(scene)[2]
    assert len(first) == 1 and "below the table top" in first[0]
    assert build(scene)[2] == first
    assert Simulation(scene).warnings == first


def test_the_cup_warms_in_the_simulation_and_stays_as_it_was_in_the_model():
    scene = loads_scene(
        scene_toml(
            simulation={"particle_spacing": 0.006},
            liquid={"preset": "coffee", "temperature": 80.0},
            machine={"model": "none"},
            cup={"model": "mug", "position": [0.0, 0.0, 0.0], "fill": 0.3, "temperature": 20.0},
        )
    )
    sim = Simulation(scene)
    sim.solver.compute_density(sim.state)
    for _ in range(5):
        sim.heat.advance(sim.state, sim.solver, 0.5)
    assert sim.heat.cup.temperature > 20.1
    assert sim.model.heat.cup.temperature == 20.0
    assert Simulation(scene).heat.cup.temperature == 20.0
