"""The window, driven like a person drives it: clicks on the real buttons and tabs, typing into
the real fields, the File menu's actions (with the file dialog answered), Simulate and Cancel.

Needs an X server: the test command starts Xvfb (pytest-xvfb; `.ci/system-deps.sh` installs it).
Without one these tests are skipped with the reason, and the rest of the suite runs.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest


def _no_window_reason() -> str | None:
    """Why a Qt window cannot open here (None: it can)."""
    try:
        import PySide6  # noqa: F401
        import pyvistaqt  # noqa: F401
    except ImportError as exc:
        return f"the window's packages are not installed ({exc}); pip install -e '.[test]'"
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        return "no X server: install Xvfb (bash .ci/system-deps.sh) so that pytest-xvfb starts one"
    # Qt aborts the process when it cannot use the display: try it in a child first.
    probe = "from PySide6.QtWidgets import QApplication; QApplication([])"
    try:
        done = subprocess.run(
            [sys.executable, "-c", probe], capture_output=True, text=True, timeout=60
        )
    except subprocess.TimeoutExpired:
        return "Qt did not open the display within 60 s"
    if done.returncode != 0:
        lines = [line.strip() for line in done.stderr.splitlines() if line.strip()]
        qpa = [line for line in lines if line.startswith("qt.qpa")]  # Qt's own diagnosis
        why = (qpa or lines or [f"exit status {done.returncode}"])[0]
        return f"Qt cannot open the display {os.environ.get('DISPLAY')}: {why}"
    return None


REASON = _no_window_reason()
if REASON is not None:
    pytest.skip(REASON, allow_module_level=True)

from PySide6.QtCore import QSettings, Qt  # noqa: E402
from PySide6.QtWidgets import QDialogButtonBox, QFileDialog, QMessageBox  # noqa: E402

from coffeesim.colors import linear_to_srgb8  # noqa: E402
from coffeesim.gui import thumbnails  # noqa: E402
from coffeesim.gui.app import MainWindow  # noqa: E402
from coffeesim.runfolder import open_cache  # noqa: E402
from coffeesim.scene import ROASTS, loads_scene, save_scene, scene_to_toml  # noqa: E402

WAIT_RUN_MS = 120_000  # a first run on a cold numba cache compiles the kernels
SRC = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")


def _child_env():
    """The environment for a child process of the tests: it imports this checkout's package."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([SRC, *filter(None, [env.get("PYTHONPATH")])])
    return env


@pytest.fixture(scope="session")
def thumbnail_dir(tmp_path_factory):
    """The galleries' pictures, drawn once for the session into a folder of its own (the
    user's cache is never touched)."""
    folder = tmp_path_factory.mktemp("thumbnails")
    subprocess.run(
        [sys.executable, "-m", "coffeesim.gui.thumbnails", str(folder)],
        check=True, capture_output=True, env=_child_env(), timeout=300,
    )  # fmt: skip
    assert not thumbnails.missing(folder)
    return folder


@pytest.fixture(autouse=True)
def _isolated_settings(tmp_path, monkeypatch):
    """No test reads or writes the real user's settings or cache: QSettings' user files and
    the cache folder go under the test's temporary folder."""
    for fmt in (QSettings.Format.NativeFormat, QSettings.Format.IniFormat):
        QSettings.setPath(fmt, QSettings.Scope.UserScope, str(tmp_path / "user-settings"))
    monkeypatch.setenv(thumbnails.CACHE_ENV, str(tmp_path / "user-cache"))


@pytest.fixture
def answers(monkeypatch):
    """The answers a person gives to the window's questions and file dialogs."""
    given = {"question": QMessageBox.StandardButton.Discard, "save": "", "open": ""}
    asked = []

    def question(*args, **kwargs):
        asked.append(args[1] if len(args) > 1 else "")
        return given["question"]

    monkeypatch.setattr(QMessageBox, "question", staticmethod(question))
    monkeypatch.setattr(
        QFileDialog, "getSaveFileName", staticmethod(lambda *a, **k: (given["save"], ""))
    )
    monkeypatch.setattr(
        QFileDialog, "getOpenFileName", staticmethod(lambda *a, **k: (given["open"], ""))
    )
    given["asked"] = asked
    return given


def make_window(qtbot, tmp_path, thumbnail_dir, **kwargs):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    kwargs.setdefault("session_dir", tmp_path / "runs")
    w = MainWindow(settings=settings, thumbnail_dir=thumbnail_dir, **kwargs)
    qtbot.addWidget(w)
    return w


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch, answers, thumbnail_dir):
    monkeypatch.chdir(tmp_path)
    w = make_window(qtbot, tmp_path, thumbnail_dir)
    w.show()
    qtbot.waitExposed(w)
    yield w
    if w.running:
        w.cancel()
        w.thread.wait(30_000)
    if w.job is not None:
        w.job.cancel()
        qtbot.waitUntil(lambda: w.job is None, timeout=WAIT_RUN_MS)
    answers["question"] = QMessageBox.StandardButton.Discard
    w.close()


def open_tab(qtbot, w, name):
    bar = w.tabs.tabBar()
    index = next(i for i in range(w.tabs.count()) if w.tabs.tabText(i) == name)
    qtbot.mouseClick(bar, Qt.MouseButton.LeftButton, pos=bar.tabRect(index).center())
    assert w.tabs.currentIndex() == index


def type_into(qtbot, field, text):
    """Click into a number field, select what is there, type text and press Enter."""
    edit = field.edit
    qtbot.mouseClick(edit, Qt.MouseButton.LeftButton)
    qtbot.keyClick(edit, Qt.Key.Key_A, Qt.KeyboardModifier.ControlModifier)
    qtbot.keyClick(edit, Qt.Key.Key_Delete)
    qtbot.keyClicks(edit, text)
    qtbot.keyClick(edit, Qt.Key.Key_Return)


def tick(qtbot, box):
    """Click a check box on its box (a wide row's centre is not on it)."""
    from PySide6.QtCore import QPoint

    qtbot.mouseClick(box, Qt.MouseButton.LeftButton, pos=QPoint(8, box.height() // 2))


def click_tile(qtbot, gallery, value):
    """Click a gallery's tile (a model name, "none", or gallery.user_item's USER)."""
    item = gallery.user_item if value == "user" else gallery.items[value]
    pos = gallery.visualItemRect(item).center()
    qtbot.mouseClick(gallery.viewport(), Qt.MouseButton.LeftButton, pos=pos)


def swatch_rgb(swatch):
    c = swatch.grab().toImage().pixelColor(swatch.width() // 2, swatch.height() // 2)
    return (c.red(), c.green(), c.blue())


def tiny_scene_file(tmp_path, duration=0.2, **simulation):
    """A 6 cm block of water in a 10 cm tank at 1 cm spacing: a couple of hundred particles."""
    extra = "\n".join(f"{k} = {v}" for k, v in simulation.items())
    text = f"""
[simulation]
particle_spacing = 0.01
duration = {duration}
fps = 30
{extra}

[liquid]
preset = "water"

[table]
enabled = false

[tank]
min = [-0.05, 0.0, -0.05]
max = [0.05, 0.15, 0.05]

[[spawn]]
shape = "box"
center = [0.0, 0.05, 0.0]
size = [0.06, 0.06, 0.06]
"""
    path = tmp_path / "tiny.toml"
    path.write_text(text, encoding="utf-8")
    return path


def open_scene(qtbot, w, answers, path):
    answers["open"] = str(path)
    w.open_action.trigger()
    assert w.scene_path == path


def test_preset_buttons_set_the_fields_and_an_edit_makes_the_liquid_custom(qtbot, window):
    w = window
    assert w.preset_buttons["espresso"].isChecked()  # the default scene
    qtbot.mouseClick(w.preset_buttons["milk"], Qt.MouseButton.LeftButton)
    assert w.scene.liquid.preset == "milk"
    assert w.density.edit.text() == "1030"
    assert w.viscosity.edit.text() == "0.00208"
    assert w.surface_tension.edit.text() == "0.0524"
    assert w.preset_buttons["milk"].isChecked() and not w.liquid_is_custom
    assert "*" in w.windowTitle()  # unsaved

    type_into(qtbot, w.density, "1100")
    assert w.scene.liquid.density == 1100.0
    assert w.liquid_is_custom and "Custom liquid" in w.liquid_label.text()
    assert not any(b.isChecked() for b in w.preset_buttons.values())

    qtbot.mouseClick(w.reset_button, Qt.MouseButton.LeftButton)
    assert w.scene.liquid.density is None and w.density.edit.text() == "1030"
    assert w.preset_buttons["milk"].isChecked() and not w.liquid_is_custom


def test_roast_menu_changes_the_colour(qtbot, window):
    w = window
    open_tab(qtbot, w, "Coffee")
    assert w.roast.isEnabled()  # espresso is a coffee
    before = swatch_rgb(w.roast_swatch)
    assert before == tuple(int(c) for c in linear_to_srgb8(ROASTS["medium"]))
    w.roast.setFocus()
    qtbot.keyClicks(w.roast, "very")  # keyboard search in the menu: "very-dark roast"
    assert w.scene.liquid.roast == "very-dark"
    after = swatch_rgb(w.roast_swatch)
    assert after == tuple(int(c) for c in linear_to_srgb8(ROASTS["very-dark"]))
    assert sum(after) < sum(before)
    assert swatch_rgb(w.swatch) == after  # the Main tab's swatch too

    open_tab(qtbot, w, "Main")
    qtbot.mouseClick(w.preset_buttons["water"], Qt.MouseButton.LeftButton)
    assert not w.roast.isEnabled()  # the roast colours coffee only


def test_out_of_range_values_are_refused_at_the_field(qtbot, window):
    w = window
    type_into(qtbot, w.density, "25000")
    assert w.scene.liquid.density is None  # the scene kept the preset's
    assert w.density.edit.text() == "1020"
    tip = w.density.edit.toolTip()
    assert "Refused 25000 kg/m³" in tip and "at most 20000 kg/m³" in tip
    assert "Refused 25000" in w.status_text.text()
    assert not w.liquid_is_custom and "*" not in w.windowTitle()

    type_into(qtbot, w.density, "strong")
    assert "must be a number" in w.density.edit.toolTip()

    open_tab(qtbot, w, "General")
    type_into(qtbot, w.fps, "0")
    assert w.scene.simulation.fps == 30 and w.fps.edit.text() == "30"
    assert "at least 1" in w.fps.edit.toolTip()
    type_into(qtbot, w.spacing, "-2")  # shown in mm
    assert w.scene.simulation.particle_spacing == 0.0015
    assert "more than 0 mm" in w.spacing.edit.toolTip()

    open_tab(qtbot, w, "Coffee")
    type_into(qtbot, w.flow_rate, "5000")  # ml/s: more than the schema's 1 l/s
    assert w.scene.pour[0].flow_rate == 2e-6
    assert "at most 1000 ml/s" in w.flow_rate.edit.toolTip()
    type_into(qtbot, w.flow_rate, "5")  # a good value clears the refusal
    assert w.scene.pour[0].flow_rate == pytest.approx(5e-6)
    assert w.flow_rate.problem is None and "Refused" not in w.flow_rate.edit.toolTip()


def test_save_reopen_gives_the_same_scene_and_close_asks(qtbot, window, answers, tmp_path):
    w = window
    qtbot.mouseClick(w.preset_buttons["coffee"], Qt.MouseButton.LeftButton)
    type_into(qtbot, w.viscosity, "0.002")
    open_tab(qtbot, w, "Coffee")
    w.roast.setFocus()
    qtbot.keyClicks(w.roast, "dark")
    click_tile(qtbot, w.cup, "mug")
    assert w.scene.cup.model == "mug" and w.scene.liquid.roast == "dark"
    open_tab(qtbot, w, "Orientation")
    tick(qtbot, w.spawn_enabled)
    assert w.scene.spawn[0].shape == "box"
    qtbot.mouseClick(w.shape_buttons["cylinder"], Qt.MouseButton.LeftButton)
    assert w.scene.spawn[0].shape == "cylinder" and w.scene.spawn[0].radius == 0.015
    edited = w.scene

    path = tmp_path / "mine.toml"
    answers["save"] = str(path)
    w.save_as_action.trigger()
    assert path.read_text(encoding="utf-8") == scene_to_toml(edited)
    assert "mine.toml" in w.windowTitle() and "*" not in w.windowTitle()

    w.new_action.trigger()  # nothing unsaved: no question
    assert answers["asked"] == [] and w.scene != edited
    answers["open"] = str(path)
    w.open_action.trigger()
    assert scene_to_toml(w.scene) == scene_to_toml(edited)
    assert w.viscosity.edit.text() == "0.002" and w.cup.currentData() == "mug"

    type_into(qtbot, w.density, "1005")  # an unsaved change: closing asks
    answers["question"] = QMessageBox.StandardButton.Cancel
    w.close()
    assert answers["asked"] == ["Unsaved changes"] and w.isVisible()
    answers["question"] = QMessageBox.StandardButton.Save
    w.close()
    assert not w.isVisible()
    assert loads_scene(path.read_text(encoding="utf-8")).liquid.density == 1005.0


def test_a_tiny_run_shows_frames_as_they_come_and_fills_the_timeline(
    qtbot, window, answers, tmp_path
):
    w = window
    open_scene(qtbot, w, answers, tiny_scene_file(tmp_path, duration=1.0))
    open_tab(qtbot, w, "General")
    type_into(qtbot, w.duration, "0.2")
    assert w.scene.simulation.duration == 0.2
    shown = []
    w.viewport.frame_shown.connect(lambda i, t: shown.append((i, w.running)))
    open_tab(qtbot, w, "Main")
    qtbot.mouseClick(w.simulate_button, Qt.MouseButton.LeftButton)
    assert w.running and w.cancel_button.isEnabled() and not w.simulate_button.isEnabled()
    qtbot.waitUntil(lambda: not w.running, timeout=WAIT_RUN_MS)

    assert any(running for _, running in shown), "no frame was drawn while the run went on"
    assert shown[-1][0] == 6  # 0.2 s at 30 fps: frames 0..6, the newest shown last
    assert "Finished: 7 frames" in w.status_text.text()
    assert w.progress.value() == 1000
    cache = open_cache(w.run_dir)
    assert len(cache) == 7 and cache.status == "finished"
    assert w.run_dir.parent == tmp_path / "runs"  # the session's folder
    view = w.viewport
    assert view.slider.maximum() == 6 and view.play.isEnabled()

    qtbot.mouseClick(view.step_back, Qt.MouseButton.LeftButton)  # scrub back one frame
    assert view.shown_index == 5 and view.time_label.text().startswith("frame 5 of 6")
    view.slider.setFocus()
    qtbot.keyClick(view.slider, Qt.Key.Key_Home)
    assert view.shown_index == 0
    qtbot.mouseClick(view.play, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not view.play.isChecked(), timeout=10_000)  # played to the end
    assert view.shown_index == 6

    # The same run folder opens again through File > Open run folder.
    w.open_run(w.run_dir)
    assert view.frames == 7 and view.shown_index == 0


def test_cancel_stops_within_a_second_and_keeps_the_frames(qtbot, window, answers, tmp_path):
    w = window
    open_scene(qtbot, w, answers, tiny_scene_file(tmp_path, duration=5.0))
    qtbot.mouseClick(w.simulate_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: w.viewport.frames >= 3, timeout=WAIT_RUN_MS)
    qtbot.mouseClick(w.cancel_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not w.running, timeout=10_000)
    assert w.run_ended_at - w.cancel_clicked_at < 1.0

    cache = open_cache(w.run_dir)
    assert cache.status == "cancelled"
    kept = len(cache)
    assert 3 <= kept < 151
    assert w.viewport.frames == kept and w.viewport.slider.maximum() == kept - 1
    assert "Cancelled" in w.status_text.text() and f"{kept} frames kept" in w.status_text.text()
    assert w.simulate_button.isEnabled() and not w.cancel_button.isEnabled()


def test_errors_are_messages_not_crashes(qtbot, window, answers, tmp_path):
    w = window
    bad = tmp_path / "cup.obj"
    bad.write_text("this is not a mesh\n", encoding="utf-8")
    scene = loads_scene('[cup]\nmodel = "cup.obj"\n[machine]\nmodel = "none"\n')
    save_scene(scene, tmp_path / "bad.toml")
    open_scene(qtbot, w, answers, tmp_path / "bad.toml")
    assert "cup.obj" in w.status_text.text()  # the preview says what is wrong
    qtbot.mouseClick(w.simulate_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not w.running, timeout=WAIT_RUN_MS)
    (box,) = w.messages
    assert box.windowTitle() == "Cannot simulate this scene" and "cup.obj" in box.text()
    box.done(0)

    # A blow-up: a falling block faster than max_speed allows stops the run.
    open_scene(qtbot, w, answers, tiny_scene_file(tmp_path, duration=1.0, max_speed=0.3))
    start = time.perf_counter()
    qtbot.mouseClick(w.simulate_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not w.running, timeout=WAIT_RUN_MS)
    (box,) = w.messages
    assert box.windowTitle() == "The simulation blew up"
    assert "frames written before it are kept" in box.text()
    assert open_cache(w.run_dir).status == "failed"
    assert time.perf_counter() - start < WAIT_RUN_MS / 1000
    assert w.simulate_button.isEnabled()


# -- Coffee tab galleries ---------------------------------------------------------------------


def test_galleries_show_pictures_and_a_click_edits_the_scene(qtbot, window, answers, tmp_path):
    w = window
    open_tab(qtbot, w, "Coffee")
    qtbot.waitUntil(lambda: not w.thumbnails.busy, timeout=WAIT_RUN_MS)
    assert w.thumbnails.rendered == []  # the session's cache had them all: nothing drawn
    assert w.cup.pictured == {"espresso-cup", "cup", "mug", "glass"}
    assert w.machine.pictured == {"espresso", "drip"}
    assert w.cup.currentData() == "espresso-cup" and w.machine.currentData() == "espresso"

    click_tile(qtbot, w.machine, "drip")
    assert w.scene.machine.model == "drip"
    click_tile(qtbot, w.cup, "glass")
    assert w.scene.cup.model == "glass" and w.fill.isEnabled()
    click_tile(qtbot, w.cup, "none")
    assert w.scene.cup.model == "none" and not w.fill.isEnabled()
    assert not w.cup_position_auto.isEnabled()

    # A mesh file of one's own: the last tile asks for it; the scene stores it as a path.
    from shutil import copyfile

    mesh = tmp_path / "models" / "tumbler.obj"
    mesh.parent.mkdir()
    copyfile(os.path.join(SRC, "..", "examples", "models", "tumbler.obj"), mesh)
    answers["open"] = ""  # the person closes the file dialog: nothing changes
    click_tile(qtbot, w.cup, "user")
    assert w.scene.cup.model == "none" and w.cup.currentData() == "none"
    answers["open"] = str(mesh)
    click_tile(qtbot, w.cup, "user")
    assert w.scene.cup.model == str(mesh.resolve())  # the scene is not saved: an absolute path
    assert w.cup.currentItem() is w.cup.user_item and "tumbler.obj" in w.cup.user_item.text()
    assert "scale = 0.001" in w.preview_error  # the file is in millimetres: it says so
    assert "scale = 0.001" in w.status_text.text()
    type_into(qtbot, w.cup_scale, "0.001")
    assert w.scene.cup.scale == 0.001 and w.preview_error is None  # now it is drawn

    path = tmp_path / "own_cup.toml"
    answers["save"] = str(path)
    w.save_as_action.trigger()
    click_tile(qtbot, w.cup, "user")  # once saved, a file in its folder is stored relative to it
    assert w.scene.cup.model == "models/tumbler.obj"
    w.save_action.trigger()
    assert 'model = "models/tumbler.obj"' in path.read_text(encoding="utf-8")
    w.new_action.trigger()
    assert w.cup.currentData() == "espresso-cup"
    open_scene(qtbot, w, answers, path)
    assert w.cup.currentData() == "models/tumbler.obj"
    assert w.cup.currentItem() is w.cup.user_item


def test_missing_pictures_are_drawn_in_the_background_and_kept(qtbot, tmp_path, answers):
    folder = tmp_path / "empty-cache"
    w = make_window(qtbot, tmp_path, folder)
    w.show()
    assert w.thumbnails.busy  # the window is up while a child process draws them
    assert w.cup.pictured == set()
    qtbot.waitUntil(lambda: not w.thumbnails.busy, timeout=WAIT_RUN_MS)
    assert w.thumbnails.error is None
    assert len(w.thumbnails.rendered) == 6
    assert w.cup.pictured == {"espresso-cup", "cup", "mug", "glass"}
    files = sorted(p.name for p in folder.iterdir())
    assert files == sorted(
        thumbnails.thumbnail_path(k, n, folder).name for k, n in w.thumbnails.rendered
    )  # no temporary file left over
    w.close()

    again = make_window(qtbot, tmp_path, folder)  # the next window finds them on disk
    assert not again.thumbnails.busy and again.thumbnails.rendered == []
    assert again.machine.pictured == {"espresso", "drip"}
    again.close()


def test_pictures_that_cannot_be_drawn_leave_named_tiles(qtbot, tmp_path, answers):
    blocked = tmp_path / "not-a-folder"
    blocked.write_text("a file where the cache folder would go\n", encoding="utf-8")
    w = make_window(qtbot, tmp_path, blocked / "thumbnails")
    w.show()
    qtbot.waitUntil(lambda: not w.thumbnails.busy, timeout=WAIT_RUN_MS)
    assert "the thumbnails could not be drawn" in w.thumbnails.error
    assert w.status_text.text().startswith("Galleries: the thumbnails could not be drawn")
    assert w.cup.pictured == set()
    click_tile(qtbot, w.cup, "mug")  # the tiles work without their pictures
    assert w.scene.cup.model == "mug"
    w.editor.mark_saved()
    w.close()


# -- File > Open recent -----------------------------------------------------------------------


def test_open_recent_remembers_scenes_and_forgets_missing_ones(qtbot, window, answers, tmp_path):
    w = window
    assert w.settings.fileName().startswith(str(tmp_path))
    assert [a.text() for a in w.recent_menu.actions()] == ["(no scene files yet)"]
    paths = []
    for name in ("a", "b"):
        paths.append(tmp_path / f"{name}.toml")
        answers["save"] = str(paths[-1])
        w.save_as_action.trigger()
    texts = [a.text() for a in w.recent_menu.actions() if a.data()]
    assert texts[0].startswith("&1 b.toml") and texts[1].startswith("&2 a.toml")

    w.new_action.trigger()
    first = next(a for a in w.recent_menu.actions() if a.data() == str(paths[0].resolve()))
    first.trigger()
    assert w.scene_path.resolve() == paths[0].resolve()
    assert w.recent_files()[0] == str(paths[0].resolve())  # opened: now at the top

    paths[1].unlink()
    gone = next(a for a in w.recent_menu.actions() if a.data() == str(paths[1].resolve()))
    gone.trigger()
    (box,) = w.messages
    assert box.windowTitle() == "The scene file is gone" and "b.toml" in box.text()
    assert "removed from the recent files" in box.text()
    box.done(0)
    assert w.recent_files() == [str(paths[0].resolve())]

    for k in range(10):  # only the last eight stay
        w._remember(tmp_path / f"s{k}.toml")
    assert len(w.recent_files()) == 8 and w.recent_files()[0].endswith("s9.toml")
    # Kept in the isolated settings file, which a new window reads.
    assert "s9.toml" in (tmp_path / "settings.ini").read_text(encoding="utf-8")


# -- File > Export and Render video -----------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A finished run of the tiny scene (31 frames), made without the window."""
    from coffeesim import Simulation, load_scene

    folder = tmp_path_factory.mktemp("tiny-run")
    scene = load_scene(tiny_scene_file(folder, duration=1.0))
    Simulation(scene, base_dir=folder).run(folder / "run")
    return folder / "run"


def press(qtbot, dialog, which=QDialogButtonBox.StandardButton.Ok):
    qtbot.mouseClick(dialog.buttons.button(which), Qt.MouseButton.LeftButton)


def cancel_button(progress_dialog):
    from PySide6.QtWidgets import QPushButton

    (button,) = progress_dialog.findChildren(QPushButton)
    return button


def test_export_and_render_from_the_file_menu(qtbot, window, tiny_run, tmp_path):
    import shutil

    w = window
    assert not w.export_action.isEnabled() and not w.render_action.isEnabled()  # no run yet
    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    w.open_run(run)
    assert w.export_action.isEnabled() and w.render_action.isEnabled()

    w.export_action.trigger()
    form = w.export_form
    assert form.out.text() == str(run / "export") and form.formats() == ["ply"]
    tick(qtbot, form.format_boxes["vtk"])
    tick(qtbot, form.format_boxes["surface-ply"])
    form.frames.last.setValue(5)
    press(qtbot, form)
    assert w.job is not None and w.job_dialog.isVisible()
    assert not w.export_action.isEnabled()  # one job at a time
    qtbot.waitUntil(lambda: w.job is None, timeout=WAIT_RUN_MS)
    assert "Exported frames 0-5 (6) as ply, vtk, surface-ply" in w.status_text.text()
    out = run / "export"
    assert sorted(p.name for p in (out / "ply").iterdir())[-1] == "frame_000005.ply"
    assert (out / "vtk" / "particles.pvd").is_file() and (out / "export.json").is_file()
    assert len(list((out / "surface-ply").iterdir())) == 6

    # The same folder again, without "replace": refused with the exporter's own words.
    w.export_action.trigger()
    press(qtbot, w.export_form)
    qtbot.waitUntil(lambda: w.job is None, timeout=WAIT_RUN_MS)
    (box,) = w.messages
    assert box.windowTitle() == "Cannot export" and "already holds an export" in box.text()
    box.done(0)

    # Render a GIF of frames 2-6 at 640 x 360 from the front.
    w.render_action.trigger()
    form = w.render_form
    gif = tmp_path / "pour.gif"
    form.out.setText(str(gif))
    form.camera.setCurrentIndex(form.camera.findData("front"))
    form.size.setCurrentIndex(0)
    form.frames.first.setValue(2)
    form.frames.last.setValue(6)
    press(qtbot, form)
    qtbot.waitUntil(lambda: w.job is None, timeout=WAIT_RUN_MS)
    assert not w.messages, w.messages[0].text() if w.messages else ""
    assert f"Rendered frames 2-6 to {gif}" in w.status_text.text()
    import imageio.v3 as iio

    frames = iio.imread(gif, index=None)
    assert frames.shape[0] == 5 and frames.shape[1:3] == (360, 640)

    # A name the renderer cannot write is a message, not a crash.
    w.render_action.trigger()
    w.render_form.out.setText(str(tmp_path / "pour.txt"))
    press(qtbot, w.render_form)
    qtbot.waitUntil(lambda: w.job is None, timeout=WAIT_RUN_MS)
    (box,) = w.messages
    assert box.windowTitle() == "Cannot render the video" and "pour.txt" in box.text()
    box.done(0)


def test_cancelled_export_and_render_leave_nothing_and_keep_earlier_files(
    qtbot, window, tiny_run, tmp_path
):
    w = window
    w.open_run(tiny_run)
    earlier = tmp_path / "earlier.gif"
    earlier.write_bytes(b"an earlier render, kept")

    w.render_action.trigger()
    w.render_form.out.setText(str(earlier))
    w.render_form.size.setCurrentIndex(0)
    press(qtbot, w.render_form)
    qtbot.mouseClick(cancel_button(w.job_dialog), Qt.MouseButton.LeftButton)
    assert "Cancelling" in w.status_text.text()
    qtbot.waitUntil(lambda: w.job is None, timeout=WAIT_RUN_MS)
    assert "Render cancelled" in w.status_text.text() and not w.messages
    assert earlier.read_bytes() == b"an earlier render, kept"
    assert [p.name for p in tmp_path.iterdir() if ".tmp" in p.name] == []

    out = tmp_path / "meshes"
    w.export_action.trigger()
    form = w.export_form
    form.out.setText(str(out))
    tick(qtbot, form.format_boxes["obj"])
    press(qtbot, form)
    qtbot.mouseClick(cancel_button(w.job_dialog), Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: w.job is None, timeout=WAIT_RUN_MS)
    assert "Export cancelled: nothing was written" in w.status_text.text()
    assert not out.exists()
    assert w.export_action.isEnabled()


# -- the 3D view's surface -------------------------------------------------------------------


def test_surface_view_reconstructs_the_shown_frame_in_the_background(qtbot, window, tiny_run):
    w = window
    view = w.viewport
    w.open_run(tiny_run)
    view.slider.setValue(10)
    view.liquid_view.setFocus()
    qtbot.keyClicks(view.liquid_view, "surface")
    assert view.liquid_view.currentData() == "surface"
    assert "reconstructing the surface" in view.time_label.text()  # particles until then
    qtbot.waitUntil(lambda: view.surface_shown == 10, timeout=WAIT_RUN_MS)
    liquid = w.viewport.interactor.actors["liquid"].mapper.dataset
    assert liquid.n_cells > 0 and liquid.faces.size > 0  # a triangle mesh, not points
    assert view.surfaces_computed == 1

    qtbot.mouseClick(view.step_back, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: view.surface_shown == 9, timeout=WAIT_RUN_MS)
    qtbot.mouseClick(view.step_forward, Qt.MouseButton.LeftButton)
    assert view.surface_shown == 10 and view.surfaces_computed == 2  # kept: drawn at once

    view.liquid_view.setCurrentIndex(view.liquid_view.findData("particles"))
    assert view.surface_shown is None
    assert w.viewport.interactor.actors["liquid"].mapper.dataset.faces.size == 0


# -- fields the issue lists ---------------------------------------------------------------------


def test_particle_radius_count_classic_parameters_and_cup_position(qtbot, window):
    w = window
    open_tab(qtbot, w, "General")
    type_into(qtbot, w.radius, "2")  # mm: the spacing is twice the radius
    assert w.scene.simulation.particle_spacing == pytest.approx(0.004)
    assert w.spacing.edit.text() == "4"
    type_into(qtbot, w.radius, "-1")
    assert "Refused -1 mm: particle radius must be more than 0 mm" in w.radius.edit.toolTip()

    assert not w.count.isEnabled()  # the default scene has no block of liquid
    open_tab(qtbot, w, "Orientation")
    tick(qtbot, w.spawn_enabled)
    open_tab(qtbot, w, "General")
    assert w.count.isEnabled()
    type_into(qtbot, w.count, "500")
    assert w.scene.spawn[0].count == 500
    type_into(qtbot, w.count, "")
    assert w.scene.spawn[0].count is None

    open_tab(qtbot, w, "Main")
    assert not w.stiffness.isEnabled() and not w.buoyancy.isEnabled()  # DFSPH
    open_tab(qtbot, w, "General")
    w.solver.setFocus()
    qtbot.keyClicks(w.solver, "Classic")
    open_tab(qtbot, w, "Main")
    assert w.scene.simulation.solver == "classic"
    assert w.stiffness.isEnabled() and w.buoyancy.isEnabled()
    type_into(qtbot, w.stiffness, "2000")
    type_into(qtbot, w.buoyancy, "0.5")
    type_into(qtbot, w.temperature, "90")
    assert w.scene.simulation.stiffness == 2000.0 and w.scene.simulation.buoyancy == 0.5
    assert w.scene.liquid.temperature == 90.0
    type_into(qtbot, w.temperature, "150")
    assert w.scene.liquid.temperature == 90.0 and "Refused 150" in w.temperature.edit.toolTip()

    open_tab(qtbot, w, "Coffee")
    assert w.cup_position_auto.isChecked() and not w.cup_position.components[0].isEnabled()
    tick(qtbot, w.cup_position_auto)  # place it yourself
    from coffeesim.geometry.machines import builtin_machine

    tray = builtin_machine("espresso").cup_position
    assert w.scene.cup.position == pytest.approx(tray, abs=1e-4)  # starts where it stood
    x = w.cup_position.components[0]
    assert x.isEnabled()
    type_into(qtbot, x, "2")  # cm
    assert w.scene.cup.position[0] == pytest.approx(0.02)
    tick(qtbot, w.cup_position_auto)
    assert w.scene.cup.position is None


def test_the_view_colours_by_temperature_with_a_colour_bar(qtbot, window, tmp_path):
    # A tiny heat run: the block at 80 °C in 20 °C air. Chosen in the Colour menu, the view
    # draws it on the colour map with a bar over the scene's temperatures (20-80 °C).
    from coffeesim import Simulation, load_scene

    path = tiny_scene_file(tmp_path, duration=0.1)
    path.write_text(
        path.read_text().replace('preset = "water"', 'preset = "water"\ntemperature = 80.0')
    )
    Simulation(load_scene(path), base_dir=tmp_path).run(tmp_path / "run")
    w = window
    view = w.viewport
    w.open_run(tmp_path / "run")
    assert not view.interactor.scalar_bars  # the liquid's own colour first
    view.colour_by.setFocus()
    qtbot.keyClicks(view.colour_by, "temperature")
    assert view.colour_by.currentData() == "temperature"
    assert list(view.interactor.scalar_bars.keys()) == ["Temperature [°C]"]
    liquid = view.interactor.actors["liquid"].mapper
    assert tuple(liquid.scalar_range) == (20.0, 80.0)
    view.colour_by.setCurrentIndex(view.colour_by.findData("liquid"))
    assert not view.interactor.scalar_bars


def test_a_run_of_an_earlier_coffeesim_replays_coloured_by_temperature(qtbot, window):
    # tests/data/run_format1's run.json predates the spacing, temperature span and solids in
    # it: the view learns them from the run folder's reader all the same (22-65 °C -> 20-65).
    from pathlib import Path

    w = window
    view = w.viewport
    assert w.open_run(Path(__file__).parent / "data" / "run_format1")
    assert view.frames == 2
    view.colour_by.setFocus()
    qtbot.keyClicks(view.colour_by, "temperature")
    assert list(view.interactor.scalar_bars.keys()) == ["Temperature [°C]"]
    assert tuple(view.interactor.actors["liquid"].mapper.scalar_range) == (20.0, 65.0)
    assert [o.name for o in view.view.objects] == ["cup", "table"]


def test_opening_a_run_shows_its_scene_in_the_tabs_after_asking(qtbot, window, answers, tmp_path):
    # A run of milk at 60 °C: opened, the tabs show its liquid; unsaved edits are asked about.
    from coffeesim import Simulation, load_scene

    path = tiny_scene_file(tmp_path, duration=0.05)
    path.write_text(
        path.read_text().replace('preset = "water"', 'preset = "milk"\ntemperature = 60.0')
    )
    Simulation(load_scene(path), base_dir=tmp_path).run(tmp_path / "run")
    w = window
    open_tab(qtbot, w, "General")
    type_into(qtbot, w.duration, "0.3")  # an unsaved change
    before = w.scene
    answers["question"] = QMessageBox.StandardButton.Cancel
    assert not w.open_run(tmp_path / "run")
    assert w.scene == before and w.job_run is None  # nothing changed
    answers["question"] = QMessageBox.StandardButton.Discard
    assert w.open_run(tmp_path / "run")
    assert w.scene == load_scene(path) and not w.editor.dirty
    assert w.scene_path is None  # Save asks where: the run folder keeps its own copy
    open_tab(qtbot, w, "Main")
    assert w.temperature.edit.text() == "60"
    assert w.viewport.frames == 2 and "Replaying" in w.status_text.text()
