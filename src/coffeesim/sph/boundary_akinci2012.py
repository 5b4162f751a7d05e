"""Boundary particles with per-particle volume: Akinci et al. (2012), "Versatile rigid-fluid
coupling for incompressible SPH", ACM Trans. Graph. 31(4), 62.

Walls are sampled on their surfaces by one layer of static particles. Each gets the volume
V_b = 1 / sum_k W_bk (k over boundary particles, itself included) and enters the fluid's
sums with the mass-like psi_b = rho0 V_b, so sparse and dense or overlapping samplings
contribute alike and a liquid next to a wall has its rest density rather than a deficit.

A single layer weighs as much as the missing liquid only at a certain distance: at rest the
first liquid layer sits about 1.1 spacings above the sample plane (h = 2 spacings), not the
half spacing a lattice keeps from a wall. ``wall_offset`` computes that distance for the
kernel and h in use, and walls are sampled that much minus half a spacing behind their
geometric surface, so the liquid rests against the surface the user placed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache

import numpy as np

from .kernels import cells_marked, kernel_sum
from .neighbours import NeighbourGrid, NeighbourList
from .smoothing import cubic_w, poly6_w

KERNELS = {"cubic": 0, "poly6": 1}


def _w(kernel: str):
    return cubic_w if kernel == "cubic" else poly6_w


def lattice_density_sum(spacing: float, h: float, kernel: str) -> float:
    """sum_j W(|x_j|) over an infinite cubic lattice [1/m^3]; rho0 / this is the rest mass."""
    w = _w(kernel)
    n = math.ceil(h / spacing)
    r = np.arange(-n, n + 1) * spacing
    g = np.stack(np.meshgrid(r, r, r, indexing="ij"), -1).reshape(-1, 3)
    return float(sum(w(float(d), h) for d in np.linalg.norm(g, axis=1)))


def _plane_sum(distance: float, spacing: float, h: float, kernel: str, shifts) -> float:
    """Mean over in-plane shifts of sum W over a square grid at the given normal distance."""
    w = _w(kernel)
    n = math.ceil(h / spacing) + 1
    r = np.arange(-n, n + 1) * spacing
    gx, gz = np.meshgrid(r, r, indexing="ij")
    total = 0.0
    for sx, sz in shifts:
        d = np.sqrt((gx + sx) ** 2 + distance**2 + (gz + sz) ** 2).ravel()
        total += sum(w(float(x), h) for x in d)
    return total / len(shifts)


def wall_offset(spacing: float, h: float, kernel: str = "cubic") -> float:
    """Distance [m] between the sample plane of a wall and its geometric surface.

    One-dimensional model of a liquid lattice resting on a flat single-layer wall: find the
    distance d0 of the first liquid layer from the sample plane at which that layer has the
    lattice's full density, then return d0 - spacing / 2. Averaged over in-plane shifts of the
    wall grid against the liquid lattice (they are not aligned in a real scene).
    """
    # The model is scale-free: solve it once per kernel and ratio h / spacing.
    return spacing * _unit_wall_offset(round(h / spacing, 12), kernel)


@cache
def _unit_wall_offset(h: float, kernel: str) -> float:
    spacing = 1.0
    shifts = [(0.0, 0.0), (0.5 * spacing, 0.0), (0.0, 0.5 * spacing), (0.5 * spacing,) * 2]
    full = lattice_density_sum(spacing, h, kernel)
    vb = 1.0 / _plane_sum(0.0, spacing, h, kernel, [(0.0, 0.0)])
    layers = [_plane_sum(k * spacing, spacing, h, kernel, [(0.0, 0.0)]) for k in range(8)]
    liquid_side = sum(layers[k] for k in range(8) if k * spacing < h)

    def density(d0: float) -> float:
        return liquid_side + vb * _plane_sum(d0, spacing, h, kernel, shifts) - full

    lo, hi = 0.5 * spacing, h  # density(lo) > 0 (the wall is too close), density(h) < 0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if density(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi) - 0.5 * spacing


class BoundaryParticles:
    """All static wall particles of a scene with their Akinci volumes.

    Attributes: ``positions`` [m] (nb, 3), ``volumes`` [m^3] (nb,), ``psi`` = rho0 V_b [kg]
    (nb,), ``friction`` (nb,) the friction factor of the wall each particle belongs to.
    """

    def __init__(
        self,
        patches: Sequence[tuple[np.ndarray, float]],
        h: float,
        rest_density: float,
        kernel: str = "cubic",
    ):
        """patches: (points [m] (k, 3), friction factor) per wall."""
        pts = [np.asarray(p, dtype=np.float64).reshape(-1, 3) for p, _ in patches]
        fr = [np.full(len(p), f) for p, (_, f) in zip(pts, patches, strict=True)]
        self.positions = np.ascontiguousarray(np.concatenate(pts) if pts else np.zeros((0, 3)))
        self.friction = np.concatenate(fr) if fr else np.zeros(0)
        self.h = h
        self.grid = NeighbourGrid(h)
        self.grid.build(self.positions)
        own = self.grid.query(self.positions)
        inverse_volume = np.empty(len(self.positions))
        kernel_sum(
            self.positions,
            own.offsets,
            own.indices,
            self.positions,
            np.ones(len(self.positions)),
            h,
            KERNELS[kernel],
            inverse_volume,
        )
        self.volumes = 1.0 / inverse_volume
        self.psi = rest_density * self.volumes
        self._reach = _Reach(self.positions, h)

    def __len__(self) -> int:
        return len(self.positions)

    def neighbours(self, points: np.ndarray) -> NeighbourList:
        """Wall particles within h of each point.

        Only the points in reach of a wall are looked up in the wall grid (in a tank most
        liquid is not: 22 % of the dam break's 54,000 particles are, and its wall query takes
        3.0 instead of 7.2 ms); the others get empty lists. The lists are the same either
        way."""
        points = np.asarray(points, dtype=np.float64)
        near = self._reach.near(points)
        if near is None or near.all():
            return self.grid.query(points)
        sub = self.grid.query(np.ascontiguousarray(points[near]))
        counts = np.zeros(len(points), dtype=np.int64)
        counts[near] = np.diff(sub.offsets)
        offsets = np.zeros(len(points) + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        return NeighbourList(offsets=offsets, indices=sub.indices)


class _Reach:
    """Which points may lie within h of a wall particle: a boolean grid of cells of size h
    over the walls, true on the cells of wall particles and on their 26 neighbours (a point
    in any other cell is more than h from every wall particle). None from ``near`` when the
    grid would be too large (over 2^24 cells, 16 MiB): then every point is looked up."""

    MAX_CELLS = 1 << 24

    def __init__(self, walls: np.ndarray, h: float):
        self.h = h
        self.cells = None
        if len(walls) == 0:
            return
        lo = np.floor(walls.min(axis=0) / h).astype(np.int64) - 1
        hi = np.floor(walls.max(axis=0) / h).astype(np.int64) + 1
        shape = hi - lo + 1
        if np.prod(shape.astype(np.float64)) > self.MAX_CELLS:
            return
        own = np.zeros(tuple(shape), dtype=bool)
        own[tuple((np.floor(walls / h).astype(np.int64) - lo).T)] = True
        for axis in range(3):  # a 3 x 3 x 3 dilation, one axis at a time
            own = _dilate(own, axis)
        self.lo, self.cells = lo, own

    def near(self, points: np.ndarray) -> np.ndarray | None:
        if self.cells is None:
            return None
        near = np.empty(len(points), dtype=bool)
        cells_marked(points, self.h, self.lo, self.cells, near)
        return near


def _dilate(a: np.ndarray, axis: int) -> np.ndarray:
    """a or its neighbours one cell either way along axis (boolean)."""
    out = a.copy()
    lead = [slice(None)] * 3
    lag = [slice(None)] * 3
    lead[axis], lag[axis] = slice(1, None), slice(None, -1)
    out[tuple(lead)] |= a[tuple(lag)]
    out[tuple(lag)] |= a[tuple(lead)]
    return out
