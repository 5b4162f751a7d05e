"""The General tab: the solver, particle spacing / radius / count, smoothing radius, duration,
frame rate, gravity, seed, the liquid's colour and the table top."""

from __future__ import annotations

from PySide6.QtWidgets import QCheckBox, QFormLayout, QHBoxLayout, QLabel, QPushButton, QWidget

from ...scene import Scene
from ...scene.fields import field_spec
from ..forms import fmt
from .rows import add_rows, choice, number, paint, scrolled, swatch, vector

SOLVERS = [
    ("dfsph", "DFSPH (default, incompressible)"),
    ("wcsph", "WCSPH (weakly compressible)"),
    ("classic", "Classic (Müller et al. 2003)"),
]

SPACING = (
    choice("solver", "Solver", ("simulation", "solver"), choices=SOLVERS),
    number("spacing", "Particle spacing", ("simulation", "particle_spacing"),
           scale=1000.0, unit="mm", slider=(1.0, 20.0), log=True),
)  # fmt: skip
"""The rows above the line that says the particle and smoothing radii."""

SIZES = (
    # The spacing again, halved: a person may think in radii.
    number("radius", "Particle radius", ("simulation", "particle_spacing"),
           scale=500.0, unit="mm", slider=(0.5, 10.0), log=True, title="Particle radius"),
    number("count", "Particle count (block)", ("spawn", 0, "count"),
           unit="particles", optional="from the spacing", enabled=lambda s: bool(s.spawn)),
    number("smoothing", "Smoothing radius", ("simulation", "smoothing_length"),
           scale=1000.0, unit="mm", optional="auto"),
    number("duration", "Duration", ("simulation", "duration"), slider=(0.1, 20.0), log=True),
    number("fps", "Frame rate", ("simulation", "fps"), slider=(10.0, 120.0), unit="frames/s"),
    vector("gravity", "Gravity", ("simulation", "gravity")),
    number("seed", "Seed", ("simulation", "seed")),
)  # fmt: skip


class GeneralTab:
    """The General tab's part of :class:`~coffeesim.gui.app.MainWindow` (mixed into it)."""

    def _general_tab(self) -> QWidget:
        page = QWidget()
        form = QFormLayout(page)
        add_rows(self, form, "General", SPACING)
        self.sizes_label = QLabel()
        form.addRow("", self.sizes_label)
        add_rows(self, form, "General", SIZES)
        color_row = QWidget()
        cr = QHBoxLayout(color_row)
        cr.setContentsMargins(0, 0, 0, 0)
        self.general_swatch = swatch()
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
        return scrolled(page)

    def _show_general(self, scene: Scene) -> None:
        paint(self.general_swatch, scene.liquid.resolve().color)
        s = scene.simulation
        self.sizes_label.setText(
            f"particle radius {fmt(s.particle_spacing * 500)} mm · smoothing radius "
            f"{fmt(s.support_radius * 1000)} mm"
        )
        self.table_enabled.setChecked(scene.table.enabled)
