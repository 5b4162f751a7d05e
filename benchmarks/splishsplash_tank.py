"""Our DFSPH and SPlisHSPlasH's on one of issue 16's tank scenes, side by side: how still
liquid at rest stays, and how high a dropped block splashes.

Run: python benchmarks/splishsplash_tank.py SCENE [--duration S] [--interval S]
     [--max-step S] [--their-boundary particles|volume-map] [--only ours|theirs]
     [--threads N]
e.g. python benchmarks/splishsplash_tank.py benchmarks/scenes/still_tank.toml --duration 3
     python benchmarks/splishsplash_tank.py benchmarks/scenes/tank_drop.toml

The scene must be a DFSPH scene with a ``[tank]``, one box ``[[spawn]]`` and surface
tension off (issue 16's ``still_tank.toml`` and ``tank_drop.toml`` are). SPlisHSPlasH 2.19
(``pip install pysplishsplash==2.19``; not a project dependency) gets the same liquid
lattice, particle for particle, the same water (rho0, nu), density and divergence
tolerances, CFL factor and largest step, and the tank as a box mesh
(compare_splishsplash.py explains the placements):

- ``particles`` (default): Akinci et al. (2012) boundary particles, the mesh on our walls'
  sample plane, as our walls are sampled;
- ``volume-map``: Bender et al. (2019) volume maps, the mesh four particle radii outside our
  tank (they need that gap at the start).

SPlisHSPlasH's box is closed, so its top is put at twice our tank's height, out of reach; in
both codes liquid above our tank's top or beyond its sides counts as outside. Differences
that remain: we start the liquid with its hydrostatic pressure (initial_pressure.py),
SPlisHSPlasH with none, so its block first sinks into its walls; SPlisHSPlasH's viscosity is
its "Standard" (XSPH-like) one, ours Morris et al.'s (1997).

Each code runs in its own subprocess with the same number of threads. Printed per interval:
mean and largest speed [mm/s]; over the run: the share of the particles that climbed more
than one spacing above their release height (their height at t = 0), the highest point
reached [m] and the fastest speed [m/s], particles outside the tank at the end, steps,
pressure iterations per step and wall seconds of stepping.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_splishsplash import (  # a sibling script, not a package
    AKINCI_OFFSET,
    PRELOAD,
    WALL_MARGIN_RADII,
    run_worker,
    splishsplash_available,
    splishsplash_scene,
)


class Refused(Exception):
    """A scene or an option this comparison cannot run, in one line."""


def load(path: str, duration: float | None, max_step: float | None = None):
    """The scene (checked for what this comparison needs) with its duration and largest
    time step."""
    from coffeesim.scene import SceneError, load_scene

    try:
        scene = load_scene(path)
    except SceneError as err:
        raise Refused(str(err)) from None
    problems = []
    if scene.simulation.solver != "dfsph":
        problems.append('[simulation] solver must be "dfsph"')
    if scene.tank is None:
        problems.append("it needs a [tank]")
    if len(scene.spawn) != 1 or scene.spawn[0].shape != "box":
        problems.append("it needs exactly one box [[spawn]]")
    if scene.spawn and scene.spawn[0].distribution != "uniform":
        problems.append('the [[spawn]] distribution must be "uniform" (a lattice)')
    if scene.pour or scene.cup is not None:
        problems.append("it must have no pours and no cup")
    if scene.liquid.resolve().surface_tension != 0.0:
        problems.append("[liquid] surface_tension must be 0")
    if problems:
        raise Refused(f"{path}: not a tank scene this comparison can run: " + "; ".join(problems))
    update = {"duration": duration, "max_time_step": max_step}
    update = {k: v for k, v in update.items() if v is not None}
    if update:
        sim = scene.simulation.model_copy(update=update)
        scene = scene.model_copy(update={"simulation": sim})
    return scene


class Record:
    """What both codes report: speeds per interval, the climb above the release height."""

    def __init__(self, y0: np.ndarray, lo, hi, spacing: float, interval: float):
        self.y0 = y0
        self.lo, self.hi = np.asarray(lo), np.asarray(hi)
        self.spacing = spacing
        self.interval = interval
        self.next = interval
        self.rows: list[tuple[float, float, float]] = []
        self.climbed = np.zeros(len(y0), dtype=bool)
        self.highest = float(y0.max())
        self.fastest = 0.0
        self.iterations: list[int] = []

    def step(self, t: float, y: np.ndarray, v: np.ndarray, iterations: int) -> None:
        """y: heights [m] ordered as y0; v: velocities [m/s] (n, 3)."""
        speed = np.linalg.norm(v, axis=1)
        self.climbed |= y > self.y0 + self.spacing
        self.highest = max(self.highest, float(y.max()))
        self.fastest = max(self.fastest, float(speed.max()))
        self.iterations.append(iterations)
        if t >= self.next - 1e-9:
            self.rows.append((t, float(speed.mean()), float(speed.max())))
            self.next += self.interval

    def result(self, x_end: np.ndarray, steps: int, wall: float) -> dict:
        outside = np.any((x_end < self.lo) | (x_end > self.hi), axis=1)
        return {
            "rows": self.rows,
            "climbed": float(self.climbed.mean()),
            "highest": self.highest,
            "fastest": self.fastest,
            "outside": int(outside.sum()),
            "particles": len(self.y0),
            "steps": steps,
            "iterations": float(np.mean(self.iterations)) if self.iterations else 0.0,
            "wall": wall,
        }


def run_ours(path: str, duration: float, interval: float, max_step: float) -> dict:
    from coffeesim.sim.simulation import Simulation

    scene = load(path, duration, max_step)
    sim = Simulation(scene)
    st = sim.state

    def heights():  # by particle id: our Z-ordering moves the rows
        y = np.empty(len(st))
        y[st["id"]] = st["x"][:, 1]
        return y

    tank = scene.tank
    rec = Record(heights(), tank.min, tank.max, sim.spacing, interval)
    wall = 0.0
    while sim.time < duration - 1e-12:
        t = time.perf_counter()
        info = sim.step(min(rec.next, duration) - sim.time)
        wall += time.perf_counter() - t
        rec.step(sim.time, heights(), st["v"], info.pressure_iterations)
    return rec.result(st["x"], sim.steps, wall)


def fluid_block(x: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """SPlisHSPlasH's FluidBlock (start, end) [m] that fills our lattice x (n, 3) [m] exactly.

    SPlisHSPlasH fills a block [a, b] with round((b - a) / (2 r)) - 1 particles per axis, the
    first at a + 2 r (r = spacing / 2, its regular sampling): one spacing beyond our first and
    last particle on each side."""
    return x.min(axis=0) - spacing, x.max(axis=0) + spacing


def their_scene(scene, folder: Path, boundary: str) -> Path:
    """SPlisHSPlasH's JSON of the scene's tank and block (see the module docstring)."""
    from coffeesim.sim.simulation import Simulation

    sim = Simulation(scene)  # our lattice and spacing, to match particle for particle
    s = sim.spacing
    r = s / 2.0
    margin = WALL_MARGIN_RADII * r if boundary == "volume-map" else AKINCI_OFFSET * s
    lo = np.asarray(scene.tank.min, dtype=np.float64) - margin
    hi = np.asarray(scene.tank.max, dtype=np.float64) + margin
    hi[1] = scene.tank.min[1] + 2.0 * (scene.tank.max[1] - scene.tank.min[1])
    start, end = fluid_block(sim.state["x"], s)
    cfg = scene.simulation
    data = splishsplash_scene(
        radius=r, gravity=cfg.gravity, max_dt=cfg.max_time_step, cfl=cfg.cfl,
        density_tol=cfg.density_tolerance, divergence_tol=cfg.divergence_tolerance,
        max_iterations=cfg.max_iterations, rho0=sim.liquid.density,
        nu=sim.liquid.viscosity / sim.liquid.density, gamma=None, lo=lo, hi=hi,
        start=start.tolist(), end=end.tolist(), boundary=boundary, map_cell=s,
    )  # fmt: skip
    out = folder / "tank.json"
    out.write_text(json.dumps(data, indent=1))
    return out


def run_theirs(path: str, duration: float, interval: float, boundary: str,
               max_step: float) -> dict:  # fmt: skip
    import pysplishsplash as sph

    scene = load(path, duration, max_step)
    folder = Path(tempfile.mkdtemp(prefix="splishsplash_tank_"))
    spacing = scene.simulation.particle_spacing
    # Volume maps put the walls' surface on the mesh, four radii outside our tank.
    gap = WALL_MARGIN_RADII * spacing / 2.0 if boundary == "volume-map" else 0.0
    lo = np.asarray(scene.tank.min) - gap
    hi = np.asarray(scene.tank.max) + gap
    hi[1] = scene.tank.max[1]
    base = sph.Exec.SimulatorBase()
    base.init(
        sceneFile=str(their_scene(scene, folder, boundary)), outputDir=str(folder / "out"),
        useGui=False, stopAt=duration, initialPause=False, useCache=True,
    )  # fmt: skip
    state: dict = {"wall": 0.0, "t": None}

    def per_step():
        now = time.perf_counter()
        if state["t"] is not None:
            state["wall"] += now - state["t"]
        simulation = sph.Simulation.getCurrent()
        fluid = simulation.getFluidModel(0)
        n = fluid.numActiveParticles()
        x = np.asarray(fluid.getFieldBuffer("position")).reshape(-1, 3)[:n]
        x0 = np.asarray(fluid.getFieldBuffer("position0")).reshape(-1, 3)[:n]
        v = np.asarray(fluid.getFieldBuffer("velocity")).reshape(-1, 3)[:n]
        # position0 follows each particle through SPlisHSPlasH's Z-sorting: its release
        # position names it, so the heights are ordered by it.
        order = np.lexsort(x0.T[::-1])
        if "rec" not in state:
            state["rec"] = Record(x0[order, 1].copy(), lo, hi, spacing, interval)
        rec = state["rec"]
        its = simulation.getTimeStep().getValueInt(sph.TimeStepDFSPH.SOLVER_ITERATIONS)
        rec.step(sph.TimeManager.getCurrent().getTime(), x[order, 1], v, its)
        state["x"] = x.copy()
        state["steps"] = state.get("steps", 0) + 1
        state["t"] = time.perf_counter()

    base.setTimeStepCB(per_step)
    base.initSimulation()
    base.runSimulation()
    base.cleanup()
    shutil.rmtree(folder, ignore_errors=True)
    return state["rec"].result(state["x"], state["steps"], state["wall"])


def spawn(code: str, args) -> dict:
    return run_worker(
        code, __file__,
        [args.scene, "--worker", code, "--duration", repr(args.duration), "--interval",
         repr(args.interval), "--their-boundary", args.their_boundary, "--max-step",
         repr(args.max_step)],
        args.threads,
    )  # fmt: skip


def print_table(results: dict[str, dict]) -> None:
    names = {"ours": "ours", "theirs": "SPlisHSPlasH"}
    codes = list(results)
    head = "".join(f"{names[c]:>22}" for c in codes)
    print(f"\n{'':28}{head}")
    print(f"{'speed: mean / max [mm/s]':28}")
    times = [row[0] for row in results[codes[0]]["rows"]]
    for k, t in enumerate(times):
        cells = ""
        for c in codes:
            rows = results[c]["rows"]
            if k < len(rows):
                _, mean, top = rows[k]
                cells += f"{f'{mean * 1e3:.2f} / {top * 1e3:.1f}':>22}"
            else:
                cells += f"{'-':>22}"
        print(f"{f'  t = {t:.2f} s':28}{cells}")
    lines = [
        ("climbed > 1 spacing [%]", lambda r: f"{100 * r['climbed']:.1f}"),
        ("highest point [m]", lambda r: f"{r['highest']:.3f}"),
        ("fastest [m/s]", lambda r: f"{r['fastest']:.2f}"),
        ("outside the tank at end", lambda r: f"{r['outside']} of {r['particles']}"),
        ("steps", lambda r: f"{r['steps']}"),
        ("pressure iterations/step", lambda r: f"{r['iterations']:.1f}"),
        ("stepping wall time [s]", lambda r: f"{r['wall']:.1f}"),
    ]
    for label, cell in lines:
        print(f"{label:28}" + "".join(f"{cell(results[c]):>22}" for c in codes))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", help="a tank scene (benchmarks/scenes/still_tank.toml, ...)")
    ap.add_argument("--duration", type=float, help="simulated s (default: the scene's)")
    ap.add_argument("--interval", type=float, default=0.25, help="report every S s")
    ap.add_argument("--their-boundary", choices=["particles", "volume-map"], default="particles")
    ap.add_argument("--only", choices=["ours", "theirs"], help="run one code only")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument(
        "--max-step", type=float, help="largest time step of both codes [s] (default: the scene's)"
    )
    ap.add_argument("--worker", choices=["ours", "theirs"], help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    try:
        if args.interval <= 0.0 or (args.max_step is not None and args.max_step <= 0.0):
            raise Refused("--interval and --max-step must be positive")
        scene = load(args.scene, args.duration, args.max_step)
    except Refused as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    args.duration = scene.simulation.duration
    args.max_step = scene.simulation.max_time_step
    if args.worker:
        if args.worker == "ours":
            r = run_ours(args.scene, args.duration, args.interval, args.max_step)
        else:
            r = run_theirs(
                args.scene, args.duration, args.interval, args.their_boundary, args.max_step
            )
        print("RESULT " + json.dumps(r))
        return 0
    codes = [args.only] if args.only else ["ours", "theirs"]
    if "theirs" in codes and not splishsplash_available():
        print(
            "error: pysplishsplash is not importable (pip install pysplishsplash==2.19; it "
            f"needs LD_PRELOAD={PRELOAD} here, which this script sets for its subprocess); "
            "--only ours runs ours alone",
            file=sys.stderr,
        )
        return 2
    print(
        f"{args.scene}: {args.duration} s, largest step {args.max_step * 1e3:g} ms, "
        f"{' and '.join(codes)}, {args.threads} threads; SPlisHSPlasH's walls: "
        f"{args.their_boundary}"
    )
    results = {c: spawn(c, args) for c in codes}
    print_table(results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
