"""Signed-distance grids of meshes, mesh boundary samples and the SDF safety net."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from coffeesim.geometry.sampling import collider_samples, surface_samples
from coffeesim.geometry.sdf import SignedDistanceGrid
from coffeesim.geometry.walls import tank_wall
from coffeesim.sph.safety_net import SafetyNet, sdf_push_out

S = 0.0015  # particle spacing [m]
CELL = S / 2
BAND = 4 * S
MARGIN = 0.1 * S

# A cup: 3 mm walls, 3 mm bottom, axis along z, revolved from a closed profile.
R_IN, R_OUT, HEIGHT, BOTTOM = 0.037, 0.040, 0.1, 0.003


def cup_mesh(sections: int = 96) -> trimesh.Trimesh:
    profile = [[0, 0], [R_OUT, 0], [R_OUT, HEIGHT], [R_IN, HEIGHT], [R_IN, BOTTOM], [0, BOTTOM]]
    return trimesh.creation.revolve(np.array([*profile, [0, 0]]), sections=sections)


@pytest.fixture(scope="module")
def cup():
    m = cup_mesh()
    return m, SignedDistanceGrid.from_mesh(m.vertices, m.faces, CELL, BAND, closed=True)


def square(half: float = 0.1) -> trimesh.Trimesh:
    v = [[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]]
    return trimesh.Trimesh(v, [[0, 1, 2], [0, 2, 3]], process=False)


@pytest.fixture(scope="module")
def sheet():
    """An open square sheet at z = 0 as a shell one spacing thick, its grid bounded (with a
    node plane on the sheet, where the distance has its kink)."""
    m = square()
    bounds = ([-0.06, -0.06, -12 * CELL], [0.06, 0.06, 12 * CELL])
    grid = SignedDistanceGrid.from_mesh(m.vertices, m.faces, CELL, BAND, False, S, bounds)
    return m, grid


def nodes(grid: SignedDistanceGrid) -> np.ndarray:
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"), -1)
    return grid.origin + idx.reshape(-1, 3) * grid.cell


def box_distance(p: np.ndarray, half) -> np.ndarray:
    q = np.abs(p) - np.asarray(half)
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0)


def cup_side(p: np.ndarray) -> np.ndarray:
    """1 in the cup's cavity, 0 elsewhere outside the solid (for points outside the solid)."""
    return ((np.hypot(p[:, 0], p[:, 1]) < R_IN) & (p[:, 2] > BOTTOM)).astype(int)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = np.einsum("ij,ij->i", a, b) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


# -- the grid ---------------------------------------------------------------------------------
def test_sphere_distance_sign_and_gradient():
    r = 0.03
    m = trimesh.creation.icosphere(subdivisions=4, radius=r)
    chord = r - np.linalg.norm(m.triangles_center, axis=1).min()  # the mesh lies inside by this
    grid = SignedDistanceGrid.from_mesh(m.vertices, m.faces, 0.001, 0.006, closed=True)
    p = nodes(grid)
    exact = np.linalg.norm(p, axis=1) - r
    v = grid.values.reshape(-1)
    near = np.abs(exact) < grid.band - chord
    assert np.abs(v[near] - exact[near]).max() <= chord + 1e-6  # nodes: exact mesh distances
    far = np.abs(exact) > grid.band + chord
    assert np.array_equal(
        v[far], np.where(exact[far] < 0, -grid.band, grid.band).astype(np.float32)
    )
    rng = np.random.default_rng(0)
    q = rng.uniform(-0.04, 0.04, (20000, 3))
    e = np.linalg.norm(q, axis=1) - r
    q, e = q[np.abs(e) < 0.005], e[np.abs(e) < 0.005]
    d, g = grid.sample(q)
    assert np.abs(d - e).max() < 0.5 * grid.cell + chord
    assert np.array_equal(grid.inside(q), d < 0)
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0)
    assert angle_deg(g, q).max() < 10.0  # outward, along the radius


def test_box_distance_is_exact_at_the_nodes():
    half = np.array([0.02, 0.015, 0.025])
    m = trimesh.creation.box(extents=2 * half)
    grid = SignedDistanceGrid.from_mesh(m.vertices, m.faces, 0.001, 0.005, closed=True)
    p = nodes(grid)
    exact = box_distance(p, half)
    v = grid.values.reshape(-1).astype(np.float64)
    near = np.abs(exact) < grid.band
    assert np.abs(v[near] - exact[near]).max() < 1e-6  # float32 rounding only
    assert np.all(np.sign(v[~near]) == np.sign(exact[~near]))
    # Trilinear look-ups near the faces (away from edges) are exact too, gradient = normal.
    rng = np.random.default_rng(1)
    q = rng.uniform(-0.8, 0.8, (3000, 3)) * half
    axis = rng.integers(0, 3, len(q))
    depth = rng.uniform(-0.003, 0.003, len(q))
    q[np.arange(len(q)), axis] = half[axis] + depth
    d, g = grid.sample(q)
    assert np.abs(d - depth).max() < 1e-6
    assert np.allclose(g, np.eye(3)[axis], atol=1e-5)
    # Wound inside out: the same solid.
    flipped = SignedDistanceGrid.from_mesh(m.vertices, m.faces[:, ::-1], 0.001, 0.005, True)
    assert np.allclose(flipped.values, grid.values, rtol=0, atol=1e-8)


def test_thin_cup_cavity_wall_and_outside(cup):
    _, grid = cup
    # (radius, height) probes: cavity near the wall, the wall, the bottom, outside, and the
    # cavity centre, 37 mm from any wall: beyond the band, signed by the far-field labelling.
    probes = {
        "cavity": ([R_IN - 0.001, 0.05], +1),
        "wall": ([0.5 * (R_IN + R_OUT), 0.05], -1),
        "wall near rim": ([0.5 * (R_IN + R_OUT), HEIGHT - 0.0005], -1),
        "bottom": ([0.01, 0.5 * BOTTOM], -1),
        "outside": ([R_OUT + 0.001, 0.05], +1),
        "over the rim": ([0.5 * (R_IN + R_OUT), HEIGHT + 0.001], +1),
        "below": ([0.01, -0.001], +1),
        "cavity centre": ([0.0, 0.05], +1),
    }
    for name, ((r, z), sign) in probes.items():
        d = grid.distance([[r, 0.0, z]])[0]
        assert np.sign(d) == sign, (name, d)
    assert grid.distance([[0.0, 0.0, 0.05]])[0] == pytest.approx(grid.band)
    # Mid-wall the trilinear look-up cuts the ridge of the distance field (by up to half a cell).
    mid = grid.distance([[0.5 * (R_IN + R_OUT), 0.0, 0.05]])[0]
    assert -0.0015 - 1e-5 < mid < -0.0015 + 0.5 * CELL
    # Every node agrees with the cup's analytic sign (the node values are exact distances to
    # the 96-gon, within the band).
    p = nodes(grid)
    r = np.hypot(p[:, 0], p[:, 1])
    solid = ((r <= R_OUT) & (p[:, 2] >= 0) & (p[:, 2] <= HEIGHT)) & ~(
        (r < R_IN) & (p[:, 2] > BOTTOM)
    )
    v = grid.values.reshape(-1)
    clear = np.abs(v) > 0.0003  # away from the surface, where the polygon and circle differ
    assert np.array_equal((v < 0)[clear], solid[clear])


def test_open_shell_is_negative_within_half_its_thickness(sheet):
    _, grid = sheet
    z = np.linspace(-0.004, 0.004, 81)
    p = np.column_stack([np.full_like(z, 0.0123), np.full_like(z, -0.0071), z])
    d = grid.distance(p)
    assert np.allclose(d, np.abs(z) - S / 2, rtol=0, atol=1e-6)
    assert np.array_equal(d < 0, np.abs(z) < S / 2 - 1e-9)
    # An open cylinder side (no caps): negative within the shell, positive on both sides.
    c = trimesh.creation.cylinder(radius=0.02, height=0.04, sections=64)
    keep = np.abs(c.face_normals[:, 2]) < 0.5
    g = SignedDistanceGrid.from_mesh(c.vertices, c.faces[keep], CELL, BAND, False, S)
    r = np.array([0.016, 0.0196, 0.0200, 0.0204, 0.024])
    d = g.distance(np.column_stack([r, np.zeros_like(r), np.zeros_like(r)]))
    assert list(np.sign(d)) == [1, -1, -1, -1, 1]
    assert d[[0, 4]] == pytest.approx([0.004 - S / 2, 0.004 - S / 2], abs=2e-4)


def test_grid_size_guard_and_outside_lookups():
    m = trimesh.creation.box(extents=(0.4, 0.4, 0.4))
    with pytest.raises(ValueError, match="use a cell of at least"):
        SignedDistanceGrid.from_mesh(m.vertices, m.faces, 0.0005, 0.005, True)
    # Bounds restrict the grid to where liquid goes: one corner region of a big box.
    bounds = ([0.15, 0.15, 0.15], [0.25, 0.25, 0.25])
    g = SignedDistanceGrid.from_mesh(m.vertices, m.faces, 0.0015, 0.006, True, bounds=bounds)
    assert np.all(g.origin == 0.15) and np.all(g.upper >= 0.25 - 1e-12)
    d = g.distance([[0.19, 0.19, 0.19], [0.203, 0.19, 0.19], [0.5, 0.5, 0.5], [0.0, 0.0, 0.0]])
    assert d[:2] == pytest.approx([-0.006, 0.003], abs=1e-6)
    assert d[2] == g.band and d[3] == g.band  # outside the grid: far outside, by definition


# -- samples ----------------------------------------------------------------------------------
def test_surface_samples_are_even_and_deterministic():
    m = trimesh.creation.icosphere(subdivisions=3, radius=0.03)
    p, n = surface_samples(m.vertices, m.faces, S, seed=3)
    assert m.area / len(p) / S**2 == pytest.approx(1.0, rel=0.15)
    nearest, _ = cKDTree(p).query(p, 2)
    assert nearest[:, 1].min() >= 0.75 * S
    assert angle_deg(n, p).max() < 10.0  # outward face normals
    p2, n2 = surface_samples(m.vertices, m.faces, S, seed=3)
    assert np.array_equal(p, p2) and np.array_equal(n, n2)
    assert not np.array_equal(p, surface_samples(m.vertices, m.faces, S, seed=4)[0])


def test_collider_samples_closed_cube_at_the_offset():
    half = 0.02
    m = trimesh.creation.box(extents=(2 * half,) * 3)
    offset = 0.6 * S
    x = collider_samples(m.vertices, m.faces, S, offset, closed=True)
    depth = -box_distance(x, (half,) * 3)
    assert depth.min() > 0.9 * offset and depth.max() < 1.1 * offset  # edges included
    assert len(x) * S**2 / m.area == pytest.approx(1.0, rel=0.3)


def test_collider_samples_thin_wall_layers_stay_apart_inside_the_wall():
    t = 0.002  # thinner than 2 offsets
    m = trimesh.creation.box(extents=(0.03, 0.03, t))
    offset = 0.7 * S
    x = collider_samples(m.vertices, m.faces, S, offset, closed=True)
    assert np.all(box_distance(x, (0.015, 0.015, t / 2)) < 0)
    face = x[(np.abs(x[:, 0]) < 0.012) & (np.abs(x[:, 1]) < 0.012)]
    # 0.45 t deep from either face: 0.05 t from the middle, never across it.
    assert np.allclose(np.abs(face[:, 2]), 0.05 * t, atol=1e-7)
    top, bottom = (face[:, 2] > 0).sum(), (face[:, 2] < 0).sum()
    assert top == pytest.approx(bottom, rel=0.15)


def test_collider_samples_cup_and_open_shell(cup):
    m, grid = cup
    offset = 0.6 * S
    x = collider_samples(m.vertices, m.faces, S, offset, closed=True)
    d = grid.distance(x)
    assert d.max() < 0 and np.median(d) == pytest.approx(-offset, abs=0.1 * offset)
    assert len(x) * S**2 / m.area == pytest.approx(1.0, rel=0.3)
    sq = square(0.02)
    y = collider_samples(sq.vertices, sq.faces, S, offset, closed=False, shell_thickness=S)
    assert np.allclose(np.abs(y[:, 2]), S / 2 + offset)
    assert (y[:, 2] > 0).sum() == (y[:, 2] < 0).sum() == len(y) // 2
    assert len(y) / 2 * S**2 / sq.area == pytest.approx(1.0, rel=0.3)


# -- the safety net ---------------------------------------------------------------------------
def throw(grid, x, rng, steps, max_step, restitution=0.0):
    """Random steps of up to max_step [m] through the net, x (n, 3) changed in place; yields
    (x, v, hits) after each."""
    for _ in range(steps):
        d = rng.normal(size=x.shape)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        v = d * rng.uniform(0.0, max_step, (len(x), 1))  # dt = 1 s
        x_old = x.copy()
        x += v
        hits = np.zeros(len(x), dtype=np.int64)
        sdf_push_out(grid, x_old, x, v, MARGIN, restitution, hits)
        yield x, v, hits


def cup_particles(n, seed):
    rng = np.random.default_rng(seed)
    inner = rng.random(n) < 0.5
    r = np.where(
        inner,
        rng.uniform(R_IN - 0.004, R_IN - MARGIN, n),
        rng.uniform(R_OUT + MARGIN, R_OUT + 0.004, n),
    )
    phi = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), rng.uniform(0.03, 0.07, n)]), rng


def test_safety_net_keeps_particles_out_of_a_thin_cup_wall(cup):
    _, grid = cup
    x, rng = cup_particles(20000, 0)
    side = cup_side(x)
    hits_total = 0
    for _, v, hits in throw(grid, x, rng, 40, 0.4 * S):
        d, n = grid.sample(x)
        assert d.min() >= 0.0
        assert np.array_equal(cup_side(x), side)  # nothing went through the wall
        hit = hits > 0
        hits_total += hit.sum()
        assert np.all(d[hit] > 0.9 * MARGIN)
        # The velocity into the wall is gone (up to the wall's curvature over one push).
        vn = np.einsum("ij,ij->i", v[hit], n[hit])
        assert vn.min() > -0.05 * np.linalg.norm(v[hit], axis=1).max()
    assert hits_total > 5000
    # Runaway steps of up to 5 spacings (more than the wall is thick): still never through.
    free = np.zeros(len(x), dtype=bool)
    for _ in throw(grid, x, rng, 20, 5 * S):
        assert grid.distance(x).min() >= 0.0
        free |= x[:, 2] > HEIGHT - 0.003  # over the rim, a particle may change sides
        assert np.array_equal(cup_side(x)[~free], side[~free])


def test_safety_net_keeps_sides_of_an_open_shell(sheet):
    _, grid = sheet
    rng = np.random.default_rng(2)
    n = 20000
    z = rng.choice([-1.0, 1.0], n) * rng.uniform(S / 2 + MARGIN, 0.004, n)
    x = np.column_stack([rng.uniform(-0.02, 0.02, (n, 2)), z])
    side = np.sign(z)
    for max_step in (0.4 * S, 5 * S):
        for _, v, hits in throw(grid, x, rng, 20, max_step, restitution=0.5):
            assert grid.distance(x).min() >= 0.0
            assert np.array_equal(np.sign(x[:, 2]), side)
            hit = hits > 0
            assert hit.sum() > 100
            assert np.all(v[hit, 2] * side[hit] >= 0.0)  # reflected: away from the sheet


def test_safety_net_is_deterministic(cup):
    _, grid = cup
    runs = []
    for _ in range(2):
        x, rng = cup_particles(5000, 7)
        for _, v, _ in throw(grid, x, rng, 10, 2 * S):
            last_v = v
        runs.append((x.copy(), last_v.copy()))  # x moves in place
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


def test_safety_net_with_boxes_and_sdfs_together(cup):
    _, grid = cup
    lo, hi = np.array([-0.06, -0.06, 0.0]), np.array([0.06, 0.06, 0.12])
    tank = tank_wall(lo, hi, False, S, 0.6 * S, 0.0, 0.0)  # closed: 6 walls
    net = SafetyNet(tank.solid_lo, tank.solid_hi, np.zeros(len(tank.solid_lo)), MARGIN,
                    sdfs=[(grid, 0.0)])  # fmt: skip
    probes = np.array([
        [0.0, 0.0, 0.05],  # cavity
        [0.0385, 0.0, 0.05],  # in the cup wall
        [0.05, 0.0, -0.001],  # in the tank floor
        [0.0, 0.0, 0.0015],  # in the cup bottom and above the tank floor
        [0.05, 0.0, 0.05],  # beside the cup
    ])  # fmt: skip
    assert net.inside_count(probes) == 3
    rng = np.random.default_rng(5)
    n = 20000
    x = rng.uniform(lo + 0.001, hi - [0.001, 0.001, 0.02], (n, 3))
    x = x[grid.distance(x) > MARGIN]
    side = cup_side(x)
    total = 0
    for _ in range(30):
        v = rng.normal(0.0, 0.4 * S, x.shape)
        x_old = x.copy()
        x += v
        total += net.apply(x_old, x, v)
        assert net.inside_count(x) == 0
        assert np.all((x >= lo + MARGIN - 1e-12) & (x <= hi - MARGIN + 1e-12))
    assert total > 1000
    assert np.array_equal(cup_side(x)[x[:, 2] < HEIGHT - 0.01], side[x[:, 2] < HEIGHT - 0.01])


# -- plain Python -----------------------------------------------------------------------------
TINY = """
import json, sys
import numpy as np
import trimesh
from coffeesim.geometry.sampling import collider_samples
from coffeesim.geometry.sdf import SignedDistanceGrid
from coffeesim.sph.safety_net import sdf_push_out

m = trimesh.creation.box(extents=(0.01, 0.008, 0.006))
g = SignedDistanceGrid.from_mesh(m.vertices, m.faces, 0.001, 0.003, True)
s = SignedDistanceGrid.from_mesh(m.vertices, m.faces[:4], 0.001, 0.003, False, 0.002)
x = collider_samples(m.vertices, m.faces, 0.002, 0.001, True)
rng = np.random.default_rng(0)
p = rng.uniform(-0.008, 0.008, (200, 3))
p = p[g.distance(p) > 0.0002]
for _ in range(5):
    v = rng.normal(0.0, 0.002, p.shape)
    old = p.copy()
    p += v
    hits = np.zeros(len(p), dtype=np.int64)
    sdf_push_out(g, old, p, v, 0.0002, 0.3, hits)
json.dump({"g": g.values.tolist(), "s": s.values.tolist(), "x": x.tolist(), "p": p.tolist(),
           "hits": int(hits.sum())}, sys.stdout)
"""


def test_plain_python_matches_compiled():
    results = []
    for jit in ("1", "0"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=jit)
        out = subprocess.run([sys.executable, "-c", TINY], check=True, env=env,
                             capture_output=True, text=True, timeout=300)  # fmt: skip
        results.append(json.loads(out.stdout))
    a, b = results
    assert a["hits"] == b["hits"] > 0
    for key in ("g", "s", "x", "p"):
        assert np.allclose(a[key], b[key], rtol=0, atol=1e-9), key
