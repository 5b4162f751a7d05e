"""Meshes: loading user model files and every way they can be wrong, transforms, size checks,
and the capacity of containers (closed solids and open shells)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from coffeesim.geometry.meshes import (
    MeshError,
    check_size,
    container_capacity,
    is_closed,
    load_mesh,
    place,
    transform_matrix,
)


def _revolved(profile) -> trimesh.Trimesh:
    """Solid of revolution of a closed (r, y) profile about the y axis."""
    m = trimesh.creation.revolve(np.asarray(profile, dtype=float), sections=96)
    v = m.vertices
    m = trimesh.Trimesh(np.column_stack([v[:, 0], v[:, 2], -v[:, 1]]), m.faces)
    if m.volume < 0:
        m.invert()
    return m


R_IN, R_OUT, BASE, TOP = 0.03, 0.034, 0.008, 0.08  # m: a cylindrical cup, flat rim


def _cylinder_cup() -> trimesh.Trimesh:
    return _revolved(
        [(0, 0), (R_OUT, 0), (R_OUT, TOP), (R_IN, TOP), (R_IN, BASE), (0, BASE), (0, 0)]
    )


CAVITY = math.pi * R_IN**2 * (TOP - BASE)  # m^3, brim-full


# --------------------------------------------------------------------------------------------
# Transforms


def test_transform_scales_then_rotates_about_y_then_translates():
    m = transform_matrix((2.0, 1.0, 1.0), (0.0, 90.0, 0.0), (1.0, 2.0, 3.0))
    # scale first: x doubles, then x turns into -z about y
    assert m @ [1, 0, 0, 1] == pytest.approx([1.0, 2.0, 1.0, 1.0])
    assert m @ [0, 0, 1, 1] == pytest.approx([2.0, 2.0, 3.0, 1.0])
    assert transform_matrix(1.0, (0, 0, 0), (0, 0, 0)) == pytest.approx(np.eye(4))


def test_rotations_apply_about_x_then_y_then_z():
    m = transform_matrix(1.0, (90.0, 90.0, 0.0), (0, 0, 0))
    assert m @ [0, 1, 0, 1] == pytest.approx([1, 0, 0, 1], abs=1e-12)  # y -> z -> x
    ref = trimesh.transformations.euler_matrix(*np.radians([30.0, 40.0, 50.0]), axes="sxyz")
    assert transform_matrix(1.0, (30.0, 40.0, 50.0), (0, 0, 0)) == pytest.approx(ref)


def test_place_returns_a_moved_copy():
    box = trimesh.creation.box(bounds=[[0, 0, 0], [0.1, 0.2, 0.3]])
    moved = place(box, 0.5, (0.0, 90.0, 0.0), (1.0, 0.0, 0.0))
    assert moved.bounds == pytest.approx(np.array([[1.0, 0.0, -0.05], [1.15, 0.1, 0.0]]))
    assert box.bounds[1] == pytest.approx([0.1, 0.2, 0.3])
    mirrored = place(box, (-1.0, 1.0, 1.0), (0, 0, 0), (0, 0, 0))
    assert mirrored.volume == pytest.approx(box.volume)  # still a solid, not inside out


# --------------------------------------------------------------------------------------------
# Loading


def test_obj_loads(tmp_path):
    path = tmp_path / "can.obj"
    trimesh.creation.cylinder(radius=0.04, height=0.1, sections=48).export(path)
    m = load_mesh(path)
    assert is_closed(m)
    assert m.volume == pytest.approx(math.pi * 0.04**2 * 0.1, rel=0.01)


def test_stl_loads_as_a_closed_mesh(tmp_path):
    path = tmp_path / "cup.STL"
    _cylinder_cup().export(path)
    m = load_mesh(path)
    assert is_closed(m)  # the STL's separate triangle corners were merged


def test_glb_scene_is_merged_in_world_coordinates(tmp_path):
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box((0.1, 0.1, 0.1)))
    scene.add_geometry(
        trimesh.creation.box((0.1, 0.1, 0.1)),
        transform=trimesh.transformations.translation_matrix([0.5, 0, 0]),
    )
    path = tmp_path / "parts.glb"
    scene.export(path)
    m = load_mesh(path, what="machine")
    assert m.bounds == pytest.approx(np.array([[-0.05, -0.05, -0.05], [0.55, 0.05, 0.05]]))


# kind -> (file name, its contents) for the bad model files that are plain text or bytes
BAD_FILE_CONTENTS = {
    "garbage": ("garbage.obj", "this is not a mesh\n{[(\x01\x02 at all\n"),
    "empty": ("empty.stl", b""),
    "txt": ("model.txt", "v 0 0 0\n"),
    "nan": (
        "nan.obj",
        "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n",
    ),
    "degenerate": ("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
    "binary-garbage": ("noise.glb", bytes(range(256)) * 4),
}


def _write_bad(tmp_path, kind):
    if kind == "missing":
        return tmp_path / "nothere.obj"
    if kind == "directory":
        path = tmp_path / "folder.obj"
        path.mkdir()
        return path
    if kind == "pointcloud":
        path = tmp_path / "points.ply"
        trimesh.PointCloud(np.random.default_rng(0).random((20, 3))).export(path)
        return path
    name, contents = BAD_FILE_CONTENTS[kind]
    path = tmp_path / name
    if isinstance(contents, bytes):
        path.write_bytes(contents)
    else:
        path.write_text(contents)
    return path


@pytest.mark.parametrize(
    ("kind", "words"),
    [
        ("missing", "no such file"),
        ("directory", "directory"),
        ("garbage", "no faces|not a"),
        ("empty", "empty"),
        ("txt", "unknown file type"),
        ("pointcloud", "point cloud"),
        ("nan", "not finite"),
        ("degenerate", "zero area"),
        ("binary-garbage", "not a readable GLB"),
    ],
)
def test_bad_model_files_give_one_line_errors_naming_the_file(tmp_path, kind, words):
    path = _write_bad(tmp_path, kind)
    with pytest.raises(MeshError, match=words) as info:
        load_mesh(path, what="cup")
    msg = str(info.value)
    assert path.name in msg and "cup" in msg
    assert "\n" not in msg and "Traceback" not in msg


def test_check_size_suggests_a_scale():
    cup_mm = trimesh.creation.cylinder(radius=40.0, height=80.0)  # 80 "m": drawn in mm
    with pytest.raises(MeshError, match=r"scale = 0\.001") as info:
        check_size(cup_mm, "cup", "mug.stl", 0.02, 0.5)
    assert "80 m" in str(info.value) and "mug.stl" in str(info.value)
    tiny = trimesh.creation.cylinder(radius=0.0005, height=0.001)
    with pytest.raises(MeshError, match=r"0\.001 m across"):
        check_size(tiny, "cup", "tiny.obj", 0.02, 0.5)
    check_size(_cylinder_cup(), "cup", "ok.obj", 0.02, 0.5)  # a real cup passes


# --------------------------------------------------------------------------------------------
# Capacity


def test_is_closed_tells_solids_from_shells():
    assert is_closed(_cylinder_cup())
    shell = _revolved([(0, BASE), (R_IN, BASE), (R_IN, TOP)])  # open profile: a shell
    assert not shell.is_watertight and not is_closed(shell)


def test_capacity_of_a_cylindrical_cavity():
    cup = _cylinder_cup()
    assert container_capacity(cup) == pytest.approx(CAVITY, rel=0.03)
    assert container_capacity(cup, cell=0.0015) == pytest.approx(CAVITY, rel=0.03)
    inverted = cup.copy()
    inverted.invert()  # normals pointing in: the same solid to the voxel flood
    assert container_capacity(inverted) == pytest.approx(container_capacity(cup))


def test_capacity_of_an_open_shell_cup():
    # a cylinder side and a bottom disc, no thickness at all
    side = trimesh.creation.cylinder(radius=R_IN, height=TOP - BASE, sections=96)
    side.apply_transform(trimesh.transformations.rotation_matrix(-math.pi / 2, [1, 0, 0]))
    side.apply_translation([0, (TOP + BASE) / 2, 0])
    top_cap = side.face_normals[:, 1] > 0.5
    shell = side.submesh([~top_cap], append=True)
    assert not is_closed(shell)
    cap = container_capacity(shell)
    assert 0.9 * CAVITY < cap <= 1.02 * CAVITY


def test_thin_closed_walls_do_not_leak():
    t = 0.0003  # much thinner than the default cell (0.67 mm here)
    thin = _revolved(
        [(0, 0), (R_IN + t, 0), (R_IN + t, TOP), (R_IN, TOP), (R_IN, t), (0, t), (0, 0)]
    )
    assert container_capacity(thin) == pytest.approx(math.pi * R_IN**2 * (TOP - t), rel=0.05)


def test_things_that_hold_nothing():
    assert container_capacity(trimesh.creation.box((0.1, 0.05, 0.1))) == 0.0
    ring = _revolved([(R_IN, 0), (R_OUT, 0), (R_OUT, TOP), (R_IN, TOP), (R_IN, 0)])
    assert container_capacity(ring) == 0.0  # a tube open at the bottom
    bowl = _cylinder_cup()
    bowl.apply_transform(trimesh.transformations.rotation_matrix(math.pi, [1, 0, 0]))
    assert container_capacity(bowl) == 0.0  # upside down


def test_capacity_of_a_tilted_cup_is_less():
    cup = _cylinder_cup()
    tilted = place(cup, 1.0, (30.0, 0.0, 0.0), (0, 0, 0))
    # brim-full at 30 degrees the level reaches the low side of the rim: the liquid is a
    # cylinder cut by a plane, as deep on average as the depth less R tan 30
    depth = TOP - BASE
    expected = CAVITY * (depth - R_IN * math.tan(math.radians(30.0))) / depth
    assert container_capacity(tilted) == pytest.approx(expected, rel=0.04)
