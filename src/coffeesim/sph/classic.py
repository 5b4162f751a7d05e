"""The classic solver, the original tool's Algorithm 1: Mueller, Charypar & Gross (2003),
"Particle-based fluid simulation for interactive applications", SCA 2003, with the extras
of Kelager (2006), "Lagrangian fluid dynamics using smoothed particle hydrodynamics",
University of Copenhagen: buoyancy and wall restitution.

Per step: rho_i = sum_j m_j W_poly6 (+ walls, Akinci et al. 2012); p_i = k (rho_i - rho0)
with negative pressures clamped to zero (a free surface would otherwise clump under
tension); pressure force with the spiky gradient; viscosity with the viscosity kernel's
Laplacian, physical plus Monaghan's artificial viscosity (without it this explicit scheme
is unstable at the viscosity of water); colour-field surface tension; gravity and buoyancy
b (rho_i - rho0) g; all as force densities divided by rho_i (Mueller's eq. 8); then
semi-implicit Euler. k defaults to c^2 with c the numerical speed of sound, and dt is
limited by 0.4 h / c: the stiffer the liquid, the smaller the step.
"""

from __future__ import annotations

import numpy as np

from . import classic_kernels
from .solver import Solver, StepInfo
from .state import ParticleState


class Classic(Solver):
    name = "classic"
    kernel = "poly6"
    surface_tension_model = "colour_field"  # the original tool's Mueller (2003) force

    @property
    def stiffness(self) -> float:
        """k of the state equation [m^2/s^2 = Pa per kg/m^3]."""
        p = self.params
        return p.stiffness if p.stiffness is not None else p.sound_speed**2

    def step(self, state: ParticleState, dt_max: float) -> StepInfo:
        p = self.params
        nb = self.neighbours(state)
        rho = self.compute_density(state)
        pressure = state.ensure("pressure")
        classic_kernels.linear_state_pressure(rho, p.rest_density, self.stiffness, pressure)

        x, v, m = state["x"], state["v"], state["mass"]
        acc = np.empty_like(v)
        acc[:] = self.gravity
        parts = {}
        if p.buoyancy > 0.0:
            parts["buoyancy"] = (p.buoyancy * (rho - p.rest_density) / rho)[:, None] * self.gravity
            acc += parts["buoyancy"]
        bnd = self.boundary
        mu = p.effective_kinematic_viscosity * p.rest_density

        def forces(pressure, psi, mu, mu_wall, out):
            classic_kernels.classic_forces(
                x, v, m, rho, pressure, nb.ff_off, nb.ff_idx, bnd.positions, psi, bnd.friction,
                nb.fb_off, nb.fb_idx, p.h, mu, mu_wall, self.wall_friction_factors(), out,
            )  # fmt: skip

        budget = self.budget
        if budget is None:
            forces(pressure, bnd.psi, mu, p.viscosity, acc)
            self.add_surface_tension(state, acc)
        else:
            # The energy budget takes the forces apart (they are linear in p, mu and mu_wall).
            budget.begin(state)
            none = np.zeros(len(state))
            for name, args in (
                ("pressure", (pressure, np.zeros(len(bnd)), 0.0, 0.0)),
                ("wall_pressure", (pressure, bnd.psi, 0.0, 0.0)),
                ("viscosity", (none, bnd.psi, mu, 0.0)),
                ("wall_friction", (none, bnd.psi, 0.0, p.viscosity)),
            ):
                parts[name] = np.zeros_like(v)
                forces(*args, parts[name])
            parts["wall_pressure"] -= parts["pressure"]
            parts["surface_tension"] = np.zeros_like(v)
            self.add_surface_tension(state, parts["surface_tension"])
            for name, part in parts.items():
                if name != "buoyancy":
                    acc += part
        dt, limit = self.time_step(state, dt_max, sound=True)
        self.advance_transport(state, dt)
        v += dt * acc
        if budget is not None:
            for name, part in parts.items():
                budget.velocity_change(name, dt * part)
        error = float(np.maximum(rho - p.rest_density, 0.0).mean()) / p.rest_density
        hits = self.finish_step(state, dt)
        return StepInfo(dt=dt, limit=limit, density_error=error, wall_hits=hits)
