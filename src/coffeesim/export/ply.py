"""Binary PLY (Stanford polygon file): particle point clouds and triangle meshes.

Written with numpy alone (one structured array per element, then ``tobytes``): a 100k-particle
frame takes a few milliseconds. Format ``binary_little_endian 1.0``.

Particles (:func:`points_ply_bytes`), one ``vertex`` element, one vertex per particle, in the
cache's particle-id order, with the properties

========================  =======  ==========================================================
``x y z``                 float    position, m (scene coordinates, y up, table top at y = 0)
``vx vy vz``              float    velocity, m/s
``density``               float    kg/m³
``red green blue``        uchar    colour, sRGB-encoded 0..255 from the cache's linear RGB
                                   (what Blender's PLY importer reads as vertex colours, with
                                   its default "sRGB" colour option)
``id``                    int      stable particle id (int32)
one per extra array       float    every other per-particle array of the frame (temperature,
                                   fractions, ...) as float32, named after it; an array with
                                   k components per particle becomes ``name_0 .. name_{k-1}``
========================  =======  ==========================================================

Meshes (:func:`mesh_ply_bytes`): ``vertex`` (``x y z``, optional ``nx ny nz``) and ``face``
(``list uchar int vertex_indices``) elements, m.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..colors import linear_to_srgb8

__all__ = ["extra_columns", "mesh_ply_bytes", "points_ply_bytes"]

_PLY_TYPES = {"f4": "float", "u1": "uchar", "i4": "int", "u4": "uint", "f8": "double"}
POINT_PROPERTIES = ("x", "y", "z", "vx", "vy", "vz", "density", "red", "green", "blue", "id")


def extra_columns(
    extra: Mapping[str, np.ndarray], n: int, taken: tuple[str, ...] = POINT_PROPERTIES
) -> dict[str, np.ndarray]:
    """The per-particle extra arrays of a frame as named 1-d columns (length ``n``).

    An (n,) array keeps its name; an (n, k) array becomes ``name_0 .. name_{k-1}``. Arrays of
    another shape (not one value or vector per particle) are left out. A name that clashes with
    one of ``taken`` gets the prefix ``extra_``.
    """
    out: dict[str, np.ndarray] = {}
    for name in sorted(extra):
        arr = np.asarray(extra[name])
        if arr.ndim not in (1, 2) or arr.shape[0] != n:
            continue
        base = f"extra_{name}" if name in taken else name
        if arr.ndim == 1:
            out[base] = arr
        else:
            for k in range(arr.shape[1]):
                out[f"{base}_{k}"] = arr[:, k]
    return out


def _header(lines: list[str], elements: list[tuple[str, int, np.dtype]], more: str = "") -> bytes:
    head = ["ply", "format binary_little_endian 1.0", *(f"comment {c}" for c in lines)]
    for name, count, dtype in elements:
        head.append(f"element {name} {count}")
        for field in dtype.names:
            head.append(f"property {_PLY_TYPES[dtype.fields[field][0].str[1:]]} {field}")
    if more:
        head.append(more)
    head.append("end_header")
    return ("\n".join(head) + "\n").encode("ascii")


def points_ply_bytes(frame, comments: tuple[str, ...] = ()) -> bytes:
    """The particles of ``frame`` (a cache Frame) as a binary little-endian PLY point cloud."""
    n = frame.count
    extras = extra_columns(frame.extra, n)
    ids = np.asarray(frame.ids)
    if n and (ids.min() < np.iinfo(np.int32).min or ids.max() > np.iinfo(np.int32).max):
        raise ValueError("particle ids do not fit the PLY int property (32 bits)")
    fields = [(c, "<f4") for c in ("x", "y", "z", "vx", "vy", "vz", "density")]
    fields += [(c, "u1") for c in ("red", "green", "blue")]
    fields += [("id", "<i4"), *((name, "<f4") for name in extras)]
    dtype = np.dtype(fields)
    rows = np.empty(n, dtype=dtype)
    for k, c in enumerate("xyz"):
        rows[c] = frame.positions[:, k]
        rows["v" + c] = frame.velocities[:, k]
    rows["density"] = frame.densities
    srgb = linear_to_srgb8(frame.colors)
    for k, c in enumerate(("red", "green", "blue")):
        rows[c] = srgb[:, k]
    rows["id"] = ids
    for name, col in extras.items():
        rows[name] = col
    info = (
        f"coffeesim particles, frame {frame.index}, time {frame.time!r} s",
        "units: x y z m, vx vy vz m/s, density kg/m^3; y up; colour sRGB",
        *comments,
    )
    return _header(list(info), [("vertex", n, dtype)]) + rows.tobytes()


def mesh_ply_bytes(
    vertices: np.ndarray,
    faces: np.ndarray,
    normals: np.ndarray | None = None,
    comments: tuple[str, ...] = (),
) -> bytes:
    """A triangle mesh (vertices in m, (f, 3) faces, optional per-vertex unit normals) as binary
    little-endian PLY."""
    v = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
    f = np.asarray(faces).reshape(-1, 3)
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError("mesh face indices out of range")
    vfields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if normals is not None:
        vfields += [("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")]
    vdtype = np.dtype(vfields)
    vrows = np.empty(len(v), dtype=vdtype)
    for k, c in enumerate("xyz"):
        vrows[c] = v[:, k]
    if normals is not None:
        nrm = np.asarray(normals, dtype=np.float32).reshape(-1, 3)
        for k, c in enumerate(("nx", "ny", "nz")):
            vrows[c] = nrm[:, k]
    fdtype = np.dtype([("count", "u1"), ("vertex_indices", "<i4", (3,))])
    frows = np.empty(len(f), dtype=fdtype)
    frows["count"] = 3
    frows["vertex_indices"] = f
    face = f"element face {len(f)}\nproperty list uchar int vertex_indices"
    head = _header(list(comments), [("vertex", len(v), vdtype)], face)
    return head + vrows.tobytes() + frows.tobytes()
