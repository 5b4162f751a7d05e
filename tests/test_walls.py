"""Walls: the safety net stops any particle, whatever its step; friction; time-step limits;
the blow-up guard."""

from __future__ import annotations

import numpy as np
import pytest

from coffeesim.geometry.walls import tank_wall
from coffeesim.scene import loads_scene
from coffeesim.scene.io import default_scene
from coffeesim.sim.simulation import BlowUpError, Simulation
from coffeesim.sph.boundary_akinci2012 import wall_offset
from coffeesim.sph.safety_net import SafetyNet
from scenes import tank_toml

S = 0.01


def tank_net(restitution=0.5, margin=0.001, open_top=True):
    offset = wall_offset(S, 2 * S)
    w = tank_wall((0, 0, 0), (0.2, 0.2, 0.2), open_top, S, offset, restitution, 1.0)
    return SafetyNet(w.solid_lo, w.solid_hi, np.full(len(w.solid_lo), restitution), margin)


def test_fast_particle_cannot_tunnel_through_a_wall():
    net = tank_net()
    x_old = np.array([[0.1, 0.1, 0.1], [0.1, 0.05, 0.1], [0.05, 0.1, 0.15]])
    v = np.array([[100.0, 0.0, 0.0], [0.0, -50.0, 0.0], [-30.0, 0.0, 40.0]])
    x = x_old + 1.0 * v  # one step of a second: metres beyond every wall
    hits = net.apply(x_old.copy(), x, v)
    assert hits >= 3
    assert (x >= 0.001 - 1e-12).all() and (x[:, [0, 2]] <= 0.199 + 1e-12).all()
    assert x[0, 0] == pytest.approx(0.199)
    assert v[0, 0] == pytest.approx(-50.0)  # reversed, half kept (restitution 0.5)
    assert x[1, 1] == pytest.approx(0.001)
    assert v[1, 1] == pytest.approx(25.0)


def test_particle_over_the_open_top_is_free_and_outside_stays_outside():
    net = tank_net()
    x_old = np.array([[0.1, 0.19, 0.1], [-0.5, 0.1, 0.1]])
    v = np.array([[0.0, 5.0, 0.0], [0.0, -1.0, 0.0]])
    x = x_old + 0.1 * v
    assert net.apply(x_old.copy(), x, v) == 0
    assert x[0, 1] == pytest.approx(0.69)


def test_particle_started_inside_a_wall_is_pushed_out_the_near_side():
    net = tank_net()
    x = np.array([[0.1, -0.004, 0.1]])  # in the floor slab, near its top
    v = np.zeros((1, 3))
    net.apply(x.copy(), x, v)
    assert x[0, 1] == pytest.approx(0.001)


def test_random_fast_particles_never_leave_a_closed_tank():
    rng = np.random.default_rng(1)
    net = tank_net(restitution=0.1, open_top=False)
    x = rng.uniform(0.01, 0.19, (2000, 3))
    for _ in range(20):
        v = rng.normal(0.0, 2.0, (2000, 3))  # steps of up to several tank sizes
        x_old = x.copy()
        x += 0.5 * v
        net.apply(x_old, x, v)
        assert np.all((x >= 0.001 - 1e-12) & (x <= 0.199 + 1e-12))


def sliding_block(friction: float) -> float:
    """A 10 x 4 x 10 cm block of a viscous liquid (1 Pa s) sliding at 1 m/s along the floor of
    a 60 x 20 x 10 cm tank whose walls have the given friction; its mean speed after 0.1 s."""
    scene = tank_toml(
        (0.6, 0.2, 0.1),
        (0.1, 0.04, 0.1),
        (0.1, 0.02, 0.05),
        simulation={"particle_spacing": S},
        liquid={"viscosity": 1.0},
        tank={"friction": friction},
        spawn={"velocity": [1.0, 0.0, 0.0]},
    )
    sim = Simulation(loads_scene(scene))
    while sim.time < 0.1:
        sim.step(0.1 - sim.time)
    return float(sim.state["v"][:, 0].mean())


def test_wall_friction_slows_a_viscous_block_sliding_on_the_floor():
    free = sliding_block(0.0)
    sticky = sliding_block(1.0)
    assert free > 0.8  # free slip: internal viscosity alone barely slows a rigid slide
    assert sticky < free - 0.1


def test_wcsph_time_step_is_limited_by_the_speed_of_sound(tmp_path):
    scene = tank_toml(
        (0.1, 0.2, 0.1),
        (0.1, 0.1, 0.1),
        table=True,
        simulation={"solver": "wcsph", "particle_spacing": S, "duration": 0.05, "fps": 20},
    )
    sim = Simulation(loads_scene(scene))
    summary = sim.run(tmp_path / "run")
    limits = summary.time_step_limits
    assert max(limits, key=limits.get) == "sound"
    c = sim.params.sound_speed
    assert c == pytest.approx(10 * np.sqrt(2 * 9.81 * 0.1), rel=0.01)
    assert summary.mean_time_step <= 0.4 * 2 * S / c * 1.0001


def test_nan_stops_the_run_with_a_diagnosis(tmp_path, monkeypatch):
    sim = Simulation(loads_scene(f"""
[simulation]
particle_spacing = {S}
duration = 0.2
fps = 50
[[spawn]]
center = [0.0, 0.05, 0.0]
size = [0.05, 0.05, 0.05]
"""))  # fmt: skip
    real_step = sim.solver.step

    def poisoned(state, dt_max):
        info = real_step(state, dt_max)
        if sim.time > 0.05:
            state["v"][3] = np.nan
        return info

    monkeypatch.setattr(sim.solver, "step", poisoned)
    with pytest.raises(BlowUpError, match="non-finite") as err:
        sim.run(tmp_path / "run")
    assert err.value.time > 0.05
    from coffeesim.runfolder import open_cache

    cache = open_cache(tmp_path / "run")
    assert cache.info["status"] == "failed"
    assert len(cache) >= 3


def warnings_for(spawn: str, tank: str = "min = [0.0, 0.0, 0.0]\nmax = [0.2, 0.2, 0.2]") -> list:
    return Simulation(loads_scene(f"""
[simulation]
particle_spacing = {S}
[tank]
{tank}
[[spawn]]
{spawn}
""")).warnings  # fmt: skip


def test_warnings_for_a_block_in_the_walls_or_the_table_and_for_slow_viscosity():
    assert warnings_for("center = [0.1, 0.1, 0.1]\nsize = [0.1, 0.1, 0.1]") == []
    assert warnings_for("center = [0.1, 0.3, 0.1]\nsize = [0.1, 0.1, 0.1]") == []  # above, open
    assert warnings_for("center = [0.6, 0.1, 0.1]\nsize = [0.1, 0.1, 0.1]") == []  # beside
    (w,) = warnings_for("center = [0.0, 0.1, 0.1]\nsize = [0.1, 0.1, 0.1]")
    assert "#1 reaches into the tank walls" in w
    (w,) = warnings_for("center = [0.4, 0.0, 0.1]\nsize = [0.1, 0.1, 0.1]")
    assert "below the table top" in w
    slow = Simulation(loads_scene(f"""
[simulation]
particle_spacing = {S}
[liquid]
viscosity = 500.0
[[spawn]]
center = [0.0, 0.1, 0.0]
size = [0.05, 0.05, 0.05]
"""))  # fmt: skip
    assert any("viscosity limits the time step" in w for w in slow.warnings)


def test_estimate_before_running():
    sim = Simulation(loads_scene(f"""
[simulation]
particle_spacing = {S}
duration = 1.0
[[spawn]]
center = [0.0, 0.1, 0.0]
size = [0.1, 0.1, 0.1]
"""))  # fmt: skip
    est = sim.estimate()
    assert est.particles == len(sim.state) == 1000
    assert est.wall_particles == len(sim.boundary)
    assert est.memory_bytes > 1000 * 1000
    assert 200 <= est.steps <= 2000  # v ~ 1.4 m/s at 1 cm: dt ~ 1.4 ms
    assert "1,000 particles" in est.describe()


def test_runaway_density_stops_the_run_and_says_what_to_change(tmp_path):
    scene = loads_scene(
        tank_toml(
            (0.1, 0.3, 0.1),
            (0.1, 0.2, 0.1),
            table=True,
            simulation={
                "solver": "classic",
                "stiffness": 0.05,
                "particle_spacing": S,
                "duration": 1.0,
                "fps": 20,
            },
        )
    )
    with pytest.raises(BlowUpError, match="density error ran away") as err:
        Simulation(scene).run(tmp_path / "run")
    assert "larger [simulation] stiffness" in str(err.value)
    assert "compressed by" in str(err.value) and " m)" in str(err.value)


def test_wall_lists_are_the_same_when_only_points_in_reach_are_looked_up():
    """BoundaryParticles.neighbours looks up only the points within reach of a wall (a cell
    grid around the wall particles); the lists equal a lookup of every point, for points
    inside, next to and far outside a cup and a tank."""
    sim = Simulation(default_scene())  # a machine and a cup on the table
    boundary = sim.boundary
    rng = np.random.default_rng(3)
    lo, hi = boundary.positions.min(axis=0), boundary.positions.max(axis=0)
    span = hi - lo
    points = rng.uniform(lo - 0.3 * span, hi + 0.3 * span, size=(20000, 3))
    walls = boundary.positions[::7]
    points = np.concatenate([points, walls + rng.normal(0.0, boundary.h, walls.shape)])
    fast = boundary.neighbours(points)
    full = boundary.grid.query(points)
    assert np.array_equal(fast.offsets, full.offsets)
    assert np.array_equal(fast.indices, full.indices)
    assert 0 < np.count_nonzero(np.diff(full.offsets)) < len(points)
