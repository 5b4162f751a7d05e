"""Contact-line friction (Blake 2006): films and drops on a dry wall are braked by the wetting
line; the bulk beside a wall keeps the liquid's own viscosity."""

import numpy as np
import pytest

from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from coffeesim.sph import contact_line_blake2006 as cl


def test_full_neighbourhood_counts_lattice_points_inside_the_support():
    assert cl.full_neighbourhood(2.0) == 27  # 1 + 6 + 12 + 8 (the 6 at exactly h have W = 0)
    assert cl.full_neighbourhood(1.5) == 19  # 1 + 6 + 12
    assert cl.full_neighbourhood(1.0) == 1  # a neighbour exactly at h does not count


def test_factor_ramps_from_the_wetting_line_to_the_bulk():
    full = cl.full_neighbourhood(2.0)
    lo, hi = cl.FILM_FRACTION
    counts = np.array([1, round(lo * full) - 1, round(0.5 * full), round(hi * full) + 1, full])
    ff_off = np.concatenate([[0], np.cumsum(counts)])
    f = cl.wall_friction_factors(ff_off, 2.0)
    z = cl.CONTACT_LINE_FRICTION
    assert f[0] == f[1] == z  # a lone drop, a film: all wetting line
    assert 1.0 < f[2] < z
    mid = 1.0 + (z - 1.0) * (hi - counts[2] / full) / (hi - lo)
    assert f[2] == pytest.approx(mid)
    assert f[3] == f[4] == 1.0  # bulk liquid


DROP = """
[simulation]
particle_spacing = 0.0015
duration = 0.4
fps = 200
[liquid]
preset = "espresso"
[table]
size = [0.2, 0.2]
[cup]
model = "espresso-cup"
position = [0.0, 0.0, 0.0]
[machine]
model = "none"
[[spawn]]
center = [-0.015, 0.085, 0.0002]
size = [0.003, 0.003, 0.003]
velocity = [0.0, -0.5, 0.0]
"""


def _highest_after_impact(tmp_path):
    from coffeesim.runfolder import open_cache

    Simulation(loads_scene(DROP)).run(tmp_path / "run")
    frames = list(open_cache(tmp_path / "run"))
    heights = np.array([f.positions[:, 1].mean() for f in frames])
    # The first landing: the lowest point before the drop (if ever) rises again.
    landed = int(np.argmax(np.diff(heights) > 0.0))
    return float(heights[landed:].max()), frames[-1]


def test_a_drop_on_the_dry_bowl_of_a_cup_does_not_skate_up_its_wall(tmp_path, monkeypatch):
    # Eight particles (a 3 mm drop) fall 6 cm onto the sloped bottom of a dry espresso cup
    # (its floor is 11 mm above the table, the rim 57 mm), 1.5 cm off its axis.
    high, last = _highest_after_impact(tmp_path / "a")
    print(f"drop climbs to {high * 1e3:.1f} mm")
    assert high < 0.02  # the floor is at 11 mm: it stays on the bottom
    assert (np.hypot(last.positions[:, 0], last.positions[:, 2]) < 0.0275).all()
    # Without the wetting line's friction the same drop slides across and far up the wall.
    monkeypatch.setattr(cl, "CONTACT_LINE_FRICTION", 1.0)
    free, _ = _highest_after_impact(tmp_path / "b")
    print(f"without contact-line friction: {free * 1e3:.1f} mm")
    assert free > high + 0.015
