"""Physics invariants of the solvers, with stated tolerances.

- A lattice at rest has the rest density within 1 %, next to walls and in corners too.
- A still tank (DFSPH) settles to the hydrostatic pressure p = rho0 g depth within 5 % and
  keeps its free surface at the height its volume implies within 2 %.
- Every solver conserves the particle count and lets no particle through a wall.
- The same scene and seed give byte-identical frames.
- Each solver's dam-break surge front follows Martin & Moyce (1952) (README for the figures).
"""

from __future__ import annotations

import numpy as np
import pytest

from coffeesim.runfolder import open_cache
from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from scenes import SOLVERS, tank_toml

G = 9.81


def tank_scene(solver="dfsph", spacing=0.01, tank=(0.1, 0.3, 0.1), block=(0.1, 0.2, 0.1),
               open_top=True, distribution="uniform", **simulation):  # fmt: skip
    """Water at spacing (m) in a tank from the origin to tank (m), a block of size block (m)
    standing in its corner at the origin; further [simulation] keys (duration in s, fps,
    seed) as keywords."""
    return loads_scene(
        tank_toml(
            tank,
            block,
            simulation={"solver": solver, "particle_spacing": spacing, **simulation},
            liquid={"preset": "water"},
            tank={"open_top": open_top},
            spawn={"distribution": distribution},
        )
    )


@pytest.mark.parametrize("solver", SOLVERS)
def test_lattice_at_rest_has_rest_density_next_to_walls(solver):
    """A closed tank filled with a lattice: particles at faces and edges are at rho0 within 1 %.

    Corners, where three walls meet, too for the cubic spline (dfsph, wcsph); the wider
    poly6 kernel of the classic solver overshoots there by 2.2 %, allowed up to 2.5 %.
    """
    sim = Simulation(
        tank_scene(solver, tank=(0.1, 0.1, 0.1), block=(0.1, 0.1, 0.1), open_top=False)
    )
    rho = sim.solver.compute_density(sim.state)
    rho0 = sim.liquid.density
    assert len(sim.state) == 1000
    x = sim.state["x"]
    walls_near = ((x < 0.01) | (x > 0.09)).sum(axis=1)
    error = np.abs(rho / rho0 - 1.0)
    assert error[walls_near <= 2].max() < 0.01
    assert error[walls_near == 3].max() < (0.01 if solver != "classic" else 0.025)


def test_lattice_density_is_exact_in_the_interior():
    sim = Simulation(tank_scene("dfsph", tank=(0.1, 0.1, 0.1), block=(0.1, 0.1, 0.1),
                                open_top=False))  # fmt: skip
    rho = sim.solver.compute_density(sim.state)
    x = sim.state["x"]
    interior = np.all((x > 0.025) & (x < 0.075), axis=1)
    assert interior.sum() > 0
    assert rho[interior] == pytest.approx(sim.liquid.density, rel=1e-9)


@pytest.fixture(scope="module")
def settled_tank():
    """DFSPH still tank, 0.3 x 0.2 x 0.3 m of water at 1 cm spacing, settled for 1 s; then
    the pressure kappa * rho is averaged over 10 regular steps."""
    sim = Simulation(tank_scene("dfsph", tank=(0.3, 0.3, 0.3), block=(0.3, 0.2, 0.3)))
    while sim.time < 1.0:
        sim.step()
    pressure = np.zeros(len(sim.state))
    ids = np.sort(sim.state["id"])
    for _ in range(10):
        sim.step()
        order = np.argsort(sim.state["id"])
        pressure += (sim.state["kappa"] * sim.state["density"])[order]
    order = np.argsort(sim.state["id"])
    assert np.array_equal(sim.state["id"][order], ids)
    return sim, sim.state["x"][order], pressure / 10


def test_still_tank_is_hydrostatic(settled_tank):
    sim, x, p = settled_tank
    s = sim.spacing
    rho0 = sim.liquid.density
    surface = (sim.state["mass"].sum() / rho0) / (0.3 * 0.3)
    depth = surface - x[:, 1]
    # Away from the side walls, binned in depth (2 spacings), from 2 spacings below the surface
    # down to 2 spacings above the floor.
    inner = np.all((x[:, [0, 2]] > 2 * s) & (x[:, [0, 2]] < 0.3 - 2 * s), axis=1)
    for d in np.arange(3 * s, surface - 2 * s, 2 * s):
        sel = inner & (np.abs(depth - d) < s)
        expected = rho0 * G * depth[sel].mean()
        assert p[sel].mean() == pytest.approx(expected, rel=0.05), f"depth {d:.3f} m"


def test_still_tank_keeps_its_volume(settled_tank):
    """Free surface (top layer + half a spacing) at the height volume / area within 2 %."""
    sim, x, _ = settled_tank
    s = sim.spacing
    implied = (sim.state["mass"].sum() / sim.liquid.density) / (0.3 * 0.3)
    inner = np.all((x[:, [0, 2]] > 2 * s) & (x[:, [0, 2]] < 0.3 - 2 * s), axis=1)
    top = x[inner, 1] > x[inner, 1].max() - 0.5 * s
    surface = x[inner, 1][top].mean() + 0.5 * s
    assert surface == pytest.approx(implied, rel=0.02)
    rho = sim.solver.compute_density(sim.state)
    assert np.mean(np.maximum(rho - sim.liquid.density, 0)) / sim.liquid.density < 0.002


@pytest.mark.parametrize("solver", SOLVERS)
def test_dam_break_conserves_particles_and_never_leaks(solver, tmp_path):
    """A dam break sloshing in a closed-lid tank for 0.6 s: count conserved, all inside."""
    scene = tank_scene(solver, spacing=0.01, tank=(0.4, 0.25, 0.1), block=(0.1, 0.2, 0.1),
                       open_top=False, duration=0.6, fps=10)  # fmt: skip
    sim = Simulation(scene)
    n = len(sim.state)
    summary = sim.run(tmp_path / "run")
    assert summary.status == "finished"
    assert summary.escaped == 0
    cache = open_cache(tmp_path / "run")
    assert len(cache) == 7
    for frame in cache:
        assert frame.count == n
        assert np.array_equal(frame.ids, np.arange(n))
        assert np.isfinite(frame.positions).all()
        lo = np.zeros(3)
        hi = np.array([0.4, 0.25, 0.1])
        assert (frame.positions >= lo).all() and (frame.positions <= hi).all()


def test_same_seed_gives_byte_identical_frames(tmp_path):
    scene = tank_scene(
        "dfsph", spacing=0.01, tank=(0.2, 0.2, 0.1), block=(0.1, 0.1, 0.1),
        distribution="random", duration=0.1, fps=20, seed=7,
    )  # fmt: skip
    for name in ("a", "b"):
        Simulation(scene).run(tmp_path / name)
    files_a = sorted((tmp_path / "a" / "frames").glob("*.npz"))
    files_b = sorted((tmp_path / "b" / "frames").glob("*.npz"))
    assert len(files_a) == 3
    for fa, fb in zip(files_a, files_b, strict=True):
        assert fa.read_bytes() == fb.read_bytes()
    other = scene.model_copy(update={"simulation": scene.simulation.model_copy(update={"seed": 8})})
    Simulation(other).run(tmp_path / "c")
    assert (tmp_path / "c" / "frames" / "000000.npz").read_bytes() != files_a[0].read_bytes()


# Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312-324, column of width a and height 2a
# (n^2 = 2, a = 2.25 in): surge front Z = x/a at T = t sqrt(2 g / a), as tabulated in the
# SPH literature (e.g. Koshizuka & Oka 1996, Nucl. Sci. Eng. 123, 421).
MARTIN_MOYCE_T = np.array([0.0, 0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65])
MARTIN_MOYCE_Z = np.array([1.0, 1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22])


def surge_front(positions: np.ndarray, spacing: float) -> float:
    """x [m] of the surge front: the farthest particle with liquid behind it (a lone droplet
    ahead of the front does not count), plus half a spacing."""
    x = np.sort(positions[:, 0])
    gaps = np.diff(x) > 2 * spacing
    end = np.argmax(gaps) if gaps.any() else len(x) - 1
    return x[end] + 0.5 * spacing


def dam_break_front(solver: str, spacing: float, a: float = 0.1, duration: float = 0.25):
    scene = tank_scene(solver, spacing=spacing, tank=(5 * a, 2.5 * a, 0.05), block=(a, 2 * a, 0.05),
                       duration=duration, fps=100)  # fmt: skip
    sim = Simulation(scene)
    frame_dt = 0.01
    ts, zs = [], []
    for k in range(1, round(duration / frame_dt) + 1):
        while sim.time < k * frame_dt - 1e-12:
            sim.step(k * frame_dt - sim.time)
        ts.append(sim.time * np.sqrt(2 * G / a))
        zs.append(surge_front(sim.state["x"], spacing) / a)
    return np.array(ts), np.array(zs)


@pytest.mark.slow
@pytest.mark.parametrize("solver", SOLVERS)
def test_dam_break_front_follows_martin_moyce(solver):
    """Front position against the measurements over T = 0.8 .. 2.2, at 10 particles across
    the column: at most 30 % ahead and 20 % behind. SPH codes run ahead of the experiment,
    whose gate took time to lift: dfsph (almost inviscid here) runs 14-26 % ahead, wcsph
    5-13 % and classic 2-8 %, slowed a little by their artificial viscosity. README has the
    table."""
    t, z = dam_break_front(solver, spacing=0.01)
    sel = (MARTIN_MOYCE_T >= 0.8) & (MARTIN_MOYCE_T <= 2.2)
    ratio = np.interp(MARTIN_MOYCE_T[sel], t, z) / MARTIN_MOYCE_Z[sel]
    assert (ratio < 1.30).all() and (ratio > 0.80).all(), ratio


def test_pure_python_matches_compiled(tmp_path, write_scene):
    """The same tiny run with NUMBA_DISABLE_JIT=1 (plain Python loops) and compiled agrees."""
    import os
    import subprocess
    import sys

    text = tank_toml(
        (0.16, 0.16, 0.08),
        (0.08, 0.08, 0.08),
        simulation={"particle_spacing": 0.04, "duration": 0.04, "fps": 25},
        spawn={"distribution": "random"},
    )
    scene_file = write_scene(text, "tiny.toml")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run(
        [sys.executable, "-m", "coffeesim.cli", "run", str(scene_file), "--quiet",
         "--out", str(tmp_path / "python")],
        check=True, env=env, capture_output=True, timeout=300,
    )  # fmt: skip
    Simulation(loads_scene(text)).run(tmp_path / "compiled")
    a = open_cache(tmp_path / "python")
    b = open_cache(tmp_path / "compiled")
    assert len(a) == len(b) == 2
    for fa, fb in zip(a, b, strict=True):
        assert np.allclose(fa.positions, fb.positions, rtol=0, atol=1e-6)
        assert np.allclose(fa.velocities, fb.velocities, rtol=0, atol=1e-5)


@pytest.mark.slow
def test_surface_tension_does_not_pump_energy_into_a_settling_liquid():
    """An espresso block (4 mm spacing, random start) spreading in an 8 cm box calms down:
    mean speed 0.16 m/s at 0.25 s, 0.08 m/s at 1 s. Before spray was left out of the
    colour-field force it rose to 0.48 m/s instead."""
    from pathlib import Path

    from coffeesim.scene import load_scene

    sim = Simulation(load_scene(Path(__file__).parents[1] / "examples" / "still_espresso.toml"))
    speeds = {}
    for t in (0.25, 1.0):
        while sim.time < t - 1e-12:
            sim.step(t - sim.time)
        speeds[t] = float(np.linalg.norm(sim.state["v"], axis=1).mean())
    assert speeds[1.0] < 0.15
    assert speeds[1.0] < speeds[0.25]
