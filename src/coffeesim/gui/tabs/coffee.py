"""The Coffee tab: the machine and cup galleries with their scale, where the cup stands and
how full it starts, the roast, and the pour from the machine's spouts."""

from __future__ import annotations

from PySide6.QtWidgets import (
    QCheckBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from ...geometry.cups import cup_catalogue
from ...geometry.machines import MACHINE_NAMES, MACHINE_TITLES
from ...scene import LIQUID_PRESETS, ROASTS, Scene
from ...scene.fields import field_spec
from ...sim.world import default_cup_position
from ..forms import ChoiceField
from ..gallery import ModelGallery
from .rows import add_rows, number, paint, register, scrolled, swatch, vector

# Tiles are narrow: a machine's title on two lines, a cup's over its capacity.
MACHINES = (
    *((name, MACHINE_TITLES[name].replace(" ", "\n")) for name in MACHINE_NAMES),
    ("none", "No machine"),
)
CUPS = (
    *((name, f"{title}\n{ml:g} ml") for name, title, ml in cup_catalogue()),
    ("none", "No cup"),
)


def _has_machine(scene: Scene) -> bool:
    return scene.machine is not None and scene.machine.model != "none"


def _has_cup(scene: Scene) -> bool:
    return scene.cup is not None and scene.cup.model != "none"


def _has_pour(scene: Scene) -> bool:
    return bool(scene.pour)


MACHINE = (number("machine_scale", "Scale", ("machine", "scale"), name="Machine scale",
                  enabled=_has_machine),)  # fmt: skip
CUP = (
    vector("cup_position", "", ("cup", "position"), name="Cup position", scale=100.0, unit="cm",
           enabled=lambda s: _has_cup(s) and s.cup.position is not None),
    number("cup_scale", "Scale", ("cup", "scale"), name="Cup scale", enabled=_has_cup),
)  # fmt: skip
FILL = (number("fill", "Filled at start", ("cup", "fill"),
               slider=(0.0, 1.0), unit="of capacity", enabled=_has_cup),)  # fmt: skip
POUR = (
    number("flow_rate", "Flow rate", ("pour", 0, "flow_rate"),
           scale=1e6, unit="ml/s", slider=(0.2, 20.0), log=True, enabled=_has_pour),
    number("pour_start", "Start", ("pour", 0, "start"), slider=(0.0, 10.0), enabled=_has_pour),
    number("pour_stop", "Stop", ("pour", 0, "stop"),
           slider=(0.1, 10.0), enabled=_has_pour, optional="end of the run"),
)  # fmt: skip


class CoffeeTab:
    """The Coffee tab's part of :class:`~coffeesim.gui.app.MainWindow` (mixed into it),
    with the galleries' thumbnails as they arrive."""

    def _coffee_tab(self) -> QWidget:
        page = QWidget()
        outer = QVBoxLayout(page)
        t = "Coffee"

        machines, self.machine, machine_form = self._gallery("Machine", MACHINES)
        add_rows(self, machine_form, t, MACHINE)
        outer.addWidget(machines)

        cups, self.cup, cup_form = self._gallery("Cup", CUPS)
        outer.addWidget(cups)
        self.cup_position_auto = QCheckBox("On the machine's tray, under its spouts")
        self.cup_position_auto.setToolTip(
            "Unticked: the cup stands where you say (the centre of its base)"
        )
        self.cup_position_auto.clicked.connect(self._cup_position_toggled)
        cup_form.addRow("Position", self.cup_position_auto)
        add_rows(self, cup_form, t, CUP)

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
        rl.addWidget(register(self, t, "Roast", self.roast), 1)
        self.roast_swatch = swatch("The colour of the brewed coffee")
        rl.addWidget(self.roast_swatch)
        form.addRow("Roast", roast_row)
        # How full the cup starts sits with the cup; Help lists it after the roast.
        add_rows(self, cup_form, t, FILL)

        self.pour_enabled = QCheckBox("Pour from the machine's spouts")
        self.pour_enabled.setToolTip(field_spec(("pour",)).description)
        self.pour_enabled.clicked.connect(self._pour_toggled)
        form.addRow("Pour", self.pour_enabled)
        add_rows(self, form, t, POUR)
        self.pour_note = QLabel()
        self.pour_note.setWordWrap(True)
        form.addRow("", self.pour_note)
        return scrolled(page)

    def _gallery(self, title: str, choices) -> tuple[QGroupBox, ModelGallery, QFormLayout]:
        """A group titled title (a scene table's name, capitalised) of a gallery of the
        models its ``model`` can name and a form under it."""
        group = QGroupBox(title)
        layout = QVBoxLayout(group)
        gallery = ModelGallery(self.editor, title.lower(), choices, self._scene_dir)
        layout.addWidget(register(self, "Coffee", title, gallery))
        form = QFormLayout()
        layout.addLayout(form)
        return group, gallery, form

    def _show_coffee(self, scene: Scene) -> None:
        liquid = scene.liquid.resolve()
        paint(self.roast_swatch, liquid.color)
        if not liquid.is_coffee:
            self.roast.setToolTip(
                f"The roast colours coffee liquids only; this one is {scene.liquid.preset}."
            )
        self.cup_position_auto.setEnabled(_has_cup(scene))
        self.cup_position_auto.setChecked(scene.cup is None or scene.cup.position is None)
        self.pour_enabled.setChecked(bool(scene.pour))
        more = len(scene.pour) - 1
        self.pour_note.setText(
            f"The scene has {more} more pour(s), kept as they are." if more > 0 else ""
        )

    def default_cup_position(self) -> list[float]:
        """Where the cup stands when its position is unset (see
        :func:`coffeesim.sim.world.default_cup_position`), to 0.1 mm: numbers a person can
        read."""
        return [round(float(c), 4) for c in default_cup_position(self.scene)]

    def _cup_position_toggled(self, auto: bool) -> None:
        """Ticked: the cup stands on the machine's tray (position unset); unticked: at a
        position of its own, starting from where it stands now."""
        position = None if auto else self.default_cup_position()
        self._edit(lambda d: {**d, "cup": {**(d.get("cup") or {}), "position": position}})

    def _pour_toggled(self, on: bool) -> None:
        if on:
            stop = min(self.scene.simulation.duration, 3.5)
            self._edit(lambda d: {**d, "pour": [{"flow_rate": 2e-6, "start": 0.0, "stop": stop}]})
        else:
            self._edit(lambda d: {**d, "pour": []})

    def _thumbnail_ready(self, kind: str, name: str, path: str) -> None:
        gallery = self.cup if kind == "cup" else self.machine
        gallery.set_thumbnail(name, path)

    def _thumbnails_idle(self) -> None:
        if self.thumbnails.error:
            self.cup.unpictured()
            self.machine.unpictured()
            self.status_text.setText(f"Galleries: {self.thumbnails.error}")
