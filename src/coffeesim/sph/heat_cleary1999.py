"""Heat: SPH heat conduction of Cleary & Monaghan (1999), "Conduction modelling using smoothed
particle hydrodynamics", J. Comput. Phys. 148, 227-264, with Newton cooling to the walls and
the air.

Temperatures are in °C (the scene's unit), differences in K. Per particle i (mass m_i, specific
heat capacity c_i, conductivity k_i):

    m_i c_i dT_i/dt = sum_j w_ij (T_j - T_i) + h_w A_w,i (T_w,i - T_i) + h_a A_a,i (T_air - T_i)

with Cleary & Monaghan's pair conductance (their eq. 8 times m_i c_i)
w_ij = -4 V_i V_j k_i k_j/(k_i + k_j) x_ij.dW_ij/(r^2 + 0.01 h^2), V = m/rho: symmetric in i
and j, so conduction conserves sum_i m_i c_i T_i to round-off, and the harmonic mean of k keeps
the flux right across a jump of conductivity (milk against espresso). The loss terms use the
scene's heat-transfer coefficients h_w (liquid to wall) and h_a (free surface to air)
[W/(m^2 K)] and contact areas estimated per particle
(``heat_cleary1999_kernels.wall_air_contact``). The table, tank and machine are heat baths at the
air's temperature; the cup is one body of heat
capacity C_cup at one temperature T_cup (lumped capacitance: its wall is a few millimetres of
ceramic or glass, Biot number h L/k below 1), warmed by the liquid and cooled by the air on
its outside (half its mesh's area):

    C_cup dT_cup/dt = sum_i h_w A_w,i f_i (T_i - T_cup) - h_a A_out (T_cup - T_air)

where f_i is the cup's share of particle i's wall contact. C_cup defaults to the model's
volume times its material's density and specific heat (
WALL_MATERIALS). Evaporation is not
modelled. Explicit Euler, sub-stepped so that dt sum_j w_ij / (m_i c_i) <= 1/2 (no
overshoot; at the conductivity of water and millimetre spacings the solver's step is far
below that anyway: h^2/alpha = 110 s at h = 4 mm).

The liquids' density and viscosity follow their temperature by the laws of
liquid_properties.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import numpy as np

from . import diffusion_cleary1999_kernels, heat_cleary1999_kernels, kernels
from .boundary_akinci2012 import lattice_density_sum
from .diffusion_cleary1999 import explicit_substeps, gradient_factors
from .smoothing import cubic_dw
from .surface_tension_akinci2013 import rest_wall_density

if TYPE_CHECKING:
    from .mixing_cleary1999 import LiquidMix
    from .solver import Solver
    from .state import ParticleState

WALL_MATERIALS: dict[str, tuple[float, float]] = {
    "ceramic": (2400.0, 1050.0),  # porcelain (material-properties.org, porcelain)
    "glass": (2500.0, 840.0),  # soda-lime glass (Engineering ToolBox, specific heat of solids)
    "metal": (7900.0, 500.0),  # austenitic stainless steel
    "plastic": (900.0, 1700.0),  # polypropylene
}
"""Density [kg/m^3] and specific heat capacity [J/(kg K)] of each cup material."""

THIN_WALL = 0.003
"""Wall thickness [m] assumed for a cup mesh that encloses no volume (an open shell)."""


def cup_heat_capacity(mesh, material: str) -> float:
    """Heat capacity [J/K] of a cup: the volume of its (trimesh) mesh, or for an open shell half
    its area times THIN_WALL, times its material's density and specific heat."""
    volume = float(mesh.volume) if mesh.is_watertight else 0.5 * float(mesh.area) * THIN_WALL
    density, specific_heat = WALL_MATERIALS[material]
    return abs(volume) * density * specific_heat


@dataclass
class CupHeat:
    """The cup as one body of heat (see the module docstring): its heat capacity [J/K], the
    area of its outside in the air [m^2] and its temperature [°C], which changes as the run
    goes."""

    heat_capacity: float
    outer_area: float
    temperature: float


def free_surface_gradient_sum(spacing: float, h: float) -> float:
    """sum_i V_i |sum_j V_j dW_ij| per unit area [-] through the flat free surface of a cubic
    lattice at the spacing (cubic spline): the factor that makes the colour-gradient estimate
    of the air contact area exact on a flat surface (about 0.51 at h = 2 spacings; the
    particles sample only the liquid side of the smoothed surface)."""
    return _unit_free_surface_sum(round(h / spacing, 12))


@cache
def _unit_free_surface_sum(h: float) -> float:
    # Spacing 1: layers a = 0, 1, ... below the surface; in-plane terms cancel by symmetry.
    volume = 1.0 / lattice_density_sum(1.0, h, "cubic")
    n = math.ceil(h) + 1
    g = np.arange(-n, n + 1, dtype=np.float64)
    gx, gz = np.meshgrid(g, g, indexing="ij")
    total = 0.0
    for a in range(n + 1):
        normal = 0.0
        for b in range(a + n + 1):
            dy = float(a - b)
            for r in np.sqrt(gx * gx + gz * gz + dy * dy).ravel():
                if 1e-12 < r < h:
                    normal += volume * cubic_dw(float(r), h) * dy / r
        total += volume * abs(normal)
    return total


class HeatConduction:
    """Temperature field ``temperature`` [°C] of the particles (see the module docstring).

    mix gives each particle's conductivity and heat capacity from its liquids; cup_walls (nb,)
    bool: which boundary particles are the cup's; cup: the cup's heat (None: no cup); spacing
    and h [m]."""

    def __init__(
        self,
        mix: LiquidMix,
        cup_walls: np.ndarray,
        cup: CupHeat | None,
        air_temperature: float,
        air_heat_transfer: float,
        wall_heat_transfer: float,
        spacing: float,
        h: float,
    ):
        self.mix = mix
        self.cup = cup
        # 1 on the cup's wall particles: the kernel's area-weighted mean of it is each
        # particle's cup share of its wall contact.
        self.cup_walls = np.asarray(cup_walls, dtype=np.float64)
        self.air_temperature = float(air_temperature)
        self.air_heat_transfer = float(air_heat_transfer)
        self.wall_heat_transfer = float(wall_heat_transfer)
        self.spacing = float(spacing)
        self.h = float(h)
        # The sum of V_b W_ib of liquid resting on a flat wall: one face of contact.
        self.wall_rest = rest_wall_density(1.0, spacing, h)
        self.air_flat = free_surface_gradient_sum(spacing, h)
        self.lost = 0.0  # J the liquid gave to walls and air so far (diagnostics)

    def contact(self, state: ParticleState, solver: Solver):
        """(wall area [m^2], the cup's share of it [-], air area [m^2]) per particle, and the
        fluid pairs' gradient factors."""
        nb = solver.neighbours(state)
        ff_g, fb_g = gradient_factors(solver, state["x"])
        n = len(state)
        area_wall, cup_share, area_air = np.empty(n), np.empty(n), np.empty(n)
        bnd = solver.boundary
        x, m, rho = state["x"], state["mass"], state["density"]
        fluid_grad = np.empty((3, n))
        kernels.gradient_sum(x, x, m / rho, nb.ff_off, nb.ff_idx, ff_g, fluid_grad)
        heat_cleary1999_kernels.wall_air_contact(
            x, m, rho, fluid_grad, bnd.positions, bnd.volumes, self.cup_walls, nb.fb_off,
            nb.fb_idx, fb_g, self.h, self.spacing, self.wall_rest, area_wall, cup_share, area_air,
        )  # fmt: skip
        area_air /= self.air_flat
        return area_wall, cup_share, area_air, ff_g

    def advance(self, state: ParticleState, solver: Solver, dt: float) -> None:
        """Conduction and losses over dt [s], explicit Euler in as many sub-steps as needed."""
        if len(state) == 0:
            return
        t = state["temperature"]
        k, cp = self.mix.thermal(state)
        capacity = state["mass"] * cp  # J/K
        area_wall, cup_share, area_air, ff_g = self.contact(state, solver)
        ga = self.air_heat_transfer * area_air  # W/K
        gw = self.wall_heat_transfer * area_wall
        g_cup = gw * cup_share  # W/K, liquid to cup
        cup, air = self.cup, self.air_temperature
        g_out = 0.0 if cup is None else self.air_heat_transfer * cup.outer_area  # cup to air
        nb = solver.nb
        u = t.reshape(-1, 1)
        rate = np.empty_like(u)
        diagonal = np.empty(len(state))
        x, m, rho = state["x"], state["mass"], state["density"]
        args = (x, m, rho, k, nb.ff_off, nb.ff_idx, ff_g, self.h)
        diffusion_cleary1999_kernels.diffusion_exchange(*args, u, rate, diagonal)
        steps = explicit_substeps(dt, diagonal + ga + gw, capacity)
        if cup is not None:
            g_total = np.array([float(g_cup.sum()) + g_out])
            steps = max(steps, explicit_substeps(dt, g_total, np.array([cup.heat_capacity])))
        sub = dt / steps
        for s in range(steps):
            if s:
                diffusion_cleary1999_kernels.diffusion_exchange(*args, u, rate, diagonal)
            t_cup = air if cup is None else cup.temperature
            t_wall = air + cup_share * (t_cup - air)  # the cup's and the other walls' mean
            loss = ga * (air - t) + gw * (t_wall - t)  # W, into the liquid
            self.lost -= sub * float(loss.sum())
            if cup is not None:
                gained = float((g_cup * (t - t_cup)).sum()) - g_out * (t_cup - air)  # W
                cup.temperature = t_cup + sub * gained / cup.heat_capacity
            t += sub * (rate[:, 0] + loss) / capacity
