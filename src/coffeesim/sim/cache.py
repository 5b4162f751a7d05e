"""The frame cache: a run's folder on disk.

Layout of a run folder::

    run_dir/
      scene.toml          the resolved scene, exactly as given to the writer
      run.json            format, version, fps, frame count, particle count, timings, status,
                          message and any extra summary fields of the simulation
      frames/000000.npz   one file per frame, six-digit zero-padded index starting at 0
      objects/            the scene's solids as the run placed them, written once at the start:
                          objects.json (name, model, material and file of each) and one binary
                          PLY surface mesh per solid (cup.ply, machine.ply, table.ply, tank.ply),
                          in m, scene coordinates, y up

Every file is written atomically (a temporary file in the same folder, then ``os.replace``), so
a crash or Ctrl-C never leaves a half-written frame or ``run.json``. Frame files are plain ``.npz``
archives readable by ``np.load``, but written with a fixed zip timestamp and entry order so that
identical inputs give byte-identical files (determinism can be checked by comparing bytes).

Per frame: ``time`` (float64 scalar, s), ``index`` (int64 scalar), ``positions`` (n, 3) m,
``velocities`` (n, 3) m/s, ``densities`` (n,) kg/m^3, ``colors`` (n, 3) linear RGB, ``ids`` (n,)
stable particle ids, plus any extra named arrays (per-liquid fractions, temperature, ...).
Floating arrays are stored as float32; integer and boolean arrays keep their dtype. A frame
may also carry a checkpoint, the simulation's exact state (entries named ``state__<name>``,
stored with their own dtype, float64 included), from which ``--resume`` continues a run.

The writer is used by the simulation; everything else (exporters, renderer, GUI, CLI summary)
only reads, through :func:`open_cache`, so a run folder can be rendered and exported without the
scene's model files.
"""

from __future__ import annotations

import contextlib
import json
import math
import operator
import os
import re
import shutil
import time as _time
import uuid
import zipfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, BinaryIO

import numpy as np

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "REQUIRED_ARRAYS",
    "STATUSES",
    "Frame",
    "FrameWriter",
    "OutputError",
    "RunCache",
    "SceneObject",
    "frame_filename",
    "frame_range",
    "open_cache",
]

FORMAT_NAME = "coffeesim-run"
FORMAT_VERSION = 1

SCENE_FILE = "scene.toml"
RUN_FILE = "run.json"
FRAMES_DIR = "frames"
OBJECTS_DIR = "objects"
OBJECTS_FILE = "objects.json"
MATERIALS = ("ceramic", "glass", "metal", "plastic", "wood")
DERIVED = ("preview.mp4", "render.mp4", "export")
"""What coffeesim makes from a run inside its folder by default (the preview video, the
render, the exports): replaced runs lose these too, so none of them shows another run."""

STATUSES = ("running", "finished", "cancelled", "failed")
_FINAL_STATUSES = STATUSES[1:]

# name -> trailing shape (None: the particle count n)
REQUIRED_ARRAYS: Mapping[str, tuple[int, ...]] = MappingProxyType(
    {
        "positions": (3,),
        "velocities": (3,),
        "densities": (),
        "colors": (3,),
        "ids": (),
    }
)
_SCALARS = ("time", "index")
STATE_PREFIX = "state__"

_FRAME_RE = re.compile(r"^(\d{6,})\.npz$")
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
_ENTRY_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class OutputError(RuntimeError):
    """A run folder or one of its files cannot be written or read (one line, names the path)."""


def frame_filename(index: int) -> str:
    """File name of frame ``index`` inside ``frames/`` (``000042.npz``)."""
    return f"{index:06d}.npz"


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc) or type(exc).__name__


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


def _atomic_write(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Write ``path`` via a temporary file in the same folder and ``os.replace``.

    On any failure (including KeyboardInterrupt) the temporary file is removed and ``path`` is
    untouched. OSErrors become :class:`OutputError` naming ``path``; other exceptions propagate.
    """
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write {path}: {_reason(exc)}") from exc
        raise


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    text = json.dumps(data, indent=2, sort_keys=True, default=_json_default) + "\n"
    payload = text.encode("utf-8")
    _atomic_write(path, lambda fh: fh.write(payload))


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


def _list_frames(frames_dir: Path) -> set[int]:
    try:
        names = os.listdir(frames_dir)
    except FileNotFoundError:
        return set()
    except OSError as exc:
        raise OutputError(f"cannot read {frames_dir}: {_reason(exc)}") from exc
    found = set()
    for name in names:
        m = _FRAME_RE.match(name)
        if m:
            found.add(int(m.group(1)))
    return found


def _count_contiguous(indices: set[int]) -> int:
    n = 0
    while n in indices:
        n += 1
    return n


@dataclass(frozen=True, eq=False)
class SceneObject:
    """A solid of the scene as a run placed it: what the renderer draws and exports carry."""

    name: str  # "cup", "machine", "table", "tank": also its file name in objects/
    model: str  # the scene's model value ("espresso-cup", "models/tumbler.obj", "box", ...)
    material: str  # one of MATERIALS: how it looks
    vertices: np.ndarray  # m, (v, 3), scene coordinates (stored as float32: 0.1 µm at 1 m)
    faces: np.ndarray  # (f, 3) int64 triangle vertex indices

    def __post_init__(self) -> None:
        if not _ENTRY_NAME_RE.match(self.name):
            raise ValueError(f"object name {self.name!r} must be a Python identifier")
        if self.material not in MATERIALS:
            raise ValueError(f"object material must be one of {', '.join(MATERIALS)}")

    def to_trimesh(self):
        import trimesh

        return trimesh.Trimesh(self.vertices, self.faces, process=False)


def _ply_bytes(obj: SceneObject) -> bytes:
    import trimesh

    mesh = trimesh.Trimesh(obj.vertices, obj.faces, process=False)
    return trimesh.exchange.ply.export_ply(mesh, encoding="binary")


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


class FrameWriter:
    """Writes one run folder: ``scene.toml``, ``run.json`` and ``frames/NNNNNN.npz``.

    Checks the folder before writing anything (see ``__init__``), then writes ``scene.toml``
    and ``run.json`` with status ``"running"``. ``run.json`` is rewritten after every frame so
    its ``frame_count`` matches the frames on disk even after a crash.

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
        self._frames_dir = self.path / FRAMES_DIR
        self._run_file = self.path / RUN_FILE
        self._count = 0
        self._finished = False
        self._t0 = _time.perf_counter()

        self._check_writable()
        self._check_earlier_run(force)

        try:
            self._frames_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot write to {self.path}: {_reason(exc)}") from exc

        payload = scene_toml.encode("utf-8")
        _atomic_write(self.path / SCENE_FILE, lambda fh: fh.write(payload))

        self._info: dict[str, Any] = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "coffeesim_version": _package_version(),
            "status": "running",
            "message": "",
            "fps": fps,
            "frame_count": 0,
            "particle_count": 0,
            "last_frame_time": None,
            "timings": {"started_unix": _time.time(), "wall_s": 0.0},
        }
        _write_json(self._run_file, self._info)

    @classmethod
    def resume(cls, run_dir: str | Path) -> FrameWriter:
        """Reopen an earlier run to append frames after its last complete one.

        Frames past a gap and leftover temporary files are removed (a killed run can leave
        neither, but a folder edited by hand might); ``run.json`` goes back to "running".
        """
        self = cls.__new__(cls)
        self.path = Path(run_dir)
        self._frames_dir = self.path / FRAMES_DIR
        self._run_file = self.path / RUN_FILE
        self._finished = False
        self._t0 = _time.perf_counter()
        if not self._run_file.is_file() or not self._frames_dir.is_dir():
            raise OutputError(f"cannot resume {self.path}: it holds no coffeesim run")
        self._check_writable()
        self._info = _read_info(self._run_file)
        indices = _list_frames(self._frames_dir)
        self._count = _count_contiguous(indices)
        try:
            for index in indices - set(range(self._count)):
                (self._frames_dir / frame_filename(index)).unlink()
            for leftover in self._frames_dir.glob(".*.tmp"):
                leftover.unlink()
        except OSError as exc:
            raise OutputError(f"cannot resume {self.path}: {_reason(exc)}") from exc
        self._info["status"] = "running"
        self._info["message"] = ""
        self._info["frame_count"] = self._count
        _write_json(self._run_file, self._info)
        return self

    # -- checks ---------------------------------------------------------------------------
    def _check_writable(self) -> None:
        reason = unwritable_reason(self.path)
        if reason:
            raise OutputError(f"cannot write to {self.path}: {reason}")

    def _check_earlier_run(self, force: bool) -> None:
        if not self.path.is_dir():
            return
        n_frames = 0
        if self._frames_dir.is_dir():
            try:
                n_frames = sum(1 for p in self._frames_dir.iterdir() if p.suffix == ".npz")
            except OSError as exc:
                raise OutputError(f"cannot read {self._frames_dir}: {_reason(exc)}") from exc
        has_run = self._run_file.exists()
        if not (n_frames or has_run):
            return
        if not force:
            raise OutputError(
                f"{self.path} holds {n_frames} frame{'s' if n_frames != 1 else ''} of an earlier "
                "run; use --force to replace them (or choose another --out)"
            )
        try:
            for folder in (self._frames_dir, self.path / OBJECTS_DIR):
                if folder.is_dir():
                    shutil.rmtree(folder)
            for name in DERIVED:
                old = self.path / name
                if old.is_dir():
                    shutil.rmtree(old)
                elif old.exists():
                    old.unlink()
            if has_run:
                self._run_file.unlink()
        except OSError as exc:
            raise OutputError(
                f"cannot remove the earlier run in {self.path}: {_reason(exc)}"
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
        missing = [k for k in REQUIRED_ARRAYS if k not in arrays]
        if missing:
            raise ValueError(f"frame is missing required array(s): {', '.join(missing)}")

        data: dict[str, np.ndarray] = {}
        for name, value in arrays.items():
            if not isinstance(name, str) or not _ENTRY_NAME_RE.match(name):
                raise ValueError(f"frame array name {name!r} must be a Python identifier")
            if name in _SCALARS or name.startswith(STATE_PREFIX):
                raise ValueError(f"frame array name {name!r} is reserved")
            data[name] = _prepare_array(name, value)
        for name, value in (state or {}).items():
            if not isinstance(name, str) or not _ENTRY_NAME_RE.match(name):
                raise ValueError(f"state array name {name!r} must be a Python identifier")
            data[STATE_PREFIX + name] = _prepare_array(name, value, exact=True)

        n = data["positions"].shape[0] if data["positions"].ndim else -1
        for name, tail in REQUIRED_ARRAYS.items():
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
        _atomic_write(path, lambda fh: _write_npz(fh, data))
        self._count = index + 1

        self._info["frame_count"] = self._count
        self._info["particle_count"] = int(n)
        self._info["last_frame_time"] = time
        self._stamp_wall()
        _write_json(self._run_file, self._info)
        return index

    def update(self, **fields: Any) -> None:
        """Merge ``fields`` into ``run.json`` and rewrite it atomically.

        Dict values are merged one level deep into an existing dict (so ``timings={...}`` adds
        timings rather than replacing them); other values replace.
        """
        self._merge(fields)
        self._stamp_wall()
        _write_json(self._run_file, self._info)

    def write_objects(self, objects: list[SceneObject]) -> None:
        """Store the scene's solids in ``objects/`` (each file atomically, the index last)."""
        folder = self.path / OBJECTS_DIR
        names = [o.name for o in objects]
        if len(set(names)) != len(names):
            raise ValueError(f"object names must be unique, got {names}")
        try:
            folder.mkdir(exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot write to {folder}: {_reason(exc)}") from exc
        index = []
        for obj in objects:
            payload = _ply_bytes(obj)
            _atomic_write(folder / f"{obj.name}.ply", lambda fh, b=payload: fh.write(b))
            index.append(
                {"name": obj.name, "model": obj.model, "material": obj.material,
                 "file": f"{obj.name}.ply"}
            )  # fmt: skip
        _write_json(folder / OBJECTS_FILE, {"objects": index})

    def finish(self, status: str, message: str = "", **fields: Any) -> None:
        """Record the final ``status`` ("finished", "cancelled" or "failed"), a message and any
        summary fields in ``run.json``."""
        if status not in _FINAL_STATUSES:
            raise ValueError(f"status must be one of {', '.join(_FINAL_STATUSES)}, got {status!r}")
        self._merge(fields)
        self._info["status"] = status
        self._info["message"] = str(message)
        self._stamp_wall()
        _write_json(self._run_file, self._info)
        self._finished = True

    def _merge(self, fields: Mapping[str, Any]) -> None:
        for key in ("format", "version"):
            if key in fields:
                raise ValueError(f"run.json field {key!r} is set by the frame cache")
        if "status" in fields and fields["status"] not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}")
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


# ---------------------------------------------------------------------------------------------
# reading


@dataclass(frozen=True, eq=False)
class Frame:
    """One stored frame. Arrays are read-only; units SI."""

    index: int
    time: float  # s
    positions: np.ndarray  # m, (n, 3) float32
    velocities: np.ndarray  # m/s, (n, 3) float32
    densities: np.ndarray  # kg/m^3, (n,) float32
    colors: np.ndarray  # linear RGB, (n, 3) float32
    ids: np.ndarray  # (n,) integer stable particle ids
    extra: Mapping[str, np.ndarray] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def count(self) -> int:
        """Number of particles n."""
        return int(self.positions.shape[0])


def _read_frame(path: Path, index: int) -> Frame:
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    except FileNotFoundError as exc:
        raise OutputError(f"cannot read frame {path}: the file is gone") from exc
    except Exception as exc:
        raise OutputError(f"cannot read frame {path}: {_reason(exc)}") from exc
    missing = [k for k in (*REQUIRED_ARRAYS, *_SCALARS) if k not in arrays]
    if missing:
        raise OutputError(f"cannot read frame {path}: missing {', '.join(missing)}")
    stored = int(arrays.pop("index"))
    if stored != index:
        raise OutputError(f"cannot read frame {path}: it holds frame index {stored}, not {index}")
    t = float(arrays.pop("time"))
    arrays = {k: a for k, a in arrays.items() if not k.startswith(STATE_PREFIX)}
    for arr in arrays.values():
        arr.setflags(write=False)
    required = {k: arrays.pop(k) for k in REQUIRED_ARRAYS}
    return Frame(index=index, time=t, **required, extra=MappingProxyType(arrays))


def _read_info(run_file: Path) -> dict[str, Any]:
    try:
        text = run_file.read_text(encoding="utf-8")
        info = json.loads(text)
    except (OSError, ValueError) as exc:
        raise OutputError(f"cannot read {run_file}: {_reason(exc)}") from exc
    if not isinstance(info, dict):
        raise OutputError(f"cannot read {run_file}: expected a JSON object")
    fmt = info.get("format", FORMAT_NAME)
    if fmt != FORMAT_NAME:
        raise OutputError(f"{run_file} is not a coffeesim run file (format {fmt!r})")
    version = info.get("version")
    if not isinstance(version, int) or isinstance(version, bool):
        raise OutputError(f"cannot read {run_file}: no format version")
    if version > FORMAT_VERSION:
        raise OutputError(
            f"{run_file} has format version {version}, newer than this coffeesim reads "
            f"({FORMAT_VERSION}); update coffeesim"
        )
    return info


class RunCache:
    """Read access to a run folder (returned by :func:`open_cache`).

    ``len()`` and indexing re-scan ``frames/`` each call, so frames of a simulation still
    running appear as they are written. The frames are the contiguous sequence 0, 1, ... k-1
    of complete ``NNNNNN.npz`` files (temporary files are ignored), so ``cache[i].index == i``.
    """

    def __init__(self, path: Path, scene_toml: str, info: dict[str, Any]) -> None:
        self.path = path
        self.scene_toml = scene_toml
        self.info = info
        self._frames_dir = path / FRAMES_DIR

    def refresh(self) -> dict[str, Any]:
        """Re-read ``run.json`` (status and counts of a running simulation) and return it."""
        self.info = _read_info(self.path / RUN_FILE)
        return self.info

    @property
    def status(self) -> str:
        return str(self.info.get("status", ""))

    @property
    def fps(self) -> float:
        return float(self.info.get("fps", 0.0))

    def __len__(self) -> int:
        return _count_contiguous(_list_frames(self._frames_dir))

    def __getitem__(self, i: int) -> Frame:
        if isinstance(i, slice):
            raise TypeError("RunCache indices must be integers; iterate or use range() for slices")
        i = operator.index(i)
        n = len(self)
        j = i + n if i < 0 else i
        if not 0 <= j < n:
            raise IndexError(f"frame index {i} out of range: {self.path} holds {n} frames")
        return _read_frame(self._frames_dir / frame_filename(j), j)

    def __iter__(self) -> Iterator[Frame]:
        for j in range(len(self)):
            yield _read_frame(self._frames_dir / frame_filename(j), j)

    def state(self, i: int) -> dict[str, np.ndarray]:
        """The checkpoint stored with frame i (exact dtypes); OutputError if it has none."""
        j = i + len(self) if i < 0 else i
        path = self._frames_dir / frame_filename(j)
        try:
            with np.load(path, allow_pickle=False) as npz:
                state = {
                    name[len(STATE_PREFIX) :]: npz[name]
                    for name in npz.files
                    if name.startswith(STATE_PREFIX)
                }
        except Exception as exc:
            raise OutputError(f"cannot read frame {path}: {_reason(exc)}") from exc
        if not state:
            raise OutputError(f"frame {path} holds no checkpoint to resume from")
        return state

    def objects(self) -> list[SceneObject]:
        """The scene's solids the run stored (cup, machine, table, tank); [] for a run made
        before objects were stored. OutputError if the stored ones cannot be read."""
        folder = self.path / OBJECTS_DIR
        index_file = folder / OBJECTS_FILE
        if not index_file.is_file():
            return []
        import trimesh

        try:
            entries = json.loads(index_file.read_text(encoding="utf-8"))["objects"]
            out = []
            for e in entries:
                path = folder / Path(e["file"]).name  # never outside objects/
                mesh = trimesh.load(path, file_type="ply", process=False, force="mesh")
                out.append(
                    SceneObject(
                        str(e["name"]), str(e["model"]), str(e["material"]),
                        np.asarray(mesh.vertices, dtype=np.float64),
                        np.asarray(mesh.faces, dtype=np.int64),
                    )
                )  # fmt: skip
        except Exception as exc:  # trimesh's parsers raise many kinds on a damaged file
            raise OutputError(f"cannot read the objects in {folder}: {_reason(exc)}") from exc
        return out

    def times(self) -> np.ndarray:
        """Frame times [s], float64, one per frame (reads only the 'time' entry of each file)."""
        n = len(self)
        out = np.empty(n, dtype=np.float64)
        for j in range(n):
            path = self._frames_dir / frame_filename(j)
            try:
                with np.load(path, allow_pickle=False) as npz:
                    out[j] = float(npz["time"])
            except Exception as exc:
                raise OutputError(f"cannot read frame {path}: {_reason(exc)}") from exc
        return out

    def __repr__(self) -> str:
        return f"RunCache({str(self.path)!r}, frames={len(self)}, status={self.status!r})"


def frame_range(spec: str | None, count: int) -> range:
    """The frame indices a user's ``--frames`` text names in a run of ``count`` frames:
    ``"7"`` one frame, ``"10-50"`` both ends included, ``"10-"`` to the last, ``"-50"`` from the
    first; None or ``""`` all. ValueError with a one-line reason for anything else or for
    frames the run does not hold."""
    if spec is None or not spec.strip():
        if count == 0:
            raise ValueError("the run holds no frames yet")
        return range(count)
    text = spec.strip()
    m = re.fullmatch(r"(\d*)\s*-\s*(\d*)|(\d+)", text)
    if m is None or text == "-":
        raise ValueError(
            f"frames {spec!r}: expected N, A-B, A- or -B with frame numbers (e.g. 0-120)"
        )
    if m.group(3) is not None:
        first = last = int(m.group(3))
    else:
        first = int(m.group(1)) if m.group(1) else 0
        last = int(m.group(2)) if m.group(2) else count - 1
    if max(first, last) >= count:
        held = f"frames 0-{count - 1}" if count else "no frames yet"
        raise ValueError(f"frames {spec!r}: the run holds {held}")
    if first > last:
        raise ValueError(f"frames {spec!r}: the first frame is after the last")
    return range(first, last + 1)


def open_cache(path: str | Path) -> RunCache:
    """Open a run folder for reading. Raises :class:`OutputError` with a one-line reason if it
    does not exist, is not a coffeesim run, or its ``run.json``/``scene.toml`` cannot be read."""
    p = Path(path)
    if not p.exists():
        raise OutputError(f"no run folder at {p}")
    if not p.is_dir():
        raise OutputError(f"{p} is a file, not a run folder")
    run_file = p / RUN_FILE
    if not run_file.is_file():
        raise OutputError(f"{p} is not a coffeesim run: it has no {RUN_FILE}")
    if not (p / FRAMES_DIR).is_dir():
        raise OutputError(f"{p} is not a coffeesim run: it has no {FRAMES_DIR}/ folder")
    info = _read_info(run_file)
    scene_file = p / SCENE_FILE
    try:
        scene_toml = scene_file.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise OutputError(f"cannot read {scene_file}: {_reason(exc)}") from exc
    return RunCache(p, scene_toml, info)
