"""The renderer: pictures show the liquid where the liquid is and the cup where the cup is,
and videos, GIFs and stills come out whole (or not at all)."""

import numpy as np
import pytest

from coffeesim.cli import main
from coffeesim.geometry.sampling import cavity_lattice
from coffeesim.render import RenderError, SceneView, render_run
from coffeesim.render.scene_view import COLOUR_BAR
from coffeesim.runfolder import FrameWriter, open_cache
from coffeesim.scene import default_scene, scene_to_toml
from coffeesim.sim.world import build_world, scene_objects

SPACING = 0.002
ESPRESSO = (0.06, 0.02, 0.006)  # linear RGB: a dark espresso brown


def _scene(cup="espresso-cup"):
    scene = default_scene()
    return scene.model_copy(
        update={
            "simulation": scene.simulation.model_copy(update={"particle_spacing": SPACING}),
            "machine": scene.machine.model_copy(update={"model": "none"}),
            "cup": scene.cup.model_copy(update={"model": cup, "position": (0.0, 0.0, 0.0)}),
            "pour": (),
        }
    )


def make_run(path, cup="espresso-cup", frames=3, finish=True, objects=True, temperature=None):
    """A run folder with a cup half full of still liquid (no simulation needed); temperature:
    a function of the positions giving each particle's [°C], stored as frames' temperature."""
    scene = _scene(cup)
    world = build_world(scene)
    lattice = cavity_lattice(world.cup.mesh, SPACING)
    n = round(0.5 * world.cup.capacity_ml * 1e-6 / SPACING**3)
    x = lattice[:n]
    w = FrameWriter(path, scene_to_toml(scene), fps=10)
    if objects:
        w.write_objects(scene_objects(scene, world))
    for k in range(frames):
        arrays = {
            "positions": x + np.array([0.0, 0.0005 * k, 0.0]),
            "velocities": np.zeros_like(x),
            "densities": np.full(n, 1000.0),
            "colors": np.tile(ESPRESSO, (n, 1)),
            "ids": np.arange(n),
        }
        if temperature is not None:
            arrays["temperature"] = temperature(x)
        w.write_frame(k / 10, arrays)
    if finish:
        w.finish("finished")
    return path, world, x


@pytest.fixture(scope="module")
def cup_run(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("render") / "run")


def _look(run_dir, world, camera, size=(640, 360)):
    cache = open_cache(run_dir)
    view = SceneView(size=size)
    view.show_objects(cache.objects(), SPACING)
    frame = cache[0]
    view.frame_scene()
    view.set_camera(camera)
    view.show_frame(frame.positions, frame.colors, time=frame.time)
    return view, view.image()


def _patch(img, px, r=3):
    col, row = px
    return img[row - r : row + r + 1, col - r : col + r + 1].reshape(-1, 3).astype(float)


def test_liquid_and_cup_are_where_they_are(cup_run):
    run_dir, world, x = cup_run
    view, img = _look(run_dir, world, "close-up")
    assert img.shape == (360, 640, 3) and img.dtype == np.uint8
    # The top of the liquid in the middle of the cup, seen from above: espresso brown.
    top = [0.0, float(x[:, 1].max()), 0.0]
    liquid = _patch(img, view.world_to_pixel(top)).mean(axis=0)
    assert liquid.max() < 110, liquid  # dark
    assert liquid[0] > liquid[1] > liquid[2], liquid  # brown: red over green over blue
    # The outside of the cup wall facing the camera, half-way up: off-white ceramic.
    lo, hi = world.cup.mesh.bounds
    rim_r = 0.5 * (hi[0] - lo[0])
    d = np.array([0.45, 0.0, 1.0]) / np.linalg.norm([0.45, 0.0, 1.0])
    wall = d * 0.8 * rim_r + [0.0, 0.5 * hi[1], 0.0]
    ceramic = _patch(img, view.world_to_pixel(wall)).mean(axis=0)
    assert ceramic.min() > liquid.max() + 40, (ceramic, liquid)  # much lighter
    assert np.ptp(ceramic) < 30, ceramic  # nearly grey-white, not coloured
    view.close()


def test_glass_shows_the_liquid_through_it(tmp_path):
    run_dir, world, x = make_run(tmp_path / "run", cup="glass")
    view, img = _look(run_dir, world, "front")
    # Looking at the glass from the front, half-way up the liquid: the liquid's brown.
    mid = [0.0, float(np.median(x[:, 1])), 0.0]
    seen = _patch(img, view.world_to_pixel(mid)).mean(axis=0)
    assert seen[0] > seen[2] + 10, seen
    assert seen.max() < 170, seen
    # Above the liquid, the glass shows the background through it: light, not brown.
    hi = world.cup.mesh.bounds[1]
    above = [0.0, float(x[:, 1].max()) + 0.6 * (hi[1] - x[:, 1].max()), 0.0]
    clear = _patch(img, view.world_to_pixel(above)).mean(axis=0)
    assert clear.min() > seen.max(), (clear, seen)
    view.close()


def test_particles_are_drawn_at_their_size(cup_run):
    # A particle's sphere is PARTICLE_SIZE spacings across on screen, whatever the camera.
    from coffeesim.render.scene_view import PARTICLE_SIZE

    run_dir, _, _ = cup_run
    cache = open_cache(run_dir)
    view = SceneView(size=(640, 360))
    view.show_objects(cache.objects(), SPACING)
    view.frame_scene([np.array([[-0.05, 0.0, -0.05], [0.05, 0.1, 0.05]])])
    sizes = []
    for camera in ("close-up", "front"):
        view.set_camera(camera)
        focus = np.asarray(view.plotter.camera.focal_point)
        a = np.asarray(view.world_to_pixel(focus))
        b = np.asarray(view.world_to_pixel(focus + np.array([0.01, 0.0, 0.0])))
        px_per_m = (
            np.linalg.norm(b - a)
            / 0.01
            / np.linalg.norm(np.cross([1.0, 0.0, 0.0], view.plotter.camera.direction))
        )
        sizes.append((view._point_size(), PARTICLE_SIZE * SPACING * px_per_m))
    view.close()
    (near, want_near), (far, want_far) = sizes
    assert near > 1.5 * far  # the close-up is much closer than the scene view
    assert near == pytest.approx(want_near, rel=0.1)
    assert far == pytest.approx(want_far, rel=0.1)


def test_mp4_gif_and_stills(cup_run, tmp_path):
    import imageio.v3 as iio

    run_dir, _, _ = cup_run
    done = []
    (mp4,) = render_run(
        run_dir, tmp_path / "a.mp4", size=(320, 180), progress=lambda d, t: done.append((d, t))
    )
    assert done == [(1, 3), (2, 3), (3, 3)]
    video = iio.imread(mp4, plugin="pyav") if _has_pyav() else None
    meta = iio.immeta(mp4, plugin="FFMPEG") if video is None else {}
    if video is not None:
        assert video.shape[:3] == (3, 180, 320)
    else:
        assert tuple(meta["size"]) == (320, 180)
        frames = list(iio.imiter(mp4, plugin="FFMPEG"))
        assert len(frames) == 3 and frames[0].shape == (180, 320, 3)
    (gif,) = render_run(run_dir, tmp_path / "a.gif", size=(160, 90), frames=range(1, 3))
    g = iio.imread(gif, index=None)
    assert g.shape[0] == 2 and g.shape[1:3] == (90, 160)
    stills = render_run(run_dir, tmp_path / "stills", size=(160, 90), frames=range(0, 2))
    assert [p.name for p in stills] == ["frame_000000.png", "frame_000001.png"]
    (one,) = render_run(run_dir, tmp_path / "one.png", size=(160, 90), frames=range(2, 3))
    assert one.name == "one.png" and iio.imread(one).shape == (90, 160, 3)
    named = render_run(run_dir, tmp_path / "s.png", size=(160, 90), frames=range(1, 3))
    assert [p.name for p in named] == ["s_000001.png", "s_000002.png"]
    assert not list(tmp_path.rglob("*.tmp*"))


def _has_pyav():
    try:
        import av  # noqa: F401
    except ImportError:
        return False
    return True


def test_partial_run_renders_its_frames(tmp_path):
    run_dir, _, _ = make_run(tmp_path / "run", frames=2, finish=False)
    assert open_cache(run_dir).status == "running"
    stills = render_run(run_dir, tmp_path / "s", size=(160, 90))
    assert len(stills) == 2


def test_run_without_stored_objects_renders_its_liquid_alone(tmp_path):
    """A run made before solids were stored: its scene is not rebuilt (the renderer reads the
    run folder alone), so the picture holds the liquid only."""
    run_dir, _, _ = make_run(tmp_path / "run", frames=1, objects=False)
    assert open_cache(run_dir).objects() == []
    (still,) = render_run(run_dir, tmp_path / "still.png", size=(160, 90))
    assert still.is_file()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"output": "x.avi"}, "must end in .mp4, .gif or .png"),
        ({"camera": "fisheye"}, "camera must be one of"),
        ({"view": "voxels"}, "view must be one of"),
        ({"size": (8, 8)}, "size must be between"),
        ({"size": (321, 180)}, "MP4's size must be even"),
        ({"frames": range(2, 9)}, "holds frames 0-2"),
        ({"fps": 0.0}, "fps must be positive"),
    ],
)
def test_bad_requests_are_refused(cup_run, tmp_path, kwargs, message):
    run_dir, _, _ = cup_run
    args = {"output": tmp_path / "v.mp4", **kwargs}
    output = args.pop("output")
    with pytest.raises(RenderError, match=message):
        render_run(run_dir, tmp_path / output if isinstance(output, str) else output, **args)
    assert not any(tmp_path.iterdir())


def test_not_a_run_and_empty_run(tmp_path):
    with pytest.raises(RenderError, match="no run folder"):
        render_run(tmp_path / "nope", tmp_path / "v.mp4")
    w = FrameWriter(tmp_path / "empty", scene_to_toml(_scene()), fps=10)
    w.finish("cancelled")
    with pytest.raises(RenderError, match="holds no frames yet"):
        render_run(tmp_path / "empty", tmp_path / "v.mp4")


def test_interrupted_render_keeps_the_earlier_video(cup_run, tmp_path):
    run_dir, _, _ = cup_run
    out = tmp_path / "v.mp4"
    out.write_bytes(b"an earlier, good video")

    def stop(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render_run(run_dir, out, size=(160, 90), progress=stop)
    assert out.read_bytes() == b"an earlier, good video"
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]


def test_unwritable_output(cup_run, tmp_path):
    run_dir, _, _ = cup_run
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(RenderError, match="cannot write"):
        render_run(run_dir, blocker / "v.mp4", size=(160, 90))


def test_cli_render(cup_run, tmp_path, capsys):
    run_dir, _, _ = cup_run
    out = tmp_path / "v.gif"
    assert main(["render", str(run_dir), "--out", str(out), "--size", "160x90", "--quiet"]) == 0
    assert out.is_file()
    assert "rendered frames 0-2 (3)" in capsys.readouterr().out
    assert main(["render", str(run_dir), "--frames", "5-", "--quiet"]) == 2
    assert "the run holds frames 0-2" in capsys.readouterr().err
    assert main(["render", str(tmp_path / "nope"), "--quiet"]) == 2
    assert "no run folder" in capsys.readouterr().err
    assert main(["render", str(run_dir), "--out", str(tmp_path / "v.webm"), "--quiet"]) == 2
    assert "must end in .mp4" in capsys.readouterr().err


def _hot_centre(x):
    """80 °C within 1 cm of the cup's axis, 30 °C outside it [°C]."""
    return np.where(np.hypot(x[:, 0], x[:, 2]) < 0.01, 80.0, 30.0)


@pytest.mark.parametrize("view", ["particles", "surface"])
def test_colour_by_temperature_with_a_colour_bar(tmp_path, view):
    import imageio.v2 as imageio

    run_dir, _, x = make_run(tmp_path / "run", temperature=_hot_centre)
    (still,) = render_run(
        run_dir, tmp_path / "t.png", frames=range(1), size=(640, 360), camera="close-up",
        view=view, color_by="temperature",
    )  # fmt: skip
    img = imageio.imread(still)[..., :3].astype(float)
    view_, _ = _look(run_dir, None, "close-up")  # the same camera, for world_to_pixel
    top = float(x[:, 1].max())
    centre = _patch(img, view_.world_to_pixel([0.0, top, 0.0])).mean(axis=0)
    edge = _patch(img, view_.world_to_pixel([0.017, top, 0.0])).mean(axis=0)
    view_.close()
    # coolwarm: 80 °C (the top of the 30-80 °C bar) is red, 30 °C (its bottom) is blue.
    assert centre[0] > centre[2] + 60, centre
    assert edge[2] > edge[0] + 30, edge
    # The colour bar at the right: red at its top, blue at its bottom.
    b = COLOUR_BAR
    x0 = round(b["position_x"] * 640)  # the bar's colour strip is the left part of its box
    bar = img[:, x0 + 1 : x0 + 6]
    row = lambda f: round((1.0 - b["position_y"] - f * b["height"]) * 360)  # noqa: E731
    high, low = bar[row(0.95)].mean(axis=0), bar[row(0.05)].mean(axis=0)
    assert high[0] > high[2] + 60 and low[2] > low[0] + 60, (high, low)


def test_temperature_limits_span_the_run_or_the_given_range(tmp_path):
    from coffeesim.render.video import _temperature_limits

    run_dir, _, _ = make_run(tmp_path / "run", temperature=lambda x: 22.0 + 50.0 * (x[:, 1] > 0.02))
    cache = open_cache(run_dir)
    assert _temperature_limits(cache, None) == (20.0, 75.0)
    assert _temperature_limits(cache, (0.0, 100.0)) == (0.0, 100.0)
    with pytest.raises(RenderError, match="from low to high"):
        _temperature_limits(cache, (60.0, 20.0))


def test_colour_by_temperature_needs_temperatures(cup_run, tmp_path, capsys):
    run_dir, _, _ = cup_run
    with pytest.raises(RenderError, match=r"no temperatures to colour by.*heat = true"):
        render_run(run_dir, tmp_path / "v.mp4", color_by="temperature")
    with pytest.raises(RenderError, match="color must be one of liquid, temperature"):
        render_run(run_dir, tmp_path / "v.mp4", color_by="velocity")
    assert not any(tmp_path.iterdir())
    args = ["render", str(run_dir), "--out", str(tmp_path / "v.gif"), "--quiet"]
    assert main([*args, "--color", "temperature"]) == 2
    assert "no temperatures to colour by" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*args, "--color", "temperature", "--temperature-range", "hot"])
    assert "expected LOW:HIGH in °C" in capsys.readouterr().err


def test_cli_render_by_temperature(tmp_path, capsys):
    run_dir, _, _ = make_run(tmp_path / "run", temperature=_hot_centre)
    out = tmp_path / "t.gif"
    args = ["render", str(run_dir), "--out", str(out), "--size", "160x90", "--quiet"]
    assert main([*args, "--color", "temperature", "--temperature-range=-5:95.5"]) == 0
    assert out.is_file()
