"""benchmarks/still_start.py: the pressure operator's modes on a lattice, one converged step."""

import pytest

from benchmark_scripts import load_benchmark
from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from scenes import small_still_tank


def _benchmark():
    return load_benchmark("still_start")


def test_a_hydrostatic_pressure_holds_the_lattice_up_with_g_and_compresses_nothing():
    """Deep inside a lattice the SPH pressure force of p = rho0 g depth is uniform, equal to g
    within 2.5 % (the cubic spline's lattice sum at h = 2 spacings gives 10.01 m/s^2), and the
    uniform push changes no density (below 1e-12 of rho0 in a 1 ms step)."""
    sim = Simulation(loads_scene(small_still_tank("dfsph", 0.004)))
    a_y, spread, drho = _benchmark().blind_modes(sim, 1e-3)["hydrostatic rho0 g depth"]
    assert a_y == pytest.approx(9.81, rel=0.025)
    assert spread < 1e-6 * 9.81
    assert drho < 1e-12


def test_the_benchmark_prints_both_measurements(capsys, write_scene):
    scene = write_scene(small_still_tank("dfsph", 0.004), "tank.toml")
    assert _benchmark().main([str(scene), "--tolerance", "1e-5", "--max-iterations", "200"]) == 0
    out = capsys.readouterr().out
    assert "blind modes" in out and "sign flipped per layer" in out
    assert "One converged step from rest" in out and "deep interior" in out
    assert "odd-even" in out


def test_the_benchmark_refuses_a_missing_scene_and_other_solvers(tmp_path, capsys, write_scene):
    bench = _benchmark()
    assert bench.main([str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "none.toml" in err and "Traceback" not in err
    scene = write_scene(small_still_tank("wcsph", 0.004), "wcsph.toml")
    assert bench.main([str(scene)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "solver" in err and len(err.strip().splitlines()) == 1
