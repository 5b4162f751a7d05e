"""Surface tension and adhesion: Akinci, Akinci & Teschner (2013), "Versatile surface tension
and adhesion for SPH fluids", ACM Trans. Graph. 32(6), 182. Used by the DFSPH and WCSPH solvers
(the classic solver keeps Mueller's colour field). Formulas cross-checked against
SPlisHSPlasH's SurfaceTension_Akinci2013.

Per pair of liquid particles, scaled by K_ij = 2 rho0 / (rho_i + rho_j) (stronger where the
neighbourhood is deficient, i.e. at the surface):

- cohesion F = -gamma m_i m_j C(r) x_ij / r with the spline C
  (``surface_tension_akinci2013_kernels.akinci_cohesion_w``: repulsive below 0.276 h,
  strongest attraction at h/2, zero at h);
- curvature F = -gamma m_i (n_i - n_j), normals n_i = h sum_j (m_j/rho_j) grad W_ij (cubic
  spline, a first pass over the particles);

and per liquid-wall pair (Akinci 2012 boundary particles, psi_b = rho0 V_b) adhesion
F = -beta m_i psi_b A(r) x_ib / r with A
(``surface_tension_akinci2013_kernels.akinci_adhesion_w``, non-zero for h/2 < r < h only).
``AkinciSurfaceTension.add_acceleration`` adds F / m_i to the
accelerations: two gathering numba loops (normals, then forces), deterministic.

Units. Read in SI, the paper's curvature acceleration -gamma (n_i - n_j) has the units of
gamma [m^4/(kg s^2)], not m/s^2: it lacks a density, and its weight against cohesion (which
carries m_j ~ rho0 spacing^3) depends on rho0 (the paper works at rho0 = 1000). With one
gamma, a syrup (1230 kg/m^3) droplet came out with 0.71 times the surface tension of a water
droplet. We write the curvature coefficient as gamma_n = gamma rho0 / rho_ref, rho_ref = 1000
kg/m^3 (the paper's form at water's density); then every term scales as sigma / rho0 and the
calibration holds for any density (syrup: period 0.95 of Rayleigh's).

Calibration of gamma. Both cohesion and curvature are linear in gamma and, at fixed h/spacing
(2, the default), the only length is h: dimensional analysis (and Kirkwood-Buff for the pair
force, sigma = (pi/8) rho0^2 gamma int r^4 C dr) gives sigma = gamma rho0^2 h^2 / c, so

    gamma = c sigma / (rho0^2 h^2),  c = COHESION_CALIBRATION (132 for DFSPH, 100 for WCSPH).

(Kirkwood-Buff alone would give c = 335; the curvature term and the discrete surface layer
change it.) c was fitted to Rayleigh's l = 2 droplet oscillation, omega^2 = 8 sigma/(rho R^3):
a zero-gravity lattice sphere of R = 6-8 spacings, settled for one period with damped
velocities, is set oscillating by the potential flow v = A (-x/2, -y/2, z) (velocity amplitude
25-35 % of R omega), and a damped sine is fitted to <z^2> - (<x^2> + <y^2>)/2. Water, solver's
own time step. DFSPH, c = 132, period / Rayleigh's: 0.94-1.05 (mean 1.01, six runs, R = 6, 7,
8 spacings) at 1 mm spacing; checked at 2 mm: 0.94-1.05 (mean 1.01), at 0.5 mm: 0.91-1.00;
espresso and syrup at 1 mm: 0.99 and 0.95. WCSPH needs a weaker gamma (with c = 132 its
periods were 0.81-0.89 at R = 6); with c = 100: 0.88-1.04 at R = 6, 1.17-1.37 at R = 8 spacings
(its calibration is the rougher one). The oscillation decays within about one period (SPH's
numerical damping at 6-8 particles per radius; water's own decay time is 60 periods), so a
single fit scatters by about 5 %, also between runs that differ only slightly.

Time step. The force is explicit and as stiff as capillary waves at the particle scale: the
shared limit sqrt(rho0 h^3 / (2 pi sigma)) (Brackbill's capillary limit taken with h, twice
the spacing) let a droplet blow up (4.2 ms at 1 mm). Below it, the period is converged to a few
per cent only from about a tenth of it (a droplet at 1.0-1.5 ms came out 5-15 % slow and
expanded by 2-3 %; at 0.2-0.4 ms it is converged), so the solvers use
dt <= TIME_STEP_FACTOR sqrt(rho0 h^3 / (2 pi sigma)), TIME_STEP_FACTOR = 0.1 (0.42 ms for water
at 1 mm, 0.84 ms for coffee at 1.5 mm, 3.6 ms for espresso at 4 mm). A pour is CFL-limited
well below that.

Adhesion. beta = ADHESION_RATIO gamma. A drop of coffee (R = 6 spacings at 0.5 mm, so
slightly flattened by gravity) placed on a flat wall settles (spherical-cap angle from its
footprint and volume) at 165 degrees with beta = 0 (it barely touches: to the liquid the wall
is vacuum), 80-90 with beta = 5 gamma, 65-75 with 7.5, 32-43 with 10 and 6-13 with 15
(near-complete wetting). 10 is porcelain- or glass-like: water 36-44 degrees, a smaller drop
(R = 4) 47, at 0.25 mm (a 1.5 mm drop, less flattened) 64-69. In a tank at 1 mm the liquid does
not creep up the walls (the liquid at the wall within 0.1 spacing of the level in the middle,
with beta = 10 or 15; 1 spacing below it with beta = 0). But a puddle only one or two particles
deep is beyond the model: a 6 mm drop at 1 mm spacing slumps under gravity and, with any beta
> 0, runs out into a film of one layer. The adhesion kernel keeps pulling a particle until it
reaches the wall samples, and a particle with few liquid neighbours (spray, a spreading front)
is below rho0 and gets no wall pressure; such particles were sucked into the wall and skidded
along it, gaining speed. So adhesion fades out (factor 2 - rho_w / rho_w,rest, clamped to
[0, 1]) once a particle's wall density sum_b psi_b W_ib exceeds that of liquid resting on a
flat wall (``rest_wall_density``), i.e. once it is pressed closer to the wall than liquid at
rest. Before that change the angle jumped from 70 degrees to complete wetting between 7 and 8
gamma.

Thin streams (``benchmarks/stream_coherence.py``: coffee from a nozzle 3 particles across at
1.5 mm, falling 8 cm). At 1-2 ml/s the nozzle's particle layers fall apart within the first
centimetre with or without surface tension: 300-600 particles a second spread over a stream
that speeds up to 1.25 m/s leave 4-2 mm between layers, beyond cohesion's reach (h = 3 mm);
surface tension then only keeps each layer a bound blob. From 5 ml/s the stream is continuous
at the nozzle and surface tension holds it together: 8 pieces in flight instead of 16 at
5 ml/s, 5 instead of 21 at 10 ml/s.

Small fragments. The pressure solvers push only against compression, so nothing holds a
cluster of a few particles (density below rho0) at the rest spacing, and cohesion, whose pair
equilibrium is 0.276 h, pulls it to about half a spacing; such clusters stay bound and jiggle.
Switching the force off below 10 neighbours (as the colour field does) made it worse: the
force switching on and off as neighbours come and go threw particles off a spreading drop at
2 m/s, so every pair feels it, as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from . import kernels, surface_tension_akinci2013_kernels
from .boundary_akinci2012 import BoundaryParticles, wall_offset
from .smoothing import cubic_w

COHESION_CALIBRATION = {"dfsph": 132.0, "wcsph": 100.0}
"""c in gamma = c sigma / (rho0^2 h^2) [-] per solver, fitted to Rayleigh's droplet period
(see the module docstring)."""

CURVATURE_REFERENCE_DENSITY = 1000.0
"""rho_ref [kg/m^3] of the curvature coefficient gamma_n = gamma rho0 / rho_ref (docstring)."""

ADHESION_RATIO = 10.0
"""beta / gamma [-]: porcelain- or glass-like wetting (see the module docstring)."""

TIME_STEP_FACTOR = 0.1
"""dt <= TIME_STEP_FACTOR sqrt(rho0 h^3 / (2 pi sigma)) (see the module docstring)."""


def cohesion_coefficients(
    sigma: float, rest_density: float, h: float, solver: str = "dfsph"
) -> tuple[float, float]:
    """(gamma, gamma_n): Akinci's gamma [m^4/(kg s^2)] of the cohesion term and the curvature
    term's coefficient [m/s^2] that reproduce the surface tension sigma [N/m] with the named
    solver ("dfsph" or "wcsph")."""
    gamma = COHESION_CALIBRATION[solver] * sigma / (rest_density**2 * h**2)
    return gamma, gamma * rest_density / CURVATURE_REFERENCE_DENSITY


def time_step_limit(sigma: float, rest_density: float, h: float) -> float:
    """Largest stable explicit step [s] for the calibrated force (see the module docstring)."""
    return TIME_STEP_FACTOR * math.sqrt(rest_density * h**3 / (2.0 * math.pi * sigma))


def rest_wall_density(rest_density: float, spacing: float, h: float) -> float:
    """sum_b psi_b W_ib [kg/m^3] at liquid resting on a flat wall sampled at the spacing, its
    first layer as far from the samples as ``wall_offset`` puts it (cubic spline)."""
    return rest_density * _unit_rest_wall_fraction(round(h / spacing, 12))


@cache
def _unit_rest_wall_fraction(h: float) -> float:
    # Spacing 1; averaged over in-plane shifts, as the liquid lattice and the wall grid do not
    # line up in a scene.
    n = math.ceil(h) + 1
    g = np.arange(-n, n + 1, dtype=np.float64)
    gx, gz = np.meshgrid(g, g, indexing="ij")

    def plane(d: float, sx: float, sz: float) -> float:
        r = np.sqrt((gx + sx) ** 2 + d * d + (gz + sz) ** 2).ravel()
        return sum(cubic_w(float(v), h) for v in r)

    volume = 1.0 / plane(0.0, 0.0, 0.0)
    d0 = wall_offset(1.0, h) + 0.5
    shifts = [(0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)]
    return volume * sum(plane(d0, sx, sz) for sx, sz in shifts) / len(shifts)


@dataclass(frozen=True)
class AkinciSurfaceTension:
    """The model with its coefficients: gamma (cohesion) [m^4/(kg s^2)], gamma_n (curvature)
    [m/s^2] and beta (adhesion to boundary particles) [m^4/(kg s^2)], for support radius h [m],
    rest density [kg/m^3] and the wall density of liquid at rest on a wall, wall_rest [kg/m^3]
    (``rest_wall_density``; adhesion fades out above twice that)."""

    gamma: float
    gamma_n: float
    beta: float
    h: float
    rest_density: float
    wall_rest: float

    @classmethod
    def from_surface_tension(
        cls,
        sigma: float,
        rest_density: float,
        spacing: float,
        h: float,
        solver: str = "dfsph",
        adhesion_ratio: float = ADHESION_RATIO,
    ) -> AkinciSurfaceTension:
        """The calibrated model for a liquid of surface tension sigma [N/m] in that solver, at
        particle spacing and support radius h [m]."""
        gamma, gamma_n = cohesion_coefficients(sigma, rest_density, h, solver)
        wall = rest_wall_density(rest_density, spacing, h)
        return cls(gamma, gamma_n, adhesion_ratio * gamma, h, rest_density, wall)

    def add_acceleration(
        self, x: np.ndarray, m: np.ndarray, rho: np.ndarray, nb, boundary: BoundaryParticles,
        acc: np.ndarray,
    ) -> None:  # fmt: skip
        """acc += (cohesion + curvature + adhesion) / m_i [m/s^2] for positions x [m], masses
        m [kg], densities rho [kg/m^3] and the neighbourhood nb of x (a solver's
        ``Neighbourhood``, with the pairs' gradient factors)."""
        # Akinci's normals n_i = h sum_j (m_j / rho_j) dW_ij [-]: dW_ij is the gradient with
        # respect to x_i, so n points into the liquid; about 0 in the bulk, of order 1 at the
        # surface (h makes it dimensionless).
        by_component = np.empty((3, len(x)))
        kernels.gradient_sum(x, x, m / rho, nb.ff_off, nb.ff_idx, nb.ff_g, by_component)
        normals = np.ascontiguousarray(by_component.T)
        normals *= self.h
        surface_tension_akinci2013_kernels.akinci_surface_tension(
            x, m, rho, normals, nb.ff_off, nb.ff_idx, boundary.positions, boundary.psi,
            nb.fb_off, nb.fb_idx, self.h, self.rest_density, self.gamma, self.gamma_n, self.beta,
            self.wall_rest, acc,
        )  # fmt: skip
