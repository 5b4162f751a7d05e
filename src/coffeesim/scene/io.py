"""Scene files: TOML load and save, the JSON schema, and readable error messages.

Every problem with a scene file becomes one :class:`SceneError` whose message reads like a
compiler diagnostic, ``file:line: [table] key: what is expected (got what was given)``; several
problems are joined by ``"; "``. Line numbers come from a light scan of the TOML text for the
table header and key (TOML parsers keep no positions), so they are best effort: when a key cannot
be found the line of its table is given, or no line at all.
"""

from __future__ import annotations

import contextlib
import difflib
import functools
import os
import re
import tempfile
import tomllib
import types
import typing
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from coffeesim.scene.model import FIELD_ERROR, Scene

__all__ = [
    "SceneError",
    "default_scene",
    "error_loc",
    "expectation",
    "limit_words",
    "load_scene",
    "loads_scene",
    "save_scene",
    "scene_json_schema",
    "scene_to_toml",
]

_TOML_HEADER = (
    "# coffeesim scene (SI units: m, kg, s, Pa·s, N/m; y is up; the table top is y = 0)\n"
)


class SceneError(ValueError):
    """A scene file or scene data is wrong; the message says where and what, on one line.

    ``problems`` holds each problem's message separately (the message joins them with "; ").
    """

    def __init__(self, message: str, *, problems: Sequence[str] | None = None) -> None:
        super().__init__(message)
        self.problems: tuple[str, ...] = tuple(problems) if problems else (message,)


# --------------------------------------------------------------------------------------------
# Loading


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate the scene file at ``path``; any problem raises :class:`SceneError`."""
    name = os.fspath(path)
    file = Path(path)
    try:
        raw = file.read_bytes()
    except FileNotFoundError:
        raise SceneError(f"{name}: file not found") from None
    except IsADirectoryError:
        raise SceneError(f"{name}: is a directory, not a scene file") from None
    except PermissionError:
        # Windows reports a directory as a permission problem.
        if file.is_dir():
            raise SceneError(f"{name}: is a directory, not a scene file") from None
        raise SceneError(f"{name}: cannot read the file (permission denied)") from None
    except OSError as exc:
        raise SceneError(f"{name}: cannot read the file ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8-sig")  # -sig: tolerate the BOM some Windows editors write
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise SceneError(
            f"{name}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at column {column}); "
            "save the file as UTF-8"
        ) from None
    return loads_scene(text, source=name)


def loads_scene(text: str, source: str = "<string>") -> Scene:
    """Parse and validate scene TOML ``text``; ``source`` names it in error messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(_syntax_message(str(exc), text, source)) from None
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:
        locator = _KeyLocator(text)
        found = [_problem(error, data, locator, source) for error in exc.errors()]
        # File order reads best; problems without a line go last.
        problems = [message for _, message in sorted(found, key=lambda p: p[0] or 1 << 30)]
        raise SceneError("; ".join(problems), problems=problems) from None


@functools.cache
def default_scene() -> Scene:
    """The built-in default scene (``default.toml`` in this package)."""
    text = resources.files(__package__).joinpath("default.toml").read_text(encoding="utf-8")
    return loads_scene(text, source="coffeesim/scene/default.toml")


def scene_json_schema() -> dict[str, Any]:
    """The JSON schema of a scene file (units are in each property's description)."""
    schema = Scene.model_json_schema()
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        **schema,
        "title": "coffeesim scene",
    }


# --------------------------------------------------------------------------------------------
# Saving


def scene_to_toml(scene: Scene) -> str:
    """The scene as TOML text; unset (None) values are left out, so they keep their defaults.

    ``loads_scene(scene_to_toml(s)) == s`` for every valid scene.
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"expected a Scene, got {type(scene).__name__}")
    lines = [_TOML_HEADER]
    _emit_table(lines, "", scene.model_dump(mode="python", exclude_none=True), array=False)
    return "".join(lines)


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write ``scene`` to ``path`` as TOML, atomically: a reader sees the old or the new file.

    The folder must exist; write failures raise OSError.
    """
    text = scene_to_toml(scene)
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(text.encode("utf-8"))
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _is_table_array(value: Any) -> bool:
    return (
        isinstance(value, list | tuple)
        and len(value) > 0
        and all(isinstance(item, Mapping) for item in value)
    )


def _emit_table(lines: list[str], name: str, table: Mapping[str, Any], *, array: bool) -> None:
    # Own layout, tomli_w for the literals: tomli_w would spread each vector over several lines
    # and pick inline tables or [[...]] by line length.
    if name:
        lines.append(f"\n[[{name}]]\n" if array else f"\n[{name}]\n")
    nested = []
    for key, value in table.items():
        if isinstance(value, Mapping) or _is_table_array(value):
            nested.append((key, value))
        else:
            lines.append(f"{_toml_key(key)} = {_toml_literal(value)}\n")
    for key, value in nested:
        child = f"{name}.{_toml_key(key)}" if name else _toml_key(key)
        if isinstance(value, Mapping):
            _emit_table(lines, child, value, array=False)
        else:
            for item in value:
                _emit_table(lines, child, item, array=True)


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_literal(key)


def _toml_literal(value: Any) -> str:
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_literal(item) for item in value) + "]"
    return tomli_w.dumps({"v": value})[len("v = ") :].rstrip("\n")


# --------------------------------------------------------------------------------------------
# Error messages


def _syntax_message(message: str, text: str, source: str) -> str:
    match = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*$", message)
    if match:
        detail = message[: match.start()]
        return f"{source}:{match[1]}: TOML syntax error: {detail} (column {match[2]})"
    match = re.search(r"\s*\(at end of document\)\s*$", message)
    if match:
        line = text.count("\n") + 1
        return f"{source}:{line}: TOML syntax error: {message[: match.start()]} (at end of file)"
    return f"{source}: TOML syntax error: {message}"


def _problem(
    error: Mapping[str, Any], data: Any, locator: _KeyLocator, source: str
) -> tuple[int | None, str]:
    kind = error["type"]
    loc = list(error_loc(error))
    ctx = error.get("ctx") or {}

    table = loc[0] if loc and isinstance(loc[0], str) else None
    rest = loc[1:]
    index = rest.pop(0) if rest and isinstance(rest[0], int) else None
    key = rest.pop(0) if rest and isinstance(rest[0], str) else None

    line = locator.line_of(table, index, key) if table is not None else None
    return line, _message(kind, error, ctx, data, table, index, key, rest, source, line)


def _message(
    kind: str,
    error: Mapping[str, Any],
    ctx: Mapping[str, Any],
    data: Any,
    table: str | None,
    index: int | None,
    key: str | None,
    components: Sequence[Any],
    source: str,
    line: int | None,
) -> str:
    prefix = f"{source}:{line}: " if line else f"{source}: "

    if table is None:
        return prefix + _describe(kind, error, ctx, None, data, ())

    array_field = _is_array_field(table)
    header = (
        f"[[{table}]] #{index + 1}"
        if index is not None
        else (f"[[{table}]]" if array_field else f"[{table}]")
    )

    if key is None:
        # The table itself is wrong: unknown, or not a table at all.
        if kind == "extra_forbidden":
            valid = list(Scene.model_fields)
            what = "table" if isinstance(error.get("input"), Mapping) else "key"
            shown = f"[{table}]" if what == "table" else table
            return f"{prefix}{shown}: unknown {what}{_suggestion(table, valid, what == 'table')}"
        if kind in ("tuple_type", "list_type") and array_field:
            given = _format_value(error.get("input"))
            return (
                f"{prefix}{header}: must be an array of tables, each block headed "
                f"[[{table}]] (got {given})"
            )
        return f"{prefix}{header}: " + _describe(kind, error, ctx, None, data, ())

    where = f"{header} {key}"
    if kind == "extra_forbidden":
        model = _model_at([table, key])
        valid = list(model.model_fields) if model is not None else []
        return f"{prefix}{where}: unknown key{_suggestion(key, valid, False)}"
    return f"{prefix}{where}: " + _describe(kind, error, ctx, key, data, components)


def _describe(
    kind: str,
    error: Mapping[str, Any],
    ctx: Mapping[str, Any],
    key: str | None,
    data: Any,
    components: Sequence[Any],
) -> str:
    component = ""
    if components and isinstance(components[0], int):
        names = (
            "rgb"
            if key == "color"
            else ("xz" if key == "size" and _is_vec2(data, error) else "xyz")
        )
        i = components[0]
        component = (names[i] if i < len(names) else f"element {i + 1}") + " "
    words = expectation(kind, ctx, str(error.get("msg", kind)))
    if kind in (FIELD_ERROR, "missing"):
        return words
    if "input" in error and kind not in ("unknown_preset",):
        return f"{component}{words} (got {_format_value(error['input'])})"
    return component + words


_BOUND_OF = {
    "greater_than": "gt",
    "greater_than_equal": "ge",
    "less_than": "lt",
    "less_than_equal": "le",
}
_BOUND_WORDS = {"gt": "more than", "ge": "at least", "lt": "less than", "le": "at most"}
_SIMPLE = {
    "missing": "required",
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "finite_number": "must be a finite number",
    "int_type": "must be a whole number",
    "int_parsing": "must be a whole number",
    "int_from_float": "must be a whole number",
    "bool_type": "must be true or false",
    "bool_parsing": "must be true or false",
    "string_type": 'must be a string in quotes, like "text"',
    "model_type": "must be a table",
    "model_attributes_type": "must be a table",
    "dict_type": "must be a table",
    "tuple_type": "must be a list",
    "list_type": "must be a list",
    "string_too_short": "must not be empty",
}


def error_loc(error: Mapping[str, Any]) -> tuple[str | int, ...]:
    """Where in the scene data a pydantic error is: its loc, with the key a scene check
    names (a check of several keys reports on its model, naming the key in its context)."""
    loc = tuple(error["loc"])
    if error["type"] == FIELD_ERROR:
        loc = (*loc, (error.get("ctx") or {})["field"])
    return loc


def limit_words(bound: str, value: float, scale: float = 1.0, unit: str = "") -> str:
    """A schema limit in words: bound is "gt", "ge", "lt" or "le", value the SI limit, shown
    as value × scale in unit ("gt", 0.0015, 1000, "mm" → "more than 1.5 mm")."""
    shown = f" {unit}" if unit else ""
    return f"{_BOUND_WORDS[bound]} {_format_limit(value * scale)}{shown}"


def expectation(
    kind: str, ctx: Mapping[str, Any], message: str, *, scale: float = 1.0, unit: str = ""
) -> str:
    """What a refused value must be, in words: kind, ctx and message are a pydantic error's
    type, ctx and msg; limits are shown as value × scale in unit. Scene files and the window
    both say it this way ("must be at least 1", "must be a number")."""
    if kind == FIELD_ERROR:
        return str(ctx["message"])
    if kind in _BOUND_OF:
        bound = _BOUND_OF[kind]
        return "must be " + limit_words(bound, float(ctx[bound]), scale, unit)
    if kind in _SIMPLE:
        return _SIMPLE[kind]
    if kind == "literal_error":
        return "must be one of " + str(ctx.get("expected", "")).replace("'", '"')
    message = message.removeprefix("Value error, ")
    return message[:1].lower() + message[1:]


def _is_vec2(data: Any, error: Mapping[str, Any]) -> bool:
    node = data
    for part in error["loc"][:-1]:
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            return False
    return isinstance(node, list | tuple) and len(node) == 2


def _format_limit(value: float) -> str:
    # Six figures: a limit shown in another unit (1e-3 m³/s as 1000.0000000000001 ml/s)
    # reads as the number that was written.
    value = float(f"{value:.6g}")
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return _format_value(value)


def _format_value(value: Any) -> str:
    """A value written the way TOML writes it, for "(got ...)"."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return '"' + shown.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list | tuple):
        if len(value) > 6:
            return f"a list of {len(value)} items"
        return "[" + ", ".join(_format_value(item) for item in value) + "]"
    if value is None:
        return "nothing"
    return str(value)


def _suggestion(word: str, valid: Sequence[str], as_table: bool) -> str:
    match = difflib.get_close_matches(word, valid, n=1, cutoff=0.6)
    if not match:
        return ""
    return f" (did you mean [{match[0]}]?)" if as_table else f" (did you mean {match[0]}?)"


def _model_at(path: Sequence[str]) -> type[BaseModel] | None:
    """The model class of the table at ``path`` (e.g. ["spawn"]), or None."""
    model: type[BaseModel] | None = Scene
    for part in path[:-1]:
        field = model.model_fields.get(part) if model is not None else None
        model = _model_in(field.annotation) if field is not None else None
    return model


def _model_in(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType, tuple, list, typing.Annotated):
        for arg in typing.get_args(annotation):
            found = _model_in(arg)
            if found is not None:
                return found
    return None


def _is_array_field(table: str) -> bool:
    field = Scene.model_fields.get(table)
    return field is not None and typing.get_origin(field.annotation) in (tuple, list)


class _KeyLocator:
    """Finds the line of a table header or a key in TOML text, by a line-by-line scan."""

    _header = re.compile(r"^\s*(\[\[?)\s*([^\[\]]+?)\s*\]\]?\s*(?:#.*)?$")
    _bare_or_quoted = r"(?:[A-Za-z0-9_-]+|\"[^\"]*\"|'[^']*')"
    _key = re.compile(rf"^\s*({_bare_or_quoted}(?:\s*\.\s*{_bare_or_quoted})*)\s*=")

    def __init__(self, text: str) -> None:
        # Entries: (line, header name, is array-of-tables, occurrence) and the keys under each.
        self._sections: list[tuple[int, str | None, bool, int, dict[str, int]]] = [
            (0, None, False, 0, {})
        ]
        counts: dict[str, int] = {}
        in_multiline = None
        for number, line in enumerate(text.splitlines(), start=1):
            if in_multiline is not None:
                if line.count(in_multiline) % 2 == 1:
                    in_multiline = None
                continue
            header = self._header.match(line)
            if header:
                name = self._normalise(header[2])
                is_array = header[1] == "[["
                occurrence = counts.get(name, 0) if is_array else 0
                if is_array:
                    counts[name] = occurrence + 1
                self._sections.append((number, name, is_array, occurrence, {}))
                continue
            key = self._key.match(line)
            if key:
                self._sections[-1][4].setdefault(self._normalise(key[1]), number)
            for quote in ('"""', "'''"):
                if line.count(quote) % 2 == 1:
                    in_multiline = quote
                    break

    @staticmethod
    def _normalise(dotted: str) -> str:
        parts = re.findall(r"\"([^\"]*)\"|'([^']*)'|([^.\s]+)", dotted)
        return ".".join(next(p for p in groups if p) if any(groups) else "" for groups in parts)

    def line_of(self, table: str, index: int | None, key: str | None) -> int | None:
        for line, name, is_array, occurrence, keys in self._sections[1:]:
            if name != table or (index is not None and (not is_array or occurrence != index)):
                continue
            if key is None:
                return line
            return keys.get(key, line)
        # No header: the table may be written inline or with dotted keys at the top level.
        top = self._sections[0][4]
        if key is not None and f"{table}.{key}" in top:
            return top[f"{table}.{key}"]
        return top.get(table)
