"""Resume: a stopped or killed run continues from its last complete frame and gives frames
byte-identical to an uninterrupted run; a kill -9 at any moment leaves only loadable frames."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from coffeesim.cli import main
from coffeesim.runfolder import OutputError, open_cache
from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from scenes import SOLVERS, frame_bytes, scene_toml, tank_toml


def seeded_tank(solver: str, duration: float, spacing: float = 0.02) -> str:
    """A 10 x 16 x 10 cm block of water, randomly placed (seed 3) at spacing (m), standing in
    the corner of a 30 x 20 x 10 cm tank, run for duration (s) at 20 frames per second."""
    return tank_toml(
        (0.3, 0.2, 0.1),
        (0.1, 0.16, 0.1),
        simulation={
            "solver": solver,
            "particle_spacing": spacing,
            "duration": duration,
            "fps": 20,
            "seed": 3,
        },
        spawn={"distribution": "random"},
    )


@pytest.mark.parametrize("solver", SOLVERS)
def test_resume_equals_uninterrupted(solver, tmp_path):
    scene = loads_scene(seeded_tank(solver, 0.5))
    Simulation(scene).run(tmp_path / "whole")

    stopped = Simulation(scene)
    summary = stopped.run(tmp_path / "parts", cancel=lambda: stopped.time > 0.2)
    assert summary.status == "cancelled"
    done = len(open_cache(tmp_path / "parts"))
    assert 3 <= done < 11

    summary = Simulation(scene).run(tmp_path / "parts", resume=True)
    assert summary.status == "finished"
    assert summary.resumed_from_frame == done
    assert frame_bytes(tmp_path / "parts") == frame_bytes(tmp_path / "whole")
    assert open_cache(tmp_path / "parts").info["status"] == "finished"


def test_checkpoint_is_exact_and_frames_stay_small_enough(tmp_path):
    scene = loads_scene(seeded_tank("dfsph", 0.1))
    sim = Simulation(scene)
    sim.run(tmp_path / "run")
    cache = open_cache(tmp_path / "run")
    state = cache.state(-1)
    assert state["p_x"].dtype == np.float64
    order = np.argsort(state["p_id"])
    assert np.array_equal(cache[-1].positions, state["p_x"][order].astype(np.float32))
    assert float(state["sim_time"]) == pytest.approx(0.1)
    assert "p_kappa" in state  # the warm start travels too
    assert not any(name.startswith("state__") for name in cache[-1].extra)


def test_resume_after_frames_were_lost_and_of_a_finished_run(tmp_path):
    scene = loads_scene(seeded_tank("dfsph", 0.3))
    Simulation(scene).run(tmp_path / "whole")
    Simulation(scene).run(tmp_path / "cut")
    for p in sorted((tmp_path / "cut" / "frames").glob("*.npz"))[4:]:
        p.unlink()
    (tmp_path / "cut" / "frames" / ".000004.npz.x.tmp").write_bytes(b"partial")
    Simulation(scene).run(tmp_path / "cut", resume=True)
    assert frame_bytes(tmp_path / "cut") == frame_bytes(tmp_path / "whole")
    assert not list((tmp_path / "cut" / "frames").glob(".*"))
    summary = Simulation(scene).run(tmp_path / "cut", resume=True)  # nothing left to do
    assert summary.status == "finished"
    assert frame_bytes(tmp_path / "cut") == frame_bytes(tmp_path / "whole")


def test_resume_refuses_a_different_scene(tmp_path):
    Simulation(loads_scene(seeded_tank("dfsph", 0.1))).run(tmp_path / "run")
    other = loads_scene(seeded_tank("dfsph", 0.2))
    with pytest.raises(OutputError, match="different scene"):
        Simulation(other).run(tmp_path / "run", resume=True)


def test_cli_resume_errors(tmp_path, capsys, write_scene):
    assert main(["run", "--resume", str(tmp_path / "nothing"), "--quiet"]) == 2
    assert "scene.toml" in capsys.readouterr().err
    scene = write_scene(seeded_tank("dfsph", 0.1), "s.toml")
    assert main(["run", str(scene), "--resume", str(tmp_path / "x"), "--quiet"]) == 2
    assert "--resume takes the run folder alone" in capsys.readouterr().err


def test_kill_9_leaves_loadable_frames_and_resume_completes_identically(tmp_path, write_scene):
    """SIGKILL at several moments of a run (seeded, so reproducible): every frame on disk loads,
    and resuming with the CLI gives the uninterrupted run's frames byte for byte."""
    text = seeded_tank("dfsph", 1.0, spacing=0.01)
    scene_file = write_scene(text)
    Simulation(loads_scene(text)).run(tmp_path / "whole")
    whole = frame_bytes(tmp_path / "whole")

    rng = np.random.default_rng(0)
    run_dir = tmp_path / "killed"
    frames_dir = run_dir / "frames"
    cmd = [sys.executable, "-m", "coffeesim.cli", "run", "--quiet"]
    args = [str(scene_file), "--out", str(run_dir)]
    for _ in range(4):
        before = len(list(frames_dir.glob("*.npz"))) if frames_dir.exists() else 0
        proc = subprocess.Popen(cmd + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None:
            if frames_dir.exists() and len(list(frames_dir.glob("*.npz"))) > before + 1:
                break
            time.sleep(0.02)
        time.sleep(float(rng.uniform(0.0, 0.3)))  # somewhere between two frame writes
        assert proc.poll() is None, "the run ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        for frame in open_cache(run_dir):  # every frame on disk is complete
            assert frame.count > 0 and np.isfinite(frame.positions).all()
        args = ["--resume", str(run_dir)]
    assert len(open_cache(run_dir)) < len(whole)
    assert main(["run", "--resume", str(run_dir), "--quiet"]) == 0
    assert frame_bytes(run_dir) == whole


def test_resume_from_a_frame_without_a_complete_checkpoint_is_a_clear_error(tmp_path):
    import zipfile

    scene = loads_scene(seeded_tank("dfsph", 0.1))
    Simulation(scene).run(tmp_path / "run")
    last = sorted((tmp_path / "run" / "frames").glob("*.npz"))[-1]
    with zipfile.ZipFile(last) as zf:
        kept = {n: zf.read(n) for n in zf.namelist() if n != "state__sim_time.npy"}
    with zipfile.ZipFile(last, "w") as zf:
        for name, data in kept.items():
            zf.writestr(name, data)
    with pytest.raises(OutputError, match="incomplete checkpoint"):
        Simulation(scene).run(tmp_path / "run", resume=True)


POUR_SCENE = scene_toml(
    simulation={"particle_spacing": 0.004, "duration": 0.4, "fps": 20},
    cup={"model": "mug", "position": [0.0, 0.0, 0.0]},
    pour=[{"position": [0.0, 0.13, 0.0], "diameter": 0.01, "flow_rate": 2.0e-5, "start": 0.05}],
)


def test_resume_with_a_pour_equals_uninterrupted(tmp_path):
    """A pour emits from the time alone and its newest particles are held on their exit path
    by state that the checkpoint carries: a resumed pour gives byte-identical frames."""
    scene = loads_scene(POUR_SCENE)
    whole = Simulation(scene).run(tmp_path / "whole")
    assert whole.emitted > 0
    stopped = Simulation(scene)
    stopped.run(tmp_path / "parts", cancel=lambda: stopped.time > 0.17)
    summary = Simulation(scene).run(tmp_path / "parts", resume=True)
    assert summary.status == "finished" and summary.resumed_from_frame > 2
    assert summary.emitted == whole.emitted
    assert frame_bytes(tmp_path / "parts") == frame_bytes(tmp_path / "whole")
