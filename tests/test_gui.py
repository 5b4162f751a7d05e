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

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtWidgets import QFileDialog, QMessageBox  # noqa: E402

from coffeesim.colors import linear_to_srgb8  # noqa: E402
from coffeesim.gui.app import MainWindow  # noqa: E402
from coffeesim.scene import ROASTS, loads_scene, save_scene, scene_to_toml  # noqa: E402
from coffeesim.sim.cache import open_cache  # noqa: E402

WAIT_RUN_MS = 120_000  # a first run on a cold numba cache compiles the kernels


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


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch, answers):
    monkeypatch.chdir(tmp_path)
    w = MainWindow(session_dir=tmp_path / "runs")
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    yield w
    if w.running:
        w.cancel()
        w.thread.wait(30_000)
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
    qtbot.keyClicks(edit, text)
    qtbot.keyClick(edit, Qt.Key.Key_Return)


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
    w.cup.setFocus()
    qtbot.keyClicks(w.cup, "mug")
    assert w.scene.cup.model == "mug" and w.scene.liquid.roast == "dark"
    open_tab(qtbot, w, "Orientation")
    qtbot.mouseClick(w.spawn_enabled, Qt.MouseButton.LeftButton)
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
