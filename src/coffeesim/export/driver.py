"""Export a run folder's frames: :func:`export_run`, used by ``coffeesim export`` and the GUI.

Layout of an export folder (default ``RUN_DIR/export``)::

    export.json                 what was exported: source run, frames, formats, units, files
    ply/frame_000000.ply        --format ply: particles, binary PLY point cloud per frame
    vtk/frame_000000.vtp        --format vtk: particles, VTK PolyData per frame ...
    vtk/particles.pvd           ... and the time series ParaView opens as an animation
    obj/frame_000000.obj        --format obj: liquid surface mesh per frame, OBJ
    usd/run.usdc                --format usd: the whole run as one USD stage (export/usd.py)
    surface-ply/frame_000000.ply  --format surface-ply: liquid surface mesh per frame, PLY
    objects/objects.json        the scene's solids (cup, machine, table, tank): name, model,
    objects/cup.ply, cup.obj    material, files; one mesh each, PLY (ply, vtk, surface-ply)
                                and/or OBJ (obj)

The number in a file name is the frame's index in the run (six digits, as in the run's
``frames/``), so a partial export (``frames=``) keeps the run's numbering. Units m, m/s, kg/m³,
s; y up; the table top at y = 0.

The whole export is written into a hidden staging folder inside the output folder and moved into
place at the end, so a failed, cancelled or interrupted export leaves nothing behind, and an
earlier export replaced with ``force=True`` stays intact until the new one is complete.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import time
import uuid
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..runfolder import OutputError, RunCache, open_cache, unwritable_reason
from ..runfolder.atomic import undone_on_failure

EXPORT_FORMAT = "coffeesim-export"
EXPORT_VERSION = 1
EXPORT_FILE = "export.json"
OBJECTS_DIR = "objects"
OBJECTS_FILE = "objects.json"
PVD_FILE = "particles.pvd"

#: format name -> (file extension, what it holds)
FORMATS: Mapping[str, tuple[str, str]] = MappingProxyType(
    {
        "ply": ("ply", "particles: binary PLY point cloud per frame"),
        "vtk": ("vtp", "particles: VTK PolyData per frame + particles.pvd time series"),
        "obj": ("obj", "liquid surface: OBJ mesh per frame"),
        "surface-ply": ("ply", "liquid surface: binary PLY mesh per frame"),
        "usd": ("usdc", "one USD stage: surface, particles, objects, materials, cameras"),
    }
)
_ALIASES = {"surface-obj": "obj", "vtp": "vtk"}
_SURFACE_FORMATS = ("obj", "surface-ply", "usd")
_OBJECT_EXT = {"ply": "ply", "vtk": "ply", "obj": "obj", "surface-ply": "ply", "usd": "ply"}
USD_INSTALL = 'pip install "coffeesim[usd]" (Pixar\'s usd-core)'


def _usd_available() -> bool:
    try:
        import pxr.Usd  # noqa: F401
    except ImportError:
        return False
    return True


_UNITS = {"length": "m", "time": "s", "velocity": "m/s", "density": "kg/m^3", "up": "+y"}


class ExportError(ValueError):
    """Bad input for an export (run folder, frames, formats, output folder): one line."""


class ExportCancelled(Exception):
    """The export was cancelled through ``cancel``; nothing of it was left on disk."""


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_run` wrote."""

    out_dir: Path
    formats: tuple[str, ...]
    frames: range  # run frame indices exported
    files: Mapping[str, tuple[Path, ...]]  # format -> its frame files (and the .pvd for vtk)
    objects: tuple[Path, ...]  # the object mesh files and objects/objects.json
    seconds: Mapping[str, float] = field(default_factory=dict)  # wall s by stage, all frames

    def seconds_per_frame(self) -> dict[str, float]:
        n = max(len(self.frames), 1)
        return {k: v / n for k, v in self.seconds.items()}


def frame_file(index: int, ext: str) -> str:
    """Name of frame ``index``'s file in a format folder (``frame_000042.ply``)."""
    return f"frame_{index:06d}.{ext}"


def parse_formats(values: Iterable[str]) -> tuple[str, ...]:
    """Format names from ``--format`` values (repeatable, comma-separated), deduplicated in the
    order given; ExportError for an unknown or missing one."""
    out: list[str] = []
    for value in values:
        for part in str(value).split(","):
            name = part.strip().lower()
            if not name:
                continue
            name = _ALIASES.get(name, name)
            if name not in FORMATS:
                raise ExportError(
                    f"unknown export format {part.strip()!r}; choose from {', '.join(FORMATS)}"
                )
            if name not in out:
                out.append(name)
    if not out:
        raise ExportError(f"no export format given; choose from {', '.join(FORMATS)}")
    return tuple(out)


def check_frames(spec: range | None, count: int, where: str = "--frames") -> range:
    """The frames to export out of ``count``: ``spec``, or all for None (the command line reads
    ``--frames`` text into a range). ExportError (naming ``where``) if it is not contiguous,
    is empty or reaches past the run's last frame."""
    if spec is None:
        return range(count)
    if spec.step != 1:
        raise ExportError(f"{where}: frames must be a contiguous range (step 1)")
    if len(spec) == 0:
        raise ExportError(f"{where}: no frames selected")
    if spec.start < 0 or spec[-1] > count - 1:
        raise ExportError(
            f"{where}: frames {spec.start}-{spec[-1]} are outside the run's frames 0-{count - 1}"
        )
    return spec


# ---------------------------------------------------------------------------------------------


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc) or type(exc).__name__


def _read_manifest(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("format") != EXPORT_FORMAT:
        return None
    return data


def _targets(formats: tuple[str, ...]) -> list[str]:
    """The entries an export of ``formats`` puts in its folder (export.json last)."""
    return [*formats, OBJECTS_DIR, EXPORT_FILE]


def _check_out_dir(out: Path, formats: tuple[str, ...], force: bool) -> list[str]:
    """Refuse an output folder that cannot take this export; return the entries of an earlier
    export there that ``force`` allows replacing (its format folders and objects/; its
    export.json is always replaced)."""
    reason = unwritable_reason(out)
    if reason:
        raise ExportError(f"cannot write to {out}: {reason}")
    if not out.is_dir():
        return []
    manifest_path = out / EXPORT_FILE
    earlier: list[str] = []
    if manifest_path.exists():
        manifest = _read_manifest(manifest_path)
        if manifest is None:
            raise ExportError(
                f"{manifest_path} exists and is not a coffeesim export; choose another --out"
            )
        if not force:
            done = ", ".join(manifest.get("formats", {})) or "nothing"
            raise ExportError(
                f"{out} already holds an export ({done}); use --force to replace it "
                "(or choose another --out)"
            )
        earlier = [
            str(name)
            for name in (*manifest.get("formats", {}), OBJECTS_DIR)
            if name in FORMATS or name == OBJECTS_DIR
        ]
    for name in _targets(formats):
        if name == EXPORT_FILE or name in earlier:
            continue
        if (out / name).exists() or (out / name).is_symlink():
            raise ExportError(
                f"{out / name} exists and is not part of a coffeesim export; choose another --out"
            )
    return earlier


def _surface_inputs(cache: RunCache) -> float:
    """The run's particle spacing in m (from its run.json) for surface reconstruction."""
    try:
        return cache.spacing
    except OutputError as exc:
        raise ExportError(f"cannot reconstruct surfaces: {exc}") from None


def _surface_mesh(frame, spacing: float, solids, reconstruct) -> tuple[np.ndarray, ...]:
    """(vertices m, faces, vertex normals) of the liquid surface of ``frame``."""
    if frame.count == 0:
        empty = np.zeros((0, 3))
        return empty, np.zeros((0, 3), dtype=np.int64), empty
    mesh = reconstruct(frame.positions, spacing, solids=solids)
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if not len(faces):
        return vertices, faces, np.tile([0.0, 1.0, 0.0], (len(vertices), 1))
    return vertices, faces, vertex_normals(vertices, faces)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit per-vertex normals (area-weighted face normals, as trimesh computes them). A vertex
    whose triangles all have zero area (or that no triangle uses) takes the mean normal of the
    vertices it shares a triangle with, or +y if that is zero too: never a zero normal, which
    importers would turn into NaN shading."""
    import trimesh

    normals = np.array(
        trimesh.Trimesh(vertices, faces, process=False).vertex_normals, dtype=np.float64
    )
    length = np.linalg.norm(normals, axis=1)
    bad = length < 0.5
    if bad.any():
        around = np.zeros_like(normals)
        corner_sum = normals[faces].sum(axis=1)
        for k in range(3):
            np.add.at(around, faces[:, k], corner_sum)
        around_len = np.linalg.norm(around, axis=1)
        fix = bad & (around_len > 1e-12)
        normals[fix] = around[fix] / around_len[fix, None]
        normals[bad & ~fix] = (0.0, 1.0, 0.0)
    return normals


def nearest_mean(points: np.ndarray, particles: np.ndarray, values: np.ndarray, k: int = 4):
    """Per point (m, (v, 3)), the mean of its k nearest particles' values ((n, c) float32): a
    colour or a temperature shades smoothly over a mix instead of taking one particle's."""
    from scipy.spatial import cKDTree

    k = min(k, len(particles))
    _, idx = cKDTree(np.asarray(particles, dtype=np.float64)).query(points, k=k)
    idx = np.asarray(idx).reshape(len(points), k)
    return np.asarray(values, dtype=np.float32)[idx].mean(axis=1)


def _write_objects(folder: Path, objects, exts: list[str]) -> list[Path]:
    from .obj import mesh_obj_bytes
    from .ply import mesh_ply_bytes

    folder.mkdir()
    written = []
    index = []
    for obj in objects:
        files = []
        for ext in exts:
            name = f"{obj.name}.{ext}"
            comment = (f"coffeesim scene object {obj.name}: {obj.model} ({obj.material})",)
            if ext == "obj":
                payload = mesh_obj_bytes(obj.vertices, obj.faces, name=obj.name, comments=comment)
            else:
                payload = mesh_ply_bytes(obj.vertices, obj.faces, comments=comment)
            (folder / name).write_bytes(payload)
            written.append(folder / name)
            files.append(name)
        index.append(
            {
                "name": obj.name,
                "model": obj.model,
                "material": obj.material,
                "files": files,
                "vertices": len(obj.vertices),
                "faces": len(obj.faces),
            }
        )
    (folder / OBJECTS_FILE).write_text(
        json.dumps({"units": _UNITS, "objects": index}, indent=2) + "\n", encoding="utf-8"
    )
    written.append(folder / OBJECTS_FILE)
    return written


def _package_version() -> str:
    try:
        from importlib.metadata import version

        return version("coffeesim")
    except Exception:
        return "unknown"


def export_run(
    run_dir: str | Path,
    out_dir: str | Path | None,
    formats: Iterable[str],
    frames: range | None = None,
    progress: Callable[[int, int], None] | None = None,
    force: bool = False,
    cancel: Callable[[], bool] | None = None,
) -> ExportResult:
    """Export the frames of the run in ``run_dir`` to ``out_dir`` (None: ``run_dir/export``).

    ``formats``: names from :data:`FORMATS` (``ply``, ``vtk``, ``obj``, ``surface-ply``);
    ``frames``: None for every frame the run has now (a running, cancelled or failed run
    exports the frames it has), or a contiguous range of them (see :func:`check_frames`);
    ``progress(done, total)`` is called after each frame; ``cancel()`` returning true stops the
    export (:class:`ExportCancelled`). An output folder that already holds an export is refused
    unless ``force`` (the earlier export is replaced once the new one is complete).

    Raises :class:`ExportError` (one line) for bad input, found before anything is written, and
    :class:`OutputError` if writing fails part-way; in both cases, and on cancel or Ctrl-C,
    nothing of this export is left on disk.
    """
    names = parse_formats(formats)
    if "usd" in names and not _usd_available():
        raise ExportError(f"--format usd needs Pixar's USD library: {USD_INSTALL}")
    try:
        cache = open_cache(run_dir)
        count = len(cache)
    except OutputError as exc:
        raise ExportError(str(exc)) from None
    if count == 0:
        raise ExportError(f"{cache.path} holds no frames yet; nothing to export")
    selected = check_frames(frames, count)
    out = Path(out_dir) if out_dir is not None else cache.path / "export"
    earlier = _check_out_dir(out, names, force)

    reconstruct = None
    spacing = 0.0
    surface_solids: tuple = ()
    try:
        objects = cache.objects()
    except OutputError as exc:
        raise ExportError(str(exc)) from None
    if any(n in _SURFACE_FORMATS for n in names):
        from .surface import reconstruct_surface

        reconstruct = reconstruct_surface
        spacing = _surface_inputs(cache)
        surface_solids = tuple(objects)

    created = []  # folders made for this export, removed again if it fails
    probe = out
    while not probe.exists():
        created.append(probe)
        probe = probe.parent
    staging = out / f".coffeesim-export-{uuid.uuid4().hex[:12]}.tmp"
    try:
        out.mkdir(parents=True, exist_ok=True)
        staging.mkdir()
    except OSError as exc:
        for folder in created:
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise ExportError(f"cannot write to {out}: {_reason(exc)}") from None

    def remove_staging() -> None:
        shutil.rmtree(staging, ignore_errors=True)
        for folder in created:
            with contextlib.suppress(OSError):
                folder.rmdir()

    with undone_on_failure(f"the export to {out}", remove_staging):
        result = _export_into(
            cache, staging, out, names, selected, objects, reconstruct, spacing, surface_solids,
            progress, cancel,
        )  # fmt: skip
        _commit(staging, out, names, earlier)
    return result


def _export_into(
    cache, staging, out, names, selected, objects, reconstruct, spacing, solids, progress, cancel
) -> ExportResult:
    from .obj import mesh_obj_bytes
    from .ply import mesh_ply_bytes, points_ply_bytes
    from .vtk import pvd_text, vtp_bytes

    seconds = dict.fromkeys(("read", *(["surface"] if reconstruct else []), *names), 0.0)
    files: dict[str, list[Path]] = {n: [] for n in names}
    for n in names:
        (staging / n).mkdir()
    obj_exts = sorted({_OBJECT_EXT[n] for n in names})
    object_files = _write_objects(staging / OBJECTS_DIR, objects, obj_exts) if objects else []

    pvd_entries: list[tuple[float, str]] = []
    times: list[float] = []
    total = len(selected)
    stage = None
    if "usd" in names:
        t0 = time.perf_counter()
        stage = _open_stage(cache, staging / "usd" / STAGE_NAME, selected, spacing, objects)
        seconds["usd"] += time.perf_counter() - t0
    if progress is not None:
        progress(0, total)
    for done, index in enumerate(selected, start=1):
        if cancel is not None and cancel():
            raise ExportCancelled(f"export to {out} cancelled; nothing was written")
        t0 = time.perf_counter()
        frame = cache[index]
        seconds["read"] += time.perf_counter() - t0
        times.append(frame.time)
        surface = None
        if reconstruct is not None:
            t0 = time.perf_counter()
            surface = _surface_mesh(frame, spacing, solids, reconstruct)
            seconds["surface"] += time.perf_counter() - t0
        stamp = (f"frame {index}, time {frame.time!r} s",)
        for n in names:
            t0 = time.perf_counter()
            if n == "usd":
                stage.write_frame(frame, surface)
                seconds[n] += time.perf_counter() - t0
                continue
            path = staging / n / frame_file(index, FORMATS[n][0])
            if n == "ply":
                path.write_bytes(points_ply_bytes(frame))
            elif n == "vtk":
                path.write_bytes(vtp_bytes(frame))
                pvd_entries.append((frame.time, path.name))
            elif n == "obj":
                v, f, nrm = surface
                path.write_bytes(mesh_obj_bytes(v, f, nrm, name="liquid", comments=stamp))
            else:  # surface-ply
                v, f, nrm = surface
                path.write_bytes(mesh_ply_bytes(v, f, nrm, comments=("liquid surface", *stamp)))
            files[n].append(out / n / path.name)
            seconds[n] += time.perf_counter() - t0
        if progress is not None:
            progress(done, total)

    if stage is not None:
        t0 = time.perf_counter()
        stage.close()
        seconds["usd"] += time.perf_counter() - t0
        files["usd"].append(out / "usd" / STAGE_NAME)
    if "vtk" in names:
        (staging / "vtk" / PVD_FILE).write_text(pvd_text(pvd_entries), encoding="utf-8")
        files["vtk"].append(out / "vtk" / PVD_FILE)

    manifest = {
        "format": EXPORT_FORMAT,
        "version": EXPORT_VERSION,
        "coffeesim_version": _package_version(),
        "source": str(cache.path.resolve()),
        "source_status": cache.status,
        "source_frame_count": len(cache),
        "fps": cache.fps,
        "frames": {
            "first": selected.start,
            "last": selected[-1],
            "count": total,
            "first_time": times[0],
            "last_time": times[-1],
        },
        "units": _UNITS,
        "formats": {
            n: {
                "folder": n,
                **(
                    {"stage": STAGE_NAME}
                    if n == "usd"
                    else {"pattern": f"frame_%06d.{FORMATS[n][0]}"}
                ),
                "what": FORMATS[n][1],
                **({"series": PVD_FILE} if n == "vtk" else {}),
                **({"particle_spacing": spacing} if n in _SURFACE_FORMATS else {}),
            }
            for n in names
        },
        "objects": [f"{OBJECTS_DIR}/{p.name}" for p in object_files],
        "seconds": seconds,
    }
    (staging / EXPORT_FILE).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    return ExportResult(
        out_dir=out,
        formats=names,
        frames=selected,
        files=MappingProxyType({n: tuple(p) for n, p in files.items()}),
        objects=tuple(out / OBJECTS_DIR / p.name for p in object_files),
        seconds=MappingProxyType(seconds),
    )


STAGE_NAME = "run.usdc"


def _open_stage(cache, path: Path, selected: range, spacing: float, objects):
    """The USD stage writer for this export, its objects and cameras written: the cameras
    frame the cup, the tank and where the liquid goes during the whole run, as coffeesim
    render's do."""
    from ..render.cameras import run_framing
    from .usd import UsdStageWriter

    info = {"source": cache.path.resolve(), "fps": cache.fps, "particle_spacing_m": spacing}
    stage = UsdStageWriter(path, cache.fps, selected, spacing, info)
    stage.write_objects(objects)
    stage.write_cameras(*run_framing(objects, cache))
    return stage


def _commit(staging: Path, out: Path, names: tuple[str, ...], earlier: list[str]) -> None:
    """Move the staged export into ``out``: the earlier export's entries go first, then the new
    folders, ``export.json`` last (its presence marks a complete export)."""
    with contextlib.suppress(FileNotFoundError):
        (out / EXPORT_FILE).unlink()
    for name in earlier:
        target = out / name
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        elif target.exists() or target.is_symlink():
            target.unlink()
    for name in (*names, OBJECTS_DIR):
        if (staging / name).exists():
            os.replace(staging / name, out / name)
    os.replace(staging / EXPORT_FILE, out / EXPORT_FILE)
    staging.rmdir()
