"""Compiled SPH loops shared by the solvers: numba functions over arrays and scalars, nothing
else. The pair helpers every pair loop inlines (a pair's offset and distance, sums of pair
vectors), the pair geometry (gradient factors, kernel and gradient sums), the pressure force of
DFSPH and WCSPH, viscosity, XSPH and the colour-field surface tension. Each method's own loops
sit beside its module: ``dfsph_kernels.py``, ``wcsph_kernels.py``, ``classic_kernels.py``,
``surface_tension_akinci2013_kernels.py``, ``diffusion_cleary1999_kernels.py``,
``heat_cleary1999_kernels.py``, ``safety_net_kernels.py``; they keep the conventions below.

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
wall particles xb. The pressure iterations (``dfsph_kernels``, ``pressure_velocity_update``) stream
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

Layout. The pressure passes (``dfsph_kernels``, ``pressure_velocity_update``) take positions,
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
)

_u = np.uintp
"""Unsigned index cast of the inner loops (see the module docstring)."""

# ---------------------------------------------------------------------------------------------
# Pair helpers, inlined into the pair loops here and in the methods' *_kernels.py. A loop
# that calls one computes exactly what it would with the expressions written out in its body,
# in the same order, bit for bit: numba (without fastmath) does not reassociate floating-point
# arithmetic. gradient_sum, hot and in need of no distance, writes its offsets out: through
# pair_offset its serial build kept 23 more instructions (494, against 471 written out).


@njit(cache=True, inline="always")
def pair_offset(xi, yi, zi, xs, j):
    """x_i - xs_j [m] by component, for sources xs (n, 3) as rows, and its length r."""
    dx = xi - xs[j, 0]
    dy = yi - xs[j, 1]
    dz = zi - xs[j, 2]
    return dx, dy, dz, math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True, inline="always")
def pair_offset_t(xi, yi, zi, xt, j):
    """x_i - x_j [m] by component, for positions xt (3, n) by component (no length: the
    pressure passes rebuild gradients from the stored g_ij)."""
    return xi - xt[0, j], yi - xt[1, j], zi - xt[2, j]


@njit(cache=True, inline="always")
def add_scaled(sx, sy, sz, c, dx, dy, dz):
    """(sx, sy, sz) + c (dx, dy, dz): a sum of pair vectors, one pair at a time."""
    return sx + c * dx, sy + c * dy, sz + c * dz


# ---------------------------------------------------------------------------------------------
# Pair geometry


@njit(cache=True, parallel=True)
def cubic_gradient_factors(x, offsets, indices, xs, h, out):
    """g = W'(r) / r [1/m^5] of the cubic spline for every CSR pair (r = |x_i - xs_j|), into
    out (pairs,), float32: the pair gradient is nabla_i W(x_i - xs_j) = g (x_i - xs_j)."""
    n = x.shape[0]
    tiny = 1e-12 * h
    for i in prange(n):
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        for kk in range(offsets[i], offsets[i + 1]):
            k = _u(kk)
            _, _, _, r = pair_offset(xi, yi, zi, xs, _u(indices[k]))
            out[k] = cubic_dw(r, h) / r if r > tiny else 0.0


@njit(cache=True, parallel=True)
def cubic_pairs(x, offsets, indices, xs, weights, h, g, sums):
    """cubic_gradient_factors and kernel_sum (cubic) in one pass over the pairs: g (pairs,)
    gets W'(r)/r of each pair, sums_i = sum_j weights_j W(|x_i - xs_j|) (n,).

    One distance per pair serves both, so a step's densities come with its gradients."""
    n = x.shape[0]
    tiny = 1e-12 * h
    for i in prange(n):
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        s = 0.0
        for kk in range(offsets[i], offsets[i + 1]):
            k = _u(kk)
            j = _u(indices[k])
            _, _, _, r = pair_offset(xi, yi, zi, xs, j)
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
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        sx = sy = sz = 0.0
        for kk in range(offsets[i], offsets[i + 1]):
            k = _u(kk)
            j = _u(indices[k])
            sx, sy, sz = add_scaled(
                sx, sy, sz, weights[j] * g[k], xi - xs[j, 0], yi - xs[j, 1], zi - xs[j, 2]
            )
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
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        s = 0.0
        for kk in range(offsets[i], offsets[i + 1]):
            j = _u(indices[_u(kk)])
            _, _, _, r = pair_offset(xi, yi, zi, xs, j)
            if kernel_id == 0:
                s += weights[j] * cubic_w(r, h)
            else:
                s += weights[j] * poly6_w(r, h)
        out[i] = s


# ---------------------------------------------------------------------------------------------
# The pressure force of DFSPH (dfsph_kernels.py) and WCSPH (wcsph_kernels.py), in the
# number-density form of Solenthaler & Pajarola (2008): a particle's density is its own mass
# times the number density of its neighbourhood, rho_i = m_i delta_i, delta_i = sum_j W_ij + w_i
# sum_b psi_b W_ib, and the pressure force is
# F_i = -sum_j (P_i + P_j) dW_ij - w_i P_i sum_b psi_b dW_ib with P = p / delta^2. w_i [1/kg]
# turns the walls' psi_b = rho0 V_b into the particle's number density: w_i = rho0_i / (rho0
# m_i), Akinci's (2012) mirrored wall seen with the particle's own rest density. With one
# mass for all this is the usual DFSPH exactly; where masses differ (liquids of different
# density, a temperature) a particle no longer reads its neighbours' masses as its own
# compression, and a lighter one is buoyed up.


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
        xi, yi, zi = xt[0, i], xt[1, i], xt[2, i]
        pi = pn[i]
        ax = ay = az = 0.0
        for kk in range(ff_off[i], ff_off[i + 1]):
            k = _u(kk)
            j = _u(ff_idx[k])
            dx, dy, dz = pair_offset_t(xi, yi, zi, xt, j)
            ax, ay, az = add_scaled(ax, ay, az, (pi + pn[j]) * ff_g[k], dx, dy, dz)
        cb = wall[i] * pi
        s = dt / m[i]
        vt[0, i] -= s * (ax + cb * wall_grad[0, i])
        vt[1, i] -= s * (ay + cb * wall_grad[1, i])
        vt[2, i] -= s * (az + cb * wall_grad[2, i])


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
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        cw = 10.0 * nu_wall[i]
        ax = ay = az = 0.0
        for kk in range(ff_off[i], ff_off[i + 1]):
            k = _u(kk)
            jj = ff_idx[k]
            if jj == i:
                continue
            j = _u(jj)
            dx, dy, dz, _ = pair_offset(xi, yi, zi, x, j)
            vx = v[i, 0] - v[j, 0]
            vy = v[i, 1] - v[j, 1]
            vz = v[i, 2] - v[j, 2]
            r2 = dx * dx + dy * dy + dz * dz
            c = 10.0 * (0.5 * (nu[i] + nu[j]))
            f = c * (m[j] / rho[j]) * (vx * dx + vy * dy + vz * dz) / (r2 + eps) * ff_g[k]
            ax, ay, az = add_scaled(ax, ay, az, f, dx, dy, dz)
        for kk in range(fb_off[i], fb_off[i + 1]):
            k = _u(kk)
            b = _u(fb_idx[k])
            if friction[b] > 0.0:
                dx, dy, dz, _ = pair_offset(xi, yi, zi, xb, b)
                f = (
                    cw * friction[b] * wall_factor[i] * (psi[b] / rho0)
                    * (v[i, 0] * dx + v[i, 1] * dy + v[i, 2] * dz)
                    / (dx * dx + dy * dy + dz * dz + eps) * fb_g[k]
                )  # fmt: skip
                ax, ay, az = add_scaled(ax, ay, az, f, dx, dy, dz)
        acc[i, 0] += ax
        acc[i, 1] += ay
        acc[i, 2] += az


@njit(cache=True, parallel=True)
def xsph_velocity(x, v, m, rho, ff_off, ff_idx, h, kernel_id, eps, out):
    """XSPH (Monaghan 1989): out_i = v_i + eps sum_j (m_j/rho_j)(v_j - v_i) W_ij."""
    n = x.shape[0]
    for i in prange(n):
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        sx = sy = sz = 0.0
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            _, _, _, r = pair_offset(xi, yi, zi, x, j)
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
    tiny = 1e-12 * h
    for i in prange(n):
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        nx = ny = nz = 0.0
        lap = 0.0
        for k in range(ff_off[i], ff_off[i + 1]):
            j = ff_idx[k]
            dx, dy, dz, r = pair_offset(xi, yi, zi, x, j)
            vol = m[j] / rho[j]
            lap += vol * poly6_lap(r, h)
            if r > tiny:
                nx, ny, nz = add_scaled(nx, ny, nz, vol * poly6_dw(r, h) / r, dx, dy, dz)
        for k in range(fb_off[i], fb_off[i + 1]):
            b = fb_idx[k]
            dx, dy, dz, r = pair_offset(xi, yi, zi, xb, b)
            lap += vb[b] * poly6_lap(r, h)
            if r > tiny:
                nx, ny, nz = add_scaled(nx, ny, nz, vb[b] * poly6_dw(r, h) / r, dx, dy, dz)
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn > threshold and ff_off[i + 1] - ff_off[i] >= min_neighbours:
            c = -sigma * lap / (nn * rho[i])
            acc[i, 0] += c * nx
            acc[i, 1] += c * ny
            acc[i, 2] += c * nz
