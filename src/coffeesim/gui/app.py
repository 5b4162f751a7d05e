"""The main window: the tabs of the original tool (Main, General, Orientation, Coffee, Help)
editing one scene, the 3D view beside them, Simulate / Cancel with progress in the status bar,
and the File menu (scene files in the command line's format, run folders to replay).

Runs go to a folder of this session (``--out``, default a new temporary folder), one
``run-NNN`` folder per Simulate; the window writes nowhere else, except the scene files the
person saves.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_API", "pyside6")  # pyvistaqt's Qt binding: the one we import

from PySide6.QtCore import QPointF, QRectF, QSettings, QSize, Qt
from PySide6.QtGui import QAction, QColor, QIcon, QKeySequence, QPainter, QPalette, QPen, QPixmap
from PySide6.QtWidgets import (
    QApplication,
    QButtonGroup,
    QCheckBox,
    QColorDialog,
    QFileDialog,
    QFormLayout,
    QFrame,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QMainWindow,
    QMessageBox,
    QProgressBar,
    QProgressDialog,
    QPushButton,
    QScrollArea,
    QSplitter,
    QTabWidget,
    QTextBrowser,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from ..colors import linear_to_srgb8, srgb_to_linear
from ..geometry.machines import MACHINE_NAMES, builtin_machine
from ..scene import (
    LIQUID_PRESETS,
    ROASTS,
    Scene,
    SceneError,
    default_scene,
    load_scene,
    loads_scene,
    save_scene,
)
from ..sim.cache import OutputError, open_cache
from ..sim.simulation import Progress
from .forms import ChoiceField, NumberField, VectorField, fmt
from .gallery import ModelGallery, ThumbnailLoader
from .jobs import ExportDialog, ExportJob, RenderDialog, RenderJob
from .schema import SceneEditor, field_spec
from .viewport import Viewport
from .worker import SimulationThread

MACHINES = (
    ("espresso", "Espresso\nmachine"),
    ("drip", "Filter\nmachine"),
    ("none", "No machine"),
)
CUPS = (
    ("espresso-cup", "Espresso cup\n70 ml"),
    ("cup", "Cup\n180 ml"),
    ("mug", "Mug\n350 ml"),
    ("glass", "Latte glass\n300 ml"),
    ("none", "No cup"),
)
RECENT_KEY = "recent_scenes"
RECENT_MAX = 8
OVERRIDES = ("density", "viscosity", "surface_tension", "color")

HELP_INTRO = """
<h2>coffeesim</h2>
<p>Pick a liquid on the <b>Main</b> tab (or set its density, viscosity and surface tension
yourself), a machine, a cup and the pour on <b>Coffee</b>, and press <b>Simulate</b>. The view on
the right shows the scene before the run, the liquid while it runs, and afterwards the timeline
under it scrubs and plays the frames. Drag in the view to orbit, scroll to zoom; the
<i>Camera</i> menu jumps to a preset.</p>
<p>Every field says what it is and what it accepts when you hover over it. A value outside the
allowed range is refused: the field keeps its old value, turns red, and its tooltip says why.
Changing a value that a preset set makes the liquid <i>custom</i> (Reset goes back to the
preset's values).</p>
<p>On <b>Coffee</b>, click a machine and a cup; the last tile, <i>Your file…</i>, takes a mesh
file of your own (OBJ, STL, PLY, GLB; set its <i>Scale</i> to 0.001 if it was modelled in
millimetres). Untick the cup's <i>Position</i> box to place the cup yourself.</p>
<p><b>File</b> saves the scene as a TOML file that <code>coffeesim run scene.toml</code> runs the
same way, and opens one (<i>Open recent</i> lists the last eight); <b>Open run folder</b> replays
any run, from here or from the command line, and shows its scene in the tabs.
<b>Export…</b> writes the last run's frames as particle files (PLY, VTK for ParaView) or
surface meshes (OBJ, PLY), and <b>Render video…</b>
makes an MP4, GIF or PNG stills of it, each with a progress dialog you can cancel (a cancelled
one leaves no partial file). The view's <i>Liquid</i> menu shows the particles or the liquid's
surface, reconstructed for the frame shown. Each Simulate writes its frames into a new folder
of this session, shown in the status bar. Small spacings make many particles: 1.5 mm is the
default scene's, 5&nbsp;mm to 1&nbsp;cm runs in seconds.</p>
"""


def _rgb_color(linear) -> QColor:
    r, g, b = (int(c) for c in linear_to_srgb8(linear))
    return QColor(r, g, b)


def _shape_icon(shape: str) -> QIcon:
    """A line drawing of a box or an upright cylinder, for the shape buttons."""
    pix = QPixmap(48, 48)
    pix.fill(Qt.GlobalColor.transparent)
    p = QPainter(pix)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    p.setPen(QPen(QColor("#2d5f8f"), 2))
    p.setBrush(QColor(79, 143, 208, 90))
    if shape == "box":
        front = QRectF(6, 16, 26, 26)
        p.drawRect(front)
        p.drawPolygon([QPointF(6, 16), QPointF(16, 6), QPointF(42, 6), QPointF(32, 16)])
        p.drawPolygon([QPointF(32, 16), QPointF(42, 6), QPointF(42, 32), QPointF(32, 42)])
    else:
        p.drawRect(QRectF(8, 12, 32, 26).adjusted(0, 0, 0, 0))
        p.drawEllipse(QRectF(8, 32, 32, 12))
        p.setPen(Qt.PenStyle.NoPen)
        p.drawRect(QRectF(9, 12, 30, 26))
        p.setPen(QPen(QColor("#2d5f8f"), 2))
        p.drawLine(QPointF(8, 12), QPointF(8, 38))
        p.drawLine(QPointF(40, 12), QPointF(40, 38))
        p.drawEllipse(QRectF(8, 6, 32, 12))
    p.end()
    return QIcon(pix)


def user_settings() -> QSettings:
    """Where the window keeps what it remembers (the recent scene files): the user's settings
    of organisation and application "coffeesim"."""
    return QSettings("coffeesim", "coffeesim")


class MainWindow(QMainWindow):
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
        self.thread: SimulationThread | None = None
        self.run_dir: Path | None = None
        self.runs = 0
        self.simulate_clicked_at: float | None = None  # perf_counter times, for who measures
        self.cancel_clicked_at: float | None = None
        self.run_ended_at: float | None = None
        self.messages: list[QMessageBox] = []  # the message boxes shown (for who looks)
        self.job: ExportJob | RenderJob | None = None  # an export or render under way
        self.job_dialog: QProgressDialog | None = None
        self.job_run: Path | None = None  # the run folder Export and Render work on
        self.job_cancelling = False
        self._job_doing = ""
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
        self.help.setHtml(self._help_html())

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

    # -- tabs ---------------------------------------------------------------------------------
    def _field(self, form: QFormLayout, tab: str, label: str, widget: QWidget) -> QWidget:
        form.addRow(label, widget)
        if hasattr(widget, "refused"):
            widget.refused.connect(self._refused)
        self.fields.append((tab, label, widget))
        return widget

    def _scrolled(self, inner: QWidget) -> QScrollArea:
        area = QScrollArea()
        area.setWidgetResizable(True)
        area.setFrameShape(QFrame.Shape.NoFrame)
        area.setWidget(inner)
        return area

    def _main_tab(self) -> QWidget:
        page = QWidget()
        layout = QVBoxLayout(page)
        liquids = QGroupBox("Liquid")
        grid = QGridLayout(liquids)
        self.preset_buttons: dict[str, QPushButton] = {}
        self.preset_group = QButtonGroup(self)
        for k, (name, preset) in enumerate(LIQUID_PRESETS.items()):
            button = QPushButton(name)
            button.setCheckable(True)
            button.setToolTip(
                f"{preset.description}\n{preset.density:g} kg/m³, {preset.viscosity:g} Pa·s, "
                f"{preset.surface_tension:g} N/m at {preset.temperature:g} °C"
            )
            button.clicked.connect(lambda _=False, n=name: self.choose_preset(n))
            self.preset_group.addButton(button)
            self.preset_buttons[name] = button
            grid.addWidget(button, k // 4, k % 4)
        layout.addWidget(liquids)

        row = QHBoxLayout()
        self.liquid_label = QLabel()
        self.liquid_label.setWordWrap(True)
        row.addWidget(self.liquid_label, 1)
        self.swatch = QFrame()
        self.swatch.setFixedSize(QSize(44, 24))
        self.swatch.setFrameShape(QFrame.Shape.Box)
        self.swatch.setAutoFillBackground(True)
        self.swatch.setToolTip("The liquid's colour (the roast's, for a coffee)")
        row.addWidget(self.swatch)
        self.color_button = QPushButton("Colour…")
        self.color_button.setToolTip(field_spec(("liquid", "color")).description)
        self.color_button.clicked.connect(self._pick_color)
        row.addWidget(self.color_button)
        layout.addLayout(row)

        params = QGroupBox("Physical parameters")
        form = QFormLayout(params)
        liquid = lambda scene: scene.liquid.resolve()  # noqa: E731
        self.density = self._field(
            form,
            "Main",
            "Density",
            NumberField(
                self.editor,
                ("liquid", "density"),
                get=lambda s: liquid(s).density,
                slider=(500.0, 2000.0),
            ),
        )
        self.viscosity = self._field(
            form,
            "Main",
            "Viscosity",
            NumberField(
                self.editor,
                ("liquid", "viscosity"),
                get=lambda s: liquid(s).viscosity,
                slider=(1e-4, 10.0),
                log=True,
            ),
        )
        self.surface_tension = self._field(
            form,
            "Main",
            "Surface tension",
            NumberField(
                self.editor,
                ("liquid", "surface_tension"),
                get=lambda s: liquid(s).surface_tension,
                slider=(0.0, 0.1),
            ),
        )
        self.temperature = self._field(
            form,
            "Main",
            "Temperature",
            NumberField(
                self.editor,
                ("liquid", "temperature"),
                get=lambda s: s.liquid.start_temperature,  # the preset's, until one is set
                slider=(0.0, 100.0),
                optional="preset's",
            ),
        )
        classic = lambda s: s.simulation.solver == "classic"  # noqa: E731
        self.stiffness = self._field(
            form,
            "Main",
            "Stiffness (classic)",
            NumberField(
                self.editor,
                ("simulation", "stiffness"),
                slider=(1.0, 1e5),
                log=True,
                optional="auto",
                enabled=classic,
            ),
        )
        self.buoyancy = self._field(
            form,
            "Main",
            "Buoyancy (classic)",
            NumberField(
                self.editor,
                ("simulation", "buoyancy"),
                slider=(0.0, 2.0),
                enabled=classic,
            ),
        )
        self.xsph = self._field(
            form,
            "Main",
            "XSPH smoothing",
            NumberField(
                self.editor,
                ("simulation", "xsph"),
                slider=(0.0, 1.0),
            ),
        )
        self.restitution = self._field(
            form,
            "Main",
            "Cup restitution",
            NumberField(
                self.editor,
                ("cup", "restitution"),
                slider=(0.0, 1.0),
                enabled=lambda s: s.cup is not None,
            ),
        )
        layout.addWidget(params)

        buttons = QHBoxLayout()
        self.reset_button = QPushButton("Reset")
        self.reset_button.setToolTip(
            "Back to the chosen preset's density, viscosity, surface tension and colour"
        )
        self.reset_button.clicked.connect(self.reset_liquid)
        self.simulate_button = QPushButton("Simulate")
        self.simulate_button.setToolTip("Run this scene (F5); the frames appear in the view")
        self.simulate_button.setDefault(True)
        self.simulate_button.clicked.connect(self.simulate)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setToolTip("Stop the run; the frames done so far are kept (Esc)")
        self.cancel_button.setEnabled(False)
        self.cancel_button.clicked.connect(self.cancel)
        for b in (self.reset_button, self.simulate_button, self.cancel_button):
            buttons.addWidget(b)
        layout.addLayout(buttons)
        layout.addStretch(1)
        return self._scrolled(page)

    def _general_tab(self) -> QWidget:
        page = QWidget()
        form = QFormLayout(page)
        t = "General"
        self.solver = self._field(
            form,
            t,
            "Solver",
            ChoiceField(
                self.editor,
                ("simulation", "solver"),
                choices=[
                    ("dfsph", "DFSPH (default, incompressible)"),
                    ("wcsph", "WCSPH (weakly compressible)"),
                    ("classic", "Classic (Müller et al. 2003)"),
                ],
            ),
        )
        self.spacing = self._field(
            form,
            t,
            "Particle spacing",
            NumberField(
                self.editor,
                ("simulation", "particle_spacing"),
                scale=1000.0,
                unit="mm",
                slider=(1.0, 20.0),
                log=True,
            ),
        )
        self.sizes_label = QLabel()
        form.addRow("", self.sizes_label)
        self.radius = self._field(
            form,
            t,
            "Particle radius",
            NumberField(
                self.editor,
                ("simulation", "particle_spacing"),
                scale=500.0,
                unit="mm",
                slider=(0.5, 10.0),
                log=True,
                title="Particle radius",
            ),
        )
        self.count = self._field(
            form,
            t,
            "Particle count (block)",
            NumberField(
                self.editor,
                ("spawn", 0, "count"),
                unit="particles",
                optional="from the spacing",
                enabled=lambda s: bool(s.spawn),
            ),
        )
        self.smoothing = self._field(
            form,
            t,
            "Smoothing radius",
            NumberField(
                self.editor,
                ("simulation", "smoothing_length"),
                scale=1000.0,
                unit="mm",
                optional="auto",
            ),
        )
        self.duration = self._field(
            form,
            t,
            "Duration",
            NumberField(
                self.editor,
                ("simulation", "duration"),
                slider=(0.1, 20.0),
                log=True,
            ),
        )
        self.fps = self._field(
            form,
            t,
            "Frame rate",
            NumberField(
                self.editor,
                ("simulation", "fps"),
                slider=(10.0, 120.0),
                unit="frames/s",
            ),
        )
        self.gravity = self._field(
            form,
            t,
            "Gravity",
            VectorField(
                self.editor,
                ("simulation", "gravity"),
            ),
        )
        self.seed = self._field(
            form,
            t,
            "Seed",
            NumberField(
                self.editor,
                ("simulation", "seed"),
            ),
        )
        color_row = QWidget()
        cr = QHBoxLayout(color_row)
        cr.setContentsMargins(0, 0, 0, 0)
        self.general_swatch = QFrame()
        self.general_swatch.setFixedSize(QSize(44, 24))
        self.general_swatch.setFrameShape(QFrame.Shape.Box)
        self.general_swatch.setAutoFillBackground(True)
        cr.addWidget(self.general_swatch)
        self.general_color_button = QPushButton("Colour…")
        self.general_color_button.setToolTip(field_spec(("liquid", "color")).description)
        self.general_color_button.clicked.connect(self._pick_color)
        cr.addWidget(self.general_color_button)
        cr.addStretch(1)
        form.addRow("Liquid colour", color_row)
        self.table_enabled = QCheckBox("Table top under everything (y = 0)")
        self.table_enabled.setToolTip(field_spec(("table", "enabled")).description)
        self.table_enabled.clicked.connect(
            lambda on: self._edit(lambda d: {**d, "table": {**d["table"], "enabled": on}})
        )
        form.addRow("", self.table_enabled)
        return self._scrolled(page)

    def _orientation_tab(self) -> QWidget:
        page = QWidget()
        layout = QVBoxLayout(page)
        self.spawn_enabled = QCheckBox("Liquid in place at the start (a block)")
        self.spawn_enabled.setToolTip(
            "A block of liquid present at t = 0, besides (or instead of) the pour"
        )
        self.spawn_enabled.clicked.connect(self._spawn_toggled)
        layout.addWidget(self.spawn_enabled)

        shapes = QHBoxLayout()
        self.shape_buttons: dict[str, QToolButton] = {}
        group = QButtonGroup(self)
        for shape, text in (("box", "Box"), ("cylinder", "Cylinder")):
            b = QToolButton()
            b.setText(text)
            b.setIcon(_shape_icon(shape))
            b.setIconSize(QSize(48, 48))
            b.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextUnderIcon)
            b.setCheckable(True)
            b.setToolTip(field_spec(("spawn", 0, "shape")).description)
            b.clicked.connect(lambda _=False, s=shape: self.choose_shape(s))
            group.addButton(b)
            self.shape_buttons[shape] = b
            shapes.addWidget(b)
        shapes.addStretch(1)
        layout.addLayout(shapes)

        form = QFormLayout()
        t = "Orientation"
        has = lambda s: bool(s.spawn)  # noqa: E731
        box = lambda s: bool(s.spawn) and s.spawn[0].shape == "box"  # noqa: E731
        cyl = lambda s: bool(s.spawn) and s.spawn[0].shape == "cylinder"  # noqa: E731
        self.distribution = self._field(
            form,
            t,
            "Distribution",
            ChoiceField(
                self.editor,
                ("spawn", 0, "distribution"),
                enabled=has,
            ),
        )
        self.spawn_center = self._field(
            form,
            t,
            "Centre",
            VectorField(
                self.editor,
                ("spawn", 0, "center"),
                scale=100.0,
                unit="cm",
                enabled=has,
            ),
        )
        self.spawn_size = self._field(
            form,
            t,
            "Size (box)",
            VectorField(
                self.editor,
                ("spawn", 0, "size"),
                scale=100.0,
                unit="cm",
                enabled=box,
            ),
        )
        self.spawn_radius = self._field(
            form,
            t,
            "Radius (cylinder)",
            NumberField(
                self.editor,
                ("spawn", 0, "radius"),
                scale=100.0,
                unit="cm",
                enabled=cyl,
            ),
        )
        self.spawn_height = self._field(
            form,
            t,
            "Height (cylinder)",
            NumberField(
                self.editor,
                ("spawn", 0, "height"),
                scale=100.0,
                unit="cm",
                enabled=cyl,
            ),
        )
        self.spawn_velocity = self._field(
            form,
            t,
            "Initial velocity",
            VectorField(
                self.editor,
                ("spawn", 0, "velocity"),
                enabled=has,
            ),
        )
        layout.addLayout(form)
        self.spawn_note = QLabel()
        self.spawn_note.setWordWrap(True)
        layout.addWidget(self.spawn_note)
        layout.addStretch(1)
        return self._scrolled(page)

    def _coffee_tab(self) -> QWidget:
        page = QWidget()
        outer = QVBoxLayout(page)
        t = "Coffee"

        machines = QGroupBox("Machine")
        ml = QVBoxLayout(machines)
        self.machine = ModelGallery(self.editor, "machine", MACHINES, self._scene_dir)
        self.machine.refused.connect(self._refused)
        ml.addWidget(self.machine)
        self.fields.append((t, "Machine", self.machine))
        machine_form = QFormLayout()
        ml.addLayout(machine_form)
        self.machine_scale = self._field(
            machine_form,
            t,
            "Scale",
            NumberField(
                self.editor,
                ("machine", "scale"),
                enabled=lambda s: s.machine is not None and s.machine.model != "none",
            ),
        )
        self.fields[-1] = (t, "Machine scale", self.machine_scale)
        outer.addWidget(machines)

        cups = QGroupBox("Cup")
        cl = QVBoxLayout(cups)
        self.cup = ModelGallery(self.editor, "cup", CUPS, self._scene_dir)
        self.cup.refused.connect(self._refused)
        cl.addWidget(self.cup)
        self.fields.append((t, "Cup", self.cup))
        cup_form = QFormLayout()
        cl.addLayout(cup_form)
        outer.addWidget(cups)
        has_cup = lambda s: s.cup is not None and s.cup.model != "none"  # noqa: E731
        self.cup_position_auto = QCheckBox("On the machine's tray, under its spouts")
        self.cup_position_auto.setToolTip(
            "Unticked: the cup stands where you say (the centre of its base)"
        )
        self.cup_position_auto.clicked.connect(self._cup_position_toggled)
        cup_form.addRow("Position", self.cup_position_auto)
        self.cup_position = self._field(
            cup_form,
            t,
            "",
            VectorField(
                self.editor,
                ("cup", "position"),
                scale=100.0,
                unit="cm",
                enabled=lambda s: has_cup(s) and s.cup.position is not None,
            ),
        )
        self.fields[-1] = (t, "Cup position", self.cup_position)
        self.cup_scale = self._field(
            cup_form,
            t,
            "Scale",
            NumberField(self.editor, ("cup", "scale"), enabled=has_cup),
        )
        self.fields[-1] = (t, "Cup scale", self.cup_scale)

        form = QFormLayout()
        outer.addLayout(form)
        outer.addStretch(1)

        roast_row = QWidget()
        rl = QHBoxLayout(roast_row)
        rl.setContentsMargins(0, 0, 0, 0)
        self.roast = ChoiceField(
            self.editor,
            ("liquid", "roast"),
            choices=[(name, f"{name} roast") for name in ROASTS],
            enabled=lambda s: LIQUID_PRESETS[s.liquid.preset].coffee,
        )
        self.roast.refused.connect(self._refused)
        rl.addWidget(self.roast, 1)
        self.roast_swatch = QFrame()
        self.roast_swatch.setFixedSize(QSize(44, 24))
        self.roast_swatch.setFrameShape(QFrame.Shape.Box)
        self.roast_swatch.setAutoFillBackground(True)
        self.roast_swatch.setToolTip("The colour of the brewed coffee")
        rl.addWidget(self.roast_swatch)
        form.addRow("Roast", roast_row)
        self.fields.append((t, "Roast", self.roast))
        self.fill = self._field(
            cup_form,
            t,
            "Filled at start",
            NumberField(
                self.editor,
                ("cup", "fill"),
                slider=(0.0, 1.0),
                unit="of capacity",
                enabled=has_cup,
            ),
        )

        self.pour_enabled = QCheckBox("Pour from the machine's spouts")
        self.pour_enabled.setToolTip(field_spec(("pour",)).description)
        self.pour_enabled.clicked.connect(self._pour_toggled)
        form.addRow("Pour", self.pour_enabled)
        has = lambda s: bool(s.pour)  # noqa: E731
        self.flow_rate = self._field(
            form,
            t,
            "Flow rate",
            NumberField(
                self.editor,
                ("pour", 0, "flow_rate"),
                scale=1e6,
                unit="ml/s",
                slider=(0.2, 20.0),
                log=True,
                enabled=has,
            ),
        )
        self.pour_start = self._field(
            form,
            t,
            "Start",
            NumberField(
                self.editor,
                ("pour", 0, "start"),
                slider=(0.0, 10.0),
                enabled=has,
            ),
        )
        self.pour_stop = self._field(
            form,
            t,
            "Stop",
            NumberField(
                self.editor,
                ("pour", 0, "stop"),
                slider=(0.1, 10.0),
                enabled=has,
                optional="end of the run",
            ),
        )
        self.pour_note = QLabel()
        self.pour_note.setWordWrap(True)
        form.addRow("", self.pour_note)
        return self._scrolled(page)

    def _help_html(self) -> str:
        rows = []
        for tab, label, widget in self.fields:
            spec = getattr(widget, "spec", None)
            if spec is None:
                continue
            unit = getattr(widget, "unit", spec.unit) or "–"
            scale = getattr(widget, "scale", 1.0)
            allowed = spec.range_text(scale, unit if unit != "–" else "")
            allowed = allowed or ", ".join(spec.choices) or "any number"
            rows.append(
                f"<tr><td>{tab}</td><td><b>{label}</b></td><td>{unit}</td><td>{allowed}</td>"
                f"<td>{spec.description}</td></tr>"
            )
        table = (
            "<h3>What each parameter does</h3><table border='1' cellspacing='0' "
            "cellpadding='3'><tr><th>Tab</th><th>Field</th><th>Unit</th><th>Allowed</th>"
            f"<th>What it does</th></tr>{''.join(rows)}</table>"
        )
        presets = "".join(
            f"<tr><td><b>{n}</b></td><td>{p.density:g}</td><td>{p.viscosity:g}</td>"
            f"<td>{p.surface_tension:g}</td><td>{p.description}</td></tr>"
            for n, p in LIQUID_PRESETS.items()
        )
        presets = (
            "<h3>Sensible values: the liquid presets</h3><table border='1' cellspacing='0' "
            "cellpadding='3'><tr><th>Preset</th><th>kg/m³</th><th>Pa·s</th><th>N/m</th>"
            f"<th></th></tr>{presets}</table>"
        )
        return HELP_INTRO + table + presets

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

    def choose_preset(self, name: str) -> None:
        """A preset button: that liquid, with the preset's own values (no overrides)."""
        self._edit(
            lambda d: {**d, "liquid": {**d["liquid"], "preset": name, **dict.fromkeys(OVERRIDES)}}
        )
        self._scene_changed(self.scene)

    def reset_liquid(self) -> None:
        self.choose_preset(self.scene.liquid.preset)

    def _pick_color(self) -> None:
        start = _rgb_color(self.scene.liquid.resolve().color)
        chosen = QColorDialog.getColor(start, self, "Colour of the liquid")
        if chosen.isValid():
            linear = srgb_to_linear([chosen.redF(), chosen.greenF(), chosen.blueF()])
            color = [round(float(c), 4) for c in linear]
            self._edit(lambda d: {**d, "liquid": {**d["liquid"], "color": color}})

    def choose_shape(self, shape: str) -> None:
        """A shape button: the spawn block becomes a box or a cylinder of about its size."""
        if not self.scene.spawn:
            self._spawn_toggled(True)
        block = self.scene.spawn[0]
        if block.shape == shape:
            return
        data = block.model_dump(mode="python")
        if shape == "cylinder":
            sx, sy, sz = block.size
            data.update(shape="cylinder", size=None, radius=min(sx, sz) / 2, height=sy)
        else:
            r, h = block.radius, block.height
            data.update(shape="box", size=(2 * r, h, 2 * r), radius=None, height=None)
        self._edit(lambda d: {**d, "spawn": [data, *d["spawn"][1:]]})

    def _spawn_toggled(self, on: bool) -> None:
        if not on:
            self._edit(lambda d: {**d, "spawn": []})
            return
        if self.scene.spawn:
            return
        # A 3 cm block 3 cm above the cup (or the middle of the tank, or the origin).
        cup = self.viewport.view.object_box("cup")
        if cup is not None:
            centre = [float(cup[:, 0].mean()), float(cup[1, 1]) + 0.03, float(cup[:, 2].mean())]
            centre = [round(c, 4) for c in centre]  # to 0.1 mm: numbers a person can read
        elif self.scene.tank is not None:
            lo, hi = self.scene.tank.min, self.scene.tank.max
            centre = [(a + b) / 2 for a, b in zip(lo, hi, strict=True)]
        else:
            centre = [0.0, 0.05, 0.0]
        block = {"shape": "box", "center": centre, "size": (0.03, 0.03, 0.03)}
        self._edit(lambda d: {**d, "spawn": [block]})

    def _pour_toggled(self, on: bool) -> None:
        if on:
            stop = min(self.scene.simulation.duration, 3.5)
            self._edit(lambda d: {**d, "pour": [{"flow_rate": 2e-6, "start": 0.0, "stop": stop}]})
        else:
            self._edit(lambda d: {**d, "pour": []})

    def _scene_changed(self, scene: Scene) -> None:
        liquid = scene.liquid.resolve()
        custom = [k.replace("_", " ") for k in OVERRIDES if getattr(scene.liquid, k) is not None]
        self.preset_group.setExclusive(False)
        for name, button in self.preset_buttons.items():
            button.setChecked(name == scene.liquid.preset and not custom)
        self.preset_group.setExclusive(True)
        if custom:
            self.liquid_label.setText(
                f"<b>Custom liquid</b> (from {scene.liquid.preset}; your {', '.join(custom)})"
            )
        else:
            self.liquid_label.setText(f"<b>{scene.liquid.preset}</b> (preset values)")
        self.liquid_is_custom = bool(custom)
        for swatch in (self.swatch, self.roast_swatch, self.general_swatch):
            pal = swatch.palette()
            pal.setColor(QPalette.ColorRole.Window, _rgb_color(liquid.color))
            swatch.setPalette(pal)
        if not liquid.is_coffee:
            self.roast.setToolTip(
                f"The roast colours coffee liquids only; this one is {scene.liquid.preset}."
            )
        s = scene.simulation
        self.sizes_label.setText(
            f"particle radius {fmt(s.particle_spacing * 500)} mm · smoothing radius "
            f"{fmt(s.support_radius * 1000)} mm"
        )
        self.table_enabled.setChecked(scene.table.enabled)
        has_cup = scene.cup is not None and scene.cup.model != "none"
        self.cup_position_auto.setEnabled(has_cup)
        self.cup_position_auto.setChecked(scene.cup is None or scene.cup.position is None)
        self.spawn_enabled.setChecked(bool(scene.spawn))
        for shape, button in self.shape_buttons.items():
            button.setChecked(bool(scene.spawn) and scene.spawn[0].shape == shape)
        more = len(scene.spawn) - 1
        self.spawn_note.setText(
            f"The scene has {more} more block(s), kept as they are." if more > 0 else ""
        )
        self.pour_enabled.setChecked(bool(scene.pour))
        more = len(scene.pour) - 1
        self.pour_note.setText(
            f"The scene has {more} more pour(s), kept as they are." if more > 0 else ""
        )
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

    def _thumbnail_ready(self, kind: str, name: str, path: str) -> None:
        gallery = self.cup if kind == "cup" else self.machine
        gallery.set_thumbnail(name, path)

    def _thumbnails_idle(self) -> None:
        if self.thumbnails.error:
            self.cup.unpictured()
            self.machine.unpictured()
            self.status_text.setText(f"Galleries: {self.thumbnails.error}")

    def default_cup_position(self) -> list[float]:
        """Where the cup stands when its position is unset: on the machine's tray or plate,
        under its spouts (a user's machine: its own position; no machine: the origin)."""
        m = self.scene.machine
        if m is None or m.model == "none":
            p = (0.0, 0.0, 0.0)
        elif m.model in MACHINE_NAMES:
            placed = builtin_machine(m.model).transformed(
                m.scale, m.rotation, m.position if m.position is not None else (0.0, 0.0, 0.0)
            )
            p = placed.cup_position
        else:
            p = m.position if m.position is not None else (0.0, 0.0, 0.0)
        return [round(float(c), 4) for c in p]

    def _cup_position_toggled(self, auto: bool) -> None:
        """Ticked: the cup stands on the machine's tray (position unset); unticked: at a
        position of its own, starting from where it stands now."""
        position = None if auto else self.default_cup_position()
        self._edit(lambda d: {**d, "cup": {**(d.get("cup") or {}), "position": position}})

    def update_preview(self) -> None:
        self.preview_error = self.viewport.show_preview(self.scene, self.base_dir)
        if self.preview_error:
            self.status_text.setText(f"Preview: {self.preview_error}")

    # -- files --------------------------------------------------------------------------------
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

    # -- export and render ----------------------------------------------------------------------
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
        try:
            count = len(open_cache(self.job_run))
        except OutputError as exc:
            self.show_message("Cannot use the run", str(exc))
            return None
        if count == 0:
            self.show_message("Nothing to write", f"{self.job_run} holds no frames.")
            return None
        return self.job_run, count

    def export_dialog(self) -> ExportDialog | None:
        """File > Export…: ask what to export, then export it with a progress dialog."""
        if self.job_run is None or self.job is not None or self.running:
            return None
        got = self._run_for_jobs()
        if got is None:
            return None
        dialog = ExportDialog(*got, parent=self)
        self.export_form = dialog  # for who looks (tests)
        dialog.accepted.connect(lambda: self._start_export(dialog))
        dialog.open()
        return dialog

    def _start_export(self, dialog: ExportDialog) -> None:
        out = dialog.out.text().strip()
        job = ExportJob(
            dialog.run_dir, out, dialog.formats(), dialog.frames.range(),
            dialog.force.isChecked(), self,
        )  # fmt: skip
        self._start_job(job, "Exporting", len(dialog.frames.range()))

    def render_dialog(self) -> RenderDialog | None:
        """File > Render video…: ask what to render, then render it with a progress dialog."""
        if self.job_run is None or self.job is not None or self.running:
            return None
        got = self._run_for_jobs()
        if got is None:
            return None
        view = self.viewport
        dialog = RenderDialog(
            *got, camera=view.camera.currentData(), view=view.liquid_view.currentData(),
            parent=self,
        )  # fmt: skip
        self.render_form = dialog
        dialog.accepted.connect(lambda: self._start_render(dialog))
        dialog.open()
        return dialog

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

    # -- running ------------------------------------------------------------------------------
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
