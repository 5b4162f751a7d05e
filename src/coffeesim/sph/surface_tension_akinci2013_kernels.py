"""Compiled loops of surface tension and adhesion (surface_tension_akinci2013.py): Akinci,
Akinci & Teschner (2013), "Versatile surface tension and adhesion for SPH fluids", ACM Trans.
Graph. 32(6), 182. Conventions as in kernels.py."""

import math

from numba import njit, prange

from .kernels import _u, add_scaled, pair_offset
from .smoothing import cubic_w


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
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        ax = ay = az = 0.0
        for kk in range(ff_off[i], ff_off[i + 1]):
            jj = ff_idx[_u(kk)]
            if jj == i:
                continue
            j = _u(jj)
            dx, dy, dz, r = pair_offset(xi, yi, zi, x, j)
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
                _, _, _, r = pair_offset(xi, yi, zi, xb, b)
                wall += psi[b] * cubic_w(r, h)
            w = min(max(2.0 - wall / wall_rest, 0.0), 1.0)
            for k in range(fb_off[i], fb_off[i + 1]):
                b = fb_idx[k]
                dx, dy, dz, r = pair_offset(xi, yi, zi, xb, b)
                if r > tiny and w > 0.0:
                    c = -w * beta * psi[b] * akinci_adhesion_w(r, h) / r
                    ax, ay, az = add_scaled(ax, ay, az, c, dx, dy, dz)
        acc[i, 0] += ax
        acc[i, 1] += ay
        acc[i, 2] += az
