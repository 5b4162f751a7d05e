"""Walls: the tank, the table and meshes (cups, machines, user models), as surface samples for
the SPH sums and solids for the safety net (boxes, or a signed-distance grid for a mesh).

A ``Wall`` has boundary-particle samples placed ``offset`` behind each face that liquid can
touch (see ``coffeesim.sph.boundary_akinci2012.wall_offset``) and the axis-aligned solid
boxes it is made of, which the safety net keeps particle centres out of. y is up and the
table top is the plane y = 0. Lengths in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .sampling import collider_samples, rectangle_grid, unique_points
from .sdf import SignedDistanceGrid


@dataclass(frozen=True)
class Wall:
    """One wall object: samples [m] (k, 3), solid boxes lo/hi [m] (b, 3) and/or a signed-distance
    grid of its solid, and its materials."""

    name: str
    samples: np.ndarray
    solid_lo: np.ndarray
    solid_hi: np.ndarray
    restitution: float
    friction: float
    sdf: SignedDistanceGrid | None = None


def wall_thickness(spacing: float, offset: float) -> float:
    """Thickness [m] of a wall solid: deeper than its samples, and at least two spacings so a
    fast particle's segment test has a solid to hit."""
    return max(2.0 * spacing, offset + spacing)


def _box_faces(lo, hi, spacing, faces):
    """Grid samples on the named faces (x-, x+, y-, y+, z-, z+) of the box [lo, hi]."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    ext = hi - lo
    ex, ey, ez = np.diag(ext)
    out = []
    for face in faces:
        axis = "xyz".index(face[0])
        origin = lo.copy()
        if face[1] == "+":
            origin[axis] = hi[axis]
        u, v = [(ey, ez), (ex, ez), (ex, ey)][axis]
        out.append(rectangle_grid(origin, u, v, spacing))
    return np.concatenate(out)


def tank_wall(lo, hi, open_top: bool, spacing: float, offset: float, restitution, friction):
    """The tank: a box container with inner faces at lo and hi [m], open or closed on top."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    faces = ["x-", "x+", "y-", "z-", "z+"] + ([] if open_top else ["y+"])
    s_lo = lo - offset
    s_hi = hi + offset
    if open_top:
        s_hi[1] = hi[1]
    samples = unique_points(_box_faces(s_lo, s_hi, spacing, faces), 1e-3 * spacing)
    t = wall_thickness(spacing, offset)
    top = hi[1] + (0.0 if open_top else t)
    solids_lo, solids_hi = [], []
    for axis in range(3):
        for side in (-1, 1):
            if axis == 1 and side == 1 and open_top:
                continue
            b_lo = lo - t
            b_hi = hi + t
            b_hi[1] = top
            if side < 0:
                b_hi[axis] = lo[axis]
            else:
                b_lo[axis] = hi[axis]
            solids_lo.append(b_lo)
            solids_hi.append(b_hi)
    return Wall("tank", samples, np.array(solids_lo), np.array(solids_hi), restitution, friction)


def table_wall(size, spacing: float, offset: float, restitution, friction, exclude=None):
    """The table top: the plane y = 0 over size = (x extent, z extent) [m] around the origin.

    exclude: optional (lo, hi) footprint [m] where another wall (a tank standing on the table)
    already covers the table, so no samples are placed there.
    """
    half = np.array([size[0] / 2.0, 0.0, size[1] / 2.0])
    origin = np.array([-half[0], -offset, -half[2]])
    samples = rectangle_grid(origin, (size[0], 0.0, 0.0), (0.0, 0.0, size[1]), spacing)
    if exclude is not None:
        e_lo, e_hi = (np.asarray(a, dtype=np.float64) for a in exclude)
        covered = np.all(
            (samples[:, [0, 2]] > e_lo[[0, 2]]) & (samples[:, [0, 2]] < e_hi[[0, 2]]), 1
        )
        samples = samples[~covered]
    t = wall_thickness(spacing, offset)
    lo = np.array([[-half[0], -t, -half[2]]])
    hi = np.array([[half[0], 0.0, half[2]]])
    return Wall("table", samples, lo, hi, restitution, friction)


SDF_CELLS_PER_SPACING = 2
"""Grid nodes per particle spacing of a mesh's signed-distance grid: the trilinear lookup is
exact on flat walls and within a fraction of a spacing at the rim of a cup."""


def mesh_wall(name, mesh, closed: bool, spacing: float, offset: float, restitution, friction,
              bounds=None) -> Wall:  # fmt: skip
    """A mesh (a trimesh.Trimesh [m]) as a wall: Akinci samples ``offset`` inside its solid and
    a signed-distance grid for the safety net.

    An open or thin shell (closed False) is given the thickness of one spacing, sampled on
    both sides. bounds: optional (lo, hi) box [m] outside which the mesh is no wall (the part
    of a machine liquid cannot reach).
    """
    shell = 0.0 if closed else spacing
    faces = np.asarray(mesh.faces)
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    band = offset + 3.0 * spacing
    if bounds is not None:
        lo = np.maximum(np.asarray(bounds[0], dtype=np.float64), mesh.bounds[0] - band)
        hi = np.minimum(np.asarray(bounds[1], dtype=np.float64), mesh.bounds[1] + band)
        if np.any(hi <= lo):
            return Wall(name, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)),
                        restitution, friction)  # fmt: skip
        bounds = (lo, hi)
    samples = collider_samples(
        vertices, faces, spacing, offset, closed, shell_thickness=shell, bounds=bounds
    )
    cell = spacing / SDF_CELLS_PER_SPACING
    try:
        sdf = SignedDistanceGrid.from_mesh(vertices, faces, cell, band, closed, shell, bounds)
    except ValueError:
        # Too many nodes at that resolution (a big user model): one node per spacing still
        # keeps flat walls exact.
        sdf = SignedDistanceGrid.from_mesh(vertices, faces, spacing, band, closed, shell, bounds)
    empty = np.zeros((0, 3))
    return Wall(name, samples, empty, empty, restitution, friction, sdf)
