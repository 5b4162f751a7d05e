"""Faults: a disk that fills up mid-run, an unwritable output folder, hostile scene files."""

from __future__ import annotations

import contextlib
import os
import subprocess
import uuid
from importlib import resources

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coffeesim.cli import main
from coffeesim.runfolder import open_cache
from coffeesim.scene import SceneError, loads_scene
from coffeesim.sim.simulation import Simulation, SimulationError
from scenes import tank_toml

# 1600 particles of water standing in the corner of a 30 x 20 x 10 cm tank, 21 frames
SCENE = tank_toml(
    (0.3, 0.2, 0.1),
    (0.1, 0.16, 0.1),
    simulation={"particle_spacing": 0.01, "duration": 1.0, "fps": 20},
)


@contextlib.contextmanager
def small_disk(path, size):
    """A tmpfs of `size` mounted at path (needs root; the test is skipped otherwise)."""
    path.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", f"coffeesim-{uuid.uuid4().hex[:8]}",
         str(path)],
        capture_output=True,
    )  # fmt: skip
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def test_full_disk_stops_the_run_keeps_frames_and_leaves_no_partial_file(
    tmp_path, capsys, write_scene
):
    scene = write_scene(SCENE)
    with small_disk(tmp_path / "disk", "1m") as disk:
        run_dir = disk / "run"
        rc = main(["run", str(scene), "--out", str(run_dir), "--quiet"])
        err = capsys.readouterr().err
        assert rc == 4
        assert "No space left on device" in err and "frames are kept" in err
        assert "Traceback" not in err
        cache = open_cache(run_dir)
        assert 1 <= len(cache) < 21
        for frame in cache:
            assert frame.count == 1600
        leftovers = [p for p in (run_dir / "frames").iterdir() if not p.name.endswith(".npz")]
        assert leftovers == []
        names = sorted(p.name for p in (run_dir / "frames").iterdir())
        assert names == [f"{i:06d}.npz" for i in range(len(cache))]


def test_unwritable_output_is_reported_before_simulating(tmp_path, capsys, write_scene):
    scene = write_scene(SCENE)
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    rc = main(["run", str(scene), "--out", str(blocker / "run"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "afile is a file, not a folder" in err
    if os.geteuid() != 0:  # root writes anywhere, so a read-only folder only binds others
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        assert main(["run", str(scene), "--out", str(ro / "run"), "--quiet"]) == 2


# -- hostile scene files ----------------------------------------------------------------------

KEYS = {
    "simulation": ["solver", "duration", "fps", "particle_spacing", "smoothing_length", "gravity",
                   "seed", "cfl", "max_time_step", "density_tolerance", "xsph", "stiffness"],
    "liquid": ["preset", "density", "viscosity", "surface_tension", "color", "roast"],
    "tank": ["min", "max", "open_top", "restitution", "friction"],
    "table": ["enabled", "size", "restitution"],
    "output": ["dir"],
}  # fmt: skip

values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**20), max_value=10**20)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=4),
    max_leaves=6,
)


def _toml_value(v):
    if v is None:
        return '""'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if v != v:
            return "nan"
        if v in (float("inf"), float("-inf")):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return "[" + ", ".join(_toml_value(x) for x in v) + "]"


@st.composite
def scene_texts(draw):
    lines = []
    for table, keys in KEYS.items():
        if draw(st.booleans()):
            lines.append(f"[{table}]")
            for key in draw(st.lists(st.sampled_from(keys), max_size=4, unique=True)):
                lines.append(f"{key} = {_toml_value(draw(values))}")
    for _ in range(draw(st.integers(0, 2))):
        lines.append("[[spawn]]")
        for key in draw(st.lists(st.sampled_from(
            ["shape", "distribution", "center", "size", "radius", "height", "count", "velocity",
             "colour"]), max_size=5, unique=True)):  # fmt: skip
            lines.append(f"{key} = {_toml_value(draw(values))}")
    return "\n".join(lines) + "\n"


@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene_texts())
def test_structured_fuzz_gives_a_scene_or_a_scene_error(text):
    try:
        loads_scene(text, source="fuzz.toml")
    except SceneError as exc:
        msg = str(exc)
        assert msg.startswith("fuzz.toml") and "\n" not in msg


@settings(max_examples=1500, deadline=None)
@given(st.binary(max_size=400) | st.text(max_size=400))
def test_random_bytes_give_a_scene_or_a_scene_error(data):
    text = data.decode("utf-8", "replace") if isinstance(data, bytes) else data
    try:
        loads_scene(text, source="junk.toml")
    except SceneError as exc:
        assert str(exc).startswith("junk.toml")


@settings(max_examples=40, deadline=None)
@given(
    spacing=st.floats(0.004, 0.2),
    size=st.tuples(*[st.floats(0.001, 0.5)] * 3),
    shape=st.sampled_from(["box", "cylinder"]),
    distribution=st.sampled_from(["uniform", "random"]),
    count=st.none() | st.integers(1, 3000),
)
def test_valid_scenes_set_up_or_refuse_clearly(spacing, size, shape, distribution, count):
    geometry = (
        f"size = [{size[0]}, {size[1]}, {size[2]}]"
        if shape == "box"
        else f"radius = {size[0]}\nheight = {size[1]}"
    )
    text = f"""
[simulation]
particle_spacing = {spacing}
[[spawn]]
shape = "{shape}"
distribution = "{distribution}"
center = [0.0, 0.6, 0.0]
{geometry}
{f"count = {count}" if count else ""}
"""
    try:
        sim = Simulation(loads_scene(text))
    except SimulationError as exc:
        assert "\n" not in str(exc)
        return
    assert len(sim.state) >= 1


DEFAULT_TEXT = (resources.files("coffeesim.scene") / "default.toml").read_text(encoding="utf-8")


@settings(max_examples=1000, deadline=None)
@given(
    cut=st.integers(0, len(DEFAULT_TEXT)),
    flips=st.lists(st.tuples(st.integers(0, len(DEFAULT_TEXT) - 1), st.characters()), max_size=3),
)
def test_truncated_and_corrupted_default_scene(cut, flips):
    chars = list(DEFAULT_TEXT[:cut])
    for pos, ch in flips:
        if pos < len(chars):
            chars[pos] = ch
    try:
        loads_scene("".join(chars), source="default.toml")
    except SceneError as exc:
        assert str(exc).startswith("default.toml") and "\n" not in str(exc)
