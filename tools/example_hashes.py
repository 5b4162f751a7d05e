"""The frames of every example scene, hashed: the check that a restructuring changed nothing.

Run: python tools/example_hashes.py [--duration S] [--write FILE | --check FILE] [NAME ...]

Each scene in ``examples/`` (or the names given, without ``.toml``) is run for its first
``--duration`` seconds (default 0.2) into a temporary folder, and the SHA-256 of each frame
file is printed. ``--write`` keeps them in FILE (JSON); ``--check`` compares with FILE and
exits 1, naming the first frame that differs, if any does. Frames are byte-identical from run
to run and with any number of threads (every loop gathers), so a change that keeps the
behaviour keeps every hash.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

from coffeesim.scene import load_scene
from coffeesim.sim.simulation import Simulation

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def frame_hashes(scene_path: Path, duration: float) -> dict[str, str]:
    """{frame file name: SHA-256} of the scene run for its first ``duration`` seconds."""
    scene = load_scene(scene_path)
    sim = scene.simulation.model_copy(update={"duration": duration})
    scene = scene.model_copy(update={"simulation": sim})
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        Simulation(scene, base_dir=scene_path.parent).run(run)
        return {
            f.name: hashlib.sha256(f.read_bytes()).hexdigest()
            for f in sorted((run / "frames").glob("*.npz"))
        }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="example names (default: all)")
    ap.add_argument("--duration", type=float, default=0.2, help="seconds of each run")
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--write", type=Path, help="keep the hashes in this JSON file")
    group.add_argument("--check", type=Path, help="compare with this JSON file")
    args = ap.parse_args(argv)
    paths = [EXAMPLES / f"{n}.toml" for n in args.names] or sorted(EXAMPLES.glob("*.toml"))
    result = {}
    for path in paths:
        result[path.stem] = frame_hashes(path, args.duration)
        print(f"{path.stem}: {len(result[path.stem])} frames", flush=True)
        for name, digest in result[path.stem].items():
            print(f"  {name} {digest[:16]}")
    if args.write:
        args.write.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")
    if args.check:
        kept = json.loads(args.check.read_text())
        for example, frames in result.items():
            if kept.get(example) != frames:
                theirs = kept.get(example, {})
                bad = next((f for f in frames if theirs.get(f) != frames[f]), "the frame count")
                print(f"{example}: {bad} differs from {args.check}", file=sys.stderr)
                return 1
        print(f"all {len(result)} examples byte-identical to {args.check}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
