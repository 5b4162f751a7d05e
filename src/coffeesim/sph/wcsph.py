"""Weakly compressible SPH: Becker & Teschner (2007), "Weakly compressible SPH for free surface
flows", SCA 2007.

Pressure from the Tait equation p = B((rho/rho0)^7 - 1) with B = rho0 c^2 / 7, where the
numerical speed of sound c is 10x the largest expected speed (density fluctuations of about
1 %) unless the scene sets it; symmetric pressure acceleration
a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) dW_ij, walls mirroring the particle's own
pressure (Akinci et al. 2012); semi-implicit Euler. The time step is limited by the speed of
sound, dt <= 0.4 h / c, as well as by the CFL condition.
"""

from __future__ import annotations

import numpy as np

from . import kernels, wcsph_kernels
from .solver import Solver, StepInfo
from .state import ParticleState

TAIT_EXPONENT = 7.0


class WCSPH(Solver):
    name = "wcsph"

    def step(self, state: ParticleState, dt_max: float) -> StepInfo:
        p = self.params
        budget = self.budget
        if budget is not None:
            budget.begin(state)
        rho = self.compute_density(state)
        c = p.sound_speed
        b = p.rest_density * c * c / TAIT_EXPONENT
        p_over_rho2 = np.empty(len(state))
        wcsph_kernels.tait_pressure_over_rho2(rho, p.rest_density, b, TAIT_EXPONENT, p_over_rho2)
        state.add("pressure", p_over_rho2 * rho * rho)
        m = state["mass"]

        acc = self.non_pressure_acceleration(state)
        dt, limit = self.time_step(state, dt_max, sound=True)
        self.advance_transport(state, dt)
        v = state["v"]
        v += dt * acc
        if budget is not None:
            self.record_non_pressure(dt)
        # The shared update subtracts dt * (pressure acceleration), P = p / delta^2.
        wall = self.wall_weights(state)
        pairs = self.pair_arguments(state, wall)
        vt = np.ascontiguousarray(v.T)  # by component, as the kernel takes it
        pn = p_over_rho2 * m * m
        kernels.pressure_velocity_update(vt, pn, *pairs, dt)
        if budget is not None:
            wall_dv = self.wall_pressure_change(state, pn, wall, dt)
            budget.pressure_change("pressure", vt.T - v, wall_dv)
        v[:] = vt.T
        error = float(np.maximum(rho - p.rest_density, 0.0).mean()) / p.rest_density
        hits = self.finish_step(state, dt)
        return StepInfo(dt=dt, limit=limit, density_error=error, wall_hits=hits)
