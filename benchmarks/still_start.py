"""Is liquid at rest an equilibrium of the solver's discrete equations? (issue 16)

Run: python benchmarks/still_start.py [SCENE] [--dt S] [--tolerance F] [--max-iterations N]
Default scene: benchmarks/scenes/still_tank.toml (8 cm of water at 4 mm, DFSPH).

Two measurements that take seconds, where the energy budget (benchmarks/energy_budget.py)
needs a run of seconds:

1. **The pressure operator's blind modes.** On the lattice as the scene sets it down, a few
   pressure fields are put through DFSPH's pressure force (``kernels.pressure_velocity_update``)
   and the SPH continuity sum gives the density change that force causes in one step of
   ``--dt``: a smooth hydrostatic field; the same field with its sign flipped from one layer
   of particles to the next; a 3-D checkerboard times the hydrostatic field; one particle's
   bump. Printed for the particles more than two kernel radii inside the liquid: the mean
   vertical acceleration, its spread from layer to layer, and the density change. A field
   whose force is large while its density change is nil is invisible to the density
   constraint: the solve can leave it in the pressure, and what it pushes is divergence-free.
2. **One converged step from rest.** The scene's first step with a tight tolerance (density
   ``--tolerance``, divergence 10x it, up to ``--max-iterations``) and at most ``--dt``. In a
   discrete equilibrium nothing would move. Printed: the acceleration |v|/dt it leaves, by
   region (the layer by the walls, the next, the deep interior, the top two layers), and the
   pressure of the middle column layer by layer against rho0 g depth, with its odd-even part
   p_k - (p_k-1 + p_k+1) / 2 (zero for any linear profile).

DFSPH only (the pressure is the solver's kappa rho). Nothing is written to disk.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from coffeesim.scene import SceneError, load_scene
from coffeesim.sim.simulation import Simulation
from coffeesim.sph import kernels

DEFAULT_SCENE = Path(__file__).resolve().parent / "scenes" / "still_tank.toml"


def density_change(solver, state, dv: np.ndarray, dt: float) -> np.ndarray:
    """Delta rho_i [kg/m^3] (n,) in one step dt of the velocity change dv (n, 3): the SPH
    continuity sum m_i (sum_j (dv_i - dv_j) . dW_ij + w_i dv_i . sum_b psi_b dW_ib), walls at
    rest, as the DFSPH kernels evaluate it."""
    nb = solver.neighbours(state)
    x, m = state["x"], state["mass"]
    i = np.repeat(np.arange(len(x)), np.diff(nb.ff_off))
    j = nb.ff_idx.astype(np.int64)
    pair = nb.ff_g * np.einsum("ij,ij->i", dv[i] - dv[j], x[i] - x[j])
    fluid = np.bincount(i, weights=pair, minlength=len(x))
    wall = solver.wall_weights(state) * np.einsum("ij,ji->i", dv, nb.wall_grad)
    return dt * m * (fluid + wall)


def lattice_indices(x: np.ndarray, spacing: float) -> np.ndarray:
    """Integer lattice coordinates (n, 3) of positions laid out at ``spacing``."""
    return np.rint((x - x.min(axis=0)) / spacing).astype(np.int64)


def blind_modes(sim: Simulation, dt: float) -> dict[str, tuple[float, float, float]]:
    """Per pressure field: (mean a_y [m/s^2], its spread [m/s^2], mean |d rho| / rho0) deep
    inside the liquid, printed as a table."""
    solver, st = sim.solver, sim.state
    solver.compute_density(st)
    x, m, rho = st["x"], st["mass"], st["density"]
    s, h = sim.spacing, sim.params.h
    ix = lattice_indices(x, s)
    g = float(np.linalg.norm(sim.params.gravity))
    rho0 = sim.params.rest_density
    top = x[:, 1].max() + 0.5 * s
    hydro = rho0 * g * (top - x[:, 1])  # Pa
    inside = np.all(ix >= np.ceil(2 * h / s), axis=1) & np.all(
        ix <= ix.max(axis=0) - np.ceil(2 * h / s), axis=1
    )
    centre = int(np.argmin(np.linalg.norm(x - x[inside].mean(axis=0), axis=1)))
    modes = {
        "hydrostatic rho0 g depth": hydro,
        "the same, sign flipped per layer": hydro * (-1.0) ** ix[:, 1],
        "3-D checkerboard x hydrostatic": hydro * (-1.0) ** ix.sum(axis=1),
        "one particle's bump": np.where(np.arange(len(x)) == centre, hydro[centre], 0.0),
    }
    wall = solver.wall_weights(st)
    pairs = solver.pair_arguments(st, wall)
    print(f"1. The pressure operator's blind modes ({inside.sum():,} particles deep inside, "
          f"dt = {dt * 1e3:g} ms)")  # fmt: skip
    print(f"   {'pressure field':34} {'mean a_y':>9} {'layer spread':>12} {'|d rho| / rho0':>15}")
    print(f"   {'':34} {'[m/s^2]':>9} {'[m/s^2]':>12} {'per step':>15}")
    results = {}
    for name, p in modes.items():
        vt = np.zeros((3, len(x)))
        kernels.pressure_velocity_update(vt, p * (m / rho) ** 2, *pairs, dt)
        dv = np.ascontiguousarray(vt.T)
        a_y = dv[inside, 1] / dt
        drho = np.abs(density_change(solver, st, dv, dt)[inside]).mean() / rho0
        results[name] = (float(a_y.mean()), float(a_y.std()), float(drho))
        print(f"   {name:34} {a_y.mean():+9.2f} {a_y.std():12.2f} {drho:15.2e}")
    print("   A field with a large force and no density change is one the density constraint"
          " cannot see.")  # fmt: skip
    return results


def converged_step(sim: Simulation) -> None:
    st = sim.state
    s = sim.spacing
    x0 = st["x"].copy()
    ix = lattice_indices(x0, s)
    info = sim.step(dt_max=sim.scene.simulation.max_time_step)
    dt = sim.time
    a = st["v"] / dt
    wall_d = (
        cKDTree(sim.boundary.positions).query(x0)[0] / s
        if len(sim.boundary)
        else np.full(len(x0), np.inf)
    )
    y_top = x0[:, 1].max()
    top = x0[:, 1] > y_top - 1.5 * s
    regions = {
        "layer by the walls": wall_d < 1.5,
        "second layer": (wall_d >= 1.5) & (wall_d < 2.5),
        "deep interior": (wall_d >= 3.0) & ~top & (x0[:, 1] < y_top - 2.5 * s),
        "top two layers": top & (wall_d >= 3.0),
    }
    print(f"\n2. One converged step from rest: dt = {dt * 1e3:g} ms, "
          f"{info.pressure_iterations} pressure iterations, mean density error "
          f"{info.density_error:.1e}, {info.wall_hits} safety-net corrections")  # fmt: skip
    print(f"   {'region':20} {'n':>6} {'mean |a|':>9} {'max |a|':>9} {'mean a_y':>9}  [m/s^2]")
    for name, sel in regions.items():
        if not sel.any():
            continue
        mag = np.linalg.norm(a[sel], axis=1)
        print(f"   {name:20} {sel.sum():6d} {mag.mean():9.2f} {mag.max():9.2f} "
              f"{a[sel, 1].mean():+9.2f}")  # fmt: skip
    if "kappa" not in st:
        return
    p = st["kappa"] * st["density"]
    mid = np.rint(np.median(ix[:, [0, 2]], axis=0)).astype(np.int64)
    col = np.where((ix[:, 0] == mid[0]) & (ix[:, 2] == mid[1]))[0]
    col = col[np.argsort(x0[col, 1])]
    g = float(np.linalg.norm(sim.params.gravity))
    rho0 = sim.params.rest_density
    print("\n   The middle column, bottom to top (pressure in Pa):")
    print(f"   {'layer':>5} {'y [mm]':>7} {'p':>8} {'rho0 g d':>9} {'odd-even':>9} {'a_y':>7}")
    for k, i in enumerate(col):
        hydro = rho0 * g * (y_top + 0.5 * s - x0[i, 1])
        odd_even = p[i] - 0.5 * (p[col[k - 1]] + p[col[k + 1]]) if 0 < k < len(col) - 1 else 0
        print(f"   {k:5d} {x0[i, 1] * 1e3:7.1f} {p[i]:8.1f} {hydro:9.1f} {odd_even:+9.1f} "
              f"{a[i, 1]:+7.2f}")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default=str(DEFAULT_SCENE))
    ap.add_argument("--dt", type=float, default=5e-4, help="s, the step's largest dt")
    ap.add_argument("--tolerance", type=float, default=1e-7, help="mean density error")
    ap.add_argument("--max-iterations", type=int, default=5000)
    args = ap.parse_args(argv)
    try:
        scene = load_scene(args.scene)
    except (OSError, SceneError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if scene.simulation.solver != "dfsph":
        print(f"error: {args.scene}: [simulation] solver is {scene.simulation.solver!r}; "
              "this benchmark reads DFSPH's pressure", file=sys.stderr)  # fmt: skip
        return 2
    update = {
        "max_time_step": args.dt,
        "min_time_step": min(scene.simulation.min_time_step, 0.5 * args.dt),
        "density_tolerance": args.tolerance,
        "divergence_tolerance": 10 * args.tolerance,
        "max_iterations": args.max_iterations,
    }
    scene = scene.model_copy(update={"simulation": scene.simulation.model_copy(update=update)})
    print(f"{args.scene}: {scene.simulation.particle_spacing * 1e3:g} mm spacing")
    blind_modes(Simulation(scene), 1e-3)
    converged_step(Simulation(scene))
    return 0


if __name__ == "__main__":
    sys.exit(main())
