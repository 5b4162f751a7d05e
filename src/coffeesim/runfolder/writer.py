"""The run folder's writer: :class:`FrameWriter` makes ``scene.toml``, ``run.json``, the frames
and ``objects/`` of one run (the layout: :mod:`coffeesim.runfolder.layout`).

Frame files are plain ``.npz`` archives readable by ``np.load``, but written with a fixed zip
timestamp and entry order so that identical inputs give byte-identical files (determinism can
be checked by comparing bytes). Every file is written atomically (:mod:`.atomic`).
"""

from __future__ import annotations

import contextlib
import math
import shutil
import time as _time
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any, BinaryIO

import numpy as np

from ..geometry.solids import SceneObject
from . import layout
from .atomic import atomic_write, unwritable_reason, write_json
from .layout import OutputError, count_contiguous, frame_filename, list_frames, reason
from .reader import read_info

__all__ = ["FrameWriter"]

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
_DESCRIBED = ("particle_spacing", "temperature_span", "fields", "objects")
"""run.json fields the writer keeps itself (describe, write_frame, write_objects)."""


def _prepare_array(name: str, value: Any, exact: bool = False) -> np.ndarray:
    """value as a little-endian contiguous array; floats become float32 unless exact."""
    arr = np.asarray(value)
    kind = arr.dtype.kind
    if kind == "f" and not exact:
        arr = arr.astype("<f4", copy=False)
    elif kind in "fiub":
        if arr.dtype.byteorder == ">":
            arr = arr.astype(arr.dtype.newbyteorder("<"))
    else:
        raise TypeError(
            f"frame array {name!r} has dtype {arr.dtype}; only floating, integer and boolean "
            "arrays can be stored"
        )
    # ascontiguousarray would turn a 0-d array into shape (1,)
    return arr if arr.flags.c_contiguous else np.ascontiguousarray(arr)


def _write_npz(fh: BinaryIO, arrays: Mapping[str, np.ndarray]) -> None:
    """A deterministic .npz: fixed timestamp, attributes and (sorted) entry order, stored."""
    with zipfile.ZipFile(fh, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name in sorted(arrays):
            info = zipfile.ZipInfo(name + ".npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_STORED
            info.create_system = 3
            info.external_attr = 0o644 << 16
            with zf.open(info, mode="w", force_zip64=True) as entry:
                np.lib.format.write_array(entry, arrays[name], allow_pickle=False)


def _ply_bytes(obj: SceneObject) -> bytes:
    import trimesh

    mesh = trimesh.Trimesh(obj.vertices, obj.faces, process=False)
    return trimesh.exchange.ply.export_ply(mesh, encoding="binary")


class FrameWriter:
    """Writes one run folder: ``scene.toml``, ``run.json``, ``frames/NNNNNN.npz`` and
    ``objects/``.

    Checks the folder before writing anything (see ``__init__``), then writes ``scene.toml``
    and ``run.json`` with status ``"running"``. ``run.json`` is rewritten after every frame so
    its ``frame_count`` matches the frames on disk even after a crash. What readers need
    besides the frames goes into ``run.json`` too: :meth:`describe` (spacing, temperature
    span), :meth:`write_objects` (the solids) and every frame (the fields it holds).

    Usable as a context manager: leaving the block with an exception marks the run ``"failed"``
    (``"cancelled"`` for KeyboardInterrupt) unless :meth:`finish` was already called; leaving it
    normally without calling :meth:`finish` marks it ``"finished"``.
    """

    def __init__(
        self, run_dir: str | Path, scene_toml: str, fps: float, force: bool = False
    ) -> None:
        if not isinstance(scene_toml, str):
            raise TypeError("scene_toml must be the scene's TOML text (str)")
        fps = float(fps)
        if not (math.isfinite(fps) and fps > 0.0):
            raise ValueError(f"fps must be a positive number, got {fps}")

        self.path = Path(run_dir)
        self._frames_dir = self.path / layout.FRAMES_DIR
        self._run_file = self.path / layout.RUN_FILE
        self._count = 0
        self._finished = False
        self._t0 = _time.perf_counter()

        self._check_writable()
        self._check_earlier_run(force)

        try:
            self._frames_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot write to {self.path}: {reason(exc)}") from exc

        payload = scene_toml.encode("utf-8")
        atomic_write(self.path / layout.SCENE_FILE, lambda fh: fh.write(payload))

        self._info: dict[str, Any] = {
            "format": layout.FORMAT_NAME,
            "version": layout.FORMAT_VERSION,
            "coffeesim_version": _package_version(),
            "status": "running",
            "message": "",
            "fps": fps,
            "frame_count": 0,
            "particle_count": 0,
            "last_frame_time": None,
            "timings": {"started_unix": _time.time(), "wall_s": 0.0},
        }
        write_json(self._run_file, self._info)

    @classmethod
    def resume(cls, run_dir: str | Path) -> FrameWriter:
        """Reopen an earlier run to append frames after its last complete one.

        Frames past a gap and leftover temporary files are removed (a killed run can leave
        neither, but a folder edited by hand might); ``run.json`` goes back to "running".
        """
        self = cls.__new__(cls)
        self.path = Path(run_dir)
        self._frames_dir = self.path / layout.FRAMES_DIR
        self._run_file = self.path / layout.RUN_FILE
        self._finished = False
        self._t0 = _time.perf_counter()
        if not self._run_file.is_file() or not self._frames_dir.is_dir():
            raise OutputError(f"cannot resume {self.path}: it holds no coffeesim run")
        self._check_writable()
        self._info = read_info(self._run_file)
        indices = list_frames(self._frames_dir)
        self._count = count_contiguous(indices)
        try:
            for index in indices - set(range(self._count)):
                (self._frames_dir / frame_filename(index)).unlink()
            for leftover in self._frames_dir.glob(".*.tmp"):
                leftover.unlink()
        except OSError as exc:
            raise OutputError(f"cannot resume {self.path}: {reason(exc)}") from exc
        self._info["status"] = "running"
        self._info["message"] = ""
        self._info["frame_count"] = self._count
        write_json(self._run_file, self._info)
        return self

    # -- checks ---------------------------------------------------------------------------
    def _check_writable(self) -> None:
        why = unwritable_reason(self.path)
        if why:
            raise OutputError(f"cannot write to {self.path}: {why}")

    def _check_earlier_run(self, force: bool) -> None:
        if not self.path.is_dir():
            return
        n_frames = 0
        if self._frames_dir.is_dir():
            try:
                n_frames = sum(1 for p in self._frames_dir.iterdir() if p.suffix == ".npz")
            except OSError as exc:
                raise OutputError(f"cannot read {self._frames_dir}: {reason(exc)}") from exc
        has_run = self._run_file.exists()
        if not (n_frames or has_run):
            return
        if not force:
            raise OutputError(
                f"{self.path} holds {n_frames} frame{'s' if n_frames != 1 else ''} of an earlier "
                "run; use --force to replace them (or choose another --out)"
            )
        try:
            for folder in (self._frames_dir, self.path / layout.OBJECTS_DIR):
                if folder.is_dir():
                    shutil.rmtree(folder)
            for name in layout.DERIVED:
                old = self.path / name
                if old.is_dir():
                    shutil.rmtree(old)
                elif old.exists():
                    old.unlink()
            if has_run:
                self._run_file.unlink()
        except OSError as exc:
            raise OutputError(
                f"cannot remove the earlier run in {self.path}: {reason(exc)}"
            ) from exc

    # -- writing --------------------------------------------------------------------------
    @property
    def frame_count(self) -> int:
        """Number of frames written so far (the index of the next frame)."""
        return self._count

    @property
    def info(self) -> Mapping[str, Any]:
        """A read-only view of the current ``run.json`` contents."""
        return MappingProxyType(self._info)

    def write_frame(
        self,
        time: float,
        arrays: Mapping[str, np.ndarray],
        state: Mapping[str, np.ndarray] | None = None,
    ) -> int:
        """Write the next frame atomically and return its index.

        ``arrays`` must hold ``positions`` (n, 3), ``velocities`` (n, 3), ``densities`` (n,),
        ``colors`` (n, 3) and integer ``ids`` (n,); any other named arrays are stored as well.
        ``state`` (optional) is a checkpoint stored with exact dtypes, read back by
        :meth:`RunCache.state`.
        Bad input raises ValueError/TypeError; a failed write raises :class:`OutputError` and
        leaves no partial or temporary file (the frame count is unchanged).
        """
        if self._finished:
            raise RuntimeError(f"the run in {self.path} is finished; no more frames can be written")
        time = float(time)
        missing = [k for k in layout.REQUIRED_ARRAYS if k not in arrays]
        if missing:
            raise ValueError(f"frame is missing required array(s): {', '.join(missing)}")

        data: dict[str, np.ndarray] = {}
        for name, value in arrays.items():
            if not isinstance(name, str) or not layout.ENTRY_NAME_RE.match(name):
                raise ValueError(f"frame array name {name!r} must be a Python identifier")
            if name in layout.SCALARS or name.startswith(layout.STATE_PREFIX):
                raise ValueError(f"frame array name {name!r} is reserved")
            data[name] = _prepare_array(name, value)
        for name, value in (state or {}).items():
            if not isinstance(name, str) or not layout.ENTRY_NAME_RE.match(name):
                raise ValueError(f"state array name {name!r} must be a Python identifier")
            data[layout.STATE_PREFIX + name] = _prepare_array(name, value, exact=True)

        n = data["positions"].shape[0] if data["positions"].ndim else -1
        for name, tail in layout.REQUIRED_ARRAYS.items():
            arr = data[name]
            if arr.shape != (n, *tail):
                want = "(n, " + ", ".join(map(str, tail)) + ")" if tail else "(n,)"
                raise ValueError(
                    f"frame array {name!r} has shape {arr.shape}, expected {want} with n = "
                    f"{max(n, 0)} particles"
                )
        if data["ids"].dtype.kind not in "iu":
            raise TypeError(f"frame array 'ids' must be integer, got {data['ids'].dtype}")

        index = self._count
        data["time"] = np.asarray(time, dtype="<f8")
        data["index"] = np.asarray(index, dtype="<i8")

        path = self._frames_dir / frame_filename(index)
        atomic_write(path, lambda fh: _write_npz(fh, data))
        self._count = index + 1

        fields = dict(self._info.get("fields") or {})
        fields.update({k: list(data[k].shape[1:]) for k in arrays})
        self._info["fields"] = dict(sorted(fields.items()))
        self._info["frame_count"] = self._count
        self._info["particle_count"] = int(n)
        self._info["last_frame_time"] = time
        self._stamp_wall()
        write_json(self._run_file, self._info)
        return index

    def update(self, **fields: Any) -> None:
        """Merge ``fields`` into ``run.json`` and rewrite it atomically.

        Dict values are merged one level deep into an existing dict (so ``timings={...}`` adds
        timings rather than replacing them); other values replace.
        """
        self._merge(fields)
        self._stamp_wall()
        write_json(self._run_file, self._info)

    def describe(
        self, particle_spacing: float, temperatures: Sequence[float] | None = None
    ) -> None:
        """Record in ``run.json`` what readers need of the scene: its particle spacing [m] and,
        for a run with heat, the span of its start temperatures [°C] (None: no heat)."""
        spacing = float(particle_spacing)
        if not (math.isfinite(spacing) and spacing > 0.0):
            raise ValueError(f"particle_spacing must be a positive number of m, got {spacing}")
        span = None
        if temperatures is not None:
            temps = [float(t) for t in temperatures]
            if not temps or not all(math.isfinite(t) for t in temps):
                raise ValueError(f"temperatures must be finite numbers of °C, got {temps}")
            span = [min(temps), max(temps)]
        self._info["particle_spacing"] = spacing
        self._info["temperature_span"] = span
        self._stamp_wall()
        write_json(self._run_file, self._info)

    def write_objects(self, objects: list[SceneObject]) -> None:
        """Store the scene's solids in ``objects/`` (each file atomically, the index last) and
        list them in ``run.json``."""
        folder = self.path / layout.OBJECTS_DIR
        names = [o.name for o in objects]
        if len(set(names)) != len(names):
            raise ValueError(f"object names must be unique, got {names}")
        try:
            folder.mkdir(exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot write to {folder}: {reason(exc)}") from exc
        index = []
        for obj in objects:
            payload = _ply_bytes(obj)
            atomic_write(folder / f"{obj.name}.ply", lambda fh, b=payload: fh.write(b))
            index.append(
                {"name": obj.name, "model": obj.model, "material": obj.material,
                 "file": f"{obj.name}.ply"}
            )  # fmt: skip
        write_json(folder / layout.OBJECTS_FILE, {"objects": index})
        self._info["objects"] = [{**e, "file": f"{layout.OBJECTS_DIR}/{e['file']}"} for e in index]
        write_json(self._run_file, self._info)

    def finish(self, status: str, message: str = "", **fields: Any) -> None:
        """Record the final ``status`` ("finished", "cancelled" or "failed"), a message and any
        summary fields in ``run.json``."""
        final = layout.FINAL_STATUSES
        if status not in final:
            raise ValueError(f"status must be one of {', '.join(final)}, got {status!r}")
        self._merge(fields)
        self._info["status"] = status
        self._info["message"] = str(message)
        self._stamp_wall()
        write_json(self._run_file, self._info)
        self._finished = True

    def _merge(self, fields: Mapping[str, Any]) -> None:
        for key in ("format", "version", *_DESCRIBED):
            if key in fields:
                raise ValueError(f"run.json field {key!r} is set by the run folder's writer")
        if "status" in fields and fields["status"] not in layout.STATUSES:
            raise ValueError(f"status must be one of {', '.join(layout.STATUSES)}")
        for key, value in fields.items():
            old = self._info.get(key)
            if isinstance(old, dict) and isinstance(value, Mapping):
                self._info[key] = {**old, **value}
            else:
                self._info[key] = value

    def _stamp_wall(self) -> None:
        timings = self._info.setdefault("timings", {})
        if isinstance(timings, dict):
            timings["wall_s"] = _time.perf_counter() - self._t0

    def __enter__(self) -> FrameWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._finished:
            return
        if exc_type is None:
            self.finish("finished")
        elif issubclass(exc_type, KeyboardInterrupt):
            self.finish("cancelled", "interrupted")
        else:
            with contextlib.suppress(Exception):
                self.finish("failed", f"{exc_type.__name__}: {exc}")


def _package_version() -> str:
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("coffeesim")
    except PackageNotFoundError:
        return "unknown"
