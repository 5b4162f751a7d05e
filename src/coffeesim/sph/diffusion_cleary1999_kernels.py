"""Compiled loop of the SPH diffusion operator (diffusion_cleary1999.py): Cleary & Monaghan
(1999), "Conduction modelling using smoothed particle hydrodynamics", J. Comput. Phys. 148,
227, which mixing (mixing_cleary1999.py) and heat (heat_cleary1999.py) share."""

from numba import njit, prange

from .kernels import pair_offset


@njit(cache=True, parallel=True)
def diffusion_exchange(x, m, rho, cond, ff_off, ff_idx, ff_g, h, u, rate, diagonal):
    """rate_i = sum_j w_ij (u_j - u_i) for every column of u (n, L), into rate (n, L).

    w_ij = -4 (m_i/rho_i)(m_j/rho_j) cond_i cond_j/(cond_i + cond_j) x_ij.dW_ij/(r^2 + 0.01h^2)
    >= 0 is Cleary & Monaghan's (1999) pair conductance (harmonic mean of cond, which
    keeps the flux continuous across a jump of conductivity); x_ij.dW_ij = g_ij r^2 (the
    module docstring). w_ij and w_ji are equal bit for bit (x_ji = -x_ij exactly, so r and
    g_ij = g_ji are too; the products commute), so
    sum_i rate_i = 0 up to the rounding of the sum: the extensive quantity is conserved.
    The caller divides by the capacity m_i C_i. diagonal_i = sum_j w_ij, for the stability
    limit dt * diagonal_i / (m_i C_i) <= 1 of explicit Euler.
    """
    n = u.shape[0]
    cols = u.shape[1]
    eps = 0.01 * h * h
    for i in prange(n):
        for c in range(cols):
            rate[i, c] = 0.0
        d = 0.0
        vi = m[i] / rho[i]
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            if j == i:
                continue
            s = cond[i] + cond[j]
            if s <= 0.0:
                continue
            dx, dy, dz, _ = pair_offset(xi, yi, zi, x, j)
            r2 = dx * dx + dy * dy + dz * dz
            f = ff_g[k] * r2 / (r2 + eps)
            w = -4.0 * (vi * (m[j] / rho[j])) * (cond[i] * cond[j] / s) * f
            d += w
            for c in range(cols):
                rate[i, c] += w * (u[j, c] - u[i, c])
        diagonal[i] = d
