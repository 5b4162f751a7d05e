"""Does a thin coffee stream hold together? Akinci et al. (2013) surface tension on and off.

A nozzle of 3 particles across (9 per layer at 1.5 mm spacing) emits coffee downwards at a
flow rate (1 ml/s by default) into free air; particles that have fallen the drop height (8 cm)
are taken out, as if they had reached the cup. After the stream has reached the bottom, the
particles in flight are grouped into clusters (particles closer than LINK spacings are
connected, so a cluster is a piece of liquid that looks like one) at every sample time.

Run:  python benchmarks/stream_coherence.py [--flow 1e-6 3e-6 1e-5] [--spacing 0.0015]
      [--solver dfsph] [--duration 0.5] [--height 0.08]
Prints, per flow rate and run (surface tension on, off): the flow emitted (a layer waits while
liquid blocks the nozzle), particles in flight, clusters, lone particles, the share of particles
in the largest cluster and in clusters of at least 5, averaged over the samples, and wall time.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from coffeesim.sph.boundary_akinci2012 import BoundaryParticles
from coffeesim.sph.dfsph import DFSPH
from coffeesim.sph.neighbours import NeighbourGrid
from coffeesim.sph.safety_net import SafetyNet
from coffeesim.sph.solver import FluidParameters
from coffeesim.sph.state import ParticleState
from coffeesim.sph.wcsph import WCSPH

COFFEE = {"density": 988.0, "viscosity": 0.49e-3, "surface_tension": 0.060}
"""The coffee preset (src/coffeesim/scene/presets.toml)."""

LINK = 1.5
"""Particles closer than this many spacings belong to the same cluster (particle radius is
half a spacing, so this is touching with a quarter-spacing margin)."""

ROOM = 0.9
"""A new nozzle layer waits until no particle is closer than this many spacings."""

SAMPLE_EVERY = 0.01
"""Seconds between cluster counts once the stream has reached the bottom."""


def nozzle_layer(spacing: float) -> np.ndarray:
    """One layer of the nozzle: lattice points within 1.5 spacings of the axis (3 across)."""
    a = np.arange(-1, 2) * spacing
    gx, gz = np.meshgrid(a, a, indexing="ij")
    keep = gx**2 + gz**2 <= (1.5 * spacing) ** 2 + 1e-12 * spacing**2
    return np.column_stack([gx[keep], np.zeros(keep.sum()), gz[keep]])


def room(state: ParticleState, layer: np.ndarray, offset: float, spacing: float) -> bool:
    """Whether no particle is within ROOM spacings of the layer placed at height offset."""
    if len(state) == 0:
        return True
    pts = layer + np.array([0.0, offset, 0.0])
    d2 = ((state["x"][:, None, :] - pts[None, :, :]) ** 2).sum(axis=2)
    return bool(d2.min() >= (ROOM * spacing) ** 2)


def clusters(x: np.ndarray, link: float) -> np.ndarray:
    """Size of each connected cluster (pairs closer than link [m] connected)."""
    if len(x) == 0:
        return np.zeros(0, dtype=np.int64)
    grid = NeighbourGrid(link)
    grid.build(x)
    nb = grid.query(x)
    parent = np.arange(len(x))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(len(x)):
        for j in nb.indices[nb.offsets[i] : nb.offsets[i + 1]]:
            a, b = root(i), root(int(j))
            if a != b:
                parent[max(a, b)] = min(a, b)
    roots = np.array([root(i) for i in range(len(x))])
    return np.unique(roots, return_counts=True)[1]


def run(surface_tension: float, flow: float, args) -> dict:
    s = args.spacing
    h = 2.0 * s
    speed = math.sqrt(2.0 * 9.81 * args.height)
    params = FluidParameters(
        spacing=s, h=h, rest_density=COFFEE["density"], viscosity=COFFEE["viscosity"],
        surface_tension=surface_tension, gravity=(0.0, -9.81, 0.0), expected_speed=speed,
        artificial_viscosity=0.1 if args.solver == "wcsph" else 0.0,
    )  # fmt: skip
    boundary = BoundaryParticles([], h, COFFEE["density"])
    net = SafetyNet(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), 0.0)
    solver = (WCSPH if args.solver == "wcsph" else DFSPH)(params, boundary, net)
    mass = solver.particle_mass()
    layer = nozzle_layer(s)
    v0 = flow / (len(layer) * s * s)  # one layer of len(layer) particles per spacing
    state = ParticleState(x=np.zeros((0, 3)), v=np.zeros((0, 3)), mass=np.zeros(0),
                          density=np.zeros(0), id=np.zeros(0, dtype=np.int64))  # fmt: skip
    next_id = 0
    emitted_at = -math.inf  # y of the newest layer
    t = 0.0
    reached = None
    next_sample = None
    samples = []
    t0 = time.perf_counter()
    while t < args.duration:
        # A new layer once the last one has moved a spacing away from the nozzle (y = 0), and
        # only where it does not land on liquid that surface tension has pulled back up:
        # particles placed closer than the rest spacing get a pressure kick that sprays them.
        offset = 0.0 if len(state) == 0 else emitted_at + s
        if (emitted_at < -s + 1e-12 or len(state) == 0) and room(state, layer, offset, s):
            n = len(layer)
            new = ParticleState(
                x=layer + np.array([0.0, offset, 0.0]), v=np.tile([0.0, -v0, 0.0], (n, 1)),
                mass=np.full(n, mass), density=np.full(n, COFFEE["density"]),
                id=np.arange(next_id, next_id + n),
            )  # fmt: skip
            next_id += n
            state.append(new)
            emitted_at = offset
        info = solver.step(state, math.inf)
        t += info.dt
        emitted_at -= v0 * info.dt
        below = state["x"][:, 1] < -args.height
        if below.any():
            if reached is None:
                reached = t
                next_sample = t
            state.keep(~below)
        if next_sample is not None and t >= next_sample:
            sizes = clusters(state["x"], LINK * s)
            samples.append(
                (len(state), len(sizes), int((sizes == 1).sum()), sizes.max() / len(state),
                 sizes[sizes >= 5].sum() / len(state))
            )  # fmt: skip
            next_sample += SAMPLE_EVERY
    wall = time.perf_counter() - t0
    mean = np.mean(samples, axis=0) if samples else np.full(5, np.nan)
    return {
        "in_flight": mean[0], "clusters": mean[1], "lone": mean[2], "largest": mean[3],
        "in_5plus": mean[4], "samples": len(samples), "reached": reached, "wall": wall,
        "nozzle_speed": v0, "emitted": next_id * s**3 / t,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flow", type=float, nargs="+", default=[1e-6, 3e-6, 1e-5],
                    help="flow rates, m^3/s (1e-6 = 1 ml/s)")  # fmt: skip
    ap.add_argument("--spacing", type=float, default=0.0015, help="m")
    ap.add_argument("--height", type=float, default=0.08, help="drop height, m")
    ap.add_argument("--duration", type=float, default=0.5, help="simulated s")
    ap.add_argument("--solver", choices=["dfsph", "wcsph"], default="dfsph")
    args = ap.parse_args()
    print(
        f"{args.solver}, spacing {args.spacing * 1e3:g} mm, {args.height * 100:g} cm drop, "
        f"{args.duration:g} s; clusters linked below {LINK:g} spacings, averaged every "
        f"{SAMPLE_EVERY:g} s after the stream reached the bottom"
    )
    print(f"{'ml/s':>5} {'nozzle m/s':>10} {'surface tension':>15} {'emitted':>7} "
          f"{'in flight':>9} {'clusters':>8} {'lone':>6} {'largest':>7} {'in 5+':>6} "
          f"{'wall s':>7}")  # fmt: skip
    for flow in args.flow:
        for sigma in (COFFEE["surface_tension"], 0.0):
            r = run(sigma, flow, args)
            label = f"{sigma:g} N/m" if sigma > 0 else "off"
            print(
                f"{flow * 1e6:5g} {r['nozzle_speed']:10.3f} {label:>15} "
                f"{r['emitted'] * 1e6:7.2f} {r['in_flight']:9.1f} "
                f"{r['clusters']:8.1f} {r['lone']:6.1f} {r['largest']:7.0%} "
                f"{r['in_5plus']:6.0%} {r['wall']:7.1f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
