"""Hostile model files: random bytes, truncated and corrupted OBJ, STL, PLY and GLB files
give either a usable mesh or a one-line MeshError naming the file, never another exception,
a hang or a crash; and a mesh that loads goes on to a world (placed, size-checked, its
capacity measured) or a one-line WorldError."""

from __future__ import annotations

import re
import tempfile
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coffeesim.geometry.meshes import MeshError, load_mesh
from coffeesim.scene import default_scene
from coffeesim.sim.world import WorldError, build_world

EXAMPLE = Path(__file__).parent.parent / "examples" / "models" / "tumbler.obj"
WORK = Path(tempfile.mkdtemp(prefix="coffeesim-mesh-fuzz-"))


def _seed_files() -> dict[str, bytes]:
    """The example tumbler (in mm) written in every format the loader takes."""
    mesh = trimesh.load(EXAMPLE, process=False, force="mesh")
    small = trimesh.creation.icosphere(subdivisions=1, radius=30.0)  # a tiny valid model
    return {
        ".obj": EXAMPLE.read_bytes(),
        ".stl": mesh.export(file_type="stl"),
        ".ply": mesh.export(file_type="ply", encoding="binary"),
        ".glb": trimesh.Scene(small).export(file_type="glb"),
        "ascii.stl": small.export(file_type="stl_ascii").encode(),
        "ascii.ply": small.export(file_type="ply", encoding="ascii"),
    }


SEEDS = _seed_files()
SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".off")  # OFF is refused by name: a clear error


def _suffix(kind: str) -> str:
    return kind[kind.rindex(".") :]


def _check_load(data: bytes, suffix: str):
    path = WORK / f"model{suffix}"
    path.write_bytes(data)
    try:
        mesh = load_mesh(path)
    except MeshError as exc:
        msg = str(exc)
        assert "\n" not in msg and str(path) in msg, msg
        return None
    assert len(mesh.faces) > 0 and np.isfinite(mesh.vertices).all()
    return path


def _check_world(path: Path) -> None:
    """A file that loads, used as a cup in a scene (mm, as the example is drawn)."""
    scene = default_scene()
    scene = scene.model_copy(
        update={
            "machine": scene.machine.model_copy(update={"model": "none"}),
            "cup": scene.cup.model_copy(update={"model": str(path), "scale": 0.001}),
        }
    )
    try:
        world = build_world(scene)
    except WorldError as exc:
        assert "\n" not in str(exc) and str(path) in str(exc), str(exc)
        return
    assert world.cup is not None and world.cup.capacity_ml >= 0.0


def test_every_seed_file_loads_and_builds_a_world():
    for kind, data in SEEDS.items():
        path = _check_load(data, _suffix(kind))
        assert path is not None, kind
        _check_world(path)


FUZZ = settings(
    max_examples=600,
    deadline=timedelta(seconds=10),  # a hang on a hostile file shows up as a failure
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)


@FUZZ
@given(kind=st.sampled_from(sorted(SEEDS)), cut=st.floats(0.0, 1.0))
def test_truncated_files(kind, cut):
    data = SEEDS[kind]
    path = _check_load(data[: int(cut * len(data))], _suffix(kind))
    if path is not None:
        _check_world(path)


@FUZZ
@given(
    kind=st.sampled_from(sorted(SEEDS)),
    edits=st.lists(st.tuples(st.floats(0.0, 1.0), st.binary(min_size=1, max_size=4)), max_size=6),
)
def test_corrupted_files(kind, edits):
    data = bytearray(SEEDS[kind])
    for where, junk in edits:
        i = int(where * (len(data) - 1))
        data[i : i + len(junk)] = junk
    path = _check_load(bytes(data), _suffix(kind))
    if path is not None:
        _check_world(path)


@FUZZ
@given(suffix=st.sampled_from(SUFFIXES), data=st.binary(max_size=600))
def test_random_bytes(suffix, data):
    _check_load(data, suffix)


# Header numbers are where a parser trusts the file: a PLY or OFF that claims billions of
# vertices, an OBJ face that points past the end, a GLB chunk longer than the file.
@FUZZ
@given(
    kind=st.sampled_from(["ascii.ply", ".ply", "ascii.stl", ".stl", ".obj", ".glb"]),
    number=st.sampled_from([0, 1, 2, 3, 255, 65536, 2**31 - 1, 2**31, 2**32 + 5, 10**12, -1]),
    which=st.integers(0, 20),
)
def test_lying_numbers(kind, number, which):
    data = SEEDS[kind]
    if kind == ".glb":
        # Header: magic, version, total length; then chunk length and type.
        raw = bytearray(data)
        slot = [8, 12][which % 2]
        raw[slot : slot + 4] = (number % 2**32).to_bytes(4, "little")
        blob = bytes(raw)
    else:
        head, body = data[:2000], data[2000:]
        numbers = list(re.finditer(rb"-?\d+", head))
        if not numbers:
            return
        m = numbers[which % len(numbers)]
        blob = head[: m.start()] + str(number).encode() + head[m.end() :] + body
    path = _check_load(blob, _suffix(kind))
    if path is not None:
        _check_world(path)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_empty_and_whitespace_files(suffix):
    assert _check_load(b"", suffix) is None
    assert _check_load(b"\n \n\t\n", suffix) is None
