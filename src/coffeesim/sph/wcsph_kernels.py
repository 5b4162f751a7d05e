"""Compiled loops of WCSPH (wcsph.py): Becker & Teschner (2007), "Weakly compressible SPH for
free surface flows", SCA 2007. Its pressure force is the shared one
(``kernels.pressure_velocity_update``)."""

from numba import njit, prange


@njit(cache=True, parallel=True)
def tait_pressure_over_rho2(rho, rho0, stiffness_b, exponent, out):
    """out_i = p_i / rho_i^2 with p = B ((rho/rho0)^gamma - 1), clamped at 0 (no tension)."""
    n = rho.shape[0]
    for i in prange(n):
        p = stiffness_b * ((rho[i] / rho0) ** exponent - 1.0)
        if p < 0.0:
            p = 0.0
        out[i] = p / (rho[i] * rho[i])
