"""The blow-up guards: after every step, whether the run can go on, and if not, one line that
says what went wrong, when, where and what to change.

A step that leaves a non-finite position or velocity, a particle faster than
``[simulation] max_speed``, a density error above DENSITY_RUNAWAY for RUNAWAY_STEPS steps in a
row, or a time step below ``min_time_step`` raises ``BlowUpError``; the frames already
written stay (``Simulation.run``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..sph.solver import StepInfo
    from ..sph.state import ParticleState

DENSITY_RUNAWAY = 0.05
"""Mean compression (relative to the rest density) that stops a run as blown up when it lasts
RUNAWAY_STEPS steps: fifty times DFSPH's default tolerance, several times what WCSPH's speed
of sound allows. A random block may start this compressed; it relaxes within a few steps."""

RUNAWAY_STEPS = 20
"""Steps in a row above DENSITY_RUNAWAY that stop the run."""


class SimulationError(RuntimeError):
    """A scene that cannot be simulated as given (one line, says what to change)."""


class BlowUpError(SimulationError):
    """The simulation became unstable; carries when it happened."""

    def __init__(self, message: str, time: float, step: int):
        super().__init__(message)
        self.time = time
        self.step = step


def describe_particle(state: ParticleState, i: int) -> str:
    """'particle <id> near (x, y, z) m' for the particle at index i, for diagnoses."""
    x = state["x"][i]
    return f"particle {int(state['id'][i])} near ({x[0]:.3f}, {x[1]:.3f}, {x[2]:.3f}) m"


class Guards:
    """The checks of one run: the speed limit max_speed [m/s], the smallest time step
    min_time_step [s], the solver's name (for the advice) and the liquid's rest density
    [kg/m^3]. ``compressed_steps`` counts the steps in a row above DENSITY_RUNAWAY; a
    checkpoint keeps it, so a resumed run stops where the whole run would have."""

    def __init__(self, max_speed: float, min_time_step: float, solver: str, rest_density: float):
        self.max_speed = max_speed
        self.min_time_step = min_time_step
        self.solver = solver
        self.rest_density = rest_density
        self.compressed_steps = 0

    def check(self, state: ParticleState, info: StepInfo, time: float, steps: int) -> None:
        """Raises BlowUpError if the step just taken (``info``, ending at ``time`` [s] as
        step number ``steps``) left the state unfit to go on."""
        x, v = state["x"], state["v"]
        where = f"at t = {time:.4f} s (step {steps})"
        bad = ~(np.isfinite(x).all(axis=1) & np.isfinite(v).all(axis=1))
        if bad.any():
            i = int(np.argmax(bad))
            raise BlowUpError(
                f"the simulation blew up {where}: particle {int(state['id'][i])} has a "
                "non-finite position or velocity; try a smaller [simulation] max_time_step or "
                "cfl, or a larger particle_spacing",
                time,
                steps,
            )
        speed = np.sqrt((v * v).sum(axis=1))
        i = int(np.argmax(speed))
        if speed[i] > self.max_speed:
            raise BlowUpError(
                f"the simulation blew up {where}: {describe_particle(state, i)} moves at "
                f"{speed[i]:.3g} m/s, above "
                f"the {self.max_speed:.3g} m/s limit ([simulation] max_speed); try a smaller "
                "cfl or max_time_step"
                + (", or a larger stiffness" if self.solver == "classic" else ""),
                time,
                steps,
            )
        self.compressed_steps = (
            self.compressed_steps + 1 if info.density_error > DENSITY_RUNAWAY else 0
        )
        if self.compressed_steps >= RUNAWAY_STEPS:
            rho = state["density"]
            i = int(np.argmax(rho))
            fix = (
                "a larger [simulation] stiffness or speed_of_sound"
                if self.solver != "dfsph"
                else "a larger [simulation] max_iterations, or a smaller max_time_step or cfl"
            )
            raise BlowUpError(
                f"the density error ran away {where}: the liquid is compressed by "
                f"{info.density_error * 100:.1f} % on average (most, "
                f"{(rho[i] / self.rest_density - 1) * 100:.0f} %, at "
                f"{describe_particle(state, i)}); try {fix}",
                time,
                steps,
            )
        if info.dt < self.min_time_step:
            raise BlowUpError(
                f"the time step collapsed {where}: dt = {info.dt:.3g} s is below "
                f"[simulation] min_time_step = {self.min_time_step:g} s "
                f"(limited by {info.limit})",
                time,
                steps,
            )
