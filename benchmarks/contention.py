"""How much do runs on one machine slow each other? (issue 20, "Fast when not alone")

Run: python benchmarks/contention.py [--scene SCENE] [--duration S] [--threads N]
     [--env KEY=VALUE ...] [--modes alone,pair,busy]

The scene (default: issue 16's dropped column, 1,344 particles at 2.5 mm over the mug) is
stepped for --duration simulated seconds (default 1.2, no frames written) in a child process
with NUMBA_NUM_THREADS=--threads (default 2), after one warm-up run that fills numba's cache:
- alone: one run on an otherwise idle machine;
- pair: two identical runs side by side, each timed;
- busy: one run beside a busy single-threaded process (a Python loop).
Each --env KEY=VALUE is set in the runs' environment (for example OMP_WAIT_POLICY=passive,
GOMP_SPINCOUNT=10000 or NUMBA_THREADING_LAYER=workqueue), so the means can be compared.
Prints each mode's wall seconds per run and the ratio to alone; a run past --limit wall
seconds (default 300) is killed and shown as "> limit". Seconds; the machine should
be otherwise idle.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_SCENE = HERE / "scenes" / "dropped_column.toml"

CHILD = """
import sys, time
from coffeesim.scene import load_scene
from coffeesim.sim.simulation import Simulation
sim = Simulation(load_scene(sys.argv[1]))
t = time.perf_counter()
while sim.time < float(sys.argv[2]):
    sim.step()
print(time.perf_counter() - t)
"""

BUSY = "while True:\n    pass\n"


def start(scene: Path, duration: float, env: dict[str, str]) -> subprocess.Popen:
    """A child that steps the scene and prints its stepping wall time [s]."""
    return subprocess.Popen(
        [sys.executable, "-c", CHILD, str(scene), str(duration)],
        env=env, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip


def finish(child: subprocess.Popen, limit: float) -> float:
    """The child's stepping wall time [s], or inf when it ran past limit [s] (then killed)."""
    try:
        out, _ = child.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        return float("inf")
    if child.returncode != 0:
        raise SystemExit(f"a run failed (exit {child.returncode})")
    return float(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", type=Path, default=DEFAULT_SCENE)
    ap.add_argument("--duration", type=float, default=1.2, help="simulated seconds per run")
    ap.add_argument("--threads", type=int, default=2, help="NUMBA_NUM_THREADS of each run")
    ap.add_argument("--env", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--modes", default="alone,pair,busy")
    ap.add_argument(
        "--limit", type=float, default=300.0, help="wall seconds a run may take (default 300)"
    )
    args = ap.parse_args()
    env = dict(os.environ, NUMBA_NUM_THREADS=str(args.threads))
    for item in args.env:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"--env wants KEY=VALUE (got {item!r})")
        env[key] = value
    modes = args.modes.split(",")
    for mode in modes:
        if mode not in ("alone", "pair", "busy"):
            raise SystemExit(f"unknown mode {mode!r} (alone, pair, busy)")
    label = " ".join(args.env) or "(defaults)"
    finish(start(args.scene, 0.05, env), args.limit)  # warm-up: numba's cache
    alone = None
    print(f"{args.scene.name}, {args.duration:g} s simulated, {args.threads} threads, {label}")
    for mode in modes:
        if mode == "alone":
            times = [finish(start(args.scene, args.duration, env), args.limit)]
        elif mode == "pair":
            children = [start(args.scene, args.duration, env) for _ in range(2)]
            times = [finish(c, args.limit) for c in children]
        else:  # busy
            busy = subprocess.Popen([sys.executable, "-c", BUSY])
            time.sleep(0.5)
            try:
                times = [finish(start(args.scene, args.duration, env), args.limit)]
            finally:
                busy.kill()
                busy.wait()
        if mode == "alone":
            alone = times[0]
        ratio = ""
        if alone is not None:
            ratio = "  (" + ", ".join(f"{t / alone:.2f}x" for t in times) + " alone)"
        shown = ", ".join(
            f"{t:.1f} s" if t < float("inf") else f"> {args.limit:g} s" for t in times
        )
        print(f"  {mode:5s}: {shown}{ratio}", flush=True)


if __name__ == "__main__":
    main()
