"""The SPH diffusion operator of Cleary & Monaghan (1999), "Conduction modelling using smoothed
particle hydrodynamics", J. Comput. Phys. 148, 227-264, that heat conduction
(heat_cleary1999.py) and the mixing of liquids (mixing_cleary1999.py) share: a quantity u
moves between neighbours with the symmetric pair conductance w_ij
(``diffusion_cleary1999_kernels.diffusion_exchange``), integrated by explicit Euler in as
many sub-steps as keep it monotone.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from . import kernels

if TYPE_CHECKING:
    from .solver import Solver

MAX_EULER_FRACTION = 0.5
"""Largest dt sum_j w_ij / (m_i c_i) of one explicit sub-step (1 is the limit of monotone
Euler; a half leaves room for the neighbourhood to change within the step)."""


def gradient_factors(solver: Solver, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cubic spline's g = W'(r)/r [1/m^5] (float32) of each pair of the solver's current
    neighbour lists of positions x [m] (fluid, wall; the pair gradient is g x_ij, see
    kernels.py): the solver's own where it keeps them (DFSPH, WCSPH), else computed here (the
    classic solver's poly6 has none)."""
    nb = solver.nb
    if nb.with_gradients:
        return nb.ff_g, nb.fb_g
    ff = np.empty(len(nb.ff_idx), dtype=np.float32)
    kernels.cubic_gradient_factors(x, nb.ff_off, nb.ff_idx, x, nb.h, ff)
    fb = np.empty(len(nb.fb_idx), dtype=np.float32)
    kernels.cubic_gradient_factors(x, nb.fb_off, nb.fb_idx, solver.boundary.positions, nb.h, fb)
    return ff, fb


def explicit_substeps(dt: float, diagonal: np.ndarray, capacity: np.ndarray) -> int:
    """Sub-steps of explicit Euler keeping dt_sub diagonal_i / capacity_i <= MAX_EULER_FRACTION."""
    if len(diagonal) == 0:
        return 1
    worst = float(np.max(diagonal / capacity))
    return max(1, math.ceil(dt * worst / MAX_EULER_FRACTION))
