"""The scene schema field by field, and edits of a scene by path: what a form over the scene
needs (the window's labels, tooltips and checks), without Qt.

Everything comes from the one schema, :class:`coffeesim.scene.Scene` (its JSON schema: the
description with the unit, the bounds); nothing here repeats a limit. A field is named by its
path into the scene, e.g. ``("liquid", "density")`` or ``("spawn", 0, "size", 1)``.
:func:`edit_scene` makes a change by validating a whole new ``Scene``, so a value the schema
refuses never gets in, and the reason why (a :class:`Problem`) is the schema's own.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from .io import error_loc, expectation, limit_words, scene_json_schema
from .model import Scene

FieldPath = tuple[str | int, ...]
"""A path into the scene's data: table and key names, list and vector indices."""


@dataclass(frozen=True)
class FieldSpec:
    """One scene field as the schema describes it (SI units)."""

    path: FieldPath
    title: str
    description: str
    unit: str  # SI unit from the description ("" when dimensionless)
    kind: str  # "number", "integer", "string", "array", "boolean"
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: float | None = None
    exclusive_maximum: float | None = None
    optional: bool = False  # None (unset) is allowed
    choices: tuple[str, ...] = ()

    def range_text(self, scale: float = 1.0, unit: str | None = None) -> str:
        """The allowed range in words, in the display unit (value × scale)."""
        u = self.unit if unit is None else unit
        limits = (
            ("ge", self.minimum),
            ("gt", self.exclusive_minimum),
            ("le", self.maximum),
            ("lt", self.exclusive_maximum),
        )
        return ", ".join(limit_words(b, v, scale, u) for b, v in limits if v is not None)


_UNIT = re.compile(r"\bin ((?:[^\s,;()]|·)+?)[.;,]?(?=\s|$)")


def unit_of(description: str) -> str:
    """The SI unit a description names ("Simulated time, in s." → "s"); "" if none."""
    if "dimensionless" in description:
        return ""
    m = _UNIT.search(description)
    if m is None or m.group(1).startswith("["):
        return ""
    return "°" if m.group(1) == "degrees" else m.group(1)


@functools.cache
def _schema() -> dict[str, Any]:
    return scene_json_schema()


def _resolve(node: dict[str, Any]) -> tuple[dict[str, Any], bool]:
    """Follow $ref and unwrap ``X | None``; returns the node and whether None is allowed."""
    optional = False
    while True:
        if "$ref" in node:
            node = _schema()["$defs"][node["$ref"].rsplit("/", 1)[-1]]
        elif "anyOf" in node:
            options = [o for o in node["anyOf"] if o.get("type") != "null"]
            optional = optional or len(options) < len(node["anyOf"])
            node = {**{k: v for k, v in node.items() if k != "anyOf"}, **options[0]}
        else:
            return node, optional


@functools.cache
def field_spec(path: FieldPath) -> FieldSpec:
    """The schema's description of the scene field at path, e.g. ("liquid", "density") or
    ("spawn", 0, "size", 1) (a component of a vector inherits the vector's text)."""
    node: dict[str, Any] = _schema()
    optional = False
    described = node
    for key in path:
        node, _ = _resolve(node)
        if isinstance(key, int):
            if "prefixItems" in node:
                node = node["prefixItems"][key]
            else:
                node = node["items"]
        else:
            node = node["properties"][key]
            described = node
        node, optional = _resolve(node)
    description = described.get("description", "")
    title = described.get("title", str(path[-1]))
    return FieldSpec(
        path=tuple(path),
        title=title,
        description=description,
        unit=unit_of(description),
        kind=node.get("type", "string"),
        minimum=node.get("minimum"),
        maximum=node.get("maximum"),
        exclusive_minimum=node.get("exclusiveMinimum"),
        exclusive_maximum=node.get("exclusiveMaximum"),
        optional=optional,
        choices=tuple(node.get("enum", ())),
    )


def get_path(data: Any, path: Sequence[str | int]) -> Any:
    """The item at path in a Scene (or nested models, dicts, tuples); None where unset."""
    for key in path:
        if data is None:
            return None
        if isinstance(key, int):
            data = data[key] if key < len(data) else None
        elif isinstance(data, dict):
            data = data.get(key)
        else:
            data = getattr(data, key)
    return data


def set_path(data: Any, path: Sequence[str | int], value: Any) -> Any:
    """A copy of nested dicts/lists/tuples ``data`` with the item at path replaced."""
    if not path:
        return value
    key, rest = path[0], path[1:]
    if data is None and isinstance(key, str):  # an unset table ([cup], [machine]): add it
        data = {}
    if isinstance(data, dict):
        out = dict(data)
        out[key] = set_path(data.get(key), rest, value)
        return out
    items = list(data)
    items[key] = set_path(items[key], rest, value)
    return items


@dataclass(frozen=True)
class Problem:
    """Why the schema refused a change: where (loc, a path into the scene), what kind of
    problem (pydantic's type) and its context."""

    loc: FieldPath
    kind: str
    ctx: dict[str, Any]
    message: str  # pydantic's message

    @classmethod
    def of(cls, error: ValidationError) -> Problem:
        e = error.errors()[0]
        return cls(error_loc(e), e["type"], dict(e.get("ctx") or {}), e["msg"])

    def words(self, scale: float = 1.0, unit: str = "") -> str:
        """The problem in words, limits shown in the display unit (SI value × scale)."""
        return expectation(self.kind, self.ctx, self.message, scale=scale, unit=unit)

    def __str__(self) -> str:
        where = ".".join(str(k) for k in self.loc)
        return f"{where}: {self.words()}" if where else self.words()


def edit_scene(scene: Scene, change: Callable[[dict], dict]) -> Scene | Problem:
    """The scene with change applied to its data (a dict) and validated whole as a new Scene;
    or, where the schema refuses the result, the schema's reason (scene itself is immutable)."""
    data = scene.model_dump(mode="python")
    try:
        return Scene.model_validate(change(data))
    except ValidationError as exc:
        return Problem.of(exc)


def set_field(scene: Scene, path: FieldPath, value: Any) -> Scene | Problem:
    """:func:`edit_scene` of one field (a path into the scene, as for :func:`field_spec`)."""
    return edit_scene(scene, lambda data: set_path(data, path, value))


__all__ = [
    "FieldPath",
    "FieldSpec",
    "Problem",
    "edit_scene",
    "field_spec",
    "get_path",
    "set_field",
    "set_path",
    "unit_of",
]
