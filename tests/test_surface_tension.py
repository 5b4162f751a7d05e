"""Akinci et al. (2013) surface tension and adhesion (sph/surface_tension_akinci2013.py).

- The cohesion spline C and the adhesion kernel A as printed in the paper.
- Cohesion and curvature conserve momentum; the solvers pick the model (classic keeps the
  colour field) and its time-step limit.
- A block of liquid in zero gravity rounds up without flying apart or collapsing.
- Calibration: a droplet's l = 2 oscillation period within 15 % of Rayleigh's.
- Adhesion: a drop on a wall spreads wider than without it, to below 90 degrees.
- The same start gives identical results.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from coffeesim.sph import surface_tension_akinci2013_kernels
from coffeesim.sph.boundary_akinci2012 import BoundaryParticles, wall_offset
from coffeesim.sph.classic import Classic
from coffeesim.sph.dfsph import DFSPH
from coffeesim.sph.safety_net import SafetyNet
from coffeesim.sph.solver import FluidParameters
from coffeesim.sph.state import ParticleState
from coffeesim.sph.surface_tension_akinci2013 import (
    ADHESION_RATIO,
    AkinciSurfaceTension,
    cohesion_coefficients,
    time_step_limit,
)
from coffeesim.sph.wcsph import WCSPH

WATER = {"rest_density": 998.21, "viscosity": 1.0016e-3, "surface_tension": 0.07274}
COFFEE = {"rest_density": 988.0, "viscosity": 0.49e-3, "surface_tension": 0.060}
H = 0.002


def C(r, h=H):
    return surface_tension_akinci2013_kernels.akinci_cohesion_w(r, h)


def A(r, h=H):
    return surface_tension_akinci2013_kernels.akinci_adhesion_w(r, h)


def test_cohesion_spline_as_printed():
    k = 32.0 / (math.pi * H**9)
    assert C(0.75 * H) == pytest.approx(k * (0.25 * H) ** 3 * (0.75 * H) ** 3, rel=1e-12)
    assert C(0.25 * H) == pytest.approx(
        k * (2.0 * (0.75 * H) ** 3 * (0.25 * H) ** 3 - H**6 / 64.0), rel=1e-12
    )
    # Continuous at h/2, where both branches give 32/(pi h^9) h^6/64 = 1/(2 pi h^3).
    assert C(0.5 * H) == pytest.approx(1.0 / (2.0 * math.pi * H**3), rel=1e-12)
    assert C(0.5 * H * (1 + 1e-9)) == pytest.approx(C(0.5 * H), rel=1e-6)
    assert C(0.5 * H * (1 - 1e-9)) == pytest.approx(C(0.5 * H), rel=1e-6)
    assert C(H) == 0.0 and C(1.5 * H) == 0.0
    # Repulsive close in: zero where 2 (h-r)^3 r^3 = h^6/64, u (1 - u) = 128^(-1/3).
    u0 = 0.5 - math.sqrt(0.25 - 128.0 ** (-1.0 / 3.0))
    assert C(0.99 * u0 * H) < 0.0 < C(1.01 * u0 * H)


def test_adhesion_kernel_as_printed():
    k = 0.007 / H**3.25
    r = 0.75 * H
    assert A(r) == pytest.approx(k * (-4.0 * r * r / H + 6.0 * r - 2.0 * H) ** 0.25, rel=1e-12)
    assert A(0.6 * H) == pytest.approx(k * (0.16 * H) ** 0.25, rel=1e-12)
    assert A(0.0) == 0.0 and A(0.3 * H) == 0.0 and A(0.5 * H) == 0.0
    assert A(H) == 0.0 and A(1.2 * H) == 0.0
    assert A(0.5 * H * (1 + 1e-10)) < 1e-2 * A(0.75 * H)  # continuous, steeply (power 1/4)


# ---------------------------------------------------------------------------------------------
# Set-ups


def make(x, spacing, liquid=WATER, solver=DFSPH, gravity=(0.0, 0.0, 0.0), walls=(),
         solid=None):  # fmt: skip
    """A solver and a state of particles at x [m] (at rest), optional wall patches."""
    h = 2.0 * spacing
    params = FluidParameters(spacing=spacing, h=h, gravity=gravity, expected_speed=0.3, **liquid)
    boundary = BoundaryParticles(list(walls), h, liquid["rest_density"])
    lo, hi = solid if solid is not None else (np.zeros((0, 3)), np.zeros((0, 3)))
    net = SafetyNet(lo, hi, np.full(len(lo), 0.1), 0.1 * spacing)
    sol = solver(params, boundary, net)
    n = len(x)
    state = ParticleState(
        x=np.array(x, dtype=np.float64), v=np.zeros((n, 3)), mass=np.full(n, sol.particle_mass()),
        density=np.full(n, liquid["rest_density"]), id=np.arange(n),
    )  # fmt: skip
    return sol, state


def lattice_sphere(radius, spacing):
    n = math.ceil(radius / spacing) + 1
    a = np.arange(-n, n + 1) * spacing
    g = np.stack(np.meshgrid(a, a, a, indexing="ij"), -1).reshape(-1, 3)
    return g[np.linalg.norm(g, axis=1) <= radius + 1e-9 * spacing]


def block(nx, ny, nz, spacing):
    axes = [(np.arange(n) - (n - 1) / 2) * spacing for n in (nx, ny, nz)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)


def run(sol, state, duration):
    t = 0.0
    while t < duration - 1e-12:
        t += sol.step(state, duration - t).dt


def elongation(x):
    """sqrt of the largest over the smallest principal second moment [-] (1 for a sphere)."""
    ev = np.linalg.eigvalsh(np.cov((x - x.mean(axis=0)).T))
    return math.sqrt(ev[-1] / ev[0])


# ---------------------------------------------------------------------------------------------
# Forces and wiring


def test_cohesion_and_curvature_conserve_momentum():
    """Random blob, no walls: sum_i m_i a_i vanishes to round-off."""
    rng = np.random.default_rng(3)
    s = 0.001
    x = rng.uniform(-4 * s, 4 * s, (400, 3))
    sol, state = make(x, s)
    sol.compute_density(state)
    acc = np.zeros_like(x)
    nb = sol.neighbours(state)
    sol.akinci = AkinciSurfaceTension.from_surface_tension(0.07274, 998.21, s, 2 * s)
    sol.akinci.add_acceleration(state["x"], state["mass"], state["density"], nb, sol.boundary, acc)
    f = state["mass"][:, None] * acc
    assert np.abs(f).sum() > 0.0
    assert np.abs(f.sum(axis=0)).max() < 1e-12 * np.abs(f).sum()


def test_solvers_use_their_model_and_time_step_limit():
    s = 0.001
    x = block(4, 4, 4, s)
    for cls in (DFSPH, WCSPH):
        assert cls.surface_tension_model == "akinci2013"
        sol, state = make(x, s, solver=cls)
        sol.compute_density(state)
        acc = sol.non_pressure_acceleration(state)
        gamma, gamma_n = cohesion_coefficients(0.07274, 998.21, 2 * s, cls.name)
        assert sol.akinci.gamma == gamma and sol.akinci.gamma_n == gamma_n
        assert sol.akinci.beta == ADHESION_RATIO * gamma
        assert np.abs(acc).max() > 0.0
        dt, limit = sol.time_step(state, math.inf, sound=False)
        assert limit == "surface_tension"
        assert dt == time_step_limit(0.07274, 998.21, 2 * s)
    assert Classic.surface_tension_model == "colour_field"
    # The shared liquid: a WCSPH gamma below the DFSPH one (see the module docstring).
    assert (
        cohesion_coefficients(0.06, 988.0, H, "wcsph")[0]
        < cohesion_coefficients(0.06, 988.0, H, "dfsph")[0]
    )


def test_block_in_zero_gravity_rounds_up():
    """A 12 x 6 x 6 block of water at 1 mm becomes a round drop within 0.1 s (about one
    Rayleigh period), all particles bound, density within 2 % of rest."""
    s = 0.001
    sol, state = make(block(12, 6, 6, s), s)
    start = elongation(state["x"])
    run(sol, state, 0.1)
    x = state["x"]
    assert start == pytest.approx(math.sqrt(143 / 35), rel=1e-9)  # (12^2 - 1) / (6^2 - 1)
    assert elongation(x) < 1.3
    radius = (3 * len(x) / (4 * math.pi)) ** (1 / 3) * s
    assert np.linalg.norm(x - x.mean(axis=0), axis=1).max() < 1.5 * radius
    rho = sol.compute_density(state) / WATER["rest_density"]
    inner = np.linalg.norm(x - x.mean(axis=0), axis=1) < radius - 2 * s
    assert abs(np.median(rho) - 1.0) < 0.02
    assert np.abs(rho[inner] - 1.0).max() < 0.02


def test_same_start_gives_identical_results():
    s = 0.001
    runs = []
    for _ in range(2):
        rng = np.random.default_rng(5)
        sol, state = make(block(6, 6, 6, s) + rng.normal(0, 0.05 * s, (216, 3)), s)
        run(sol, state, 0.01)
        runs.append((state["x"].copy(), state["v"].copy()))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


# ---------------------------------------------------------------------------------------------
# Calibration and adhesion (each a few seconds)


def fit_period(t, d, guess):
    """Period [s] of a damped sine + offset fitted to d(t) (grid search in omega and decay)."""
    best = (math.inf, guess)
    for period in np.linspace(0.5, 2.0, 301) * guess:
        w = 2.0 * math.pi / period
        for tau in np.geomspace(0.1, 10.0, 15) * guess:
            e = np.exp(-t / tau)
            m = np.column_stack([e * np.sin(w * t), e * np.cos(w * t), np.ones_like(t)])
            coef = np.linalg.lstsq(m, d, rcond=None)[0]
            r = float(((m @ coef - d) ** 2).sum())
            if r < best[0]:
                best = (r, period)
    return best[1]


@pytest.mark.slow
def test_droplet_oscillates_with_rayleighs_period():
    """Water droplet of R = 6 spacings at 1 mm, zero gravity, DFSPH: settled for one period,
    then started in the l = 2 mode (velocity 35 % of R omega). The fitted period is within
    15 % of Rayleigh's 2 pi / sqrt(8 sigma / (rho R^3)) (the module docstring has the
    calibration: 0.94-1.03 at 1 mm, 0.91-1.03 at 0.5 and 2 mm)."""
    s = 0.001
    sol, state = make(lattice_sphere(6 * s, s), s)
    n = len(state)
    radius = (3 * n / (4 * math.pi)) ** (1 / 3) * s
    omega = math.sqrt(8 * WATER["surface_tension"] / (WATER["rest_density"] * radius**3))
    period = 2 * math.pi / omega
    t = 0.0
    while t < period:
        t += sol.step(state, math.inf).dt
        state["v"][:] *= 0.8

    def deformation():
        x = state["x"] - state["x"].mean(axis=0)
        m2 = (x * x).mean(axis=0)
        return m2[2] - 0.5 * (m2[0] + m2[1])

    d0 = deformation()
    x = state["x"] - state["x"].mean(axis=0)
    state["v"][:] = x * np.array([-0.5, -0.5, 1.0]) * (0.35 * omega)
    t = 0.0
    ts, ds = [], []
    while t < 2.5 * period:
        t += sol.step(state, math.inf).dt
        ts.append(t)
        ds.append(deformation() - d0)
    measured = fit_period(np.array(ts), np.array(ds), period)
    assert measured == pytest.approx(period, rel=0.15)


def sessile_drop(ratio, spacing=0.0005, radius_spacings=4, duration=0.1):
    """A coffee drop placed on a flat wall (gravity on): (footprint radius, contact angle)."""
    s = spacing
    h = 2 * s
    half = (radius_spacings + 14) * s
    a = np.arange(-half, half + 1e-12, s)
    gx, gz = np.meshgrid(a, a, indexing="ij")
    floor = np.column_stack([gx.ravel(), np.full(gx.size, -wall_offset(s, h)), gz.ravel()])
    x = lattice_sphere(radius_spacings * s, s)
    x[:, 1] += radius_spacings * s + 0.5 * s + 1e-9
    solid = (np.array([[-half, -4 * s, -half]]), np.array([[half, 0.0, half]]))
    sol, state = make(x, s, COFFEE, gravity=(0.0, -9.81, 0.0), walls=[(floor, 1.0)], solid=solid)
    sol.akinci = AkinciSurfaceTension.from_surface_tension(
        COFFEE["surface_tension"], COFFEE["rest_density"], s, h, adhesion_ratio=ratio
    )
    run(sol, state, duration)
    x = state["x"]
    assert (x[:, 1] > 0.0).all()
    footprint = math.sqrt((x[:, 1] < 0.6 * s).sum() * s * s / math.pi)
    # The spherical cap of the drop's volume on that footprint: V = pi H (3 a^2 + H^2) / 6.
    volume = len(x) * s**3
    lo, hi = 0.0, 10 * footprint
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (
            (mid, hi) if math.pi * mid * (3 * footprint**2 + mid**2) / 6 < volume else (lo, mid)
        )
    return footprint, math.degrees(2 * math.atan(lo / footprint))


@pytest.mark.slow
def test_adhesion_wets_the_wall():
    """A 2 mm coffee drop on a flat wall: with the default beta its footprint is at least 1.3
    times that of beta = 0 and it meets the wall at 30-80 degrees (beta = 0 beads: > 100)."""
    dry, dry_angle = sessile_drop(0.0)
    wet, wet_angle = sessile_drop(ADHESION_RATIO)
    assert dry_angle > 100.0
    assert wet > 1.3 * dry
    assert 30.0 < wet_angle < 80.0
