"""The liquid's energy budget over a run: the work of each force, and where the liquid gains
energy (coffeesim.sph.energy_budget; PHYSICS.md, "Energy budget").

Run: python benchmarks/energy_budget.py SCENE [--duration S] [--interval S] [--solver NAME]
     [--no-surface-tension]
e.g. python benchmarks/energy_budget.py benchmarks/scenes/still_tank.toml

Prints, per interval, the change of the mechanical energy E = sum m (|v|^2/2 - g.x) and the
work of each force in it; then the totals per force, and the intervals in which E rose
without inflow, with the term that gave most. Energies are in mJ; "of release" is the share
of the potential energy the liquid present at the start can release, sum m g (h - h_floor),
with h_floor the tank's floor or the table top (y = 0). Nothing is written to disk.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

from coffeesim.scene import SceneError, load_scene
from coffeesim.sim.simulation import Simulation
from coffeesim.sph.energy_budget import TERMS, releasable_energy

SHORT = {
    "pressure": "press",
    "wall_pressure": "wallP",
    "divergence": "div",
    "wall_divergence": "wallDiv",
    "viscosity": "visc",
    "wall_friction": "frict",
    "surface_tension": "surfT",
    "buoyancy": "buoy",
    "integration": "integ",
    "xsph": "xsph",
    "safety_net": "net",
    "inflow": "inflow",
    "removal": "removal",
}


def print_where(sim: Simulation, budget, shown: list[str]) -> None:
    """Where the work went: the solver's terms summed over the particles in each region of the
    liquid as it is at the end, by distance to the nearest wall particle (in spacings) and by
    height within the liquid (thirds of its span)."""
    st = sim.state
    s = sim.spacing
    if len(sim.boundary):
        wall_d = cKDTree(sim.boundary.positions).query(st["x"])[0] / s
    else:
        wall_d = np.full(len(st), np.inf)
    y = st["x"][:, 1]
    lo, hi = float(y.min()), float(y.max())
    third = (y - lo) / max(hi - lo, 1e-12)
    regions = {
        "by a wall (< 1.5 spacings)": wall_d < 1.5,
        "1.5-3 spacings from walls": (wall_d >= 1.5) & (wall_d < 3.0),
        "farther from walls": wall_d >= 3.0,
        "lowest third": third < 1 / 3,
        "middle third": (third >= 1 / 3) & (third < 2 / 3),
        "highest third": third >= 2 / 3,
    }
    terms = [t for t in shown if t in budget.by_id]
    ids = st["id"]
    print("\nWhere (the liquid present at the end, its work over the run) [mJ]:")
    print(f"  {'region':28} {'n':>6} " + " ".join(f"{SHORT[t]:>8}" for t in terms))
    for name, sel in regions.items():
        row = [float(budget.by_id[t][ids[sel]].sum()) * 1e3 for t in terms]
        print(f"  {name:28} {int(sel.sum()):6d} " + " ".join(f"{w:+8.3f}" for w in row))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--duration", type=float, help="simulated s (default: the scene's)")
    ap.add_argument("--interval", type=float, default=0.1, help="s per table row")
    ap.add_argument("--solver", choices=["dfsph", "wcsph", "classic"])
    ap.add_argument("--no-surface-tension", action="store_true")
    args = ap.parse_args(argv)
    try:
        scene = load_scene(args.scene)
    except (OSError, SceneError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    sim_update = {}
    if args.solver:
        sim_update["solver"] = args.solver
    if args.duration:
        sim_update["duration"] = args.duration
    scene = scene.model_copy(update={"simulation": scene.simulation.model_copy(update=sim_update)})
    if args.no_surface_tension:
        scene = scene.model_copy(
            update={"liquid": scene.liquid.model_copy(update={"surface_tension": 0.0})}
        )
    sim = Simulation(scene)
    budget = sim.attach_budget(keep_steps=False, per_particle=True)
    st = sim.state
    floor = scene.tank.min[1] if scene.tank is not None else 0.0
    release = releasable_energy(st["mass"], st["x"], sim.params.gravity, floor)
    e0 = sim.energy() if len(st) else 0.0
    duration = scene.simulation.duration
    print(f"{args.scene}: {scene.simulation.solver}, {len(st):,} particles, "
          f"{len(sim.boundary):,} wall particles, {duration:g} s; E(0) = {e0 * 1e3:.3f} mJ, "
          f"release = {release * 1e3:.3f} mJ")  # fmt: skip
    shown = [t for t in TERMS if t != "buoyancy" or scene.simulation.solver == "classic"]
    print(f"{'t [s]':>6} {'dE':>9} {'mean v':>7} {'max v':>7} {'iters':>5} {'net/ps':>8} | "
          + " ".join(f"{SHORT[t]:>8}" for t in shown))  # fmt: skip
    print(f"{'':>6} {'[mJ]':>9} {'[mm/s]':>7} {'[mm/s]':>7} {'':>5} {'':>8} | "
          + "work [mJ]")  # fmt: skip
    last = dict(budget.totals)
    e_last = e0
    gains = []
    t_start = time.perf_counter()
    next_row = args.interval
    hits = iters = steps = particle_steps = 0
    rows = all_hits = all_ps = 0
    while sim.time < duration - 1e-12:
        info = sim.step(dt_max=min(next_row, duration) - sim.time)
        hits += info.wall_hits
        all_hits += info.wall_hits
        all_ps += len(st)
        iters += info.pressure_iterations
        steps += 1
        particle_steps += len(st)
        if sim.time >= min(next_row, duration) - 1e-12:
            work = {t: budget.totals[t] - last[t] for t in TERMS}
            e = sim.energy() if len(st) else 0.0
            speed = np.linalg.norm(st["v"], axis=1) if len(st) else np.zeros(1)
            per_ps = hits / particle_steps if particle_steps else 0.0
            print(f"{sim.time:6.3f} {(e - e_last) * 1e3:+9.4f} {speed.mean() * 1e3:7.1f} "
                  f"{speed.max() * 1e3:7.1f} {iters / steps:5.1f} {per_ps:8.1e} | "
                  + " ".join(f"{work[t] * 1e3:+8.4f}" for t in shown))  # fmt: skip
            own = e - e_last - work["inflow"] - work["removal"]
            if own > 0.0:
                top = max((t for t in TERMS if t not in ("inflow", "removal")), key=work.get)
                gains.append((sim.time, own, top, work[top]))
            last = dict(budget.totals)
            e_last = e
            hits = iters = steps = particle_steps = 0
            next_row += args.interval
            rows += 1
    wall = time.perf_counter() - t_start
    total = sim.energy() - e0 if len(st) else 0.0
    print(f"\nTotals over {sim.time:.3f} s ({sim.steps} steps, {wall:.0f} s wall): "
          f"dE = {total * 1e3:+.4f} mJ" + (f" ({total / release * 100:+.3f} % of release)"
                                           if release > 0 else ""))  # fmt: skip
    for t in shown:
        w = budget.totals[t]
        share = f"  {w / release * 100:+9.4f} % of release" if release > 0 else ""
        print(f"  {t:16} {w * 1e3:+11.4f} mJ{share}")
    print(f"  safety-net corrections: {all_hits:,} in {all_ps:,} particle-steps "
          f"({all_hits / max(all_ps, 1):.2e} per particle-step)")  # fmt: skip
    if len(st):
        print_where(sim, budget, shown)
    if gains:
        print(f"\nE rose without inflow in {len(gains)} of {rows} intervals:")
        for t, own, top, w in gains:
            print(f"  to t = {t:.3f} s: +{own * 1e3:.4f} mJ, most from {top} (+{w * 1e3:.4f} mJ)")
    else:
        print("\nE never rose without inflow.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
