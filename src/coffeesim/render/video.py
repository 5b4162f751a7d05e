"""Render a run folder to a video (MP4, H.264 through imageio-ffmpeg's bundled ffmpeg), an
animated GIF, or PNG stills, for the whole run or a frame range. A partial run (still running,
cancelled, failed) renders the frames it has.

Every output file is written to a temporary name beside it and renamed when complete, so an
interrupted render never leaves a truncated video, nor replaces an earlier good one.
"""

from __future__ import annotations

import contextlib
import math
import os
import uuid
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..runfolder import OutputError, RunCache, open_cache
from ..runfolder.layout import SCENE_FILE
from ..scene import SceneError, loads_scene
from .cameras import COLOR_BY, FOCUS_SAMPLES, run_liquid_box
from .scene_view import CAMERAS, VIEWS, ScalarColors, SceneView

FORMATS = {".mp4": "mp4", ".gif": "gif", ".png": "png"}
ENGINES = ("vtk", "cycles")
"""The renderers: VTK through PyVista (the default, seconds a frame) and Blender's Cycles."""


class RenderError(ValueError):
    """A render that cannot be made as asked (one line, names the run or the option)."""


def output_format(output: str | Path) -> str:
    """'mp4', 'gif' or 'png' from the output path: a .png name or a folder means PNG stills."""
    p = Path(output)
    if p.suffix.lower() in FORMATS:
        return FORMATS[p.suffix.lower()]
    if p.suffix == "" or p.is_dir():
        return "png"
    raise RenderError(
        f"cannot render to {p}: the name must end in .mp4, .gif or .png, or be a folder for "
        "PNG stills"
    )


def render_run(
    run_dir: str | Path,
    output: str | Path,
    *,
    frames: range | None = None,
    size: tuple[int, int] = (1280, 720),
    camera: str = "three-quarter",
    view: str | None = None,
    fps: float | None = None,
    color_by: str = "liquid",
    temperature_range: tuple[float, float] | None = None,
    progress: Callable[[int, int], None] | None = None,
    engine: str = "vtk",
    samples: int | None = None,
    threads: int = 0,
) -> list[Path]:
    """Render frames of the run in run_dir to output and return the files written.

    output: ``*.mp4``, ``*.gif``, a folder for stills named ``frame_000000.png`` by frame
    index, or a ``NAME.png`` (one frame: that file; several: ``NAME_000000.png`` beside it).
    frames: indices to render (default all the run has); size: (width, height) pixels;
    camera: a CAMERAS preset; view: "particles" or "surface" (default: particles with VTK, the
    surface with Cycles); fps: playback rate (default the
    run's frame rate, so the video plays in real time); color_by: "liquid" (its own colour)
    or "temperature" (a colour map with a colour bar, over temperature_range (low, high) [°C],
    default the range the run's frames span);
    progress(done, total) is called after each frame;
    engine: "vtk" (the default: PyVista, fast) or "cycles" (Blender's path tracer through bpy,
    render.cycles: refracting glass, subsurface ceramic, a liquid absorbing by its colour),
    with samples per pixel (default cycles.DEFAULT_SAMPLES) and threads (0: every core).
    """
    fmt = output_format(output)
    if engine not in ENGINES:
        raise RenderError(f"engine must be one of {', '.join(ENGINES)} (got {engine!r})")
    if view is None:
        view = "surface" if engine == "cycles" else "particles"
    if engine == "cycles":
        from .cycles import BLENDER_INSTALL, bpy_available

        if color_by != "liquid":
            raise RenderError("--engine cycles shows the liquid's own colours: leave out --color")
        if samples is not None and not 1 <= int(samples) <= 65536:
            raise RenderError(f"samples must be between 1 and 65536 (got {samples})")
        if not 0 <= int(threads) <= 1024:
            raise RenderError(f"threads must be between 0 (every core) and 1024 (got {threads})")
        if not bpy_available():
            raise RenderError(
                "--engine cycles needs Blender as a Python module (bpy), which is not installed "
                f"here: {BLENDER_INSTALL}"
            )
    elif samples is not None or threads:
        raise RenderError("--samples and --threads are for --engine cycles (VTK takes neither)")
    if camera not in CAMERAS:
        raise RenderError(f"camera must be one of {', '.join(CAMERAS)} (got {camera!r})")
    if view not in VIEWS:
        raise RenderError(f"view must be one of {', '.join(VIEWS)} (got {view!r})")
    if color_by not in COLOR_BY:
        raise RenderError(f"color must be one of {', '.join(COLOR_BY)} (got {color_by!r})")
    width, height = (int(v) for v in size)
    if not (16 <= width <= 7680 and 16 <= height <= 4320):
        raise RenderError(f"size must be between 16x16 and 7680x4320 pixels (got {width}x{height})")
    if fmt == "mp4" and (width % 2 or height % 2):
        raise RenderError(f"an MP4's size must be even in both directions (got {width}x{height})")
    try:
        cache = open_cache(run_dir)
        spacing = cache.spacing
        objects = cache.objects()
    except OutputError as exc:
        raise RenderError(str(exc)) from None
    count = len(cache)
    if count == 0:
        raise RenderError(f"{cache.path} holds no frames yet: nothing to render")
    indices = range(count) if frames is None else frames
    if len(indices) == 0 or indices[0] < 0 or indices[-1] >= count:
        raise RenderError(
            f"frames {_describe(indices)} are not in the run: {cache.path} holds frames "
            f"0-{count - 1}"
        )
    rate = float(fps) if fps is not None else cache.fps
    if not rate > 0:
        raise RenderError(f"fps must be positive (got {fps!r})")

    limits = None
    if color_by == "temperature":
        limits = _temperature_limits(cache, temperature_range)
    out = Path(output)
    if engine == "cycles":
        from .cycles import DEFAULT_SAMPLES, cycles_images

        # The liquids' optical properties (scattering) are the scene's: Cycles reads them from
        # the run's own scene.toml, as the window does to show a replayed run.
        try:
            liquids = loads_scene(cache.scene_toml, source=str(cache.path / SCENE_FILE)).liquids()
        except SceneError as exc:
            raise RenderError(str(exc)) from None
        n = DEFAULT_SAMPLES if samples is None else int(samples)
        images = cycles_images(
            cache, objects, indices, (width, height), camera, spacing, n, liquids,
            threads=threads, view=view,
        )  # fmt: skip
        try:
            if fmt == "png":
                return _write_pngs(images, indices, out, progress)
            return [_write_animation(images, len(indices), out, fmt, rate, progress)]
        finally:
            images.close()
    view_ = SceneView(size=(width, height))
    try:
        view_.show_objects(objects, spacing)
        frame_whole_run(view_, cache)
        view_.set_camera(camera)
        solids = objects if view == "surface" else ()
        images = (_picture(view_, cache, i, view, spacing, solids, limits) for i in indices)
        if fmt == "png":
            return _write_pngs(images, indices, out, progress)
        return [_write_animation(images, len(indices), out, fmt, rate, progress)]
    finally:
        view_.close()


def frame_whole_run(view: SceneView, cache: RunCache) -> None:
    """Point the view's presets at where the liquid goes during the whole run (so a still and
    the video of the same run are framed alike), from FOCUS_SAMPLES frames spread over it."""
    view.frame_scene([run_liquid_box(cache)])


def _temperature_limits(cache: RunCache, given: tuple[float, float] | None) -> tuple[float, float]:
    """The colour bar's range [°C]: as given, or the span of the run's temperatures (from
    FOCUS_SAMPLES frames) widened to whole multiples of 5 °C, so a whole video shares one."""
    sample = np.unique(np.linspace(0, len(cache) - 1, FOCUS_SAMPLES).round().astype(int))
    temps = [cache[int(i)].extra.get("temperature") for i in sample]
    if any(t is None for t in temps):
        raise RenderError(
            f"{cache.path} has no temperatures to colour by: run it with [physics] heat = true "
            "(or give the liquids, pours or cup a temperature)"
        )
    if given is not None:
        lo, hi = (float(v) for v in given)
        if not lo < hi:
            raise RenderError(f"the temperature range must go from low to high (got {lo:g}-{hi:g})")
        return lo, hi
    pooled = np.concatenate([t for t in temps if len(t)] or [np.zeros(1)])
    return rounded_limits(float(pooled.min()), float(pooled.max()))


def rounded_limits(low: float, high: float) -> tuple[float, float]:
    """A colour bar's range [°C]: low and high widened to whole multiples of 5 °C."""
    lo = 5.0 * math.floor(low / 5.0)
    return lo, max(5.0 * math.ceil(high / 5.0), lo + 5.0)


def _picture(view: SceneView, cache: RunCache, i, mode, spacing, solids, limits=None):
    frame = cache[i]
    surface = None
    if mode == "surface":
        from ..export.surface import reconstruct_surface

        surface = reconstruct_surface(frame.positions, spacing, solids=solids)
    scalars = None
    if limits is not None:
        scalars = ScalarColors(frame.extra["temperature"], "Temperature [°C]", limits)
    view.show_frame(
        frame.positions, frame.colors, mode, time=frame.time, surface=surface, scalars=scalars
    )
    return view.image()


def _describe(indices: range) -> str:
    if len(indices) == 0:
        return "(none)"
    return f"{indices[0]}-{indices[-1]}"


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}.tmp{path.suffix}")


@contextlib.contextmanager
def _replacing(path: Path):
    """Yields a temporary name beside path; on success it becomes path, on any failure it is
    removed and path is untouched (an OSError becomes a RenderError naming path)."""
    tmp = _temporary(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        raise RenderError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def _write_animation(images, total, out: Path, fmt: str, fps: float, progress) -> Path:
    import imageio.v2 as imageio

    _make_parent(out)
    with _replacing(out) as tmp:
        if fmt == "mp4":
            writer = imageio.get_writer(
                tmp, format="FFMPEG", fps=fps, codec="libx264", pixelformat="yuv420p",
                quality=None, output_params=["-crf", "20", "-preset", "medium"],
                macro_block_size=1, ffmpeg_log_level="error",
            )  # fmt: skip
        else:
            # GIF frame durations are whole hundredths of a second; loop forever.
            writer = imageio.get_writer(tmp, format="GIF", mode="I", duration=1.0 / fps, loop=0)
        with writer:
            for done, img in enumerate(images, 1):
                writer.append_data(img)
                if progress is not None:
                    progress(done, total)
    return out


def _write_pngs(images, indices: range, out: Path, progress) -> list[Path]:
    import imageio.v2 as imageio

    named = out.suffix.lower() == ".png"
    folder = out.parent if named else out
    _make_parent(folder / "x")
    written = []
    for done, (i, img) in enumerate(zip(indices, images, strict=True), 1):
        if named:
            path = out if len(indices) == 1 else folder / f"{out.stem}_{i:06d}.png"
        else:
            path = folder / f"frame_{i:06d}.png"
        with _replacing(path) as tmp:
            imageio.imwrite(tmp, img, format="PNG")
        written.append(path)
        if progress is not None:
            progress(done, len(indices))
    return written


def _make_parent(path: Path) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RenderError(f"cannot write to {path.parent}: {exc.strerror or exc}") from None
