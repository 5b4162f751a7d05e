"""Seconds per rendered frame at 1280x720 for the default scene, with particles and with
surfaces; with --cycles, seconds per Cycles still instead.

    python benchmarks/render.py [RUN_DIR] [--frames N]
    python benchmarks/render.py [RUN_DIR] --cycles [--samples N] [--threads N] [--camera C]

RUN_DIR is a finished run of the default scene (``coffeesim run --out RUN_DIR``); without it
the default scene is simulated first into a temporary folder (about a minute). The figures are
per frame over N frames spread over the run (default 30), for: drawing and reading back the
picture, reconstructing the surface, and encoding the MP4. --cycles renders the run's last
frame through Blender's Cycles (``coffeesim render --engine cycles``, needs
``pip install -e '.[blender]'``) at the default samples (or --samples), every core (or
--threads), and prints the seconds of the whole still (scene set-up, surface, path tracing,
denoising, PNG) and of its path tracing and denoising alone.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", nargs="?", help="a run of the default scene")
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--cycles", action="store_true", help="time a Cycles still instead")
    parser.add_argument("--samples", type=int)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--camera", default="close-up")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))

    from coffeesim.render import SceneView, render_run
    from coffeesim.render.video import frame_whole_run
    from coffeesim.runfolder import open_cache
    from coffeesim.scene import default_scene
    from coffeesim.sim.simulation import Simulation

    run_dir = args.run_dir
    if run_dir is None:
        run_dir = Path(tempfile.mkdtemp()) / "default"
        t = time.perf_counter()
        Simulation(default_scene()).run(run_dir)
        print(f"simulated the default scene in {time.perf_counter() - t:.1f} s -> {run_dir}")
    cache = open_cache(run_dir)
    if args.cycles:
        cycles_still(run_dir, cache, (width, height), args.samples, args.threads, args.camera)
        return
    spacing = cache.spacing
    picks = np.unique(np.linspace(0, len(cache) - 1, args.frames).round().astype(int))
    frames = [cache[int(i)] for i in picks]
    print(
        f"run {run_dir}: {len(cache)} frames, {frames[-1].count:,} particles in the last; "
        f"timing {len(frames)} frames at {width}x{height}"
    )

    from coffeesim.export.surface import reconstruct_surface

    objects = cache.objects()
    t = time.perf_counter()
    view = SceneView(size=(width, height))
    view.show_objects(objects, spacing)
    frame_whole_run(view, cache)
    view.set_camera("three-quarter")
    view.image()
    print(f"set-up (window, solids, first picture): {time.perf_counter() - t:.2f} s")

    particles, recon, surface_draw, triangles = [], [], [], []
    for f in frames:
        t = time.perf_counter()
        view.show_frame(f.positions, f.colors, "particles", time=f.time)
        view.image()
        particles.append(time.perf_counter() - t)
        t = time.perf_counter()
        mesh = reconstruct_surface(f.positions, spacing, solids=objects)
        recon.append(time.perf_counter() - t)
        triangles.append(len(mesh.faces))
        t = time.perf_counter()
        view.show_frame(f.positions, f.colors, "surface", time=f.time, surface=mesh)
        view.image()
        surface_draw.append(time.perf_counter() - t)
    view.close()

    def line(name, values):
        print(
            f"  {name:34} median {statistics.median(values) * 1e3:7.1f} ms   "
            f"max {max(values) * 1e3:7.1f} ms"
        )

    print("per frame:")
    line("particles: draw + read back", particles)
    line("surface: reconstruct (pysplashsurf)", recon)
    line("surface: draw + read back", surface_draw)
    totals = [a + b for a, b in zip(recon, surface_draw, strict=True)]
    line("surface: total", totals)
    print(f"  surface meshes: median {int(statistics.median(triangles)):,} triangles")

    with tempfile.TemporaryDirectory() as tmp:
        for view_name in ("particles", "surface"):
            t = time.perf_counter()
            render_run(
                run_dir, Path(tmp) / f"{view_name}.mp4", frames=range(0, len(cache), 4),
                size=(width, height), view=view_name,
            )  # fmt: skip
            n = len(range(0, len(cache), 4))
            per = (time.perf_counter() - t) / n
            print(f"render_run to MP4, {view_name:9}: {per:.3f} s per frame over {n} frames")


def cycles_still(run_dir, cache, size, samples, threads, camera) -> None:
    import os

    from coffeesim.render import cycles, render_run

    last = len(cache) - 1
    n = cycles.DEFAULT_SAMPLES if samples is None else samples
    traced = []
    real = cycles.CyclesScene.picture

    def timed(self):
        t = time.perf_counter()
        try:
            return real(self)
        finally:
            traced.append(time.perf_counter() - t)

    cycles.CyclesScene.picture = timed
    with tempfile.TemporaryDirectory() as tmp:
        t, cpu = time.perf_counter(), time.process_time()
        render_run(
            run_dir, Path(tmp) / "still.png", frames=range(last, last + 1), size=size,
            camera=camera, engine="cycles", samples=samples, threads=threads,
        )  # fmt: skip
        wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    # CPU seconds (every thread of this process) tell what the still costs when other jobs
    # share the cores and stretch the wall time.
    print(
        f"Cycles still of frame {last}, {size[0]}x{size[1]}, {n} samples, camera {camera}, "
        f"{threads or os.cpu_count()} threads: {wall:.1f} s in all ({cpu:.1f} CPU s), "
        f"{traced[0]:.1f} s path tracing + denoising + PNG (load average "
        f"{os.getloadavg()[0]:.1f} at the end)"
    )


if __name__ == "__main__":
    main()
