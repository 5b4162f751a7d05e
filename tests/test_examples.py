"""Every example scene loads and runs (shortened to a few frames)."""

from __future__ import annotations

from pathlib import Path

import pytest

from coffeesim.runfolder import open_cache
from coffeesim.scene import load_scene
from coffeesim.sim.simulation import Simulation

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 2


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path):
    scene = load_scene(path)
    assert Simulation(scene, base_dir=path.parent).warnings == []
    fps = scene.simulation.fps
    short = scene.simulation.model_copy(update={"duration": 2.0 / fps})
    sim = Simulation(scene.model_copy(update={"simulation": short}), base_dir=path.parent)
    summary = sim.run(tmp_path / "run")
    assert summary.status == "finished" and summary.escaped == 0
    assert len(open_cache(tmp_path / "run")) == 3
