"""The main window: the tabs of the original tool (Main, General, Orientation, Coffee, Help)
editing one scene, the 3D view beside them, Simulate / Cancel with progress in the status bar,
and the File and Run menus. The window is put together here from its parts: one module per tab
(:mod:`coffeesim.gui.tabs`), the scene files and run folders (:mod:`.scene_files`), the runs
(:mod:`.run_controls`) and the export and render jobs (:mod:`.job_controls`).

Runs go to a folder of this session (``--out``, default a new temporary folder), one
``run-NNN`` folder per Simulate; the window writes nowhere else, except the scene files the
person saves.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("QT_API", "pyside6")  # pyvistaqt's Qt binding: the one we import

from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import (
    QApplication,
    QLabel,
    QMainWindow,
    QMessageBox,
    QProgressBar,
    QSplitter,
    QTabWidget,
    QTextBrowser,
    QWidget,
)

from ..scene import Scene, default_scene, load_scene
from .editor import SceneEditor
from .gallery import ThumbnailLoader
from .job_controls import JobControls
from .run_controls import RunControls
from .scene_files import SceneFiles
from .tabs.coffee import CoffeeTab
from .tabs.general import GeneralTab
from .tabs.help import help_html
from .tabs.main import MainTab
from .tabs.orientation import OrientationTab
from .viewport import Viewport


def user_settings() -> QSettings:
    """Where the window keeps what it remembers (the recent scene files): the user's settings
    of organisation and application "coffeesim"."""
    return QSettings("coffeesim", "coffeesim")


class MainWindow(
    MainTab, GeneralTab, OrientationTab, CoffeeTab, SceneFiles, RunControls, JobControls,
    QMainWindow,
):  # fmt: skip
    """The coffeesim window. scene_path: a scene file to open (default: the built-in scene);
    session_dir: where runs go (default: a new temporary folder); settings: where the recent
    files are kept (default :func:`user_settings`); thumbnail_dir: the gallery pictures' cache
    (default ``thumbnails.cache_dir()``)."""

    def __init__(
        self,
        scene_path: str | Path | None = None,
        session_dir: str | Path | None = None,
        parent: QWidget | None = None,
        settings: QSettings | None = None,
        thumbnail_dir: str | Path | None = None,
    ):
        super().__init__(parent)
        self.settings = settings if settings is not None else user_settings()
        self.scene_path: Path | None = None
        scene = default_scene()
        if scene_path is not None:
            scene = load_scene(scene_path)
            self.scene_path = Path(scene_path)
        if session_dir is None:
            session_dir = tempfile.mkdtemp(prefix="coffeesim-gui-")
        self.session_dir = Path(session_dir)
        self.editor = SceneEditor(scene, self)
        self._init_runs()
        self._init_jobs()
        self.messages: list[QMessageBox] = []  # the message boxes shown (for who looks)
        self.fields: list[tuple[str, str, QWidget]] = []  # (tab, label, field) for Help
        self._geometry = None
        self.preview_error: str | None = None  # why the preview could not show everything

        self.tabs = QTabWidget()
        self.tabs.addTab(self._main_tab(), "Main")
        self.tabs.addTab(self._general_tab(), "General")
        self.tabs.addTab(self._orientation_tab(), "Orientation")
        self.tabs.addTab(self._coffee_tab(), "Coffee")
        self.help = QTextBrowser()
        self.help.setOpenExternalLinks(False)
        self.tabs.addTab(self.help, "Help")
        self.help.setHtml(help_html(self.fields))

        self.viewport = Viewport()
        splitter = QSplitter()
        splitter.addWidget(self.tabs)
        splitter.addWidget(self.viewport)
        splitter.setStretchFactor(0, 0)
        splitter.setStretchFactor(1, 1)
        splitter.setSizes([500, 780])
        self.setCentralWidget(splitter)

        self._menus()
        self.progress = QProgressBar()
        self.progress.setRange(0, 1000)
        self.progress.setMaximumWidth(220)
        self.progress.setTextVisible(True)
        self.progress.setFormat("%p %")
        self.progress.setValue(0)
        self.status_text = QLabel("Ready")
        self.session_label = QLabel(f"Runs: {self.session_dir}")
        self.session_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.statusBar().addWidget(self.status_text, 1)
        self.statusBar().addPermanentWidget(self.progress)
        self.statusBar().addPermanentWidget(self.session_label)

        self.editor.changed.connect(self._scene_changed)
        self._scene_changed(self.editor.scene)
        self.resize(1280, 800)
        self.tabs.setMinimumWidth(470)
        if self.scene_path is not None:
            self._remember(self.scene_path)
        self._update_recent_menu()
        self._update_run_actions()

        # The galleries' pictures: cached ones now, missing ones drawn in the background.
        self.thumbnails = ThumbnailLoader(thumbnail_dir, self)
        self.thumbnails.ready.connect(self._thumbnail_ready)
        self.thumbnails.idle.connect(self._thumbnails_idle)
        self.thumbnails.start()

    def _menus(self) -> None:
        file = self.menuBar().addMenu("&File")
        self.new_action = self._action(
            file, "&New scene", QKeySequence.StandardKey.New, self.new_scene
        )
        self.open_action = self._action(
            file, "&Open scene…", QKeySequence.StandardKey.Open, self.open_scene_dialog
        )
        self.recent_menu = file.addMenu("Open recen&t")
        self.save_action = self._action(
            file, "&Save scene", QKeySequence.StandardKey.Save, self.save
        )
        self.save_as_action = self._action(
            file, "Save scene &as…", QKeySequence.StandardKey.SaveAs, self.save_as
        )
        file.addSeparator()
        self.open_run_action = self._action(file, "Open &run folder…", None, self.open_run_dialog)
        self.export_action = self._action(
            file, "&Export run…", QKeySequence("Ctrl+E"), self.export_dialog
        )
        self.render_action = self._action(
            file, "Render &video…", QKeySequence("Ctrl+R"), self.render_dialog
        )
        file.addSeparator()
        self._action(file, "&Quit", QKeySequence.StandardKey.Quit, self.close)
        run = self.menuBar().addMenu("&Run")
        self.simulate_action = self._action(run, "&Simulate", QKeySequence("F5"), self.simulate)
        self.cancel_action = self._action(run, "&Cancel", QKeySequence("Esc"), self.cancel)
        self.cancel_action.setEnabled(False)

    def _action(self, menu, text, shortcut, slot) -> QAction:
        action = QAction(text, self)
        if shortcut is not None:
            action.setShortcut(shortcut)
        action.triggered.connect(lambda _=False: slot())
        menu.addAction(action)
        return action

    # -- the scene ----------------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        return self.editor.scene

    @property
    def base_dir(self) -> Path:
        """Where the scene's model files are found: the scene file's folder."""
        return self.scene_path.parent if self.scene_path is not None else Path.cwd()

    def _scene_dir(self) -> Path | None:
        return self.scene_path.parent if self.scene_path is not None else None

    def _edit(self, change) -> bool:
        problem = self.editor.try_edit(change)
        if problem is not None:
            self._refused(f"Refused: {problem}.")
            self._scene_changed(self.scene)  # put the controls back
            return False
        return True

    def _refused(self, reason: str) -> None:
        self.status_text.setText(reason)

    def _scene_changed(self, scene: Scene) -> None:
        self._show_liquid(scene)
        self._show_general(scene)
        self._show_orientation(scene)
        self._show_coffee(scene)
        name = self.scene_path.name if self.scene_path else "new scene"
        self.setWindowTitle(f"coffeesim — {name}{' *' if self.editor.dirty else ''}")
        geometry = self._geometry_of(scene)
        if geometry != self._geometry and not self.running:
            self._geometry = geometry
            self.update_preview()

    @staticmethod
    def _geometry_of(scene: Scene) -> tuple:
        """What the 3D preview is drawn from: a change redraws it."""
        return (
            scene.cup,
            scene.machine,
            scene.table,
            scene.tank,
            scene.spawn,
            scene.pour,
            scene.simulation.particle_spacing,
        )

    def update_preview(self) -> None:
        self.preview_error = self.viewport.show_preview(self.scene, self.base_dir)
        if self.preview_error:
            self.status_text.setText(f"Preview: {self.preview_error}")

    # -- messages -----------------------------------------------------------------------------
    def show_message(self, title: str, text: str, icon=QMessageBox.Icon.Warning) -> QMessageBox:
        """A readable message that does not block the window."""
        box = QMessageBox(icon, title, text, QMessageBox.StandardButton.Ok, self)
        box.setWindowModality(Qt.WindowModality.WindowModal)
        self.messages.append(box)
        box.finished.connect(
            lambda _=0, b=box: self.messages.remove(b) if b in self.messages else None
        )
        box.open()
        return box

    # -- closing ------------------------------------------------------------------------------
    def closeEvent(self, event) -> None:
        if not self._confirm_discard():
            event.ignore()
            return
        if self.thread is not None:
            # Stop after the current step (a set-up under way finishes first): the thread
            # must end before the window that owns it.
            self.status_text.setText("Stopping the run…")
            self.thread.cancel()
            self.thread.wait()
        if self.job is not None:  # an export or render: stop it, leaving nothing half-written
            self.job.cancel()
            self.job.wait(30_000)
        self.thumbnails.stop()
        self.viewport.close_view()
        event.accept()


def run_app(scene_path: str | None = None, out: str | None = None) -> int:
    """``coffeesim gui``: open the window and run until it is closed; the exit status."""
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("coffeesim")
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
    window = MainWindow(scene_path, session_dir=out)
    window.show()
    return app.exec()


__all__ = ["MainWindow", "run_app"]
