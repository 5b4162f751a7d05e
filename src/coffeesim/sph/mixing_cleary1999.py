"""Miscible mixing: per-particle liquid fractions that diffuse with the SPH Laplacian of
Cleary & Monaghan (1999), "Conduction modelling using smoothed particle hydrodynamics",
J. Comput. Phys. 148, 227-264 (the pair form of Brookshaw 1985, Proc. Astron. Soc. Aust. 6,
207), and the rules by which a mix's density, viscosity and colour follow its fractions.

``fractions`` (n, L) are mass fractions c_il of the L liquids of the scene (the [liquid]
first, then each new [[pour]] liquid), summing to 1. Fick's law with one diffusivity D for
every liquid, with the conductance of ``diffusion_cleary1999_kernels.diffusion_exchange``
for "conductivity" rho D:

    m_i dc_il/dt = sum_j w_ij (c_jl - c_il),
    w_ij = -4 V_i V_j (rho_i D)(rho_j D)/(rho_i D + rho_j D) x_ij.dW_ij/(r^2 + 0.01 h^2).

w_ij = w_ji, so sum_i m_i c_il (the mass of liquid l) is conserved to round-off; one D for all
liquids keeps sum_l c_il = 1 (a diffusivity per pair of liquids needs the Maxwell-Stefan
equations). Particle masses stay as they were made: liquid moves between particles, and a
particle's rest density changes with its mix, so its volume does.

The physical D of coffee solubles and milk in water is molecular, about 1e-9 m^2/s (sucrose
0.52e-9 at 25 °C; milk's fat globules and casein micelles far less), the default of
[physics] mixing_diffusivity. Across a particle spacing s = 2 mm that takes s^2/D ≈ 4000 s:
at the resolutions a pour runs at it mixes nothing visible, and the mixing seen comes from the
flow folding the liquids together particle by particle. Raise D to the eddy diffusivity of
the stirring the particles do not resolve (u' l ≈ 0.05 m/s × 2 mm = 1e-4 m^2/s for a
vigorous pour) to see the mix a real pour makes at scales below a particle.

Mixing rules (per particle, from its mass fractions c and the liquids' values at its
temperature, see liquid_properties.py):
- rest density of an ideal mixture (volumes add): 1/rho = sum_l c_l/rho_l; volume fractions
  phi_l = rho c_l/rho_l;
- viscosity by Arrhenius' (1887, Z. Phys. Chem. 1, 285) logarithmic rule,
  ln mu = sum_l phi_l ln mu_l;
- colour: the two-constant Kubelka-Munk mix of the liquids' colours, weighted by each
  liquid's scattering strength (``coffeesim.colors.km_mix``): milk scatters, coffee mostly
  absorbs, so a quarter of espresso turns milk a latte's tan, not the grey that averaging
  the colours gives;
- heat capacity by mass, c_p = sum_l c_l c_p,l (exact for an ideal mixture), conductivity by
  volume, k = sum_l phi_l k_l (the parallel model, as Choi & Okos 1986 use).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..colors import km_mix
from . import diffusion_cleary1999_kernels
from .diffusion_cleary1999 import explicit_substeps, gradient_factors
from .liquid_properties import density_at, viscosity_at

if TYPE_CHECKING:
    from ..scene.model import Liquid
    from .solver import Solver
    from .state import ParticleState

MIN_VISCOSITY = 1e-9
"""Pa s: floor under a liquid's viscosity in the logarithmic rule (an inviscid liquid would
make the mix inviscid)."""


def liquid_array_names(liquids: Sequence[Liquid]) -> list[str]:
    """One identifier per liquid for its frame array, ``fraction_<preset>`` ("skimmed-milk"
    gives fraction_skimmed_milk; a second liquid of the same preset gets _2, _3, ...)."""
    out: list[str] = []
    for liquid in liquids:
        base = "fraction_" + re.sub(r"\W", "_", liquid.name)
        name, k = base, 2
        while name in out:
            name, k = f"{base}_{k}", k + 1
        out.append(name)
    return out


class LiquidMix:
    """The liquids of a scene and each particle's properties from its fractions and
    temperature (see the module docstring). With temperature_laws, the liquids' density and
    viscosity follow the particle's ``temperature`` [°C]; without, their preset values."""

    def __init__(self, liquids: Sequence[Liquid], temperature_laws: bool):
        self.liquids = tuple(liquids)
        self.temperature_laws = temperature_laws
        self.names = liquid_array_names(self.liquids)
        self.color = np.array([liq.color for liq in self.liquids], dtype=np.float64)
        self.scattering = np.array([liq.scattering for liq in self.liquids])
        self.conductivity = np.array([liq.thermal_conductivity for liq in self.liquids])
        self.heat_capacity = np.array([liq.heat_capacity for liq in self.liquids])

    def __len__(self) -> int:
        return len(self.liquids)

    def mass_fractions(self, state: ParticleState) -> np.ndarray:
        """(n, L) mass fractions (all of the one liquid when the scene has one)."""
        if "fractions" in state:
            return state["fractions"]
        return np.ones((len(state), 1))

    def pure(self, liquid: int, n: int) -> np.ndarray:
        """(n, L) fractions of n particles of liquid index `liquid` only."""
        c = np.zeros((n, len(self)))
        c[:, liquid] = 1.0
        return c

    def per_liquid(self, temperature: np.ndarray | None, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Each liquid's rest density [kg/m^3] and viscosity [Pa s] at each particle, (n, L)."""
        rho = np.empty((n, len(self)))
        mu = np.empty((n, len(self)))
        for k, liq in enumerate(self.liquids):
            if self.temperature_laws and temperature is not None:
                t_ref = liq.temperature if liq.temperature is not None else 20.0
                rho[:, k] = density_at(liq.density, t_ref, temperature)
                mu[:, k] = viscosity_at(liq.viscosity, t_ref, liq.viscosity_activation, temperature)
            else:
                rho[:, k] = liq.density
                mu[:, k] = liq.viscosity
        return rho, mu

    def properties(self, c: np.ndarray, temperature: np.ndarray | None) -> dict[str, np.ndarray]:
        """rest_density [kg/m^3], viscosity [Pa s], volume fractions phi (n, L) and colour
        (n, 3) float32 of particles with mass fractions c (n, L) at temperature [°C] (n,)."""
        rho_l, mu_l = self.per_liquid(temperature, len(c))
        specific = c / rho_l  # m^3/kg of each liquid per kg of mix
        rest = 1.0 / specific.sum(axis=1)
        phi = specific * rest[:, None]
        mu = np.exp((phi * np.log(np.maximum(mu_l, MIN_VISCOSITY))).sum(axis=1))
        color = km_mix(phi, self.color, self.scattering).astype(np.float32)
        return {"rest_density": rest, "viscosity": mu, "phi": phi, "color": color}

    def thermal(self, state: ParticleState) -> tuple[np.ndarray, np.ndarray]:
        """Conductivity [W/(m K)] and specific heat capacity [J/(kg K)] of each particle."""
        c = self.mass_fractions(state)
        if c.shape[1] == 1:
            n = len(state)
            return np.full(n, self.conductivity[0]), np.full(n, self.heat_capacity[0])
        temperature = state["temperature"] if "temperature" in state else None
        phi = self.properties(c, temperature)["phi"]
        return phi @ self.conductivity, c @ self.heat_capacity

    def new_fields(self, liquid: int, temperature: float | None, n: int) -> dict[str, np.ndarray]:
        """The mixing and heat fields of n new particles of liquid index `liquid` at
        temperature [°C] (None: heat is off): fractions (two or more liquids), temperature,
        rest_density, viscosity and colour."""
        c = self.pure(liquid, n)
        t = None if temperature is None else np.full(n, float(temperature))
        props = self.properties(c, t)
        out = {
            "rest_density": props["rest_density"],
            "viscosity": props["viscosity"],
            "color": props["color"],
        }
        if len(self) > 1:
            out["fractions"] = c
        if t is not None:
            out["temperature"] = t
        return out

    def advance(self, state: ParticleState, solver: Solver, dt: float) -> None:
        """Brings rest density, viscosity (and colour, with several liquids) up to the
        particles' current fractions and temperatures (after mixing and heat moved them)."""
        if len(state) == 0:
            return
        temperature = state["temperature"] if "temperature" in state else None
        props = self.properties(self.mass_fractions(state), temperature)
        state.add("rest_density", props["rest_density"])
        state.add("viscosity", props["viscosity"])
        if len(self) > 1:
            state.add("color", props["color"])

    def frame_arrays(self, state: ParticleState, order: np.ndarray) -> dict[str, np.ndarray]:
        """fraction_<liquid> arrays (mass fractions, in particle-id order) for the frames."""
        if "fractions" not in state:
            return {}
        c = state["fractions"][order]
        return {name: c[:, k] for k, name in enumerate(self.names)}


class Mixing:
    """Diffusion of the ``fractions`` field at diffusivity [m^2/s] (module docstring)."""

    def __init__(self, diffusivity: float, h: float):
        self.diffusivity = float(diffusivity)
        self.h = float(h)

    def advance(self, state: ParticleState, solver: Solver, dt: float) -> None:
        """Fick diffusion over dt [s], explicit Euler in as many sub-steps as needed."""
        if len(state) == 0 or self.diffusivity <= 0.0 or "fractions" not in state:
            return
        nb = solver.neighbours(state)
        ff_g, _ = gradient_factors(solver, state["x"])
        x, m, rho = state["x"], state["mass"], state["density"]
        c = state["fractions"]
        cond = rho * self.diffusivity  # kg/(m s): the "conductivity" of mass diffusion
        rate = np.empty_like(c)
        diagonal = np.empty(len(state))
        args = (x, m, rho, cond, nb.ff_off, nb.ff_idx, ff_g, self.h)
        diffusion_cleary1999_kernels.diffusion_exchange(*args, c, rate, diagonal)
        steps = explicit_substeps(dt, diagonal, m)
        sub = dt / steps
        for s in range(steps):
            if s:
                diffusion_cleary1999_kernels.diffusion_exchange(*args, c, rate, diagonal)
            c += (sub / m)[:, None] * rate
