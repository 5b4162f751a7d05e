"""Atomic file writes: a file appears whole or not at all (a temporary file in the same folder,
then ``os.replace``), so a crash, Ctrl-C or a full disk never leaves half of one; and the check
that a folder can be written before anything is."""

from __future__ import annotations

import contextlib
import json
import os
import uuid
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from .layout import OutputError, reason

__all__ = ["atomic_write", "undone_on_failure", "unwritable_reason", "write_json"]


def atomic_write(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Write ``path`` via a temporary file in the same folder and ``os.replace``.

    On any failure (including KeyboardInterrupt) the temporary file is removed and ``path`` is
    untouched. OSErrors become :class:`OutputError` naming ``path``; other exceptions propagate.
    """
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}.tmp")

    def remove_tmp() -> None:
        with contextlib.suppress(OSError):
            tmp.unlink()

    with undone_on_failure(str(path), remove_tmp):
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)


@contextlib.contextmanager
def undone_on_failure(what: str, undo: Callable[[], None]) -> Iterator[None]:
    """Call ``undo()`` if the block fails in any way (KeyboardInterrupt included), then let
    the failure go on; an OSError goes on as :class:`OutputError` "cannot write {what}: ..."."""
    try:
        yield
    except BaseException as exc:
        undo()
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write {what}: {reason(exc)}") from exc
        raise


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, (set, frozenset, tuple)):
        return list(obj)
    raise TypeError(f"run.json field of type {type(obj).__name__} is not JSON serialisable")


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    """``data`` as indented JSON with sorted keys, written atomically; numpy values, paths and
    tuples become their JSON equivalents."""
    text = json.dumps(data, indent=2, sort_keys=True, default=_json_default) + "\n"
    payload = text.encode("utf-8")
    atomic_write(path, lambda fh: fh.write(payload))


def unwritable_reason(d: Path) -> str | None:
    """Why the folder d (existing or to be made) cannot be written, or None if it can: it is
    a file, a folder above it is a file, or permission is denied where it would be made."""
    if d.exists() and not d.is_dir():
        return "it is a file, not a folder"
    probe = d
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if not probe.is_dir():
        return f"{probe} is a file, not a folder"
    if not os.access(probe, os.W_OK | os.X_OK):
        return "permission denied" if probe == d else f"permission denied in {probe}"
    return None
