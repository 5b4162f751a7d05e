"""The particle state: fields move together, and its version tells what is built from its
particles (the solver's neighbour lists) when to be rebuilt, with no call by hand."""

import numpy as np

from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from coffeesim.sph.state import ParticleState
from scenes import tank_toml

TANK = tank_toml(
    (0.1, 0.1, 0.1), (0.1, 0.06, 0.1),
    simulation={"particle_spacing": 0.01}, liquid={"preset": "water"},
)  # fmt: skip
"""10 x 10 x 10 cm tank, 6 cm of water at 1 cm spacing."""


def small_state(n=4, first_id=0):
    x = np.arange(3 * n, dtype=float).reshape(n, 3)
    return ParticleState(x=x, v=np.zeros((n, 3)), id=np.arange(first_id, first_id + n))


def test_fields_move_together_and_no_two_states_share_a_version():
    st = small_state()
    st.reorder(np.array([3, 2, 1, 0]))
    assert list(st["id"]) == [3, 2, 1, 0] and st["x"][0, 0] == 9.0
    st.keep(st["id"] != 2)
    st.append(small_state(2, first_id=10))
    st.place(st["id"] == 10, np.full(3, -1.0), np.ones(3))
    assert list(st["id"]) == [3, 1, 0, 10, 11]
    assert (st["x"][3] == -1.0).all() and (st["v"][3] == 1.0).all() and (st["v"][4] == 0).all()
    assert small_state().version != st.version


def test_a_state_version_is_new_after_each_of_reorder_keep_append_and_place():
    st = small_state()
    before = st.version
    for change in (
        lambda: st.reorder(np.arange(len(st))[::-1]),
        lambda: st.keep(np.ones(len(st), dtype=bool)),
        lambda: st.append(small_state(1, first_id=99)),
        lambda: st.place(np.array([0]), np.zeros(3), np.zeros(3)),
    ):
        change()
        assert st.version != before
        before = st.version
    st.ensure("temperature")  # a new field is no change of the particles
    assert st.version == before


def test_the_neighbour_lists_follow_the_state_without_a_call_by_hand():
    sim = Simulation(loads_scene(TANK))
    st, solver = sim.state, sim.solver
    nb = solver.neighbours(st)
    assert len(nb.ff_off) == len(st) + 1
    assert solver.neighbours(st) is nb and nb.version == st.version  # kept while unchanged
    st.keep(st["x"][:, 0] < 0.05)  # half the particles go
    nb = solver.neighbours(st)
    assert len(nb.ff_off) == len(st) + 1
    # Rebuilt for the half that is left: each particle's list is its neighbours among them.
    x, h = st["x"], solver.params.h
    within = [int((((x - p) ** 2).sum(axis=1) < h * h).sum()) for p in x]
    np.testing.assert_array_equal(np.diff(nb.ff_off), within)
    st.reorder(np.arange(len(st))[::-1])
    nb = solver.neighbours(st)
    first = nb.ff_idx[nb.ff_off[0] : nb.ff_off[1]]
    d = np.linalg.norm(st["x"][first] - st["x"][0], axis=1)
    assert (d < solver.params.h).all()  # the lists index the reordered particles
