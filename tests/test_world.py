"""The coffee world in a simulation: cups, machines and user models as walls, pours from the
spouts, and the errors for models that cannot be used."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from coffeesim.cli import main
from coffeesim.geometry.cups import builtin_cup
from coffeesim.geometry.machines import builtin_machine
from coffeesim.geometry.meshes import place
from coffeesim.runfolder import open_cache
from coffeesim.scene import default_scene, loads_scene
from coffeesim.sim.simulation import Simulation, SimulationError
from coffeesim.sim.world import build_world, default_cup_position
from scenes import SOLVERS, half_full_espresso_cup

SPACING = 0.003


def in_cup(x: np.ndarray, cup_mesh: trimesh.Trimesh, in_flight: bool = False) -> np.ndarray:
    """Particles inside the cup's outline above its base and below its rim; in_flight: or
    anywhere above the cup, within its rim (a splash on its way back)."""
    lo, hi = cup_mesh.bounds
    centre = 0.5 * (lo + hi)
    r = np.hypot(x[:, 0] - centre[0], x[:, 2] - centre[2])
    top = np.inf if in_flight else hi[1]
    return (r < 0.5 * (hi[0] - lo[0])) & (x[:, 1] > lo[1]) & (x[:, 1] < top)


def test_default_world_puts_the_cup_under_the_spouts():
    sim = Simulation(default_scene())
    cup, machine = sim.world.cup, sim.world.machine
    assert cup.model == "espresso-cup" and machine.model == "espresso"
    platform = builtin_machine("espresso").cup_position
    assert cup.mesh.bounds[0][1] == pytest.approx(platform[1])
    assert len(sim.emitters) == 2  # both spouts share the pour
    assert sum(e.flow_rate for e in sim.emitters) == pytest.approx(2e-6)
    for e in sim.emitters:
        assert in_cup(e.position[None] * [1, 0, 1] + [0, 0.06, 0], cup.mesh)[0]
    names = [w.name for w in sim.walls]
    assert names == ["table", "cup", "machine"]
    assert sim.warnings == []


def test_pour_into_a_cup_lands_in_it_and_matches_the_flow_rate(tmp_path):
    """A stream from a nozzle above a mug lands in it (99 % or more; splashes fly up within
    its rim), never a particle inside its wall, and the poured volume is flow_rate x time
    within 2 %."""
    scene = loads_scene(
        f"""
        [simulation]
        particle_spacing = {SPACING}
        duration = 0.8
        fps = 10
        [cup]
        model = "mug"
        position = [0.0, 0.0, 0.0]
        [[pour]]
        position = [0.0, 0.12, 0.0]
        diameter = 0.008
        flow_rate = 2.0e-5
        start = 0.0
        stop = 0.4
        """
    )
    sim = Simulation(scene)
    summary = sim.run(tmp_path / "run")
    assert summary.status == "finished"
    assert summary.emitted_volume == pytest.approx(2e-5 * 0.4, rel=0.02)
    assert summary.emitted * SPACING**3 == pytest.approx(summary.emitted_volume)
    run = open_cache(tmp_path / "run")
    last = run[-1]
    assert len(last.positions) == summary.emitted
    assert summary.escaped == 0 and summary.inside_solid == 0
    for frame in run:
        assert not sim.world.cup.mesh.contains(frame.positions).any()
    # A 1.5 m/s jet into the pool throws up a droplet now and then (as a real one does): at
    # this resolution one particle in a few hundred may fly over the rim.
    inside = in_cup(last.positions.astype(np.float64), sim.world.cup.mesh, in_flight=True)
    assert inside.mean() >= 0.99, f"{(~inside).sum()} particles outside the mug"


def test_user_obj_cup_from_the_assets_folder(tmp_path):
    assets = tmp_path / "models"
    assets.mkdir()
    outer = trimesh.creation.cylinder(radius=0.04, height=0.08, sections=48)
    inner = trimesh.creation.cylinder(radius=0.035, height=0.08, sections=48)
    inner.apply_translation([0, 0, 0.005])  # along the cylinders' axis: a 5 mm bottom
    cup = outer.difference(inner, engine="manifold")
    cup.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    cup.apply_translation([0, -cup.bounds[0][1], 0])
    cup.apply_scale(1000.0)  # written in millimetres, as many modelling tools do
    cup.export(assets / "tumbler.obj")
    text = '[cup]\nmodel = "tumbler"\nscale = {scale}\n[simulation]\nparticle_spacing = 0.003\n'
    sim = Simulation(loads_scene(text.format(scale=0.001)), base_dir=tmp_path)
    assert sim.world.cup.closed
    assert sim.world.cup.capacity_ml == pytest.approx(np.pi * 0.035**2 * 0.075 * 1e6, rel=0.05)
    assert [w.name for w in sim.walls] == ["table", "cup"]
    with pytest.raises(SimulationError, match=r"\[cup\] model: .*tumbler\.obj.*scale"):
        Simulation(loads_scene(text.format(scale=1.0)), base_dir=tmp_path)


@pytest.mark.parametrize(
    ("model", "content", "expected"),
    [
        ("missing.obj", None, "missing.obj"),
        ("garbage.obj", b"this is not a mesh\n", "garbage.obj"),
        ("empty.stl", b"", "empty.stl"),
        ("nothing", None, "nothing"),
    ],
)
def test_bad_model_files_are_one_line_errors(tmp_path, capsys, model, content, expected):
    if content is not None:
        (tmp_path / model).write_bytes(content)
    scene = tmp_path / "scene.toml"
    scene.write_text(f'[cup]\nmodel = "{model}"\n[simulation]\nduration = 0.1\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert "[cup] model" in err and expected in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[[pour]]\nflow_rate = 1e-6\n", "position"),  # no machine, no nozzle
        ('[machine]\nmodel = "espresso"\n[[pour]]\nspout = 3\n', "spout"),
        ('[machine]\nmodel = "none"\n[[pour]]\n', "position"),
    ],
)
def test_pours_that_have_no_nozzle(text, key):
    with pytest.raises(SimulationError, match=rf"\[\[pour\]\] #1 {key}"):
        Simulation(loads_scene(text))


def test_cup_outside_the_tank_is_a_warning():
    text = """
    [simulation]
    particle_spacing = 0.004
    [tank]
    min = [-0.03, 0.0, -0.03]
    max = [0.03, 0.1, 0.03]
    [cup]
    model = "mug"
    position = [0.0, 0.0, 0.0]
    """
    sim = Simulation(loads_scene(text))
    assert any("not inside the tank" in w for w in sim.warnings)


@pytest.mark.parametrize("machine", ["espresso", "drip", "none"])
def test_an_unplaced_cup_stands_at_the_default_cup_position(machine):
    """On the built-in machine's tray or plate, moved with the machine; at the origin with no
    machine."""
    scene = loads_scene(
        f'[machine]\nmodel = "{machine}"\nposition = [0.1, 0.0, 0.0]\n[cup]\nmodel = "mug"\n'
    )
    position = default_cup_position(scene)
    if machine == "none":
        assert position == (0.0, 0.0, 0.0)
    else:
        x, y, z = builtin_machine(machine).cup_position
        assert position == pytest.approx((x + 0.1, y, z))
    mug = place(builtin_cup("mug").mesh, 1.0, (0.0, 0.0, 0.0), position)
    np.testing.assert_array_equal(build_world(scene).cup.mesh.vertices, mug.vertices)


def test_builtin_cups_fit_their_machines():
    for machine, cup in (("espresso", "espresso-cup"), ("drip", "mug")):
        m = builtin_machine(machine)
        rim = m.cup_position[1] + builtin_cup(cup).rim_height
        assert all(n.position[1] > rim + 0.01 for n in m.nozzles)


@pytest.mark.slow
@pytest.mark.parametrize("solver", SOLVERS)
def test_cup_half_full_keeps_its_liquid(solver, tmp_path):
    """An espresso cup filled to half its capacity keeps all of it: after settling no particle
    is outside the cup or inside its wall."""
    s = SPACING
    text = half_full_espresso_cup(s, 0.5, solver=solver)
    sim = Simulation(loads_scene(text))
    assert sim.warnings == []
    n = len(sim.state)
    assert n * s**3 == pytest.approx(0.5 * sim.world.cup.capacity_ml * 1e-6, rel=0.02)
    summary = sim.run(tmp_path / "run")
    assert summary.status == "finished"
    assert summary.escaped == 0 and summary.inside_solid == 0
    x = open_cache(tmp_path / "run")[-1].positions.astype(np.float64)
    assert len(x) == n
    assert in_cup(x, sim.world.cup.mesh).all()
    assert not sim.world.cup.mesh.contains(x).any()


def test_a_tilted_builtin_cup_holds_less():
    from coffeesim.sim.world import build_world

    scene = default_scene()

    def capacity(rotation):
        cup = scene.cup.model_copy(update={"model": "cup", "rotation": rotation})
        return build_world(scene.model_copy(update={"cup": cup})).cup.capacity_ml

    upright, tilted = capacity((0.0, 0.0, 0.0)), capacity((20.0, 0.0, 0.0))
    assert upright == pytest.approx(182.8, abs=0.1)
    assert 0.5 * upright < tilted < 0.95 * upright
    # A turn about the vertical axis changes nothing (to the voxel flood's accuracy).
    assert capacity((0.0, 45.0, 0.0)) == pytest.approx(upright, rel=0.02)
