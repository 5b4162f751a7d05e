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
particle per cell for a spawned block): a liquid cell holds at least one particle (holes
smaller than a cell in a randomly sampled block are closed), a wall cell holds a wall particle
and no liquid, every other cell is air. Between two liquid cells the flux is (p_b - p_a) /
(rho_ab c), 1/rho_ab the mean of the cells' 1/rho; an air neighbour is p = 0 on the shared
face (a ghost cell at -p); a wall neighbour adds its g . n c to the right-hand side. The
matrix is symmetric and positive definite as soon as the liquid has a free surface; it is
solved by conjugate gradients with a diagonal preconditioner (scipy). Each particle gets its
cell's pressure, moved along the hydrostatic gradient rho g to the particle, and never below
zero. Liquid with no wall under it (a drop in the air) has p = 0 everywhere, as it should.

Units: SI (m, kg/m^3, m/s^2, Pa).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage, sparse
from scipy.sparse.linalg import cg

_NEIGHBOURS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.int64
)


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
    # Cell centres on the liquid's lattice, with two cells of margin for air and walls.
    origin = x.min(axis=0) - 2.5 * c
    shape = tuple(np.floor((x.max(axis=0) - origin) / c).astype(np.int64) + 3)
    cell = np.floor((x - origin) / c).astype(np.int64)
    liquid = np.zeros(shape, dtype=bool)
    liquid[tuple(cell.T)] = True
    liquid = ndimage.binary_closing(liquid, structure=np.ones((3, 3, 3), dtype=bool))
    wall = np.zeros(shape, dtype=bool)
    wb = np.floor((walls - origin) / c).astype(np.int64)
    inside = np.all((wb >= 0) & (wb < np.array(shape)), axis=1)
    wall[tuple(wb[inside].T)] = True
    wall &= ~liquid
    # 1/rho per liquid cell: the mean over its particles (cells closed over get the liquid's).
    inv_rho = np.full(shape, 1.0 / float(np.mean(rest_density)))
    count = np.zeros(shape)
    np.add.at(count, tuple(cell.T), 1.0)
    total = np.zeros(shape)
    np.add.at(total, tuple(cell.T), 1.0 / rest_density)
    held = count > 0
    inv_rho[held] = total[held] / count[held]

    cells = np.argwhere(liquid)  # the margin keeps every liquid cell's neighbours in range
    m = len(cells)
    index = np.full(shape, -1, dtype=np.int64)
    index[tuple(cells.T)] = np.arange(m)
    own = inv_rho[tuple(cells.T)]
    diag = np.zeros(m)
    rhs = np.zeros(m)
    rows, cols, vals = [], [], []
    free_faces = 0
    for d in _NEIGHBOURS:
        nb = tuple((cells + d).T)
        nb_index = index[nb]
        is_liquid = nb_index >= 0
        is_wall = wall[nb]
        is_air = ~is_liquid & ~is_wall
        coeff = 0.5 * (own + inv_rho[nb]) / c
        diag += np.where(is_liquid, coeff, 0.0) + np.where(is_air, 2.0 * own / c, 0.0)
        rows.append(np.flatnonzero(is_liquid))
        cols.append(nb_index[is_liquid])
        vals.append(-coeff[is_liquid])
        # The wall's flux into the cell: (1/rho) dp/dn = g . n with n = d, outward.
        rhs += np.where(is_wall, float(g @ d), 0.0)
        free_faces += int(is_air.sum())
    if free_faces == 0:
        return p  # liquid filling a closed box: the pressure is not fixed; leave it to SPH
    rows.append(np.arange(m))
    cols.append(np.arange(m))
    vals.append(diag)
    a = sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m, m)
    )
    solution, info = cg(a, rhs, rtol=1e-8, maxiter=20 * m, M=sparse.diags(1.0 / diag))
    if info != 0:
        return p  # not converged (it always has here): no better start than none
    cell_p = solution[index[tuple(cell.T)]]
    centre = origin + (cell + 0.5) * c
    p = cell_p + rest_density * ((x - centre) @ g)
    return np.maximum(p, 0.0)
