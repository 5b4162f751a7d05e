"""Export and render from the File menu: the dialog that asks what to write, then the job
in its thread with a progress dialog that can cancel it. Both work on the last run, or the run
folder opened.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox, QProgressDialog

from ..runfolder import OutputError, open_cache
from .jobs import ExportDialog, ExportJob, RenderDialog, RenderJob

D = TypeVar("D", ExportDialog, RenderDialog)


class JobControls:
    """The export and render part of :class:`~coffeesim.gui.app.MainWindow` (mixed into it):
    ``job`` is the export or render under way (None when there is none), ``job_dialog`` its
    progress dialog, ``job_run`` the run folder they work on."""

    def _init_jobs(self) -> None:
        self.job: ExportJob | RenderJob | None = None
        self.job_dialog: QProgressDialog | None = None
        self.job_run: Path | None = None
        self.job_cancelling = False
        self._job_doing = ""

    def _update_run_actions(self) -> None:
        on = self.job_run is not None and not self.running and self.job is None
        for action in (self.export_action, self.render_action):
            action.setEnabled(on)
        why = "" if on else (
            "Needs a run: Simulate, or File > Open run folder" if self.job_run is None
            else "Wait for the run (or the export or render) to end"
        )  # fmt: skip
        self.export_action.setToolTip(why or f"Export {self.job_run}")
        self.render_action.setToolTip(why or f"Render {self.job_run}")

    def _run_for_jobs(self) -> tuple[Path, int] | None:
        """The run folder and its frame count, when an export or render may start now (a
        run that cannot be read, or holds no frames, is said in a message)."""
        if self.job_run is None or self.job is not None or self.running:
            return None
        try:
            count = len(open_cache(self.job_run))
        except OutputError as exc:
            self.show_message("Cannot use the run", str(exc))
            return None
        if count == 0:
            self.show_message("Nothing to write", f"{self.job_run} holds no frames.")
            return None
        return self.job_run, count

    def _ask(self, dialog: D, start: Callable[[D], None]) -> D:
        """Open dialog; start(dialog) once the person accepts it."""
        dialog.accepted.connect(lambda: start(dialog))
        dialog.open()
        return dialog

    def export_dialog(self) -> ExportDialog | None:
        """File > Export…: ask what to export, then export it with a progress dialog."""
        got = self._run_for_jobs()
        if got is None:
            return None
        self.export_form = ExportDialog(*got, parent=self)  # for who looks (tests)
        return self._ask(self.export_form, self._start_export)

    def _start_export(self, dialog: ExportDialog) -> None:
        out = dialog.out.text().strip()
        job = ExportJob(
            dialog.run_dir, out, dialog.formats(), dialog.frames.range(),
            dialog.force.isChecked(), self,
        )  # fmt: skip
        self._start_job(job, "Exporting", len(dialog.frames.range()))

    def render_dialog(self) -> RenderDialog | None:
        """File > Render video…: ask what to render, then render it with a progress dialog."""
        got = self._run_for_jobs()
        if got is None:
            return None
        view = self.viewport
        self.render_form = RenderDialog(
            *got, camera=view.camera.currentData(), view=view.liquid_view.currentData(),
            parent=self,
        )  # fmt: skip
        return self._ask(self.render_form, self._start_render)

    def _start_render(self, dialog: RenderDialog) -> None:
        settings = dialog.settings()
        if settings["size"][0] % 2 or settings["size"][1] % 2:
            settings["size"] = [v - v % 2 for v in settings["size"]]
        job = RenderJob(settings, self)
        self._start_job(job, "Rendering", settings["last"] - settings["first"] + 1)

    def _start_job(self, job, doing: str, total: int) -> None:
        self.job = job
        self.job_cancelling = False
        dialog = QProgressDialog(f"{doing} {self.job_run.name}…", "Cancel", 0, total, self)
        dialog.setWindowTitle(f"{doing}…")
        dialog.setWindowModality(Qt.WindowModality.WindowModal)
        dialog.setMinimumDuration(0)
        dialog.setAutoClose(False)
        dialog.setAutoReset(False)
        dialog.setValue(0)
        dialog.canceled.connect(self._cancel_job)
        self.job_dialog = dialog

        self._job_doing = doing
        # Bound methods of the window (not lambdas): Qt queues the worker thread's signals to
        # the window's thread, in the order they were sent.
        job.progressed.connect(self._job_progressed)
        job.succeeded.connect(self._job_ended)
        job.cancelled.connect(self._job_ended)
        job.failed.connect(self._job_failed)
        job.finished.connect(self._job_finished)
        self._update_run_actions()
        self.status_text.setText(f"{doing} {self.job_run}…")
        dialog.show()
        job.start()

    def _job_progressed(self, done: int, total: int) -> None:
        dialog, doing = self.job_dialog, self._job_doing
        if dialog is not None:
            dialog.setMaximum(total)
            dialog.setValue(done)
            dialog.setLabelText(f"{doing} {self.job_run.name}: frame {done} of {total}")
        if self.job is not None and not self.job_cancelling:
            self.status_text.setText(f"{doing}: frame {done} of {total}")

    def _cancel_job(self) -> None:
        if self.job is not None:
            self.job.cancel()
            self.job_cancelling = True
            self.status_text.setText(
                f"Cancelling: {self._job_doing.lower()} stops after this frame…"
            )

    def _job_ended(self, text: str) -> None:
        self.status_text.setText(text)

    def _job_failed(self, title: str, message: str) -> None:
        self.status_text.setText(f"{title}: {message.splitlines()[0]}")
        self.show_message(title, message, QMessageBox.Icon.Critical)

    def _job_finished(self) -> None:
        job, self.job = self.job, None
        if self.job_dialog is not None:
            self.job_dialog.canceled.disconnect()
            self.job_dialog.close()
            self.job_dialog.deleteLater()
            self.job_dialog = None
        if job is not None:
            job.deleteLater()
        self._update_run_actions()
