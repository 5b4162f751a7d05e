"""The pour emitter: lattice layers at the flow rate, independent of how time is stepped."""

import math

import numpy as np
import pytest

from coffeesim.scene import SceneError, loads_scene
from coffeesim.sph.emitter import Emitter, disc_lattice


@pytest.mark.parametrize(
    ("diameter", "spacing"), [(0.001, 0.002), (0.003, 0.0015), (0.004, 0.002), (0.02, 0.001)]
)
def test_disc_lattice_fills_the_disc(diameter, spacing):
    pts = disc_lattice(diameter, spacing)
    assert len(pts) >= 1
    assert np.all(np.hypot(pts[:, 0], pts[:, 1]) <= diameter / 2 + 1e-12) or len(pts) == 1
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    if len(pts) > 1:
        assert d.min() == pytest.approx(spacing)
    if diameter >= 10 * spacing:
        area = math.pi * diameter**2 / 4
        assert len(pts) * spacing**2 == pytest.approx(area, rel=0.1)


@pytest.mark.parametrize(
    ("flow", "diameter", "spacing", "start", "stop"),
    [
        (1e-6, 0.003, 0.0015, 0.0, 2.0),
        (2e-6, 0.004, 0.002, 0.5, 1.3),
        (5e-7, 0.002, 0.0015, 0.0, 3.0),
        (3e-5, 0.01, 0.002, 0.2, 0.7),
    ],
)
def test_emitted_volume_matches_flow_rate_times_time(flow, diameter, spacing, start, stop):
    e = Emitter((0, 0.1, 0), (0, -1, 0), diameter, flow, start, stop, spacing)
    rng = np.random.default_rng(0)
    t, count = 0.0, 0
    while t < stop + 0.1:
        dt = rng.uniform(1e-5, 2e-3)
        x, _, _ = e.emit(t, t + dt)
        count += len(x)
        t += dt
    volume = count * spacing**3
    assert volume == pytest.approx(flow * (stop - start), rel=0.02)
    assert count == e.layers_by(math.inf) * e.layer_size


def test_emission_does_not_depend_on_the_steps():
    """Emitting in one long step or in many short ones gives the same particles: moved on
    at the exit velocity to the same time, they coincide."""
    e = Emitter((0.01, 0.1, -0.02), (0.3, -1, 0.1), 0.004, 2e-6, 0.1, 0.6, 0.0015)
    end = 0.5
    coarse, _, times = e.emit(0.0, end)
    pieces = []
    for a in np.arange(0.0, end, 0.001):
        x, v, _ = e.emit(a, a + 0.001)
        pieces.append(x + v * (end - (a + 0.001)))
    fine = np.concatenate(pieces)
    assert len(coarse) == len(fine) == e.layers_by(end) * e.layer_size > 0
    np.testing.assert_allclose(fine, coarse, atol=1e-12)
    assert np.all((times > 0.1) & (times < end))


def test_layers_leave_one_spacing_apart_along_the_direction():
    s = 0.002
    direction = np.array([1.0, -2.0, 0.5])
    e = Emitter((0.0, 0.2, 0.0), direction, 0.006, 1e-6, 0.0, 1.0, s)
    x, v, _ = e.emit(0.0, 10 * e.interval)
    unit = direction / np.linalg.norm(direction)
    along = (x - e.position) @ unit
    layers = np.unique(np.round(along / s, 6))
    assert np.allclose(np.diff(layers), 1.0)
    assert along.min() >= 0 and along.min() <= s
    np.testing.assert_allclose(v, np.broadcast_to(e.speed * unit, v.shape))
    # across the stream the sites lie in the nozzle disc
    radial = (x - e.position) - along[:, None] * unit
    assert np.linalg.norm(radial, axis=1).max() <= 0.003 + 1e-12
    assert e.speed == pytest.approx(1e-6 / (e.layer_size * s * s))


def test_nothing_before_start_or_after_stop():
    e = Emitter((0, 0, 0), (0, -1, 0), 0.003, 1e-6, 1.0, 2.0, 0.0015)
    assert len(e.emit(0.0, 0.999)[0]) == 0
    assert len(e.emit(2.0, 5.0)[0]) == 0
    assert e.emitted_volume(0.5) == 0.0


POUR = """
[machine]
model = "none"
[[pour]]
{body}
"""


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ("stop = 1.0\nstart = 2.0", "stop"),
        ("position = [0, 0.1, 0]", "diameter"),
        ("position = [0, 0.1, 0]\ndiameter = 0.003\nspout = 1", "spout"),
        ("direction = [0, -1, 0]", "direction"),
        ("diameter = 0.003", "diameter"),
        ("position = [0, 0.1, 0]\ndiameter = 0.003\ndirection = [0, 0, 0]", "direction"),
        ("flow_rate = -1e-6", "flow_rate"),
        ("spout = 0", "spout"),
    ],
)
def test_bad_pours_name_the_key(body, key):
    with pytest.raises(SceneError) as err:
        loads_scene(POUR.format(body=body), source="pour.toml")
    assert "[[pour]]" in str(err.value) and key in str(err.value)
    assert str(err.value).startswith("pour.toml:")


def test_cup_and_machine_tables():
    scene = loads_scene(
        '[cup]\nmodel = "mug"\nposition = [0.1, 0, 0]\nrotation = [0, 90, 0]\n'
        '[machine]\nmodel = "drip"\nscale = 1.0\n[[pour]]\nflow_rate = 3e-6\nstop = 2.0\n'
    )
    assert scene.cup.model == "mug" and scene.cup.rotation == (0.0, 90.0, 0.0)
    assert scene.machine.model == "drip" and scene.machine.position is None
    assert scene.pour[0].flow_rate == 3e-6 and scene.pour[0].spout is None
    with pytest.raises(SceneError, match=r"\[cup\] scale"):
        loads_scene('[cup]\nmodel = "mug"\nscale = 0\n')
    with pytest.raises(SceneError, match=r"\[cup\] model"):
        loads_scene('[cup]\nmodel = ""\n')
