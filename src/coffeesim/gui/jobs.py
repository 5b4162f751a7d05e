"""File → Export… and File → Render video… of a run folder: the dialogs that ask what to write,
and the jobs that write it off the GUI thread, each with progress and a cancel.

- :class:`ExportJob`: :func:`coffeesim.export.export_run` in a QThread (no drawing involved),
  cancelled through its ``cancel`` hook; a cancelled or failed export leaves nothing on disk.
- :class:`RenderJob`: :func:`coffeesim.render.render_run` in a child process
  (``coffeesim.gui.render_job``), so that the offscreen render and the window's VTK view never
  share a thread; cancelled through the child's stdin, it leaves no partial file and keeps an
  earlier file of the same name.

Both emit ``progressed(done, total)``, then one of ``succeeded(text)``,
``failed(title, message)`` or ``cancelled(text)``.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import traceback
from pathlib import Path

from PySide6.QtCore import QObject, QProcess, QProcessEnvironment, QThread, QTimer, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from ..export import FORMATS, ExportCancelled, ExportError, export_run
from ..render.cameras import CAMERAS, VIEWS
from ..runfolder import OutputError

SIZES = ((640, 360), (1280, 720), (1920, 1080), (3840, 2160))
RENDER_FILTER = "MP4 video (*.mp4);;Animated GIF (*.gif);;PNG still(s) (*.png)"
CANCEL_GRACE_MS = 10_000
"""How long a cancelled render may take to reach its next frame before it is terminated."""


def _unexpected(exc: BaseException) -> str:
    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" (at {Path(where.filename).name}:{where.lineno})" if where else ""
    return f"{type(exc).__name__}: {exc}{at}"


def _child_environment() -> QProcessEnvironment:
    """The environment of a child process, which must import this very package."""
    env = QProcessEnvironment.systemEnvironment()
    src = str(Path(__file__).resolve().parents[2])
    paths = [src, *[p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]]
    env.insert("PYTHONPATH", os.pathsep.join(dict.fromkeys(paths)))
    return env


class ExportJob(QThread):
    """One export_run of a run folder (arguments as export_run's)."""

    progressed = Signal(int, int)
    succeeded = Signal(str)
    failed = Signal(str, str)
    cancelled = Signal(str)

    def __init__(self, run_dir, out_dir, formats, frames: range, force: bool, parent=None):
        super().__init__(parent)
        self.args = (Path(run_dir), Path(out_dir), tuple(formats), frames, force)
        self._cancel = threading.Event()
        self.result = None

    def cancel(self) -> None:
        self._cancel.set()

    def run(self) -> None:  # in the worker thread
        run_dir, out, formats, frames, force = self.args
        try:
            self.result = export_run(
                run_dir, out, formats, frames=frames, force=force,
                progress=self.progressed.emit, cancel=self._cancel.is_set,
            )  # fmt: skip
        except ExportCancelled:
            self.cancelled.emit(f"Export cancelled: nothing was written to {out}")
        except ExportError as exc:
            self.failed.emit("Cannot export", str(exc))
        except OutputError as exc:
            self.failed.emit("The export failed", f"{exc}\n\nNothing of this export was kept.")
        except Exception as exc:
            self.failed.emit("The export failed", _unexpected(exc))
        else:
            r = self.result.frames
            self.succeeded.emit(
                f"Exported frames {r.start}-{r[-1]} ({len(r)}) as {', '.join(formats)} to {out}"
            )


class RenderJob(QObject):
    """One render_run of a run folder, in a child process. settings: run_dir, output, first,
    last, size, camera, view (and fps) as coffeesim.gui.render_job reads them."""

    progressed = Signal(int, int)
    succeeded = Signal(str)
    failed = Signal(str, str)
    cancelled = Signal(str)
    finished = Signal()

    def __init__(self, settings: dict, parent=None):
        super().__init__(parent)
        self.settings = dict(settings)
        self.process: QProcess | None = None
        self.written: list[str] = []
        self._buffer = b""
        self._error: list[str] = []
        self._cancelled = False
        self._was_cancelled = False
        self._grace = QTimer(self)
        self._grace.setSingleShot(True)
        self._grace.timeout.connect(self._terminate)

    def start(self) -> None:
        proc = QProcess(self)
        proc.setProgram(sys.executable)
        proc.setArguments(["-m", "coffeesim.gui.render_job", json.dumps(self.settings)])
        proc.setProcessEnvironment(_child_environment())
        proc.readyReadStandardOutput.connect(self._read)
        proc.finished.connect(self._finished)
        proc.errorOccurred.connect(self._error_occurred)
        self.process = proc
        proc.start()

    def isRunning(self) -> bool:  # as QThread's, so the window treats both jobs alike
        return self.process is not None

    def wait(self, ms: int = 30_000) -> bool:
        if self.process is None:
            return True
        return self.process.waitForFinished(ms)

    def cancel(self) -> None:
        if self.process is None or self._was_cancelled:
            return
        self._was_cancelled = True
        self.process.write(b"cancel\n")
        self._grace.start(CANCEL_GRACE_MS)

    def _terminate(self) -> None:
        if self.process is not None:
            self.process.terminate()

    def _read(self, last: bool = False) -> None:
        if self.process is None:
            return
        self._buffer += bytes(self.process.readAllStandardOutput())
        if last:
            self._buffer += b"\n"
        *lines, self._buffer = self._buffer.split(b"\n")
        for raw in lines:
            line = raw.decode("utf-8", "replace").rstrip()
            if self._error:  # the rest of an error message
                if line:
                    self._error.append(line)
                continue
            word, _, rest = line.partition(" ")
            if word == "progress":
                done, total = (int(v) for v in rest.split())
                self.progressed.emit(done, total)
            elif word == "done":
                self.written = json.loads(rest)
            elif word == "cancelled":
                self._cancelled = True
            elif word == "error":
                self._error.append(rest)

    def _finished(self, code: int, _status) -> None:
        self._read(last=True)
        self._grace.stop()
        proc, self.process = self.process, None
        out = self.settings["output"]
        if self._cancelled or (self._was_cancelled and code != 0 and not self._error):
            self.cancelled.emit(f"Render cancelled: no partial file was left ({out} untouched)")
        elif code == 0 and self.written:
            where = self.written[0] if len(self.written) == 1 else (
                f"{len(self.written)} stills in {Path(self.written[0]).parent}"
            )  # fmt: skip
            first, last = self.settings["first"], self.settings["last"]
            self.succeeded.emit(f"Rendered frames {first}-{last} to {where}")
        else:
            message = "\n".join(self._error)
            if not message:
                err = bytes(proc.readAllStandardError()).decode("utf-8", "replace").strip()
                message = err.splitlines()[-1] if err else f"the renderer stopped (exit {code})"
            self.failed.emit("Cannot render the video", message)
        proc.deleteLater()
        self.finished.emit()

    def _error_occurred(self, error) -> None:
        if error == QProcess.ProcessError.FailedToStart and self.process is not None:
            proc, self.process = self.process, None
            self.failed.emit("Cannot render the video", proc.errorString())
            proc.deleteLater()
            self.finished.emit()


# -- dialogs ---------------------------------------------------------------------------------


def _path_row(edit: QLineEdit, browse) -> QWidget:
    row = QWidget()
    layout = QHBoxLayout(row)
    layout.setContentsMargins(0, 0, 0, 0)
    layout.addWidget(edit, 1)
    button = QPushButton("Browse…")
    button.clicked.connect(browse)
    layout.addWidget(button)
    return row


class _FramesRow(QWidget):
    """First and last frame of the run (inclusive), each within 0..count-1."""

    def __init__(self, count: int, parent=None):
        super().__init__(parent)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.first = QSpinBox()
        self.last = QSpinBox()
        for box in (self.first, self.last):
            box.setRange(0, max(count - 1, 0))
        self.last.setValue(max(count - 1, 0))
        self.first.valueChanged.connect(lambda v: self.last.setMinimum(v))
        self.last.valueChanged.connect(lambda v: self.first.setMaximum(v))
        layout.addWidget(QLabel("from"))
        layout.addWidget(self.first)
        layout.addWidget(QLabel("to"))
        layout.addWidget(self.last)
        layout.addWidget(QLabel(f"(the run has frames 0-{count - 1})"))
        layout.addStretch(1)

    def range(self) -> range:
        return range(self.first.value(), self.last.value() + 1)


class _RunDialog(QDialog):
    """A dialog about one run: the run folder and its frame count on top, then the subclass's
    form (``self.form``), then OK (named for what it does) and Cancel."""

    def __init__(self, title: str, run_dir: Path, count: int, parent=None):
        super().__init__(parent)
        self.setWindowTitle(title)
        self.run_dir = Path(run_dir)
        self._column = QVBoxLayout(self)
        self._column.addWidget(QLabel(f"Run: {self.run_dir} ({count} frames)"))
        self.form = QFormLayout()

    def _add_buttons(self, ok_text: str) -> None:
        """Puts the form in place and the buttons under it."""
        self._column.addLayout(self.form)
        self.buttons = QDialogButtonBox(
            QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
        )
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setText(ok_text)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        self._column.addWidget(self.buttons)


class ExportDialog(_RunDialog):
    """What to export of a run: formats, output folder, frames, replace an earlier export."""

    def __init__(self, run_dir: Path, count: int, parent=None):
        super().__init__("Export the run", run_dir, count, parent)
        form = self.form
        formats = QWidget()
        fl = QVBoxLayout(formats)
        fl.setContentsMargins(0, 0, 0, 0)
        self.format_boxes: dict[str, QCheckBox] = {}
        for name, (ext, what) in FORMATS.items():
            box = QCheckBox(f"{name}  ({what}; .{ext})")
            box.setChecked(name == "ply")
            box.toggled.connect(self._check)
            fl.addWidget(box)
            self.format_boxes[name] = box
        form.addRow("Formats", formats)
        self.out = QLineEdit(str(self.run_dir / "export"))
        self.out.textChanged.connect(self._check)
        form.addRow("Output folder", _path_row(self.out, self._browse))
        self.frames = _FramesRow(count)
        form.addRow("Frames", self.frames)
        self.force = QCheckBox("Replace an earlier export in that folder")
        form.addRow("", self.force)
        self._add_buttons("Export")
        self._check()

    def formats(self) -> list[str]:
        return [name for name, box in self.format_boxes.items() if box.isChecked()]

    def _check(self) -> None:
        ok = bool(self.formats()) and bool(self.out.text().strip())
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(ok)

    def _browse(self) -> None:
        path = QFileDialog.getExistingDirectory(self, "Export into", self.out.text())
        if path:
            self.out.setText(path)


class RenderDialog(_RunDialog):
    """What to render of a run: output file, camera, particles or surface, size, frames."""

    def __init__(self, run_dir: Path, count: int, camera: str, view: str, parent=None):
        super().__init__("Render a video of the run", run_dir, count, parent)
        form = self.form
        self.out = QLineEdit(str(self.run_dir / "render.mp4"))
        self.out.setToolTip(
            "*.mp4 (H.264), *.gif, NAME.png (one frame; several: NAME_NNNNNN.png) or a folder "
            "for PNG stills"
        )
        self.out.textChanged.connect(self._check)
        form.addRow("Output file", _path_row(self.out, self._browse))
        self.camera = QComboBox()
        for name in CAMERAS:
            self.camera.addItem(name, name)
        self.camera.setCurrentIndex(max(self.camera.findData(camera), 0))
        form.addRow("Camera", self.camera)
        self.view = QComboBox()
        for name in VIEWS:
            self.view.addItem(name, name)
        self.view.setCurrentIndex(max(self.view.findData(view), 0))
        self.view.setToolTip("particles: shaded spheres; surface: the reconstructed liquid surface")
        form.addRow("Liquid drawn as", self.view)
        self.size = QComboBox()
        for w, h in SIZES:
            self.size.addItem(f"{w} × {h}", (w, h))
        self.size.setCurrentIndex(1)
        form.addRow("Size", self.size)
        self.frames = _FramesRow(count)
        form.addRow("Frames", self.frames)
        self._add_buttons("Render")

    def settings(self) -> dict:
        frames = self.frames.range()
        return {
            "run_dir": str(self.run_dir),
            "output": self.out.text().strip(),
            "first": frames.start,
            "last": frames[-1],
            "size": list(self.size.currentData()),
            "camera": self.camera.currentData(),
            "view": self.view.currentData(),
        }

    def _check(self) -> None:
        ok = bool(self.out.text().strip())
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(ok)

    def _browse(self) -> None:
        path, chosen = QFileDialog.getSaveFileName(
            self, "Render to", self.out.text(), RENDER_FILTER
        )
        if path:
            if not Path(path).suffix:
                path += {"A": ".gif", "P": ".png"}.get(chosen[:1], ".mp4")
            self.out.setText(path)


__all__ = ["ExportDialog", "ExportJob", "RenderDialog", "RenderJob"]
