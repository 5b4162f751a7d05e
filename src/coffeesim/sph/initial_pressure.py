"""The pressure of a liquid at the instant it starts: a pressure Poisson solve on a grid.

A liquid set down at rest is held up by its pressure from the first instant, p = rho0 g depth
where walls enclose it, less near open faces (a dam break's column at the moment its gate is
gone). An iterative SPH pressure solve started from no pressure cannot find that in one step:
its Jacobi sweeps carry the floor's push up the column one neighbourhood per iteration, so a
column 60 particles deep hits the iteration cap for several steps, sags into its walls and then
bounces off them. DFSPH (``dfsph.py``) starts from this solution instead.

For an incompressible liquid at rest (or starting to move, whose velocity terms vanish at
t = 0) the momentum equation gives grad p = rho (g - a) with div a = 0, hence the Poisson
problem div((1/rho) grad p) = div g = 0 in the liquid, with p = 0 on its free surface and
(1/rho) dp/dn = g . n on the walls (n the outward normal of the liquid; a floor below gives
dp/dn = rho |g|: the pressure grows downwards). This is the standard incompressible
initial-pressure problem (e.g. the "impulsive" dam-break pressure of Stansby, Chegini &
Barnes 1998, J. Fluid Mech. 374; Chorin's 1968 projection at t = 0).

Discretised on cells of one particle spacing, aligned with the lattice of the liquid (one
particle per cell for a spawned block): a liquid cell holds at least one particle (an empty
cell with liquid on four of its six faces, a hole in a randomly sampled block, counts as
liquid too), a wall cell holds a wall particle and no liquid or, below or beside the liquid,
has one close by (``_ahead``: a wall's particles sit behind its surface, and at a curved
wall the lattice keeps up to a spacing off it), every other cell is air. Only
occupied cells are stored (sorted cell keys), so memory follows the liquid, not its bounding
box. Between two liquid cells the flux is (p_b - p_a) / (rho_ab c), 1/rho_ab the mean of the
cells' 1/rho; an air neighbour is p = 0 on the shared face (a ghost cell at -p); a wall
neighbour's face carries the flux g . n (the right-hand side). The matrix is symmetric and positive
definite as soon as the liquid has a free surface; it is solved by conjugate gradients with a
diagonal preconditioner (scipy). Each particle gets its cell's pressure, moved along the
hydrostatic gradient rho g to the particle, and never below zero. Liquid with no wall under
it (a drop in the air) has p = 0 everywhere, as it should.

Units: SI (m, kg/m^3, m/s^2, Pa).
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import cg
from scipy.spatial import cKDTree

_NEIGHBOURS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.int64
)


WALL_NEAR = 0.95
"""An empty cell below or beside the liquid counts as wall when a wall particle lies within
this many cells of its centre, ..."""

WALL_REACH = 1.6
"""... or within this many cells in the direction away from the liquid, inside the cone
whose cosine is WALL_CONE (60 degrees; ``_ahead``)."""

WALL_CONE = 0.5


def _ahead(tree, walls: np.ndarray, centres: np.ndarray, d: np.ndarray, c: float) -> np.ndarray:
    """Which cell centres q [m] (k, 3) have one of the wall particles b (walls, indexed by
    tree, a cKDTree) within WALL_NEAR c, or within WALL_REACH c ahead along the unit axis
    d: (b - q) . d >= WALL_CONE |b - q|. So a floor counts for the cell above it but not for
    the cells beside the liquid at the floor's edge, where it lies a cell or more to the side.
    Measured in a mug at 3 mm: the wall particles nearest the empty cells next to the liquid
    lie 0.3-1.5 cells away, often well to the side; the floor under the empty cells beside a
    block's bottom layer lies 1.1 cells to the side and must not count. The 16 nearest are
    searched: at a corner the nearest few can all lie to the side."""
    reach = WALL_REACH * c
    _, idx = tree.query(centres, k=16, distance_upper_bound=reach)
    hit = np.zeros(len(centres), dtype=bool)
    for j in range(idx.shape[1]):
        found = idx[:, j] < len(walls)
        rel = walls[np.where(found, idx[:, j], 0)] - centres
        dist = np.linalg.norm(rel, axis=1)
        hit |= found & ((dist <= WALL_NEAR * c) | (rel @ d >= WALL_CONE * dist))
    return hit


def _lookup(sorted_keys: np.ndarray, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(where, found): each key's index in sorted_keys, and whether it is there at all."""
    if len(sorted_keys) == 0:
        return np.zeros(len(keys), dtype=np.int64), np.zeros(len(keys), dtype=bool)
    at = np.minimum(np.searchsorted(sorted_keys, keys), len(sorted_keys) - 1)
    return at, sorted_keys[at] == keys


def initial_pressure(
    x: np.ndarray, rest_density: np.ndarray, walls: np.ndarray, spacing: float,
    gravity: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Pressure [Pa] (n,) of the liquid x [m] (n, 3) at the instant it starts.

    rest_density [kg/m^3] (n,) each particle's, walls [m] (k, 3) the wall particles' positions,
    spacing [m] the particle spacing (the cell size), gravity [m/s^2] (3,).
    """
    n = len(x)
    p = np.zeros(n)
    g = np.asarray(gravity, dtype=np.float64)
    if n == 0 or not np.any(g):
        return p
    c = float(spacing)
    # Cells on the liquid's lattice, numbered by a key over a box two cells wider than the
    # liquid on every side (int64: no box is too large for it).
    origin = x.min(axis=0) - 2.5 * c
    dims = np.floor((x.max(axis=0) - origin) / c).astype(np.int64) + 3

    def key(cells):
        return (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]

    cell = np.floor((x - origin) / c).astype(np.int64)
    liquid = np.unique(key(cell))
    steps = np.array([(dims[1] * dims[2]) * d[0] + dims[2] * d[1] + d[2] for d in _NEIGHBOURS])
    # Holes: empty cells with liquid on four or more faces.
    around, count = np.unique((liquid[:, None] + steps[None, :]).ravel(), return_counts=True)
    holes = around[(count >= 4) & ~np.isin(around, liquid, assume_unique=True)]
    liquid = np.union1d(liquid, holes)
    owner = np.searchsorted(liquid, key(cell))
    m = len(liquid)
    wb = np.floor((walls - origin) / c).astype(np.int64)
    in_box = np.all((wb >= 0) & (wb < dims), axis=1)
    wall = np.setdiff1d(key(wb[in_box]), liquid)
    inside = walls[in_box]
    tree = cKDTree(inside) if len(inside) else None

    # 1/rho per liquid cell: the mean over its particles (holes get the liquid's mean).
    held = np.bincount(owner, minlength=m)
    inv_rho = np.full(m, 1.0 / float(np.mean(rest_density)))
    has = held > 0
    inv_rho[has] = np.bincount(owner, weights=1.0 / rest_density, minlength=m)[has] / held[has]

    diag = np.zeros(m)
    rhs = np.zeros(m)
    rows, cols, vals = [], [], []
    free_faces = 0
    for d, step in zip(_NEIGHBOURS, steps, strict=True):
        nb = liquid + step
        at, is_liquid = _lookup(liquid, nb)
        is_wall = _lookup(wall, nb)[1] & ~is_liquid
        if float(g @ d) >= 0.0 and tree is not None:
            # A wall the liquid rests on or leans against may hold no particle in the empty
            # cell next to it: its particles sit behind its surface, and at a curved wall the
            # lattice keeps up to a spacing off it. Such a cell counts as wall when a wall
            # particle lies straight ahead of it along d (``_ahead``). Not above: a lid over
            # the surface must be touching.
            ask = np.flatnonzero(~is_liquid & ~is_wall)
            if len(ask):
                k = nb[ask]
                ijk = np.stack([k // (dims[1] * dims[2]), (k // dims[2]) % dims[1], k % dims[2]])
                is_wall[ask[_ahead(tree, inside, origin + (ijk.T + 0.5) * c, d, c)]] = True
        is_air = ~is_liquid & ~is_wall
        coeff = 0.5 * (inv_rho + inv_rho[at]) / c
        diag += np.where(is_liquid, coeff, 0.0) + np.where(is_air, 2.0 * inv_rho / c, 0.0)
        rows.append(np.flatnonzero(is_liquid).astype(np.int32))
        cols.append(at[is_liquid].astype(np.int32))
        vals.append(-coeff[is_liquid])
        # The wall's flux into the cell: (1/rho) dp/dn = g . n with n = d, outward.
        rhs += np.where(is_wall, float(g @ d), 0.0)
        free_faces += int(is_air.sum())
    if free_faces == 0:
        return p  # liquid filling a closed box: the pressure is not fixed; leave it to SPH
    rows.append(np.arange(m, dtype=np.int32))
    cols.append(np.arange(m, dtype=np.int32))
    vals.append(diag)
    a = sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m, m)
    )
    del rows, cols, vals
    solution, info = cg(a, rhs, rtol=1e-6, maxiter=10 * m, M=sparse.diags(1.0 / diag))
    if info != 0:
        return p  # not converged (it always has here): no better start than none
    centre = origin + (cell + 0.5) * c
    p = solution[owner] + rest_density * ((x - centre) @ g)
    return np.maximum(p, 0.0)
