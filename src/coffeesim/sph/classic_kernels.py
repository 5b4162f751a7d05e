"""Compiled loops of the classic solver (classic.py): Mueller, Charypar & Gross (2003),
"Particle-based fluid simulation for interactive applications", SCA 2003 (the original
tool's Algorithm 1): poly6 density, spiky pressure gradient, viscosity Laplacian."""

from numba import njit, prange

from .kernels import add_scaled, pair_offset
from .smoothing import spiky_dw, viscosity_lap


@njit(cache=True, parallel=True)
def classic_forces(
    x, v, m, rho, p, ff_off, ff_idx, xb, psi, friction, fb_off, fb_idx, h, mu, mu_wall,
    wall_factor, acc
):  # fmt: skip
    """Adds pressure (spiky gradient) and viscosity (viscosity-kernel Laplacian) accelerations.

    a_i = -(1/rho_i) sum_j m_j (p_i + p_j)/(2 rho_j) grad W_spiky
          + (mu/rho_i) sum_j m_j (v_j - v_i)/rho_j lap W_visc      (Mueller's eq. 10 and 14,
    divided by rho_i as in his eq. 8). Walls mirror the particle's own pressure and density
    (Akinci et al. 2012): -sum_b psi_b p_i/rho_i^2 grad W_spiky; wall friction is the
    physical viscosity mu_wall against the resting wall, scaled by each wall particle's
    friction factor and the liquid particle's wall_factor (contact-line friction; mu may
    include artificial viscosity, which must not make walls sticky).
    """
    n = x.shape[0]
    tiny = 1e-12 * h
    for i in prange(n):
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        ax = ay = az = 0.0
        vx = vy = vz = 0.0
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            if j == i:
                continue
            dx, dy, dz, r = pair_offset(xi, yi, zi, x, j)
            if r > tiny:
                g = -m[j] * (p[i] + p[j]) / (2.0 * rho[j]) * spiky_dw(r, h) / r
                ax, ay, az = add_scaled(ax, ay, az, g, dx, dy, dz)
            lv = m[j] / rho[j] * viscosity_lap(r, h)
            vx += lv * (v[j, 0] - v[i, 0])
            vy += lv * (v[j, 1] - v[i, 1])
            vz += lv * (v[j, 2] - v[i, 2])
        bx = by = bz = 0.0
        wall = 0.0
        for k in range(fb_off[i], fb_off[i + 1]):
            b = fb_idx[k]
            dx, dy, dz, r = pair_offset(xi, yi, zi, xb, b)
            if r > tiny:
                bx, by, bz = add_scaled(bx, by, bz, -psi[b] * spiky_dw(r, h) / r, dx, dy, dz)
            wall += friction[b] * psi[b] / rho[i] * viscosity_lap(r, h)
        inv = 1.0 / rho[i]
        pb = p[i] / rho[i]
        wall *= mu_wall * wall_factor[i]
        acc[i, 0] += inv * (ax + pb * bx + mu * vx - wall * v[i, 0])
        acc[i, 1] += inv * (ay + pb * by + mu * vy - wall * v[i, 1])
        acc[i, 2] += inv * (az + pb * bz + mu * vz - wall * v[i, 2])


@njit(cache=True, parallel=True)
def linear_state_pressure(rho, rho0, k, out):
    """p = k (rho - rho0) [Pa], negative values clamped to 0 to avoid tensile clumping."""
    for i in prange(rho.shape[0]):
        out[i] = max(k * (rho[i] - rho0), 0.0)
