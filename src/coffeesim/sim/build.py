"""Build: from a Scene to the frozen ``Model`` a run steps on and its initial ``ParticleState``.

``build(scene)`` places the cup and machine (world.py), refuses a scene this machine cannot
hold (preflight.py), and makes what stays fixed while the run steps: the fluid parameters, the
walls (tank, table, cup, machine) with their boundary particles and safety net, one emitter per
nozzle of each pour, the liquids' mix and the bodies heat flows between, and the box beyond
which particles count as escaped. It also makes the liquid of the start (the spawn blocks and
the cup's fill) and returns the warnings about the scene, instead of keeping them anywhere.
What changes while stepping (the solver's neighbour lists and last step, the cup's temperature,
the guards' counter, the summary) belongs to ``Simulation``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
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
from ..scene import Liquid, Scene
from ..sph.boundary_akinci2012 import BoundaryParticles, wall_offset
from ..sph.classic import Classic
from ..sph.dfsph import DFSPH
from ..sph.emitter import Emitter
from ..sph.heat_cleary1999 import CupHeat, cup_heat_capacity
from ..sph.mixing_cleary1999 import LiquidMix, Mixing
from ..sph.neighbours import zorder_permutation
from ..sph.safety_net import SafetyNet
from ..sph.solver import FluidParameters, Solver, lattice_particle_mass
from ..sph.state import ParticleState
from ..sph.wcsph import WCSPH
from . import preflight
from .guards import SimulationError
from .preflight import Estimate, half_extents
from .world import World, WorldError, build_world

SOLVERS: dict[str, type[Solver]] = {"dfsph": DFSPH, "wcsph": WCSPH, "classic": Classic}

DEFAULT_ARTIFICIAL_VISCOSITY = {"dfsph": 0.0, "wcsph": 0.1, "classic": 0.1}
"""Monaghan's alpha when the scene leaves it unset: the explicit solvers need it."""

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

Box = tuple[np.ndarray, np.ndarray]
"""An axis-aligned box: its lowest and highest corners [m] (3,) each."""


@dataclass(frozen=True, eq=False)
class HeatBodies:
    """What the liquid exchanges heat with (sph.heat_cleary1999): the air at a fixed
    temperature and, through the walls, the cup as one body of heat. ``cup`` is the cup at the
    start; a run works on a copy of it, whose temperature changes as it goes."""

    cup_walls: np.ndarray  # (boundary particles,) bool: those of the cup
    cup: CupHeat | None  # None: no cup
    air_temperature: float  # °C
    air_heat_transfer: float  # W/(m^2 K), liquid or cup to air
    wall_heat_transfer: float  # W/(m^2 K), liquid to wall


@dataclass(frozen=True, eq=False)
class Model:
    """All of a run that stays fixed while it steps (see the module docstring): the scene and
    its resolved [liquid], the fluid parameters and the solver class, the placed cup and
    machine, the walls with their boundary particles and safety net, the emitters with the
    [[pour]] (0-based) each belongs to, the liquids' mix and the diffusion between them (None
    with one liquid and no heat), the heat bodies (None without heat), the box particles must
    stay in [m] and the speed [m/s] above which the run counts as blown up."""

    scene: Scene
    liquid: Liquid
    params: FluidParameters
    solver_class: type[Solver]
    world: World
    emitters: tuple[Emitter, ...]
    emitter_pours: tuple[int, ...]
    walls: tuple[Wall, ...]
    boundary: BoundaryParticles
    net: SafetyNet
    mix: LiquidMix | None
    mixing: Mixing | None
    heat: HeatBodies | None
    domain: Box
    max_speed: float

    @property
    def spacing(self) -> float:
        """Particle spacing [m]."""
        return self.params.spacing

    @property
    def h(self) -> float:
        """Support radius [m]."""
        return self.params.h

    @property
    def expected_speed(self) -> float:
        """Largest speed [m/s] the scene should reach (``largest_expected_speed``)."""
        return self.params.expected_speed

    def particle_mass(self, rest_density: float | np.ndarray | None = None) -> float | np.ndarray:
        """Rest mass [kg] of a particle at the liquid's (or the given) rest density [kg/m^3]."""
        return lattice_particle_mass(self.params, self.solver_class.kernel, rest_density)

    def estimate(self) -> Estimate:
        """Particle count, memory and a rough wall time, before running (preflight.py)."""
        return preflight.estimate(
            self.scene, self.world, self.emitters, self.params, len(self.boundary),
            self.expected_speed,
        )  # fmt: skip


def build(scene: Scene, base_dir: str | Path | None = None
          ) -> tuple[Model, ParticleState, list[str]]:  # fmt: skip
    """The scene's Model, its liquid at the start (Z-ordered) and the warnings about settings
    that work but are probably not meant, one line each. base_dir: the folder model paths in
    the scene are relative to (the scene file's folder; default: the current folder).
    Raises SimulationError (one line, says what to change) for a scene that cannot be run."""
    sim = scene.simulation
    try:
        world = build_world(scene, base_dir)
    except WorldError as exc:
        raise SimulationError(str(exc)) from None
    emitters, pours = pour_emitters(scene, world)
    preflight.check_size(scene, world, emitters)
    liquid = scene.liquid.resolve()
    params = fluid_parameters(scene, liquid, largest_expected_speed(scene, world, emitters))
    solver_class = SOLVERS[sim.solver]
    walls = scene_walls(scene, world, reach(scene, world, emitters), solver_class.kernel)
    boundary = BoundaryParticles(
        [(w.samples, w.friction) for w in walls], params.h, params.rest_density,
        solver_class.kernel,
    )  # fmt: skip
    mix, mixing = liquid_mix(scene, params.h)
    x, v, warnings = start_positions(scene, world, walls)
    model = Model(
        scene=scene,
        liquid=liquid,
        params=params,
        solver_class=solver_class,
        world=world,
        emitters=tuple(emitters),
        emitter_pours=tuple(pours),
        walls=tuple(walls),
        boundary=boundary,
        net=safety_net(walls, params.spacing),
        mix=mix,
        mixing=mixing,
        heat=heat_bodies(scene, world, walls) if scene.heat_on else None,
        domain=domain(scene, world, emitters, boundary, x),
        max_speed=sim.max_speed or max(10.0 * params.expected_speed, 1.0),
    )
    state = new_liquid(model, x, v, 0, None)
    if len(state):
        state.reorder(zorder_permutation(state["x"], params.h))
    warnings = [
        *preflight.scene_warnings(scene, world, params, mix is not None, model.estimate().steps),
        *warnings,
    ]
    return model, state, warnings


# -- parameters -------------------------------------------------------------------------------
def fluid_parameters(scene: Scene, liquid: Liquid, expected_speed: float) -> FluidParameters:
    """The solver's parameters from [simulation] and the resolved [liquid]; expected_speed
    [m/s] as ``largest_expected_speed`` gives it."""
    sim = scene.simulation
    return FluidParameters(
        spacing=sim.particle_spacing,
        h=sim.support_radius,
        rest_density=liquid.density,
        viscosity=liquid.viscosity,
        surface_tension=liquid.surface_tension,
        gravity=tuple(sim.gravity),
        expected_speed=expected_speed,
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


def largest_expected_speed(scene: Scene, world: World, emitters: list[Emitter]) -> float:
    """Largest speed [m/s] the scene should reach: a free fall from the top of the liquid
    or the highest nozzle to the floor, plus the fastest initial or exit velocity."""
    floor = scene.tank.min[1] if scene.tank is not None else 0.0
    top = floor + scene.simulation.particle_spacing
    v0 = 0.0
    for block in scene.spawn:
        top = max(top, block.center[1] + half_extents(block)[1])
        v0 = max(v0, float(np.linalg.norm(block.velocity)))
    for e in emitters:
        top = max(top, float(e.position[1]))
        v0 = max(v0, e.speed)
    if world.cup is not None and scene.cup.fill > 0.0:
        top = max(top, float(world.cup.mesh.bounds[1][1]))
    g = float(np.linalg.norm(scene.simulation.gravity))
    return math.sqrt(2.0 * g * (top - floor)) + v0 if g > 0 else max(v0, 0.1)


# -- pours ------------------------------------------------------------------------------------
def pour_emitters(scene: Scene, world: World) -> tuple[list[Emitter], list[int]]:
    """One emitter per nozzle of each [[pour]] (a pour from all spouts shares its flow), and
    the [[pour]] (0-based) of each."""
    out, pours = [], []
    duration = scene.simulation.duration
    nozzles = world.nozzles
    for k, pour in enumerate(scene.pour, start=1):
        where = f"[[pour]] #{k}"
        if pour.position is not None:
            direction = pour.direction if pour.direction is not None else (0.0, -1.0, 0.0)
            chosen = [(pour.position, direction, pour.diameter)]
        elif not nozzles:
            what = (
                "there is no [machine]"
                if world.machine is None
                else f"the machine {world.machine.model!r} has no spouts"
            )
            raise SimulationError(
                f"{where} position: required because {what}; give position, direction "
                "and diameter of the nozzle"
            )
        elif pour.spout is not None:
            if pour.spout > len(nozzles):
                raise SimulationError(
                    f"{where} spout: {pour.spout} is not a spout of the machine "
                    f"{world.machine.model!r}, which has {len(nozzles)} "
                    f"(numbered from 1)"
                )
            n = nozzles[pour.spout - 1]
            chosen = [(n.position, n.direction, n.diameter)]
        else:
            chosen = [(n.position, n.direction, n.diameter) for n in nozzles]
        stop = pour.stop if pour.stop is not None else math.inf
        pours += [k - 1] * len(chosen)
        for position, direction, diameter in chosen:
            out.append(
                Emitter(
                    position, direction, diameter, pour.flow_rate / len(chosen),
                    pour.start, min(stop, duration + 1.0), scene.simulation.particle_spacing,
                )
            )  # fmt: skip
    return out, pours


# -- walls ------------------------------------------------------------------------------------
def reach(scene: Scene, world: World, emitters: list[Emitter]) -> Box:
    """The box [m] liquid can get to: around the cup, the nozzles and the liquid blocks,
    grown by OBJECT_REACH (a machine is made a wall only there)."""
    pts = [e.position[None] for e in emitters]
    if world.cup is not None:
        pts.append(world.cup.mesh.bounds)
    for block in scene.spawn:
        half = half_extents(block)
        pts.append(np.array([np.subtract(block.center, half), np.add(block.center, half)]))
    if scene.tank is not None:
        pts.append(np.array([scene.tank.min, scene.tank.max]))
    if not pts:
        return np.full(3, -np.inf), np.full(3, np.inf)
    pts = np.concatenate(pts)
    return pts.min(axis=0) - OBJECT_REACH, pts.max(axis=0) + OBJECT_REACH


def scene_walls(scene: Scene, world: World, reach: Box, kernel: str) -> list[Wall]:
    """The tank, the table (less what a closed cup or machine covers) and the cup and machine
    surfaces (a machine only within reach), sampled for the density kernel named."""
    s = scene.simulation.particle_spacing
    offset = wall_offset(s, scene.simulation.support_radius, kernel)
    walls = []
    tank = scene.tank
    if tank is not None:
        walls.append(
            tank_wall(tank.min, tank.max, tank.open_top, s, offset, tank.restitution, tank.friction)
        )
    table = scene.table
    if table.enabled:
        exclude = None
        if tank is not None and tank.min[1] < s:
            t = wall_thickness(s, offset)
            exclude = (np.subtract(tank.min, t), np.add(tank.max, t))
        walls.append(table_wall(table.size, s, offset, table.restitution, table.friction, exclude))
    meshes = [
        mesh_wall(
            obj.role, obj.mesh, obj.closed, s, offset, obj.restitution, obj.friction,
            bounds=reach if obj.role == "machine" else None,
        )
        for obj in world.objects
    ]  # fmt: skip
    if table.enabled and meshes:
        # The table under a machine's or cup's foot is covered: no liquid can reach it.
        table = walls[-1]
        above = table.samples + np.array([0.0, offset + s, 0.0])
        covered = np.zeros(len(above), dtype=bool)
        r_lo, r_hi = reach
        within = np.all((above >= r_lo) & (above <= r_hi), axis=1)
        for obj in world.objects:
            if obj.closed:
                # A machine is a wall only within reach: beyond it the table stays.
                mask = within if obj.role == "machine" else np.ones(len(above), dtype=bool)
                covered[mask] |= obj.mesh.contains(above[mask])
        walls[-1] = replace(table, samples=table.samples[~covered])
    return walls + meshes


def safety_net(walls: list[Wall], spacing: float) -> SafetyNet:
    """The walls' solids (boxes and signed-distance grids) kept SAFETY_MARGIN spacings
    [m] clear of particle centres."""
    solids = walls or [_NO_WALL]
    return SafetyNet(
        np.concatenate([w.solid_lo for w in solids]),
        np.concatenate([w.solid_hi for w in solids]),
        np.concatenate([np.full(len(w.solid_lo), w.restitution) for w in solids]),
        SAFETY_MARGIN * spacing,
        sdfs=[(w.sdf, w.restitution) for w in walls if w.sdf is not None],
    )


def domain(scene: Scene, world: World, emitters: list[Emitter], boundary: BoundaryParticles,
           liquid: np.ndarray) -> Box:  # fmt: skip
    """Where particles are simulated: ESCAPE_DISTANCE around the walls, the liquid at
    positions [m] (n, 3) and the nozzles, and with a machine only the part of it that is a
    wall (beyond, liquid would fall into a machine that is not there)."""
    if world.machine is not None:
        return reach(scene, world, emitters)
    pts = [boundary.positions, liquid, *(e.layer for e in emitters)]
    pts = np.concatenate([p for p in pts if len(p)]) if any(len(p) for p in pts) else None
    if pts is None:
        return np.full(3, -np.inf), np.full(3, np.inf)
    return pts.min(axis=0) - ESCAPE_DISTANCE, pts.max(axis=0) + ESCAPE_DISTANCE


# -- mixing and heat --------------------------------------------------------------------------
def liquid_mix(scene: Scene, h: float) -> tuple[LiquidMix | None, Mixing | None]:
    """The liquids' mix and their diffusion into each other as [physics] asks (module
    docstring of sph.mixing_cleary1999); h the support radius [m]. A scene with one liquid and
    no heat gets neither, and its particles carry no fields for them."""
    liquids = scene.liquids()
    if len(liquids) == 1 and not scene.heat_on:
        return None, None
    mix = LiquidMix(liquids, temperature_laws=scene.heat_on)
    if scene.mixing_on and len(liquids) > 1:
        return mix, Mixing(scene.physics.mixing_diffusivity, h)
    return mix, None


def heat_bodies(scene: Scene, world: World, walls: list[Wall]) -> HeatBodies:
    """The air and the cup as [physics] and [cup] describe them (sph.heat_cleary1999)."""
    physics = scene.physics
    cup_walls = [np.full(len(w.samples), w.name == "cup") for w in walls]
    return HeatBodies(
        cup_walls=np.concatenate(cup_walls or [np.zeros(0, dtype=bool)]),
        cup=cup_heat(scene, world),
        air_temperature=physics.air_temperature,
        air_heat_transfer=physics.air_heat_transfer,
        wall_heat_transfer=physics.wall_heat_transfer,
    )


def cup_heat(scene: Scene, world: World) -> CupHeat | None:
    """The cup as a body of heat: its heat capacity ([cup] heat_capacity, else from its
    model and material), outside area (half its mesh's) and start temperature."""
    cup = world.cup
    if cup is None:
        return None
    settings = scene.cup
    capacity = settings.heat_capacity
    if capacity is None:
        capacity = cup_heat_capacity(cup.mesh, cup.material)
    start = settings.temperature
    start = scene.physics.air_temperature if start is None else start
    return CupHeat(float(capacity), 0.5 * float(cup.mesh.area), float(start))


# -- liquid -----------------------------------------------------------------------------------
def start_positions(scene: Scene, world: World, walls: list[Wall]
                    ) -> tuple[np.ndarray, np.ndarray, list[str]]:  # fmt: skip
    """Positions [m] and velocities [m/s] (n, 3) of the liquid at the start (the [[spawn]]
    blocks, then the cup's fill), and the warnings about particles left out of it."""
    warnings: list[str] = []
    s = scene.simulation.particle_spacing
    rng = np.random.default_rng(scene.simulation.seed)
    xs, vs = [], []
    for k, block in enumerate(scene.spawn, start=1):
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
        pts, left_out = outside_objects(pts, walls, s, where)
        warnings += left_out
        xs.append(pts)
        vs.append(np.broadcast_to(np.asarray(block.velocity, dtype=np.float64), pts.shape))
    cup = scene.cup
    if cup is not None and cup.fill > 0.0 and world.cup is not None:
        pts, _ = outside_objects(cavity_lattice(world.cup.mesh, s), walls, s, None)
        n = round(cup.fill * world.cup.capacity_ml * 1e-6 / s**3)
        xs.append(pts[:n])
        vs.append(np.zeros((len(xs[-1]), 3)))
    x = np.concatenate(xs) if xs else np.zeros((0, 3))
    v = np.concatenate(vs) if vs else np.zeros((0, 3))
    return x.astype(np.float64), v.astype(np.float64), warnings


def outside_objects(pts: np.ndarray, walls: list[Wall], spacing: float, where: str | None
                    ) -> tuple[np.ndarray, list[str]]:  # fmt: skip
    """The points [m] not inside (or within half a spacing [m] of) a cup or machine, and a
    warning per solid saying how many of the block named by where were left out. Pushed
    out instead, they could leave on the far side of a thin wall."""
    keep = np.ones(len(pts), dtype=bool)
    warnings = []
    for w in walls:
        if w.sdf is not None and len(pts):
            inside = w.sdf.distance(pts) < 0.5 * spacing
            if inside.any() and where is not None:
                warnings.append(
                    f"{where}: {int((inside & keep).sum())} of its particles lie inside the "
                    f"{w.name} and are left out"
                )
            keep &= ~inside
    return pts[keep], warnings


def new_liquid(model: Model, x: np.ndarray, v: np.ndarray, first_id: int, pour: int | None,
               **extra: np.ndarray) -> ParticleState:  # fmt: skip
    """New liquid particles at rest density with the liquid's colour: positions [m] and
    velocities [m/s] (n, 3), ids from first_id, and extra fields. pour: the [[pour]]
    (0-based) whose liquid and temperature they have; None: the [liquid]."""
    n = len(x)
    if model.mix is not None:
        liquid, temperature = _source(model, pour)
        fields = model.mix.new_fields(liquid, temperature, n)
        return ParticleState(
            x=x,
            v=v,
            mass=model.particle_mass(fields["rest_density"]),
            density=fields["rest_density"].copy(),
            id=np.arange(first_id, first_id + n, dtype=np.int64),
            **fields,
            **extra,
        )
    return ParticleState(
        x=x,
        v=v,
        mass=np.full(n, model.particle_mass()),
        density=np.full(n, model.liquid.density),
        color=np.tile(np.asarray(model.liquid.color, dtype=np.float32), (n, 1)),
        id=np.arange(first_id, first_id + n, dtype=np.int64),
        **extra,
    )


def _source(model: Model, pour: int | None) -> tuple[int, float | None]:
    """(liquid index, start temperature [°C] or None without heat) of the [liquid]
    (pour None) or of a [[pour]] (0-based)."""
    scene = model.scene
    if pour is None:
        settings, given = scene.liquid, None
    else:
        settings = scene.pour_liquids()[pour]
        given = scene.pour[pour].temperature
    index = scene.liquids().index(settings.resolve())
    if model.heat is None:
        return index, None
    return index, given if given is not None else settings.start_temperature
