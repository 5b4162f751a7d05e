"""Seconds per rendered frame at 1280x720 for the default scene, with particles and with
surfaces.

    python benchmarks/render.py [RUN_DIR] [--frames N]

RUN_DIR is a finished run of the default scene (``coffeesim run --out RUN_DIR``); without it
the default scene is simulated first into a temporary folder (about a minute). The figures are
per frame over N frames spread over the run (default 30), for: drawing and reading back the
picture, reconstructing the surface, and encoding the MP4.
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


if __name__ == "__main__":
    main()
