"""The Orientation tab: the block of liquid in place at the start, a box or an upright
cylinder, where it is, how big and how fast it moves."""

from __future__ import annotations

from PySide6.QtCore import QPointF, QRectF, QSize, Qt
from PySide6.QtGui import QColor, QIcon, QPainter, QPen, QPixmap
from PySide6.QtWidgets import (
    QButtonGroup,
    QCheckBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from ...scene import Scene
from ...scene.fields import field_spec
from .rows import add_rows, choice, number, scrolled, vector


def _has_block(scene: Scene) -> bool:
    return bool(scene.spawn)


def _box(scene: Scene) -> bool:
    return bool(scene.spawn) and scene.spawn[0].shape == "box"


def _cylinder(scene: Scene) -> bool:
    return bool(scene.spawn) and scene.spawn[0].shape == "cylinder"


BLOCK = (
    choice("distribution", "Distribution", ("spawn", 0, "distribution"), enabled=_has_block),
    vector("spawn_center", "Centre", ("spawn", 0, "center"),
           scale=100.0, unit="cm", enabled=_has_block),
    vector("spawn_size", "Size (box)", ("spawn", 0, "size"),
           scale=100.0, unit="cm", enabled=_box),
    number("spawn_radius", "Radius (cylinder)", ("spawn", 0, "radius"),
           scale=100.0, unit="cm", enabled=_cylinder),
    number("spawn_height", "Height (cylinder)", ("spawn", 0, "height"),
           scale=100.0, unit="cm", enabled=_cylinder),
    vector("spawn_velocity", "Initial velocity", ("spawn", 0, "velocity"), enabled=_has_block),
)  # fmt: skip


def shape_icon(shape: str) -> QIcon:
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


class OrientationTab:
    """The Orientation tab's part of :class:`~coffeesim.gui.app.MainWindow` (mixed into it):
    it edits the scene's first ``[[spawn]]`` block and keeps any others as they are."""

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
            b.setIcon(shape_icon(shape))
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
        add_rows(self, form, "Orientation", BLOCK)
        layout.addLayout(form)
        self.spawn_note = QLabel()
        self.spawn_note.setWordWrap(True)
        layout.addWidget(self.spawn_note)
        layout.addStretch(1)
        return scrolled(page)

    def _show_orientation(self, scene: Scene) -> None:
        self.spawn_enabled.setChecked(bool(scene.spawn))
        for shape, button in self.shape_buttons.items():
            button.setChecked(bool(scene.spawn) and scene.spawn[0].shape == shape)
        more = len(scene.spawn) - 1
        self.spawn_note.setText(
            f"The scene has {more} more block(s), kept as they are." if more > 0 else ""
        )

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
