"""Cost of mixing + heat per step as a fraction of the whole step (DFSPH), on a milk pour into
a block of hot espresso in a box: runs the scene, timing each transport model's advance.

    python benchmarks/mixing_heat_cost.py [steps]
"""

from __future__ import annotations

import sys
import time

from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation

SCENE = """
[simulation]
particle_spacing = 0.002
duration = 10.0
[liquid]
preset = "espresso"
temperature = 90.0
[tank]
min = [-0.025, 0.0, -0.025]
max = [0.025, 0.08, 0.025]
[table]
enabled = false
[[spawn]]
center = [0.0, 0.015, 0.0]
size = [0.048, 0.03, 0.048]
[[pour]]
position = [0.0, 0.05, 0.0]
diameter = 0.008
flow_rate = 2e-5
liquid = "milk"
temperature = 60.0
[physics]
mixing_diffusivity = 1e-4
"""


def main(steps: int = 60) -> None:
    sim = Simulation(loads_scene(SCENE))
    spent = {type(m).__name__: 0.0 for m in sim.solver.transport}
    for model in sim.solver.transport:
        advance, key = model.advance, type(model).__name__

        def timed(state, solver, dt, advance=advance, name=key):
            t0 = time.perf_counter()
            advance(state, solver, dt)
            spent[name] += time.perf_counter() - t0

        model.advance = timed
    for _ in range(5):  # compilation and warm-up
        sim.step()
    for name in spent:
        spent[name] = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    total = time.perf_counter() - t0
    transport = sum(spent.values())
    print(f"{len(sim.state)} particles, {steps} steps, {total / steps * 1e3:.1f} ms per step")
    for name, t in spent.items():
        print(f"  {name:15s} {t / steps * 1e3:6.2f} ms per step ({t / total:5.1%})")
    print(
        f"  mixing + heat   {transport / steps * 1e3:6.2f} ms per step ({transport / total:5.1%}"
        f" of the step, {transport / (total - transport):5.1%} of the rest)"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 60)
