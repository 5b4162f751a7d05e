"""The Main tab: the liquid presets and the liquid's colour, its physical parameters, and the
Reset, Simulate and Cancel buttons."""

from __future__ import annotations

from PySide6.QtWidgets import (
    QButtonGroup,
    QColorDialog,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from ...colors import srgb_to_linear
from ...scene import LIQUID_PRESETS, Scene
from ...scene.fields import field_spec
from .rows import add_rows, number, paint, rgb_color, scrolled, swatch

OVERRIDES = ("density", "viscosity", "surface_tension", "color")
"""The liquid's keys that override its preset (a preset button unsets them)."""


def _liquid(scene: Scene):
    return scene.liquid.resolve()


def _classic(scene: Scene) -> bool:
    return scene.simulation.solver == "classic"


PARAMETERS = (
    number("density", "Density", ("liquid", "density"),
           get=lambda s: _liquid(s).density, slider=(500.0, 2000.0)),
    number("viscosity", "Viscosity", ("liquid", "viscosity"),
           get=lambda s: _liquid(s).viscosity, slider=(1e-4, 10.0), log=True),
    number("surface_tension", "Surface tension", ("liquid", "surface_tension"),
           get=lambda s: _liquid(s).surface_tension, slider=(0.0, 0.1)),
    # The preset's temperature, until one is set.
    number("temperature", "Temperature", ("liquid", "temperature"),
           get=lambda s: s.liquid.start_temperature, slider=(0.0, 100.0), optional="preset's"),
    number("stiffness", "Stiffness (classic)", ("simulation", "stiffness"),
           slider=(1.0, 1e5), log=True, optional="auto", enabled=_classic),
    number("buoyancy", "Buoyancy (classic)", ("simulation", "buoyancy"),
           slider=(0.0, 2.0), enabled=_classic),
    number("xsph", "XSPH smoothing", ("simulation", "xsph"), slider=(0.0, 1.0)),
    number("restitution", "Cup restitution", ("cup", "restitution"),
           slider=(0.0, 1.0), enabled=lambda s: s.cup is not None),
)  # fmt: skip


class MainTab:
    """The Main tab's part of :class:`~coffeesim.gui.app.MainWindow` (mixed into it): the
    preset buttons, the colour, the PARAMETERS rows and the buttons under them."""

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
        self.swatch = swatch("The liquid's colour (the roast's, for a coffee)")
        row.addWidget(self.swatch)
        self.color_button = QPushButton("Colour…")
        self.color_button.setToolTip(field_spec(("liquid", "color")).description)
        self.color_button.clicked.connect(self._pick_color)
        row.addWidget(self.color_button)
        layout.addLayout(row)

        params = QGroupBox("Physical parameters")
        add_rows(self, QFormLayout(params), "Main", PARAMETERS)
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
        return scrolled(page)

    def _show_liquid(self, scene: Scene) -> None:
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
        paint(self.swatch, _liquid(scene).color)

    def choose_preset(self, name: str) -> None:
        """A preset button: that liquid, with the preset's own values (no overrides)."""
        self._edit(
            lambda d: {**d, "liquid": {**d["liquid"], "preset": name, **dict.fromkeys(OVERRIDES)}}
        )
        self._scene_changed(self.scene)

    def reset_liquid(self) -> None:
        self.choose_preset(self.scene.liquid.preset)

    def _pick_color(self) -> None:
        start = rgb_color(self.scene.liquid.resolve().color)
        chosen = QColorDialog.getColor(start, self, "Colour of the liquid")
        if chosen.isValid():
            linear = srgb_to_linear([chosen.redF(), chosen.greenF(), chosen.blueF()])
            color = [round(float(c), 4) for c in linear]
            self._edit(lambda d: {**d, "liquid": {**d["liquid"], "color": color}})
