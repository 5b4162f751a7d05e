"""Divergence-free SPH: Bender & Koschier (2015), "Divergence-free smoothed particle
hydrodynamics", SCA 2015, and (2017) "Divergence-free SPH for incompressible and viscous
fluids", IEEE TVCG 23(3), in the number-density form of Solenthaler & Pajarola (2008),
"Density contrast SPH interfaces", SCA 2008 (``kernels.py``), so that liquids of different
density (milk and espresso, hot and cold water) sink and float as Archimedes says. The default
solver.

A step, in the order of SPlisHSPlasH's TimeStepDFSPH:
1. neighbours, densities rho_i and the factors alpha_i at the current positions;
2. divergence-free solve: correct v until the mean relative density change it would cause
   is below ``divergence_tolerance`` (compressing flow only);
3. non-pressure accelerations (gravity, viscosity, surface tension) and the CFL time step;
   predicted velocity v* = v + dt a;
4. constant-density solve: correct v* until the mean compression of the predicted density
   is below ``density_tolerance`` (at least two iterations);
5. x += dt v* (with the safety net), v = v*.
Both solves are warm-started with half of the previous step's stiffness kappa = p / rho, where
the liquid is compressing at the start of the solve; kappa of the divergence solve scales
with 1/dt and is rescaled when dt changes.

The liquid present at the start starts with the pressure it has at that instant
(``initial_pressure.py``: hydrostatic where walls hold it, less at open faces, none in the
air), which the first constant-density solve applies in full before iterating. Started from
no pressure, a column must build its whole weight in its first steps: a 60-particle column
hit the iteration cap (100) in three of them, and a block of water 16 cm deep at 8 mm spacing
sagged into its floor and then bounced 1.25 spacings up within 0.1 s.
"""

from __future__ import annotations

import numpy as np

from . import dfsph_kernels, kernels
from .initial_pressure import initial_pressure
from .solver import Solver, StepInfo
from .state import ParticleState

MIN_DIVERGENCE_NEIGHBOURS = 20
"""Particles with fewer neighbours (free surface, spray) are left out of the divergence solve."""

WARM_START = 0.5
"""Fraction of the previous step's kappa applied before iterating."""


class DFSPH(Solver):
    name = "dfsph"

    def step(self, state: ParticleState, dt_max: float) -> StepInfo:
        budget = self.budget
        if budget is not None:
            budget.begin(state)
        fresh = "kappa" not in state
        if fresh:
            # Before this step's neighbour lists exist: the grid solve's memory comes and goes
            # alone. kappa = p / rho, with rho0 for the density the liquid starts at.
            rest = self.rest_densities(state)
            p0 = initial_pressure(
                state["x"], rest, self.boundary.positions, self.params.spacing,
                np.asarray(self.params.gravity),
            )  # fmt: skip
            state.add("kappa", p0 / rest)
        self.compute_density(state)
        alpha = np.empty(len(state))
        wall = self.wall_weights(state)
        dfsph_kernels.dfsph_factor(*self.pair_arguments(state, wall), self.params.h, alpha)

        # Step 2 uses the previous dt: the velocities it corrects came from that step.
        dt_prev = self.last_dt
        v = state["v"]
        div_iter, _ = self._solve(state, alpha, wall, dt_prev, divergence=True)

        acc = self.non_pressure_acceleration(state)
        dt, limit = self.time_step(state, dt_max, sound=False)
        self.advance_transport(state, dt)
        v += dt * acc
        if budget is not None:
            self.record_non_pressure(dt)
        kv = state.ensure("kappa_v")
        kv *= dt_prev / dt  # kappa_v ~ 1/dt: keep the warm start's velocity change

        # Mixing and heat may have moved the rest densities, and with them the wall weights.
        iters, err = self._solve(
            state, alpha, self.wall_weights(state), dt, divergence=False, initial=fresh
        )
        hits = self.finish_step(state, dt)
        return StepInfo(
            dt=dt,
            limit=limit,
            pressure_iterations=iters,
            divergence_iterations=div_iter,
            density_error=err,
            wall_hits=hits,
        )

    def _solve(
        self, state: ParticleState, alpha: np.ndarray, wall: np.ndarray, dt: float,
        divergence: bool, initial: bool = False,
    ) -> tuple[int, float]:  # fmt: skip
        """Jacobi iterations of one solve, warm-started: (iterations, final mean error).

        The unknown is P = p / delta^2 (kernels.py); the warm start keeps the stiffness
        kappa = p / rho = P rho / m^2, which does not depend on the particle's mass. With
        ``initial`` kappa is the initial pressure (initial_pressure.py), applied in full."""
        p = self.params
        m, rho = state["mass"], state["density"]
        v_before = state["v"].copy() if self.budget is not None else None
        vt = np.ascontiguousarray(state["v"].T)  # by component, as the kernels take it
        name = "kappa_v" if divergence else "kappa"
        kappa = state.ensure(name)
        rest = self.rest_densities(state)
        pn = np.empty(len(state))
        err = np.empty(len(state))
        pairs = self.pair_arguments(state, wall)

        if divergence:
            tol = p.divergence_tolerance
            min_iter = 1
        else:
            tol = p.density_tolerance
            min_iter = 2

        def residual(kappa_out):
            if divergence:
                dfsph_kernels.dfsph_divergence_iteration(
                    vt, rho, alpha, *pairs, dt, self.nb.fb_off, MIN_DIVERGENCE_NEIGHBOURS,
                    kappa_out, pn, err,
                )  # fmt: skip
            else:
                dfsph_kernels.dfsph_density_iteration(
                    vt, rho, alpha, *pairs, dt, rest, kappa_out, pn, err
                )

        # Warm start: apply part of the last step's pressure, then iterate on the remainder;
        # only where the liquid is compressing now (as SPlisHSPlasH does). A drop that hit
        # the cup was stopped by last step's pressure; applying it again throws it back out.
        if not initial:
            kappa *= WARM_START
            residual(np.zeros_like(kappa))
            kappa[err <= 0.0] = 0.0
        p_per_kappa = m * m / rho
        np.multiply(kappa, p_per_kappa, out=pn)
        kernels.pressure_velocity_update(vt, pn, *pairs, dt)
        iterations = 0
        while True:
            residual(kappa)
            error = float(err.sum()) / max(len(err), 1)
            if (iterations >= min_iter and error <= tol) or iterations >= p.max_iterations:
                break
            kernels.pressure_velocity_update(vt, pn, *pairs, dt)
            iterations += 1
        # The last residual evaluation added an increment that was not applied.
        kappa -= pn / p_per_kappa
        state["v"][:] = vt.T
        if self.budget is not None:
            wall_dv = self.wall_pressure_change(state, kappa * p_per_kappa, wall, dt)
            self.budget.pressure_change(
                "divergence" if divergence else "pressure", state["v"] - v_before, wall_dv
            )
        return iterations, error
