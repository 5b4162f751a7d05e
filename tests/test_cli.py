"""The command line: a run writes frames and a summary; bad input is one clear line, exit 2,
no traceback, and an earlier run's frames stay untouched; Ctrl-C keeps the frames."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from coffeesim.cli import frame_range, main
from coffeesim.runfolder import open_cache
from scenes import tank_toml


def tiny(duration: float, **simulation) -> str:
    """A 10 cm cube of water at 2 cm spacing (125 particles) standing in the corner of a
    20 x 20 x 10 cm tank, run for duration (s) at 10 frames per second; further [simulation]
    keys as keywords."""
    return tank_toml(
        (0.2, 0.2, 0.1),
        (0.1, 0.1, 0.1),
        simulation={"particle_spacing": 0.02, "duration": duration, "fps": 10, **simulation},
    )


def test_run_writes_frames_and_prints_summary(tmp_path, capsys, write_scene):
    scene = write_scene(tiny(0.2))
    assert main(["run", str(scene), "--out", str(tmp_path / "run"), "--quiet"]) == 0
    out = capsys.readouterr().out
    for word in ("particles", "steps", "wall time", "density error", "finished"):
        assert word in out
    cache = open_cache(tmp_path / "run")
    assert len(cache) == 3
    assert cache.info["status"] == "finished"
    assert "particle_spacing = 0.02" in (tmp_path / "run" / "scene.toml").read_text()
    # It ends with a preview video of the whole run, one picture per frame.
    import imageio.v3 as iio

    preview = tmp_path / "run" / "preview.mp4"
    assert f"preview       {preview}" in out
    assert len(list(iio.imiter(preview, plugin="FFMPEG"))) == 3
    assert tuple(iio.immeta(preview, plugin="FFMPEG")["size"]) == (640, 360)


def test_run_without_preview(tmp_path, capsys, write_scene):
    scene = write_scene(tiny(0.1))
    run = tmp_path / "run"
    assert main(["run", str(scene), "--out", str(run), "--quiet", "--no-preview"]) == 0
    assert "preview.mp4" not in capsys.readouterr().out
    assert not (run / "preview.mp4").exists()


BAD = {
    "wrong type": ("[simulation]\nparticle_spacing = 'big'\n", "particle_spacing"),
    "zero spacing": ("[simulation]\nparticle_spacing = 0.0\n", "particle_spacing"),
    "negative spacing": ("[simulation]\nparticle_spacing = -0.1\n", "particle_spacing"),
    "unknown solver": ("[simulation]\nsolver = 'magic'\n", "solver"),
    "unknown preset": ("[liquid]\npreset = 'beer'\n", "preset"),
    "unknown roast": ("[liquid]\nroast = 'burnt'\n", "roast"),
    "unknown shape": ("[[spawn]]\nshape = 'sphere'\ncenter = [0, 0.1, 0]\n", "shape"),
    "syntax error": ("[simulation\nduration = 1\n", "bad.toml:1: TOML syntax error"),
    "too many particles": (
        "[simulation]\nparticle_spacing = 0.0001\n[[spawn]]\ncenter = [0, 0.5, 0]\n"
        "size = [1.0, 1.0, 1.0]\n",
        "particle_spacing",
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_scene_is_one_line_exit_2_and_keeps_earlier_frames(case, tmp_path, capsys, write_scene):
    good = write_scene(tiny(0.1), "good.toml")
    run_dir = tmp_path / "run"
    assert main(["run", str(good), "--out", str(run_dir), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in (run_dir / "frames").iterdir()}
    capsys.readouterr()

    text, key = BAD[case]
    bad = write_scene(text, "bad.toml")
    assert main(["run", str(bad), "--out", str(run_dir), "--force", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("coffeesim: error:")
    assert key in err
    assert "bad.toml" in err
    assert "Traceback" not in err
    after = {p.name: p.read_bytes() for p in (run_dir / "frames").iterdir()}
    assert after == before


def test_missing_scene_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "nope.toml" in err and "not found" in err


def test_existing_run_is_not_overwritten_without_force(tmp_path, capsys, write_scene):
    scene = write_scene(tiny(0.1))
    run_dir = tmp_path / "run"
    assert main(["run", str(scene), "--out", str(run_dir), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["run", str(scene), "--out", str(run_dir), "--quiet"]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["run", str(scene), "--out", str(run_dir), "--quiet", "--force"]) == 0


def test_blow_up_stops_with_exit_3_and_keeps_frames(tmp_path, capsys, write_scene):
    text = tiny(0.5, max_speed=0.5)
    scene = write_scene(text)
    assert main(["run", str(scene), "--out", str(tmp_path / "run"), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "blew up" in err and "max_speed" in err and "Traceback" not in err
    cache = open_cache(tmp_path / "run")
    assert len(cache) >= 1
    assert cache.info["status"] == "failed"


def test_presets_and_schema(capsys):
    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    assert "espresso" in out and "very-dark" in out
    assert main(["schema"]) == 0
    assert '"simulation"' in capsys.readouterr().out


def test_ctrl_c_stops_cleanly_and_keeps_frames(tmp_path, write_scene):
    scene = write_scene(tiny(20.0))
    run_dir = tmp_path / "run"
    env = dict(os.environ)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "coffeesim.cli",
            "run",
            str(scene),
            "--out",
            str(run_dir),
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    deadline = time.time() + 120
    while time.time() < deadline:
        frames = run_dir / "frames"
        if frames.exists() and len(list(frames.glob("*.npz"))) >= 3:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    cache = open_cache(run_dir)
    assert cache.info["status"] == "cancelled"
    assert len(cache) >= 3
    assert all(frame.count > 0 for frame in cache)


def test_scene_file_cannot_send_output_outside_the_current_folder(
    tmp_path, capsys, monkeypatch, write_scene
):
    monkeypatch.chdir(tmp_path)
    target = tmp_path / "elsewhere"
    scene = write_scene(tiny(0.1) + f"[output]\ndir = '{target}'\n")
    assert main(["run", str(scene), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "scene.toml" in err and "[output] dir" in err and "--out" in err
    assert not target.exists()
    escape = write_scene(tiny(0.1) + "[output]\ndir = '../escape'\n", "e.toml")
    assert main(["run", str(escape), "--quiet"]) == 2
    assert not (tmp_path.parent / "escape").exists()
    # the user's own --out may name any folder
    assert main(["run", str(scene), "--out", str(target), "--quiet"]) == 0
    assert (target / "frames" / "000000.npz").exists()
    # relative below the current folder is fine
    inside = write_scene(tiny(0.1) + "[output]\ndir = 'runs/a'\n", "i.toml")
    assert main(["run", str(inside), "--quiet"]) == 0
    assert (tmp_path / "runs" / "a" / "run.json").exists()


@pytest.mark.parametrize(
    ("spec", "want"),
    [(None, range(10)), ("", range(10)), ("7", range(7, 8)), ("2-5", range(2, 6)),
     ("3-", range(3, 10)), ("-4", range(0, 5)), (" 1 - 2 ", range(1, 3))],
)  # fmt: skip
def test_frame_range(spec, want):
    assert frame_range(spec, 10) == want


@pytest.mark.parametrize(
    ("spec", "message"),
    [("x", "expected N, A-B"), ("-", "expected N, A-B"), ("1:3", "expected N, A-B"),
     ("5-2", "first frame is after the last"), ("10", "holds frames 0-9"),
     ("3-12", "holds frames 0-9"), ("12-", "holds frames 0-9")],
)  # fmt: skip
def test_frame_range_refuses(spec, message):
    with pytest.raises(ValueError, match=message):
        frame_range(spec, 10)
    with pytest.raises(ValueError, match="no frames"):
        frame_range(None, 0)
