"""Compiled loops of DFSPH (dfsph.py): Bender & Koschier (2015, 2017) in the number-density
form of Solenthaler & Pajarola (2008), whose pressure force both solvers share
(``kernels.pressure_velocity_update``). The conventions are kernels.py's: CSR neighbour
lists, pair gradients rebuilt from g_ij, positions and velocities by component (3, n),
unsigned inner indices, every loop gathering."""

from numba import njit, prange

from .kernels import _u, pair_offset_t


@njit(cache=True, parallel=True)
def dfsph_factor(xt, m, ff_off, ff_idx, ff_g, wall, wall_grad, h, alpha):
    """alpha_i = 1 / (|sum_j dW_ij + w_i sum_b psi_b dW_ib|^2 + m_i sum_j |dW_ij|^2 / m_j).

    dW_ij = g_ij (x_i - x_j) (the module docstring), xt the positions (3, n); sum_b psi_b
    dW_ib is wall_grad (3, n), from ``gradient_sum``. The pressure increment that
    removes a density excess e_i is e_i alpha_i / dt^2 (P, see above). The boundary enters
    the first sum only (its particles do not move). Particles with an (almost) empty
    neighbourhood get alpha = 0 so they are never pressure-corrected.
    """
    n = m.shape[0]
    tiny = 1e-6 / h**8  # a full neighbourhood gives about 100 / h^8
    for i in prange(n):
        xi, yi, zi = xt[0, i], xt[1, i], xt[2, i]
        gx = gy = gz = 0.0
        sq = 0.0
        for kk in range(ff_off[i], ff_off[i + 1]):
            k = _u(kk)
            j = _u(ff_idx[k])
            g = ff_g[k]
            dx, dy, dz = pair_offset_t(xi, yi, zi, xt, j)
            ax = g * dx
            ay = g * dy
            az = g * dz
            gx += ax
            gy += ay
            gz += az
            sq += (ax * ax + ay * ay + az * az) / m[j]
        gx += wall[i] * wall_grad[0, i]
        gy += wall[i] * wall_grad[1, i]
        gz += wall[i] * wall_grad[2, i]
        d = gx * gx + gy * gy + gz * gz + m[i] * sq
        alpha[i] = 1.0 / d if d > tiny else 0.0


@njit(cache=True, inline="always")
def _density_rate_i(i, vt, xt, m, ff_off, ff_idx, ff_g, wall, wall_grad):
    """D rho_i / Dt = m_i (sum_j (v_i - v_j) . dW_ij + w_i v_i . sum_b psi_b dW_ib), walls at
    rest; dW_ij = g_ij (x_i - x_j), sum_b psi_b dW_ib = wall_grad[:, i]; vt, xt, wall_grad
    (3, n)."""
    xi, yi, zi = xt[0, i], xt[1, i], xt[2, i]
    vx = vt[0, i]
    vy = vt[1, i]
    vz = vt[2, i]
    s = 0.0
    for kk in range(ff_off[i], ff_off[i + 1]):
        k = _u(kk)
        j = _u(ff_idx[k])
        dx, dy, dz = pair_offset_t(xi, yi, zi, xt, j)
        s += ff_g[k] * ((vx - vt[0, j]) * dx + (vy - vt[1, j]) * dy + (vz - vt[2, j]) * dz)
    sb = vx * wall_grad[0, i] + vy * wall_grad[1, i] + vz * wall_grad[2, i]
    return m[i] * (s + wall[i] * sb)


@njit(cache=True, parallel=True)
def dfsph_density_iteration(
    vt, rho, alpha, xt, m, ff_off, ff_idx, ff_g, wall, wall_grad, dt, rho0, kappa, pn, err
):  # fmt: skip
    """One residual evaluation of the constant-density solve.

    Predicted density rho*_i = rho_i + dt D rho_i/Dt from the current velocities vt (3, n);
    the pressure increment dP = max(rho* - rho0_i, 0) alpha_i / dt^2 goes to pn (used by the
    velocity update) and, as the stiffness kappa = p / rho = P rho / m^2, accumulates into
    kappa (the warm start of the next step). err_i = max(rho* - rho0_i, 0) / rho0_i, the relative
    compression. rho0 (n,) is each particle's rest density (a mix of liquids, a
    temperature, or one value for all).
    """
    n = vt.shape[1]
    inv_dt2 = 1.0 / (dt * dt)
    for i in prange(n):
        s = _density_rate_i(i, vt, xt, m, ff_off, ff_idx, ff_g, wall, wall_grad)
        compression = max(rho[i] + dt * s - rho0[i], 0.0)
        dp = compression * inv_dt2 * alpha[i]
        kappa[i] += dp * rho[i] / (m[i] * m[i])
        pn[i] = dp
        err[i] = compression / rho0[i]


@njit(cache=True, parallel=True)
def dfsph_divergence_iteration(
    vt, rho, alpha, xt, m, ff_off, ff_idx, ff_g, wall, wall_grad, dt, fb_off, min_neighbours,
    kappa, pn, err
):  # fmt: skip
    """One residual evaluation of the divergence-free solve.

    Only compressing flow (D rho/Dt > 0) is corrected, and particles with fewer than
    min_neighbours fluid and wall neighbours (fb_off: the wall lists' offsets) are skipped:
    near the free surface the deficient neighbourhood would otherwise make particles stick
    together (as in SPlisHSPlasH).
    dP = max(D rho_i/Dt, 0) alpha_i / dt goes to pn and, as kappa, into kappa.
    err_i = max(D rho_i/Dt, 0) * dt / rho_i, the relative density change this step would cause.
    """
    n = vt.shape[1]
    inv_dt = 1.0 / dt
    for i in prange(n):
        s = _density_rate_i(i, vt, xt, m, ff_off, ff_idx, ff_g, wall, wall_grad)
        nb = (ff_off[i + 1] - ff_off[i]) + (fb_off[i + 1] - fb_off[i])
        if s < 0.0 or nb < min_neighbours:
            s = 0.0
        dp = s * inv_dt * alpha[i]
        kappa[i] += dp * rho[i] / (m[i] * m[i])
        pn[i] = dp
        err[i] = s * dt / rho[i]
