"""benchmarks/splishsplash_tank.py: our DFSPH beside SPlisHSPlasH's on issue 16's tank scenes.

SPlisHSPlasH is not a project dependency, so these tests run our side, the scene checks and
the lattice SPlisHSPlasH is given; the side-by-side run itself is a benchmark."""

import json

import numpy as np

from benchmark_scripts import load_benchmark
from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from scenes import small_still_tank

TANK = small_still_tank("dfsph", 0.008, duration=0.04)


def _bench():
    return load_benchmark("splishsplash_tank")


def test_splishsplashs_fluid_block_fills_our_lattice_particle_for_particle():
    """SPlisHSPlasH puts round((b - a) / (2 r)) - 1 particles per axis on a block [a, b], the
    first at a + 2 r: the block we give it must reproduce our lattice exactly."""
    sim = Simulation(loads_scene(TANK))
    x, s = sim.state["x"], sim.spacing
    start, end = _bench().fluid_block(x, s)
    axes = []
    for a, b in zip(start, end, strict=True):
        count = round((b - a) / s) - 1
        axes.append(a + s + s * np.arange(count))
    theirs = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    assert len(theirs) == len(x)
    ours = x[np.lexsort(x.T[::-1])]
    theirs = theirs[np.lexsort(theirs.T[::-1])]
    assert np.abs(ours - theirs).max() < 1e-12


def test_our_side_reports_speeds_climb_and_what_left_the_tank(capsys, write_scene):
    scene = write_scene(TANK, "tank.toml")
    bench = _bench()
    code = bench.main([str(scene), "--worker", "ours", "--interval", "0.02"])
    assert code == 0
    line = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("RESULT ")][-1]
    r = json.loads(line[len("RESULT ") :])
    assert r["particles"] == 216 and r["steps"] > 0
    assert [round(t, 3) for t, _, _ in r["rows"]] == [0.02, 0.04]
    assert all(top >= mean >= 0.0 for _, mean, top in r["rows"])
    assert 0.0 <= r["climbed"] <= 1.0 and r["outside"] == 0
    assert r["highest"] >= 0.044 and r["fastest"] >= r["rows"][-1][2]
    bench.print_table({"ours": r})
    out = capsys.readouterr().out
    assert "t = 0.04 s" in out and "climbed > 1 spacing" in out and "0 of 216" in out


def test_it_refuses_what_it_cannot_compare_with_one_line(tmp_path, capsys, write_scene):
    bench = _bench()
    assert bench.main([str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "none.toml" in err and "Traceback" not in err
    scene = write_scene(
        small_still_tank("wcsph", 0.008, surface_tension=None, duration=0.04), "cup.toml"
    )
    assert bench.main([str(scene)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "solver" in err and "surface_tension" in err
    tank = write_scene(TANK, "tank.toml")
    assert bench.main([str(tank), "--interval", "0"]) == 2
    assert "--interval" in capsys.readouterr().err
