"""The liquid surface from the particles (coffeesim.export.surface): closed meshes that keep
the particles' volume, kept out of the solids, without stray blobs, repeatable, and clear
errors for bad input."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numba
import numpy as np
import pytest
import trimesh

from coffeesim.export.surface import SurfaceSettings, reconstruct_surface
from coffeesim.geometry.cups import builtin_cup, cup_profile
from coffeesim.geometry.sampling import box_lattice, cavity_lattice
from coffeesim.geometry.solids import SceneObject
from coffeesim.runfolder import open_cache
from coffeesim.scene import loads_scene
from coffeesim.sim.simulation import Simulation
from scenes import half_full_espresso_cup

S = 0.002  # m, particle spacing of the synthetic cases


def sphere_lattice(radius: float, spacing: float, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    k = int(radius / spacing) + 1
    g = np.arange(-k, k + 1) * spacing
    p = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    return p[np.linalg.norm(p, axis=1) < radius] + np.asarray(centre)


def solid(name: str, mesh: trimesh.Trimesh, material: str = "ceramic") -> SceneObject:
    return SceneObject(
        name, name, material, np.asarray(mesh.vertices, dtype=np.float64),
        np.asarray(mesh.faces, dtype=np.int64),
    )  # fmt: skip


def depth_inside(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """How deep [m] each point lies inside the closed mesh (0 outside)."""
    out = np.zeros(len(points))
    inside = mesh.contains(points)
    if inside.any():
        _, d, _ = trimesh.proximity.closest_point(mesh, points[inside])
        out[inside] = d
    return out


# -- shape and volume ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, points",
    [
        ("block 8x8x8", box_lattice((0.0, 0.05, 0.0), (8 * S, 8 * S, 8 * S), S)),
        ("sphere r = 6 s", sphere_lattice(6 * S, S, (0.0, 0.05, 0.0))),
    ],
)
def test_lattice_gives_a_closed_outward_mesh_with_the_particles_volume(name, points):
    n = len(points)
    mesh = reconstruct_surface(points.astype(np.float32), S)
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.body_count == 1
    # The issue asks for 15 %; a lattice comes out within 5 % (measured 0.99-1.01).
    assert mesh.volume == pytest.approx(n * S**3, rel=0.05), name
    # Outward: the faces of a convex body face away from its centre.
    centre = points.mean(axis=0)
    facing = np.einsum("ij,ij->i", mesh.triangles_center - centre, mesh.face_normals)
    assert (facing > 0).mean() > 0.99
    # The surface is where the particles' volume ends: about s/2 beyond the outermost centres.
    lo, hi = mesh.bounds
    assert np.allclose(lo, points.min(axis=0) - 0.5 * S, atol=0.2 * S)
    assert np.allclose(hi, points.max(axis=0) + 0.5 * S, atol=0.2 * S)


def test_smoothing_keeps_the_volume_and_evens_the_surface():
    rng = np.random.default_rng(3)
    points = box_lattice((0.0, 0.05, 0.0), (10 * S, 6 * S, 10 * S), S)
    points = points + rng.normal(0.0, 0.1 * S, points.shape)
    raw = reconstruct_surface(points, S, SurfaceSettings(mesh_smoothing_iterations=0))
    smooth = reconstruct_surface(points, S)
    assert smooth.volume == pytest.approx(raw.volume, rel=0.02)
    assert smooth.face_adjacency_angles.mean() < 0.95 * raw.face_adjacency_angles.mean()


# -- the half-full espresso cup --------------------------------------------------------------

CUP_S = 0.003  # m: 1,309 particles, settled in about a second of compute


@pytest.fixture(scope="module")
def settled_cup(tmp_path_factory):
    """The espresso cup filled to half its capacity, settled for 0.3 s (the scene of
    tests/test_world.py's half-full-cup test): (last frame's positions, run's objects)."""
    scene = loads_scene(half_full_espresso_cup(CUP_S, 0.3))
    out = tmp_path_factory.mktemp("settled") / "run"
    # One thread: on the shared 2-core machine, numba's two spinning threads next to other
    # jobs made this 2 s run take 30 s (measured); one thread is steady.
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        summary = Simulation(scene).run(out)
    finally:
        numba.set_num_threads(threads)
    assert summary.status == "finished"
    cache = open_cache(out)
    return cache[-1].positions, cache.objects()


def test_settled_half_full_cup_keeps_its_volume_and_stays_out_of_the_wall(settled_cup):
    x, objects = settled_cup
    cup = next(o for o in objects if o.name == "cup").to_trimesh()
    n = len(x)
    assert n * CUP_S**3 == pytest.approx(0.5 * builtin_cup("espresso-cup").capacity_ml * 1e-6,
                                         rel=0.02)  # fmt: skip

    bare = reconstruct_surface(x, CUP_S)
    # Without the cup as a solid the surface pokes into its wall (by ~0.4 s here) ...
    assert depth_inside(cup, bare.vertices).max() > 0.1 * CUP_S

    mesh = reconstruct_surface(x, CUP_S, solids=objects)
    assert mesh.is_watertight and mesh.body_count == 1
    assert mesh.volume == pytest.approx(n * CUP_S**3, rel=0.15)  # the acceptance
    # ... with it, no vertex is inside the ceramic (beyond a rounding error).
    assert depth_inside(cup, mesh.vertices).max() < 1e-3 * CUP_S
    # Only the vertices that were in the wall moved, and those by less than a spacing.
    moved = np.linalg.norm(mesh.vertices - bare.vertices, axis=1)
    assert moved.max() < CUP_S
    assert np.all(moved[depth_inside(cup, bare.vertices) == 0.0] == 0.0)
    # The liquid fills the cup from its inner bottom up to a particle radius over the top ones.
    inner_bottom = cup_profile("espresso-cup").inner[:, 1].min()
    assert mesh.vertices[:, 1].min() == pytest.approx(inner_bottom, abs=0.05 * CUP_S)
    top = mesh.vertices[:, 1].max()
    assert top == pytest.approx(x[:, 1].max() + 0.5 * CUP_S, abs=0.5 * CUP_S)


def test_cup_filled_from_a_lattice_keeps_its_volume():
    """The same without a simulation: the lowest half-capacity points of the cup's cavity."""
    cup = builtin_cup("espresso-cup")
    n = round(0.5 * cup.capacity_ml * 1e-6 / CUP_S**3)
    x = cavity_lattice(cup.mesh, CUP_S)[:n]
    mesh = reconstruct_surface(x, CUP_S, solids=[solid("cup", cup.mesh)])
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(n * CUP_S**3, rel=0.15)
    assert not cup.mesh.contains(mesh.vertices).any()


# -- other solids ----------------------------------------------------------------------------


def test_table_tank_and_open_shell_keep_the_surface_out():
    block = box_lattice((0.0, 3.5 * S, 0.0), (6 * S, 6 * S, 6 * S), S)
    block[:, 1] -= block[:, 1].min() - 0.3 * S  # resting 0.3 s above the floor
    bare = reconstruct_surface(block, S)
    assert bare.vertices[:, 1].min() < -0.1 * S  # the surface reaches below the floor

    table = trimesh.creation.box(extents=(0.2, 0.02, 0.2))
    table.apply_translation((0.0, -0.01, 0.0))
    on_table = reconstruct_surface(block, S, solids=[solid("table", table, "wood")])
    assert on_table.vertices[:, 1].min() >= 0.0

    # An open-top tank whose floor and walls the block touches.
    lo = block.min(axis=0) - [0.3 * S, 0.3 * S, 0.3 * S]
    hi = np.array([block[:, 0].max() + 0.3 * S, 0.05, 0.05])
    tank = trimesh.creation.box(extents=hi - lo)
    tank.apply_translation((lo + hi) / 2)
    tank.update_faces(tank.triangles_center[:, 1] < hi[1] - 1e-9)  # no lid
    tank.remove_unreferenced_vertices()
    in_tank = reconstruct_surface(block, S, solids=[solid("tank", tank, "glass")])
    assert np.all(in_tank.vertices >= lo - 1e-9) and np.all(in_tank.vertices[:, 0] <= hi[0])
    assert in_tank.is_watertight

    # A zero-thickness plate (a user mesh that is not watertight) as the floor at y = 0: the
    # simulation gives it one spacing of thickness, so the liquid stays above y = s/2 ...
    plate = trimesh.Trimesh(
        [[-0.1, 0, -0.1], [0.1, 0, -0.1], [0.1, 0, 0.1], [-0.1, 0, 0.1]], [[0, 2, 1], [0, 3, 2]]
    )
    lifted = block + np.array([0.0, 0.5 * S, 0.0])
    on_plate = reconstruct_surface(lifted, S, solids=[solid("cup", plate)])
    assert on_plate.vertices[:, 1].min() >= 0.5 * S - 1e-9
    # ... on the side of its particles, also from below.
    below = lifted * [1, -1, 1]
    under_plate = reconstruct_surface(below, S, solids=[solid("cup", plate)])
    assert under_plate.vertices[:, 1].max() <= -0.5 * S + 1e-9


# -- stray blobs -----------------------------------------------------------------------------


def _with(points: np.ndarray, *extra) -> np.ndarray:
    return np.concatenate([points, *[np.atleast_2d(e) for e in extra]])


def test_lone_particle_and_tiny_cluster_are_dropped_and_drops_kept():
    body = box_lattice((0.0, 0.05, 0.0), (8 * S, 8 * S, 8 * S), S)
    top = body[:, 1].max()
    lone = [0.0, top + 3 * S, 0.0]  # a lone particle over the body
    tiny = np.array([[0, 0, 0], [S, 0, 0], [0, S, 0]]) + np.array([0.03, 0.05, 0.0])  # 3
    drop = np.array([[0, 0, 0], [S, 0, 0], [0, S, 0], [0, 0, S]]) + np.array([-0.03, 0.05, 0])
    x = _with(body, lone, tiny, drop)
    n_drop = len(drop)
    assert SurfaceSettings().min_component_particles == n_drop

    kept_all = reconstruct_surface(x, S, SurfaceSettings(min_component_particles=0))
    assert kept_all.body_count == 4

    mesh = reconstruct_surface(x, S)
    assert mesh.body_count == 2  # the body and the drop
    assert mesh.is_watertight
    pieces = sorted(mesh.split(only_watertight=False), key=lambda m: m.volume)
    assert pieces[0].volume == pytest.approx(n_drop * S**3, rel=0.3)
    assert pieces[0].bounds[0][0] < -0.02  # the drop, on the -x side
    assert pieces[1].volume == pytest.approx(len(body) * S**3, rel=0.05)
    # What is dropped is gone whole, and the rest is as it was.
    assert mesh.vertices[:, 1].max() < top + S

    # A threshold one higher drops the drop too; a lower one keeps the 3.
    assert reconstruct_surface(x, S, SurfaceSettings(min_component_particles=5)).body_count == 1
    assert reconstruct_surface(x, S, SurfaceSettings(min_component_particles=3)).body_count == 3


def test_lone_particles_on_a_cup_wall_are_dropped(settled_cup):
    x, objects = settled_cup
    cup = next(o for o in objects if o.name == "cup").to_trimesh()
    # Two particles left on the inner wall, 0.4 s off it, 3 s above the liquid.
    y = x[:, 1].max() + 3 * CUP_S
    ring = cup.section(plane_origin=(0, y, 0), plane_normal=(0, 1, 0)).vertices
    r_in = np.hypot(ring[:, 0], ring[:, 2]).min()
    stuck = np.array([[r_in - 0.4 * CUP_S, y, 0.0], [0.0, y, -(r_in - 0.4 * CUP_S)]])
    assert not cup.contains(stuck).any()
    kept = reconstruct_surface(_with(x, stuck), CUP_S, SurfaceSettings(min_component_particles=0),
                               solids=objects)  # fmt: skip
    assert kept.body_count == 3
    mesh = reconstruct_surface(_with(x, stuck), CUP_S, solids=objects)
    assert mesh.body_count == 1
    alone = reconstruct_surface(x, CUP_S, solids=objects)
    assert mesh.volume == pytest.approx(alone.volume, rel=1e-3)
    assert mesh.vertices[:, 1].max() < y - CUP_S


# -- edge cases, errors, determinism --------------------------------------------------------


@pytest.mark.parametrize("positions", [np.zeros((0, 3), np.float32), [], np.zeros((1, 3))])
def test_empty_or_too_small_frame_gives_an_empty_mesh(positions):
    mesh = reconstruct_surface(positions, S)
    assert isinstance(mesh, trimesh.Trimesh)
    assert mesh.vertices.shape == (0, 3) and mesh.faces.shape == (0, 3)


@pytest.mark.parametrize(
    "positions, spacing, word",
    [
        (np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]), S, "positions"),
        (np.array([[0.0, np.inf, 0.0]]), S, "positions"),
        (np.zeros((4, 2)), S, "positions"),
        ("particles", S, "positions"),
        (np.zeros((4, 3)), 0.0, "spacing"),
        (np.zeros((4, 3)), -S, "spacing"),
        (np.zeros((4, 3)), float("nan"), "spacing"),
        (np.zeros((4, 3)), "thin", "spacing"),
    ],
)
def test_bad_input_is_a_value_error_naming_it(positions, spacing, word):
    with pytest.raises(ValueError, match=word):
        reconstruct_surface(positions, spacing)


@pytest.mark.parametrize(
    "field, value",
    [
        ("smoothing_length", 0.0),
        ("cube_size", -1.0),
        ("iso_threshold", 1.5),
        ("mesh_smoothing_iterations", -1),
        ("min_component_particles", 2.5),
        ("solid_clearance", float("nan")),
    ],
)
def test_bad_settings_are_a_value_error_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        SurfaceSettings(**{field: value})


def test_same_input_gives_an_identical_mesh(settled_cup):
    x, objects = settled_cup
    rng = np.random.default_rng(7)
    spray = rng.normal([0.0, 0.09, 0.0], 0.004, (200, 3))  # pieces of all sizes
    x = _with(x, spray)
    a = reconstruct_surface(x, CUP_S, solids=objects)
    b = reconstruct_surface(x.copy(), CUP_S, solids=objects)
    assert len(a.faces) > 1000
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)


def test_same_input_gives_an_identical_mesh_in_another_process():
    """splashsurf's hash maps and threads reorder its output; a fresh process (new hash
    seeds, another thread count) must still give the same bytes."""
    code = textwrap.dedent(
        """
        import hashlib, sys
        import numpy as np
        from coffeesim.export.surface import reconstruct_surface
        rng = np.random.default_rng(11)
        x = rng.uniform(-0.01, 0.01, (3000, 3))
        m = reconstruct_surface(x, 0.001)
        sys.stdout.write(hashlib.sha256(m.vertices.tobytes() + m.faces.tobytes()).hexdigest())
        """
    )
    digests = set()
    for threads in ("1", "2"):
        env = {"RAYON_NUM_THREADS": threads, "NUMBA_NUM_THREADS": threads}
        run = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True,
            env={**os.environ, **env}, timeout=120,
        )  # fmt: skip
        digests.add(run.stdout.strip())
    assert len(digests) == 1 and len(next(iter(digests))) == 64
