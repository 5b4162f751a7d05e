"""A resting cubic lattice, periodic across y and z (ghost copies), free at the ends of x: a
1-D diffusion set-up on which the transport kernels run directly, without a simulation."""

from __future__ import annotations

import numpy as np

from coffeesim.sph import diffusion_cleary1999_kernels, kernels
from coffeesim.sph.boundary_akinci2012 import lattice_density_sum
from coffeesim.sph.neighbours import NeighbourGrid

SPACING = 0.002  # m
H = 2.0 * SPACING  # m, the default support radius


class PeriodicSlab:
    """nx x ny x nz particles at SPACING; rows [0, n) are the real particles, the rest ghost
    copies across y and z whose values `sync` copies from their originals."""

    def __init__(self, nx: int, ny: int = 5, nz: int = 5, rest_density: float = 1000.0):
        s = SPACING
        g = np.stack(
            np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1
        ).reshape(-1, 3)
        real = (g + 0.5) * s
        self.n = len(real)
        self.x_axis = real[:, 0]
        shifts = [(0, dy, dz) for dy in (-1, 0, 1) for dz in (-1, 0, 1) if (dy, dz) != (0, 0)]
        period = np.array([0.0, ny * s, nz * s])
        ghosts = [real + np.multiply(sh, period) for sh in shifts]
        self.x = np.ascontiguousarray(np.concatenate([real, *ghosts]))
        self.source = np.concatenate([np.arange(self.n)] * (1 + len(shifts)))
        grid = NeighbourGrid(H)
        grid.build(self.x)
        nl = grid.query(real)
        extra = len(self.x) - self.n
        self.off = np.concatenate([nl.offsets, np.full(extra, nl.offsets[-1])]).astype(np.int64)
        self.idx = nl.indices
        self.g = np.empty(len(self.idx), dtype=np.float32)  # W'(r)/r of each pair
        kernels.cubic_gradient_factors(self.x, self.off, self.idx, self.x, H, self.g)
        self.mass_per_density = 1.0 / lattice_density_sum(s, H, "cubic")  # m^3
        self.rho = np.full(len(self.x), float(rest_density))
        self.m = self.rho * self.mass_per_density

    def sync(self, u: np.ndarray) -> None:
        """Copy the real particles' values to their ghosts."""
        u[self.n :] = u[self.source[self.n :]]

    def exchange(self, cond: np.ndarray, u: np.ndarray):
        """(rate, diagonal) of diffusion_cleary1999_kernels.diffusion_exchange over the lattice."""
        rate = np.empty_like(u)
        diagonal = np.empty(len(self.x))
        diffusion_cleary1999_kernels.diffusion_exchange(
            self.x, self.m, self.rho, cond, self.off, self.idx, self.g, H, u, rate, diagonal
        )
        return rate, diagonal
