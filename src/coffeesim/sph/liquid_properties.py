"""How a liquid's density and viscosity change with its temperature.

Temperature laws (each liquid's preset values hold at its preset temperature T_ref):
- density follows water's thermal expansion, rho(T) = rho_ref rho_w(T)/rho_w(T_ref), with
  rho_w of Tanaka et al. (2001), Metrologia 38, 301 (0-40 °C; within 0.02 % of IAPWS-95 up to
  90 °C). For milk this is an estimate (its fat expands a little more than water);
- viscosity follows an Arrhenius law mu ∝ exp(E/(R T)) where the preset gives E/R (milk,
  skimmed milk, cream: 2721.5 K, the fit of Bakshi & Smith 1984, J. Dairy Sci. 67, 1157,
  measured 0-80 °C), else water's ratio mu_w(T)/mu_w(T_ref) with the Vogel equation
  mu_w = 2.414e-5 Pa s 10^(247.8 K/(T - 140 K)) (within 2 % of IAPWS 2008 over 0-100 °C);
- conductivity and heat capacity are taken constant (water's change by 8 % and 1 % over
  20-90 °C).
"""

import numpy as np

KELVIN = 273.15
"""0 °C in K."""


def water_density(t_celsius):
    """Density of air-free water at 101.325 kPa [kg/m^3], Tanaka et al. (2001) eq. 1."""
    t = np.asarray(t_celsius, dtype=np.float64)
    a1, a2, a3, a4, a5 = -3.983035, 301.797, 522528.9, 69.34881, 999.974950
    return a5 * (1.0 - (t + a1) ** 2 * (t + a2) / (a3 * (t + a4)))


def water_viscosity(t_celsius):
    """Dynamic viscosity of water [Pa s], Vogel equation 2.414e-5 10^(247.8/(T - 140)), T in K."""
    t = np.asarray(t_celsius, dtype=np.float64) + KELVIN
    return 2.414e-5 * 10.0 ** (247.8 / (t - 140.0))


def density_at(density_ref: float, t_ref: float, t_celsius):
    """A liquid's rest density [kg/m^3] at t_celsius, from its value at t_ref (water-like)."""
    return density_ref * water_density(t_celsius) / water_density(t_ref)


def viscosity_at(viscosity_ref: float, t_ref: float, activation: float | None, t_celsius):
    """A liquid's dynamic viscosity [Pa s] at t_celsius from its value at t_ref: Arrhenius with
    E/R = activation [K] when given, else water's ratio."""
    t = np.asarray(t_celsius, dtype=np.float64)
    if activation is not None:
        return viscosity_ref * np.exp(activation * (1.0 / (t + KELVIN) - 1.0 / (t_ref + KELVIN)))
    return viscosity_ref * water_viscosity(t) / water_viscosity(t_ref)
