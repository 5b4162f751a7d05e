"""Wavefront OBJ triangle meshes (text): ``v x y z`` in m, optional ``vn`` per-vertex normals
(then faces are ``f a//a b//b c//c``, so Blender shades the liquid surface smooth), 1-based
``f`` faces, one ``o`` object name. Coordinates as the scene has them: y up, the table top at
y = 0 (the OBJ convention Blender's and Houdini's importers expect by default).
"""

from __future__ import annotations

import numpy as np

__all__ = ["mesh_obj_bytes"]


def _rows(fmt: str, arr: np.ndarray) -> str:
    """``fmt`` (one row's format, with a newline) applied to every row of ``arr``; one string
    format over the whole array, about ten times faster than formatting row by row."""
    if not arr.size:
        return ""
    return (fmt * len(arr)) % tuple(arr.ravel().tolist())


def mesh_obj_bytes(
    vertices: np.ndarray,
    faces: np.ndarray,
    normals: np.ndarray | None = None,
    name: str = "mesh",
    comments: tuple[str, ...] = (),
) -> bytes:
    """A triangle mesh (vertices in m, (f, 3) 0-based faces, optional (v, 3) unit normals) as
    OBJ text (ASCII bytes). Coordinates are written with 7 significant digits (float32
    precision: 0.1 µm at 1 m)."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError("mesh face indices out of range")
    parts = [f"# {c}\n" for c in ("coffeesim mesh; units m; y up", *comments)]
    parts.append(f"o {name}\n")
    parts.append(_rows("v %.7g %.7g %.7g\n", v))
    f1 = f + 1
    if normals is not None:
        nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        if nrm.shape != v.shape:
            raise ValueError("mesh normals must have one (x, y, z) per vertex")
        parts.append(_rows("vn %.4f %.4f %.4f\n", nrm))
        parts.append(_rows("f %d//%d %d//%d %d//%d\n", np.repeat(f1, 2, axis=1)))
    else:
        parts.append(_rows("f %d %d %d\n", f1))
    return "".join(parts).encode("ascii")
