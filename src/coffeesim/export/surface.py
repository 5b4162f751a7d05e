"""The liquid's surface as a triangle mesh, reconstructed from the particles of a frame.

Method (lengths in m; s is the scene's particle spacing: each particle stands for the volume
s³ and has the radius s/2):

1. Marching cubes (Lorensen & Cline 1987) over the SPH colour field of the particles, by
   splashsurf (pysplashsurf 0.14, F. Löschner;
   https://github.com/InteractiveComputerGraphics/splashsurf): c(x) = Σ_j (m/ρ_j) W(x - x_j)
   with the cubic spline W of support h and ρ_j the particles' own SPH densities, triangulated
   at c = ``iso_threshold``; then the marching-cubes cleanup of Moore & Warren ("Compact
   isocontours from sampled data", Graphics Gems III, 1992), which merges the slivers plain
   marching cubes leaves (28-33 % fewer triangles). m and the rest density cancel out of c.
2. The vertices and triangles are put in a canonical order (vertices sorted by coordinates):
   splashsurf builds its mesh with hash maps, so the same particles may come back in another
   order, and its own smoothing, which sums in that order, would differ in the last bits.
3. Components (connected pieces of the mesh) made by fewer than ``min_component_particles``
   particles are dropped: a lone particle stuck to a cup wall or left on the table comes out
   as a bubble of ~0.9 s³. A piece's particles are the nearest particles of its vertices;
   cavities (air inside the liquid, wound inwards) smaller than that many s³ are dropped too.
4. Smoothing: Taubin's λ|μ filter ("A signal processing approach to fair surface design",
   SIGGRAPH 1995), which damps the bumps of a few edges without shrinking the shape, with each
   vertex's step scaled by the weight of Löschner, Böttcher, Jeske & Bender ("Weighted
   Laplacian Smoothing for Surface Reconstruction of Particle-based Fluids", VMV 2023): the
   particles' distance-weighted neighbour counts Σ_j (1 - r²/h²), SPH-interpolated to the
   vertex (first-order corrected), over 13 (their value for h = 2 s; it scales with h³),
   through a smooth step. Flat liquid (weight 1) is smoothed; thin streams and drops (few
   neighbours, weight near 0) keep their shape. The paper's plain Laplacian steps (what
   splashsurf does) took 7 % of the volume of a settled cup in 25 iterations; Taubin's, +0.2 %.
5. The surface lies about a particle radius beyond the outermost particle centres, as the
   particles' volume does, so next to a wall it pokes into the cup's ceramic or glass (up to
   0.1 s at 1.5 mm, 0.4 s at 3 mm in a settled cup). Vertices inside a solid are moved onto
   its surface, plus ``solid_clearance``: for a closed solid (cup, machine, the table slab)
   those that trimesh's point-in-mesh test (embree) finds inside go to the exact closest point
   on the mesh (``coffeesim.geometry.kernels.mesh_closest`` over the triangles near them); for
   an open shell (a mesh that is not watertight; the simulation gives it one spacing of
   thickness) those within half that of it go to its face on their nearest particle's side;
   for the tank (the box the liquid is in) those in its walls are clamped into the box. Only
   the vertices in a solid's bounding box are tested.

Cost, measured on the 2-core machine: the built-in espresso scene's last frame (2,056
particles at 1.5 mm, its cup, machine and table as solids) 0.11 s for 14k triangles (0.06 s
without solids); 50,000 particles 0.6-0.9 s (the machine is shared) for 100-114k triangles,
+0.2 s with the glass they fill as a solid. splashsurf's reconstruction and cleanup are 70 %
of that, the smoothing weights 15 %.

Determinism: splashsurf's reconstruction on several threads changed the last bits of a few
hundred vertices from call to call for some frames (a settled cup: 9 of 9 repeats differed),
so it runs on one thread (on its subdomain grid, which is as fast on 2 cores); with step 2
and sequential later steps the same positions give an identical mesh (checked: 72 repeats
over 9 frames, in and across processes, with 1 or 2 threads).
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np
import pysplashsurf
import trimesh
from numba import njit
from scipy import sparse
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from coffeesim.geometry.kernels import mesh_closest
from coffeesim.geometry.meshes import is_closed
from coffeesim.geometry.sdf import triangle_buckets, triangles
from coffeesim.sph.neighbours import NeighbourGrid

if TYPE_CHECKING:
    from coffeesim.geometry.solids import SceneObject

__all__ = ["SurfaceSettings", "reconstruct_surface"]

REST_DENSITY = 1000.0
"""Rest density [kg/m³] handed to splashsurf: it scales the particle masses and densities
alike and cancels out of the colour field, so any positive value gives the same mesh."""

WEIGHT_NORMALIZATION = 13.0
"""Distance-weighted neighbour count at which the smoothing weight reaches 1, for a kernel
support of 2 spacings (Löschner et al. 2023; a full cubic lattice has 12.5 there)."""

TANK_WALL = 2.0
"""Thickness of the tank's walls [spacings] (the simulation's thinnest wall solid): a vertex
outside the tank's box but within this of it is in the wall; beyond, liquid that left the
tank is free."""

TAUBIN_LAMBDA = 0.5
TAUBIN_MU = -0.53
"""Taubin's (1995) pair of steps: pass band k = 1/λ + 1/μ = 0.11, so wiggles of a few
edges (the marching-cubes and particle bumps) are damped and the shape is not shrunk."""

SHELL_THICKNESS = 1.0
"""Thickness [spacings] the simulation gives an open (not watertight) mesh."""


@dataclass(frozen=True)
class SurfaceSettings:
    """How the surface is reconstructed; lengths in particle spacings s unless stated.

    smoothing_length: the SPH kernel's support radius h (the colour field sees particles
        within h). 2.0 is the simulation's own default h and splashsurf's recommended
        "smoothing length" of 2 radii (support 4 radii). A 4³ block encloses 83 %, 91 %, 96 %,
        103 % and 109 % of n·s³ with 1.5, 1.75, 2, 2.5 and 3 (a 10³ block 94 % to 104 %):
        shorter breaks thin liquid into beads, longer rounds it and adds volume.
    cube_size: marching-cubes cell edge. 0.375 (0.75 particle radii, in splashsurf's
        recommended 0.5-0.75). 0.25 gives 2.2x the triangles in 2x the time (50k particles:
        225k triangles in 1.4 s against 101k in 0.68 s) for no visible gain after smoothing;
        splashsurf warns that above 0.5 (1 radius) lone drops decay into rhomboids.
    iso_threshold: the colour-field level of the surface (0 to 1). 0.6 is splashsurf's
        recommendation; with h = 2 a block or ball of n particles encloses 0.96-1.01 n·s³.
    mesh_smoothing_iterations: λ|μ pairs of the weighted Taubin smoothing; 25, the number of
        Laplacian steps of Löschner et al. 2023. 0 turns smoothing off.
    min_component_particles: pieces of the surface made by fewer particles than this are
        dropped. 4: over the default run (every 4th frame) 81 %, 78 % and 83 % of the pieces
        made by 1, 2 and 3 particles sat on a wall, the drip tray or the table (a particle
        within 0.6 s of a solid), against 41 %, 7 % and 11 % of those made by 4, 5 and 6;
        so 4 removes 98 % of the pieces on solids (of up to 6 particles) and loses 20 drops
        in flight of 2-3 particles in 31 frames (4 particles make a drop 2 s across: 3 mm at
        the default 1.5 mm).
        0 or 1 keeps everything.
    solid_clearance: gap left between the surface and a solid it was moved out of, so the
        two do not share faces (a renderer would show them flickering through each other);
        0.01 s is 15 µm at 1.5 mm, invisible, and far above the rounding of coordinates.
    mesh_cleanup: Moore & Warren's marching-cubes cleanup: 28-33 % fewer triangles, no slivers,
        the same volume.
    """

    smoothing_length: float = 2.0
    cube_size: float = 0.375
    iso_threshold: float = 0.6
    mesh_smoothing_iterations: int = 25
    min_component_particles: int = 4
    solid_clearance: float = 0.01
    mesh_cleanup: bool = True

    def __post_init__(self) -> None:
        for name in ("smoothing_length", "cube_size"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"SurfaceSettings.{name} must be a positive number, got {value!r}")
        if not (0.0 < self.iso_threshold < 1.0):
            raise ValueError(
                "SurfaceSettings.iso_threshold must lie between 0 and 1, "
                f"got {self.iso_threshold!r}"
            )
        for name in ("mesh_smoothing_iterations", "min_component_particles"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"SurfaceSettings.{name} must be an integer >= 0, got {value!r}")
        if not (math.isfinite(self.solid_clearance) and self.solid_clearance >= 0.0):
            raise ValueError(
                f"SurfaceSettings.solid_clearance must be >= 0, got {self.solid_clearance!r}"
            )


def _empty_mesh() -> trimesh.Trimesh:
    return trimesh.Trimesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), process=False)


def _check_inputs(positions, spacing) -> tuple[np.ndarray, float]:
    try:
        x = np.asarray(positions, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"positions must be an (n, 3) array of numbers: {exc}") from None
    if x.size == 0:
        x = x.reshape(0, 3)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"positions must have shape (n, 3), got {x.shape}")
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"positions: {int(bad.sum())} of {len(x)} particles are not finite "
            f"(NaN or infinity), the first is row {first}"
        )
    try:
        s = float(spacing)
    except (TypeError, ValueError):
        raise ValueError(f"spacing must be a positive number of metres, got {spacing!r}") from None
    if not (math.isfinite(s) and s > 0.0):
        raise ValueError(f"spacing must be a positive number of metres, got {spacing!r}")
    return np.ascontiguousarray(x), s


def _canonical(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh with vertices sorted by (x, y, z), each face rotated to start at its smallest
    index (keeping its winding) and faces sorted: one order for the same geometry."""
    order = np.lexsort((vertices[:, 2], vertices[:, 1], vertices[:, 0]))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    f = rank[faces]
    first = np.argmin(f, axis=1)
    rows = np.arange(len(f))[:, None]
    f = f[rows, (first[:, None] + np.arange(3)) % 3]
    f = f[np.lexsort((f[:, 2], f[:, 1], f[:, 0]))]
    return np.ascontiguousarray(vertices[order]), np.ascontiguousarray(f)


def _adjacency(n_vertices: int, faces: np.ndarray) -> sparse.csr_matrix:
    """Vertex-vertex adjacency (symmetric, ones, sorted indices) of a triangle mesh."""
    # The half-edges (a, b) of the faces plus their reverses are every edge both ways, also
    # where an edge has one face or more than two; duplicates are summed, hence the ones.
    i = faces.ravel()
    j = faces[:, [1, 2, 0]].ravel()
    a = sparse.csr_matrix((np.ones(len(i)), (i, j)), shape=(n_vertices, n_vertices))
    a.sum_duplicates()
    a.data[:] = 1.0
    a = (a + a.T).tocsr()
    a.data[:] = 1.0
    a.sort_indices()
    return a


def _drop_small_components(vertices, faces, adjacency, x, s: float, min_particles: int):
    """The mesh without the components made by fewer than min_particles particles, and
    without cavities smaller than min_particles s³; (vertices, faces, adjacency)."""
    if min_particles <= 1:
        return vertices, faces, adjacency
    n_comp, label = connected_components(adjacency, directed=False)
    volume = _volumes(vertices, faces, label, n_comp)
    # A component of k particles encloses about 0.9k-1.2k s³ (measured, 1 to 27 particles),
    # so only those below 3 min_particles s³ need their particles counted.
    candidate = np.flatnonzero((volume > 0.0) & (volume < 3.0 * min_particles * s**3))
    drop = (volume <= 0.0) & (-volume < min_particles * s**3)
    if len(candidate):
        is_candidate = np.zeros(n_comp, dtype=bool)
        is_candidate[candidate] = True
        vi = np.flatnonzero(is_candidate[label])
        # Every particle of a small blob is the nearest particle of some vertex of its own
        # surface (the blob is only ~0.6 s thick around each), so counting the distinct
        # nearest particles of its vertices counts its particles.
        _, nearest = cKDTree(x).query(vertices[vi])
        pairs = np.unique(label[vi] * np.int64(len(x)) + nearest)
        counts = np.bincount(pairs // len(x), minlength=n_comp)
        drop[candidate] |= counts[candidate] < min_particles
    if not drop.any():
        return vertices, faces, adjacency
    used = ~drop[label]
    new_index = np.cumsum(used) - 1
    faces = new_index[faces[used[faces[:, 0]]]]
    return vertices[used], faces, adjacency[used][:, used]


def _volumes(vertices, faces, label, n_comp) -> np.ndarray:
    """Signed enclosed volume [m³] of each component (negative for a cavity)."""
    tri = vertices[faces]
    six = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2]))
    return np.bincount(label[faces[:, 0]], six, minlength=n_comp) / 6.0


# The compiled loops here, and the neighbour search, run on one thread: they take
# milliseconds, and numba's thread pool waking up next to splashsurf's threads or other jobs
# made them 2-10x slower and erratic on the 2-core machine (measured).


@njit(cache=True)
def _weighted_counts(x, offsets, indices, support, out):
    """Σ_j (1 - r_ij² / support²) over each particle's neighbours j != i (CSR lists)."""
    h2 = support * support
    for i in range(offsets.shape[0] - 1):
        acc = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j != i:
                r2 = (x[i, 0] - x[j, 0]) ** 2 + (x[i, 1] - x[j, 1]) ** 2 + (x[i, 2] - x[j, 2]) ** 2
                acc += 1.0 - min(r2 / h2, 1.0)
        out[i] = acc


def _smoothing_weights(
    vertices: np.ndarray, x: np.ndarray, densities: np.ndarray, s: float, support: float
) -> np.ndarray:
    """Löschner et al. 2023 weights (v,) in [0, 1]: the particles' distance-weighted
    neighbour counts, SPH-interpolated to the vertices, normalised, through a smooth step."""
    threads = numba.get_num_threads()
    numba.set_num_threads(1)  # see _weighted_counts (thread-local, restored below)
    try:
        grid = NeighbourGrid(support)
        grid.build(x)
        nl = grid.query(x)
    finally:
        numba.set_num_threads(threads)
    count = np.empty(len(x))
    _weighted_counts(x, nl.offsets, nl.indices, support, count)
    mass = (4.0 / 3.0) * math.pi * (0.5 * s) ** 3 * REST_DENSITY  # splashsurf's particle mass
    interpolator = pysplashsurf.SphInterpolator(x, densities, mass, support)
    at_vertex = np.asarray(
        interpolator.interpolate_quantity(count, vertices, first_order_correction=True),
        dtype=np.float64,
    ).reshape(-1)
    normalization = WEIGHT_NORMALIZATION * (support / (2.0 * s)) ** 3
    t = np.clip(at_vertex / normalization, 0.0, 1.0)
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0)


@njit(cache=True)
def _taubin(v, indptr, indices, weights, iterations, lam, mu):
    """Weighted Taubin smoothing of v (n, 3) in place: per iteration v += w λ L(v), then
    v += w μ L(v), with L(v)_i = mean of i's neighbours - v_i (Jacobi updates)."""
    n = v.shape[0]
    old = np.empty_like(v)
    for _ in range(iterations):
        for factor in (lam, mu):
            old[:] = v
            for i in range(n):
                start, stop = indptr[i], indptr[i + 1]
                if stop == start:
                    continue
                mx = 0.0
                my = 0.0
                mz = 0.0
                for k in range(start, stop):
                    j = indices[k]
                    mx += old[j, 0]
                    my += old[j, 1]
                    mz += old[j, 2]
                step = factor * weights[i] / (stop - start)
                v[i, 0] += step * mx - factor * weights[i] * old[i, 0]
                v[i, 1] += step * my - factor * weights[i] * old[i, 1]
                v[i, 2] += step * mz - factor * weights[i] * old[i, 2]


def _smooth(vertices, adjacency, weights: np.ndarray, iterations: int) -> np.ndarray:
    """The vertices after weighted Taubin smoothing (Taubin 1995, weights of Löschner et al.)."""
    v = np.ascontiguousarray(vertices, dtype=np.float64).copy()
    _taubin(
        v, adjacency.indptr.astype(np.int64), adjacency.indices.astype(np.int64),
        np.ascontiguousarray(weights, dtype=np.float64), iterations, TAUBIN_LAMBDA, TAUBIN_MU,
    )  # fmt: skip
    return v


# -- solids ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Solid:
    kind: str  # "closed", "shell" or "box"
    lo: np.ndarray  # bounding box of the mesh [m]
    hi: np.ndarray
    mesh: trimesh.Trimesh | None = None
    tri: np.ndarray | None = None  # (t, 3, 3) triangles [m]
    open_top: bool = False


_SOLIDS: OrderedDict[tuple, _Solid] = OrderedDict()
_SOLIDS_KEPT = 16


def _solid(obj) -> _Solid:
    """The solid of a scene object, cached by content: an export calls this for every frame
    with the same objects, and the point-in-mesh structure is worth keeping."""
    v = np.ascontiguousarray(obj.vertices, dtype=np.float64)
    f = np.ascontiguousarray(obj.faces, dtype=np.int64)
    digest = hashlib.blake2b(v.tobytes() + f.tobytes(), digest_size=16).hexdigest()
    key = (str(obj.name), digest)
    if key in _SOLIDS:
        _SOLIDS.move_to_end(key)
        return _SOLIDS[key]
    mesh = trimesh.Trimesh(v, f, process=False)
    lo, hi = (np.asarray(b, dtype=np.float64) for b in mesh.bounds)
    if str(obj.name) == "tank":
        solid = _Solid("box", lo, hi, open_top=not mesh.is_watertight)
    elif is_closed(mesh):
        solid = _Solid("closed", lo, hi, mesh, triangles(v, f))
    else:
        solid = _Solid("shell", lo, hi, mesh, triangles(v, f))
    _SOLIDS[key] = solid
    while len(_SOLIDS) > _SOLIDS_KEPT:
        _SOLIDS.popitem(last=False)
    return solid


def _closest(tri: np.ndarray, points: np.ndarray, reach: float):
    """Closest points (k, 3) on the triangles and distances (k,) [m] for points within reach
    of the mesh (distance inf beyond)."""
    lo = points.min(axis=0) - reach
    bdims = np.floor((points.max(axis=0) + reach - lo) / reach).astype(np.int64) + 1
    c0 = lo + 0.5 * reach
    offsets, items = triangle_buckets(tri, c0, reach, bdims, reach * (1.0 + 0.5 * math.sqrt(3.0)))
    dist = np.empty(len(points))
    closest = np.empty_like(points)
    mesh_closest(np.ascontiguousarray(points), tri, c0, reach, bdims, offsets, items, reach,
                 dist, closest)  # fmt: skip
    return closest, dist


def _in_box(v: np.ndarray, lo, hi) -> np.ndarray:
    return np.flatnonzero(np.all((v >= lo) & (v <= hi), axis=1))


def _push_out(v: np.ndarray, x: np.ndarray, solid: _Solid, s: float, reach: float, gap: float):
    """Move the vertices v (in place) that lie inside the solid onto its surface + gap."""
    if solid.kind == "box":
        wall = TANK_WALL * s
        outer_hi = solid.hi + wall
        if solid.open_top:
            outer_hi[1] = solid.hi[1]
        idx = _in_box(v, solid.lo - wall, outer_hi)
        if len(idx) == 0:
            return
        inner_hi = solid.hi - gap
        if solid.open_top:
            inner_hi[1] = np.inf
        v[idx] = np.clip(v[idx], solid.lo + gap, inner_hi)
        return
    half = 0.5 * SHELL_THICKNESS * s if solid.kind == "shell" else 0.0
    idx = _in_box(v, solid.lo - half, solid.hi + half)
    if len(idx) == 0:
        return
    if solid.kind == "closed":
        idx = idx[solid.mesh.contains(v[idx])]
        if len(idx) == 0:
            return
        q, d = _closest(solid.tri, v[idx], reach)
        far = ~np.isfinite(d)
        if far.any():  # deeper than the kernel reaches: only where particles are in the solid
            q[far], d[far], _ = trimesh.proximity.closest_point(solid.mesh, v[idx[far]])
        # From inside, the way to the closest surface point is the outward normal there.
        out = q - v[idx]
        length = np.linalg.norm(out, axis=1, keepdims=True)
        step = np.divide(out, length, out=np.zeros_like(out), where=length > 0.0)
        v[idx] = q + gap * step
        return
    q, d = _closest(solid.tri, v[idx], half + gap)
    hit = np.isfinite(d) & (d < half + gap)
    idx, q = idx[hit], q[hit]
    if len(idx) == 0:
        return
    # From the closest point on a zero-thickness shell the way to the vertex is the face's
    # normal (or the offset direction at an edge); the liquid's side is that of the vertex's
    # nearest particle, as the vertex itself may have crossed the middle of the shell.
    _, nearest = cKDTree(x).query(v[idx])
    to_particle = x[nearest] - q
    normal = v[idx] - q
    on_middle = np.linalg.norm(normal, axis=1) == 0.0
    normal[on_middle] = to_particle[on_middle]
    flip = np.einsum("ij,ij->i", normal, to_particle) < 0.0
    normal[flip] *= -1.0
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    ok = length[:, 0] > 0.0
    v[idx[ok]] = q[ok] + (half + gap) * normal[ok] / length[ok]


# -- the reconstruction ----------------------------------------------------------------------


def reconstruct_surface(
    positions: np.ndarray,
    spacing: float,
    settings: SurfaceSettings | None = None,
    solids: Sequence[SceneObject] = (),
) -> trimesh.Trimesh:
    """The liquid surface of one frame as a watertight, outward-wound triangle mesh [m].

    positions: particle positions [m], shape (n, 3) (float32 from the frame cache is fine).
    spacing: the scene's particle spacing s [m] (``[simulation] particle_spacing``); each
        particle stands for the volume s³.
    settings: how to reconstruct (``SurfaceSettings()`` by default: see its fields).
    solids: the scene's objects (``RunCache.objects()``: cup, machine, table, tank); the
        surface is kept out of them.

    Returns a ``trimesh.Trimesh`` with float64 vertices [m] and int64 faces, wound so that
    the normals point out of the liquid, possibly in several pieces (drops, streams); an
    empty mesh for no particles or when every piece is smaller than
    ``settings.min_component_particles``. The same input always gives the same mesh.
    Raises ValueError naming ``positions`` (wrong shape, NaN or infinity) or ``spacing``
    (not a positive number).
    """
    x, s = _check_inputs(positions, spacing)
    settings = SurfaceSettings() if settings is None else settings
    if not isinstance(settings, SurfaceSettings):
        raise ValueError(f"settings must be a SurfaceSettings, got {type(settings).__name__}")
    if len(x) == 0:
        return _empty_mesh()
    radius = 0.5 * s
    support = settings.smoothing_length * s
    # pysplashsurf 0.14 takes both lengths in particle radii (also in reconstruct_surface,
    # whose docstring says absolute units: its grid's cell_size shows otherwise), and its
    # "smoothing length" is half the support: support / 2 / radius = smoothing_length.
    result = pysplashsurf.reconstruct_surface(
        x,
        particle_radius=radius,
        rest_density=REST_DENSITY,
        smoothing_length=settings.smoothing_length,
        cube_size=settings.cube_size * s / radius,
        iso_surface_threshold=settings.iso_threshold,
        # Several threads change the last bits of some vertices from call to call (the
        # threads' sums meet in another order); one thread on the subdomain grid is repeatable
        # and, on 2 cores, as fast (measured: 0.62 s against 0.65 s for 50k particles).
        multi_threading=False,
        subdomain_grid=True,
    )
    mesh = result.mesh
    if settings.mesh_cleanup and len(mesh.triangles):
        pysplashsurf.marching_cubes_cleanup(mesh, result.grid)
    vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(mesh.triangles, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        return _empty_mesh()
    vertices, faces = _canonical(vertices, faces)

    adjacency = _adjacency(len(vertices), faces)
    vertices, faces, adjacency = _drop_small_components(
        vertices, faces, adjacency, x, s, settings.min_component_particles
    )
    if len(faces) == 0:
        return _empty_mesh()
    if settings.mesh_smoothing_iterations > 0:
        densities = np.asarray(result.particle_densities, dtype=np.float64).reshape(-1)
        weights = _smoothing_weights(vertices, x, densities, s, support)
        vertices = _smooth(vertices, adjacency, weights, settings.mesh_smoothing_iterations)
    if solids:
        gap = settings.solid_clearance * s
        for obj in solids:
            _push_out(vertices, x, _solid(obj), s, support, gap)
    return trimesh.Trimesh(vertices, faces, process=False)
