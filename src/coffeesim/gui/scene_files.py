"""Scene files and run folders from the File menu: new, open, save and save as (in the command
line's scene format), the recent scene files, and opening a run folder to replay it. Unsaved
changes are asked about before a scene is replaced.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QFileDialog, QMessageBox

from ..runfolder import OutputError
from ..scene import SceneError, default_scene, load_scene, loads_scene, save_scene

RECENT_KEY = "recent_scenes"
RECENT_MAX = 8


class SceneFiles:
    """The File menu's scene and run-folder part of :class:`~coffeesim.gui.app.MainWindow`
    (mixed into it): it keeps ``scene_path`` and the recent files in ``settings``."""

    def _confirm_discard(self) -> bool:
        """True if the scene may be replaced: no unsaved changes, or the person saved or
        discarded them."""
        if not self.editor.dirty:
            return True
        answer = QMessageBox.question(
            self,
            "Unsaved changes",
            "The scene has changes that are not saved. Save them?",
            QMessageBox.StandardButton.Save
            | QMessageBox.StandardButton.Discard
            | QMessageBox.StandardButton.Cancel,
            QMessageBox.StandardButton.Save,
        )
        if answer == QMessageBox.StandardButton.Save:
            return self.save()
        return answer == QMessageBox.StandardButton.Discard

    def new_scene(self) -> None:
        if self._confirm_discard():
            self.scene_path = None
            self.editor.replace(default_scene(), saved=True)

    def open_scene_dialog(self) -> None:
        if not self._confirm_discard():
            return
        path, _ = QFileDialog.getOpenFileName(
            self, "Open scene", str(self.base_dir), "Scene files (*.toml);;All files (*)"
        )
        if path:
            self.open_scene(path)

    def open_scene(self, path: str | Path) -> bool:
        try:
            scene = load_scene(path)
        except SceneError as exc:
            self.show_message("Cannot open the scene", str(exc))
            return False
        self.scene_path = Path(path)
        self._geometry = None
        self.preview_error = None
        self.editor.replace(scene, saved=True)
        self._remember(path)
        problem = f"; preview: {self.preview_error}" if self.preview_error else ""
        self.status_text.setText(f"Opened {path}{problem}")
        return True

    def save(self) -> bool:
        if self.scene_path is None:
            return self.save_as()
        return self.save_scene(self.scene_path)

    def save_as(self) -> bool:
        start = str(self.scene_path or self.base_dir / "scene.toml")
        path, _ = QFileDialog.getSaveFileName(
            self, "Save scene", start, "Scene files (*.toml);;All files (*)"
        )
        if not path:
            return False
        if not Path(path).suffix:
            path += ".toml"
        return self.save_scene(path)

    def save_scene(self, path: str | Path) -> bool:
        try:
            save_scene(self.scene, path)
        except (OSError, SceneError) as exc:
            self.show_message("Cannot save the scene", f"{path}: {exc}")
            return False
        self.scene_path = Path(path)
        self.editor.mark_saved()
        self._remember(path)
        self._scene_changed(self.scene)
        self.status_text.setText(f"Saved {path}")
        return True

    def open_run_dialog(self) -> None:
        path = QFileDialog.getExistingDirectory(self, "Open run folder", str(self.session_dir))
        if path:
            self.open_run(path)

    def open_run(self, path: str | Path) -> bool:
        """Replays a run folder and shows its scene in the tabs, so that what is played is
        what the tabs say (unsaved changes to the scene shown are asked about first)."""
        if self.running:
            self.show_message("A simulation is running", "Cancel it first, then open the run.")
            return False
        if not self._confirm_discard():
            return False
        try:
            cache = self.viewport.open_run(path)
        except OutputError as exc:
            self.show_message("Cannot open the run", str(exc))
            return False
        self.job_run = cache.path
        self._update_run_actions()
        note = ""
        try:
            scene = loads_scene(cache.scene_toml)
        except SceneError as exc:  # a run of an older version: replay it all the same
            note = f"; its scene is not shown in the tabs: {exc}"
        else:
            # The run folder keeps the scene; Save asks where to put a copy. The view keeps
            # the run, not a preview of its scene.
            self.scene_path = None
            self._geometry = self._geometry_of(scene)
            self.preview_error = None
            self.editor.replace(scene, saved=True)
        self.status_text.setText(
            f"Replaying {cache.path}: {len(cache)} frames ({cache.status}){note}"
        )
        return True

    # -- recent files -------------------------------------------------------------------------
    def recent_files(self) -> list[str]:
        value = self.settings.value(RECENT_KEY, [])
        if isinstance(value, str):  # QSettings gives one entry back as a plain string
            value = [value]
        return [str(v) for v in (value or []) if v]

    def _set_recent(self, files: list[str]) -> None:
        self.settings.setValue(RECENT_KEY, files[:RECENT_MAX])
        self.settings.sync()
        self._update_recent_menu()

    def _remember(self, path: str | Path) -> None:
        """Put a scene file at the top of File > Open recent (the last RECENT_MAX)."""
        full = str(Path(path).resolve())
        self._set_recent([full, *[f for f in self.recent_files() if f != full]])

    def _update_recent_menu(self) -> None:
        menu = self.recent_menu
        menu.clear()
        files = self.recent_files()
        for k, path in enumerate(files, 1):
            action = menu.addAction(f"&{k} {Path(path).name}   ({Path(path).parent})")
            action.setData(path)
            action.setToolTip(path)
            action.triggered.connect(lambda _=False, p=path: self.open_recent(p))
        if files:
            menu.addSeparator()
            menu.addAction("Clear the list").triggered.connect(lambda _=False: self._set_recent([]))
        else:
            menu.addAction("(no scene files yet)").setEnabled(False)
        menu.setEnabled(True)

    def open_recent(self, path: str) -> bool:
        """File > Open recent > path: open it; a file that is gone leaves the list, saying so."""
        if not Path(path).is_file():
            self._set_recent([f for f in self.recent_files() if f != path])
            self.show_message(
                "The scene file is gone",
                f"{path} no longer exists (moved, renamed or deleted); it has been removed from "
                "the recent files.",
            )
            return False
        if not self._confirm_discard():
            return False
        return self.open_scene(path)
