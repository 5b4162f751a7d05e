"""The scene the window edits, as a Qt object whose signal tells the widgets of each change.

The edits themselves are Qt-free (:mod:`coffeesim.scene.fields`): every change validates a whole
new ``Scene``, and a refused one comes back as the schema's :class:`~coffeesim.scene.fields.
Problem`. This class only holds the current and the last saved scene and emits ``changed``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, Signal

from ..scene import Scene
from ..scene.fields import FieldPath, Problem, edit_scene, set_field


class SceneEditor(QObject):
    """The scene the window edits. Scenes are immutable: every change validates a new one.

    ``changed(scene)`` is emitted after each accepted change; ``dirty`` tells whether the
    scene differs from the one last loaded or saved.
    """

    changed = Signal(object)

    def __init__(self, scene: Scene, parent: QObject | None = None):
        super().__init__(parent)
        self.scene = scene
        self._saved = scene

    @property
    def dirty(self) -> bool:
        return self.scene != self._saved

    def mark_saved(self) -> None:
        self._saved = self.scene

    def replace(self, scene: Scene, *, saved: bool = False) -> None:
        self.scene = scene
        if saved:
            self._saved = scene
        self.changed.emit(scene)

    def try_edit(self, change: Callable[[dict], dict]) -> Problem | None:
        """Apply change to the scene's data (a dict) and validate the result as a Scene
        (:func:`~coffeesim.scene.fields.edit_scene`): on success the new scene replaces the old
        (None is returned); otherwise nothing changes and the schema's reason is returned."""
        return self._take(edit_scene(self.scene, change))

    def try_set(self, path: FieldPath, value: Any) -> Problem | None:
        """Set one field (a path into the scene, as for ``field_spec``), as try_edit does."""
        return self._take(set_field(self.scene, path, value))

    def _take(self, result: Scene | Problem) -> Problem | None:
        if isinstance(result, Problem):
            return result
        if result != self.scene:
            self.replace(result)
        return None


__all__ = ["SceneEditor"]
