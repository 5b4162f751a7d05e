"""Compiled loops of the wall safety net (safety_net.py): boxes, and the signed-distance
grids of meshes (geometry/sdf.py). Every loop gathers: a particle's correction depends only
on its own old and new position."""

import math

import numpy as np
from numba import njit, prange

from ..geometry.kernels import SQRT3, sdf_lookup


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


MAX_MARCH_SAMPLES = 4096
"""Most distance look-ups along one particle's path (a runaway particle's)."""


@njit(cache=True)
def _unit_gradient(values, origin, cell, band, px, py, pz):
    d, gx, gy, gz = sdf_lookup(values, origin, cell, band, px, py, pz)
    g = math.sqrt(gx * gx + gy * gy + gz * gz)
    if g > 1e-12:
        return d, gx / g, gy / g, gz / g, True
    return d, 0.0, 0.0, 0.0, False


@njit(cache=True)
def _distance_along(values, origin, cell, band, o, e, s):
    d, _, _, _ = sdf_lookup(
        values, origin, cell, band, o[0] + s * e[0], o[1] + s * e[1], o[2] + s * e[2]
    )
    return d


@njit(cache=True, parallel=True)
def sdf_safety_net(x_old, x, v, values, origin, cell, band, margin, restitution, hits):
    """Keeps particle centres at least margin [m] outside the solid of a signed-distance grid.

    Per particle, independently (x, v changed in place; hits_i += 1 when corrected):
    1. If the old position was outside, the path x_old -> x is marched (sphere tracing: the
       trilinear interpolant is at most sqrt(3)-Lipschitz, with steps of at least a quarter
       cell) for where it first comes within theta = min(margin, d_old) / 2 of the solid; the
       particle is put back there, on the side it came from, so it can neither tunnel through
       a thin (open) shell nor end past the middle of a wall and be pushed out the far side,
       and its velocity into the wall is reflected as in 2. A path that only enters the
       margin layer keeps its full step.
    2. Where the distance is below margin, the particle is moved out along the unit gradient
       by (margin - d), three times at most (corners), and each time the velocity into the wall
       is reflected and scaled by the restitution: v -= (1 + restitution) (v . n) n.
    3. A particle still inside the solid after that (deeper than the band, where the gradient
       vanishes) goes back to its old position if that was outside.
    """
    for p in prange(x.shape[0]):
        ox, oy, oz = x_old[p, 0], x_old[p, 1], x_old[p, 2]
        px, py, pz = x[p, 0], x[p, 1], x[p, 2]
        vx, vy, vz = v[p, 0], v[p, 1], v[p, 2]
        d0, _, _, _ = sdf_lookup(values, origin, cell, band, ox, oy, oz)
        d1, nx1, ny1, nz1, ok1 = _unit_gradient(values, origin, cell, band, px, py, pz)
        hit = False
        if d0 > 0.0:
            theta = 0.5 * min(margin, d0)
            ex, ey, ez = px - ox, py - oy, pz - oz
            o = (ox, oy, oz)
            e = (ex, ey, ez)
            length = math.sqrt(ex * ex + ey * ey + ez * ez)
            # Lipschitz bound: along the path d >= (d0 + d1 - sqrt(3) length) / 2.
            if length > 0.0 and (d1 < theta or d0 + d1 - SQRT3 * length < 2.0 * theta):
                floor = max(0.25 * cell / length, 1.0 / MAX_MARCH_SAMPLES)
                s = 0.0
                dprev = d0
                entry = -1.0
                while s < 1.0:
                    s_next = min(s + max((dprev - theta) / (SQRT3 * length), floor), 1.0)
                    dq = _distance_along(values, origin, cell, band, o, e, s_next)
                    if dq < theta:
                        a = s
                        b = s_next
                        # a stays outside the layer; a hundredth of a cell short of the
                        # contact is close enough.
                        for _ in range(60):
                            if (b - a) * length <= 0.01 * cell:
                                break
                            mid = 0.5 * (a + b)
                            dm = _distance_along(values, origin, cell, band, o, e, mid)
                            if dm < theta:
                                b = mid
                            else:
                                a = mid
                        entry = a
                        break
                    s = s_next
                    dprev = dq
                if entry >= 0.0:
                    # Stop at the entry rather than push the end point out: inside a thin
                    # wall the gradient near its middle is unreliable (the trilinear cell
                    # mixes both faces), and past the middle it points out the far side.
                    px, py, pz = ox + entry * ex, oy + entry * ey, oz + entry * ez
                    d1, nx1, ny1, nz1, ok1 = _unit_gradient(values, origin, cell, band, px, py, pz)
                    vn = vx * nx1 + vy * ny1 + vz * nz1
                    if ok1 and vn < 0.0:  # also when the entry is already margin away
                        vx -= (1.0 + restitution) * vn * nx1
                        vy -= (1.0 + restitution) * vn * ny1
                        vz -= (1.0 + restitution) * vn * nz1
                    hit = True
        for _ in range(3):
            if d1 >= margin or not ok1:
                break
            push = margin - d1
            px += push * nx1
            py += push * ny1
            pz += push * nz1
            vn = vx * nx1 + vy * ny1 + vz * nz1
            if vn < 0.0:
                vx -= (1.0 + restitution) * vn * nx1
                vy -= (1.0 + restitution) * vn * ny1
                vz -= (1.0 + restitution) * vn * nz1
            hit = True
            d1, nx1, ny1, nz1, ok1 = _unit_gradient(values, origin, cell, band, px, py, pz)
        if d1 < 0.0 and d0 >= 0.0:
            _, nx0, ny0, nz0, ok0 = _unit_gradient(values, origin, cell, band, ox, oy, oz)
            vn = vx * nx0 + vy * ny0 + vz * nz0
            if ok0 and vn < 0.0:
                vx -= (1.0 + restitution) * vn * nx0
                vy -= (1.0 + restitution) * vn * ny0
                vz -= (1.0 + restitution) * vn * nz0
            px, py, pz = ox, oy, oz
            hit = True
        if hit:
            x[p, 0], x[p, 1], x[p, 2] = px, py, pz
            v[p, 0], v[p, 1], v[p, 2] = vx, vy, vz
            hits[p] += 1
