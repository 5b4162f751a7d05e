"""Form fields bound to the scene: a number with a slider, its text field and its unit; a vector
of numbers; a choice. Each one shows a field of the scene the :class:`SceneEditor` holds, and
hands a person's edit to it; the schema validates it, and a refused value stays out of the
scene: the field goes back to the scene's value and its tooltip says why.

Labels, tooltips and the Help tab take their text from the schema (:func:`field_spec`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QSizePolicy,
    QSlider,
    QWidget,
)

from ..scene import Scene
from ..scene.fields import FieldPath, FieldSpec, Problem, field_spec, get_path
from .editor import SceneEditor

SLIDER_STEPS = 1000
REFUSED_STYLE = "QLineEdit { border: 2px solid #c0392b; background: #fdecea; }"


def fmt(value: float, digits: int = 4) -> str:
    """A number as a person writes it: up to digits significant figures, no trailing zeros."""
    if value == 0:
        return "0"
    return f"{value:.{digits}g}"


def _tooltip(spec: FieldSpec, scale: float, unit: str) -> str:
    allowed = spec.range_text(scale, unit)
    lines = [spec.description]
    if allowed:
        lines.append(f"Allowed: {allowed}.")
    if scale != 1.0:
        lines.append(f"Shown in {unit}; the scene file stores {spec.unit or 'SI units'}.")
    return "\n".join(lines)


class NumberField(QWidget):
    """One number of the scene: [slider] [text] unit.

    path: the scene field (see :func:`field_spec`); get: what to show for a scene (default the
    field itself; e.g. a preset's density when the scene does not override it); scale: display
    value = SI value × scale, shown in unit; slider: (low, high) in display units, or None for
    no slider; log: a logarithmic slider; optional: text shown when the field is unset (an
    empty text field then unsets it); title: what a refusal calls the value (default the
    schema's title; e.g. "particle radius" for the spacing shown halved).

    ``problem`` is the reason the last edit was refused (None once a value is accepted).
    """

    refused = Signal(str)

    def __init__(
        self,
        editor: SceneEditor,
        path: FieldPath,
        *,
        get: Callable[[Scene], Any] | None = None,
        scale: float = 1.0,
        unit: str | None = None,
        slider: tuple[float, float] | None = None,
        log: bool = False,
        digits: int = 4,
        optional: str | None = None,
        enabled: Callable[[Scene], bool] | None = None,
        width: int = 90,
        title: str | None = None,
        parent: QWidget | None = None,
    ):
        super().__init__(parent)
        self.editor = editor
        self.path = tuple(path)
        self.spec = field_spec(self.path)
        self.title = title or self.spec.title
        self.scale = scale
        self.unit = self.spec.unit if unit is None else unit
        self._get = get or (lambda scene: get_path(scene, self.path))
        self._enabled = enabled
        self._digits = digits
        self._optional = optional
        self._log = log
        self._range = slider
        self.problem: Problem | None = None
        self._shown: float | None = None
        self.help = _tooltip(self.spec, scale, self.unit)

        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.slider: QSlider | None = None
        if slider is not None:
            self.slider = QSlider(Qt.Orientation.Horizontal)
            self.slider.setRange(0, SLIDER_STEPS)
            self.slider.setPageStep(SLIDER_STEPS // 20)
            self.slider.setMinimumWidth(120)
            self.slider.setToolTip(self.help)
            self.slider.valueChanged.connect(self._slider_moved)
            self.slider.sliderReleased.connect(self._slider_released)
            layout.addWidget(self.slider, 1)
        self.edit = QLineEdit()
        self.edit.setFixedWidth(width)
        self.edit.setAlignment(Qt.AlignmentFlag.AlignRight)
        if optional:
            self.edit.setPlaceholderText(optional)
        self.edit.editingFinished.connect(self._text_entered)
        layout.addWidget(self.edit)
        self.unit_label = QLabel(self.unit)
        if self.unit or slider is not None:  # rows with sliders line up, unit or not
            self.unit_label.setMinimumWidth(40)
            layout.addWidget(self.unit_label)
        if slider is None:
            self.setSizePolicy(QSizePolicy.Policy.Fixed, QSizePolicy.Policy.Preferred)
        editor.changed.connect(self.load)
        self.load(editor.scene)

    # -- showing the scene ----------------------------------------------------------------
    def value(self) -> float | None:
        """The scene's value in SI units (None where unset)."""
        return self._shown

    def load(self, scene: Scene) -> None:
        value = self._get(scene)
        value = None if value is None else float(value)
        if value != self._shown and self.problem is not None:  # changed elsewhere: start anew
            self.problem = None
            self.edit.setStyleSheet("")
        self._shown = value
        on = self._enabled(scene) if self._enabled is not None else True
        self.setEnabled(on)
        self.edit.setText("" if value is None else fmt(float(value) * self.scale, self._digits))
        self._place_slider()
        if self.problem is None:
            self.edit.setToolTip(self.help)

    def _place_slider(self) -> None:
        if self.slider is None or self._shown is None:
            return
        self.slider.blockSignals(True)
        self.slider.setValue(self._to_step(self._shown * self.scale))
        self.slider.blockSignals(False)

    def _to_step(self, v: float) -> int:
        lo, hi = self._range
        if self._log:
            v = max(v, lo)
            t = math.log(v / lo) / math.log(hi / lo)
        else:
            t = (v - lo) / (hi - lo)
        return round(min(max(t, 0.0), 1.0) * SLIDER_STEPS)

    def _from_step(self, step: int) -> float:
        lo, hi = self._range
        t = step / SLIDER_STEPS
        v = lo * (hi / lo) ** t if self._log else lo + t * (hi - lo)
        return float(f"{v:.3g}")  # a slider picks round numbers

    # -- a person's edits ---------------------------------------------------------------------
    def _slider_moved(self, step: int) -> None:
        v = self._from_step(step)
        if self.slider.isSliderDown():  # dragging: show the number, commit on release
            self.edit.setText(fmt(v, self._digits))
        else:  # a click on the groove or a key: commit now
            self.commit(v / self.scale)

    def _slider_released(self) -> None:
        self.commit(self._from_step(self.slider.value()) / self.scale)

    def _text_entered(self) -> None:
        text = self.edit.text().strip().replace(",", ".")
        if not text:
            if self._optional:
                self.commit(None)
            else:
                self._refuse(text, "a value is required")
            return
        shown = "" if self._shown is None else fmt(self._shown * self.scale, self._digits)
        if text == shown:
            return
        try:
            number = float(text)
        except ValueError:
            self._refuse(text, "must be a number")
            return
        if self.spec.kind == "integer":
            value: Any = int(number) if number.is_integer() else number
        else:
            value = number / self.scale
        self.commit(value, typed=text)

    def commit(self, value: Any, typed: str | None = None) -> bool:
        """Hand value (SI) to the editor; True if the scene took it."""
        problem = self.editor.try_set(self.path, value)
        if problem is not None:
            mine = problem.loc == self.path
            words = problem.words(self.scale, self.unit) if mine else str(problem)
            self._refuse(typed if typed is not None else fmt(value * self.scale), words, problem)
            return False
        self.problem = None
        self.edit.setStyleSheet("")
        self.edit.setToolTip(self.help)
        self.load(self.editor.scene)
        return True

    def _refuse(self, typed: str, why: str, problem: Problem | None = None) -> None:
        self.problem = problem or Problem(self.path, "not_a_number", {}, why)
        unit = f" {self.unit}" if self.unit else ""
        reason = f"Refused {typed}{unit}: {self.title.lower()} {why}."
        self.edit.setStyleSheet(REFUSED_STYLE)
        self.load(self.editor.scene)  # the scene keeps its value: show it again
        self.edit.setToolTip(f"{reason}\n\n{self.help}")
        self.refused.emit(reason)


class VectorField(QWidget):
    """A vector of the scene (x, y, z or two components), one number field each."""

    refused = Signal(str)

    def __init__(
        self,
        editor: SceneEditor,
        path: FieldPath,
        *,
        axes: Sequence[str] = ("x", "y", "z"),
        scale: float = 1.0,
        unit: str | None = None,
        enabled: Callable[[Scene], bool] | None = None,
        parent: QWidget | None = None,
    ):
        super().__init__(parent)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.components: list[NumberField] = []
        self.spec = field_spec(tuple(path))
        for i, axis in enumerate(axes):
            layout.addWidget(QLabel(axis))
            field = NumberField(
                editor,
                (*path, i),
                scale=scale,
                unit="" if i < len(axes) - 1 else unit,
                enabled=enabled,
                width=58,
            )
            field.refused.connect(self.refused)
            self.components.append(field)
            layout.addWidget(field)
        self.help = self.components[0].help


class ChoiceField(QComboBox):
    """One of a fixed set of values (a Literal of the schema, or given choices)."""

    refused = Signal(str)

    def __init__(
        self,
        editor: SceneEditor,
        path: FieldPath,
        *,
        choices: Sequence[tuple[str, str]] | None = None,
        get: Callable[[Scene], Any] | None = None,
        set_: Callable[[dict, str], dict] | None = None,
        enabled: Callable[[Scene], bool] | None = None,
        parent: QWidget | None = None,
    ):
        super().__init__(parent)
        self.editor = editor
        self.path = tuple(path)
        self.spec = field_spec(self.path)
        self._get = get or (lambda scene: get_path(scene, self.path))
        self._set = set_
        self._enabled = enabled
        for value, label in choices or [(c, c) for c in self.spec.choices]:
            self.addItem(label, value)
        self.help = self.spec.description
        self.setToolTip(self.help)
        self.activated.connect(self._chosen)
        editor.changed.connect(self.load)
        self.load(editor.scene)

    def load(self, scene: Scene) -> None:
        self.blockSignals(True)
        i = self.findData(self._get(scene))
        if i >= 0:
            self.setCurrentIndex(i)
        self.blockSignals(False)
        if self._enabled is not None:
            self.setEnabled(self._enabled(scene))

    def _chosen(self, index: int) -> None:
        value = self.itemData(index)
        if self._set is not None:
            setter = self._set
            problem = self.editor.try_edit(lambda data: setter(data, value))
        else:
            problem = self.editor.try_set(self.path, value)
        if problem is not None:
            self.load(self.editor.scene)
            reason = f"Refused {value}: {problem}."
            self.setToolTip(f"{reason}\n\n{self.help}")
            self.refused.emit(reason)


__all__ = ["ChoiceField", "NumberField", "VectorField", "fmt"]
