"""Is the lattice the scenes fill a stable arrangement under pressure, for a kernel?
(benchmarks/lattice_stability.py; issue 16)"""

import numpy as np
import pytest

from benchmark_scripts import load_benchmark
from coffeesim.sph import smoothing

stability = load_benchmark("lattice_stability")
H = 2.0  # support [spacings]


def test_the_analysis_takes_the_solvers_cubic_spline():
    r = np.linspace(0.01, 1.2, 50) * H
    expected = [smoothing.cubic_dw(float(x), H) for x in r]
    np.testing.assert_allclose(stability.cubic_d1(r, H), expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("kernel", list(stability.KERNELS))
def test_second_derivatives_match_finite_differences(kernel):
    d1, d2 = stability.KERNELS[kernel]
    r = np.concatenate([np.linspace(0.02, 0.48, 12), np.linspace(0.52, 0.98, 12)]) * H
    e = 1e-6 * H
    np.testing.assert_allclose(d2(r, H), (d1(r + e, H) - d1(r - e, H)) / (2 * e), rtol=1e-5)


def test_the_cubic_spline_lattice_topples_by_its_zig_zag_mode():
    value, k, neighbours = stability.lowest_density_free_mode("cubic_spline", "sc", H, grid=9)
    assert neighbours == 26
    assert value < -0.1  # 14 % of |W''(0)| deep
    assert sorted(abs(k).round(2)) == [0.0, 1.0, 1.0]  # k = (pi, pi, 0) / spacing


def test_the_wendland_c2_lattice_is_stable():
    value, _, _ = stability.lowest_density_free_mode("wendland_c2", "sc", H, grid=9)
    assert value > 0.0
