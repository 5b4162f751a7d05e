"""Simulate and Cancel: a run of the scene in its thread, into a new folder of the session,
with its progress and ETA in the status bar and its frames in the view as they come.
"""

from __future__ import annotations

import time
from pathlib import Path

from PySide6.QtWidgets import QMessageBox

from ..sim.simulation import Progress
from .worker import SimulationThread


class RunControls:
    """The run part of :class:`~coffeesim.gui.app.MainWindow` (mixed into it): ``thread`` is
    the run under way (None when there is none), ``run_dir`` the folder of the last one."""

    def _init_runs(self) -> None:
        self.thread: SimulationThread | None = None
        self.run_dir: Path | None = None
        self.runs = 0
        self.simulate_clicked_at: float | None = None  # perf_counter times, for who measures
        self.cancel_clicked_at: float | None = None
        self.run_ended_at: float | None = None

    @property
    def running(self) -> bool:
        return self.thread is not None

    def simulate(self) -> None:
        if self.running:
            return
        self.runs += 1
        self.run_dir = self.session_dir / f"run-{self.runs:03d}"
        while self.run_dir.exists():
            self.runs += 1
            self.run_dir = self.session_dir / f"run-{self.runs:03d}"
        self.simulate_clicked_at = time.perf_counter()
        thread = SimulationThread(self.scene, self.base_dir, self.run_dir, self)
        thread.prepared.connect(self._prepared)
        thread.progress.connect(self._progress)
        thread.done.connect(self._done)
        thread.failed.connect(self._failed)
        thread.finished.connect(self._thread_finished)
        self.thread = thread
        self.viewport.follow(self.run_dir)
        self._set_running(True)
        self.progress.setRange(0, 0)  # busy until the simulation is set up
        self.status_text.setText(f"Setting up the simulation → {self.run_dir}")
        thread.start()

    def cancel(self) -> None:
        if self.thread is not None:
            self.cancel_clicked_at = time.perf_counter()
            self.thread.cancel()
            self.status_text.setText("Cancelling: stopping after the current step…")

    def _set_running(self, on: bool) -> None:
        self.simulate_button.setEnabled(not on)
        self.simulate_action.setEnabled(not on)
        self.cancel_button.setEnabled(on)
        self.cancel_action.setEnabled(on)
        self.open_run_action.setEnabled(not on)
        self._update_run_actions()

    def _prepared(self, particles: int, walls: int, estimate: str) -> None:
        self.progress.setRange(0, 1000)
        self.progress.setValue(0)
        self.status_text.setText(
            f"Simulating {particles:,} particles (+{walls:,} wall): {estimate}"
        )

    def _progress(self, p: Progress) -> None:
        self.progress.setValue(round(p.fraction * 1000))
        eta = p.eta
        eta_text = "–" if eta is None else (f"{eta:.0f} s" if eta < 90 else f"{eta / 60:.0f} min")
        self.status_text.setText(
            f"t = {p.time:.3f} / {p.duration:g} s · computing frame {p.frame} of {p.frames - 1} · "
            f"{p.particles:,} particles · {p.steps_per_second:.0f} steps/s · ETA {eta_text}"
        )

    def _done(self, summary) -> None:
        if summary is None:
            self.status_text.setText("Cancelled before the first step")
        elif summary.status == "cancelled":
            self.status_text.setText(
                f"Cancelled ({summary.message}): {summary.frames} frames kept in {self.run_dir}"
            )
        else:
            self.progress.setValue(1000)
            self.status_text.setText(
                f"Finished: {summary.frames} frames, {summary.particles:,} particles, "
                f"{summary.steps:,} steps in {summary.wall_time:.1f} s → {self.run_dir}"
            )

    def _failed(self, title: str, message: str) -> None:
        self.status_text.setText(f"{title}: {message.splitlines()[0]}")
        self.show_message(title, message, QMessageBox.Icon.Critical)

    def _thread_finished(self) -> None:
        self.run_ended_at = time.perf_counter()
        thread, self.thread = self.thread, None
        if thread is not None:
            thread.deleteLater()
        self.viewport.stop_following()
        if self.viewport.frames > 0 and self.viewport.cache is not None:
            self.job_run = self.viewport.cache.path  # Export and Render work on this run now
        self._set_running(False)
        self.progress.setRange(0, 1000)
        # Edits made during the run: the next preview shows them (the run stays on view).
