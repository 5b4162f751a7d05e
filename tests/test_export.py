"""Exports: every file is read back with an independent reader (plyfile for PLY, VTK's own XML
readers through pyvista plus xml.etree for the .pvd, trimesh for meshes) and checked against the
frame cache; the CLI refuses bad input with one line, exit 2, and leaves nothing behind."""

from __future__ import annotations

import errno
import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import trimesh
from plyfile import PlyData

from coffeesim.cli import main
from coffeesim.export import (
    FORMATS,
    ExportCancelled,
    ExportError,
    check_frames,
    export_run,
    parse_formats,
)
from coffeesim.geometry.solids import SceneObject
from coffeesim.runfolder import FrameWriter, open_cache

SCENE = """
[simulation]
particle_spacing = 0.004
fps = 10
duration = 0.2
[table]
enabled = false
[tank]
min = [-0.05, 0.0, -0.05]
max = [0.05, 0.1, 0.05]
"""

# linear values and their sRGB 8-bit codes (IEC 61966-2-1; each well inside its rounding step):
# the ends, the linear segment (12.92 c) and its end, the power curve, and out-of-range values
SRGB_ANCHORS = {
    0.0: 0, 1.0: 255, 0.001: 3, 0.0031308: 10, 0.05: 63, 0.2158: 128, 0.6: 203, 2.0: 255,
    -0.5: 0,
}  # fmt: skip


def srgb8_reference(c):
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
    return np.rint(s * 255)


def frame_arrays(k, n):
    """Frame k of the tiny run: a compact block of n particles with known values."""
    rng = np.random.default_rng(k)
    side = int(np.ceil(n ** (1 / 3)))
    grid = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3)[:n]
    positions = 0.004 * grid + np.array([-0.01, 0.002 + 0.001 * k, -0.01])
    colors = rng.uniform(size=(n, 3))
    anchors = np.array(list(SRGB_ANCHORS))
    colors[: min(n, len(anchors)), 0] = anchors[: min(n, len(anchors))]
    return {
        "positions": positions,
        "velocities": rng.normal(size=(n, 3)),
        "densities": 1000.0 + rng.normal(size=n),
        "colors": colors,
        "ids": np.arange(n, dtype=np.int64) + 7,
        "temperature": 330.0 + rng.normal(size=n),  # K
        "fractions": rng.uniform(size=(n, 2)),
        "wet": rng.uniform(size=n) > 0.5,
    }


def box_object(name, center, extents, material):
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(center)
    return SceneObject(name, "box", material, np.asarray(box.vertices), np.asarray(box.faces))


SIZES = (0, 64, 125)  # frame 0 empty (a pour has not started), then growing


def make_run(run_dir, sizes=SIZES, finish=True):
    w = FrameWriter(run_dir, SCENE, fps=10)
    w.write_objects(
        [
            # a slab just under the liquid (top at y = -1 mm) and a box off to the side
            box_object("cup", (0.0, -0.031, 0.0), (0.06, 0.06, 0.06), "ceramic"),
            box_object("machine", (0.0, 0.15, -0.1), (0.2, 0.3, 0.1), "metal"),
        ]
    )
    for k, n in enumerate(sizes):
        w.write_frame(k / 10, frame_arrays(k, n))
    if finish:
        w.finish("finished")
    return run_dir


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("tiny") / "run")


@pytest.fixture(scope="module")
def exported(tiny_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("exp") / "export"
    result = export_run(tiny_run, out, ["ply", "vtk"])
    return out, result


# -- PLY points ---------------------------------------------------------------------------------


def test_ply_points_read_back(tiny_run, exported):
    out, result = exported
    cache = open_cache(tiny_run)
    assert [p.name for p in result.files["ply"]] == [f"frame_{k:06d}.ply" for k in range(3)]
    for frame in cache:
        path = out / "ply" / f"frame_{frame.index:06d}.ply"
        ply = PlyData.read(str(path))
        assert not ply.text and ply.byte_order == "<"
        v = ply["vertex"]
        assert v.count == frame.count
        names = [p.name for p in v.properties]
        assert names[:11] == [*"xyz", "vx", "vy", "vz", "density", "red", "green", "blue", "id"]
        assert {p.name: p.val_dtype for p in v.properties}["red"] in ("u1", "uint8")
        for k, c in enumerate("xyz"):
            np.testing.assert_array_equal(v[c], frame.positions[:, k])
            np.testing.assert_array_equal(v["v" + c], frame.velocities[:, k])
        np.testing.assert_array_equal(v["density"], frame.densities)
        np.testing.assert_array_equal(v["id"], frame.ids)
        rgb = np.stack([v["red"], v["green"], v["blue"]], axis=1).astype(float)
        assert np.abs(rgb - srgb8_reference(frame.colors)).max(initial=0) <= 1
        np.testing.assert_array_equal(v["temperature"], frame.extra["temperature"])
        np.testing.assert_array_equal(v["fractions_1"], frame.extra["fractions"][:, 1])
        np.testing.assert_array_equal(v["wet"], frame.extra["wet"].astype(np.float32))


def test_ply_colours_are_srgb_encoded(tiny_run, exported):
    out, _ = exported
    frame = open_cache(tiny_run)[2]
    red = PlyData.read(str(out / "ply" / "frame_000002.ply"))["vertex"]["red"]
    for k, (linear, code) in enumerate(SRGB_ANCHORS.items()):
        assert frame.colors[k, 0] == np.float32(linear)
        assert red[k] == code, (linear, red[k], code)


# -- VTK ---------------------------------------------------------------------------------------


def test_vtp_read_back_with_vtk(tiny_run, exported):
    pv = pytest.importorskip("pyvista")
    out, _ = exported
    for frame in open_cache(tiny_run):
        mesh = pv.read(out / "vtk" / f"frame_{frame.index:06d}.vtp")
        assert isinstance(mesh, pv.PolyData)
        assert mesh.n_points == frame.count
        assert mesh.n_verts == frame.count  # one vertex cell per particle
        np.testing.assert_array_equal(mesh.points, frame.positions)
        pd = mesh.point_data
        np.testing.assert_array_equal(pd["velocity"], frame.velocities)
        np.testing.assert_array_equal(pd["density"], frame.densities)
        np.testing.assert_array_equal(pd["color"], frame.colors)
        np.testing.assert_array_equal(pd["id"], frame.ids)
        np.testing.assert_array_equal(pd["temperature"], frame.extra["temperature"])
        np.testing.assert_array_equal(pd["fractions"], frame.extra["fractions"])
        np.testing.assert_array_equal(pd["wet"], frame.extra["wet"])
        raw = (out / "vtk" / f"frame_{frame.index:06d}.vtp").read_bytes()
        assert b'compressor="vtkLZ4DataCompressor"' in raw[:400]
        assert b'<AppendedData encoding="raw">' in raw  # binary, not base64


def test_pvd_lists_frames_with_simulated_times(tiny_run, exported):
    pv = pytest.importorskip("pyvista")
    out, _ = exported
    cache = open_cache(tiny_run)
    root = ET.parse(out / "vtk" / "particles.pvd").getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    sets = root.findall("./Collection/DataSet")
    assert [float(d.get("timestep")) for d in sets] == list(cache.times())
    assert [d.get("file") for d in sets] == [f"frame_{k:06d}.vtp" for k in range(len(cache))]
    reader = pv.get_reader(out / "vtk" / "particles.pvd")
    np.testing.assert_allclose(reader.time_values, cache.times(), rtol=1e-12)
    reader.set_active_time_value(reader.time_values[2])
    assert reader.read()[0].n_points == cache[2].count


# -- objects and manifest ----------------------------------------------------------------------


def test_objects_written_once_and_match_the_cache(tiny_run, exported):
    out, result = exported
    objects = open_cache(tiny_run).objects()
    index = json.loads((out / "objects" / "objects.json").read_text())
    assert [e["name"] for e in index["objects"]] == [o.name for o in objects]
    assert index["units"]["length"] == "m"
    for entry, obj in zip(index["objects"], objects, strict=True):
        assert entry["files"] == [f"{obj.name}.ply"]  # ply and vtk exports carry PLY objects
        assert entry["material"] == obj.material
        mesh = trimesh.load(out / "objects" / f"{obj.name}.ply", process=False, force="mesh")
        np.testing.assert_allclose(mesh.vertices, obj.vertices, atol=1e-7)
        np.testing.assert_array_equal(mesh.faces, obj.faces)
    assert sorted(p.name for p in result.objects) == ["cup.ply", "machine.ply", "objects.json"]


def test_manifest_describes_the_export(tiny_run, exported):
    out, _ = exported
    m = json.loads((out / "export.json").read_text())
    assert m["format"] == "coffeesim-export"
    assert m["frames"] == {
        "first": 0, "last": 2, "count": 3, "first_time": 0.0, "last_time": 0.2,
    }  # fmt: skip
    assert m["source_status"] == "finished" and m["source"] == str(Path(tiny_run).resolve())
    assert set(m["formats"]) == {"ply", "vtk"}
    assert m["formats"]["ply"]["pattern"] == "frame_%06d.ply"
    assert m["units"] == {
        "length": "m", "time": "s", "velocity": "m/s", "density": "kg/m^3", "up": "+y",
    }  # fmt: skip
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging left


# -- surfaces ----------------------------------------------------------------------------------


def triangles(mesh):
    """The mesh's triangles as rows of 9 corner coordinates (m, float32), each triangle
    rotated to start at its smallest corner (keeping its winding), rows sorted."""
    tri = np.asarray(mesh.vertices, dtype=np.float32)[np.asarray(mesh.faces)]
    first = np.array([min(range(3), key=lambda k, t=t: tuple(t[k])) for t in tri])
    tri = np.stack([np.roll(t, -k, axis=0) for t, k in zip(tri, first, strict=True)])
    rows = tri.reshape(len(tri), 9)
    return rows[np.lexsort(rows.T[::-1])]


def test_surface_meshes_obj_and_ply(tiny_run, tmp_path):
    from coffeesim.export import surface

    out = tmp_path / "exp"
    result = export_run(tiny_run, out, ["obj", "surface-ply"])
    cache = open_cache(tiny_run)
    objects = cache.objects()
    for frame in cache:
        obj = trimesh.load(
            out / "obj" / f"frame_{frame.index:06d}.obj", process=False, force="mesh"
        )
        ply = trimesh.load(
            out / "surface-ply" / f"frame_{frame.index:06d}.ply", process=False, force="mesh"
        )
        if frame.count == 0:
            assert len(obj.faces) == 0 and len(ply.faces) == 0
            continue
        want = surface.reconstruct_surface(frame.positions, 0.004, solids=tuple(objects))
        assert len(want.faces) > 0
        for got in (obj, ply):
            assert got.vertices.shape == want.vertices.shape
            assert got.faces.shape == want.faces.shape
            # the same triangles (compared as corner coordinates, in a sorted order: the
            # reconstruction's vertex order may differ from call to call)
            np.testing.assert_allclose(triangles(got), triangles(want), rtol=1e-6, atol=1e-9)
        raw = PlyData.read(str(out / "surface-ply" / f"frame_{frame.index:06d}.ply"))
        assert {"nx", "ny", "nz"} <= {p.name for p in raw["vertex"].properties}
        normals = np.stack([raw["vertex"][c] for c in ("nx", "ny", "nz")], axis=1)
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-3)
        assert "vn " in (out / "obj" / f"frame_{frame.index:06d}.obj").read_text()
    # both mesh formats: the objects as OBJ and PLY
    assert sorted(p.name for p in result.objects) == [
        "cup.obj", "cup.ply", "machine.obj", "machine.ply", "objects.json",
    ]  # fmt: skip
    cup = trimesh.load(out / "objects" / "cup.obj", process=False, force="mesh")
    np.testing.assert_allclose(cup.vertices, objects[0].vertices, atol=1e-7)
    np.testing.assert_array_equal(cup.faces, objects[0].faces)


def test_vertex_normals_never_zero():
    from coffeesim.export.driver import vertex_normals

    # a tetrahedron plus a vertex (4) used only by a zero-area triangle on the edge 0-1, and an
    # unused vertex (5)
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0, 0], [3, 3, 3]], float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 1, 4]])
    n = vertex_normals(v, f)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    want = vertex_normals(v[:4], f[:4])
    np.testing.assert_allclose(n[:4], want)
    mean = want[0] + want[1]
    np.testing.assert_allclose(n[4], mean / np.linalg.norm(mean))
    np.testing.assert_allclose(n[5], [0.0, 1.0, 0.0])


# -- frames, partial runs ----------------------------------------------------------------------


def test_frame_subset_keeps_run_numbering(tiny_run, tmp_path):
    out = tmp_path / "sub"
    result = export_run(tiny_run, out, ["ply", "vtk"], frames=range(1, 3))
    assert result.frames == range(1, 3)
    assert sorted(p.name for p in (out / "ply").iterdir()) == [
        "frame_000001.ply",
        "frame_000002.ply",
    ]
    sets = ET.parse(out / "vtk" / "particles.pvd").getroot().findall("./Collection/DataSet")
    assert [(float(d.get("timestep")), d.get("file")) for d in sets] == [
        (0.1, "frame_000001.vtp"), (0.2, "frame_000002.vtp"),
    ]  # fmt: skip
    assert PlyData.read(str(out / "ply" / "frame_000002.ply"))["vertex"].count == SIZES[2]


def test_check_frames():
    assert check_frames(None, 5) == range(5)
    assert check_frames(range(1, 4), 5) == range(1, 4)
    for bad, why in (
        (range(0, 6), "outside"),
        (range(3, 3), "no frames"),
        (range(0, 5, 2), "step"),
    ):
        with pytest.raises(ExportError, match=f"--frames: .*{why}"):
            check_frames(bad, 5)


def test_parse_formats():
    assert parse_formats(["ply,vtk", "ply", "OBJ"]) == ("ply", "vtk", "obj")
    assert parse_formats(["surface-obj", "vtp"]) == ("obj", "vtk")
    assert set(FORMATS) == {"ply", "vtk", "obj", "surface-ply", "usd"}
    with pytest.raises(ExportError, match="unknown export format 'stl'"):
        parse_formats(["ply,stl"])
    with pytest.raises(ExportError, match="no export format"):
        parse_formats([])


def test_running_run_exports_the_frames_it_has(tmp_path):
    run = make_run(tmp_path / "run", sizes=(10, 20), finish=False)
    assert open_cache(run).status == "running"
    out = tmp_path / "out"
    assert main(["export", str(run), "--format", "ply", "--out", str(out), "--quiet"]) == 0
    assert sorted(p.name for p in (out / "ply").iterdir()) == [
        "frame_000000.ply",
        "frame_000001.ply",
    ]
    assert json.loads((out / "export.json").read_text())["source_status"] == "running"


# -- CLI ---------------------------------------------------------------------------------------


def snapshot(folder):
    folder = Path(folder)
    if not folder.exists():
        return None
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
    }


def test_cli_export_default_out_and_summary(tmp_path, capsys):
    run = make_run(tmp_path / "run")
    assert main(["export", str(run), "--format", "ply", "--format", "vtk", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "exported frames 0-2 (3)" in out and "vtk/particles.pvd" in out
    assert (run / "export" / "ply" / "frame_000002.ply").is_file()
    assert (run / "export" / "vtk" / "particles.pvd").is_file()
    assert len(open_cache(run)) == 3  # the run folder is still a readable run


def test_cli_progress_bar_on_stderr(tmp_path, capsys):
    run = make_run(tmp_path / "run")
    assert main(["export", str(run), "--format", "ply", "--out", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().err
    assert "3/3" in err and "frame" in err


BAD_CLI = {
    "missing run": (["export", "{tmp}/nowhere", "--format", "ply"], "no run folder"),
    "not a run": (["export", "{tmp}", "--format", "ply"], "not a coffeesim run"),
    "unknown format": (["export", "{run}", "--format", "stl"], "unknown export format"),
    "no format": (["export", "{run}"], "no export format given"),
    "malformed frames": (["export", "{run}", "--format", "ply", "--frames", "x"], "--frames"),
    "frames past the end": (
        ["export", "{run}", "--format", "ply", "--frames", "1-9"],
        "the run holds frames 0-2",
    ),
    "reversed frames": (
        ["export", "{run}", "--format", "ply", "--frames", "2-1"],
        "the first frame is after the last",
    ),
    "out is a file": (["export", "{run}", "--format", "ply", "--out", "{file}"], "is a file"),
    "out under a file": (
        ["export", "{run}", "--format", "ply", "--out", "{file}/sub"],
        "is a file, not a folder",
    ),
}


@pytest.mark.parametrize("case", list(BAD_CLI))
def test_cli_bad_input_is_one_line_exit_2_nothing_written(case, tmp_path, capsys):
    run = make_run(tmp_path / "run")
    (tmp_path / "a_file").write_text("x")
    argv, words = BAD_CLI[case]
    argv = [a.format(tmp=tmp_path, run=run, file=tmp_path / "a_file") for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    before = snapshot(tmp_path)
    assert main([*argv, "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("coffeesim: error: "), err
    assert words in err
    assert "Traceback" not in err
    assert snapshot(tmp_path) == before  # nothing written, nothing created


def test_cli_unwritable_out_exit_2(tmp_path, capsys):
    run = make_run(tmp_path / "run")
    target = Path("/sys/coffeesim-export-test")  # read-only even for root
    try:
        target.mkdir()
    except OSError:
        pass
    else:
        target.rmdir()
        pytest.skip("/sys is writable here")
    assert main(["export", str(run), "--format", "ply", "--out", str(target), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(target) in err
    if os.geteuid() != 0:  # as a user, a read-only folder of our own
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        try:
            out = ro / "out"
            assert main(["export", str(run), "--format", "ply", "--out", str(out), "--quiet"]) == 2
            assert "permission denied" in capsys.readouterr().err
            assert not out.exists()
        finally:
            ro.chmod(0o700)


def test_cli_existing_export_needs_force(tmp_path, capsys):
    run = make_run(tmp_path / "run")
    out = tmp_path / "out"
    assert main(["export", str(run), "--format", "ply,vtk", "--out", str(out), "--quiet"]) == 0
    before = snapshot(out)
    capsys.readouterr()
    assert main(["export", str(run), "--format", "ply", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "already holds an export" in err and "--force" in err
    assert snapshot(out) == before

    # --force replaces the whole earlier export (its vtk/ too) with the new one
    argv = ["export", str(run), "--format", "ply", "--out", str(out), "--frames", "2", "--force"]
    assert main([*argv, "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["export.json", "objects", "ply"]
    assert [p.name for p in (out / "ply").iterdir()] == ["frame_000002.ply"]


def test_cli_refuses_folders_it_did_not_write_even_with_force(tmp_path, capsys):
    run = make_run(tmp_path / "run")
    out = tmp_path / "out"
    (out / "ply").mkdir(parents=True)
    (out / "ply" / "mine.txt").write_text("keep me")
    argv = ["export", str(run), "--format", "ply", "--out", str(out), "--force", "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "not part of a coffeesim export" in err
    assert sorted(p.name for p in out.rglob("*")) == ["mine.txt", "ply"]
    # exporting into the run folder itself would mix with the run's own objects/
    assert main(["export", str(run), "--format", "ply", "--out", str(run), "--quiet"]) == 2
    assert "objects" in capsys.readouterr().err


def test_write_failure_part_way_leaves_nothing_exit_4(tmp_path, capsys, monkeypatch):
    import coffeesim.export.ply as ply_module

    run = make_run(tmp_path / "run")
    out = tmp_path / "out"
    assert main(["export", str(run), "--format", "vtk", "--out", str(out), "--quiet"]) == 0
    before = snapshot(out)
    real = ply_module.points_ply_bytes

    def full_disk(frame, *args, **kwargs):
        if frame.index == 1:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(frame, *args, **kwargs)

    monkeypatch.setattr(ply_module, "points_ply_bytes", full_disk)
    argv = ["export", str(run), "--format", "ply", "--out", str(out), "--force", "--quiet"]
    assert main(argv) == 4
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "No space left on device" in err
    assert snapshot(out) == before  # the earlier export is untouched, no staging left
    fresh = tmp_path / "fresh" / "deeper"
    assert main(["export", str(run), "--format", "ply", "--out", str(fresh), "--quiet"]) == 4
    assert not (tmp_path / "fresh").exists()


def test_interrupt_and_cancel_leave_nothing(tmp_path):
    run = make_run(tmp_path / "run")
    out = tmp_path / "out"

    def interrupt(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        export_run(run, out, ["ply", "vtk"], progress=interrupt)
    assert not out.exists()
    seen = []
    with pytest.raises(ExportCancelled):
        export_run(run, out, ["ply"], progress=lambda d, t: seen.append(d), cancel=lambda: seen)
    assert seen == [0] and not out.exists()  # progress(0, total) comes before the first frame


def test_cli_interrupt_exit_130(tmp_path, capsys, monkeypatch):
    import coffeesim.export.vtk as vtk_module

    def interrupted(frame, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(vtk_module, "vtp_bytes", interrupted)
    run = make_run(tmp_path / "run")
    argv = ["export", str(run), "--format", "vtk", "--out", str(tmp_path / "o"), "--quiet"]
    assert main(argv) == 130
    assert "interrupted" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# -- a real simulation -------------------------------------------------------------------------


def test_export_of_a_real_short_run(tmp_path):
    from scenes import run_example_frames

    run_example_frames("still_espresso", 2, tmp_path / "run")
    cache = open_cache(tmp_path / "run")
    result = export_run(tmp_path / "run", None, ["ply", "vtk", "obj"])
    out = tmp_path / "run" / "export"
    assert result.out_dir == out and result.frames == range(3)
    pv = pytest.importorskip("pyvista")
    for frame in cache:
        v = PlyData.read(str(out / "ply" / f"frame_{frame.index:06d}.ply"))["vertex"]
        assert v.count == frame.count > 1000
        np.testing.assert_array_equal(v["y"], frame.positions[:, 1])
        np.testing.assert_array_equal(v["density"], frame.densities)
        mesh = pv.read(out / "vtk" / f"frame_{frame.index:06d}.vtp")
        np.testing.assert_array_equal(mesh.point_data["velocity"], frame.velocities)
        surf = trimesh.load(
            out / "obj" / f"frame_{frame.index:06d}.obj", process=False, force="mesh"
        )
        assert len(surf.faces) > 100
        # the surface wraps the liquid: its bounds hold the particles' (within a spacing)
        lo, hi = frame.positions.min(axis=0), frame.positions.max(axis=0)
        assert np.all(surf.bounds[0] <= lo + 0.004) and np.all(surf.bounds[1] >= hi - 0.004)
    names = {
        e["name"] for e in json.loads((out / "objects" / "objects.json").read_text())["objects"]
    }
    assert names == {o.name for o in cache.objects()} and "tank" in names
