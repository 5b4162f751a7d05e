"""Simulation: from a Scene to particles, walls and a solver, and the step loop that writes
frames to the cache.

``Simulation(scene)`` validates what the scene asks for against this machine (particle count,
memory), builds the liquid blocks, the tank and table walls and the solver; ``run`` steps it
to the scene's duration, writing a frame at every 1/fps of simulated time (frame 0 is the
initial state), reporting progress and stopping cleanly when asked to. NaN or runaway speeds
stop the run with a ``BlowUpError`` that says what, when and where; frames already written
are kept.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ..geometry.sampling import (
    SamplingError,
    block_volume,
    box_lattice,
    cavity_lattice,
    cylinder_lattice,
    random_in_block,
)
from ..geometry.walls import Wall, mesh_wall, table_wall, tank_wall, wall_thickness
from ..runfolder import FrameWriter, OutputError
from ..scene import Scene, scene_to_toml
from ..scene.model import is_contained_path
from ..sph.boundary_akinci2012 import BoundaryParticles, wall_offset
from ..sph.classic import Classic
from ..sph.dfsph import DFSPH
from ..sph.emitter import Emitter
from ..sph.energy_budget import EnergyBudget, mechanical_energy
from ..sph.heat_cleary1999 import CupHeat, HeatConduction, cup_heat_capacity
from ..sph.mixing_cleary1999 import LiquidMix, Mixing
from ..sph.neighbours import zorder_permutation
from ..sph.safety_net import SafetyNet
from ..sph.solver import FluidParameters, Solver, StepInfo
from ..sph.state import ParticleState
from ..sph.wcsph import WCSPH
from . import checkpoint, preflight
from .guards import BlowUpError, Guards, SimulationError
from .preflight import Estimate, half_extents
from .world import World, WorldError, build_world, scene_objects

SOLVERS: dict[str, type[Solver]] = {"dfsph": DFSPH, "wcsph": WCSPH, "classic": Classic}

DEFAULT_ARTIFICIAL_VISCOSITY = {"dfsph": 0.0, "wcsph": 0.1, "classic": 0.1}
"""Monaghan's alpha when the scene leaves it unset: the explicit solvers need it."""

REORDER_EVERY = 25
"""Steps between reorderings of the particles along a Z-order curve (cache locality)."""

SAFETY_MARGIN = 0.1
"""Closest a particle centre may come to a wall surface, in spacings. The wall pressure
keeps the liquid about 0.3-0.5 spacings away (less where it presses hardest), so the safety
net only catches what the pressure did not stop."""

OBJECT_REACH = 0.08
"""How far [m] around the cup, the nozzles and the liquid blocks a machine's surface is made a
wall (a whole machine at a few millimetres would be hundreds of thousands of wall particles);
liquid that splashes farther is removed and counted as escaped."""

ESCAPE_DISTANCE = 1.0
"""Particles farther than this [m] outside the box around all walls and liquid are removed
and counted as escaped (e.g. liquid that ran off the edge of the table)."""


_NO_WALL = Wall("none", np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), 0.0, 0.0)


def unsafe_output_message(path: str) -> str:
    return (
        f"[output] dir: {path!r} is not a relative path below the current folder; a scene file "
        "cannot send a run's files elsewhere (give coffeesim run --out to choose a folder)"
    )


@dataclass(frozen=True)
class Progress:
    """Where a run stands (passed to the progress callback after each step)."""

    frame: int  # frames written so far
    frames: int  # frames the run will write
    time: float  # simulated time [s]
    duration: float  # s
    steps: int
    particles: int
    elapsed: float  # wall time [s] since the run started
    steps_per_second: float

    @property
    def fraction(self) -> float:
        return min(self.time / self.duration, 1.0) if self.duration > 0 else 1.0

    @property
    def eta(self) -> float | None:
        """Estimated wall time [s] left, from the pace so far."""
        if self.fraction <= 0.0:
            return None
        return self.elapsed * (1.0 - self.fraction) / self.fraction


@dataclass
class RunSummary:
    """What a run did; also stored in the run's run.json."""

    status: str = "running"  # running | finished | cancelled | failed
    message: str = ""
    solver: str = ""
    particles: int = 0
    boundary_particles: int = 0
    steps: int = 0
    frames: int = 0
    simulated_time: float = 0.0  # s
    wall_time: float = 0.0  # s, stepping loop, first step included
    first_step_time: float = 0.0  # s, includes numba compilation on a first run
    particle_steps_per_second: float = 0.0
    mean_density_error: float = 0.0  # mean over steps of the mean relative compression
    max_density_error: float = 0.0
    mean_pressure_iterations: float = 0.0
    mean_divergence_iterations: float = 0.0
    mean_time_step: float = 0.0  # s
    time_step_limits: dict = field(default_factory=dict)  # limit name -> steps it was active
    escaped: int = 0  # particles removed for leaving the scene
    inside_solid: int = 0  # particles whose centre ended inside a wall, cup or machine
    emitted: int = 0  # particles the pours added
    emitted_volume: float = 0.0  # m^3 the pours added
    pour_skipped: int = 0  # pour particles not emitted: their site was taken by liquid
    wall_hits: int = 0  # safety-net corrections
    resumed_from_frame: int = 0  # 0: a run from the start; k: continued after frame k - 1

    def to_dict(self) -> dict:
        return asdict(self)


class Simulation:
    """A scene made ready to step (see the module docstring)."""

    def __init__(self, scene: Scene, base_dir: str | Path | None = None):
        """base_dir: the folder model paths in the scene are relative to (the scene file's
        folder; default: the current folder)."""
        self.scene = scene
        sim = scene.simulation
        self.liquid = scene.liquid.resolve()
        self.spacing = sim.particle_spacing
        self.h = sim.support_radius
        try:
            self.world: World = build_world(scene, base_dir)
        except WorldError as exc:
            raise SimulationError(str(exc)) from None
        self.emitters = self._emitters()
        preflight.check_size(scene, self.world, self.emitters)

        self.expected_speed = self._expected_speed()
        self.params = FluidParameters(
            spacing=self.spacing,
            h=self.h,
            rest_density=self.liquid.density,
            viscosity=self.liquid.viscosity,
            surface_tension=self.liquid.surface_tension,
            gravity=tuple(sim.gravity),
            expected_speed=self.expected_speed,
            cfl=sim.cfl,
            max_time_step=sim.max_time_step,
            min_time_step=sim.min_time_step,
            density_tolerance=sim.density_tolerance,
            divergence_tolerance=sim.divergence_tolerance,
            max_iterations=sim.max_iterations,
            xsph=sim.xsph,
            stiffness=sim.stiffness,
            speed_of_sound=sim.speed_of_sound,
            buoyancy=sim.buoyancy,
            artificial_viscosity=(
                sim.artificial_viscosity
                if sim.artificial_viscosity is not None
                else DEFAULT_ARTIFICIAL_VISCOSITY[sim.solver]
            ),
        )
        solver_cls = SOLVERS[sim.solver]
        self.walls = self._walls(solver_cls.kernel)
        self.boundary = BoundaryParticles(
            [(w.samples, w.friction) for w in self.walls],
            self.h,
            self.liquid.density,
            solver_cls.kernel,
        )
        solids = self.walls or [_NO_WALL]
        net = SafetyNet(
            np.concatenate([w.solid_lo for w in solids]),
            np.concatenate([w.solid_hi for w in solids]),
            np.concatenate([np.full(len(w.solid_lo), w.restitution) for w in solids]),
            SAFETY_MARGIN * self.spacing,
            sdfs=[(w.sdf, w.restitution) for w in self.walls if w.sdf is not None],
        )
        self.solver = solver_cls(self.params, self.boundary, net)
        self.mix, self.heat = self._transport()
        self.state, spawn_warnings = self._spawn()
        self.warnings = [
            *preflight.scene_warnings(
                scene, self.world, self.params, self.mix is not None, self.estimate().steps
            ),
            *spawn_warnings,
        ]
        self._domain = self._domain_box()
        self.time = 0.0
        self.steps = 0
        self.guards = Guards(
            sim.max_speed or max(10.0 * self.expected_speed, 1.0), sim.min_time_step,
            sim.solver, self.liquid.density,
        )  # fmt: skip
        self.next_id = len(self.state)
        self.summary = RunSummary(
            solver=sim.solver,
            particles=len(self.state),
            boundary_particles=len(self.boundary),
        )

    def estimate(self) -> Estimate:
        """Particle count, memory and a rough wall time, before running (preflight.py)."""
        return preflight.estimate(
            self.scene, self.world, self.emitters, self.params, len(self.boundary),
            self.expected_speed,
        )  # fmt: skip

    # -- set-up -------------------------------------------------------------------------------
    def _transport(self) -> tuple[LiquidMix | None, HeatConduction | None]:
        """Mixing and heat as the scene's [physics] asks (module docstrings of
        sph.mixing_cleary1999 and sph.heat_cleary1999). A scene with one liquid and no heat
        gets neither, and its particles carry no fields for them."""
        scene = self.scene
        liquids = scene.liquids()
        heat_on = scene.heat_on
        if len(liquids) == 1 and not heat_on:
            return None, None
        mix = LiquidMix(liquids, temperature_laws=heat_on)
        transport: list = []
        if scene.mixing_on and len(liquids) > 1:
            transport.append(Mixing(scene.physics.mixing_diffusivity, self.h))
        heat = None
        if heat_on:
            physics = scene.physics
            cup_walls = [np.full(len(w.samples), w.name == "cup") for w in self.walls]
            cup_walls = np.concatenate(cup_walls or [np.zeros(0, dtype=bool)])
            heat = HeatConduction(
                mix, cup_walls, self._cup_heat(), physics.air_temperature,
                physics.air_heat_transfer, physics.wall_heat_transfer, self.spacing, self.h,
            )  # fmt: skip
            transport.append(heat)
        transport.append(mix)  # properties follow the new fractions and temperatures
        self.solver.transport = tuple(transport)
        return mix, heat

    def _cup_heat(self) -> CupHeat | None:
        """The cup as a body of heat: its heat capacity ([cup] heat_capacity, else from its
        model and material), outside area (half its mesh's) and start temperature."""
        cup = self.world.cup
        if cup is None:
            return None
        settings = self.scene.cup
        capacity = settings.heat_capacity
        if capacity is None:
            capacity = cup_heat_capacity(cup.mesh, cup.material)
        start = settings.temperature
        start = self.scene.physics.air_temperature if start is None else start
        return CupHeat(float(capacity), 0.5 * float(cup.mesh.area), float(start))

    def _source(self, pour_index: int | None) -> tuple[int, float | None]:
        """(liquid index, start temperature [°C] or None without heat) of the [liquid]
        (pour_index None) or of a [[pour]] (0-based)."""
        scene = self.scene
        if pour_index is None:
            settings, given = scene.liquid, None
        else:
            settings = scene.pour_liquids()[pour_index]
            given = scene.pour[pour_index].temperature
        index = scene.liquids().index(settings.resolve())
        if self.heat is None:
            return index, None
        return index, given if given is not None else settings.start_temperature

    def _emitters(self) -> list[Emitter]:
        """One emitter per nozzle of each [[pour]] (a pour from all spouts shares its flow)."""
        out = []
        self._emitter_pour: list[int] = []  # the [[pour]] (0-based) of each emitter
        duration = self.scene.simulation.duration
        nozzles = self.world.nozzles
        for k, pour in enumerate(self.scene.pour, start=1):
            where = f"[[pour]] #{k}"
            if pour.position is not None:
                direction = pour.direction if pour.direction is not None else (0.0, -1.0, 0.0)
                chosen = [(pour.position, direction, pour.diameter)]
            elif not nozzles:
                what = (
                    "there is no [machine]"
                    if self.world.machine is None
                    else f"the machine {self.world.machine.model!r} has no spouts"
                )
                raise SimulationError(
                    f"{where} position: required because {what}; give position, direction "
                    "and diameter of the nozzle"
                )
            elif pour.spout is not None:
                if pour.spout > len(nozzles):
                    raise SimulationError(
                        f"{where} spout: {pour.spout} is not a spout of the machine "
                        f"{self.world.machine.model!r}, which has {len(nozzles)} "
                        f"(numbered from 1)"
                    )
                n = nozzles[pour.spout - 1]
                chosen = [(n.position, n.direction, n.diameter)]
            else:
                chosen = [(n.position, n.direction, n.diameter) for n in nozzles]
            stop = pour.stop if pour.stop is not None else math.inf
            self._emitter_pour += [k - 1] * len(chosen)
            for position, direction, diameter in chosen:
                out.append(
                    Emitter(
                        position, direction, diameter, pour.flow_rate / len(chosen),
                        pour.start, min(stop, duration + 1.0), self.spacing,
                    )
                )  # fmt: skip
        return out

    def _expected_speed(self) -> float:
        """Largest speed [m/s] the scene should reach: a free fall from the top of the liquid
        or the highest nozzle to the floor, plus the fastest initial or exit velocity."""
        floor = self.scene.tank.min[1] if self.scene.tank is not None else 0.0
        top = floor + self.spacing
        v0 = 0.0
        for block in self.scene.spawn:
            top = max(top, block.center[1] + half_extents(block)[1])
            v0 = max(v0, float(np.linalg.norm(block.velocity)))
        for e in self.emitters:
            top = max(top, float(e.position[1]))
            v0 = max(v0, e.speed)
        if self.world.cup is not None and self.scene.cup.fill > 0.0:
            top = max(top, float(self.world.cup.mesh.bounds[1][1]))
        g = float(np.linalg.norm(self.scene.simulation.gravity))
        return math.sqrt(2.0 * g * (top - floor)) + v0 if g > 0 else max(v0, 0.1)

    def _walls(self, kernel: str) -> list[Wall]:
        s = self.spacing
        offset = wall_offset(s, self.h, kernel)
        walls = []
        tank = self.scene.tank
        if tank is not None:
            walls.append(
                tank_wall(
                    tank.min, tank.max, tank.open_top, s, offset, tank.restitution, tank.friction
                )
            )
        table = self.scene.table
        if table.enabled:
            exclude = None
            if tank is not None and tank.min[1] < s:
                t = wall_thickness(s, offset)
                exclude = (np.subtract(tank.min, t), np.add(tank.max, t))
            walls.append(
                table_wall(table.size, s, offset, table.restitution, table.friction, exclude)
            )
        reach = self._reach()
        meshes = [
            mesh_wall(
                obj.role, obj.mesh, obj.closed, s, offset, obj.restitution, obj.friction,
                bounds=reach if obj.role == "machine" else None,
            )
            for obj in self.world.objects
        ]  # fmt: skip
        if table.enabled and meshes:
            # The table under a machine's or cup's foot is covered: no liquid can reach it.
            table = walls[-1]
            above = table.samples + np.array([0.0, offset + s, 0.0])
            covered = np.zeros(len(above), dtype=bool)
            r_lo, r_hi = reach
            within = np.all((above >= r_lo) & (above <= r_hi), axis=1)
            for obj in self.world.objects:
                if obj.closed:
                    # A machine is a wall only within reach: beyond it the table stays.
                    mask = within if obj.role == "machine" else np.ones(len(above), dtype=bool)
                    covered[mask] |= obj.mesh.contains(above[mask])
            walls[-1] = replace(table, samples=table.samples[~covered])
        return walls + meshes

    def _reach(self) -> tuple[np.ndarray, np.ndarray]:
        """The box [m] liquid can get to: around the cup, the nozzles and the liquid blocks,
        grown by OBJECT_REACH (a machine is made a wall only there)."""
        pts = [e.position[None] for e in self.emitters]
        if self.world.cup is not None:
            pts.append(self.world.cup.mesh.bounds)
        for block in self.scene.spawn:
            half = half_extents(block)
            pts.append(np.array([np.subtract(block.center, half), np.add(block.center, half)]))
        if self.scene.tank is not None:
            pts.append(np.array([self.scene.tank.min, self.scene.tank.max]))
        if not pts:
            return np.full(3, -np.inf), np.full(3, np.inf)
        pts = np.concatenate(pts)
        return pts.min(axis=0) - OBJECT_REACH, pts.max(axis=0) + OBJECT_REACH

    def _spawn(self) -> tuple[ParticleState, list[str]]:
        """The liquid at the start (the [[spawn]] blocks and the cup's fill), Z-ordered, and
        the warnings about particles left out of it."""
        warnings: list[str] = []
        s = self.spacing
        rng = np.random.default_rng(self.scene.simulation.seed)
        xs, vs = [], []
        for k, block in enumerate(self.scene.spawn, start=1):
            where = f"[[spawn]] #{k}"
            if block.distribution == "uniform":
                if block.shape == "box":
                    pts = box_lattice(block.center, block.size, s)
                else:
                    pts = cylinder_lattice(block.center, block.radius, block.height, s)
                if block.count is not None:
                    if block.count > len(pts):
                        raise SimulationError(
                            f"{where} count: {block.count} is more than the {len(pts)} lattice "
                            f"sites of the block at particle_spacing {s:g} m; enlarge the block "
                            'or use distribution = "random"'
                        )
                    pts = pts[: block.count]  # lattice order is bottom layer first
            else:
                volume = block_volume(block.shape, block.size, block.radius, block.height)
                count = block.count or max(1, round(volume / s**3))
                try:
                    pts = random_in_block(
                        block.shape, block.center, s, count, rng,
                        size=block.size, radius=block.radius, height=block.height,
                    )  # fmt: skip
                except SamplingError as exc:
                    raise SimulationError(f"{where}: {exc}") from None
            pts, left_out = self._outside_objects(pts, where)
            warnings += left_out
            xs.append(pts)
            vs.append(np.broadcast_to(np.asarray(block.velocity, dtype=np.float64), pts.shape))
        cup = self.scene.cup
        if cup is not None and cup.fill > 0.0 and self.world.cup is not None:
            pts, _ = self._outside_objects(cavity_lattice(self.world.cup.mesh, s), None)
            n = round(cup.fill * self.world.cup.capacity_ml * 1e-6 / s**3)
            xs.append(pts[:n])
            vs.append(np.zeros((len(xs[-1]), 3)))
        x = np.concatenate(xs) if xs else np.zeros((0, 3))
        v = np.concatenate(vs) if vs else np.zeros((0, 3))
        n = len(x)
        state = self._liquid(x.astype(np.float64), v.astype(np.float64), 0, source=None)
        if n:
            state.reorder(zorder_permutation(state["x"], self.h))
        return state, warnings

    def _liquid(
        self, x: np.ndarray, v: np.ndarray, first_id: int, source: int | None, **extra
    ) -> ParticleState:
        """New liquid particles at rest density with the liquid's colour: positions [m] and
        velocities [m/s] (n, 3), ids from first_id, and extra fields. source: the [[pour]]
        (0-based) whose liquid and temperature they have; None: the [liquid]."""
        n = len(x)
        if self.mix is not None:
            liquid, temperature = self._source(source)
            fields = self.mix.new_fields(liquid, temperature, n)
            return ParticleState(
                x=x,
                v=v,
                mass=self.solver.particle_mass(fields["rest_density"]),
                density=fields["rest_density"].copy(),
                id=np.arange(first_id, first_id + n, dtype=np.int64),
                **fields,
                **extra,
            )
        return ParticleState(
            x=x,
            v=v,
            mass=np.full(n, self.solver.particle_mass()),
            density=np.full(n, self.liquid.density),
            color=np.tile(np.asarray(self.liquid.color, dtype=np.float32), (n, 1)),
            id=np.arange(first_id, first_id + n, dtype=np.int64),
            **extra,
        )

    def _outside_objects(self, pts: np.ndarray, where: str | None) -> tuple[np.ndarray, list[str]]:
        """The points [m] not inside (or within half a spacing of) a cup or machine, and a
        warning per solid saying how many of the block named by where were left out. Pushed
        out instead, they could leave on the far side of a thin wall."""
        keep = np.ones(len(pts), dtype=bool)
        warnings = []
        for w in self.walls:
            if w.sdf is not None and len(pts):
                inside = w.sdf.distance(pts) < 0.5 * self.spacing
                if inside.any() and where is not None:
                    warnings.append(
                        f"{where}: {int((inside & keep).sum())} of its particles lie inside the "
                        f"{w.name} and are left out"
                    )
                keep &= ~inside
        return pts[keep], warnings

    def _domain_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Where particles are simulated: ESCAPE_DISTANCE around the walls and the liquid,
        and with a machine only the part of it that is a wall (beyond, liquid would fall
        into a machine that is not there)."""
        if self.world.machine is not None:
            return self._reach()
        pts = [self.boundary.positions, self.state["x"], *(e.layer for e in self.emitters)]
        pts = np.concatenate([p for p in pts if len(p)]) if any(len(p) for p in pts) else None
        if pts is None:
            return np.full(3, -np.inf), np.full(3, np.inf)
        return pts.min(axis=0) - ESCAPE_DISTANCE, pts.max(axis=0) + ESCAPE_DISTANCE

    # -- stepping -----------------------------------------------------------------------------
    def step(self, dt_max: float = math.inf) -> StepInfo:
        """Advances by one solver step of at most dt_max [s]."""
        if self.steps and self.steps % REORDER_EVERY == 0 and len(self.state):
            self.state.reorder(zorder_permutation(self.state["x"], self.h))
        budget = self.solver.budget
        if len(self.state) == 0:
            dt = min(dt_max, self.params.max_time_step)
            self.time += dt
            self.steps += 1
            if budget is not None:
                budget.time = self.time
            self._emit_booked(self.time - dt, self.time)
            return StepInfo(dt=dt, limit="max_time_step")
        info = self.solver.step(self.state, dt_max)
        t0 = self.time
        self.time += info.dt
        self.steps += 1
        self.guards.check(self.state, info, self.time, self.steps)
        e0 = self.energy() if budget is not None else 0.0
        self._remove_escaped()
        if budget is not None:
            budget.outside("removal", e0, self.energy())
        self._emit_booked(t0, self.time)
        return info

    def _emit_booked(self, t0: float, t1: float) -> None:
        """The pours' guides and new particles over (t0, t1], booked as ``inflow`` with the
        energy budget when one is attached."""
        budget = self.solver.budget
        e0 = self.energy() if budget is not None else 0.0
        self._hold_inflow()
        self._emit(t0, t1)
        if budget is not None:
            budget.outside("inflow", e0, self.energy())

    def attach_budget(self, keep_steps: bool = True, per_particle: bool = False) -> EnergyBudget:
        """Records the liquid's energy budget from the next step on (energy_budget.py): the
        work of each force per step, and what the pours add and the domain's edge takes; with
        per_particle, also each particle's share of the solver's terms (by particle id)."""
        budget = EnergyBudget(
            np.asarray(self.params.gravity), keep_steps=keep_steps, per_particle=per_particle
        )
        budget.time = self.time
        self.solver.budget = budget
        return budget

    def energy(self) -> float:
        """The liquid's mechanical energy E [J] (energy_budget.mechanical_energy)."""
        st = self.state
        return mechanical_energy(st["mass"], st["x"], st["v"], self.params.gravity)

    def _hold_inflow(self) -> None:
        """Puts particles still in their first layer intervals back on their exit path."""
        st = self.state
        if "inflow_end" not in st:
            return
        held = st["inflow_end"] > self.time
        if held.any():
            age = self.time - st["inflow_start"][held]
            v = st["inflow_velocity"][held]
            st.place(held, st["inflow_origin"][held] + v * age[:, None], v)

    def _emit(self, t0: float, t1: float) -> None:
        """Adds the particles the pours release in (t0, t1], where they are at t1.

        A site with liquid closer than half a spacing is skipped (counted in the summary):
        two particles on top of each other would blow the pressure solve apart."""
        for e, pour in zip(self.emitters, self._emitter_pour, strict=True):
            x, v, t_emit = e.emit(t0, t1)
            if len(x) and len(self.state):
                x_old = self.state["x"]
                near = np.all(np.abs(x_old - e.position) < e.diameter + 4 * self.spacing, 1)
                if near.any():
                    d = np.linalg.norm(x[:, None, :] - x_old[near][None], axis=-1).min(axis=1)
                    free = d >= 0.5 * self.spacing
                    self.summary.pour_skipped += int((~free).sum())
                    x, v, t_emit = x[free], v[free], t_emit[free]
            n = len(x)
            if n == 0:
                continue
            new = self._liquid(
                x,
                v,
                self.next_id,
                pour,
                inflow_origin=x - v * (t1 - t_emit)[:, None],
                inflow_velocity=v,
                inflow_start=t_emit,
                inflow_end=t_emit + e.guide_time,
            )
            self.next_id += n
            self.summary.emitted += n
            self.summary.emitted_volume += n * self.spacing**3
            self.state.append(new)

    def _remove_escaped(self) -> None:
        lo, hi = self._domain
        x = self.state["x"]
        inside = np.all((x >= lo) & (x <= hi), axis=1)
        if not inside.all():
            self.summary.escaped += int((~inside).sum())
            self.state.keep(inside)

    def frame_arrays(self) -> dict[str, np.ndarray]:
        """The current state as frame arrays, in particle-id order, densities up to date."""
        if len(self.state):
            self.solver.compute_density(self.state)
        order = np.argsort(self.state["id"], kind="stable")
        st = self.state
        out = {
            "positions": st["x"][order],
            "velocities": st["v"][order],
            "densities": st["density"][order],
            "colors": st["color"][order],
            "ids": st["id"][order],
        }
        if self.mix is not None:
            out.update(self.mix.frame_arrays(st, order))
        if "temperature" in st:
            out["temperature"] = st["temperature"][order]  # °C
        return out

    # -- the run ------------------------------------------------------------------------------
    @property
    def frame_count(self) -> int:
        sim = self.scene.simulation
        return math.floor(sim.duration * sim.fps + 1e-9) + 1

    def run(
        self,
        out_dir: str | Path | None = None,
        *,
        force: bool = False,
        progress: Callable[[Progress], None] | None = None,
        cancel: Callable[[], bool] | None = None,
        resume: bool = False,
    ) -> RunSummary:
        """Steps to the scene's duration, writing frames to out_dir (default: [output] dir).

        progress is called after every step; cancel is polled between steps and a true
        answer stops the run, keeping the frames written ("cancelled"). A blow-up ends the
        run as "failed" and raises BlowUpError after the summary is stored. resume continues
        the run already in out_dir from its last complete frame (its frames then come out
        byte-identical to those of an uninterrupted run); with no frames there it starts anew.
        """
        sim = self.scene.simulation
        if out_dir is None and not is_contained_path(self.scene.output.dir):
            raise OutputError(unsafe_output_message(self.scene.output.dir))
        out = Path(out_dir if out_dir is not None else self.scene.output.dir)
        frames = self.frame_count
        first = checkpoint.resume(self, out) if resume else 0
        if first:
            writer = FrameWriter.resume(out)
        else:
            writer = FrameWriter(out, scene_to_toml(self.scene), sim.fps, force=force or resume)
            writer.write_objects(scene_objects(self.scene, self.world))
        # Also on resume: a run written before run.json said this gains it.
        writer.describe(self.spacing, self.scene.temperatures() if self.scene.heat_on else None)
        summary = self.summary
        writer.update(particle_count=len(self.state), summary=summary.to_dict())
        frame_dt = 1.0 / sim.fps
        errors, iters, div_iters, dts = [], [], [], []
        t_start = time.perf_counter()
        steps_before = self.steps
        try:
            if not first:
                writer.write_frame(self.time, self.frame_arrays(), checkpoint.capture(self))
            for k in range(max(first, 1), frames):
                target = k * frame_dt
                while self.time < target - 1e-12 * max(1.0, target):
                    if cancel is not None and cancel():
                        summary.status = "cancelled"
                        summary.message = f"stopped at t = {self.time:.3f} s"
                        return summary
                    remaining = target - self.time
                    t0 = time.perf_counter()
                    info = self.step(dt_max=remaining)
                    if self.steps == steps_before + 1:
                        summary.first_step_time = time.perf_counter() - t0
                    errors.append(info.density_error)
                    iters.append(info.pressure_iterations)
                    div_iters.append(info.divergence_iterations)
                    dts.append(info.dt)
                    summary.time_step_limits[info.limit] = (
                        summary.time_step_limits.get(info.limit, 0) + 1
                    )
                    summary.wall_hits += info.wall_hits
                    if progress is not None:
                        elapsed = time.perf_counter() - t_start
                        progress(
                            Progress(
                                frame=k, frames=frames, time=self.time, duration=sim.duration,
                                steps=self.steps, particles=len(self.state), elapsed=elapsed,
                                steps_per_second=self.steps / elapsed if elapsed > 0 else 0.0,
                            )
                        )  # fmt: skip
                self.time = max(self.time, target)  # absorb round-off at the frame time
                writer.write_frame(self.time, self.frame_arrays(), checkpoint.capture(self))
            summary.status = "finished"
        except (BlowUpError, OutputError) as exc:
            summary.status = "failed"
            summary.message = str(exc)
            raise
        except KeyboardInterrupt:
            summary.status = "cancelled"
            summary.message = f"interrupted at t = {self.time:.3f} s"
            raise
        finally:
            summary.wall_time = time.perf_counter() - t_start
            summary.steps = self.steps
            summary.resumed_from_frame = first
            summary.frames = writer.frame_count
            summary.simulated_time = self.time
            summary.particles = len(self.state)
            summary.inside_solid = self.solver.net.inside_count(self.state["x"])
            if dts:
                summary.mean_density_error = float(np.mean(errors))
                summary.max_density_error = float(np.max(errors))
                summary.mean_pressure_iterations = float(np.mean(iters))
                summary.mean_divergence_iterations = float(np.mean(div_iters))
                summary.mean_time_step = float(np.mean(dts))
                steady = summary.wall_time - summary.first_step_time
                if len(dts) > 1 and steady > 0:
                    summary.particle_steps_per_second = len(self.state) * (len(dts) - 1) / steady
            status = summary.status if summary.status != "running" else "failed"
            try:
                writer.finish(status, summary.message, summary=summary.to_dict())
            except OutputError:
                # A full disk may not take run.json either; the frames written are intact
                # and the error that stopped the run is already on its way up.
                if status != "failed":
                    raise
        return summary
