"""Compiled SPH loops: numba functions over arrays and scalars, nothing else.

Every loop gathers: particle i reads its neighbours and writes only its own entries, so
results are identical with one thread or many and from run to run. Neighbourhoods come as
CSR lists (``offsets``, ``indices``) built once per step by ``coffeesim.sph.neighbours``:
``ff_*`` are fluid-fluid pairs (self included), ``fb_*`` fluid-boundary pairs. Reductions
(errors, maxima) are returned as per-particle arrays and summed by the caller with numpy,
which keeps sums reproducible.

Pair gradients. Of each pair only the cubic spline's gradient factor g_ij = W'(r_ij) / r_ij
[1/m^5] is stored (``ff_g``, ``fb_g``: float32, 4 bytes a pair), computed with the densities
in one pass per step (``cubic_pairs``); a loop that needs the gradient rebuilds it from the
positions, nabla_i W_ij = g_ij (x_i - x_j), and nabla_i W_ib = g_ib (x_i - xb_b) against the
wall particles xb. The pressure iterations (``dfsph_*``, ``pressure_velocity_update``) stream
the pair arrays once per pass: the gradient stored as float32 (pairs, 3) made 16 bytes a pair
with the 4-byte index, g makes 8. The positions x_j they read instead lie near x_i's in
memory, already in cache: the particles are Z-ordered. Measured at 54,000 particles (1.5 M
fluid pairs, 2-core Xeon, 2026-12-15): the pair arrays 17.8 -> 5.9 MiB; on one core a pass
costs the same either way (density residual 3.4 ms, velocity update 2.6 ms: there the loops
are bound by their arithmetic, not by the stream), but the 0.2 s dam break with 2 threads
ran 13-36 % faster, in 7 of 7 alternating pairs (benchmarks/README.md). The positions do not
change between the lists' build and their last use (``integrate_positions`` invalidates
the lists), so this is the stored gradient up to the float32 rounding of g; the direction is
float64, more accurate than the float32 components were. Every sum is accumulated in float64.
The walls' part of those passes, sum_b psi_b nabla_i W_ib, is the same in every pass of a
step (the walls do not move): ``gradient_sum`` takes it once per step, and the pressure
passes read it per particle instead of looping over the wall pairs.

Layout. The pressure passes (``dfsph_*``, ``pressure_velocity_update``) take positions,
velocities and the walls' gradient sum by component, as (3, n) arrays (``xt``, ``vt``,
``wall_grad``), not as (n, 3) rows: a neighbour's x, y, z then come from three streams that
the Z-order keeps in cache. Measured at 54,000 particles (2 threads, 2026-12-15): alone, a
density pass 1.58 -> 1.43 ms and a velocity pass 1.33 -> 1.20 ms; in the dam break's
profile 1.93 -> 1.74 and 1.48 -> 1.42 ms; the results bit for bit the same.

Inner loops index with unsigned integers (``_u(k)``, ``_u(ff_idx[k])``): numba then leaves
out its negative-index wrap-around, which roughly halves the time of a pass over the pairs
(measured here: 4.7 -> 2.7 ms for a density-rate pass over 1.5 M pairs on one core). Under
``NUMBA_DISABLE_JIT=1`` ``_u`` is numpy's uintp, used only as an index there too.

Units: positions m, velocities m/s, masses kg, densities kg/m^3, h m, dt s.
"""

import math

import numpy as np
from numba import njit, prange

from .smoothing import (
    cubic_dw,
    cubic_w,
    poly6_dw,
    poly6_lap,
    poly6_w,
    spiky_dw,
    viscosity_lap,
)

_u = np.uintp
"""Unsigned index cast of the inner loops (see the module docstring)."""

# ---------------------------------------------------------------------------------------------
# Pair geometry


@njit(cache=True, parallel=True)
def cubic_gradient_factors(x, offsets, indices, xs, h, out):
    """g = W'(r) / r [1/m^5] of the cubic spline for every CSR pair (r = |x_i - xs_j|), into
    out (pairs,), float32: the pair gradient is nabla_i W(x_i - xs_j) = g (x_i - xs_j)."""
    n = x.shape[0]
    tiny = 1e-12 * h
    for i in prange(n):
        xi = x[i, 0]
        yi = x[i, 1]
        zi = x[i, 2]
        for kk in range(offsets[i], offsets[i + 1]):
            k = _u(kk)
            j = _u(indices[k])
            dx = xi - xs[j, 0]
            dy = yi - xs[j, 1]
            dz = zi - xs[j, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            out[k] = cubic_dw(r, h) / r if r > tiny else 0.0


@njit(cache=True, parallel=True)
def cubic_pairs(x, offsets, indices, xs, weights, h, g, sums):
    """cubic_gradient_factors and kernel_sum (cubic) in one pass over the pairs: g (pairs,)
    gets W'(r)/r of each pair, sums_i = sum_j weights_j W(|x_i - xs_j|) (n,).

    One distance per pair serves both, so a step's densities come with its gradients."""
    n = x.shape[0]
    tiny = 1e-12 * h
    for i in prange(n):
        xi = x[i, 0]
        yi = x[i, 1]
        zi = x[i, 2]
        s = 0.0
        for kk in range(offsets[i], offsets[i + 1]):
            k = _u(kk)
            j = _u(indices[k])
            dx = xi - xs[j, 0]
            dy = yi - xs[j, 1]
            dz = zi - xs[j, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            s += weights[j] * cubic_w(r, h)
            g[k] = cubic_dw(r, h) / r if r > tiny else 0.0
        sums[i] = s


@njit(cache=True, parallel=True)
def gradient_sum(x, xs, weights, offsets, indices, g, out):
    """out[:, i] = sum_j weights_j nabla_i W(x_i - xs_j) = sum_j weights_j g_ij (x_i - xs_j),
    out (3, n) by component, over the CSR pairs with their gradient factors g.

    With the walls' psi over the wall pairs it is the walls' gradient sum, the same for every
    pressure pass of a step (the walls do not move): taken once per step, those passes read
    three numbers per particle instead of looping over its wall pairs. With m_j / rho_j over
    the fluid pairs it is Akinci's surface normal over h."""
    n = x.shape[0]
    for i in prange(n):
        xi = x[i, 0]
        yi = x[i, 1]
        zi = x[i, 2]
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for kk in range(offsets[i], offsets[i + 1]):
            k = _u(kk)
            j = _u(indices[k])
            c = weights[j] * g[k]
            sx += c * (xi - xs[j, 0])
            sy += c * (yi - xs[j, 1])
            sz += c * (zi - xs[j, 2])
        out[0, i] = sx
        out[1, i] = sy
        out[2, i] = sz


@njit(cache=True, parallel=True)
def cells_marked(points, h, lo, marked, out):
    """out_i = marked[floor(points_i / h) - lo] (boolean (n,)), False outside the grid marked
    (a boolean array of cells of size h [m] whose first cell is lo (3,), int64)."""
    nx, ny, nz = marked.shape
    for i in prange(points.shape[0]):
        cx = math.floor(points[i, 0] / h) - lo[0]
        cy = math.floor(points[i, 1] / h) - lo[1]
        cz = math.floor(points[i, 2] / h) - lo[2]
        inside = 0 <= cx < nx and 0 <= cy < ny and 0 <= cz < nz
        out[i] = inside and marked[cx, cy, cz]


@njit(cache=True, parallel=True)
def kernel_sum(x, offsets, indices, xs, weights, h, kernel_id, out):
    """out_i = sum_j weights_j W(|x_i - xs_j|) with W cubic (kernel_id 0) or poly6 (1).

    With fluid masses this is the fluid part of the density; with boundary psi values the wall
    part; with unit weights over the boundary itself, 1 / (the Akinci boundary volume).
    """
    n = x.shape[0]
    for i in prange(n):
        xi = x[i, 0]
        yi = x[i, 1]
        zi = x[i, 2]
        s = 0.0
        for kk in range(offsets[i], offsets[i + 1]):
            j = _u(indices[_u(kk)])
            dx = xi - xs[j, 0]
            dy = yi - xs[j, 1]
            dz = zi - xs[j, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            if kernel_id == 0:
                s += weights[j] * cubic_w(r, h)
            else:
                s += weights[j] * poly6_w(r, h)
        out[i] = s


# ---------------------------------------------------------------------------------------------
# DFSPH (Bender & Koschier 2015/2017) in the number-density form of Solenthaler & Pajarola
# (2008): a particle's density is its own mass times the number density of its neighbourhood,
# rho_i = m_i delta_i, delta_i = sum_j W_ij + w_i sum_b psi_b W_ib, and the pressure force is
# F_i = -sum_j (P_i + P_j) dW_ij - w_i P_i sum_b psi_b dW_ib with P = p / delta^2. w_i [1/kg]
# turns the walls' psi_b = rho0 V_b into the particle's number density: w_i = rho0_i / (rho0
# m_i), Akinci's (2012) mirrored wall seen with the particle's own rest density. With one
# mass for all this is the usual DFSPH exactly; where masses differ (liquids of different
# density, a temperature) a particle no longer reads its neighbours' masses as its own
# compression, and a lighter one is buoyed up.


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
        xi = xt[0, i]
        yi = xt[1, i]
        zi = xt[2, i]
        gx = 0.0
        gy = 0.0
        gz = 0.0
        sq = 0.0
        for kk in range(ff_off[i], ff_off[i + 1]):
            k = _u(kk)
            j = _u(ff_idx[k])
            g = ff_g[k]
            ax = g * (xi - xt[0, j])
            ay = g * (yi - xt[1, j])
            az = g * (zi - xt[2, j])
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
    xi = xt[0, i]
    yi = xt[1, i]
    zi = xt[2, i]
    vx = vt[0, i]
    vy = vt[1, i]
    vz = vt[2, i]
    s = 0.0
    for kk in range(ff_off[i], ff_off[i + 1]):
        k = _u(kk)
        j = _u(ff_idx[k])
        s += ff_g[k] * (
            (vx - vt[0, j]) * (xi - xt[0, j])
            + (vy - vt[1, j]) * (yi - xt[1, j])
            + (vz - vt[2, j]) * (zi - xt[2, j])
        )
    sb = vx * wall_grad[0, i] + vy * wall_grad[1, i] + vz * wall_grad[2, i]
    return m[i] * (s + wall[i] * sb)


@njit(cache=True, parallel=True)
def pressure_velocity_update(vt, pn, xt, m, ff_off, ff_idx, ff_g, wall, wall_grad, dt):
    """v_i -= dt / m_i (sum_j (P_i + P_j) dW_ij + w_i P_i sum_b psi_b dW_ib), P = pn (n,).

    P = p / delta^2 [Pa m^6], the pressure over the squared number density (see above): the
    same loop serves DFSPH (both solves) and WCSPH. dW_ij = g_ij (x_i - x_j), sum_b psi_b
    dW_ib = wall_grad[:, i]; vt, xt, wall_grad (3, n). Only P is read, so vt is updated in
    place.
    """
    n = vt.shape[1]
    for i in prange(n):
        xi = xt[0, i]
        yi = xt[1, i]
        zi = xt[2, i]
        pi = pn[i]
        ax = 0.0
        ay = 0.0
        az = 0.0
        for kk in range(ff_off[i], ff_off[i + 1]):
            k = _u(kk)
            j = _u(ff_idx[k])
            c = (pi + pn[j]) * ff_g[k]
            ax += c * (xi - xt[0, j])
            ay += c * (yi - xt[1, j])
            az += c * (zi - xt[2, j])
        cb = wall[i] * pi
        s = dt / m[i]
        vt[0, i] -= s * (ax + cb * wall_grad[0, i])
        vt[1, i] -= s * (ay + cb * wall_grad[1, i])
        vt[2, i] -= s * (az + cb * wall_grad[2, i])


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


# ---------------------------------------------------------------------------------------------
# WCSPH (Becker & Teschner 2007)


@njit(cache=True, parallel=True)
def tait_pressure_over_rho2(rho, rho0, stiffness_b, exponent, out):
    """out_i = p_i / rho_i^2 with p = B ((rho/rho0)^gamma - 1), clamped at 0 (no tension)."""
    n = rho.shape[0]
    for i in prange(n):
        p = stiffness_b * ((rho[i] / rho0) ** exponent - 1.0)
        if p < 0.0:
            p = 0.0
        out[i] = p / (rho[i] * rho[i])


# ---------------------------------------------------------------------------------------------
# Non-pressure forces (shared by the cubic-spline solvers)


@njit(cache=True, parallel=True)
def viscosity_morris(
    x, v, m, rho, ff_off, ff_idx, ff_g, xb, psi, friction, fb_off, fb_idx, fb_g, nu, nu_wall,
    wall_factor, h, rho0, acc
):  # fmt: skip
    """Adds the Morris et al. (1997) viscosity to acc [m/s^2].

    a_i = 2(d+2) nu sum_j (m_j/rho_j) (v_ij . x_ij)/(r^2 + 0.01 h^2) dW_ij, d = 3
    (dW_ij = g_ij x_ij, the module docstring), and the
    same term against the resting wall (v_b = 0, volume psi_b/rho0) with nu_wall, scaled by
    each wall particle's friction factor (1 = no-slip, 0 = free slip) and the liquid
    particle's wall_factor (n,) (contact-line friction, contact_line_blake2006). nu (n,) may
    include an artificial viscosity that damps noise in the liquid; nu_wall (n,) is the
    physical one, so the numerics do not make walls sticky. Where nu varies (a mix of
    liquids, a temperature) a pair takes the mean of its two values, which keeps the pair
    force antisymmetric.
    """
    n = x.shape[0]
    eps = 0.01 * h * h
    for i in prange(n):
        cw = 10.0 * nu_wall[i]
        ax = 0.0
        ay = 0.0
        az = 0.0
        for kk in range(ff_off[i], ff_off[i + 1]):
            k = _u(kk)
            jj = ff_idx[k]
            if jj == i:
                continue
            j = _u(jj)
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            vx = v[i, 0] - v[j, 0]
            vy = v[i, 1] - v[j, 1]
            vz = v[i, 2] - v[j, 2]
            r2 = dx * dx + dy * dy + dz * dz
            c = 10.0 * (0.5 * (nu[i] + nu[j]))
            f = c * (m[j] / rho[j]) * (vx * dx + vy * dy + vz * dz) / (r2 + eps) * ff_g[k]
            ax += f * dx
            ay += f * dy
            az += f * dz
        for kk in range(fb_off[i], fb_off[i + 1]):
            k = _u(kk)
            b = _u(fb_idx[k])
            if friction[b] > 0.0:
                dx = x[i, 0] - xb[b, 0]
                dy = x[i, 1] - xb[b, 1]
                dz = x[i, 2] - xb[b, 2]
                f = (
                    cw * friction[b] * wall_factor[i] * (psi[b] / rho0)
                    * (v[i, 0] * dx + v[i, 1] * dy + v[i, 2] * dz)
                    / (dx * dx + dy * dy + dz * dz + eps) * fb_g[k]
                )  # fmt: skip
                ax += f * dx
                ay += f * dy
                az += f * dz
        acc[i, 0] += ax
        acc[i, 1] += ay
        acc[i, 2] += az


@njit(cache=True, parallel=True)
def xsph_velocity(x, v, m, rho, ff_off, ff_idx, h, kernel_id, eps, out):
    """XSPH (Monaghan 1989): out_i = v_i + eps sum_j (m_j/rho_j)(v_j - v_i) W_ij."""
    n = x.shape[0]
    for i in prange(n):
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            w = cubic_w(r, h) if kernel_id == 0 else poly6_w(r, h)
            c = m[j] / rho[j] * w
            sx += c * (v[j, 0] - v[i, 0])
            sy += c * (v[j, 1] - v[i, 1])
            sz += c * (v[j, 2] - v[i, 2])
        out[i, 0] = v[i, 0] + eps * sx
        out[i, 1] = v[i, 1] + eps * sy
        out[i, 2] = v[i, 2] + eps * sz


@njit(cache=True, parallel=True)
def surface_tension_color_field(
    x, m, rho, ff_off, ff_idx, xb, vb, fb_off, fb_idx, h, sigma, threshold, min_neighbours, acc
):  # fmt: skip
    """Adds Mueller et al. (2003) colour-field surface tension to acc [m/s^2].

    n_i = sum_j (m_j/rho_j) grad W_poly6 and lap(c) likewise; force density
    f = -sigma lap(c) n/|n| where |n| > threshold [1/m], acceleration f / rho_i. Wall
    particles enter the colour field with the volumes vb [m^3] the caller gives them (their
    weight sets how the liquid wets the wall). Particles with fewer than min_neighbours
    liquid neighbours (spray, lone drops) feel no force: their colour field is too poor to
    give a curvature, and the force on them is what pumps energy into a splashing liquid.
    """
    n = x.shape[0]
    for i in prange(n):
        nx = 0.0
        ny = 0.0
        nz = 0.0
        lap = 0.0
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            vol = m[j] / rho[j]
            lap += vol * poly6_lap(r, h)
            if r > 1e-12 * h:
                g = vol * poly6_dw(r, h) / r
                nx += g * dx
                ny += g * dy
                nz += g * dz
        for k in range(fb_off[i], fb_off[i + 1]):
            b = fb_idx[k]
            dx = x[i, 0] - xb[b, 0]
            dy = x[i, 1] - xb[b, 1]
            dz = x[i, 2] - xb[b, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            lap += vb[b] * poly6_lap(r, h)
            if r > 1e-12 * h:
                g = vb[b] * poly6_dw(r, h) / r
                nx += g * dx
                ny += g * dy
                nz += g * dz
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn > threshold and ff_off[i + 1] - ff_off[i] >= min_neighbours:
            c = -sigma * lap / (nn * rho[i])
            acc[i, 0] += c * nx
            acc[i, 1] += c * ny
            acc[i, 2] += c * nz


# ---------------------------------------------------------------------------------------------
# Classic solver (Mueller et al. 2003; the original tool's Algorithm 1)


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
    for i in prange(n):
        ax = 0.0
        ay = 0.0
        az = 0.0
        vx = 0.0
        vy = 0.0
        vz = 0.0
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            if j == i:
                continue
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            if r > 1e-12 * h:
                g = -m[j] * (p[i] + p[j]) / (2.0 * rho[j]) * spiky_dw(r, h) / r
                ax += g * dx
                ay += g * dy
                az += g * dz
            lv = m[j] / rho[j] * viscosity_lap(r, h)
            vx += lv * (v[j, 0] - v[i, 0])
            vy += lv * (v[j, 1] - v[i, 1])
            vz += lv * (v[j, 2] - v[i, 2])
        bx = 0.0
        by = 0.0
        bz = 0.0
        wall = 0.0
        for k in range(fb_off[i], fb_off[i + 1]):
            b = fb_idx[k]
            dx = x[i, 0] - xb[b, 0]
            dy = x[i, 1] - xb[b, 1]
            dz = x[i, 2] - xb[b, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            if r > 1e-12 * h:
                g = -psi[b] * spiky_dw(r, h) / r
                bx += g * dx
                by += g * dy
                bz += g * dz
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


# ---------------------------------------------------------------------------------------------
# Integration and the wall safety net


@njit(cache=True, inline="always")
def _segment_entry(o, x, lo, hi):
    """First entry of the segment o -> x into the open box (lo, hi): (t, axis, side), t < 0
    if it does not enter. A start on a face moving outwards enters at t = 0; a start strictly
    inside does not count as an entry (the caller pushes such particles out)."""
    t_in = -np.inf
    t_out = np.inf
    axis = -1
    side = 0
    for a in range(3):
        d = x[a] - o[a]
        if d == 0.0:
            if o[a] <= lo[a] or o[a] >= hi[a]:
                return -1.0, -1, 0
            continue
        ta = (lo[a] - o[a]) / d
        tb = (hi[a] - o[a]) / d
        s = -1
        if ta > tb:
            ta, tb = tb, ta
            s = 1
        if ta > t_in:
            t_in = ta
            axis = a
            side = s
        t_out = min(t_out, tb)
    if axis < 0 or t_out <= t_in or t_out <= 0.0 or t_in > 1.0 or t_in < 0.0:
        return -1.0, -1, 0
    return t_in, axis, side


@njit(cache=True, parallel=True)
def box_safety_net(x_old, x, v, box_lo, box_hi, restitution, hits):
    """Keeps every particle centre out of a set of axis-aligned solid boxes, whatever the step.

    The boxes are the wall solids grown by the margin a particle centre must keep. For each
    box the segment from the previous to the new position is clipped (slab method): a
    particle that entered, or tunnelled right through, is put back on the face it crossed
    first, and its normal velocity into that face is reversed and scaled by the box's
    restitution. A particle inside a box without having crossed a face (it started there) is
    pushed out through the nearest face. A second sweep settles corners where boxes meet.
    hits_i counts the corrections (diagnostics).
    """
    n = x.shape[0]
    nbox = box_lo.shape[0]
    for i in prange(n):
        hits[i] = 0
        o = x_old[i].copy()
        for _sweep in range(2):
            for b in range(nbox):
                t, a, side = _segment_entry(o, x[i], box_lo[b], box_hi[b])
                if t >= 0.0:
                    for c in range(3):
                        x[i, c] = o[c] + t * (x[i, c] - o[c])
                else:
                    inside = True
                    for c in range(3):
                        if x[i, c] <= box_lo[b, c] or x[i, c] >= box_hi[b, c]:
                            inside = False
                    if not inside:
                        continue
                    best = np.inf
                    for c in range(3):
                        if x[i, c] - box_lo[b, c] < best:
                            best = x[i, c] - box_lo[b, c]
                            a = c
                            side = -1
                        if box_hi[b, c] - x[i, c] < best:
                            best = box_hi[b, c] - x[i, c]
                            a = c
                            side = 1
                x[i, a] = box_lo[b, a] if side < 0 else box_hi[b, a]
                if v[i, a] * side < 0.0:
                    v[i, a] = -restitution[b] * v[i, a]
                hits[i] += 1
            # The second sweep only looks for particles pushed into a neighbouring box.
            for c in range(3):
                o[c] = x[i, c]


# ---------------------------------------------------------------------------------------------
# Surface tension and adhesion: Akinci, Akinci & Teschner (2013), "Versatile surface tension
# and adhesion for SPH fluids", ACM Trans. Graph. 32(6), 182 (surface_tension_akinci2013.py).


@njit(cache=True, inline="always")
def akinci_cohesion_w(r, h):
    """Cohesion spline C(r) [1/m^3], Akinci et al. (2013) eq. 2: 32/(pi h^9) times
    (h-r)^3 r^3 for h/2 < r <= h, 2(h-r)^3 r^3 - h^6/64 for 0 < r <= h/2, 0 elsewhere.
    Positive (attraction) beyond h/2, negative (repulsion) close in."""
    if r <= 0.0 or r > h:
        return 0.0
    d = h - r
    a = d * d * d * r * r * r
    k = 32.0 / (math.pi * h**9)
    if 2.0 * r > h:
        return k * a
    h3 = h * h * h
    return k * (2.0 * a - h3 * h3 / 64.0)


@njit(cache=True, inline="always")
def akinci_adhesion_w(r, h):
    """Adhesion kernel A(r) [1/m^3], Akinci et al. (2013) eq. 7: 0.007 / h^3.25 times
    (-4 r^2/h + 6 r - 2 h)^(1/4) for h/2 < r <= h, 0 elsewhere."""
    if 2.0 * r <= h or r > h:
        return 0.0
    # Rounding can make the bracket a hair negative at r = h; its exact value there is 0.
    s = max(-4.0 * r * r / h + 6.0 * r - 2.0 * h, 0.0)
    return 0.007 / h**3.25 * s**0.25


@njit(cache=True, parallel=True)
def akinci_surface_tension(
    x, m, rho, normals, ff_off, ff_idx, xb, psi, fb_off, fb_idx, h, rho0, gamma, gamma_n, beta,
    wall_rest, acc
):  # fmt: skip
    """Adds Akinci et al. (2013) cohesion, curvature and adhesion accelerations to acc [m/s^2].

    a_i = sum_j K_ij (-gamma m_j C(r) x_ij/r - gamma_n (n_i - n_j)), K_ij = 2 rho0/(rho_i + rho_j)
          - w_i beta sum_b psi_b A(r) x_ib/r
    (the paper's forces divided by m_i; the paper has gamma_n = gamma, see
    surface_tension_akinci2013.py). K_ij > 1 where a neighbourhood is deficient, which
    strengthens the pull at the surface. Both fluid terms are antisymmetric in i and j for equal
    masses, so they conserve momentum; adhesion pulls towards the (static) wall particles.

    w_i = clamp(2 - rho_w,i / wall_rest, 0, 1) with rho_w,i = sum_b psi_b W_ib the wall part of
    the density and wall_rest [kg/m^3] its value for liquid resting on a flat wall: adhesion
    fades out for a particle pressed closer to the wall than liquid at rest. Its pull has no
    minimum short of the wall samples, and a particle with few liquid neighbours (spray, a
    spreading front) is below rho0 and gets no wall pressure to hold it off; without w such
    particles are sucked into the wall and skid along it gaining speed.
    """
    n = x.shape[0]
    tiny = 1e-12 * h
    for i in prange(n):
        ax = 0.0
        ay = 0.0
        az = 0.0
        for kk in range(ff_off[i], ff_off[i + 1]):
            jj = ff_idx[_u(kk)]
            if jj == i:
                continue
            j = _u(jj)
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            kij = 2.0 * rho0 / (rho[i] + rho[j])
            c = 0.0
            if r > tiny:
                c = -gamma * m[j] * akinci_cohesion_w(r, h) / r
            ax += kij * (c * dx - gamma_n * (normals[i, 0] - normals[j, 0]))
            ay += kij * (c * dy - gamma_n * (normals[i, 1] - normals[j, 1]))
            az += kij * (c * dz - gamma_n * (normals[i, 2] - normals[j, 2]))
        if beta != 0.0 and fb_off[i + 1] > fb_off[i]:
            wall = 0.0
            for k in range(fb_off[i], fb_off[i + 1]):
                b = fb_idx[k]
                dx = x[i, 0] - xb[b, 0]
                dy = x[i, 1] - xb[b, 1]
                dz = x[i, 2] - xb[b, 2]
                wall += psi[b] * cubic_w(math.sqrt(dx * dx + dy * dy + dz * dz), h)
            w = min(max(2.0 - wall / wall_rest, 0.0), 1.0)
            for k in range(fb_off[i], fb_off[i + 1]):
                b = fb_idx[k]
                dx = x[i, 0] - xb[b, 0]
                dy = x[i, 1] - xb[b, 1]
                dz = x[i, 2] - xb[b, 2]
                r = math.sqrt(dx * dx + dy * dy + dz * dz)
                if r > tiny and w > 0.0:
                    c = -w * beta * psi[b] * akinci_adhesion_w(r, h) / r
                    ax += c * dx
                    ay += c * dy
                    az += c * dz
        acc[i, 0] += ax
        acc[i, 1] += ay
        acc[i, 2] += az


# ---------------------------------------------------------------------------------------------
# Diffusion of fractions and heat: Cleary & Monaghan (1999), "Conduction modelling using
# smoothed particle hydrodynamics", J. Comput. Phys. 148, 227 (mixing_cleary1999.py,
# heat_cleary1999.py).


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
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            if j == i:
                continue
            s = cond[i] + cond[j]
            if s <= 0.0:
                continue
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            r2 = dx * dx + dy * dy + dz * dz
            f = ff_g[k] * r2 / (r2 + eps)
            w = -4.0 * (vi * (m[j] / rho[j])) * (cond[i] * cond[j] / s) * f
            d += w
            for c in range(cols):
                rate[i, c] += w * (u[j, c] - u[i, c])
        diagonal[i] = d


@njit(cache=True, parallel=True)
def wall_air_contact(
    x, m, rho, ff_off, ff_idx, ff_g, xb, vb, tb, fb_off, fb_idx, fb_g, h, spacing, wall_rest,
    area_wall, t_wall, area_air
):  # fmt: skip
    """Contact areas [m^2] of each liquid particle with the walls and with the air, and the
    mean over the walls around it of a value per wall particle tb (the heat model passes 1 on
    the cup's particles, 0 elsewhere: t_wall is then the cup's share of the contact).

    Walls: area_wall_i = s^2 (sum_b V_b W_ib) / wall_rest, with wall_rest the value of that
    sum for liquid resting on a flat wall: one face of the particle's cube at a flat wall,
    about two in an edge. t_wall_i is the V_b W_ib-weighted mean of tb.
    Air: area_air_i = V_i |sum_j V_j dW_ij + sum_b V_b dW_ib| (dW_ij = g_ij x_ij, the module
    docstring), the particle's share of the
    colour-field gradient, whose volume integral over a free surface is its area (up to a
    factor the caller calibrates on a flat surface: the particles sample only the liquid side);
    walls fill the colour field in, so a wetted wall is not counted as air.
    """
    n = x.shape[0]
    for i in prange(n):
        gx = 0.0
        gy = 0.0
        gz = 0.0
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            c = m[j] / rho[j] * ff_g[k]
            gx += c * (x[i, 0] - x[j, 0])
            gy += c * (x[i, 1] - x[j, 1])
            gz += c * (x[i, 2] - x[j, 2])
        ws = 0.0
        wt = 0.0
        for k in range(fb_off[i], fb_off[i + 1]):
            b = fb_idx[k]
            dx = x[i, 0] - xb[b, 0]
            dy = x[i, 1] - xb[b, 1]
            dz = x[i, 2] - xb[b, 2]
            w = vb[b] * cubic_w(math.sqrt(dx * dx + dy * dy + dz * dz), h)
            ws += w
            wt += w * tb[b]
            c = vb[b] * fb_g[k]
            gx += c * dx
            gy += c * dy
            gz += c * dz
        area_wall[i] = spacing * spacing * ws / wall_rest
        t_wall[i] = wt / ws if ws > 0.0 else 0.0
        area_air[i] = m[i] / rho[i] * math.sqrt(gx * gx + gy * gy + gz * gz)
