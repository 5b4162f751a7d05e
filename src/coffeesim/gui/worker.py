"""The simulation off the GUI thread: :class:`SimulationThread` builds the
:class:`~coffeesim.sim.simulation.Simulation` and runs it into a run folder, the same
``Simulation.run`` the command line calls, reporting progress through Qt signals (queued to the
window's thread) and stopping between two steps once :meth:`SimulationThread.cancel` is called.

Frames are not sent through signals: they go to the run folder, which the viewport reads
(only frame indices and immutable frames cross threads).
"""

from __future__ import annotations

import threading
import time
import traceback
from pathlib import Path

from PySide6.QtCore import QThread, Signal

from ..runfolder import OutputError
from ..scene import Scene
from ..sim.simulation import BlowUpError, Progress, Simulation, SimulationError

PROGRESS_INTERVAL = 0.1
"""Least wall time [s] between two progress signals (the run reports after every step)."""


class SimulationThread(QThread):
    """One run of a scene into out_dir (a new folder).

    Signals: ``prepared(particles, wall_particles, estimate)`` once the simulation is set up,
    ``progress(Progress)`` at most every PROGRESS_INTERVAL s, ``done(summary)`` when the run
    finished or was cancelled (frames kept), ``failed(title, message)`` when it could not
    start or stopped on an error (frames written so far kept).
    """

    prepared = Signal(int, int, str)
    progress = Signal(object)
    done = Signal(object)
    failed = Signal(str, str)

    def __init__(self, scene: Scene, base_dir: str | Path | None, out_dir: str | Path, parent=None):
        super().__init__(parent)
        self.scene = scene
        self.base_dir = base_dir
        self.out_dir = Path(out_dir)
        self._cancel = threading.Event()
        self._last_report = 0.0
        self._last_frame = -1
        self.summary = None

    def cancel(self) -> None:
        """Ask the run to stop after its current step (it keeps the frames written)."""
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def _report(self, p: Progress) -> None:
        now = time.perf_counter()
        if now - self._last_report >= PROGRESS_INTERVAL or p.frame != self._last_frame:
            self._last_report = now
            self._last_frame = p.frame
            self.progress.emit(p)

    def run(self) -> None:  # in the worker thread
        try:
            sim = Simulation(self.scene, base_dir=self.base_dir)
        except SimulationError as exc:
            self.failed.emit("Cannot simulate this scene", str(exc))
            return
        except Exception as exc:  # a bug should be a message, never a dead window
            self.failed.emit("Cannot simulate this scene", _unexpected(exc))
            return
        self.prepared.emit(len(sim.state), len(sim.boundary), sim.estimate().describe())
        if self._cancel.is_set():
            self.done.emit(None)
            return
        try:
            self.summary = sim.run(self.out_dir, progress=self._report, cancel=self._cancel.is_set)
        except BlowUpError as exc:
            self.failed.emit(
                "The simulation blew up",
                f"{exc}\n\nThe frames written before it are kept in {self.out_dir}.",
            )
            return
        except OutputError as exc:
            self.failed.emit("Cannot write the frames", str(exc))
            return
        except SimulationError as exc:
            self.failed.emit("The simulation stopped", str(exc))
            return
        except Exception as exc:
            self.failed.emit("The simulation stopped", _unexpected(exc))
            return
        self.done.emit(self.summary)


def _unexpected(exc: BaseException) -> str:
    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" (at {Path(where.filename).name}:{where.lineno})" if where else ""
    return f"{type(exc).__name__}: {exc}{at}"


__all__ = ["SimulationThread"]
