"""Sampling: liquid blocks (the original tool's "orientation" and "distribution") and walls.

A uniform block is a cubic lattice at the particle spacing, centred in the block, so a
block of size L holds round(L / spacing) particles per axis and its particles fill its
volume exactly. A random block has the same number of particles (or an exact ``count``)
placed by dart throwing from a seeded generator, no two closer than ``RANDOM_MIN_DISTANCE``
spacings. Wall surfaces are sampled as planar grids at the spacing; meshes (cups, machines,
user models) by dart throwing on their triangles (``surface_samples``, ``collider_samples``:
Akinci et al. 2012 boundary particles behind the surface).
All lengths in metres; points are float64 arrays of shape (n, 3).
"""

from __future__ import annotations

import math

import numpy as np

from .kernels import (
    CELL_BITS,
    accept_darts_hashed,
    mesh_closest,
    ray_first_hit,
    rehash_cells,
)
from .sdf import signed_volume, triangle_buckets, triangles

RANDOM_MIN_DISTANCE = 0.75
"""Smallest distance between two randomly placed particles, in particle spacings."""


class SamplingError(ValueError):
    """A block cannot be filled as asked (e.g. more particles than its lattice holds)."""


def _axis_centres(length: float, spacing: float) -> np.ndarray:
    n = max(1, round(length / spacing))
    return (np.arange(n) - (n - 1) / 2.0) * spacing


def box_lattice(center, size, spacing: float) -> np.ndarray:
    """Lattice points filling a box of full extents size [m] centred at center [m]."""
    axes = [_axis_centres(size[a], spacing) + center[a] for a in range(3)]
    # y-major order (bottom layer first) so a partial fill by count fills from the bottom.
    gy, gz, gx = np.meshgrid(axes[1], axes[2], axes[0], indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])


def cylinder_lattice(center, radius: float, height: float, spacing: float) -> np.ndarray:
    """Lattice points inside a cylinder (axis along y) of radius and height [m] at center."""
    n = max(1, round(2.0 * radius / spacing))
    pts = box_lattice(center, (n * spacing, height, n * spacing), spacing)
    rx = pts[:, 0] - center[0]
    rz = pts[:, 2] - center[2]
    inside = rx * rx + rz * rz <= radius * radius + 1e-12 * radius * radius
    if not inside.any():  # a cylinder thinner than one spacing still holds its axis
        return box_lattice(center, (spacing, height, spacing), spacing)
    return pts[inside]


def block_volume(shape: str, size=None, radius=None, height=None) -> float:
    """Volume [m^3] of a box (full extents size) or a cylinder."""
    if shape == "box":
        return float(size[0] * size[1] * size[2])
    return float(math.pi * radius * radius * height)


def random_in_block(
    shape: str, center, spacing: float, count: int, rng: np.random.Generator, *,
    size=None, radius=None, height=None,
) -> np.ndarray:  # fmt: skip
    """count points uniformly at random in the block, RANDOM_MIN_DISTANCE spacings apart."""
    center = np.asarray(center, dtype=np.float64)
    if shape == "box":
        half = np.asarray(size, dtype=np.float64) / 2.0
    else:
        half = np.array([radius, height / 2.0, radius])
    # Draw within the block shrunk by a quarter spacing, so a block that touches a wall does
    # not put particle centres on the wall.
    margin = np.minimum(0.25 * spacing, 0.5 * half)
    lo = center - half + margin
    span = 2.0 * (half - margin)
    darts = _Darts(lo, RANDOM_MIN_DISTANCE * spacing, count)
    accepted = 0
    for _attempt in range(50):
        need = count - accepted
        cand = lo + rng.random((max(4 * need, 64), 3)) * span
        if shape == "cylinder":
            rx = cand[:, 0] - center[0]
            rz = cand[:, 2] - center[2]
            cand = cand[rx * rx + rz * rz <= (radius - margin[0]) ** 2]
        if len(cand):
            darts.throw(cand)
        # Darts are accepted in order, so the first count accepted are the block's points.
        accepted = min(int(darts.counts[1]), count)
        if accepted == count:
            return darts.samples[:count].copy()
    raise SamplingError(
        f"could only place {accepted} of {count} particles {RANDOM_MIN_DISTANCE:g} spacings "
        "apart in the block; use a larger block or a smaller count"
    )


def rectangle_grid(origin, u, v, spacing: float) -> np.ndarray:
    """Points on the rectangle origin + a u + b v (a, b in [0, 1]) at about spacing [m].

    The grid includes the rectangle's edges, so neighbouring rectangles of a box share their
    edge points (the caller removes duplicates).
    """
    origin = np.asarray(origin, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    nu = max(1, math.ceil(np.linalg.norm(u) / spacing - 1e-9))
    nv = max(1, math.ceil(np.linalg.norm(v) / spacing - 1e-9))
    a, b = np.meshgrid(np.linspace(0.0, 1.0, nu + 1), np.linspace(0.0, 1.0, nv + 1), indexing="ij")
    return origin + a.reshape(-1, 1) * u + b.reshape(-1, 1) * v


def unique_points(points: np.ndarray, tolerance: float) -> np.ndarray:
    """points without near-duplicates (closer than tolerance on a grid), first occurrence kept."""
    keys = np.round(points / tolerance).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return points[np.sort(first)]


# -- triangle meshes (cups, machines, user models) ------------------------------------------
# Boundary samples of Akinci et al. (2012) on arbitrary meshes: one layer at about the
# spacing, placed ``offset`` behind the surface the liquid touches (see
# coffeesim.sph.boundary_akinci2012.wall_offset).

SURFACE_MIN_DISTANCE = 0.76
"""Smallest distance between two surface samples, in spacings. With SURFACE_CANDIDATES
candidates per sample, dart throwing stops short of saturation (random sequential adsorption
would leave 1.44 min_distance^2 of surface per sample) at about one sample per spacing^2
(measured 1.00 on a sphere; 1.11 at 0.8, 1.22 at 0.84)."""

SURFACE_CANDIDATES = 12
"""Random candidate points per expected sample."""

THIN_WALL_FRACTION = 0.45
"""Deepest a closed wall's samples go, in local wall thicknesses, so the layers of the two
faces of a thin wall do not cross."""


def _face_normals(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    doubled = np.linalg.norm(n, axis=1)
    return n / np.where(doubled > 0.0, doubled, 1.0)[:, None], 0.5 * doubled


CANDIDATE_CHUNK = 1 << 20
"""Candidates drawn and thrown at a time (bounds the memory for a big model)."""


class _Darts:
    """Dart throwing over successive chunks of candidates (kernels.accept_darts_hashed)."""

    def __init__(self, lo: np.ndarray, min_distance: float, expected: int):
        self.lo = lo - min_distance  # every cell index >= 1, so its neighbours are >= 0
        self.r = min_distance
        self.keys = np.full(1024, -1, dtype=np.int64)
        self.slots = np.full((1024, 8), -1, dtype=np.int32)
        self.samples = np.empty((max(expected, 16), 3))
        self.counts = np.zeros(2, dtype=np.int64)

    def throw(self, points: np.ndarray) -> np.ndarray:
        cells, accepted = self.counts
        if np.floor((points.max(0) - self.lo) / self.r).max() >= (1 << CELL_BITS) - 1:
            raise SamplingError("the mesh is too large for its spacing; sample it in bounds")
        cap = len(self.keys)
        while cap < 2 * (cells + len(points)):
            cap *= 2
        if cap > len(self.keys):
            keys = np.full(cap, -1, dtype=np.int64)
            slots = np.full((cap, 8), -1, dtype=np.int32)
            rehash_cells(self.keys, self.slots, keys, slots)
            self.keys, self.slots = keys, slots
        if len(self.samples) < accepted + len(points):
            grown = np.empty((max(2 * len(self.samples), accepted + len(points)), 3))
            grown[:accepted] = self.samples[:accepted]
            self.samples = grown
        mask = np.empty(len(points), dtype=np.bool_)
        accept_darts_hashed(
            np.ascontiguousarray(points), self.r, self.lo, self.keys, self.slots, self.samples,
            self.counts, mask,
        )  # fmt: skip
        return mask


def _in_bounds(tri: np.ndarray, bounds) -> np.ndarray:
    lo, hi = bounds
    return np.all((tri.max(axis=1) >= lo) & (tri.min(axis=1) <= hi), axis=1)


def surface_samples(vertices, faces, spacing: float, seed: int = 0, bounds=None):
    """Points (k, 3) [m] spread evenly over a triangle mesh at about spacing [m], and the unit
    normals (k, 3) of their triangles (outward for a consistently wound closed mesh).

    Poisson-disc-like: candidates drawn uniformly by area from a seeded generator, then dart
    throwing keeps those SURFACE_MIN_DISTANCE spacings apart (in 3-D, so samples also keep
    their distance across edges), about one per spacing^2 of surface. Deterministic for a seed.
    bounds: optional (lo, hi) box [m]: only the surface inside it (a machine's reachable part).
    """
    tri = triangles(vertices, faces)
    if bounds is not None:
        bounds = tuple(np.asarray(b, dtype=np.float64).reshape(3) for b in bounds)
        tri = tri[_in_bounds(tri, bounds)]
    if len(tri) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    normals, area = _face_normals(tri)
    cdf = np.cumsum(area)
    expected = cdf[-1] / spacing**2
    count = math.ceil(SURFACE_CANDIDATES * expected) + 16
    rng = np.random.default_rng(seed)
    darts = _Darts(tri.min(axis=(0, 1)), SURFACE_MIN_DISTANCE * spacing, math.ceil(1.2 * expected))
    faces_kept = []
    for start in range(0, count, CANDIDATE_CHUNK):
        m = min(CANDIDATE_CHUNK, count - start)
        face = np.minimum(np.searchsorted(cdf, rng.random(m) * cdf[-1], side="right"), len(tri) - 1)
        r = rng.random((m, 2))
        r1 = np.sqrt(r[:, :1])
        points = (1.0 - r1) * tri[face, 0] + r1 * (1.0 - r[:, 1:]) * tri[face, 1]
        points += r1 * r[:, 1:] * tri[face, 2]
        if bounds is not None:
            inside = np.all((points >= bounds[0]) & (points <= bounds[1]), axis=1)
            points, face = points[inside], face[inside]
        if len(points):
            faces_kept.append(face[darts.throw(points)])
    face = np.concatenate(faces_kept) if faces_kept else np.zeros(0, dtype=np.int64)
    return darts.samples[: darts.counts[1]].copy(), normals[face]


def collider_samples(
    vertices, faces, spacing: float, offset: float, closed: bool,
    shell_thickness: float = 0.0, seed: int = 0, bounds=None,
) -> np.ndarray:  # fmt: skip
    """Boundary-particle positions (k, 3) [m] of a mesh wall (Akinci et al. 2012).

    closed (a watertight solid, wound either way): surface samples moved offset [m] into the
    solid, each at most THIN_WALL_FRACTION of the local wall thickness (a ray along the inward
    normal) so the two faces' layers of a thin wall stay apart; where the step along the
    normal lands closer than that to another face (near a convex edge), the sample is moved
    on to the inner offset surface. Open (a zero-thickness shell of shell_thickness [m]): the
    samples on both sides, at +-(shell_thickness / 2 + offset) along the normal.
    bounds: optional (lo, hi) box [m]: only the surface samples inside it.
    """
    points, normals = surface_samples(vertices, faces, spacing, seed, bounds)
    if not closed:
        d = 0.5 * shell_thickness + offset
        return np.concatenate([points + d * normals, points - d * normals])
    if len(points) == 0 or offset <= 0.0:
        return points
    tri = triangles(vertices, faces)
    if signed_volume(tri) < 0.0:
        normals = -normals
    reach = 1.02 * offset / THIN_WALL_FRACTION
    lo = points.min(0) - reach
    bdims = np.floor((points.max(0) + reach - lo) / reach).astype(np.int64) + 1
    c0 = lo + 0.5 * reach
    offsets, items = triangle_buckets(tri, c0, reach, bdims, reach * (1.0 + 0.5 * math.sqrt(3.0)))
    args = (tri, c0, reach, bdims, offsets, items)
    thickness = np.empty(len(points))
    inward = np.ascontiguousarray(-normals)
    ray_first_hit(points, inward, reach, 1e-6 * offset, *args, thickness)
    depth = np.minimum(offset, THIN_WALL_FRACTION * thickness)
    x = points - depth[:, None] * normals
    dist = np.empty(len(x))
    closest = np.empty_like(x)
    for _ in range(3):
        mesh_closest(x, *args, reach, dist, closest)
        short = np.flatnonzero((dist < 0.99 * depth) & (dist > 0.0))
        if len(short) == 0:
            break
        moved = closest[short] + (x[short] - closest[short]) * (depth[short] / dist[short])[:, None]
        d_new = np.empty(len(short))
        mesh_closest(moved, *args, reach, d_new, np.empty_like(moved))
        # Only moves that get deeper: where no point lies depth inside (the rim of a wall
        # thinner than 2 depth), a sample stays between the two faces.
        better = d_new > dist[short]
        if not better.any():
            break
        x[short[better]] = moved[better]
    return x


def cavity_lattice(mesh, spacing: float) -> np.ndarray:
    """Cubic-lattice points (k, 3) [m] at spacing in the space a container holds liquid in
    (``coffeesim.geometry.meshes.container_cavity``), sorted bottom layer first, so the first
    n of them are n particles of liquid at rest filling it from the bottom.

    The lattice is centred on the container's vertical axis (its bounding box centre)."""
    from .meshes import container_cavity

    held, first, cell = container_cavity(mesh, spacing / 2.0)
    if not held.any():
        return np.zeros((0, 3))
    idx = np.argwhere(held)
    lo = first + idx.min(axis=0) * cell - 0.5 * cell
    hi = first + idx.max(axis=0) * cell + 0.5 * cell
    centre = 0.5 * (mesh.bounds[0] + mesh.bounds[1])
    axes = []
    for a in range(3):
        if a == 1:
            axes.append(np.arange(lo[1] + 0.5 * spacing, hi[1], spacing))
        else:
            k0 = math.floor((lo[a] - centre[a]) / spacing)
            k1 = math.ceil((hi[a] - centre[a]) / spacing)
            axes.append(centre[a] + np.arange(k0, k1 + 1) * spacing)
    gx, gy, gz = np.meshgrid(*axes, indexing="ij")
    pts = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)
    ijk = np.floor((pts - (first - 0.5 * cell)) / cell).astype(np.int64)
    ok = np.all((ijk >= 0) & (ijk < np.array(held.shape)), axis=1)
    pts, ijk = pts[ok], ijk[ok]
    pts = pts[held[ijk[:, 0], ijk[:, 1], ijk[:, 2]]]
    order = np.lexsort((pts[:, 2], pts[:, 0], pts[:, 1]))
    return np.ascontiguousarray(pts[order])
