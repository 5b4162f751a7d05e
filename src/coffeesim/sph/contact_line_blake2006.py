"""Contact-line friction: liquid moving over a dry wall is held back far more than its viscosity
says. T. D. Blake, "The physics of moving wetting lines", J. Colloid Interface Sci. 299 (2006)
1-13 (molecular-kinetic theory): where a liquid's edge advances or recedes over a solid, the
wetting line dissipates a force per unit length ζ U (U its speed), with a friction coefficient
ζ that for water-like liquids on glass and glazes is of order 10 to 100 times the liquid's
viscosity μ (Blake 2006; Duvivier, Blake & De Coninck, Langmuir 29 (2013) 10132).

Why it matters here: a drop that hits the sloped bottom of a dry cup slides off as a film one
particle thick. The resolved wall friction (Akinci et al. 2012, at the liquid's viscosity) sees
such a film as a particle-sized layer sheared over a particle's width, so it barely brakes it:
in the espresso cup a 2.6 mm drop falling 6 cm slid down the bowl, across the bottom and 4.8 cm
up the far wall, nearly out of the cup. A particle at the edge of the liquid stands for a piece
of wetting line about one spacing s long, so its friction force ζ U s is the resolved one,
μ_wall U s, with the wall viscosity raised to ζ: the wall friction of such particles is
multiplied by ζ/μ. With the lower end of the range, ζ/μ = 10, the same drop climbs 1.7 cm.

Which particles are at the liquid's edge: those with few liquid neighbours. At h = 2 s a
particle inside a lattice has 27 (itself included); one of the bulk's first layer at a flat
wall has 18, two thirds (the wall takes the rest); one in a film one particle thick 9, a third;
a lone drop fewer. The factor goes linearly from ζ/μ
at FILM_FRACTION[0] of a full neighbourhood to 1 at FILM_FRACTION[1], so the bulk beside a wall
keeps its physical viscosity and only films, fronts and drops on a wall feel the wetting line.
It only multiplies friction against walls; between liquid particles nothing changes.
"""

from __future__ import annotations

import functools
import math

import numpy as np

CONTACT_LINE_FRICTION = 10.0
"""ζ/μ: the contact-line friction coefficient as a multiple of the liquid's viscosity."""

FILM_FRACTION = (0.4, 0.6)
"""Liquid-neighbour count, as a fraction of a full neighbourhood, below which a particle is
all wetting line (first) and above which it is bulk liquid (second)."""


@functools.cache
def full_neighbourhood(support_ratio: float) -> int:
    """Neighbours (itself included) of a particle inside a cubic lattice of spacing s, within
    the support h = support_ratio * s: 27 for h = 2 s (those exactly at h have W = 0)."""
    r = support_ratio * (1.0 - 1e-9)  # a neighbour exactly at h has W = 0
    k = math.floor(r)
    g = np.arange(-k, k + 1)
    gx, gy, gz = np.meshgrid(g, g, g, indexing="ij")
    return int(np.count_nonzero(gx * gx + gy * gy + gz * gz < r * r))


def wall_friction_factors(ff_off: np.ndarray, support_ratio: float) -> np.ndarray:
    """Multiplier (n,) of each particle's wall friction from its liquid-neighbour count:
    ff_off are the CSR offsets of the liquid neighbour lists (each list holds the particle
    itself); support_ratio = h / s."""
    counts = np.diff(ff_off).astype(np.float64)
    fraction = counts / full_neighbourhood(float(support_ratio))
    lo, hi = FILM_FRACTION
    edge = np.clip((hi - fraction) / (hi - lo), 0.0, 1.0)
    return 1.0 + (CONTACT_LINE_FRICTION - 1.0) * edge


__all__ = [
    "CONTACT_LINE_FRICTION",
    "FILM_FRACTION",
    "full_neighbourhood",
    "wall_friction_factors",
]
