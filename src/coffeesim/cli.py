"""The command line: ``coffeesim run``, ``render``, ``export``, ``presets``, ``schema``, ``gui``.

Exit codes: 0 done, 2 bad input (scene, output folder, a scene too large for this machine),
3 the simulation blew up (frames kept), 4 frames could no longer be written, e.g. a full disk
(the complete frames are kept), 130 interrupted by Ctrl-C (frames kept).
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import sys
from pathlib import Path

EXIT_BAD_INPUT = 2
EXIT_BLOW_UP = 3
EXIT_OUTPUT_FAILED = 4
EXIT_INTERRUPTED = 130


def _error(message: str) -> None:
    print(f"coffeesim: error: {message}", file=sys.stderr)


def cmd_run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .runfolder import OutputError
    from .scene import SceneError, default_scene, load_scene
    from .scene.model import is_contained_path
    from .sim.simulation import BlowUpError, Simulation, SimulationError, unsafe_output_message

    if args.resume and (args.scene or args.out or args.force):
        _error("--resume takes the run folder alone: give no scene file, --out or --force")
        return EXIT_BAD_INPUT
    if args.resume:
        args.scene = str(Path(args.resume) / "scene.toml")
        args.out = args.resume
    try:
        scene = load_scene(args.scene) if args.scene else default_scene()
    except SceneError as exc:
        _error(str(exc))
        return EXIT_BAD_INPUT
    try:
        # Model files in a scene are found relative to the scene file.
        sim = Simulation(scene, base_dir=Path(args.scene).parent if args.scene else None)
    except SimulationError as exc:
        _error(f"{args.scene or 'default scene'}: {exc}")
        return EXIT_BAD_INPUT
    if not args.out and not is_contained_path(scene.output.dir):
        _error(f"{args.scene or 'default scene'}: {unsafe_output_message(scene.output.dir)}")
        return EXIT_BAD_INPUT
    out = Path(args.out) if args.out else Path(scene.output.dir)
    source = (
        f"resuming {args.resume}" if args.resume else args.scene or "the built-in default scene"
    )
    print(
        f"coffeesim: {source}: {scene.simulation.solver}, {len(sim.state):,} particles "
        f"(+{len(sim.boundary):,} wall), {scene.simulation.duration:g} s at "
        f"{scene.simulation.fps} fps -> {out}"
    )

    print(f"coffeesim: estimate: {sim.estimate().describe()}")
    for warning in sim.warnings:
        print(f"coffeesim: warning: {warning}", file=sys.stderr)

    interrupted = []

    def on_sigint(signum, frame):
        if interrupted:  # a second Ctrl-C stops at once
            raise KeyboardInterrupt
        interrupted.append(True)

    bar = tqdm(
        total=scene.simulation.duration,
        unit="s",
        unit_scale=False,
        bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s simulated [{elapsed}<{remaining}{postfix}]",
        disable=args.quiet,
        file=sys.stderr,
    )

    def progress(p):
        bar.n = min(p.time, p.duration)
        bar.set_postfix_str(
            f"frame {p.frame}/{p.frames - 1}, {p.steps_per_second:.1f} steps/s, "
            f"{p.particles:,} particles",
            refresh=False,
        )
        bar.refresh()

    previous = signal.signal(signal.SIGINT, on_sigint)
    code = 0
    try:
        summary = sim.run(
            out,
            force=args.force,
            progress=progress,
            cancel=lambda: bool(interrupted),
            resume=bool(args.resume),
        )
    except OutputError as exc:
        bar.close()
        if not sim.summary.frames:  # the folder was refused before simulating
            _error(str(exc))
            return EXIT_BAD_INPUT
        _error(f"{exc}; the run stopped, its {sim.summary.frames} complete frames are kept")
        return EXIT_OUTPUT_FAILED
    except BlowUpError as exc:
        bar.close()
        _error(f"{exc} (the {sim.summary.frames} frames written so far are kept in {out})")
        return EXIT_BLOW_UP
    except KeyboardInterrupt:
        bar.close()
        print(f"coffeesim: interrupted; {sim.summary.frames} frames kept in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        signal.signal(signal.SIGINT, previous)
    bar.close()
    if summary.status == "cancelled":
        print(f"coffeesim: stopped by Ctrl-C; {summary.frames} frames kept in {out}")
        code = EXIT_INTERRUPTED
    _print_summary(summary, out)
    if not args.no_preview and summary.frames >= 2 and code == 0:
        code = _preview(out, args.quiet)
    return code


PREVIEW_SIZE = (640, 360)
"""Pixels of the preview video ``coffeesim run`` ends with: small, so it costs seconds."""


def _preview(out: Path, quiet: bool) -> int:
    """Render DIR/preview.mp4 after a run; a failure here is a warning, the frames stand."""
    from .render import RenderError

    try:
        (path,) = _render(
            out, out / "preview.mp4", None, PREVIEW_SIZE, "three-quarter", "particles", None,
            quiet, desc="preview",
        )  # fmt: skip
    except RenderError as exc:
        print(f"coffeesim: warning: no preview video: {exc}", file=sys.stderr)
        return 0
    except KeyboardInterrupt:
        print("coffeesim: preview interrupted; the frames are kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"preview       {path} (coffeesim render {out} for more)")
    return 0


def _print_summary(s, out: Path) -> None:
    by_use = sorted(s.time_step_limits.items(), key=lambda kv: -kv[1])
    limits = ", ".join(f"{k} {v}" for k, v in by_use)
    lines = [
        f"status        {s.status}{': ' + s.message if s.message else ''}",
        f"particles     {s.particles:,} liquid, {s.boundary_particles:,} wall",
        f"frames        {s.frames} in {out / 'frames'}",
        f"steps         {s.steps} (mean dt {s.mean_time_step * 1e3:.3f} ms; limits: {limits})",
        f"wall time     {s.wall_time:.1f} s (first step {s.first_step_time:.1f} s, incl. compile)",
        f"speed         {s.particle_steps_per_second:,.0f} particle-steps/s, "
        f"{s.simulated_time / s.wall_time if s.wall_time else 0:.3f} simulated s per wall s",
        f"density error mean {s.mean_density_error * 100:.3f} %, "
        f"max {s.max_density_error * 100:.3f} %",
    ]
    if s.mean_pressure_iterations:
        lines.append(
            f"iterations    pressure {s.mean_pressure_iterations:.1f}, "
            f"divergence {s.mean_divergence_iterations:.1f} per step"
        )
    if s.emitted:
        held = f" ({s.pour_skipped} held back: liquid at the nozzle)" if s.pour_skipped else ""
        lines.append(
            f"poured        {s.emitted:,} particles, {s.emitted_volume * 1e6:.2f} ml{held}"
        )
    lines.append(
        f"escaped       {s.escaped} particles; inside a solid at the end {s.inside_solid}; "
        f"safety-net corrections {s.wall_hits}"
    )
    print("\n".join(lines))


def cmd_presets(args: argparse.Namespace) -> int:
    from .geometry.cups import CUP_NAMES, builtin_cup
    from .geometry.machines import MACHINE_NAMES, builtin_machine
    from .scene import LIQUID_PRESETS, ROASTS

    print(f"{'liquid':14} {'density':>10} {'viscosity':>11} {'surf. tension':>13}  colour")
    print(f"{'':14} {'kg/m^3':>10} {'mPa s':>11} {'mN/m':>13}")
    for name, p in LIQUID_PRESETS.items():
        rgb = ", ".join(f"{c:.3f}" for c in p.color)
        kind = "  (follows the roast)" if p.coffee else ""
        print(
            f"{name:14} {p.density:10.1f} {p.viscosity * 1e3:11.3f} "
            f"{p.surface_tension * 1e3:13.1f}  ({rgb}){kind}"
        )
    print("\nroast          colour (linear RGB)")
    for name, color in ROASTS.items():
        print(f"{name:14} ({', '.join(f'{c:.3f}' for c in color)})")
    print(f"\n{'cup':14} {'capacity':>10}  description")
    print(f"{'':14} {'ml':>10}")
    for name in CUP_NAMES:
        cup = builtin_cup(name)
        print(f"{name:14} {cup.capacity_ml:10.0f}  {cup.description}")
    print(f"\n{'machine':14} {'spouts':>10}  description")
    for name in MACHINE_NAMES:
        m = builtin_machine(name)
        print(f"{name:14} {len(m.nozzles):10d}  {m.description}")
    print(f"{'none':14} {0:10d}  no machine (give each [[pour]] a position)")
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    from .scene import scene_json_schema

    print(json.dumps(scene_json_schema(), indent=2))
    return 0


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


def _export_frames(run_dir: str, spec: str | None) -> range | None:
    """The frames ``--frames`` names in the run (None: all of them, and a run with none is
    export_run's to refuse); OutputError if the run cannot be opened, ValueError naming
    ``--frames`` if the text is wrong."""
    from .runfolder import open_cache

    if spec is None:
        return None
    count = len(open_cache(run_dir))
    if count == 0:
        return None
    try:
        return frame_range(spec, count)
    except ValueError as exc:
        raise ValueError(f"--frames: {exc}") from None


def cmd_export(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .export import FORMATS, ExportError, export_run
    from .runfolder import OutputError

    try:
        frames = _export_frames(args.run_dir, args.frames)
    except (OutputError, ValueError) as exc:
        _error(str(exc))
        return EXIT_BAD_INPUT
    bars = []

    def progress(done: int, total: int) -> None:
        if not bars:
            bars.append(
                tqdm(total=total, unit="frame", desc="export", disable=args.quiet, file=sys.stderr)
            )
        bars[0].update(done - bars[0].n)

    try:
        result = export_run(
            args.run_dir,
            args.out,
            args.format or [],
            frames=frames,
            progress=progress,
            force=args.force,
        )
    except ExportError as exc:
        _error(str(exc))
        return EXIT_BAD_INPUT
    except OutputError as exc:
        _error(f"{exc}; nothing of this export was kept")
        return EXIT_OUTPUT_FAILED
    except KeyboardInterrupt:
        print("coffeesim: export interrupted; nothing of it was kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        for bar in bars:
            bar.close()
    r = result.frames
    per_frame = result.seconds_per_frame()
    print(f"coffeesim: exported frames {r.start}-{r[-1]} ({len(r)}) to {result.out_dir}")
    for name in result.formats:
        ext = FORMATS[name][0]
        series = " + vtk/particles.pvd" if name == "vtk" else ""
        where = "usd/run.usdc" if name == "usd" else f"{name}/frame_NNNNNN.{ext}{series}"
        print(f"  {name:12} {where}  ({per_frame[name] * 1e3:.1f} ms/frame; {FORMATS[name][1]})")
    if result.objects:
        print(f"  {'objects':12} " + ", ".join(f"objects/{p.name}" for p in result.objects))
    return 0


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text)
    if m is None:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT in pixels, e.g. 1280x720 (got {text!r})"
        )
    return int(m.group(1)), int(m.group(2))


def _temperature_range(text: str) -> tuple[float, float]:
    number = r"\s*([-+]?\d+(?:\.\d*)?)\s*"
    m = re.fullmatch(f"{number}:{number}", text)
    if m is None:
        raise argparse.ArgumentTypeError(f"expected LOW:HIGH in °C, e.g. 20:90 (got {text!r})")
    return float(m.group(1)), float(m.group(2))


def _render(
    run_dir, out, frames, size, camera, view, fps, quiet, desc="render", **options
) -> list[Path]:
    """render_run with a progress bar; RenderError and OutputError propagate."""
    from tqdm import tqdm

    from .render import render_run

    bars = []

    def progress(done: int, total: int) -> None:
        if not bars:
            bars.append(tqdm(total=total, unit="frame", desc=desc, disable=quiet, file=sys.stderr))
        bars[0].update(done - bars[0].n)

    try:
        return render_run(
            run_dir, out, frames=frames, size=size, camera=camera, view=view, fps=fps,
            progress=progress, **options,
        )  # fmt: skip
    finally:
        for bar in bars:
            bar.close()


def cmd_render(args: argparse.Namespace) -> int:
    from .render import RenderError
    from .runfolder import OutputError, open_cache

    run_dir = Path(args.run_dir)
    out = Path(args.out) if args.out else run_dir / "render.mp4"
    try:
        count = len(open_cache(run_dir))
        frames = frame_range(args.frames, count)
    except (OutputError, ValueError) as exc:
        _error(f"{run_dir}: {exc}" if isinstance(exc, ValueError) else str(exc))
        return EXIT_BAD_INPUT
    try:
        written = _render(
            run_dir, out, frames, args.size, args.camera, args.view, args.fps, args.quiet,
            color_by=args.color, temperature_range=args.temperature_range, engine=args.engine,
            samples=args.samples, threads=args.threads,
        )  # fmt: skip
    except RenderError as exc:
        _error(str(exc))
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("coffeesim: render interrupted; no partial file was kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    where = written[0] if len(written) == 1 else f"{len(written)} stills in {written[0].parent}"
    print(f"coffeesim: rendered frames {frames.start}-{frames[-1]} ({len(frames)}) to {where}")
    return 0


def cmd_gui(args: argparse.Namespace) -> int:
    import os

    from .scene import SceneError, load_scene

    if args.scene:
        try:
            load_scene(args.scene)
        except SceneError as exc:
            _error(str(exc))
            return EXIT_BAD_INPUT
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        _error("gui: no display (DISPLAY is not set); on a machine without one, run it under "
               "xvfb-run, or use coffeesim run")  # fmt: skip
        return EXIT_BAD_INPUT
    try:
        from .gui.app import run_app
    except ImportError as exc:
        _error(f"gui: the window cannot load ({exc}); pip install PySide6-Essentials pyvistaqt")
        return EXIT_BAD_INPUT
    return run_app(args.scene, args.out)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="coffeesim", description="SPH liquid simulator: coffee, espresso, milk, water."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate a scene and write its frames")
    run.add_argument("scene", nargs="?", help="scene file (.toml); default: the built-in scene")
    run.add_argument("--out", help="output folder (default: the scene's [output] dir)")
    run.add_argument("--force", action="store_true", help="replace an earlier run in the folder")
    run.add_argument(
        "--resume",
        metavar="DIR",
        help="continue the stopped or killed run in DIR from its last complete frame",
    )
    run.add_argument(
        "--no-preview", action="store_true", help="skip the preview video (DIR/preview.mp4)"
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=cmd_run)
    presets = sub.add_parser(
        "presets", help="list liquid presets, roast colours, cups and machines"
    )
    presets.set_defaults(func=cmd_presets)
    schema = sub.add_parser("schema", help="print the JSON schema of scene files")
    schema.set_defaults(func=cmd_schema)
    export = sub.add_parser(
        "export", help="write a run's frames as PLY / VTK particles or surface meshes"
    )
    export.add_argument("run_dir", metavar="DIR", help="run folder (from coffeesim run)")
    export.add_argument(
        "--format",
        action="append",
        metavar="FMT",
        help="ply (particles), vtk (particles, .vtp + .pvd), obj or surface-ply (surface "
        "meshes), usd (the whole run as one USD stage); repeat or comma-separate for several",
    )
    export.add_argument("--out", help="output folder (default: DIR/export)")
    export.add_argument(
        "--frames", metavar="A-B", help="frames A to B inclusive (also N, A- or -B); default: all"
    )
    export.add_argument("--force", action="store_true", help="replace an earlier export there")
    export.add_argument("--quiet", action="store_true", help="no progress bar")
    export.set_defaults(func=cmd_export)
    from .render.cameras import CAMERAS, COLOR_BY, VIEWS

    render = sub.add_parser("render", help="render a run as an MP4 video, a GIF or PNG stills")
    render.add_argument("run_dir", metavar="DIR", help="run folder (from coffeesim run)")
    # The options as a table (flag, argparse keywords): what each takes and says, at a glance.
    render_options = (
        ("--out", {"help": "NAME.mp4, NAME.gif, a folder for PNG stills, or NAME.png "
                           "(default: DIR/render.mp4)"}),
        ("--frames", {"metavar": "A-B",
                      "help": "frames A to B inclusive (also N, A- or -B); default: all"}),
        ("--camera", {"choices": CAMERAS, "default": "three-quarter", "help": "camera preset"}),
        ("--view", {"choices": VIEWS, "help": "liquid as particles or its surface (default: "
                                              "particles; surface with cycles)"}),
        ("--color", {"choices": COLOR_BY, "default": "liquid",
                     "help": "colour the liquid by its own colour or by its temperature (with "
                             "a colour bar)"}),
        ("--temperature-range", {"type": _temperature_range, "metavar": "LO:HI",
                                 "help": "the colour bar's range in °C with --color temperature "
                                         "(default: the run's span)"}),
        ("--size", {"type": _size, "default": (1280, 720), "metavar": "WxH",
                    "help": "pixels (default 1280x720)"}),
        ("--fps", {"type": float,
                   "help": "playback frames per second (default: the run's, real time)"}),
        ("--engine", {"choices": ("vtk", "cycles"), "default": "vtk",
                      "help": "vtk (default, fast) or cycles (Blender's path tracer, photoreal; "
                              'needs pip install "coffeesim[blender]")'}),
        ("--samples", {"type": int, "metavar": "N",
                       "help": "with --engine cycles: samples per pixel (default 16, denoised)"}),
        ("--threads", {"type": int, "default": 0, "metavar": "N",
                       "help": "with --engine cycles: CPU threads (default 0: every core)"}),
        ("--quiet", {"action": "store_true", "help": "no progress bar"}),
    )  # fmt: skip
    for flag, options in render_options:
        render.add_argument(flag, **options)
    render.set_defaults(func=cmd_render)
    gui = sub.add_parser("gui", help="open the window: edit a scene, simulate and watch it")
    gui.add_argument("scene", nargs="?", help="scene file (.toml); default: the built-in scene")
    gui.add_argument(
        "--out", metavar="DIR", help="folder for this session's runs (default: a new temporary one)"
    )
    gui.set_defaults(func=cmd_gui)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
