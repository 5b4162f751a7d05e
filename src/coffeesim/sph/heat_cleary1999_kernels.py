"""Compiled loop of the heat model (heat_cleary1999.py): each liquid particle's contact areas
with the walls and with the air."""

import math

from numba import njit, prange

from .kernels import add_scaled, pair_offset
from .smoothing import cubic_w


@njit(cache=True, parallel=True)
def wall_air_contact(
    x, m, rho, fluid_grad, xb, vb, tb, fb_off, fb_idx, fb_g, h, spacing, wall_rest, area_wall,
    t_wall, area_air
):  # fmt: skip
    """Contact areas [m^2] of each liquid particle with the walls and with the air, and the
    mean over the walls around it of a value per wall particle tb (the heat model passes 1 on
    the cup's particles, 0 elsewhere: t_wall is then the cup's share of the contact).

    Walls: area_wall_i = s^2 (sum_b V_b W_ib) / wall_rest, with wall_rest the value of that
    sum for liquid resting on a flat wall: one face of the particle's cube at a flat wall,
    about two in an edge. t_wall_i is the V_b W_ib-weighted mean of tb.
    Air: area_air_i = V_i |sum_j V_j dW_ij + sum_b V_b dW_ib| (dW_ib = g_ib x_ib, kernels.py's
    docstring), the particle's share of the colour-field gradient, whose volume integral over
    a free surface is its area (up to a factor the caller calibrates on a flat surface: the
    particles sample only the liquid side); walls fill the colour field in, so a wetted wall is
    not counted as air. The fluid part sum_j V_j dW_ij comes in as fluid_grad (3, n)
    (``kernels.gradient_sum`` with V = m / rho); the wall terms are added to it in pair order.
    """
    n = x.shape[0]
    for i in prange(n):
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        gx, gy, gz = fluid_grad[0, i], fluid_grad[1, i], fluid_grad[2, i]
        ws = 0.0
        wt = 0.0
        for k in range(fb_off[i], fb_off[i + 1]):
            b = fb_idx[k]
            dx, dy, dz, r = pair_offset(xi, yi, zi, xb, b)
            w = vb[b] * cubic_w(r, h)
            ws += w
            wt += w * tb[b]
            gx, gy, gz = add_scaled(gx, gy, gz, vb[b] * fb_g[k], dx, dy, dz)
        area_wall[i] = spacing * spacing * ws / wall_rest
        t_wall[i] = wt / ws if ws > 0.0 else 0.0
        area_air[i] = m[i] / rho[i] * math.sqrt(gx * gx + gy * gy + gz * gz)
