"""What the three SPH solvers share: parameters, neighbourhoods, non-pressure forces, the time
step and integration with the wall safety net (safety_net.py).

A solver advances a ``ParticleState`` by one step with ``step(state, dt_max)`` and returns a
``StepInfo``. The order of work in a step is the solver's own (see ``dfsph.py``,
``wcsph.py``, ``classic.py``); the pieces they all use live here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

from . import kernels
from .boundary_akinci2012 import KERNELS, BoundaryParticles, lattice_density_sum
from .contact_line_blake2006 import wall_friction_factors
from .neighbours import NeighbourGrid
from .state import ParticleState
from .surface_tension_akinci2013 import AkinciSurfaceTension
from .surface_tension_akinci2013 import time_step_limit as akinci_time_step_limit

if TYPE_CHECKING:
    from collections.abc import Sequence

    from .energy_budget import EnergyBudget
    from .safety_net import SafetyNet

SURFACE_THRESHOLD = 0.3229
"""Colour-field gradient |n| above which a particle is at the surface, times h [-].

Kelager (2006) uses l = 7.065 m^-1 at h = 0.0457 m; expressed relative to h it applies at
any resolution."""


MIN_SURFACE_NEIGHBOURS = 10
"""Liquid neighbours a particle needs to feel surface tension (a full neighbourhood has ~33):
on spray and lone drops the colour-field force pumps energy into the liquid (an espresso
block settling in an 8 cm box sped up from 0.2 to 0.5 m/s mean within 1 s; with this limit
it calms to 0.08 m/s)."""

WALL_WETTING = 0.5
"""Weight of wall particles in the colour field of the surface tension. 0 makes every wall a
surface (liquid is pulled off it), 1 makes walls liquid (lone drops hang on them); a half
is a neutral wall, like a 90 degree contact angle. Adhesion proper comes with Akinci 2013."""


class Transport(Protocol):
    """A per-particle field advanced once per step after the velocities (mixing, heat and the
    properties that follow them: mixing_cleary1999.py, heat_cleary1999.py)."""

    def advance(self, state: ParticleState, solver: Solver, dt: float) -> None: ...


@dataclass(frozen=True)
class FluidParameters:
    """Everything a solver needs to know, in SI units (built from a Scene by the simulation)."""

    spacing: float  # m, rest distance of particle centres
    h: float  # m, support radius of the smoothing kernels
    rest_density: float  # kg/m^3
    viscosity: float  # Pa s, dynamic
    surface_tension: float  # N/m
    gravity: tuple[float, float, float]  # m/s^2
    expected_speed: float  # m/s, largest speed the scene is expected to reach
    cfl: float = 0.5
    max_time_step: float = 0.005  # s
    min_time_step: float = 1e-7  # s
    density_tolerance: float = 0.001  # mean relative compression (DFSPH)
    divergence_tolerance: float = 0.01  # relative density change per step (DFSPH)
    max_iterations: int = 100
    xsph: float = 0.0
    stiffness: float | None = None  # classic: k [m^2/s^2]
    speed_of_sound: float | None = None  # m/s (WCSPH, classic)
    buoyancy: float = 0.0  # classic: Kelager's b
    artificial_viscosity: float = 0.0  # Monaghan's alpha (WCSPH, classic)

    @property
    def kinematic_viscosity(self) -> float:
        """nu = mu / rho0 [m^2/s]."""
        return self.viscosity / self.rest_density

    @property
    def effective_kinematic_viscosity(self) -> float:
        """Physical plus artificial viscosity [m^2/s].

        Monaghan's (1992) artificial viscosity alpha corresponds to a kinematic viscosity
        alpha c h' / (2 (d + 2)) with h' the smoothing length (half our support h), d = 3;
        added to the physical one it damps the pressure noise of the explicit solvers."""
        return (
            self.kinematic_viscosity
            + self.artificial_viscosity * self.sound_speed * (0.5 * self.h) / 10.0
        )

    @property
    def sound_speed(self) -> float:
        """Numerical speed of sound [m/s]: given, or 10x the largest expected speed (about
        1 % density fluctuation, Becker & Teschner 2007)."""
        if self.speed_of_sound is not None:
            return self.speed_of_sound
        return 10.0 * self.expected_speed


@dataclass
class StepInfo:
    """What one step did: dt [s], the active time-step limit, solver iterations and errors."""

    dt: float
    limit: str
    pressure_iterations: int = 0
    divergence_iterations: int = 0
    density_error: float = 0.0  # mean relative compression after the step's pressure solve
    wall_hits: int = 0
    extra: dict = field(default_factory=dict)


class Neighbourhood:
    """The fluid-fluid and fluid-wall neighbour lists of the current positions, with the
    cubic spline's gradient factor g = W'(r)/r of each pair (``ff_g``, ``fb_g``, float32
    (pairs,)) when the solver uses them: the pair gradient is g_ij (x_i - x_j), rebuilt from
    the positions by the loops that need it (kernels.py).

    With the factors come, from the same pass over the pairs, the two parts of the cubic
    number density: ``fluid_sum`` = sum_j W_ij [1/m^3] and ``wall_sum`` = sum_b psi_b W_ib
    [kg/m^3] (n,), and the walls' gradient sum ``wall_grad`` = sum_b psi_b nabla W_ib
    [kg/m^4] (3, n), which every pressure pass of the step reuses; ``xt`` the positions the
    lists were built for, by component (3, n), as the pressure passes read them."""

    def __init__(self, h: float, boundary: BoundaryParticles, with_gradients: bool):
        self.h = h
        self.boundary = boundary
        self.with_gradients = with_gradients
        self.grid = NeighbourGrid(h)
        self.valid = False  # False once the solver has moved the particles
        self.version = 0  # the ParticleState version the lists were built for

    def update(self, x: np.ndarray) -> None:
        # Let go of the last lists first: building the new ones beside them doubles the peak.
        self.ff_idx = self.ff_g = self.fb_idx = self.fb_g = None
        self.fluid_sum = self.wall_sum = self.wall_grad = self.xt = None
        self.grid.build(x)
        ff = self.grid.query(x)
        self.ff_off, self.ff_idx = ff.offsets, ff.indices
        fb = self.boundary.neighbours(x)
        self.fb_off, self.fb_idx = fb.offsets, fb.indices
        if self.with_gradients:
            # One float32 a pair: with the index, what a pressure iteration streams
            # (kernels.py); every sum over them is accumulated in float64.
            self.ff_g = np.empty(len(self.ff_idx), dtype=np.float32)
            self.fluid_sum = np.empty(len(x))
            kernels.cubic_pairs(
                x, self.ff_off, self.ff_idx, x, np.ones(len(x)), self.h, self.ff_g,
                self.fluid_sum,
            )  # fmt: skip
            self.fb_g = np.empty(len(self.fb_idx), dtype=np.float32)
            self.wall_sum = np.empty(len(x))
            kernels.cubic_pairs(
                x, self.fb_off, self.fb_idx, self.boundary.positions, self.boundary.psi, self.h,
                self.fb_g, self.wall_sum,
            )  # fmt: skip
            self.xt = np.ascontiguousarray(x.T)  # by component, for the pressure passes
            self.wall_grad = np.empty((3, len(x)))
            kernels.gradient_sum(
                x, self.boundary.positions, self.boundary.psi, self.fb_off, self.fb_idx,
                self.fb_g, self.wall_grad,
            )  # fmt: skip
        self.valid = True


class Solver:
    """Base of the SPH solvers (see module docstring)."""

    name = ""
    kernel = "cubic"  # the density kernel; the classic solver uses poly6
    surface_tension_model = "akinci2013"  # or "colour_field" (Mueller 2003, the classic solver)
    akinci: AkinciSurfaceTension | None = None  # built from the parameters at first use
    transport: Sequence[Transport] = ()  # mixing and heat, advanced once per step
    budget: EnergyBudget | None = None  # records the work of each force when attached

    def __init__(self, params: FluidParameters, boundary: BoundaryParticles, net: SafetyNet):
        self.params = params
        self.boundary = boundary
        self.net = net
        self.nb = Neighbourhood(params.h, boundary, with_gradients=self.kernel == "cubic")
        self.gravity = np.asarray(params.gravity, dtype=np.float64)
        self.last_dt = params.max_time_step
        self.parts: dict[str, np.ndarray] = {}  # the last non-pressure parts (energy budget)

    # -- set-up -------------------------------------------------------------------------------
    def particle_mass(self, rest_density: float | None = None) -> float:
        """Rest mass [kg] that gives a cubic lattice at the spacing exactly the rest density
        (the liquid's, or the one given, in kg/m^3)."""
        p = self.params
        rho0 = p.rest_density if rest_density is None else rest_density
        return rho0 / lattice_density_sum(p.spacing, p.h, self.kernel)

    def rest_densities(self, state: ParticleState) -> np.ndarray:
        """Each particle's rest density [kg/m^3]: the state's ``rest_density`` field where
        mixing or heat keep one, else the liquid's for all."""
        if "rest_density" in state:
            return state["rest_density"]
        return np.full(len(state), self.params.rest_density)

    def advance_transport(self, state: ParticleState, dt: float) -> None:
        """Advances mixing and heat by dt [s] on this step's neighbourhoods (after the
        densities and before the pressure solve, which then sees the new rest densities)."""
        for model in self.transport:
            model.advance(state, self, dt)

    # -- pieces -------------------------------------------------------------------------------
    def neighbours(self, state: ParticleState) -> Neighbourhood:
        """The neighbour lists of the state's particles as they are: rebuilt when the solver
        has moved them or the state's version changed (particles added, removed, reordered or
        placed; state.py)."""
        if not self.nb.valid or self.nb.version != state.version:
            self.nb.update(state["x"])
            self.nb.version = state.version
        return self.nb

    def wall_weights(self, state: ParticleState) -> np.ndarray:
        """w_i = rho0_i / (rho0 m_i) [1/kg] (n,): what turns the walls' psi_b = rho0 V_b into
        particle i's number density (kernels.py, DFSPH): Akinci et al.'s (2012) mirrored wall
        seen with the rest density of the liquid particle that sees it."""
        if "rest_density" in state:
            return state["rest_density"] / (self.params.rest_density * state["mass"])
        return 1.0 / state["mass"]

    def pair_arguments(self, state: ParticleState, wall: np.ndarray) -> tuple:
        """(xt, m, ff_off, ff_idx, ff_g, wall, wall_grad): the current neighbourhood as the
        pressure kernels take it (kernels.py: positions and wall gradients by component,
        (3, n)), with wall the weights of ``wall_weights``."""
        nb = self.neighbours(state)
        return (nb.xt, state["mass"], nb.ff_off, nb.ff_idx, nb.ff_g, wall, nb.wall_grad)

    def compute_density(self, state: ParticleState) -> np.ndarray:
        """rho_i = m_i (sum_j W_ij + w_i sum_b psi_b W_ib) at the current positions [kg/m^3].

        The number-density form of Solenthaler & Pajarola (2008), "Density contrast SPH
        interfaces", SCA 2008: a particle's own mass times how densely its neighbours pack.
        With one mass for all it is the usual sum_j m_j W_ij; where liquids of different
        density meet, the usual sum would read a light particle's heavy neighbours as its own
        compression."""
        nb = self.neighbours(state)
        x, m = state["x"], state["mass"]
        rho = state.ensure("density")
        if nb.with_gradients:  # the cubic sums came with the gradients
            number, wall = nb.fluid_sum, nb.wall_sum
        else:
            kid = KERNELS[self.kernel]
            number = np.empty(len(state))
            kernels.kernel_sum(
                x, nb.ff_off, nb.ff_idx, x, np.ones(len(x)), self.params.h, kid, number
            )
            wall = np.empty(len(state))
            kernels.kernel_sum(
                x, nb.fb_off, nb.fb_idx, self.boundary.positions, self.boundary.psi,
                self.params.h, kid, wall,
            )  # fmt: skip
        np.multiply(m, number + self.wall_weights(state) * wall, out=rho)
        return rho

    def non_pressure_acceleration(self, state: ParticleState) -> np.ndarray:
        """Gravity, physical viscosity with wall friction and surface tension [m/s^2].

        With an energy budget attached the parts are taken apart (``self.parts``: name ->
        acceleration [m/s^2] (n, 3), gravity left out), at the cost of a second viscosity
        pass."""
        p = self.params
        nb = self.neighbours(state)
        x, v, m, rho = state["x"], state["v"], state["mass"], state["density"]
        acc = np.empty_like(v)
        acc[:] = self.gravity
        if "viscosity" in state:
            nu_wall = self.kinematic_viscosities(state)
            nu = nu_wall + (p.effective_kinematic_viscosity - p.kinematic_viscosity)
        else:
            nu_wall = np.full(len(state), p.kinematic_viscosity)
            nu = np.full(len(state), p.effective_kinematic_viscosity)

        def viscosity(nu, nu_wall, out):
            kernels.viscosity_morris(
                x, v, m, rho, nb.ff_off, nb.ff_idx, nb.ff_g, self.boundary.positions,
                self.boundary.psi, self.boundary.friction, nb.fb_off, nb.fb_idx, nb.fb_g,
                nu, nu_wall, self.wall_friction_factors(), p.h, p.rest_density, out,
            )  # fmt: skip

        self.parts = {}
        if self.budget is not None:
            none = np.zeros(len(state))
            for name, args in (("viscosity", (nu, none)), ("wall_friction", (none, nu_wall))):
                part = np.zeros_like(v)
                viscosity(*args, part)
                self.parts[name] = part
            part = np.zeros_like(v)
            self.add_surface_tension(state, part)
            self.parts["surface_tension"] = part
            for part in self.parts.values():
                acc += part
            return acc
        if nu.max(initial=0.0) > 0.0:
            viscosity(nu, nu_wall, acc)
        self.add_surface_tension(state, acc)
        return acc

    def record_non_pressure(self, dt: float) -> None:
        """Books the parts of the last ``non_pressure_acceleration`` over dt [s] with the
        energy budget."""
        for name, part in self.parts.items():
            self.budget.velocity_change(name, dt * part)

    def wall_pressure_change(self, state: ParticleState, pn: np.ndarray, wall: np.ndarray,
                             dt: float) -> np.ndarray:  # fmt: skip
        """The walls' part [m/s] (n, 3) of ``kernels.pressure_velocity_update`` for P = pn
        over dt [s]: -dt w_i P_i / m_i sum_b psi_b dW_ib (energy budget)."""
        c = -dt * wall * pn / state["mass"]
        return (c * self.neighbours(state).wall_grad).T

    def kinematic_viscosities(self, state: ParticleState) -> np.ndarray:
        """Each particle's physical kinematic viscosity mu/rho0 [m^2/s] (per particle where
        mixing or heat keep a ``viscosity`` field [Pa s])."""
        if "viscosity" in state:
            return state["viscosity"] / state["rest_density"]
        return np.full(len(state), self.params.kinematic_viscosity)

    def wall_friction_factors(self) -> np.ndarray:
        """Per-particle multiplier of the wall friction: the wetting line's friction where
        the liquid is a film, a front or a drop on a wall (contact_line_blake2006)."""
        return wall_friction_factors(self.nb.ff_off, self.params.h / self.params.spacing)

    def add_surface_tension(self, state: ParticleState, acc: np.ndarray) -> None:
        p = self.params
        if p.surface_tension <= 0.0:
            return
        nb = self.neighbours(state)
        if self.surface_tension_model == "akinci2013":
            if self.akinci is None:
                self.akinci = AkinciSurfaceTension.from_surface_tension(
                    p.surface_tension, p.rest_density, p.spacing, p.h, self.name
                )
            self.akinci.add_acceleration(
                state["x"], state["mass"], state["density"], nb, self.boundary, acc
            )
        else:
            kernels.surface_tension_color_field(
                state["x"], state["mass"], state["density"], nb.ff_off, nb.ff_idx,
                self.boundary.positions, WALL_WETTING * self.boundary.volumes, nb.fb_off,
                nb.fb_idx, p.h,
                p.surface_tension, SURFACE_THRESHOLD / p.h, MIN_SURFACE_NEIGHBOURS, acc,
            )  # fmt: skip

    def time_step(self, state: ParticleState, dt_max: float, sound: bool) -> tuple[float, str]:
        """The largest stable dt [s] and the name of the limit that set it."""
        p = self.params
        v = state["v"]
        # The speed a particle may reach within the step (SPlisHSPlasH adds a dt as well).
        vmax = math.sqrt(float(np.einsum("ij,ij->i", v, v).max(initial=0.0)))
        vmax += self.last_dt * float(np.linalg.norm(self.gravity))
        limits = {"max_time_step": p.max_time_step}
        if vmax > 0.0:
            limits["cfl"] = p.cfl * 0.4 * p.spacing / vmax
        nu = p.effective_kinematic_viscosity
        if "viscosity" in state and len(state):
            nu += float(self.kinematic_viscosities(state).max()) - p.kinematic_viscosity
        if nu > 0.0:
            limits["viscosity"] = 0.125 * p.h * p.h / nu
        if p.surface_tension > 0.0 and self.surface_tension_model == "akinci2013":
            limits["surface_tension"] = akinci_time_step_limit(
                p.surface_tension, p.rest_density, p.h
            )
        elif p.surface_tension > 0.0:
            limits["surface_tension"] = math.sqrt(
                p.rest_density * p.h**3 / (2.0 * math.pi * p.surface_tension)
            )
        if sound:
            limits["sound"] = 0.4 * p.h / (p.sound_speed + vmax)
        name = min(limits, key=limits.get)
        dt = limits[name]
        if dt_max <= dt:
            dt, name = dt_max, "frame"
        elif dt_max < 2.0 * dt:
            dt = 0.5 * dt_max  # two even steps to the frame time rather than one and a sliver
        return dt, name

    def integrate_positions(self, state: ParticleState, dt: float) -> int:
        """x += dt v (XSPH-smoothed when asked, Monaghan 1989), then the safety net.

        Returns the number of safety-net corrections. The neighbour lists are stale after.
        """
        x, v = state["x"], state["v"]
        x_old = x.copy()
        if self.params.xsph > 0.0:
            nb = self.neighbours(state)
            vx = np.empty_like(v)
            kernels.xsph_velocity(
                x, v, state["mass"], state["density"], nb.ff_off, nb.ff_idx, self.params.h,
                KERNELS[self.kernel], self.params.xsph, vx,
            )  # fmt: skip
            x += dt * vx
        else:
            x += dt * v
        if self.budget is not None:
            self.budget.moved(dt, x, v)
        self.nb.valid = False
        return self.net.apply(x_old, x, v)

    def finish_step(self, state: ParticleState, dt: float) -> int:
        """A step's last part, the same in every solver: moves the particles
        (``integrate_positions``), keeps dt for the next step and closes the energy budget's
        step. Returns the number of safety-net corrections."""
        hits = self.integrate_positions(state, dt)
        self.last_dt = dt
        if self.budget is not None:
            self.budget.end(state)
        return hits

    # -- the step -----------------------------------------------------------------------------
    def step(self, state: ParticleState, dt_max: float) -> StepInfo:
        raise NotImplementedError
