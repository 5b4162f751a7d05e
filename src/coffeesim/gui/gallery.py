"""The Coffee tab's galleries: the built-in machines and cups as pictures to click
(:class:`ModelGallery`), and the loader that gets their thumbnails (:class:`ThumbnailLoader`)
from the disk cache, rendering missing ones in a child process so the window never waits.

Choosing a picture edits the scene as a scene file's ``[cup] model`` / ``[machine] model`` does:
a built-in name, "none", or the path of a mesh file of your own (the last tile, "Your file…",
asks for it; a scene that names a file shows it there).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from PySide6.QtCore import (
    QObject,
    QProcess,
    QProcessEnvironment,
    QRectF,
    QSize,
    Qt,
    QTimer,
    Signal,
)
from PySide6.QtGui import QColor, QIcon, QPainter, QPen, QPixmap
from PySide6.QtWidgets import QFileDialog, QListView, QListWidget, QListWidgetItem, QStyle

from ..scene import Scene
from ..scene.fields import field_spec
from . import thumbnails
from .editor import SceneEditor

USER = "\0user-file"
"""Item data of the "Your file…" tile (no model is called that)."""

LAUNCH_DELAY_MS = 300
"""How long after the window is made the child that draws missing thumbnails starts."""

MESH_FILTER = "Mesh files (*.obj *.stl *.ply *.glb *.gltf *.off);;All files (*)"


def _blank(size: tuple[int, int]) -> QPixmap:
    pix = QPixmap(*size)
    pix.fill(QColor("#ebe8e3"))
    return pix


def placeholder_icon(text: str, size: tuple[int, int] = thumbnails.SIZE) -> QIcon:
    """A plain tile (while the thumbnail is being drawn, or for "none")."""
    pix = _blank(size)
    p = QPainter(pix)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    p.setPen(QPen(QColor("#9a948c"), 1.5, Qt.PenStyle.DashLine))
    p.drawRoundedRect(QRectF(8, 8, size[0] - 16, size[1] - 16), 8, 8)
    p.setPen(QColor("#7a746c"))
    p.drawText(QRectF(0, 0, *size), Qt.AlignmentFlag.AlignCenter, text)
    p.end()
    return QIcon(pix)


class ModelGallery(QListWidget):
    """The models a scene's ``[table] model`` can name, as tiles in a wrapping grid.

    table: "cup" or "machine"; choices: (value, label) of the built-in models and "none";
    scene_dir(): the folder of the scene file, which a user's file path is relative to (None
    for a scene not saved yet: its path is then stored absolute, so that saving the scene
    anywhere keeps it).
    ``refused(reason)`` when the scene refuses a choice.
    """

    refused = Signal(str)

    def __init__(
        self,
        editor: SceneEditor,
        table: str,
        choices: Sequence[tuple[str, str]],
        scene_dir: Callable[[], Path | None],
        parent=None,
    ):
        super().__init__(parent)
        self.editor = editor
        self.table = table
        self.path = (table, "model")
        self.spec = field_spec(self.path)
        self.help = self.spec.description
        self._scene_dir = scene_dir
        self._loading = False
        w, h = thumbnails.SIZE
        self.setViewMode(QListView.ViewMode.IconMode)
        self.setIconSize(QSize(w, h))
        self.setGridSize(QSize(w + 10, h + 40))
        self.setTextElideMode(Qt.TextElideMode.ElideNone)
        self.setSpacing(2)
        self.setMovement(QListView.Movement.Static)
        self.setResizeMode(QListView.ResizeMode.Adjust)
        self.setWrapping(True)
        self.setWordWrap(True)
        self.setSelectionMode(QListWidget.SelectionMode.SingleSelection)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setToolTip(self.help)
        self.items: dict[str, QListWidgetItem] = {}
        for value, label in choices:
            item = QListWidgetItem(label)
            item.setData(Qt.ItemDataRole.UserRole, value)
            item.setToolTip(label.replace("\n", ", "))
            item.setTextAlignment(Qt.AlignmentFlag.AlignHCenter | Qt.AlignmentFlag.AlignTop)
            text = "nothing" if value == "none" else "drawing…"
            item.setIcon(placeholder_icon(text))
            self.addItem(item)
            self.items[value] = item
        self.user_item = QListWidgetItem("Your file…")
        self.user_item.setData(Qt.ItemDataRole.UserRole, USER)
        self.user_item.setTextAlignment(Qt.AlignmentFlag.AlignHCenter | Qt.AlignmentFlag.AlignTop)
        self.user_item.setToolTip(f"A mesh file of your own (OBJ, STL, PLY, GLB) as the {table}")
        pix = _blank(thumbnails.SIZE)
        p = QPainter(pix)
        icon = self.style().standardIcon(QStyle.StandardPixmap.SP_DirOpenIcon)
        p.drawPixmap((w - 48) // 2, (h - 48) // 2, icon.pixmap(48, 48))
        p.end()
        self.user_item.setIcon(QIcon(pix))
        self.addItem(self.user_item)
        self.user_file: str | None = None  # the file the scene names, if it names one
        self.pictured: set[str] = set()  # the models whose thumbnail is shown
        self.currentItemChanged.connect(self._current_changed)
        self.itemClicked.connect(self._clicked)
        self.itemActivated.connect(self._clicked)  # Enter on a tile
        editor.changed.connect(self.load)
        self.load(editor.scene)

    # -- showing the scene --------------------------------------------------------------------
    def model(self, scene: Scene) -> str:
        settings = getattr(scene, self.table)
        return "none" if settings is None else settings.model

    def currentData(self):
        """The chosen model (a built-in name, "none", or the user's file path)."""
        item = self.currentItem()
        if item is None:
            return None
        value = item.data(Qt.ItemDataRole.UserRole)
        return self.user_file if value == USER else value

    def load(self, scene: Scene) -> None:
        model = self.model(scene)
        item = self.items.get(model)
        if item is None:  # a file of the user's
            self.user_file = model
            self.user_item.setText(f"Your file:\n{Path(model).name}")
            self.user_item.setToolTip(f"{model}\n(click to choose another file)")
            item = self.user_item
        else:
            self.user_file = None
            self.user_item.setText("Your file…")
            self.user_item.setToolTip(
                f"A mesh file of your own (OBJ, STL, PLY, GLB) as the {self.table}"
            )
        self._loading = True
        self.setCurrentItem(item)
        self._loading = False

    def unpictured(self) -> None:
        """The tiles still waiting for a picture show their name instead (none will come)."""
        for value, item in self.items.items():
            if value not in self.pictured and value != "none":
                item.setIcon(placeholder_icon(item.text().split("\n")[0]))

    def set_thumbnail(self, name: str, path: str | Path) -> None:
        item = self.items.get(name)
        pix = QPixmap(str(path))
        if item is not None and not pix.isNull():
            item.setIcon(QIcon(pix))
            self.pictured.add(name)

    # -- a person's choice --------------------------------------------------------------------
    def _current_changed(self, item, _previous) -> None:
        # A built-in tile takes effect when it becomes current (a click, the arrow keys, typing
        # its name); "Your file…" only when clicked or entered, as it opens a file dialog.
        if self._loading or item is None or item is self.user_item:
            return
        self.choose(item)

    def _clicked(self, item) -> None:
        if item is self.user_item and not self._loading:
            self.choose(item)

    def choose(self, item: QListWidgetItem) -> bool:
        """Make the scene use this tile's model; True if the scene took it."""
        value = item.data(Qt.ItemDataRole.UserRole)
        if value == USER:
            value = self.ask_file()
            if value is None:
                self.load(self.editor.scene)  # nothing chosen: back to the scene's model
                return False
        problem = self.editor.try_set((self.table, "model"), value)  # adds an unset table
        if problem is not None:
            self.load(self.editor.scene)
            reason = f"Refused {value}: {problem}."
            self.setToolTip(f"{reason}\n\n{self.help}")
            self.refused.emit(reason)
            return False
        self.setToolTip(self.help)
        return True

    def ask_file(self) -> str | None:
        """The user's mesh file, as the scene stores it: relative to the scene file's folder
        when it is inside it, else absolute; None if the person chose nothing."""
        base = self._scene_dir()
        start = str(base if base is not None else Path.cwd())
        if self.user_file:
            start = str(Path(start) / self.user_file)
        path, _ = QFileDialog.getOpenFileName(
            self, f"A mesh file as the {self.table}", start, MESH_FILTER
        )
        if not path:
            return None
        p = Path(path).resolve()
        if base is None:
            return str(p)
        try:
            return p.relative_to(Path(base).resolve()).as_posix()
        except ValueError:
            return str(p)

    # -- size ---------------------------------------------------------------------------------
    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._fit_height()

    def showEvent(self, event) -> None:
        super().showEvent(event)
        self._fit_height()

    def _fit_height(self) -> None:
        """As tall as its rows of tiles (no scrolling inside the tab's own scroll area)."""
        grid = self.gridSize()
        per_row = max(1, self.viewport().width() // max(grid.width(), 1))
        rows = -(-self.count() // per_row)
        height = rows * grid.height() + 2 * self.frameWidth() + 6
        if self.height() != height:
            self.setFixedHeight(height)


class ThumbnailLoader(QObject):
    """The galleries' pictures: from the cache folder when there, else rendered by a child
    process (``python -m coffeesim.gui.thumbnails``). ``ready(kind, name, path)`` for each
    picture as it is available; ``idle()`` when nothing is left to do; ``error`` says why the
    child failed (None when it did not)."""

    ready = Signal(str, str, str)
    idle = Signal()

    def __init__(self, folder: Path | None = None, parent: QObject | None = None):
        super().__init__(parent)
        self.folder = thumbnails.cache_dir() if folder is None else Path(folder)
        self.process: QProcess | None = None
        self.error: str | None = None
        self.rendered: list[tuple[str, str]] = []  # what the child drew this time
        self._buffer = b""
        self._pending: list[tuple[str, str]] = []  # to draw, once the window is on screen

    def cached(self) -> dict[tuple[str, str], Path]:
        """The pictures already on disk, by (kind, name)."""
        out = {}
        for kind in thumbnails.KINDS:
            for name in thumbnails.builtin_models(kind):
                path = thumbnails.thumbnail_path(kind, name, self.folder)
                if path.is_file():
                    out[(kind, name)] = path
        return out

    @property
    def busy(self) -> bool:
        return self.process is not None or bool(self._pending)

    def start(self, delay_ms: int = LAUNCH_DELAY_MS) -> None:
        """Emit ready for the cached pictures now; render the missing ones in the background,
        starting after delay_ms (the window draws itself first)."""
        for (kind, name), path in self.cached().items():
            self.ready.emit(kind, name, str(path))
        self._pending = thumbnails.missing(self.folder)
        if not self._pending:
            self.idle.emit()
            return
        QTimer.singleShot(delay_ms, self, self._launch)

    def _launch(self) -> None:
        todo, self._pending = self._pending, []
        if not todo:  # stopped meanwhile
            return
        proc = QProcess(self)
        proc.setProgram(sys.executable)
        proc.setArguments(
            ["-m", "coffeesim.gui.thumbnails", str(self.folder)] + [f"{k}:{n}" for k, n in todo]
        )
        env = QProcessEnvironment.systemEnvironment()
        # The child must find this very package (an editable install may point elsewhere).
        src = str(Path(__file__).resolve().parents[2])
        paths = [src, *[p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]]
        env.insert("PYTHONPATH", os.pathsep.join(dict.fromkeys(paths)))
        proc.setProcessEnvironment(env)
        proc.readyReadStandardOutput.connect(lambda: self._read(proc))
        proc.finished.connect(self._finished)
        proc.errorOccurred.connect(self._failed_to_start)
        self.process = proc
        proc.start()

    def _read(self, proc: QProcess, last: bool = False) -> None:
        self._buffer += bytes(proc.readAllStandardOutput())
        if last:
            self._buffer += b"\n"
        *lines, self._buffer = self._buffer.split(b"\n")
        for raw in lines:
            parts = raw.decode("utf-8", "replace").strip().split(" ", 3)
            if len(parts) == 4 and parts[0] == "done":
                self.rendered.append((parts[1], parts[2]))
                self.ready.emit(parts[1], parts[2], parts[3])

    def _finished(self, code: int, _status) -> None:
        proc, self.process = self.process, None
        if proc is None:
            return
        self._read(proc, last=True)
        if code != 0:
            err = bytes(proc.readAllStandardError()).decode("utf-8", "replace").strip()
            last = err.splitlines()[-1] if err else f"exit status {code}"
            self.error = f"the thumbnails could not be drawn ({last})"
        proc.deleteLater()
        self.idle.emit()

    def _failed_to_start(self, error) -> None:
        if error == QProcess.ProcessError.FailedToStart and self.process is not None:
            self.error = f"the thumbnails could not be drawn ({self.process.errorString()})"
            proc, self.process = self.process, None
            proc.deleteLater()
            self.idle.emit()

    def stop(self) -> None:
        """Stop a child still drawing (it removes a half-written file as it goes)."""
        self._pending = []
        proc, self.process = self.process, None
        if proc is None:
            return
        proc.finished.disconnect(self._finished)
        proc.terminate()
        if not proc.waitForFinished(3000):
            proc.kill()
            proc.waitForFinished(1000)
        proc.deleteLater()


__all__ = ["USER", "ModelGallery", "ThumbnailLoader", "placeholder_icon"]
