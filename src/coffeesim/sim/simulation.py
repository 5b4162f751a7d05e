"""Simulation: a scene's Model (build.py) stepped, and the run loop that writes its frames to
the cache.

``Simulation(scene)`` builds the scene (build.py: the checks against this machine, the walls,
emitters and the liquid of the start) and owns what changes as it runs: the particle state,
the solver with its neighbour lists, the heat flowing into the cup, the guards and the summary.
``run`` steps it to the scene's duration, writing a frame at every 1/fps of simulated time
(frame 0 is the initial state), reporting progress and stopping cleanly when asked to. NaN or
runaway speeds stop the run with a ``BlowUpError`` that says what, when and where; frames
already written are kept.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ..runfolder import FrameWriter, OutputError
from ..scene import Scene, scene_to_toml
from ..scene.model import is_contained_path
from ..sph.energy_budget import EnergyBudget, mechanical_energy
from ..sph.heat_cleary1999 import HeatConduction
from ..sph.neighbours import zorder_permutation
from ..sph.solver import StepInfo
from . import checkpoint
from .build import Model, build, new_liquid
from .guards import BlowUpError, Guards, SimulationError
from .preflight import Estimate
from .world import scene_objects

__all__ = [
    "BlowUpError",
    "Progress",
    "RunSummary",
    "Simulation",
    "SimulationError",
    "unsafe_output_message",
]

REORDER_EVERY = 25
"""Steps between reorderings of the particles along a Z-order curve (cache locality)."""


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


def _from_model(name: str) -> property:
    """A read-only shortcut to ``Simulation.model.<name>``."""
    return property(lambda self: getattr(self.model, name), doc=f"``model.{name}``")


class Simulation:
    """A scene made ready to step (see the module docstring). ``model`` is the frozen Model;
    ``scene``, ``liquid``, ``spacing``, ``h``, ``world``, ``emitters``, ``expected_speed``,
    ``params``, ``walls``, ``boundary`` and ``mix`` read from it."""

    scene = _from_model("scene")
    liquid = _from_model("liquid")
    spacing = _from_model("spacing")
    h = _from_model("h")
    world = _from_model("world")
    emitters = _from_model("emitters")
    expected_speed = _from_model("expected_speed")
    params = _from_model("params")
    walls = _from_model("walls")
    boundary = _from_model("boundary")
    mix = _from_model("mix")

    def __init__(self, scene: Scene, base_dir: str | Path | None = None):
        """base_dir: the folder model paths in the scene are relative to (the scene file's
        folder; default: the current folder)."""
        model, self.state, self.warnings = build(scene, base_dir)
        self.model: Model = model
        self.solver = model.solver_class(model.params, model.boundary, model.net)
        self.heat = self._heat_conduction()
        if model.mix is not None:
            # The properties follow the new fractions and temperatures, so the mix goes last.
            self.solver.transport = tuple(
                t for t in (model.mixing, self.heat, model.mix) if t is not None
            )
        self.time = 0.0
        self.steps = 0
        sim = scene.simulation
        self.guards = Guards(model.max_speed, sim.min_time_step, sim.solver, model.liquid.density)
        self.next_id = len(self.state)
        self.summary = RunSummary(
            solver=sim.solver,
            particles=len(self.state),
            boundary_particles=len(model.boundary),
        )

    def _heat_conduction(self) -> HeatConduction | None:
        """Heat between the liquid, the cup and the air (None without heat), with the cup's
        temperature its own: the Model's cup stays as it was at the start."""
        bodies = self.model.heat
        if bodies is None:
            return None
        p = self.model.params
        return HeatConduction(
            self.model.mix, bodies.cup_walls, None if bodies.cup is None else replace(bodies.cup),
            bodies.air_temperature, bodies.air_heat_transfer, bodies.wall_heat_transfer,
            p.spacing, p.h,
        )  # fmt: skip

    def estimate(self) -> Estimate:
        """Particle count, memory and a rough wall time, before running (preflight.py)."""
        return self.model.estimate()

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
        for e, pour in zip(self.emitters, self.model.emitter_pours, strict=True):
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
            new = new_liquid(
                self.model,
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
        lo, hi = self.model.domain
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
