"""The 3D view beside the tabs, with its camera menu and the timeline.

Before a run it previews the scene (machine, cup, table, tank from ``build_world`` and
``scene_objects``, the spawn blocks as translucent solids and the pours' nozzles as small
markers); during a run it polls the run folder and shows the newest frame as it arrives; after
it, the timeline (slider, play/pause, step) scrubs the cached frames. The drawing itself is the
renderer's :class:`coffeesim.render.SceneView`, given the pyvistaqt interactor as its plotter.
"""

from __future__ import annotations

import contextlib
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pyvista as pv
from PySide6.QtCore import Qt, QThread, QTimer, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QSlider,
    QStyle,
    QToolButton,
    QVBoxLayout,
    QWidget,
)
from pyvistaqt import QtInteractor

from ..render.cameras import CAMERAS, COLOR_BY, VIEWS
from ..render.scene_view import ScalarColors, SceneView, bounds_of
from ..render.video import frame_whole_run, rounded_limits
from ..runfolder import OutputError, RunCache, open_cache
from ..scene import Scene
from ..sim.world import WorldError, build_world, scene_objects

POLL_MS = 150
"""How often the run folder is looked at during a run [ms]."""

SURFACES_KEPT = 24
"""Reconstructed surfaces kept in memory (the frames shown last), so scrubbing back and forth
over them redraws at once."""

SPAWN_LOOK = dict(color="#4f8fd0", opacity=0.35, smooth_shading=True)
NOZZLE_LOOK = dict(color="#d04f3a", smooth_shading=True)


class Viewport(QWidget):
    """The 3D view (``interactor``, drawn through ``view``), a camera menu and a timeline.

    ``frame_shown(index, time)`` is emitted after a frame of a run is drawn.
    """

    frame_shown = Signal(int, float)

    @staticmethod
    def _choice(
        bar: QHBoxLayout, label: str, names, tip: str, chosen, current: str | None = None
    ) -> QComboBox:
        """A labelled drop-down of names on the tool bar showing current (else the first),
        calling chosen when the person changes it."""
        bar.addWidget(QLabel(label))
        box = QComboBox()
        for name in names:
            box.addItem(name, name)
        if current is not None:
            box.setCurrentIndex(box.findData(current))
        box.setToolTip(tip)
        bar.addWidget(box)
        box.currentIndexChanged.connect(chosen)
        return box

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)

        bar = QHBoxLayout()
        self.camera = self._choice(
            bar, "Camera", CAMERAS,
            "Look at the scene from a preset direction (drag to orbit)", self._camera_chosen,
            current="three-quarter",
        )  # fmt: skip
        self.liquid_view = self._choice(
            bar, "Liquid", VIEWS,
            "particles: each particle as a shaded sphere; surface: the liquid's surface, "
            "reconstructed for the frame shown (in the background; the particles show until "
            "it is ready)",
            self._liquid_view_chosen,
        )  # fmt: skip
        self.colour_by = self._choice(
            bar, "Colour", COLOR_BY,
            "liquid: each liquid's colour and their mixes; temperature: blue to red with a "
            "colour bar over the scene's temperatures (runs with heat)",
            self._liquid_view_chosen,
        )  # fmt: skip
        self._limits: tuple[str, tuple[float, float]] = ("", (0.0, 1.0))
        bar.addStretch(1)
        self.caption = QLabel("")
        self.caption.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        bar.addWidget(self.caption)
        layout.addLayout(bar)

        # No timed re-render (5 Hz by default, each one a full software render): the view
        # renders when it changes, and the mouse's orbiting renders through VTK itself.
        self.interactor = QtInteractor(self, auto_update=False)
        self.interactor.setMinimumSize(480, 360)
        layout.addWidget(self.interactor, 1)
        self.view = SceneView(plotter=self.interactor)

        timeline = QHBoxLayout()
        style = self.style()
        self.step_back = QToolButton()
        self.step_back.setIcon(style.standardIcon(QStyle.StandardPixmap.SP_MediaSeekBackward))
        self.step_back.setToolTip("One frame back")
        self.step_back.clicked.connect(lambda: self.slider.setValue(self.slider.value() - 1))
        self.play = QToolButton()
        self.play.setCheckable(True)
        self.play.setIcon(style.standardIcon(QStyle.StandardPixmap.SP_MediaPlay))
        self.play.setToolTip("Play / pause the run's frames")
        self.play.toggled.connect(self._play_toggled)
        self.step_forward = QToolButton()
        self.step_forward.setIcon(style.standardIcon(QStyle.StandardPixmap.SP_MediaSeekForward))
        self.step_forward.setToolTip("One frame on")
        self.step_forward.clicked.connect(lambda: self.slider.setValue(self.slider.value() + 1))
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setToolTip("Timeline: drag to scrub the run's frames")
        self.slider.valueChanged.connect(self._scrubbed)
        self.time_label = QLabel("no run")
        self.time_label.setMinimumWidth(170)
        for w in (self.step_back, self.play, self.step_forward):
            timeline.addWidget(w)
        timeline.addWidget(self.slider, 1)
        timeline.addWidget(self.time_label)
        layout.addLayout(timeline)

        self.cache: RunCache | None = None
        self.frames = 0  # frames of the run on the timeline
        self.shown_index = -1
        self.live = False  # a run is writing into the cache
        self.first_frame_at: float | None = None  # perf_counter when frame 0 was drawn
        self._framed_run = False
        self._preview_names: list[str] = []
        self._preview_boxes: list[np.ndarray] = []
        self._poll = QTimer(self)
        self._poll.setInterval(POLL_MS)
        self._poll.timeout.connect(self.poll)
        self._player = QTimer(self)
        self._player.timeout.connect(self._next_frame)
        self._set_timeline_enabled(False)

        # Surfaces: reconstructed off the GUI thread, for the frame shown, kept for a while.
        self.surfaces: OrderedDict[tuple[str, int], object] = OrderedDict()
        self.surfaces_computed = 0  # reconstructions done (for who looks: tests)
        self.surface_shown: int | None = None  # frame whose surface is on screen, if any
        self.surface_error: str | None = None
        self._surface_job: _SurfaceJob | None = None
        self._surface_failed: set[tuple[str, int]] = set()
        self._run_spacing = 0.0
        self._run_solids: list = []

    @contextlib.contextmanager
    def _drawing(self):
        """Change the picture as one: PyVista renders after every actor added or removed
        (about 50 ms each in software); render once at the end instead."""
        plotter = self.interactor
        plotter.suppress_rendering = True
        try:
            yield
        finally:
            plotter.suppress_rendering = False
            plotter.render()

    # -- before a run -------------------------------------------------------------------------
    def show_preview(self, scene: Scene, base_dir: str | Path | None) -> str | None:
        """Draw the scene's solids, spawn blocks and nozzles; the error text if the world
        cannot be built (a bad mesh file), drawing what can be drawn."""
        with self._drawing():
            return self._draw_preview(scene, base_dir)

    def _draw_preview(self, scene: Scene, base_dir: str | Path | None) -> str | None:
        self.stop_following()
        self.cache = None
        self._set_frames(0)
        error = None
        try:
            world = build_world(scene, base_dir)
        except WorldError as exc:
            error = str(exc)
            world = None
        if world is not None:
            objects = scene_objects(scene, world)
            nozzles = [np.asarray(n.position) for n in world.nozzles]
        else:
            objects = _table_and_tank(scene)
            nozzles = []
        self.view.show_objects(objects, scene.simulation.particle_spacing)
        self._clear_liquid()
        boxes = []
        for k, block in enumerate(scene.spawn):
            mesh = _spawn_mesh(block)
            self.interactor.add_mesh(mesh, name=f"preview:spawn{k}", **SPAWN_LOOK)
            boxes.append(np.array(mesh.bounds).reshape(3, 2).T)
        self._preview_names = [f"preview:spawn{k}" for k in range(len(scene.spawn))]
        if scene.pour:
            for k, p in enumerate(nozzles):
                radius = max(0.002, 0.6 * world.nozzles[k].diameter)
                self.interactor.add_mesh(
                    pv.Sphere(radius=radius, center=p), name=f"preview:nozzle{k}", **NOZZLE_LOOK
                )
                self._preview_names.append(f"preview:nozzle{k}")
            for k, pour in enumerate(scene.pour):
                if pour.position is not None:
                    d = max(pour.diameter or 0.003, 0.002)
                    self.interactor.add_mesh(
                        pv.Sphere(radius=0.6 * d, center=pour.position),
                        name=f"preview:own{k}",
                        **NOZZLE_LOOK,
                    )
                    self._preview_names.append(f"preview:own{k}")
                    nozzles.append(np.asarray(pour.position))
            if nozzles:
                boxes.append(bounds_of(np.array(nozzles), stray=0.0))
        self._preview_boxes = boxes
        self.view.frame_scene(boxes)
        self.view.set_camera(self.camera.currentData())
        self.caption.setText("preview" if error is None else "preview (with a problem)")
        self.time_label.setText("no run yet")
        return error

    def _clear_preview(self) -> None:
        for name in self._preview_names:
            self.interactor.remove_actor(name)
        self._preview_names = []

    def _clear_liquid(self) -> None:
        self._clear_preview()
        self.interactor.remove_actor("liquid")
        self.interactor.remove_actor("time")

    # -- a run --------------------------------------------------------------------------------
    def follow(self, run_dir: str | Path) -> None:
        """Show a run as it is written: poll its folder, draw the newest frame."""
        self.stop_playing()
        self.cache = None
        self.run_dir = Path(run_dir)
        self.live = True
        self.first_frame_at = None
        self._framed_run = False
        self._set_frames(0)
        self.caption.setText(f"running: {run_dir}")
        self._poll.start()

    def stop_following(self) -> None:
        """The run ended (or never started): a last look at its folder, then the timeline."""
        if self.live:
            self._poll.stop()
            self.poll()
            self.live = False
            if self.cache is not None:
                status = self.cache.refresh().get("status", "")
                self.caption.setText(f"{status}: {self.cache.path}")
            self._set_timeline_enabled(self.frames > 0)

    def poll(self) -> None:
        """Look for new frames in the run folder; show the newest one."""
        if self.cache is None:
            try:
                self.cache = open_cache(self.run_dir)
            except OutputError:
                return  # the run has not written its folder yet
            self._framed_run = False
        count = len(self.cache)
        if count == 0:
            return
        if not self._framed_run:
            # Opened early, the cache may hold run.json from before the run described itself
            # (spacing, solids); it has by its first frame.
            with contextlib.suppress(OutputError):
                self.cache.refresh()
            self._show_run_objects()
        if count != self.frames:
            follow = self.shown_index < 0 or self.slider.value() >= self.frames - 1
            self._set_frames(count)
            if follow:
                self.slider.blockSignals(True)
                self.slider.setValue(count - 1)
                self.slider.blockSignals(False)
                self.show_index(count - 1)

    def open_run(self, run_dir: str | Path) -> RunCache:
        """Replay a finished (or partial) run from its folder; OutputError if it is not one."""
        cache = open_cache(run_dir)
        if len(cache) == 0:
            raise OutputError(f"{cache.path} holds no frames yet")
        self.stop_playing()
        self._poll.stop()
        self.live = False
        self.cache = cache
        self.run_dir = cache.path
        self._show_run_objects(whole_run=True)
        self._set_frames(len(cache))
        self._set_timeline_enabled(True)
        self.slider.blockSignals(True)
        self.slider.setValue(0)
        self.slider.blockSignals(False)
        self.show_index(0)
        self.caption.setText(f"{cache.status}: {cache.path}")
        return cache

    def _show_run_objects(self, whole_run: bool = False) -> None:
        with self._drawing():
            self._draw_run_objects(whole_run)

    def _draw_run_objects(self, whole_run: bool) -> None:
        spacing = self.cache.spacing
        self._clear_liquid()
        objects = self.cache.objects()
        self._run_spacing = spacing
        self._run_solids = objects
        self.view.show_objects(objects, spacing)
        if whole_run:
            frame_whole_run(self.view, self.cache)
        else:
            # While it runs, frame what the preview framed (spawn blocks, nozzles) and the
            # liquid at the start.
            first = self.cache[0].positions
            start = [bounds_of(first)] if len(first) else []
            self.view.frame_scene([*self._preview_boxes, *start])
        self.view.set_camera(self.camera.currentData())
        self._framed_run = True

    def show_index(self, i: int) -> None:
        if self.cache is None or not 0 <= i < self.frames:
            return
        frame = self.cache[i]
        surface = None
        waiting = False
        if self.liquid_view.currentData() == "surface" and frame.count:
            key = (str(self.cache.path), i)
            surface = self.surfaces.get(key)
            if surface is not None:
                self.surfaces.move_to_end(key)
            elif key not in self._surface_failed:
                self._want_surface(key, frame)
                waiting = True
        scalars = self._scalars(frame)
        with self._drawing():
            self.view.show_frame(
                frame.positions, frame.colors, "surface" if surface is not None else "particles",
                time=frame.time, surface=surface, scalars=scalars,
            )  # fmt: skip
        self.surface_shown = i if surface is not None else None
        self.shown_index = i
        if i == 0 and self.first_frame_at is None:
            self.first_frame_at = time.perf_counter()
        duration = f" of {self.frames - 1}" if not self.live else ""
        note = " · reconstructing the surface…" if waiting else ""
        if self.surface_error and self.liquid_view.currentData() == "surface" and not waiting:
            note = f" · no surface: {self.surface_error}" if surface is None else ""
        self.time_label.setText(
            f"frame {i}{duration} · t = {frame.time:.2f} s · {frame.count:,} particles{note}"
        )
        self.frame_shown.emit(i, frame.time)

    def _scalars(self, frame) -> ScalarColors | None:
        """Temperature colours for frame when they are asked for and it has temperatures."""
        if self.colour_by.currentData() != "temperature" or "temperature" not in frame.extra:
            return None
        key = str(self.cache.path)
        if self._limits[0] != key:  # once per run, not per frame
            # The scene's start temperatures bound every temperature of the run (conduction
            # and Newton cooling never leave that range), so a run shown as it is written
            # keeps one scale.
            span = self.cache.temperature_span
            if span is None:
                return None
            self._limits = (key, rounded_limits(*span))
        return ScalarColors(frame.extra["temperature"], "Temperature [°C]", self._limits[1])

    # -- surfaces -----------------------------------------------------------------------------
    def _want_surface(self, key: tuple[str, int], frame) -> None:
        """Reconstruct the surface of frame (key: run folder, index) in the background. One at
        a time: when it is done, the frame on screen then (if it has none yet) is next."""
        if self._surface_job is not None:
            return
        job = _SurfaceJob(key, frame.positions, self._run_spacing, self._run_solids, self)
        job.computed.connect(self._surface_computed)
        self._surface_job = job
        job.start()

    def _surface_computed(self) -> None:
        job, self._surface_job = self._surface_job, None
        if job is None:
            return
        job.wait()
        job.deleteLater()
        if job.error is not None:
            self.surface_error = job.error
            self._surface_failed.add(job.key)
        else:
            self.surfaces_computed += 1
            self.surfaces[job.key] = job.mesh
            while len(self.surfaces) > SURFACES_KEPT:
                self.surfaces.popitem(last=False)
        if self.liquid_view.currentData() == "surface" and self.shown_index >= 0:
            self.show_index(self.shown_index)  # its surface now, or the next one started

    def _liquid_view_chosen(self, _index: int) -> None:
        self.surface_error = None
        self._surface_failed.clear()
        if self.shown_index >= 0:
            self.show_index(self.shown_index)

    # -- timeline -----------------------------------------------------------------------------
    def _set_frames(self, count: int) -> None:
        self.frames = count
        self.slider.blockSignals(True)
        self.slider.setRange(0, max(count - 1, 0))
        self.slider.blockSignals(False)
        if count == 0:
            self.shown_index = -1
        self._set_timeline_enabled(count > 0 and not self.live)
        self.slider.setEnabled(count > 0)

    def _set_timeline_enabled(self, on: bool) -> None:
        for w in (self.play, self.step_back, self.step_forward):
            w.setEnabled(on)
        self.slider.setEnabled(on or self.live)

    def _scrubbed(self, i: int) -> None:
        if i != self.shown_index:
            self.show_index(i)

    def _play_toggled(self, on: bool) -> None:
        style = self.style()
        icon = QStyle.StandardPixmap.SP_MediaPause if on else QStyle.StandardPixmap.SP_MediaPlay
        self.play.setIcon(style.standardIcon(icon))
        if on and self.cache is not None:
            if self.slider.value() >= self.frames - 1:
                self.slider.setValue(0)
            self._player.start(max(10, round(1000.0 / max(self.cache.fps, 1.0))))
        else:
            self._player.stop()

    def _next_frame(self) -> None:
        if self.slider.value() >= self.frames - 1:
            self.play.setChecked(False)
        else:
            self.slider.setValue(self.slider.value() + 1)

    def stop_playing(self) -> None:
        self.play.setChecked(False)

    def _camera_chosen(self, _index: int) -> None:
        with self._drawing():
            self.view.set_camera(self.camera.currentData())

    def close_view(self) -> None:
        self._poll.stop()
        self._player.stop()
        if self._surface_job is not None:
            self._surface_job.computed.disconnect()
            self._surface_job.wait()
            self._surface_job = None
        self.interactor.close()


class _SurfaceJob(QThread):
    """One frame's liquid surface (export.surface.reconstruct_surface), off the GUI thread."""

    computed = Signal()

    def __init__(self, key, positions, spacing: float, solids, parent=None):
        super().__init__(parent)
        self.key = key
        self.positions = np.array(positions, copy=True)
        self.spacing = spacing
        self.solids = tuple(solids)
        self.mesh = None
        self.error: str | None = None

    def run(self) -> None:  # in the worker thread
        try:
            from ..export.surface import reconstruct_surface

            self.mesh = reconstruct_surface(self.positions, self.spacing, solids=self.solids)
        except Exception as exc:  # a message in the view, never a dead window
            self.error = f"{type(exc).__name__}: {exc}"
        self.computed.emit()


def _spawn_mesh(block) -> pv.PolyData:
    if block.shape == "box":
        sx, sy, sz = block.size
        cx, cy, cz = block.center
        return pv.Box(
            bounds=(cx - sx / 2, cx + sx / 2, cy - sy / 2, cy + sy / 2, cz - sz / 2, cz + sz / 2)
        )
    return pv.Cylinder(
        center=block.center,
        direction=(0.0, 1.0, 0.0),
        radius=block.radius,
        height=block.height,
        resolution=48,
    )


def _table_and_tank(scene: Scene):
    """The solids that need no model file: table and tank (shown when a model is bad)."""
    from ..sim.world import World

    return scene_objects(scene, World(None, None, ()))


__all__ = ["Viewport"]
