"""Seconds per frame of each export format, on a run folder and on synthetic 100k-particle frames.

    python benchmarks/export_speed.py [RUN_DIR] [--formats ply,obj,usd,...] [--frames A-B]

Without RUN_DIR only the synthetic run is measured: 5 frames of a 46 × 46 × 46 lattice block
(97,336 particles at 1.5 mm, the default spacing) with a little noise, so the surface is a real
one. Prints, per format (default: ply, vtk, obj, surface-ply, usd), the wall time per frame of
writing it (reading the frame from the cache and the surface reconstruction shared by obj,
surface-ply and usd are listed on their own) and the bytes per frame on disk, and both for all
the frames exported (usd writes one file: its bytes per frame are its size over the frames).
``usd`` needs ``pip install -e '.[usd]'``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from coffeesim.export import export_run
from coffeesim.runfolder import FrameWriter, open_cache

SCENE = "[simulation]\nparticle_spacing = 0.0015\nfps = 30\n"


def synthetic_run(folder: Path, frames: int = 5, side: int = 46) -> Path:
    rng = np.random.default_rng(0)
    grid = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3)
    n = len(grid)
    w = FrameWriter(folder, SCENE, fps=30)
    for k in range(frames):
        pos = 0.0015 * grid + rng.normal(scale=1e-4, size=(n, 3)) + [0.0, 0.001, 0.0]
        w.write_frame(
            k / 30,
            {
                "positions": pos,
                "velocities": rng.normal(scale=0.1, size=(n, 3)),
                "densities": 1000.0 + rng.normal(size=n),
                "colors": np.tile([0.16, 0.05, 0.015], (n, 1)),
                "ids": np.arange(n),
            },
        )
    w.finish("finished")
    return folder


def measure(run_dir: Path, formats: list[str], frames: str | None) -> None:
    cache = open_cache(run_dir)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result = export_run(run_dir, Path(tmp) / "out", formats, frames=frames)
        wall = time.perf_counter() - t0
        n = len(result.frames)
        counts = [cache[i].count for i in (result.frames[0], result.frames[-1])]
        print(
            f"{run_dir}: {n} frames, {counts[0]:,}..{counts[-1]:,} particles, "
            f"{wall:.2f} s in all ({wall / n * 1e3:.1f} ms/frame, objects included)"
        )
        per = result.seconds_per_frame()
        for stage, s in per.items():
            folder = Path(tmp) / "out" / stage
            size = sum(p.stat().st_size for p in folder.iterdir()) / n if folder.is_dir() else 0
            extra = f", {size / 1e6:.3f} MB/frame" if size else ""
            whole = f"; all {n} frames: {s * n:.2f} s"
            whole += f", {size * n / 1e6:.1f} MB" if size else ""
            print(f"  {stage:12} {s * 1e3:8.2f} ms/frame{extra}{whole}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", nargs="?")
    ap.add_argument("--formats", default="ply,vtk,obj,surface-ply,usd")
    ap.add_argument("--frames")
    args = ap.parse_args()
    formats = args.formats.split(",")
    if args.run_dir:
        measure(Path(args.run_dir), formats, args.frames)
    with tempfile.TemporaryDirectory() as tmp:
        measure(synthetic_run(Path(tmp) / "synthetic"), formats, None)


if __name__ == "__main__":
    main()
