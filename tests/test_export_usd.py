"""The USD export (``--format usd``): the stage is read back with Pixar's own USD library and
checked against the frame cache and the OBJ export's surfaces; without the library the format is
refused in one line."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from coffeesim.cli import main
from coffeesim.export import driver as export_driver
from coffeesim.export import export_run
from coffeesim.render.cameras import CAMERAS, VIEW_ANGLE, bounds_of, camera_pose, scene_box
from coffeesim.runfolder import FrameWriter, open_cache
from test_export import box_object, frame_arrays, make_run, snapshot, triangles

pxr = pytest.importorskip(
    "pxr", reason="Pixar's USD library (usd-core) is not installed: pip install -e '.[usd]'"
)
from pxr import Gf, Usd, UsdGeom, UsdShade  # noqa: E402


@pytest.fixture(scope="module")
def usd_export(tmp_path_factory):
    run = make_run(tmp_path_factory.mktemp("usdrun") / "run")
    out = tmp_path_factory.mktemp("usdexp") / "export"
    result = export_run(run, out, ["usd", "obj"])
    return run, out, result


def test_stage_metadata_and_time_codes(usd_export):
    run, out, result = usd_export
    assert result.files["usd"] == (out / "usd" / "run.usdc",)
    assert sorted(p.name for p in (out / "usd").iterdir()) == ["run.usdc"]
    stage = Usd.Stage.Open(str(out / "usd" / "run.usdc"))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, 2.0)
    assert stage.GetTimeCodesPerSecond() == stage.GetFramesPerSecond() == open_cache(run).fps
    assert stage.GetDefaultPrim().GetPath() == "/run"
    manifest = json.loads((out / "export.json").read_text())
    assert manifest["formats"]["usd"]["stage"] == "run.usdc"


def test_liquid_mesh_is_the_obj_surface_per_frame(usd_export):
    import trimesh

    run, out, _ = usd_export
    cache = open_cache(run)
    stage = Usd.Stage.Open(str(out / "usd" / "run.usdc"))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/run/liquid"))
    assert mesh and mesh.GetSubdivisionSchemeAttr().Get() == UsdGeom.Tokens.none
    assert mesh.GetPointsAttr().GetTimeSamples() == [0.0, 1.0, 2.0]
    colour = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("displayColor")
    assert colour.GetInterpolation() == UsdGeom.Tokens.vertex
    counts = []
    for frame in cache:
        t = frame.index
        v = np.asarray(mesh.GetPointsAttr().Get(t))
        f = np.asarray(mesh.GetFaceVertexIndicesAttr().Get(t)).reshape(-1, 3)
        assert set(np.asarray(mesh.GetFaceVertexCountsAttr().Get(t))) <= {3}
        obj = trimesh.load(out / "obj" / f"frame_{t:06d}.obj", process=False, force="mesh")
        assert v.shape == obj.vertices.shape and f.shape == obj.faces.shape
        counts.append(len(v))
        if frame.count == 0:
            continue
        np.testing.assert_allclose(
            triangles(trimesh.Trimesh(v, f, process=False)), triangles(obj), atol=1e-6
        )
        normals = np.asarray(mesh.GetNormalsAttr().Get(t))
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)
        # each vertex's colour: the mean of its 4 nearest particles' linear colours
        from scipy.spatial import cKDTree

        _, idx = cKDTree(frame.positions).query(v, k=4)
        np.testing.assert_allclose(
            np.asarray(colour.Get(t)), frame.colors[idx].mean(axis=1), atol=1e-6
        )
    assert counts[0] == 0 and 0 < counts[1] < counts[2]  # an empty frame, then growing


def test_particles_carry_every_array(usd_export):
    run, out, _ = usd_export
    stage = Usd.Stage.Open(str(out / "usd" / "run.usdc"))
    points = UsdGeom.Points(stage.GetPrimAtPath("/run/particles"))
    primvars = UsdGeom.PrimvarsAPI(points)
    names = {p.GetPrimvarName() for p in primvars.GetPrimvars()}
    assert {"displayColor", "density", "temperature", "fractions_0", "fractions_1", "wet"} <= names
    for frame in open_cache(run):
        t = frame.index
        np.testing.assert_array_equal(np.asarray(points.GetPointsAttr().Get(t)), frame.positions)
        np.testing.assert_array_equal(
            np.asarray(points.GetVelocitiesAttr().Get(t)), frame.velocities
        )
        np.testing.assert_array_equal(np.asarray(points.GetIdsAttr().Get(t)), frame.ids)
        widths = np.asarray(points.GetWidthsAttr().Get(t))
        np.testing.assert_allclose(widths, np.full(frame.count, 0.004))  # one spacing
        get = {n: np.asarray(primvars.GetPrimvar(n).Get(t)) for n in names}
        np.testing.assert_array_equal(get["displayColor"], frame.colors)
        np.testing.assert_array_equal(get["density"], frame.densities)
        np.testing.assert_array_equal(get["temperature"], frame.extra["temperature"])
        np.testing.assert_array_equal(get["fractions_1"], frame.extra["fractions"][:, 1])
        np.testing.assert_array_equal(get["wet"], frame.extra["wet"].astype(np.float32))
        assert primvars.GetPrimvar("temperature").GetInterpolation() == UsdGeom.Tokens.vertex


def _surface_input(material, name):
    shader = UsdShade.Shader(material.GetPrim().GetChild("surface"))
    assert shader.GetIdAttr().Get() == "UsdPreviewSurface"
    return shader.GetInput(name).Get()


def test_objects_have_their_materials(usd_export):
    run, out, _ = usd_export
    stage = Usd.Stage.Open(str(out / "usd" / "run.usdc"))
    for obj in open_cache(run).objects():
        prim = stage.GetPrimAtPath(f"/run/objects/{obj.name}")
        mesh = UsdGeom.Mesh(prim)
        assert not mesh.GetPointsAttr().GetTimeSamples()  # static
        np.testing.assert_allclose(np.asarray(mesh.GetPointsAttr().Get()), obj.vertices)
        faces = np.asarray(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)
        np.testing.assert_array_equal(faces, obj.faces)
        material, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()
        assert material.GetPath() == f"/run/materials/{obj.material}"
    metal = UsdShade.Material(stage.GetPrimAtPath("/run/materials/metal"))
    assert _surface_input(metal, "metallic") == 1.0
    ceramic = UsdShade.Material(stage.GetPrimAtPath("/run/materials/ceramic"))
    assert _surface_input(ceramic, "metallic") == 0.0
    # the VTK look's sRGB colour, stored linear (0.93 sRGB = 0.8481 linear, IEC 61966-2-1)
    assert _surface_input(ceramic, "diffuseColor")[0] == pytest.approx(0.8481, abs=1e-4)
    liquid, _ = UsdShade.MaterialBindingAPI(
        stage.GetPrimAtPath("/run/liquid")
    ).ComputeBoundMaterial()
    assert liquid.GetPath() == "/run/materials/liquid"


def test_glass_is_transmissive(tmp_path):
    run = tmp_path / "run"
    w = FrameWriter(run, "[simulation]\nparticle_spacing = 0.004\nfps = 10\n", fps=10)
    w.write_objects([box_object("cup", (0.0, 0.05, 0.0), (0.06, 0.1, 0.06), "glass")])
    w.write_frame(0.0, frame_arrays(0, 27))
    w.finish("finished")
    export_run(run, tmp_path / "out", ["usd"])
    stage = Usd.Stage.Open(str(tmp_path / "out" / "usd" / "run.usdc"))
    glass = UsdShade.Material(stage.GetPrimAtPath("/run/materials/glass"))
    assert _surface_input(glass, "opacity") < 0.5 and _surface_input(glass, "ior") == 1.5


def test_cameras_are_the_render_presets(usd_export):
    run, out, _ = usd_export
    cache = open_cache(run)
    stage = Usd.Stage.Open(str(out / "usd" / "run.usdc"))
    boxes = {o.name: bounds_of(o.vertices) for o in cache.objects()}
    # frame 0 is empty: the liquid of frames 1 and 2 (all FOCUS_SAMPLES frames of a 3-frame run)
    liquid = bounds_of(np.concatenate([f.positions for f in cache]))
    framed = scene_box(boxes, [liquid])
    for name in CAMERAS:
        camera = UsdGeom.Camera(stage.GetPrimAtPath(f"/run/cameras/{name.replace('-', '_')}"))
        assert camera, name
        pose = camera_pose(name, framed, boxes.get("cup"))
        cam = camera.GetCamera(Usd.TimeCode.Default())
        world = cam.transform
        np.testing.assert_allclose(world.ExtractTranslation(), pose.position, atol=1e-9)
        forward = world.TransformDir(Gf.Vec3d(0, 0, -1))
        want = np.subtract(pose.focal_point, pose.position)
        np.testing.assert_allclose(forward, want / np.linalg.norm(want), atol=1e-9)
        assert cam.GetFieldOfView(Gf.Camera.FOVVertical) == pytest.approx(VIEW_ANGLE)
        if pose.near is not None:
            assert cam.clippingRange.min == pytest.approx(pose.near)


def test_frames_and_force_as_for_other_formats(tmp_path, capsys):
    run = make_run(tmp_path / "run")
    out = tmp_path / "out"
    argv = ["export", str(run), "--format", "usd", "--out", str(out), "--quiet"]
    assert main([*argv, "--frames", "1-2"]) == 0
    assert "usd/run.usdc" in capsys.readouterr().out
    stage = Usd.Stage.Open(str(out / "usd" / "run.usdc"))
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1.0, 2.0)
    points = stage.GetPrimAtPath("/run/particles").GetAttribute("points")
    assert points.GetTimeSamples() == [1.0, 2.0]
    del stage, points
    before = snapshot(out)
    assert main(argv) == 2
    assert "already holds an export" in capsys.readouterr().err
    assert snapshot(out) == before
    assert main([*argv, "--force"]) == 0
    stage = Usd.Stage.Open(str(out / "usd" / "run.usdc"))
    assert stage.GetStartTimeCode() == 0.0
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging left


def test_failure_part_way_leaves_nothing(tmp_path, monkeypatch):
    import errno
    import os

    from coffeesim.export import usd as usd_module
    from coffeesim.runfolder import OutputError

    run = make_run(tmp_path / "run")
    real = usd_module.UsdStageWriter.write_frame

    def full_disk(self, frame, surface):
        if frame.index == 1:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, frame, surface)

    monkeypatch.setattr(usd_module.UsdStageWriter, "write_frame", full_disk)
    with pytest.raises(OutputError, match="No space left"):
        export_run(run, tmp_path / "out", ["usd"])
    assert not (tmp_path / "out").exists()


def test_memory_does_not_grow_with_frames(tmp_path):
    """The layer is saved after every frame: what was written is on disk, not in memory."""
    from coffeesim.export.usd import UsdStageWriter
    from coffeesim.runfolder import Frame

    writer = UsdStageWriter(tmp_path / "run.usdc", 30.0, range(0, 4), 0.001, {})
    sizes = []
    rng = np.random.default_rng(0)
    for k in range(4):
        n = 1000
        frame = Frame(
            k, k / 30, rng.random((n, 3), np.float32), np.zeros((n, 3), np.float32),
            np.ones(n, np.float32), np.ones((n, 3), np.float32), np.arange(n),
        )  # fmt: skip
        writer.write_frame(frame, (np.zeros((0, 3)), np.zeros((0, 3), int), np.zeros((0, 3))))
        sizes.append((tmp_path / "run.usdc").stat().st_size)
    writer.close()
    # every frame's 1000 points (12 kB), velocities (12 kB) and more reached the file at once
    assert all(b - a > 24_000 for a, b in itertools.pairwise(sizes))


def test_missing_usd_library_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    run = make_run(tmp_path / "run")
    monkeypatch.setattr(export_driver, "_usd_available", lambda: False)
    argv = ["export", str(run), "--format", "ply,usd", "--out", str(tmp_path / "o"), "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "coffeesim[usd]" in err and "usd-core" in err
    assert not (tmp_path / "o").exists()


def test_an_array_a_later_frame_lacks_is_empty_there(tmp_path):
    run = tmp_path / "run"
    w = FrameWriter(run, "[simulation]\nparticle_spacing = 0.004\nfps = 10\n", fps=10)
    w.write_objects([box_object("cup", (0.0, -0.031, 0.0), (0.06, 0.06, 0.06), "ceramic")])
    first = frame_arrays(0, 27)
    later = {k: v for k, v in frame_arrays(1, 27).items() if k != "temperature"}
    w.write_frame(0.0, first)
    w.write_frame(0.1, later)
    w.finish("finished")
    export_run(run, tmp_path / "out", ["usd"])
    stage = Usd.Stage.Open(str(tmp_path / "out" / "usd" / "run.usdc"))
    primvars = UsdGeom.PrimvarsAPI(stage.GetPrimAtPath("/run/particles"))
    temperature = primvars.GetPrimvar("temperature")
    stored = open_cache(run)[0].extra["temperature"]  # float32, as the frame cache keeps it
    np.testing.assert_array_equal(np.asarray(temperature.Get(0)), stored)
    assert len(temperature.Get(1)) == 0  # not frame 0's values held over
    assert len(primvars.GetPrimvar("density").Get(1)) == 27


def test_a_save_usd_refuses_is_an_os_error(tmp_path):
    import shutil

    from coffeesim.export.usd import UsdStageWriter

    folder = tmp_path / "gone"
    folder.mkdir()
    writer = UsdStageWriter(folder / "run.usdc", 10.0, range(0, 2), 0.004, {})
    shutil.rmtree(folder)
    with pytest.raises(OSError, match=r"cannot save the USD stage .*run\.usdc"):
        writer.write_objects([box_object("cup", (0.0, 0.0, 0.0), (0.1, 0.1, 0.1), "glass")])


def test_stage_of_a_real_short_run(tmp_path):
    """A simulated settling espresso (its cup, machine, table and tank): every particle and
    every solid is on the stage, and the surface holds the particles."""
    from scenes import run_example_frames

    run_example_frames("still_espresso", 2, tmp_path / "run")
    cache = open_cache(tmp_path / "run")
    export_run(tmp_path / "run", None, ["usd"])
    stage = Usd.Stage.Open(str(tmp_path / "run" / "export" / "usd" / "run.usdc"))
    points = UsdGeom.Points(stage.GetPrimAtPath("/run/particles"))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/run/liquid"))
    for frame in cache:
        assert len(points.GetPointsAttr().Get(frame.index)) == frame.count > 1000
        v = np.asarray(mesh.GetPointsAttr().Get(frame.index))
        lo, hi = frame.positions.min(axis=0), frame.positions.max(axis=0)
        assert np.all(v.min(axis=0) <= lo + 0.004) and np.all(v.max(axis=0) >= hi - 0.004)
        extent = np.asarray(mesh.GetExtentAttr().Get(frame.index))
        np.testing.assert_allclose(extent, [v.min(axis=0), v.max(axis=0)], atol=1e-7)
    names = {p.GetName() for p in stage.GetPrimAtPath("/run/objects").GetChildren()}
    assert names == {o.name for o in cache.objects()} and "tank" in names


def test_usd_own_validators_find_no_error(usd_export):
    """Every validator usd-core registers (stage metadata, material bindings, shader inputs
    against their definitions, encapsulation, attribute types, ...) passes the stage."""
    validation = pytest.importorskip(
        "pxr.UsdValidation", reason="this usd-core has no UsdValidation (added in 24.11)"
    )
    _, out, _ = usd_export
    registry = validation.ValidationRegistry()
    context = validation.ValidationContext(registry.GetOrLoadAllValidators())
    errors = context.Validate(Usd.Stage.Open(str(out / "usd" / "run.usdc")))
    assert [f"{e.GetName()}: {e.GetMessage()}" for e in errors] == []
