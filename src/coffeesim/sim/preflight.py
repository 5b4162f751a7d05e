"""Pre-flight: what a scene will cost and what in it is probably not meant, known before it
runs. ``check_size`` refuses a scene this machine cannot hold; ``estimate`` gives the particle
count, memory and a rough wall time; ``scene_warnings`` lists settings that work but are likely
mistakes, one line each. Each returns what it found; none changes the simulation.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..geometry.sampling import block_volume
from .guards import SimulationError

if TYPE_CHECKING:
    from ..scene import Scene
    from ..sph.emitter import Emitter
    from ..sph.solver import FluidParameters
    from .world import World

# Memory per particle, measured on the dam-break benchmark and rounded up: the state,
# neighbour lists with per-pair gradient factors (about 33 neighbours at h = 2 spacings) and solver
# scratch arrays. Boundary particles keep only positions, volumes and their grid.
BYTES_PER_FLUID_PARTICLE = 2000
BYTES_PER_BOUNDARY_PARTICLE = 200
MEMORY_FRACTION = 0.8
PARTICLE_STEPS_PER_SECOND = 4e5
"""Pace of the DFSPH dam-break benchmark on a 2-core laptop; for rough time estimates only."""


@dataclass(frozen=True)
class Estimate:
    """What a scene will cost, known before it runs (rough: the pace is this machine's)."""

    particles: int
    wall_particles: int
    memory_bytes: int
    steps: int  # from the time-step limits at the expected speed
    wall_seconds: float

    def describe(self) -> str:
        minutes = self.wall_seconds / 60.0
        pace = f"{minutes:.0f} min" if minutes >= 1.5 else f"{self.wall_seconds:.0f} s"
        return (
            f"about {self.particles:,} particles (+{self.wall_particles:,} wall), "
            f"{self.memory_bytes / 2**20:,.0f} MiB, {self.steps:,} steps, roughly {pace}"
        )


def half_extents(block) -> np.ndarray:
    """Half extents [m] of a spawn block's bounding box (x, y, z)."""
    if block.shape == "box":
        return np.asarray(block.size, dtype=np.float64) / 2
    return np.array([block.radius, block.height / 2, block.radius])


def memory_bytes(fluid: int, boundary: int) -> int:
    """Memory [bytes] a run needs for that many liquid and wall particles."""
    return fluid * BYTES_PER_FLUID_PARTICLE + boundary * BYTES_PER_BOUNDARY_PARTICLE


def available_memory() -> int:
    """Bytes of physical memory available now (Linux); a large number where unknown."""
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 1 << 50


def estimated_counts(scene: Scene, world: World, emitters: Sequence[Emitter]) -> tuple[int, int]:
    """(liquid, wall) particles the scene will have at most, before they are made: the
    blocks, the pours over the whole run and the cup's fill; the walls' area in spacings^2."""
    s = scene.simulation.particle_spacing
    fluid = 0
    for block in scene.spawn:
        if block.count is not None:
            fluid += block.count
        else:
            fluid += round(block_volume(block.shape, block.size, block.radius, block.height) / s**3)
    poured = sum(e.emitted_volume(scene.simulation.duration) for e in emitters)
    if world.cup is not None and scene.cup.fill > 0.0:
        poured += scene.cup.fill * world.cup.capacity_ml * 1e-6
    fluid += round(poured / s**3)
    area = sum(obj.mesh.area for obj in world.objects)
    tank = scene.tank
    if tank is not None:
        e = np.subtract(tank.max, tank.min)
        area += 2 * (e[0] * e[1] + e[1] * e[2]) + e[0] * e[2] * (1 if tank.open_top else 2)
    if scene.table.enabled:
        area += scene.table.size[0] * scene.table.size[1]
    return fluid, math.ceil(area / s**2)


def check_size(scene: Scene, world: World, emitters: Sequence[Emitter]) -> None:
    """Refuses a scene this machine's memory cannot hold (SimulationError naming the spacing)."""
    fluid, boundary = estimated_counts(scene, world, emitters)
    spacing = scene.simulation.particle_spacing
    need = memory_bytes(fluid, boundary)
    have = available_memory()
    if need > MEMORY_FRACTION * have or fluid + boundary >= 2**31 - 1:
        raise SimulationError(
            f"[simulation] particle_spacing: {spacing:g} m needs about {fluid:,} liquid "
            f"and {boundary:,} wall particles ({need / 2**30:.1f} GiB), more than the "
            f"{have / 2**30:.1f} GiB of memory available; use a larger particle_spacing "
            "or smaller blocks"
        )


def estimate(scene: Scene, world: World, emitters: Sequence[Emitter], params: FluidParameters,
             boundary: int, expected_speed: float) -> Estimate:  # fmt: skip
    """Particle count, memory and a rough wall time, before running: ``boundary`` wall
    particles, the liquid at ``expected_speed`` [m/s]."""
    fluid, _ = estimated_counts(scene, world, emitters)
    need = memory_bytes(fluid, boundary)
    p = params
    dt = min(p.max_time_step, p.cfl * 0.4 * p.spacing / max(expected_speed, 1e-9))
    if p.effective_kinematic_viscosity > 0:
        dt = min(dt, 0.125 * p.h**2 / p.effective_kinematic_viscosity)
    if scene.simulation.solver != "dfsph":
        dt = min(dt, 0.4 * p.h / (p.sound_speed + expected_speed))
    steps = math.ceil(scene.simulation.duration / dt)
    return Estimate(fluid, boundary, need, steps, steps * fluid / PARTICLE_STEPS_PER_SECOND)


def scene_warnings(scene: Scene, world: World, params: FluidParameters, mixed: bool,
                   steps: int) -> list[str]:  # fmt: skip
    """Settings that work but are probably not what the user meant, one line each: ``mixed``
    whether the particles carry liquids or heat, ``steps`` the estimate's step count."""
    out = []
    tank = scene.tank
    for k, block in enumerate(scene.spawn, start=1):
        half = half_extents(block)
        lo = np.asarray(block.center) - half
        hi = np.asarray(block.center) + half
        if tank is not None:
            inner_lo = np.asarray(tank.min)
            inner_hi = np.array([tank.max[0], np.inf if tank.open_top else tank.max[1],
                                 tank.max[2]])  # fmt: skip
            outer_lo = inner_lo - params.spacing
            outer_hi = np.asarray(tank.max) + params.spacing
            inside = np.all(lo >= inner_lo - 1e-9) and np.all(hi <= inner_hi + 1e-9)
            apart = np.any(hi <= outer_lo) or np.any(lo >= outer_hi)
            if not inside and not apart:
                out.append(
                    f"[[spawn]] #{k} reaches into the tank walls; its particles there start "
                    "inside a wall and are pushed out at the first step"
                )
                continue
        table = scene.table
        on_table = np.all(np.abs(np.asarray(block.center)[[0, 2]]) < np.asarray(table.size) / 2)
        if table.enabled and lo[1] < 0.0 and on_table and (tank is None or apart):
            out.append(
                f"[[spawn]] #{k} reaches {-lo[1]:.3g} m below the table top (y = 0); "
                "those particles start inside the table and are pushed out at the first step"
            )
    cup = world.cup
    if tank is not None and cup is not None:
        lo, hi = cup.mesh.bounds
        if np.any(lo < np.asarray(tank.min) - 1e-9) or np.any(
            hi[[0, 2]] > np.asarray(tank.max)[[0, 2]] + 1e-9
        ):
            out.append(
                "the cup is not inside the tank: it crosses the tank walls, and liquid "
                "near them sees both; move [cup] position or enlarge the tank"
            )
    duration = scene.simulation.duration
    for k, pour in enumerate(scene.pour, start=1):
        if pour.start >= duration:
            out.append(
                f"[[pour]] #{k} starts at {pour.start:g} s, after the run ends "
                f"({duration:g} s): it pours nothing"
            )
    solver = scene.simulation.solver
    if mixed and solver != "dfsph":
        out.append(
            f"[simulation] solver: {solver} keeps one rest density (the [liquid]'s), so "
            "mixed or heated liquid does not sink or rise by its density; use dfsph for that"
        )
    p = params
    nu = p.effective_kinematic_viscosity
    if nu > 0 and 0.125 * p.h**2 / nu < 0.1 * p.max_time_step:
        out.append(
            f"the viscosity limits the time step to {0.125 * p.h**2 / nu:.2g} s "
            f"(0.125 h^2 / nu, explicit viscosity): about {steps:,} steps; "
            "a larger particle_spacing shortens the run (the step grows with its square)"
        )
    return out
