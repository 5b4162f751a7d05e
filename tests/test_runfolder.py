"""The run folder: writing and reading it, what run.json says for readers, and a run written
by an earlier coffeesim (tests/data/run_format1) opening as it did."""

import errno
import json
import os
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from coffeesim.geometry.solids import SceneObject
from coffeesim.runfolder import FrameWriter, OutputError, RunCache, frame_filename, open_cache

SCENE = '[simulation]\nsolver = "dfsph"\nfps = 30\n# ünïcode comment\n'


def make_arrays(n=5, seed=0, **extra):
    rng = np.random.default_rng(seed)
    arrays = {
        "positions": rng.normal(size=(n, 3)),
        "velocities": rng.normal(size=(n, 3)),
        "densities": 1000.0 + rng.normal(size=n),
        "colors": rng.uniform(size=(n, 3)),
        "ids": np.arange(n, dtype=np.int64) + 100,
    }
    arrays.update(extra)
    return arrays


def write_run(run_dir, n_frames=3, n=5, force=False):
    w = FrameWriter(run_dir, SCENE, fps=30, force=force)
    for k in range(n_frames):
        w.write_frame(k / 30, make_arrays(n, seed=k))
    w.finish("finished", "done", steps=42)
    return w


def test_round_trip(tmp_path):
    arrays = make_arrays(7)
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    assert w.frame_count == 0
    assert w.write_frame(0.0, arrays) == 0
    assert w.frame_count == 1
    w.finish("finished")

    cache = open_cache(tmp_path / "run")
    assert isinstance(cache, RunCache)
    assert cache.scene_toml == SCENE
    assert len(cache) == 1
    f = cache[0]
    assert f.index == 0
    assert f.time == 0.0
    assert f.count == 7
    for name in ("positions", "velocities", "densities", "colors"):
        got = getattr(f, name)
        assert got.dtype == np.float32
        np.testing.assert_array_equal(got, arrays[name].astype(np.float32))
    assert f.ids.dtype == np.int64
    np.testing.assert_array_equal(f.ids, arrays["ids"])
    assert dict(f.extra) == {}


def test_files_and_run_json(tmp_path):
    run = tmp_path / "run"
    write_run(run, n_frames=2, n=4)
    assert (run / "scene.toml").read_text(encoding="utf-8") == SCENE
    assert sorted(os.listdir(run / "frames")) == ["000000.npz", "000001.npz"]
    info = json.loads((run / "run.json").read_text())
    assert info["format"] == "coffeesim-run"
    assert info["version"] == 1
    assert info["fps"] == 30.0
    assert info["frame_count"] == 2
    assert info["particle_count"] == 4
    assert info["status"] == "finished"
    assert info["message"] == "done"
    assert info["steps"] == 42
    assert info["timings"]["wall_s"] >= 0.0
    assert open_cache(run).info == info


def test_run_json_status_while_running_and_update(tmp_path):
    run = tmp_path / "run"
    w = FrameWriter(run, SCENE, fps=24)
    assert json.loads((run / "run.json").read_text())["status"] == "running"
    cache = open_cache(run)  # a freshly started run opens with no frames
    assert len(cache) == 0
    w.update(timings={"setup_s": 1.5}, dt_mean=np.float64(1e-4), notes=np.array([1, 2]))
    info = json.loads((run / "run.json").read_text())
    assert info["timings"]["setup_s"] == 1.5
    assert "started_unix" in info["timings"]  # dicts merge one level deep
    assert info["dt_mean"] == 1e-4
    assert info["notes"] == [1, 2]
    w.write_frame(0.0, make_arrays())
    assert cache.refresh()["frame_count"] == 1
    w.finish("cancelled", "stopped by user")
    assert cache.refresh()["status"] == "cancelled"
    with pytest.raises(ValueError):
        w.finish("weird")
    with pytest.raises(RuntimeError):
        w.write_frame(1.0, make_arrays())


def test_extra_arrays(tmp_path):
    fractions = np.random.default_rng(1).uniform(size=(5, 2))
    temperature = np.linspace(330.0, 350.0, 5)
    liquid = np.array([0, 1, 1, 0, 2], dtype=np.int32)
    flags = np.array([True, False, True, True, False])
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    w.write_frame(
        0.5,
        make_arrays(fractions=fractions, temperature=temperature, liquid=liquid, flags=flags),
    )
    f = open_cache(tmp_path / "run")[0]
    assert set(f.extra) == {"fractions", "temperature", "liquid", "flags"}
    assert f.extra["fractions"].dtype == np.float32
    np.testing.assert_array_equal(f.extra["fractions"], fractions.astype(np.float32))
    np.testing.assert_array_equal(f.extra["temperature"], temperature.astype(np.float32))
    assert f.extra["liquid"].dtype == np.int32
    np.testing.assert_array_equal(f.extra["liquid"], liquid)
    assert f.extra["flags"].dtype == np.bool_
    np.testing.assert_array_equal(f.extra["flags"], flags)
    with pytest.raises(TypeError):
        f.extra["new"] = np.zeros(1)  # the mapping itself is read-only


def test_frames_appear_in_order(tmp_path):
    run = tmp_path / "run"
    w = FrameWriter(run, SCENE, fps=30)
    cache = open_cache(run)
    times = [0.0, 1 / 30, 2 / 30, 3 / 30]
    for k, t in enumerate(times):
        assert w.write_frame(t, make_arrays(seed=k)) == k
        assert len(cache) == k + 1  # re-scanned on each call
    np.testing.assert_array_equal(cache.times(), times)
    frames = list(cache)
    assert [f.index for f in frames] == [0, 1, 2, 3]
    assert [f.time for f in frames] == times
    for k, f in enumerate(frames):
        np.testing.assert_array_equal(f.positions, make_arrays(seed=k)["positions"].astype("f4"))


def test_arrays_are_read_only(tmp_path):
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    w.write_frame(0.0, make_arrays(temperature=np.ones(5)))
    f = open_cache(tmp_path / "run")[0]
    for arr in (f.positions, f.velocities, f.densities, f.colors, f.ids, f.extra["temperature"]):
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr[0] = 0
    with pytest.raises(AttributeError):
        f.time = 3.0  # frozen dataclass


def test_byte_identical_frames(tmp_path):
    extra = {"temperature": np.linspace(300, 360, 5), "liquid": np.arange(5, dtype=np.int16)}
    for name in ("a", "b"):
        w = FrameWriter(tmp_path / name, SCENE, fps=30)
        for k in range(3):
            w.write_frame(k * 0.1, make_arrays(seed=k, **extra))
        w.finish("finished")
    for k in range(3):
        fa = (tmp_path / "a" / "frames" / frame_filename(k)).read_bytes()
        fb = (tmp_path / "b" / "frames" / frame_filename(k)).read_bytes()
        assert fa == fb
    # a plain npz that np.load reads, entries in sorted order with a fixed timestamp
    with zipfile.ZipFile(tmp_path / "a" / "frames" / "000000.npz") as zf:
        names = zf.namelist()
        assert names == sorted(names)
        assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}
    with np.load(tmp_path / "a" / "frames" / "000001.npz") as npz:
        assert float(npz["time"]) == 0.1
        assert int(npz["index"]) == 1
        assert npz["time"].dtype == np.float64


def test_input_order_and_dtype_do_not_change_bytes(tmp_path):
    a = make_arrays()
    b = {k: a[k] for k in reversed(list(a))}
    b["positions"] = np.asfortranarray(a["positions"].astype(">f8"))
    FrameWriter(tmp_path / "a", SCENE, fps=30).write_frame(0.0, a)
    FrameWriter(tmp_path / "b", SCENE, fps=30).write_frame(0.0, b)
    assert (tmp_path / "a/frames/000000.npz").read_bytes() == (
        tmp_path / "b/frames/000000.npz"
    ).read_bytes()


def test_bad_frame_input(tmp_path):
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    arrays = make_arrays()
    del arrays["colors"]
    with pytest.raises(ValueError, match="colors"):
        w.write_frame(0.0, arrays)
    with pytest.raises(ValueError, match="densities"):
        w.write_frame(0.0, make_arrays(densities=np.ones(4)))
    with pytest.raises(TypeError, match="ids"):
        w.write_frame(0.0, make_arrays(ids=np.arange(5.0)))
    with pytest.raises(ValueError, match="reserved"):
        w.write_frame(0.0, make_arrays(time=np.ones(5)))
    assert w.frame_count == 0
    assert os.listdir(tmp_path / "run" / "frames") == []
    with pytest.raises(ValueError):
        FrameWriter(tmp_path / "run2", SCENE, fps=0)


def test_refuses_earlier_run_without_force(tmp_path):
    run = tmp_path / "run"
    write_run(run, n_frames=3)
    before = {p.name: p.read_bytes() for p in (run / "frames").iterdir()}
    with pytest.raises(OutputError, match=r"holds 3 frames of an earlier run.*--force"):
        FrameWriter(run, "[other]\n", fps=30)
    # nothing was touched
    assert {p.name: p.read_bytes() for p in (run / "frames").iterdir()} == before
    assert (run / "scene.toml").read_text(encoding="utf-8") == SCENE
    assert json.loads((run / "run.json").read_text())["status"] == "finished"


def test_refuses_run_json_without_frames(tmp_path):
    run = tmp_path / "run"
    FrameWriter(run, SCENE, fps=30)
    with pytest.raises(OutputError, match="earlier run"):
        FrameWriter(run, SCENE, fps=30)


def test_force_replaces_earlier_run(tmp_path):
    run = tmp_path / "run"
    write_run(run, n_frames=5)
    (run / "preview.mp4").write_bytes(b"the old run's video")
    (run / "export").mkdir()
    (run / "export" / "frame_000000.ply").write_bytes(b"old")
    (run / "notes.txt").write_text("mine")
    w = FrameWriter(run, "[new]\n", fps=60, force=True)
    assert os.listdir(run / "frames") == []  # old frames gone
    # ... and what was made from them; the user's own files stay.
    assert sorted(os.listdir(run)) == ["frames", "notes.txt", "run.json", "scene.toml"]
    assert open_cache(run).scene_toml == "[new]\n"
    w.write_frame(0.0, make_arrays(n=2))
    cache = open_cache(run)
    assert len(cache) == 1
    assert cache.info["fps"] == 60.0
    assert cache.info["status"] == "running"
    assert cache[0].count == 2


def test_existing_empty_or_unrelated_folder_is_fine(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "notes.txt").write_text("keep me")
    FrameWriter(run, SCENE, fps=30).write_frame(0.0, make_arrays())
    assert (run / "notes.txt").read_text() == "keep me"


def test_run_dir_is_a_file(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    with pytest.raises(OutputError, match=r"cannot write to .*afile.*file"):
        FrameWriter(afile, SCENE, fps=30)
    assert afile.read_text() == "x"


def test_unwritable_location_under_a_file(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    with pytest.raises(OutputError, match=r"cannot write to .*run"):
        FrameWriter(afile / "run", SCENE, fps=30)
    assert afile.read_text() == "x"


def test_read_only_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as root: chmod does not stop writes")
        with pytest.raises(OutputError, match="cannot write to"):
            FrameWriter(ro / "run", SCENE, fps=30)
        with pytest.raises(OutputError, match="cannot write to"):
            FrameWriter(ro, SCENE, fps=30)
        assert os.listdir(ro) == []
    finally:
        ro.chmod(0o755)


def _failing_write_array(real):
    calls = {"n": 0}

    def write_array(fp, array, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:  # fail part-way through the frame, after some bytes went out
            fp.write(b"\x93NUMPY partial")
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fp, array, *args, **kwargs)

    return write_array


def test_write_failure_leaves_no_partial_frame(tmp_path, monkeypatch):
    run = tmp_path / "run"
    w = FrameWriter(run, SCENE, fps=30)
    w.write_frame(0.0, make_arrays(seed=0))
    w.write_frame(0.1, make_arrays(seed=1))
    before = {p.name: p.read_bytes() for p in (run / "frames").iterdir()}

    real = np.lib.format.write_array
    monkeypatch.setattr(np.lib.format, "write_array", _failing_write_array(real))
    with pytest.raises(OutputError, match=r"000002\.npz.*No space left on device"):
        w.write_frame(0.2, make_arrays(seed=2))
    monkeypatch.undo()

    assert {p.name: p.read_bytes() for p in (run / "frames").iterdir()} == before
    assert sorted(os.listdir(run / "frames")) == ["000000.npz", "000001.npz"]
    assert w.frame_count == 2
    cache = open_cache(run)
    assert len(cache) == 2
    assert cache.info["frame_count"] == 2
    np.testing.assert_array_equal(cache[1].positions, make_arrays(seed=1)["positions"].astype("f4"))
    # the writer carries on with the same index after the failure
    assert w.write_frame(0.2, make_arrays(seed=2)) == 2
    assert len(cache) == 3


def test_interrupt_during_write_leaves_no_temp_file(tmp_path, monkeypatch):
    run = tmp_path / "run"
    w = FrameWriter(run, SCENE, fps=30)

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(np.lib.format, "write_array", interrupt)
    with pytest.raises(KeyboardInterrupt):
        w.write_frame(0.0, make_arrays())
    assert os.listdir(run / "frames") == []
    assert w.frame_count == 0


def test_replace_failure_cleans_up(tmp_path, monkeypatch):
    run = tmp_path / "run"
    w = FrameWriter(run, SCENE, fps=30)

    def failing_replace(src, dst):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(OutputError, match=r"000000\.npz: Input/output error"):
        w.write_frame(0.0, make_arrays())
    monkeypatch.undo()
    assert os.listdir(run / "frames") == []


def test_context_manager_marks_failure(tmp_path):
    run = tmp_path / "run"
    with pytest.raises(ZeroDivisionError), FrameWriter(run, SCENE, fps=30) as w:
        w.write_frame(0.0, make_arrays())
        1 / 0  # noqa: B018
    info = open_cache(run).info
    assert info["status"] == "failed"
    assert "ZeroDivisionError" in info["message"]


def test_open_cache_missing_dir(tmp_path):
    with pytest.raises(OutputError, match="no run folder"):
        open_cache(tmp_path / "nope")


def test_open_cache_not_a_run(tmp_path):
    d = tmp_path / "d"
    d.mkdir()
    with pytest.raises(OutputError, match=r"not a coffeesim run.*run\.json"):
        open_cache(d)
    (d / "run.json").write_text(json.dumps({"format": "coffeesim-run", "version": 1}))
    with pytest.raises(OutputError, match=r"not a coffeesim run.*frames"):
        open_cache(d)
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputError, match="not a run folder"):
        open_cache(f)


def test_open_cache_corrupt_run_json(tmp_path):
    run = tmp_path / "run"
    write_run(run, n_frames=1)
    (run / "run.json").write_text("{ not json")
    with pytest.raises(OutputError, match=r"cannot read .*run\.json"):
        open_cache(run)
    (run / "run.json").write_text("[1, 2]")
    with pytest.raises(OutputError, match=r"run\.json"):
        open_cache(run)
    (run / "run.json").write_text(json.dumps({"format": "coffeesim-run", "version": 99}))
    with pytest.raises(OutputError, match="newer"):
        open_cache(run)


def test_corrupt_frame_file(tmp_path):
    run = tmp_path / "run"
    write_run(run, n_frames=3)
    bad = run / "frames" / "000001.npz"
    bad.write_bytes(b"this is not a zip file")
    cache = open_cache(run)
    assert len(cache) == 3
    cache[0]
    with pytest.raises(OutputError, match=r"000001\.npz"):
        cache[1]
    with pytest.raises(OutputError, match=r"000001\.npz"):
        list(cache)
    with pytest.raises(OutputError, match=r"000001\.npz"):
        cache.times()
    # a valid npz without the frame arrays
    np.savez(bad, positions=np.zeros((1, 3)))
    with pytest.raises(OutputError, match=r"000001\.npz.*missing"):
        cache[1]


def test_len_ignores_temp_and_other_files(tmp_path):
    run = tmp_path / "run"
    write_run(run, n_frames=2)
    frames = run / "frames"
    (frames / ".000002.npz.1234abcd.tmp").write_bytes(b"partial")
    (frames / "000002.npz.tmp").write_bytes(b"partial")
    (frames / "notes.npz").write_bytes(b"x")
    (frames / "12.npz").write_bytes(b"x")
    cache = open_cache(run)
    assert len(cache) == 2
    assert [f.index for f in cache] == [0, 1]
    assert len(cache.times()) == 2


def test_negative_and_out_of_range_indexing(tmp_path):
    run = tmp_path / "run"
    write_run(run, n_frames=3)
    cache = open_cache(run)
    assert cache[-1].index == 2
    assert cache[-3].index == 0
    assert cache[np.int64(1)].index == 1
    with pytest.raises(IndexError):
        cache[3]
    with pytest.raises(IndexError):
        cache[-4]
    with pytest.raises(TypeError):
        cache[0:2]


def test_objects_round_trip(tmp_path):
    import trimesh

    box = trimesh.creation.box(extents=(0.1, 0.2, 0.3))
    cup = trimesh.creation.cylinder(radius=0.03, height=0.05)
    objects = [
        SceneObject("cup", "models/my cup.obj", "glass", cup.vertices, cup.faces),
        SceneObject("table", "plane", "wood", box.vertices, box.faces),
    ]
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    w.write_objects(objects)
    w.write_frame(0.0, make_arrays())
    w.finish("finished")
    back = open_cache(tmp_path / "run").objects()
    assert [(o.name, o.model, o.material) for o in back] == [
        ("cup", "models/my cup.obj", "glass"),
        ("table", "plane", "wood"),
    ]
    for a, b in zip(objects, back, strict=True):
        np.testing.assert_allclose(b.vertices, a.vertices, rtol=0, atol=1e-7)  # float32
        np.testing.assert_array_equal(b.faces, a.faces)
    # A run replaced with --force loses the old objects with its frames.
    FrameWriter(tmp_path / "run", SCENE, fps=30, force=True).finish("cancelled")
    assert open_cache(tmp_path / "run").objects() == []


def test_objects_are_checked(tmp_path):
    v, f = np.zeros((3, 3)), np.array([[0, 1, 2]])
    with pytest.raises(ValueError, match="identifier"):
        SceneObject("../cup", "x", "glass", v, f)
    with pytest.raises(ValueError, match="material"):
        SceneObject("cup", "x", "chocolate", v, f)
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    with pytest.raises(ValueError, match="unique"):
        w.write_objects([SceneObject("cup", "x", "glass", v, f)] * 2)
    w.write_objects([SceneObject("cup", "x", "glass", v, f)])
    (tmp_path / "run" / "objects" / "cup.ply").write_bytes(b"ply\nnot really")
    with pytest.raises(OutputError, match="cannot read the objects"):
        open_cache(tmp_path / "run").objects()


# -- what run.json says for readers ------------------------------------------------------------


def _box(name="cup", material="glass"):
    import trimesh

    box = trimesh.creation.box(extents=(0.06, 0.08, 0.06))
    return SceneObject(name, "box", material, box.vertices, box.faces)


def test_run_json_describes_the_run(tmp_path):
    run = tmp_path / "run"
    w = FrameWriter(run, SCENE, fps=30)
    w.write_objects([_box("cup", "glass"), _box("table", "wood")])
    w.describe(0.0025, [65.0, 60.0, 50.0, 22.0])
    n = 4
    w.write_frame(0.0, make_arrays(n, temperature=np.full(n, 60.0), fraction_milk=np.zeros(n)))
    w.finish("finished")
    info = json.loads((run / "run.json").read_text())
    assert info["particle_spacing"] == 0.0025
    assert info["temperature_span"] == [22.0, 65.0]
    assert info["fields"] == {
        "colors": [3], "densities": [], "fraction_milk": [], "ids": [], "positions": [3],
        "temperature": [], "velocities": [3],
    }  # fmt: skip
    assert info["objects"] == [
        {"name": "cup", "model": "box", "material": "glass", "file": "objects/cup.ply"},
        {"name": "table", "model": "box", "material": "wood", "file": "objects/table.ply"},
    ]
    # The reader answers from run.json alone: neither the scene nor objects.json is read.
    (run / "objects" / "objects.json").unlink()
    (run / "scene.toml").write_text("not = [a scene", encoding="utf-8")
    cache = open_cache(run)
    assert cache.spacing == 0.0025
    assert cache.fps == 30.0
    assert cache.temperature_span == (22.0, 65.0)
    assert cache.fields["positions"] == (3,) and cache.fields["temperature"] == ()
    assert [(o.name, o.material) for o in cache.objects()] == [("cup", "glass"), ("table", "wood")]


def test_run_without_heat_has_no_temperature_span(tmp_path):
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    w.describe(0.004)
    w.write_frame(0.0, make_arrays())
    cache = open_cache(tmp_path / "run")
    assert cache.temperature_span is None
    assert cache.info["temperature_span"] is None
    assert "temperature" not in cache.fields


def test_fields_gather_every_frames_arrays(tmp_path):
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    w.write_frame(0.0, make_arrays(3))
    w.write_frame(0.1, make_arrays(3, wet=np.ones(3, dtype=bool)))
    assert open_cache(tmp_path / "run").fields["wet"] == ()


def test_description_is_checked(tmp_path):
    w = FrameWriter(tmp_path / "run", SCENE, fps=30)
    with pytest.raises(ValueError, match="particle_spacing must be a positive"):
        w.describe(0.0)
    with pytest.raises(ValueError, match="temperatures must be finite"):
        w.describe(0.004, [20.0, float("nan")])
    with pytest.raises(ValueError, match="temperatures must be finite"):
        w.describe(0.004, [])
    for key in ("particle_spacing", "temperature_span", "fields", "objects"):
        with pytest.raises(ValueError, match=f"{key}.*set by the run folder's writer"):
            w.update(**{key: 1})


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("fps", "fast", "fps must be a positive number"),
        ("fps", 0, "fps must be a positive number"),
        ("particle_spacing", -0.001, "particle_spacing must be a positive number of m"),
        ("particle_spacing", True, "particle_spacing must be a positive number of m"),
        ("temperature_span", [60.0], r"temperature_span must be null or \[low, high\]"),
        ("temperature_span", [60.0, 20.0], r"temperature_span must be null or \[low, high\]"),
        ("fields", {"positions": "3"}, "fields must map each array's name"),
        ("fields", [], "fields must map each array's name"),
        ("objects", [{"name": "cup"}], "objects must be a list of"),
        ("objects", {}, "objects must be a list of"),
    ],
)
def test_corrupt_description_is_one_line_naming_the_field(tmp_path, key, value, message):
    run = tmp_path / "run"
    write_run(run, n_frames=1)
    info = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**info, key: value}))
    with pytest.raises(OutputError, match=rf"cannot read .*run\.json: {message}") as err:
        open_cache(run)
    assert "\n" not in str(err.value)


# -- a run written by an earlier coffeesim -------------------------------------------------------

FORMAT1 = Path(__file__).parent / "data" / "run_format1"
"""Written by coffeesim before run.json described the run (no spacing, temperature span,
fields or objects in it): a tiny latte (espresso in an espresso cup, a milk pour starting,
heat on, 4 mm spacing) of 2 frames, with the cup and the table in objects/."""


def test_format1_run_opens_with_the_same_arrays():
    cache = open_cache(FORMAT1)
    assert "particle_spacing" not in cache.info  # the point of this run
    assert len(cache) == 2 and cache.status == "finished" and cache.fps == 30.0
    for frame in cache:
        with np.load(FORMAT1 / "frames" / frame_filename(frame.index)) as raw:
            assert frame.time == float(raw["time"])
            for name in ("positions", "velocities", "densities", "colors", "ids"):
                np.testing.assert_array_equal(getattr(frame, name), raw[name], strict=True)
            extra = {"fraction_espresso", "fraction_milk", "temperature"}
            assert set(frame.extra) == extra
            for name in extra:
                np.testing.assert_array_equal(frame.extra[name], raw[name], strict=True)
            state = cache.state(frame.index)
            for name, value in state.items():
                np.testing.assert_array_equal(value, raw["state__" + name], strict=True)
    # What run.json does not say, the reader learns from the scene, frame 0 and objects.json.
    assert cache.spacing == 0.004
    assert cache.temperature_span == (22.0, 65.0)  # the air; the espresso
    assert cache.fields == {
        "positions": (3,), "velocities": (3,), "densities": (), "colors": (3,), "ids": (),
        "fraction_espresso": (), "fraction_milk": (), "temperature": (),
    }  # fmt: skip
    objects = cache.objects()
    assert [(o.name, o.model, o.material) for o in objects] == [
        ("cup", "espresso-cup", "ceramic"), ("table", "plane", "wood"),
    ]  # fmt: skip
    assert all(len(o.faces) for o in objects)


def test_format1_run_exports(tmp_path):
    from plyfile import PlyData

    from coffeesim.export import export_run

    result = export_run(FORMAT1, tmp_path / "export", ["ply", "obj"])
    assert result.frames == range(2)
    cache = open_cache(FORMAT1)
    vertex = PlyData.read(str(tmp_path / "export" / "ply" / "frame_000001.ply"))["vertex"]
    got = np.column_stack([vertex["x"], vertex["y"], vertex["z"]])
    np.testing.assert_array_equal(got, cache[1].positions)
    assert (tmp_path / "export" / "obj" / "frame_000001.obj").stat().st_size > 0
    manifest = json.loads((tmp_path / "export" / "export.json").read_text())
    assert manifest["formats"]["obj"]["particle_spacing"] == 0.004


def test_format1_run_whose_scene_cannot_be_read(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(FORMAT1, run)
    (run / "scene.toml").write_text("[simulation]\nparticle_spacing = 'fine'\n")
    cache = open_cache(run)  # the frames still open
    assert len(cache) == 2
    with pytest.raises(OutputError, match=r"run\.json has no particle_spacing and its scene"):
        _ = cache.spacing


def test_format1_run_resumed_gains_the_description(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(FORMAT1, run)
    w = FrameWriter.resume(run)
    assert w.frame_count == 2
    w.describe(0.004, [65.0, 60.0, 50.0, 22.0])
    w.finish("finished")
    info = json.loads((run / "run.json").read_text())
    assert info["particle_spacing"] == 0.004 and info["temperature_span"] == [22.0, 65.0]
    assert open_cache(run).objects()[0].name == "cup"  # still from objects/objects.json


@pytest.mark.parametrize("command", ["export", "render"])
def test_cli_on_a_corrupt_run_json_is_one_line_exit_2(tmp_path, capsys, command):
    from coffeesim.cli import main

    run = tmp_path / "run"
    shutil.copytree(FORMAT1, run)
    info = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**info, "particle_spacing": "fine"}))
    argv = [command, str(run), "--out", str(tmp_path / "out"), "--quiet"]
    argv[2:2] = ["--format", "ply"] if command == "export" else []
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "particle_spacing must be a positive number" in err
    assert not (tmp_path / "out").exists()
