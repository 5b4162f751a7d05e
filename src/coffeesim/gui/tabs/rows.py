"""Form rows declared as data: a tab's fields are a table of :class:`Row` (the attribute the
window keeps the field under, its label, the scene field it edits and how it shows it), which
:func:`add_rows` turns into form rows. Also the small pieces the tabs share: the scroll area a
tab sits in and the colour swatch.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from PySide6.QtCore import QSize
from PySide6.QtGui import QColor, QPalette
from PySide6.QtWidgets import QFormLayout, QFrame, QScrollArea, QWidget

from ...colors import linear_to_srgb8
from ...scene.fields import FieldPath
from ..forms import ChoiceField, NumberField, VectorField


@dataclass(frozen=True)
class Row:
    """One form row bound to a scene field: the window keeps its widget as ``attr``; the form
    labels it ``label`` and Help calls it ``name`` (default: the label); ``kind`` is the field's
    class and ``options`` its keyword arguments (see :mod:`coffeesim.gui.forms`)."""

    attr: str
    label: str
    kind: type[QWidget]
    path: FieldPath
    options: dict[str, Any] = field(default_factory=dict)
    name: str | None = None


def number(attr: str, label: str, path: FieldPath, *, name: str | None = None, **options) -> Row:
    return Row(attr, label, NumberField, path, options, name)


def vector(attr: str, label: str, path: FieldPath, *, name: str | None = None, **options) -> Row:
    return Row(attr, label, VectorField, path, options, name)


def choice(attr: str, label: str, path: FieldPath, *, name: str | None = None, **options) -> Row:
    return Row(attr, label, ChoiceField, path, options, name)


def register(window, tab: str, name: str, widget: QWidget) -> QWidget:
    """List widget in Help as tab's name; its refusals go to the window's status bar."""
    if hasattr(widget, "refused"):
        widget.refused.connect(window._refused)
    window.fields.append((tab, name, widget))
    return widget


def add_rows(window, form: QFormLayout, tab: str, rows: Iterable[Row]) -> None:
    """Make each row's field on the window's scene editor, add it to form and keep it as the
    window's attribute ``row.attr``."""
    for row in rows:
        widget = row.kind(window.editor, row.path, **row.options)
        form.addRow(row.label, widget)
        register(window, tab, row.name or row.label, widget)
        setattr(window, row.attr, widget)


def scrolled(inner: QWidget) -> QScrollArea:
    area = QScrollArea()
    area.setWidgetResizable(True)
    area.setFrameShape(QFrame.Shape.NoFrame)
    area.setWidget(inner)
    return area


def rgb_color(linear) -> QColor:
    r, g, b = (int(c) for c in linear_to_srgb8(linear))
    return QColor(r, g, b)


def swatch(tooltip: str | None = None) -> QFrame:
    """A small framed patch that shows the liquid's colour (see :func:`paint`)."""
    patch = QFrame()
    patch.setFixedSize(QSize(44, 24))
    patch.setFrameShape(QFrame.Shape.Box)
    patch.setAutoFillBackground(True)
    if tooltip is not None:
        patch.setToolTip(tooltip)
    return patch


def paint(patch: QFrame, linear) -> None:
    """Fill a swatch with a linear RGB colour."""
    pal = patch.palette()
    pal.setColor(QPalette.ColorRole.Window, rgb_color(linear))
    patch.setPalette(pal)
