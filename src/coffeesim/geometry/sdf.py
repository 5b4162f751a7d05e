"""Signed-distance grids of triangle meshes, built once at set-up, for the wall safety net.

A ``SignedDistanceGrid`` holds the signed distance [m] to a mesh's solid at the nodes of a
regular grid, negative inside, and answers trilinear look-ups (distance, gradient, inside)
for millions of particles per step; per-step mesh queries would be far too slow.

Construction (compiled loops in ``geometry/kernels.py``):

- Triangles are binned into blocks of 4^3 nodes, each block listing the triangles within
  the band of its nodes (a counting sort into a CSR list). Every node of a block then finds
  its nearest triangle among them with the exact point-triangle distance (Ericson 2004,
  Real-Time Collision Detection, 5.1.5), so values are exact within the band.
- Closed meshes: the sign is that of (p - q) . N, q the closest point and N the angle-weighted
  pseudo-normal of the feature (face, edge or vertex) q lies on (Bærentzen & Aanæs 2005,
  "Signed distance computation using the angle weighted pseudonormal", IEEE TVCG 11(3)),
  which is exact for a watertight, consistently wound mesh. Nodes beyond the band are
  +-band: each connected region of them takes the sign of the band nodes around it (the
  cavity of a cup is outside, the inside of a thick part inside), or where it touches none,
  the generalised winding number's (Jacobson et al. 2013).
- Open meshes (zero-thickness shells): the solid is the shell of ``shell_thickness`` around
  the surface, values = unsigned distance - shell_thickness / 2.

Outside the grid's box every look-up returns +band (far outside every solid): the grid must
cover wherever liquid can go near the mesh (``bounds``).
"""

from __future__ import annotations

import math

import numpy as np

from . import kernels

MAX_NODES = 30_000_000
"""Largest grid built (120 MB of float32 values, about twice that while building)."""

BLOCK_NODES = 4
"""Nodes per block edge of the triangle buckets: large enough that a block's sorted triangle
list is reused by 64 nodes, small enough that few triangles pass the block's distance test."""


def triangles(vertices, faces) -> np.ndarray:
    """The mesh as tri (nt, 3, 3) float64 [m], degenerate (zero-area) triangles left out."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    return np.ascontiguousarray(v[f[_proper(v, f)]])


def _proper(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    if len(f) == 0:
        return np.zeros(0, dtype=bool)
    tri = v[f]
    doubled = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    scale = float(np.ptp(v, axis=0).max()) if len(v) else 0.0
    return doubled > 1e-14 * scale * scale


def signed_volume(tri: np.ndarray) -> float:
    """Volume [m^3] enclosed by a closed mesh, negative if it is wound inside out."""
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0)


def triangle_buckets(tri: np.ndarray, c0, bsize: float, bdims, reach: float):
    """CSR lists (block_offsets, triangle ids) of the triangles within reach [m] of the centre
    c0 + b * bsize of each block b of a bdims grid of blocks (flat C order)."""
    c0 = np.asarray(c0, dtype=np.float64)
    bdims = np.asarray(bdims, dtype=np.int64)
    nblocks = int(np.prod(bdims))
    counts = np.zeros(len(tri), dtype=np.int64)
    kernels.triangle_block_counts(tri, c0, bsize, bdims, reach, counts)
    offsets = np.zeros(len(tri) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    blocks = np.empty(offsets[-1], dtype=np.int64)
    kernels.triangle_block_fill(tri, c0, bsize, bdims, reach, offsets, blocks)
    return kernels.group_by_block(offsets, blocks, nblocks)


def _feature_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Pseudo-normals (nt, 7, 3) in closest_on_triangle's feature order: the face normal, the
    angle-weighted vertex normals of corners a, b, c and the edge normals (sum of the two
    faces' normals) of ab, bc, ca."""
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    out = np.empty((len(f), 7, 3))
    out[:, 0] = n
    vertex = np.zeros((len(v), 3))
    for c in range(3):
        u = tri[:, (c + 1) % 3] - tri[:, c]
        w = tri[:, (c + 2) % 3] - tri[:, c]
        angle = np.arctan2(np.linalg.norm(np.cross(u, w), axis=1), np.einsum("ij,ij->i", u, w))
        np.add.at(vertex, f[:, c], angle[:, None] * n)
    for c in range(3):
        out[:, 1 + c] = vertex[f[:, c]]
    pairs = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    _, edge_id = np.unique(np.sort(pairs, axis=1), axis=0, return_inverse=True)
    edge_id = edge_id.reshape(-1)
    edge = np.zeros((int(edge_id.max()) + 1, 3))
    np.add.at(edge, edge_id, np.concatenate([n, n, n]))
    for c in range(3):
        out[:, 4 + c] = edge[edge_id[c * len(f) : (c + 1) * len(f)]]
    return np.ascontiguousarray(out)


def _weld(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge coincident vertices, so edges and corners see all their faces (a mesh from STL
    repeats every vertex per triangle)."""
    scale = float(np.ptp(v, axis=0).max()) if len(v) else 1.0
    keys = np.round(v / (1e-9 * max(scale, 1e-30))).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return v[first], inverse.reshape(-1)[f]


class SignedDistanceGrid:
    """Signed distance [m] to a solid at the nodes origin + (i, j, k) * cell.

    Attributes: ``origin`` (3,) [m] the corner node, ``cell`` [m], ``values`` (nx, ny, nz)
    float32, negative inside the solid, and ``band`` [m]: values are exact within band of the
    surface and +-band (with the right sign) beyond. Look-ups are trilinear; outside the
    grid's box they return +band.
    """

    def __init__(self, origin, cell: float, values: np.ndarray, band: float):
        self.origin = np.asarray(origin, dtype=np.float64).reshape(3).copy()
        self.cell = float(cell)
        self.values = np.ascontiguousarray(values, dtype=np.float32)
        self.band = float(band)
        if self.values.ndim != 3 or min(self.values.shape) < 2:
            raise ValueError("a signed-distance grid needs at least 2 nodes per axis")

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.values.shape

    @property
    def upper(self) -> np.ndarray:
        """The corner node opposite origin [m]."""
        return self.origin + (np.array(self.values.shape) - 1) * self.cell

    @classmethod
    def from_mesh(
        cls, vertices, faces, cell: float, band: float, closed: bool,
        shell_thickness: float = 0.0, bounds=None,
    ) -> SignedDistanceGrid:  # fmt: skip
        """The grid of a triangle mesh [m] at node spacing cell [m], exact within band [m].

        closed: the mesh is a watertight solid (wound either way: an inside-out mesh is
        turned; coincident vertices are merged, as STL repeats them per triangle). Open
        (closed False): the solid is the shell of shell_thickness [m] around the surface; make
        it at least a cell or two thick, or it may fall between the nodes.
        band >= cell. bounds: optional (lo, hi) box [m] the grid covers (only where liquid can
        go); by default the mesh's bounding box grown by band + 2 cells. Raises ValueError
        when the grid would have more than MAX_NODES nodes.
        """
        if not cell > 0.0 or not band >= cell:
            # A band of at least a cell separates the far inside from the far outside: two
            # neighbouring nodes on either side of the surface cannot both be beyond it.
            raise ValueError(f"need cell > 0 and band >= cell (cell {cell}, band {band})")
        if not closed and not shell_thickness > 0.0:
            raise ValueError("an open mesh needs a positive shell_thickness")
        v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
        f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        if len(f) == 0:
            raise ValueError("the mesh has no faces")
        v, f = _weld(v, f)
        f = f[_proper(v, f)]
        tri = np.ascontiguousarray(v[f])
        if closed and signed_volume(tri) < 0.0:
            f = f[:, [0, 2, 1]]
            tri = np.ascontiguousarray(v[f])
        shell_half = 0.0 if closed else 0.5 * shell_thickness
        radius = band + shell_half  # the unsigned distance is needed that far
        if bounds is None:
            pad = radius + 2.0 * cell
            lo, hi = v[np.unique(f)].min(0) - pad, v[np.unique(f)].max(0) + pad
        else:
            lo, hi = (np.asarray(b, dtype=np.float64).reshape(3) for b in bounds)
            if np.any(hi <= lo):
                raise ValueError(f"empty bounds {lo} .. {hi}")
        dims = np.maximum(np.ceil((hi - lo) / cell - 1e-9).astype(np.int64) + 1, 2)
        nodes = int(np.prod(dims))
        if nodes > MAX_NODES:
            coarser = cell * (nodes / MAX_NODES) ** (1.0 / 3.0)
            raise ValueError(
                f"a signed-distance grid of {dims[0]} x {dims[1]} x {dims[2]} = {nodes:,} nodes "
                f"(cell {cell * 1e3:g} mm over {np.round((hi - lo) * 1e3, 1)} mm) exceeds "
                f"{MAX_NODES:,}: use a cell of at least {coarser * 1e3:.2g} mm or smaller bounds"
            )
        nx, ny, nz = (int(d) for d in dims)
        values = np.full(nodes, band, dtype=np.float32)
        state = np.zeros(nodes, dtype=np.int8)
        bdims = -(-dims // BLOCK_NODES)
        c0 = lo + 0.5 * (BLOCK_NODES - 1) * cell
        block_radius = 0.5 * math.sqrt(3.0) * (BLOCK_NODES - 1) * cell
        offsets, items = triangle_buckets(
            tri, c0, BLOCK_NODES * cell, bdims, radius + block_radius * (1 + 1e-9)
        )
        normals = _feature_normals(v, f) if closed else np.zeros((len(f), 7, 3))
        kernels.sdf_nodes(
            tri, normals, lo, cell, nx, ny, nz, BLOCK_NODES, offsets, items, radius,
            closed, shell_half, band, values, state,
        )  # fmt: skip
        if closed:
            queue = np.empty(int(np.count_nonzero(state == 0)), dtype=np.int32)
            kernels.sdf_far_signs(tri, values, state, nx, ny, nz, lo, cell, band, queue)
        return cls(lo, cell, values.reshape(nx, ny, nz), band)

    # -- look-ups -----------------------------------------------------------------------------
    def _points(self, points) -> np.ndarray:
        return np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))

    def distance(self, points) -> np.ndarray:
        """Trilinear signed distance (n,) [m] at points (n, 3); +band outside the grid."""
        p = self._points(points)
        out = np.empty(len(p))
        kernels.sdf_distance(self.values, self.origin, self.cell, self.band, p, out)
        return out

    def sample(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Distance (n,) [m] and unit gradient (n, 3) (the analytic derivative of the trilinear
        interpolant, pointing out of the solid; zero where it vanishes, beyond the band)."""
        p = self._points(points)
        d = np.empty(len(p))
        g = np.empty((len(p), 3))
        kernels.sdf_sample(self.values, self.origin, self.cell, self.band, p, d, g)
        return d, g

    def inside(self, points) -> np.ndarray:
        """Whether each point lies inside the solid (distance < 0), bool (n,)."""
        return self.distance(points) < 0.0
