"""Meshes: loading user model files (cups, machines), placing them, and how much a container holds.

User models are OBJ, STL, PLY or GLB files read with trimesh. Every way a file can be wrong
(missing, a folder, unreadable, an unknown type, not a mesh, a point cloud, empty, non-finite or
degenerate) is reported as a ``MeshError``: a one-line message that names the file and says
what is wrong, never a trimesh or numpy traceback. ``check_size`` catches models drawn in other
units (a cup modelled in millimetres is 80 "m" across) and suggests the ``scale`` that fixes it.

``container_capacity`` voxelizes any mesh (a closed solid, a mug with a handle, or an open
zero-thickness shell) and returns the volume of liquid it holds brim-full [m^3].

Frame: SI units (metres), y is up, the table top is y = 0. Transforms apply scale, then
rotations about x, y and z (degrees, extrinsic, in that order), then the translation.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree

MESH_SUFFIXES: tuple[str, ...] = (".obj", ".stl", ".ply", ".glb")
"""File types load_mesh reads (lower-case suffixes)."""

DEFAULT_CELLS = 120
"""container_capacity's default voxel size is the largest bounding-box extent / DEFAULT_CELLS."""

MAX_VOXELS = 60_000_000
"""Largest grid container_capacity builds (about 60 MB per boolean array)."""

# Shifts the voxel grid off round coordinates by a fraction of a cell per axis, so that the
# lines through voxel centres almost never pass exactly through a mesh vertex or edge (e.g. the
# axis of a revolved cup, where every section's triangles meet).
_GRID_JITTER = np.array([0.1372, 0.2913, 0.4187])


class MeshError(ValueError):
    """A model file or mesh that cannot be used; the message is one line naming the file."""


# --------------------------------------------------------------------------------------------
# Loading


def _one_line(text: object, limit: int = 200) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _as_trimesh(loaded, source: str) -> trimesh.Trimesh:
    """The single triangle mesh in whatever trimesh.load returned (scenes merged in world
    coordinates)."""
    if isinstance(loaded, trimesh.Scene):
        geoms = list(loaded.geometry.values())
        if not any(isinstance(g, trimesh.Trimesh) for g in geoms):
            if any(isinstance(g, trimesh.PointCloud) for g in geoms):
                raise MeshError(f"{source}: holds only points (a point cloud), no faces")
            if geoms:
                raise MeshError(f"{source}: holds only lines or curves, no faces")
            raise MeshError(f"{source}: holds no geometry (not a mesh file, or an empty one)")
        # to_mesh applies each instance's scene-graph transform, so parts stay where the
        # author put them.
        return loaded.to_mesh()
    if isinstance(loaded, trimesh.Trimesh):
        return loaded
    if isinstance(loaded, trimesh.PointCloud):
        raise MeshError(f"{source}: holds only points (a point cloud), no faces")
    raise MeshError(f"{source}: holds no triangle mesh (found {type(loaded).__name__})")


def _checked(mesh: trimesh.Trimesh, source: str) -> trimesh.Trimesh:
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    if len(faces) == 0:
        if len(vertices):
            raise MeshError(f"{source}: has {len(vertices)} vertices but no faces (a point cloud?)")
        raise MeshError(f"{source}: holds no faces (an empty mesh, or not a mesh file)")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise MeshError(f"{source}: faces are not triangles (shape {faces.shape})")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(f"{source}: faces refer to vertices the file does not have")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise MeshError(
            f"{source}: {int(bad.sum())} of {len(vertices)} vertices are not finite numbers "
            "(NaN or infinity)"
        )
    # process=True merges duplicate vertices (STL stores each triangle's corners separately),
    # without which a closed model would not count as watertight.
    out = trimesh.Trimesh(vertices=vertices, faces=faces, process=True)
    out.update_faces(out.nondegenerate_faces())
    out.remove_unreferenced_vertices()
    extent = float(np.ptp(vertices, axis=0).max())
    if len(out.faces) == 0 or not out.area > 1e-12 * max(extent, 1e-30) ** 2:
        raise MeshError(f"{source}: is degenerate: its faces have zero area")
    return out


def load_mesh(path: str | Path, what: str = "cup") -> trimesh.Trimesh:
    """Read a model file (OBJ, STL, PLY, GLB) as one triangle mesh in the file's coordinates.

    A scene (GLB, multi-object OBJ) is merged into one mesh with each part's transform
    applied. Duplicate vertices are merged and zero-area faces dropped; nothing else is
    changed. ``what`` names the model in messages ("cup", "machine"). Raises MeshError with a
    one-line message naming the file for every kind of bad input.
    """
    p = Path(path)
    source = f"{what} model {p}"
    if not p.exists():
        raise MeshError(f"{source}: no such file")
    if p.is_dir():
        raise MeshError(f"{source}: is a directory, not a mesh file")
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        kinds = ", ".join(s[1:].upper() for s in MESH_SUFFIXES)
        shown = f"'{p.suffix}'" if p.suffix else "no extension"
        raise MeshError(f"{source}: unknown file type ({shown}); use one of {kinds}")
    try:
        with open(p, "rb") as f:
            first = f.read(1)
    except OSError as e:
        raise MeshError(f"{source}: cannot be read ({_one_line(e.strerror or e)})") from None
    if not first:
        raise MeshError(f"{source}: is empty (0 bytes)")
    try:
        loaded = trimesh.load(str(p), file_type=suffix[1:], process=False)
    except Exception as e:  # trimesh raises anything from KeyError to struct.error
        raise MeshError(
            f"{source}: not a readable {suffix[1:].upper()} mesh "
            f"({type(e).__name__}: {_one_line(e)})"
        ) from None
    try:
        return _checked(_as_trimesh(loaded, source), source)
    except MeshError:
        raise
    except Exception as e:
        raise MeshError(
            f"{source}: not a usable mesh ({type(e).__name__}: {_one_line(e)})"
        ) from None


# --------------------------------------------------------------------------------------------
# Transforms and checks


def transform_matrix(
    scale: float | tuple[float, float, float],
    rotation_deg: tuple[float, float, float],
    position,
) -> np.ndarray:
    """4x4 matrix: scale (a factor or per-axis factors), then rotate about x, y, z by
    rotation_deg [degrees] (extrinsic: fixed world axes, x first), then translate by
    position [m]."""
    s = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
    ax, ay, az = np.radians(np.asarray(rotation_deg, dtype=np.float64))
    cx, sx = math.cos(ax), math.sin(ax)
    cy, sy = math.cos(ay), math.sin(ay)
    cz, sz = math.cos(az), math.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = rz @ ry @ rx @ np.diag(s)
    m[:3, 3] = np.asarray(position, dtype=np.float64)
    return m


def place(mesh: trimesh.Trimesh, scale, rotation_deg, position) -> trimesh.Trimesh:
    """A copy of mesh moved by transform_matrix(scale, rotation_deg, position)."""
    out = mesh.copy()
    # apply_transform also flips the winding under a mirroring scale, keeping solids solid.
    out.apply_transform(transform_matrix(scale, rotation_deg, position))
    return out


_UNIT_SCALES = (
    (0.001, "modelled in millimetres"),
    (0.01, "modelled in centimetres"),
    (0.0254, "modelled in inches"),
    (0.1, "modelled in decimetres"),
    (10.0, ""),
    (100.0, ""),
    (1000.0, "modelled in kilometres, or metres meant as millimetres"),
)


def check_size(
    mesh: trimesh.Trimesh, what: str, source: str, min_extent: float, max_extent: float
) -> None:
    """MeshError when the largest bounding-box extent [m] of mesh is outside
    [min_extent, max_extent], with the size found and the ``scale`` that would fix it."""
    extent = float(np.ptp(np.asarray(mesh.vertices), axis=0).max()) if len(mesh.vertices) else 0.0
    if min_extent <= extent <= max_extent:
        return
    msg = (
        f"{source}: the {what} is {extent:.3g} m across (largest extent), "
        f"a {what} should be {min_extent:.3g} to {max_extent:.3g} m"
    )
    if extent > 0:
        # The first unit that fits, in the order modellers most often use them.
        fits = [(s, why) for s, why in _UNIT_SCALES if min_extent <= extent * s <= max_extent]
        if fits:
            s, why = fits[0]
        else:
            s, why = float(f"{math.sqrt(min_extent * max_extent) / extent:.1g}"), ""
        hint = f" ({why})" if why else ""
        msg += f"; scale = {s:g}?{hint}"
    raise MeshError(msg)


def union_solids(parts) -> trimesh.Trimesh:
    """The union of closed meshes (manifold3d), as one watertight mesh.

    manifold3d computes in single precision; every result vertex that is an input vertex
    moved by rounding (within 1e-7 of the part's size) is put back exactly, so a base at
    y = 0 or a rim at 95 mm stays where it was modelled. Vertices the union creates where
    parts cut each other keep single precision (about 1e-8 m on a machine-sized part).
    """
    out = trimesh.boolean.union(list(parts), engine="manifold")
    original = np.vstack([np.asarray(p.vertices, dtype=np.float64) for p in parts])
    size = float(np.ptp(original, axis=0).max())
    dist, idx = cKDTree(original).query(out.vertices, distance_upper_bound=1e-7 * size)
    hit = np.isfinite(dist)
    vertices = np.array(out.vertices, dtype=np.float64)
    vertices[hit] = original[idx[hit]]
    return trimesh.Trimesh(vertices=vertices, faces=out.faces, process=False)


def is_closed(mesh: trimesh.Trimesh) -> bool:
    """True for a solid: watertight, consistently wound and enclosing a volume. Open or
    zero-thickness shells give False."""
    try:
        return bool(
            len(mesh.faces) > 0
            and mesh.is_watertight
            and mesh.is_winding_consistent
            and abs(mesh.volume) > 0.0
        )
    except Exception:  # a broken mesh is not a solid
        return False


# --------------------------------------------------------------------------------------------
# Capacity


def _line_crossings(tris: np.ndarray, axis: int, origin, cell: float, shape, chunk=2_000_000):
    """Where the grid lines parallel to ``axis`` through voxel centres cross the triangles.

    Returns (i, k, t, s), one entry per crossing: the line's voxel indices i along the axis
    after ``axis`` (cyclically: y for x, z for y, x for z) and k along the one after that,
    the crossing's coordinate t [m] along ``axis`` measured from the grid origin, and
    s = +1 where moving along +axis enters the solid (the face's normal points against the
    line), -1 where it leaves.

    Exact for lines through a shared edge: edge functions are evaluated in one canonical
    vertex order for both triangles, and points on an edge belong to one side only (a
    top-left rule), so no crossing is counted twice or missed.
    """
    u, v = (axis + 1) % 3, (axis + 2) % 3  # cyclic, so the normal's axis component is +area2
    p = tris[:, :, [u, v, axis]]
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep = area2 != 0.0  # faces parallel to the lines are never crossed by them
    a, b, c, area2 = a[keep], b[keep], c[keep], area2[keep]
    sign = np.where(area2 < 0.0, 1, -1).astype(np.int8)
    flip = area2 < 0.0  # make every projected triangle counter-clockwise
    b, c = np.where(flip[:, None], c, b), np.where(flip[:, None], b, c)

    ou, ov, ow = origin[u], origin[v], origin[axis]
    nu, nv = shape[u], shape[v]
    lo = np.minimum(np.minimum(a, b), c)
    hi = np.maximum(np.maximum(a, b), c)
    i0 = np.clip(np.ceil((lo[:, 0] - ou) / cell - 0.5), 0, nu).astype(np.int64)
    i1 = np.clip(np.floor((hi[:, 0] - ou) / cell - 0.5), -1, nu - 1).astype(np.int64)
    ni = np.maximum(i1 - i0 + 1, 0)

    # Scan-convert row by row: for each line u = u_i through a triangle's projection, only the
    # few centres within its v-interval are tested, not the whole bounding box (which, for a
    # long sliver at 45 degrees, is mostly empty).
    row_tri = np.repeat(np.arange(len(a)), ni)
    row_i = i0[row_tri] + (np.arange(len(row_tri)) - np.repeat(np.cumsum(ni) - ni, ni))
    row_u = ou + (row_i + 0.5) * cell
    v_lo = np.full(len(row_tri), np.inf)
    v_hi = np.full(len(row_tri), -np.inf)
    for p0, p1 in ((a, b), (b, c), (c, a)):
        e0, e1 = p0[row_tri], p1[row_tri]
        du = e1[:, 0] - e0[:, 0]
        on = (row_u >= np.minimum(e0[:, 0], e1[:, 0])) & (row_u <= np.maximum(e0[:, 0], e1[:, 0]))
        with np.errstate(invalid="ignore", divide="ignore"):
            f = np.clip(np.where(du != 0.0, (row_u - e0[:, 0]) / du, 0.0), 0.0, 1.0)
        v = e0[:, 1] + f * (e1[:, 1] - e0[:, 1])
        lo_v = np.where(du != 0.0, v, np.minimum(e0[:, 1], e1[:, 1]))
        hi_v = np.where(du != 0.0, v, np.maximum(e0[:, 1], e1[:, 1]))
        v_lo = np.where(on, np.minimum(v_lo, lo_v), v_lo)
        v_hi = np.where(on, np.maximum(v_hi, hi_v), v_hi)
    found = np.isfinite(v_lo)
    # one centre of slack each side: the exact edge test below decides
    k0 = np.where(found, np.ceil((v_lo - ov) / cell - 0.5) - 1, 0)
    k1 = np.where(found, np.floor((v_hi - ov) / cell - 0.5) + 1, -1)
    k0 = np.clip(k0, 0, nv).astype(np.int64)
    k1 = np.clip(k1, -1, nv - 1).astype(np.int64)
    counts = np.maximum(k1 - k0 + 1, 0)

    out_i, out_k, out_t, out_s = [], [], [], []
    start = 0
    cum = np.cumsum(counts)
    while start < len(counts):
        # Rows whose candidate centres fit in one chunk (at least one row).
        base = cum[start - 1] if start else 0
        stop = max(int(np.searchsorted(cum, base + chunk, side="right")), start + 1)
        cnt = counts[start:stop]
        row = np.repeat(np.arange(start, stop), cnt)
        if len(row) == 0:
            start = stop
            continue
        local = np.arange(len(row)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        tri = row_tri[row]
        ii = row_i[row]
        kk = k0[row] + local
        pu = ou + (ii + 0.5) * cell
        pv = ov + (kk + 0.5) * cell
        ta, tb, tc = a[tri], b[tri], c[tri]
        inside = np.ones(len(tri), dtype=bool)
        weights = []
        for p0, p1 in ((tb, tc), (tc, ta), (ta, tb)):  # weight of the opposite vertex
            swap = (p0[:, 0] > p1[:, 0]) | ((p0[:, 0] == p1[:, 0]) & (p0[:, 1] > p1[:, 1]))
            q0 = np.where(swap[:, None], p1, p0)
            q1 = np.where(swap[:, None], p0, p1)
            e = (q1[:, 0] - q0[:, 0]) * (pv - q0[:, 1]) - (q1[:, 1] - q0[:, 1]) * (pu - q0[:, 0])
            e = np.where(swap, -e, e)
            du = p1[:, 0] - p0[:, 0]
            dv = p1[:, 1] - p0[:, 1]
            top_left = (dv < 0.0) | ((dv == 0.0) & (du > 0.0))
            inside &= (e > 0.0) | ((e == 0.0) & top_left)
            weights.append(e)
        wa, wb, wc = weights
        total = wa + wb + wc
        with np.errstate(invalid="ignore", divide="ignore"):
            t = (wa * ta[:, 2] + wb * tb[:, 2] + wc * tc[:, 2]) / total
        inside &= total > 0.0
        out_i.append(ii[inside])
        out_k.append(kk[inside])
        out_t.append(t[inside])
        out_s.append(sign[tri[inside]])
        start = stop
    if not out_i:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0), np.zeros(0, dtype=np.int8)
    return (
        np.concatenate(out_i),
        np.concatenate(out_k),
        np.concatenate(out_t) - ow,
        np.concatenate(out_s),
    )


def _to_xyz(axis: int, i, k, j):
    """Voxel index arrays (x, y, z) from a line pair (i, k) and the index j along axis."""
    idx = [None, None, None]
    idx[(axis + 1) % 3] = i
    idx[(axis + 2) % 3] = k
    idx[axis] = j
    return tuple(idx)


def _solid_voxels(tris: np.ndarray, closed: bool, origin, cell: float, shape) -> np.ndarray:
    """Boolean (nx, ny, nz) grid of the voxels that count as solid."""
    nx, ny, nz = shape
    solid = np.zeros(shape, dtype=bool)
    crossings = [_line_crossings(tris, axis, origin, cell, shape) for axis in range(3)]
    if closed:
        # A voxel is solid where its centre is inside the mesh: the winding number of the
        # vertical line through it, from the signed crossings below the centre.
        i, k, t, s = crossings[1]  # axis y: i runs along z, k along x
        j = np.clip(np.ceil(t / cell - 0.5), 0, ny).astype(np.int64)
        flat = (k * (ny + 1) + j) * nz + i
        diff = np.bincount(flat, weights=s, minlength=nx * (ny + 1) * nz)
        winding = np.cumsum(diff.reshape(nx, ny + 1, nz), axis=1)[:, :ny, :]
        solid = np.abs(winding) > 0.5
    # Seal what centre sampling misses: where a surface crosses the segment between two
    # neighbouring centres that are both empty (a wall thinner than a cell, or any part of an
    # open zero-thickness shell), the voxel holding the crossing becomes solid. Every
    # face-to-face step that crosses the surface is then blocked, so nothing leaks through.
    for axis, (i, k, t, _s) in enumerate(crossings):
        n = shape[axis]
        lo = np.clip(np.floor(t / cell - 0.5), 0, n - 1).astype(np.int64)
        hi = np.clip(lo + 1, 0, n - 1)
        both_empty = ~solid[_to_xyz(axis, i, k, lo)] & ~solid[_to_xyz(axis, i, k, hi)]
        at = np.clip(np.floor(t / cell), 0, n - 1).astype(np.int64)
        solid[_to_xyz(axis, i[both_empty], k[both_empty], at[both_empty])] = True
    return solid


def _held_voxels(solid: np.ndarray) -> np.ndarray:
    """The empty voxels that hold water, a boolean grid like solid (see container_capacity,
    step 3)."""
    held = np.zeros_like(solid, dtype=bool)
    layers = np.nonzero(solid.any(axis=(0, 2)))[0]
    if len(layers) == 0:
        return held
    # The layer below the lowest solid voxel is all empty and touches the sides: it stands in
    # for the grid's bottom.
    y0 = max(int(layers[0]) - 1, 0)
    empty = ~solid
    # Union-find over the 2-D components of each layer. Adding layers bottom-up and joining
    # each layer's components to those of the layer below gives, after layer j, exactly the
    # 3-D components of the empty voxels in layers y0..j, for the cost of one 2-D label per
    # layer (the slabs only grow, so no join is ever undone).
    parent: list[int] = []
    leaks: list[bool] = []

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    below = None
    below_offset = 0
    for j in range(y0, int(layers[-1]) + 1):
        lab, n = ndimage.label(empty[:, j, :])
        offset = len(parent)
        side = np.zeros(n + 1, dtype=bool)
        for edge in (lab[0], lab[-1], lab[:, 0], lab[:, -1]):
            side[edge] = True
        parent.extend(range(offset, offset + n))
        leaks.extend(bool(x) or j == y0 for x in side[1:])
        if below is not None and n:
            both = (below > 0) & (lab > 0)
            pairs = np.unique(
                (below[both].astype(np.int64) + below_offset - 1) * (offset + n)
                + (lab[both].astype(np.int64) + offset - 1)
            )
            for pair in pairs.tolist():
                ra, rb = find(pair // (offset + n)), find(pair % (offset + n))
                if ra != rb:
                    parent[rb] = ra
                    leaks[ra] = leaks[ra] or leaks[rb]
        if n:
            keeps = np.array([False] + [not leaks[find(offset + c)] for c in range(n)])
            held[:, j, :] = keeps[lab]
        below, below_offset = lab, offset
    return held


def container_capacity(mesh: trimesh.Trimesh, cell: float | None = None) -> float:
    """Volume [m^3] of liquid the object holds when filled brim-full (y is up).

    Method (a voxel flood):

    1. A grid of cubic voxels of edge ``cell`` [m] (default: the largest bounding-box extent
       / DEFAULT_CELLS) covers the mesh with two empty voxels of padding on every side, its
       origin shifted by a fraction of a cell so grid lines avoid the mesh's vertices.
    2. Solid voxels. For a closed mesh (``is_closed``) a voxel is solid when its centre is
       inside: the winding number of the vertical line through the centre, counted exactly
       from the signed crossings of that line with the triangles (a scan-conversion, no ray
       casting, so embree is not needed). Centre sampling makes the cavity's volume unbiased
       at the walls. Then, along the grid lines of all three axes, wherever the surface
       crosses between two neighbouring centres that are both empty, the voxel holding the
       crossing is made solid too: this seals walls thinner than a cell and makes every part
       of an open, zero-thickness shell (where there is no inside) a one-voxel-thick wall.
    3. Water. An empty voxel holds water if, at some water level L at or above its own
       height, its connected component (6-connected) among the empty voxels at or below L
       touches neither the sides nor the bottom of the grid. That is true for some L exactly
       when it is true for L = its own layer (a lower level only shrinks the component), so
       layer j is decided by the components of the empty voxels in layers 0..j. These come
       from one ``scipy.ndimage.label`` per layer (2-D) and a union-find that joins each
       layer's components to those below as the level rises: the same answer as labelling
       every slab in 3-D, at the cost of one pass over the grid.
    4. Capacity = held voxels x cell^3. A sealed void inside a solid counts as held.

    Accuracy: with walls sampled at voxel centres the errors along the walls average out, and
    the brim level is right to within half a cell: a revolved cup's cavity comes out within
    about 1 % at the default cell (0.1 % for the 30 mm x 72 mm cylinder of the tests). An open
    shell's one-voxel wall takes about half a cell of depth off every wetted surface, so its
    capacity reads a few percent low. About 0.1-0.3 s at the default cell.
    """
    held, _, cell = container_cavity(mesh, cell)
    return int(held.sum()) * cell**3


def container_cavity(mesh: trimesh.Trimesh, cell: float | None = None):
    """The voxels that hold liquid (see container_capacity): a boolean grid (nx, ny, nz), the
    centre [m] of voxel (0, 0, 0) and the voxel edge [m]."""
    tris = np.asarray(mesh.triangles, dtype=np.float64)
    empty = np.zeros((0, 0, 0), dtype=bool)
    if len(tris) == 0 or not np.isfinite(tris).all():
        return empty, np.zeros(3), 1.0
    lo = tris.reshape(-1, 3).min(axis=0)
    hi = tris.reshape(-1, 3).max(axis=0)
    extent = float((hi - lo).max())
    if extent <= 0.0:
        return empty, np.zeros(3), 1.0
    if cell is None:
        cell = extent / DEFAULT_CELLS
    if not cell > 0.0:
        raise ValueError(f"container_capacity: cell must be positive, got {cell}")
    pad = 2
    origin = lo - (pad + _GRID_JITTER) * cell
    shape = tuple(int(n) for n in np.ceil((hi - origin) / cell).astype(np.int64) + pad)
    if math.prod(shape) > MAX_VOXELS:
        raise ValueError(
            f"container_capacity: cell {cell:.3g} m needs a {shape} grid; use a larger cell"
        )
    solid = _solid_voxels(tris, is_closed(mesh), origin, cell, shape)
    return _held_voxels(solid), origin + 0.5 * cell, cell
