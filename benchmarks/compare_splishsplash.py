"""Our DFSPH against SPlisHSPlasH's on the same dam break, alternating, on this machine.

A column 0.5 x 1.0 x 0.5 m of water in a 3.0 x 1.5 x 0.5 m tank, ~54,000 fluid particles
(spacing 1/60 m, SPlisHSPlasH's particle radius 1/120 m), DFSPH in both codes with the same
tolerances: mean density error 0.01 %, divergence 0.1 % per step, CFL factor 0.5, largest step
5 ms; the same water (rho0 998.21 kg/m^3, nu = 1.0034e-6 m^2/s, Akinci 2013 surface tension
with the same gamma). Each run is its own subprocess with 2 threads (NUMBA_NUM_THREADS /
OMP_NUM_THREADS), so its peak memory is its own; runs alternate ours, theirs, ours, theirs...

Run:  python benchmarks/compare_splishsplash.py [--duration 0.5] [--repeats 2]
      [--particles 54000] [--threads 2] [--only ours|theirs] [--quick] [--json FILE]
      [--max-step S]

``--max-step`` (default 5 ms) sets both codes' largest step; the scaling figures in
benchmarks/README.md take every size at one step (``--max-step 0.0005 --duration 0.03``).

SPlisHSPlasH comes from PyPI (``pip install pysplishsplash==2.19``; this script installs
nothing and stops with a message when it is missing). Its module segfaults on import here
unless ``LD_PRELOAD=/lib/x86_64-linux-gnu/libGLdispatch.so.0`` is set; the script sets it for
its SPlisHSPlasH subprocess itself. SPlisHSPlasH's scene: DFSPH (simulationMethod 4), its
fluid block placed so that its lattice is ours, particle for particle, and walls of one of two
kinds (``--their-boundary``):

- ``particles`` (default): boundary particles with Akinci et al. (2012) volumes, the model
  ours uses, sampled by SPlisHSPlasH on a box mesh laid on our walls' sample plane (0.6
  spacings behind the wall surface). The same scene: the surge fronts agree within ~3 %.
- ``volume-map``: Bender et al. (2019) volume maps, SPlisHSPlasH's fastest walls. These
  need a gap of about 4 particle radii between the liquid and the mesh at the start (with
  less the first step throws the liquid off the walls), so the tank mesh is that much
  larger than ours on every side; liquid at rest sits ~1.85 radii inside the mesh, so the
  column first drops by ~2 radii and its front lags (measured at 2,000 particles: 8-23 %
  behind at 0.2-0.3 s). A speed reference, not the same scene.

Figures per code: particle count, steps, mean pressure (and divergence) iterations per step,
wall time of the stepping loop from the end of the first step on (set-up and JIT compilation
are excluded; SPlisHSPlasH builds its walls during its first step, so the first step is left
out of both codes' timing; our kernels load from numba's on-disk cache after the first run),
particle-steps per second and simulated seconds per wall second over those steps, mean
density error (each code's own densities at the start of each step: mean of
max(rho - rho0, 0) / rho0; ours also as its solver reports it), the surge front (the
farthest particle with liquid behind it, plus half a spacing) every 0.05 s, and the peak
memory of the process (ru_maxrss). Then ours / theirs.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

PRELOAD = "/lib/x86_64-linux-gnu/libGLdispatch.so.0"
TANK = (3.0, 1.5, 0.5)  # m
COLUMN = (0.5, 1.0, 0.5)  # m
RHO0 = 998.21  # kg/m^3, our water preset
NU = 1.0016e-3 / RHO0  # m^2/s
DENSITY_TOL = 1e-4  # 0.01 %
DIVERGENCE_TOL = 1e-3  # 0.1 %
CFL = 0.5
MAX_DT = 0.005  # s
REPORT_EVERY = 0.05  # s, surge-front samples
WALL_MARGIN_RADII = 4.0  # SPlisHSPlasH's volume-map walls: the mesh this far outside our tank
AKINCI_OFFSET = 0.6002  # spacings: our walls' sample plane lies this far behind the surface


def lattice_cells(particles: int) -> int:
    """Cells k across the column's width: the column holds k x 2k x k = 2 k^3 particles."""
    return max(2, round((particles / 2.0) ** (1.0 / 3.0)))


def surge_front(x: np.ndarray, spacing: float) -> float:
    """x [m] of the farthest particle with liquid behind it (no gap over 2 spacings) + s/2."""
    xs = np.sort(x)
    gaps = np.diff(xs) > 2 * spacing
    end = int(np.argmax(gaps)) if gaps.any() else len(xs) - 1
    return float(xs[end] + 0.5 * spacing)


def compression(rho: np.ndarray, rho0: float) -> float:
    """Mean relative compression, mean(max(rho - rho0, 0)) / rho0."""
    return float(np.maximum(rho - rho0, 0.0).sum() / (len(rho) * rho0)) if len(rho) else 0.0


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


# -- ours -------------------------------------------------------------------------------------


def our_scene(spacing: float, duration: float) -> str:
    return f"""
[simulation]
solver = "dfsph"
particle_spacing = {spacing!r}
duration = {duration!r}
fps = 20
cfl = {CFL}
max_time_step = {MAX_DT}
density_tolerance = {DENSITY_TOL}
divergence_tolerance = {DIVERGENCE_TOL}
[liquid]
preset = "water"
[tank]
min = [0.0, 0.0, 0.0]
max = [{TANK[0]}, {TANK[1]}, {TANK[2]}]
[table]
enabled = false
[[spawn]]
center = [{COLUMN[0] / 2}, {COLUMN[1] / 2}, {COLUMN[2] / 2}]
size = [{COLUMN[0]}, {COLUMN[1]}, {COLUMN[2]}]
"""


def run_ours(spacing: float, duration: float) -> dict:
    from coffeesim.scene import loads_scene
    from coffeesim.sim.simulation import Simulation

    t0 = time.perf_counter()
    warm = Simulation(loads_scene(our_scene(0.05, 0.02)))
    while warm.time < 0.02 - 1e-12:
        warm.step(0.02 - warm.time)  # compiles, or loads from numba's cache, every kernel
    jit_s = time.perf_counter() - t0
    del warm
    base_mib = rss_mib()

    sim = Simulation(loads_scene(our_scene(spacing, duration)))
    n = len(sim.state)
    rho0 = sim.liquid.density
    errors, solver_errors, iters, div_iters = [], [], [], []
    fronts = [(0.0, surge_front(sim.state["x"][:, 0], spacing))]
    next_report = REPORT_EVERY
    wall = cpu = 0.0
    t_first = None
    while sim.time < duration - 1e-12:
        t, c = time.perf_counter(), time.process_time()
        info = sim.step(duration - sim.time)
        if t_first is None:
            t_first = sim.time  # the first step is not timed (see the module docstring)
        else:
            wall += time.perf_counter() - t
            cpu += time.process_time() - c
        errors.append(compression(sim.state["density"], rho0))
        solver_errors.append(info.density_error)
        iters.append(info.pressure_iterations)
        div_iters.append(info.divergence_iterations)
        if sim.time >= next_report - 1e-9:
            fronts.append((sim.time, surge_front(sim.state["x"][:, 0], spacing)))
            next_report += REPORT_EVERY
    return {
        "code": "ours",
        "particles": n,
        "boundary": len(sim.boundary),
        "steps": sim.steps,
        "simulated": sim.time,
        "timed_simulated": sim.time - t_first,
        "wall": wall,
        "cpu": cpu,
        "iters": float(np.mean(iters)),
        "div_iters": float(np.mean(div_iters)),
        "err_mean": float(np.mean(errors)),
        "solver_err_mean": float(np.mean(solver_errors)),
        "fronts": fronts,
        "jit_s": jit_s,
        "base_mib": base_mib,
        "peak_mib": peak_mib(),
    }


# -- SPlisHSPlasH -------------------------------------------------------------------------------


def unit_box() -> Path:
    """SPlisHSPlasH's box mesh (models/UnitBox.obj of its installation)."""
    import pysplishsplash

    data = Path(pysplishsplash.__file__).parent.parent.parent.parent / "bin" / "data"
    candidates = (data / "models" / "UnitBox.obj", Path(sys.prefix) / "bin/data/models/UnitBox.obj")
    box = next((p for p in candidates if p.exists()), None)
    if box is None:
        sys.exit("SPlisHSPlasH's models/UnitBox.obj was not found next to the installation")
    return box


def splishsplash_scene(
    *, radius: float, gravity, max_dt: float, cfl: float, density_tol: float,
    divergence_tol: float, max_iterations: int, rho0: float, nu: float, gamma: float | None,
    lo, hi, start, end, boundary: str, map_cell: float,
) -> dict:  # fmt: skip
    """SPlisHSPlasH's DFSPH scene (its JSON, as a dict): one block of water [start, end] [m]
    of particles of the given radius [m], in the box [lo, hi] [m] as a wall mesh of boundary
    particles or a volume map (boundary), with our tolerances (fractions), CFL factor, largest
    step [s], rest density [kg/m^3], kinematic viscosity [m^2/s] and Akinci 2013 surface
    tension gamma (None: off); map_cell [m] the volume map's cell."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    size = (hi - lo).tolist()
    material = {
        "id": "Fluid",
        "density0": rho0,
        "viscosityMethod": 1,
        "Standard viscosity": {"viscosity": nu, "viscosityBoundary": nu},
        "surfaceTensionMethod": 0 if gamma is None else 2,
    }
    if gamma is not None:
        material["Akinci et al. 2013"] = {
            "surfaceTension": gamma,
            "surfaceTensionBoundary": 10 * gamma,
        }
    return {
        "Configuration": {
            "particleRadius": radius,
            "simulationMethod": 4,
            "gravitation": list(gravity),
            "timeStepSize": max_dt,
            "cflMethod": 1,
            "cflFactor": cfl,
            "cflMaxTimeStepSize": max_dt,
            "boundaryHandlingMethod": 2 if boundary == "volume-map" else 0,
            "enableZSort": True,
            "enablePartioExport": False,
            "enableVTKExport": False,
            "enableRigidBodyExport": False,
            "enableStateExport": False,
            "DFSPH": {
                "minIterations": 2,
                "maxIterations": max_iterations,
                "maxError": density_tol * 100,  # percent
                "maxIterationsV": max_iterations,
                "maxErrorV": divergence_tol * 100,  # percent
                "enableDivergenceSolver": True,
            },
        },
        "Materials": [material],
        "RigidBodies": [
            {
                "geometryFile": str(unit_box()),
                "translation": ((lo + hi) / 2).tolist(),
                "rotationAxis": [1, 0, 0],
                "rotationAngle": 0,
                "scale": size,
                "isDynamic": False,
                "isWall": True,
                "mapInvert": True,
                "mapThickness": 0.0,
                "mapResolution": [max(8, round(s / map_cell)) for s in size],
            }
        ],
        "FluidBlocks": [{"denseMode": 0, "start": list(start), "end": list(end), "id": "Fluid"}],
    }


def their_scene(spacing: float, folder: Path, gamma: float, boundary: str = "particles") -> Path:
    """SPlisHSPlasH's JSON scene of the same dam break, written into folder, with walls of
    boundary particles (Akinci 2012, as ours; the mesh on our walls' sample plane) or
    volume maps (Bender 2019; the mesh WALL_MARGIN_RADII radii outside our tank)."""
    r = spacing / 2.0
    margin = WALL_MARGIN_RADII * r if boundary == "volume-map" else AKINCI_OFFSET * spacing
    # A block [a, b] along an axis gets round((b - a) / (2 r)) - 1 particles, the first at
    # a + 2 r (SPlisHSPlasH's regular sampling): start half a spacing outside ours.
    scene = splishsplash_scene(
        radius=r, gravity=(0, -9.81, 0), max_dt=MAX_DT, cfl=CFL, density_tol=DENSITY_TOL,
        divergence_tol=DIVERGENCE_TOL, max_iterations=100, rho0=RHO0, nu=NU, gamma=gamma,
        lo=[-margin] * 3, hi=[t + margin for t in TANK], start=[-0.5 * spacing] * 3,
        end=[c + 0.5 * spacing for c in COLUMN], boundary=boundary, map_cell=4 * r,
    )  # fmt: skip
    path = folder / "dambreak.json"
    path.write_text(json.dumps(scene, indent=1))
    return path


def run_theirs(spacing: float, duration: float, gamma: float, boundary: str) -> dict:
    import pysplishsplash as sph

    base_mib = rss_mib()
    folder = Path(tempfile.mkdtemp(prefix="splishsplash_"))
    scene = their_scene(spacing, folder, gamma, boundary)
    sim_base = sph.Exec.SimulatorBase()
    sim_base.init(
        sceneFile=str(scene),
        outputDir=str(folder / "out"),
        useGui=False,
        stopAt=duration,
        initialPause=False,
        useCache=True,
    )
    rec = {
        "steps": 0,
        "cb": 0.0,
        "errors": [],
        "iters": [],
        "div_iters": [],
        "fronts": [],
        "t_first": None,
        "c_first": None,
        "sim_first": None,
        "cb_cpu": 0.0,
    }
    state: dict = {}

    def per_step():
        t, c = time.perf_counter(), time.process_time()
        if not state:
            simulation = sph.Simulation.getCurrent()
            fluid = simulation.getFluidModel(0)
            state.update(
                sim=simulation,
                fluid=fluid,
                ts=simulation.getTimeStep(),
                tm=sph.TimeManager.getCurrent(),
                next=REPORT_EVERY,
            )
        fluid, ts = state["fluid"], state["ts"]
        n = fluid.numActiveParticles()
        rec["steps"] += 1
        rec["iters"].append(ts.getValueInt(sph.TimeStepDFSPH.SOLVER_ITERATIONS))
        rec["div_iters"].append(ts.getValueInt(sph.TimeStepDFSPH.SOLVER_ITERATIONS_V))
        rho = np.asarray(fluid.getFieldBuffer("density"))[:n]
        rec["errors"].append(compression(rho, fluid.getDensity0()))
        now = state["tm"].getTime()
        if now >= state["next"] - 1e-9:
            x = np.asarray(fluid.getFieldBuffer("position")).reshape(-1, 3)[:n, 0]
            rec["fronts"].append((now, surge_front(x, spacing)))
            state["next"] += REPORT_EVERY
        if rec["t_first"] is None:  # the first step also builds the volume maps: not timed
            rec["t_first"], rec["c_first"] = time.perf_counter(), time.process_time()
            rec["sim_first"] = now
        else:
            rec["cb"] += time.perf_counter() - t
            rec["cb_cpu"] += time.process_time() - c

    sim_base.setTimeStepCB(per_step)
    sim_base.initSimulation()
    simulation = sph.Simulation.getCurrent()
    fluid = simulation.getFluidModel(0)
    n = fluid.numActiveParticles()
    x0 = np.asarray(fluid.getFieldBuffer("position")).reshape(-1, 3)[:n]
    fronts = [(0.0, surge_front(x0[:, 0], spacing))]
    lattice = (x0.min(axis=0).tolist(), x0.max(axis=0).tolist())
    sim_base.runSimulation()
    wall = time.perf_counter() - rec["t_first"] - rec["cb"]
    cpu = time.process_time() - rec["c_first"] - rec["cb_cpu"]
    simulated = sph.TimeManager.getCurrent().getTime()
    sim_base.cleanup()
    shutil.rmtree(folder, ignore_errors=True)
    return {
        "code": "theirs",
        "particles": n,
        "boundary": 0,
        "steps": rec["steps"],
        "simulated": simulated,
        "timed_simulated": simulated - rec["sim_first"],
        "wall": wall,
        "cpu": cpu,
        "iters": float(np.mean(rec["iters"])),
        "div_iters": float(np.mean(rec["div_iters"])),
        "err_mean": float(np.mean(rec["errors"])),
        "solver_err_mean": None,
        "fronts": fronts + rec["fronts"],
        "lattice": lattice,
        "base_mib": base_mib,
        "peak_mib": peak_mib(),
    }


def our_gamma(spacing: float) -> float:
    """Our Akinci (2013) cohesion coefficient for water at this spacing (h = 2 spacings)."""
    from coffeesim.scene import liquid_preset
    from coffeesim.sph.surface_tension_akinci2013 import cohesion_coefficients

    water = liquid_preset("water")
    return cohesion_coefficients(water.surface_tension, water.density, 2 * spacing, "dfsph")[0]


# -- driver -----------------------------------------------------------------------------------


def worker(code: str, spacing: float, duration: float, gamma: float, boundary: str) -> None:
    if code == "ours":
        r = run_ours(spacing, duration)
    else:
        r = run_theirs(spacing, duration, gamma, boundary)
    print("RESULT " + json.dumps(r))


def spawn(
    code: str, spacing: float, duration: float, gamma: float, threads: int, boundary: str
) -> dict:
    return run_worker(
        code, __file__,
        ["--worker", code, "--spacing", repr(spacing), "--duration", repr(duration), "--gamma",
         repr(gamma), "--their-boundary", boundary, "--max-step", repr(MAX_DT)],
        threads,
    )  # fmt: skip


def run_worker(code: str, script: str, arguments: list[str], threads: int) -> dict:
    """Runs script with the arguments in a subprocess with the given threads (and, for
    SPlisHSPlasH, the LD_PRELOAD it needs) and returns the dict of its last RESULT line."""
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads), OMP_NUM_THREADS=str(threads))
    if code == "theirs":
        env["LD_PRELOAD"] = (PRELOAD + " " + env.get("LD_PRELOAD", "")).strip()
    proc = subprocess.run(
        [sys.executable, script, *arguments], env=env, capture_output=True, text=True
    )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    if proc.returncode != 0 or not lines:
        sys.stderr.write(proc.stdout[-3000:] + proc.stderr[-3000:])
        sys.exit(f"the {code} run failed (exit status {proc.returncode})")
    return json.loads(lines[-1][len("RESULT ") :])


def splishsplash_available() -> bool:
    env = dict(os.environ, LD_PRELOAD=PRELOAD)
    probe = subprocess.run(
        [sys.executable, "-c", "import pysplishsplash"], env=env, capture_output=True
    )
    return probe.returncode == 0


def fronts_at(fronts, times) -> np.ndarray:
    t, x = np.array(fronts).T
    return np.interp(times, t, x)


def summary(runs: list[dict], duration: float) -> dict:
    """Median over repeats of each figure (front and errors from the first run: the runs
    of one code are deterministic up to thread timing in SPlisHSPlasH)."""
    med = lambda key: float(np.median([r[key] for r in runs]))  # noqa: E731
    first = runs[0]
    wall = med("wall")
    times = np.arange(REPORT_EVERY, duration + 1e-9, REPORT_EVERY)
    return {
        "particles": first["particles"],
        "steps": med("steps"),
        "iters": med("iters"),
        "div_iters": med("div_iters"),
        "wall": wall,
        "walls": [r["wall"] for r in runs],
        "cpu": med("cpu"),
        "sim_per_cpu": med("timed_simulated") / med("cpu"),
        "cpu_us": 1e6 * med("cpu") / (first["particles"] * (med("steps") - 1)),
        "pps": first["particles"] * (med("steps") - 1) / wall,
        "sim_per_wall": med("timed_simulated") / wall,
        "err_mean": first["err_mean"],
        "solver_err_mean": first["solver_err_mean"],
        "front_t": times.tolist(),
        "front_x": fronts_at(first["fronts"], times).tolist(),
        "peak_mib": med("peak_mib"),
        "base_mib": med("base_mib"),
    }


def print_table(s: dict[str, dict], duration: float, threads: int) -> None:
    codes = list(s)
    rows = [
        ("particles", lambda r: f"{r['particles']:,}"),
        ("steps", lambda r: f"{r['steps']:.0f}"),
        ("pressure iterations / step", lambda r: f"{r['iters']:.1f}"),
        ("divergence iterations / step", lambda r: f"{r['div_iters']:.1f}"),
        ("wall time, steps 2.. [s] (median)", lambda r: f"{r['wall']:.1f}"),
        ("  each run [s]", lambda r: " ".join(f"{w:.1f}" for w in r["walls"])),
        ("CPU time, steps 2.. [s] (median)", lambda r: f"{r['cpu']:.1f}"),
        ("CPU us / particle-step", lambda r: f"{r['cpu_us']:.3f}"),
        ("simulated s / CPU s", lambda r: f"{r['sim_per_cpu']:.5f}"),
        ("particle-steps / s", lambda r: f"{r['pps']:,.0f}"),
        ("simulated s / wall s", lambda r: f"{r['sim_per_wall']:.5f}"),
        ("mean density error [%]", lambda r: f"{r['err_mean'] * 100:.4f}"),
        (
            "  as the solver reports it [%]",
            lambda r: "-" if r["solver_err_mean"] is None else f"{r['solver_err_mean'] * 100:.4f}",
        ),
        ("peak memory [MiB]", lambda r: f"{r['peak_mib']:.0f}"),
        ("  before the scene [MiB]", lambda r: f"{r['base_mib']:.0f}"),
    ]
    print(
        f"\nDam break, {duration} s simulated, {threads} threads each, load average "
        f"{os.getloadavg()[0]:.1f} at the end"
    )
    header = f"{'':36s}" + "".join(f"{c:>18s}" for c in codes)
    if len(codes) == 2:
        header += f"{'ours/theirs':>14s}"
    print(header)
    ratio_keys = {
        "steps": "steps",
        "pressure iterations / step": "iters",
        "wall time, steps 2.. [s] (median)": "wall",
        "particle-steps / s": "pps",
        "simulated s / wall s": "sim_per_wall",
        "CPU time, steps 2.. [s] (median)": "cpu",
        "CPU us / particle-step": "cpu_us",
        "simulated s / CPU s": "sim_per_cpu",
        "mean density error [%]": "err_mean",
        "peak memory [MiB]": "peak_mib",
    }
    for name, fmt in rows:
        line = f"{name:36s}" + "".join(f"{fmt(s[c]):>18s}" for c in codes)
        if len(codes) == 2 and name in ratio_keys:
            k = ratio_keys[name]
            a, b = s["ours"][k], s["theirs"][k]
            line += f"{a / b:>14.3f}" if b else f"{'-':>14s}"
        print(line)
    print("surge front x [m]:")
    for i, t in enumerate(s[codes[0]]["front_t"]):
        line = f"  t = {t:.2f} s{'':24s}" + "".join(f"{s[c]['front_x'][i]:>18.3f}" for c in codes)
        if len(codes) == 2:
            line += f"{s['ours']['front_x'][i] / s['theirs']['front_x'][i]:>14.3f}"
        print(line)


def main() -> None:
    global MAX_DT
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.5, help="simulated s (0.2-0.5)")
    ap.add_argument("--particles", type=int, default=54000, help="fluid particles (about)")
    ap.add_argument("--repeats", type=int, default=2, help="runs of each code, alternating")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", choices=["ours", "theirs"], help="run one code only")
    ap.add_argument("--quick", action="store_true", help="smoke run: ~2,000 particles, 0.05 s")
    ap.add_argument("--json", help="also write the summary to this file")
    ap.add_argument(
        "--their-boundary",
        choices=["particles", "volume-map"],
        default="particles",
        help="SPlisHSPlasH's walls: boundary particles (Akinci 2012, like ours; "
        "default) or volume maps (Bender 2019, its fastest)",
    )
    ap.add_argument(
        "--max-step", type=float, default=MAX_DT, help="largest time step of both codes [s]"
    )
    ap.add_argument("--worker", choices=["ours", "theirs"], help=argparse.SUPPRESS)
    ap.add_argument("--spacing", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--gamma", type=float, help=argparse.SUPPRESS)
    args = ap.parse_args()
    MAX_DT = args.max_step  # read by both scene writers, here and in the workers
    if args.worker:
        worker(args.worker, args.spacing, args.duration, args.gamma, args.their_boundary)
        return
    if args.quick:
        args.particles, args.duration, args.repeats = 2000, 0.05, 1
    k = lattice_cells(args.particles)
    spacing = COLUMN[0] / k
    codes = [args.only] if args.only else ["ours", "theirs"]
    if "theirs" in codes and not splishsplash_available():
        sys.exit(
            "pysplishsplash is not importable (pip install pysplishsplash==2.19; it needs "
            f"LD_PRELOAD={PRELOAD} here, which this script sets for its subprocess)"
        )
    gamma = our_gamma(spacing)
    print(
        f"{2 * k**3:,} particles (spacing {spacing:.6g} m), {args.duration} s, "
        f"{args.repeats} runs of {' and '.join(codes)}, alternating; SPlisHSPlasH's walls: "
        f"{args.their_boundary}"
    )
    runs: dict[str, list[dict]] = {c: [] for c in codes}
    for rep in range(args.repeats):
        for code in codes:
            r = spawn(code, spacing, args.duration, gamma, args.threads, args.their_boundary)
            runs[code].append(r)
            print(
                f"  run {rep + 1} {code:6s}: {r['steps']} steps, {r['wall']:.1f} s, peak "
                f"{r['peak_mib']:.0f} MiB, load {os.getloadavg()[0]:.1f}",
                flush=True,
            )
    s = {c: summary(runs[c], args.duration) for c in codes}
    print_table(s, args.duration, args.threads)
    if "theirs" in runs:
        lo, hi = runs["theirs"][0]["lattice"]
        print(
            f"SPlisHSPlasH's lattice spans {np.round(lo, 4).tolist()} .. "
            f"{np.round(hi, 4).tolist()} m"
        )
    if args.json:
        Path(args.json).write_text(json.dumps({"summary": s, "runs": runs}, indent=1))


if __name__ == "__main__":
    main()
