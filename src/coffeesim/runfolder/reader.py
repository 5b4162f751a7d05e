"""The run folder's reader: :func:`open_cache` opens a run folder, :class:`RunCache` gives its
frames (:class:`Frame`), checkpoints, solids and what ``run.json`` says of the run (spacing,
fps, temperature span, fields), so exporters, the renderer and the window never need the
scene (the layout: :mod:`coffeesim.runfolder.layout`).
"""

from __future__ import annotations

import json
import math
import operator
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..geometry.solids import SceneObject
from .layout import (
    FORMAT_NAME,
    FORMAT_VERSION,
    FRAMES_DIR,
    OBJECTS_DIR,
    OBJECTS_FILE,
    REQUIRED_ARRAYS,
    RUN_FILE,
    SCALARS,
    SCENE_FILE,
    STATE_PREFIX,
    OutputError,
    count_contiguous,
    frame_filename,
    list_frames,
    reason,
)

__all__ = ["Frame", "RunCache", "open_cache", "read_info"]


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
        raise OutputError(f"cannot read frame {path}: {reason(exc)}") from exc
    missing = [k for k in (*REQUIRED_ARRAYS, *SCALARS) if k not in arrays]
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


def read_info(run_file: Path) -> dict[str, Any]:
    """The contents of ``run.json``; OutputError (one line, naming the file and the field) if it
    cannot be read, is not a coffeesim run's, is of a newer format or says something that
    makes no sense."""
    try:
        text = run_file.read_text(encoding="utf-8")
        info = json.loads(text)
    except (OSError, ValueError) as exc:
        raise OutputError(f"cannot read {run_file}: {reason(exc)}") from exc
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
    problem = _description_problem(info)
    if problem:
        raise OutputError(f"cannot read {run_file}: {problem}")
    return info


_OBJECT_KEYS = ("name", "model", "material", "file")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _description_problem(info: Mapping[str, Any]) -> str | None:
    """What is wrong with the fields of run.json that readers rely on, or None. Each may be
    missing (a run written before it was recorded); one that is there must make sense."""
    for key, unit in (("fps", "1/s"), ("particle_spacing", "m")):
        if key in info and not (_is_number(info[key]) and info[key] > 0):
            return f"{key} must be a positive number of {unit} (got {_shown(info[key])})"
    span = info.get("temperature_span")
    if span is not None and not (
        isinstance(span, list) and len(span) == 2 and all(map(_is_number, span))
        and span[0] <= span[1]
    ):  # fmt: skip
        return f"temperature_span must be null or [low, high] in °C (got {_shown(span)})"
    fields = info.get("fields", {})
    if not isinstance(fields, dict) or not all(
        isinstance(shape, list) and all(isinstance(d, int) and d >= 0 for d in shape)
        for shape in fields.values()
    ):
        return f"fields must map each array's name to its trailing shape (got {_shown(fields)})"
    objects = info.get("objects", [])
    if not isinstance(objects, list) or not all(
        isinstance(o, dict) and all(isinstance(o.get(k), str) for k in _OBJECT_KEYS)
        for o in objects
    ):
        return f"objects must be a list of {{{', '.join(_OBJECT_KEYS)}}} (got {_shown(objects)})"
    return None


def _shown(value: Any, limit: int = 60) -> str:
    """value's repr for an error line, cut short (a damaged list can be long)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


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
        self._scene = None  # parsed only for a run whose run.json predates a field read
        self._first_fields: Mapping[str, tuple[int, ...]] | None = None

    def refresh(self) -> dict[str, Any]:
        """Re-read ``run.json`` (status and counts of a running simulation) and return it."""
        self.info = read_info(self.path / RUN_FILE)
        return self.info

    @property
    def status(self) -> str:
        return str(self.info.get("status", ""))

    @property
    def fps(self) -> float:
        """Frames per simulated second [1/s]."""
        return float(self.info.get("fps", 0.0))

    @property
    def spacing(self) -> float:
        """The run's particle spacing [m]."""
        if "particle_spacing" in self.info:
            return float(self.info["particle_spacing"])
        return float(self._older_scene("particle_spacing").simulation.particle_spacing)

    @property
    def temperature_span(self) -> tuple[float, float] | None:
        """(lowest, highest) start temperature of the scene [°C], which bound every temperature
        of the run; None for a run without temperatures."""
        if "temperature_span" in self.info:
            span = self.info["temperature_span"]
            return None if span is None else (float(span[0]), float(span[1]))
        if "temperature" not in self.fields:
            return None
        temps = self._older_scene("temperature_span").temperatures()
        return min(temps), max(temps)

    @property
    def fields(self) -> Mapping[str, tuple[int, ...]]:
        """Every per-particle array of the frames: name -> trailing shape (``(3,)`` a vector
        per particle, ``()`` a number); empty while a run has written no frame yet."""
        if "fields" in self.info:
            return MappingProxyType({k: tuple(v) for k, v in self.info["fields"].items()})
        if self._first_fields is None and len(self):
            first = self[0]
            arrays = {**{k: getattr(first, k) for k in REQUIRED_ARRAYS}, **first.extra}
            self._first_fields = MappingProxyType({k: a.shape[1:] for k, a in arrays.items()})
        return self._first_fields or MappingProxyType({})

    def _older_scene(self, field_name: str):
        """The run's scene, for a run whose run.json does not say field_name (written before
        coffeesim recorded it)."""
        if self._scene is None:
            from ..scene import SceneError, loads_scene

            source = self.path / SCENE_FILE
            try:
                self._scene = loads_scene(self.scene_toml, source=str(source))
            except SceneError as exc:
                raise OutputError(
                    f"{self.path / RUN_FILE} has no {field_name} and its scene cannot say: {exc}"
                ) from None
        return self._scene

    def __len__(self) -> int:
        return count_contiguous(list_frames(self._frames_dir))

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
            raise OutputError(f"cannot read frame {path}: {reason(exc)}") from exc
        if not state:
            raise OutputError(f"frame {path} holds no checkpoint to resume from")
        return state

    def objects(self) -> list[SceneObject]:
        """The scene's solids the run stored (cup, machine, table, tank), as run.json lists
        them (or, for a run written before it did, objects/objects.json); [] for a run made
        before solids were stored. OutputError if the stored ones cannot be read."""
        folder = self.path / OBJECTS_DIR
        import trimesh

        try:
            if "objects" in self.info:
                entries = self.info["objects"]
            elif (folder / OBJECTS_FILE).is_file():
                entries = json.loads((folder / OBJECTS_FILE).read_text(encoding="utf-8"))
                entries = entries["objects"]
            else:
                return []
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
            raise OutputError(f"cannot read the objects in {folder}: {reason(exc)}") from exc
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
                raise OutputError(f"cannot read frame {path}: {reason(exc)}") from exc
        return out

    def __repr__(self) -> str:
        return f"RunCache({str(self.path)!r}, frames={len(self)}, status={self.status!r})"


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
    info = read_info(run_file)
    scene_file = p / SCENE_FILE
    try:
        scene_toml = scene_file.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise OutputError(f"cannot read {scene_file}: {reason(exc)}") from exc
    return RunCache(p, scene_toml, info)
