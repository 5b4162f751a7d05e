"""``coffeesim render --engine cycles``: refused in one line (exit 2) without Blender's Python
module or with options it does not take; with it, a real Cycles still of a tiny run, made by
the command line in a child process (so Blender's bundled libraries stay out of the test
session), shows the liquid (its surface, or its particles) in its colour and in the camera's
place."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from blender_python import bpy_missing
from coffeesim.cli import main
from coffeesim.geometry.solids import SceneObject
from coffeesim.render import cycles
from coffeesim.runfolder import FrameWriter

SCENE = "[simulation]\nparticle_spacing = 0.004\nfps = 10\n"


def liquid_run(run_dir: Path, color) -> Path:
    """Two frames of a 5 × 5 × 5 block of liquid of linear colour ``color`` standing in a box
    cup of glazed ceramic on the table (y = 0), 4 mm spacing."""
    cup = trimesh.creation.box(extents=(0.06, 0.005, 0.06))
    cup.apply_translation((0.0, 0.0025, 0.0))
    w = FrameWriter(run_dir, SCENE, fps=10)
    w.write_objects(
        [SceneObject("cup", "box", "ceramic", np.asarray(cup.vertices), np.asarray(cup.faces))]
    )
    grid = np.stack(np.meshgrid(*[np.arange(5)] * 3, indexing="ij"), -1).reshape(-1, 3)
    n = len(grid)
    for k in range(2):
        w.write_frame(
            k / 10,
            {
                "positions": 0.004 * grid + [-0.008, 0.007, -0.008],
                "velocities": np.zeros((n, 3)),
                "densities": np.full(n, 1000.0),
                "colors": np.tile(color, (n, 1)),
                "ids": np.arange(n),
            },
        )
    w.finish("finished")
    return run_dir


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("coffeesim: error: "), err
    assert "Traceback" not in err
    return err


def test_missing_bpy_says_how_to_install_exit_2(tmp_path, capsys, monkeypatch):
    run = liquid_run(tmp_path / "run", (0.2, 0.1, 0.05))
    monkeypatch.setattr(cycles, "bpy_available", lambda: False)
    out = tmp_path / "still.png"
    assert main(["render", str(run), "--engine", "cycles", "--out", str(out), "--quiet"]) == 2
    err = one_line_error(capsys)
    assert 'pip install "coffeesim[blender]"' in err and "bpy" in err
    assert not out.exists()


BAD = {
    "temperature": (["--engine", "cycles", "--color", "temperature"], "own colours"),
    "no samples": (["--engine", "cycles", "--samples", "0"], "samples must be between 1"),
    "negative threads": (["--engine", "cycles", "--threads", "-1"], "threads must be between"),
    "samples for vtk": (["--samples", "8"], "are for --engine cycles"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_options_cycles_does_not_take_exit_2(case, tmp_path, capsys):
    run = liquid_run(tmp_path / "run", (0.2, 0.1, 0.05))
    argv, words = BAD[case]
    out = tmp_path / "still.png"
    assert main(["render", str(run), *argv, "--out", str(out), "--quiet"]) == 2
    assert words in one_line_error(capsys)
    assert not out.exists()


def test_absorption_transmits_the_colour_through_its_depth():
    for color in ((0.16, 0.05, 0.015), (0.9, 0.85, 0.7), (0.5, 0.5, 0.5)):
        rgb, density = cycles.absorption(color)
        sigma = density * (1.0 - np.asarray(rgb[:3]))  # Cycles' absorption coefficient, 1/m
        np.testing.assert_allclose(np.exp(-sigma * cycles.ABSORPTION_DEPTH), color, rtol=1e-9)
    # water, coffee and espresso clear; skimmed and whole milk milky; between, a smooth step
    water, coffee, espresso, skimmed, milk = 0.001, 0.01, 0.05, 0.5, 1.0
    got = cycles.milkiness([water, coffee, espresso, 0.175, skimmed, milk])
    np.testing.assert_allclose(got, [0.0, 0.0, 0.0, 0.5, 1.0, 1.0], atol=1e-12)


def test_scattering_follows_the_fractions():
    from coffeesim.runfolder import Frame
    from coffeesim.scene import loads_scene

    latte = loads_scene((Path(__file__).parents[1] / "examples" / "latte.toml").read_text())
    liquids = latte.liquids()
    assert [liq.name for liq in liquids] == ["espresso", "milk"]
    n = 3
    fractions = {
        "fraction_espresso": np.array([1.0, 0.5, 0.0]),
        "fraction_milk": np.array([0.0, 0.5, 1.0]),
    }
    frame = Frame(
        0, 0.0, np.zeros((n, 3)), np.zeros((n, 3)), np.ones(n), np.ones((n, 3)), np.arange(n),
        fractions,
    )  # fmt: skip
    np.testing.assert_allclose(cycles.particle_scattering(frame, liquids), [0.05, 0.525, 1.0])
    one = Frame(
        0, 0.0, np.zeros((n, 3)), np.zeros((n, 3)), np.ones(n), np.ones((n, 3)), np.arange(n)
    )
    np.testing.assert_allclose(cycles.particle_scattering(one, liquids[1:]), [1.0, 1.0, 1.0])


needs_bpy = pytest.mark.skipif(bpy_missing() is not None, reason=bpy_missing() or "")


def cycles_still(run: Path, out: Path, *extra: str) -> np.ndarray:
    import imageio.v2 as imageio

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    argv = [sys.executable, "-m", "coffeesim.cli", "render", str(run), "--engine", "cycles"]
    argv += ["--frames", "1", "--size", "96x54", "--samples", "4", "--threads", "1"]
    argv += ["--camera", "close-up", "--out", str(out), "--quiet", *extra]
    done = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "rendered frames 1-1 (1)" in done.stdout
    return np.asarray(imageio.imread(out))


@needs_bpy
@pytest.mark.parametrize("view", ["surface", "particles"])
def test_cycles_still_shows_the_liquid_in_its_colour(view, tmp_path):
    red_run = liquid_run(tmp_path / "red", (0.8, 0.05, 0.03))
    blue_run = liquid_run(tmp_path / "blue", (0.03, 0.1, 0.8))
    red = cycles_still(red_run, tmp_path / "red.png", "--view", view)
    blue = cycles_still(blue_run, tmp_path / "blue.png", "--view", view)
    assert red.shape == blue.shape == (54, 96, 3)
    # where the pictures differ is the liquid: red in one, blue in the other, in the middle of
    # the picture (the close-up looks at the cup's centre, the liquid stands on it), and
    # everywhere else (the cup, the world) the two agree
    diff = np.abs(red.astype(float) - blue.astype(float)).sum(axis=2)
    liquid = diff > 60
    assert liquid.sum() > 30
    r, b = red[liquid].astype(float).mean(axis=0), blue[liquid].astype(float).mean(axis=0)
    assert r[0] - r[2] > 40 and b[2] - b[0] > 40, (r, b)
    rows, cols = np.nonzero(liquid)
    assert 54 / 4 < rows.mean() < 3 * 54 / 4 and 96 / 4 < cols.mean() < 3 * 96 / 4
    assert diff[~liquid].mean() < 10


def test_a_failed_cycles_render_is_a_render_error():
    """bpy reports a failed render as a RuntimeError: it becomes one line, not a traceback."""
    from types import SimpleNamespace

    from coffeesim.render import RenderError

    def render(write_still):
        raise RuntimeError("Error: Cannot write a single file with an animation format\n")

    scene = cycles.CyclesScene.__new__(cycles.CyclesScene)
    scene.scene = SimpleNamespace(render=SimpleNamespace(filepath=""))
    scene.bpy = SimpleNamespace(ops=SimpleNamespace(render=SimpleNamespace(render=render)))
    with pytest.raises(RenderError, match=r"^Cycles could not render the picture: Error: Cannot"):
        scene.picture()


def test_bpy_that_cannot_load_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    run = liquid_run(tmp_path / "run", (0.2, 0.1, 0.05))
    monkeypatch.setattr(cycles, "bpy_available", lambda: True)
    monkeypatch.setitem(sys.modules, "bpy", None)  # import bpy now raises ImportError
    out = tmp_path / "still.png"
    assert main(["render", str(run), "--engine", "cycles", "--out", str(out), "--quiet"]) == 2
    err = one_line_error(capsys)
    assert "bpy) is installed but cannot load" in err and "system-deps.sh" in err
    assert not out.exists()
