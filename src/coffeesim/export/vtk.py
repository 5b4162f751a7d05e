"""VTK XML PolyData (``.vtp``) per frame and a ParaView ``.pvd`` time series.

Each ``.vtp`` holds the particles as points (m) with one vertex cell each, and point-data
arrays ``velocity`` (3 components, m/s), ``density`` (kg/m³), ``color`` (3 components, linear
RGB 0..1, as the cache stores it), ``id`` (int64) and every other per-particle array of the frame
under its own name and dtype (booleans as uint8). Written by VTK's own ``vtkXMLPolyDataWriter``:
appended raw binary, LZ4-compressed (ParaView 5.5 or later reads it), 64-bit headers. The
``.pvd`` collection lists every frame file with ``timestep`` = the frame's simulated time in s,
which ParaView plays as an animation.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["pvd_text", "vtp_bytes", "write_vtp"]

_RESERVED = ("velocity", "density", "color", "id")


def _vtk_array(name: str, values: np.ndarray):
    from vtkmodules.util.numpy_support import numpy_to_vtk

    arr = np.asarray(values)
    if arr.dtype == np.bool_:
        arr = arr.astype(np.uint8)
    arr = np.ascontiguousarray(arr)
    out = numpy_to_vtk(arr, deep=True)
    out.SetName(name)
    return out


def write_vtp(path: str | Path, frame, **options) -> None:
    """Write ``frame`` (a cache Frame) to ``path`` as a ``.vtp`` file (options: see
    :func:`vtp_bytes`). OSError on failure."""
    Path(path).write_bytes(vtp_bytes(frame, **options))


def vtp_bytes(frame, compressor: str | None = "lz4", compression_level: int = 1) -> bytes:
    """``frame`` (a cache Frame) as the bytes of a ``.vtp`` file, made by VTK in memory (so a
    failed write is an ordinary OSError of Python's, without VTK's messages).

    ``compressor``: "lz4" (the default: a 100k-particle frame in about 25 ms, 4 MB; read by
    VTK 8.1 / ParaView 5.5 and later), "zlib" (every VTK reader; about 90 ms and 2.8 MB) or
    None (about 28 ms and 6.2 MB)."""
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    n = frame.count
    poly = vtkPolyData()
    points = vtkPoints()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(frame.positions, np.float32), deep=True))
    poly.SetPoints(points)
    cells = vtkCellArray()
    ids = np.arange(n + 1, dtype=np.int64)
    cells.SetData(
        numpy_to_vtkIdTypeArray(ids, deep=True), numpy_to_vtkIdTypeArray(ids[:-1], deep=True)
    )
    poly.SetVerts(cells)

    data = poly.GetPointData()
    data.AddArray(_vtk_array("velocity", frame.velocities))
    data.AddArray(_vtk_array("density", frame.densities))
    data.AddArray(_vtk_array("color", frame.colors))
    data.AddArray(_vtk_array("id", np.asarray(frame.ids, dtype=np.int64)))
    for name in sorted(frame.extra):
        arr = np.asarray(frame.extra[name])
        if arr.ndim in (1, 2) and arr.shape[0] == n:
            data.AddArray(_vtk_array(f"extra_{name}" if name in _RESERVED else name, arr))
    data.SetActiveScalars("density")
    data.SetActiveVectors("velocity")

    writer = vtkXMLPolyDataWriter()
    writer.WriteToOutputStringOn()
    writer.SetInputData(poly)
    writer.SetDataModeToAppended()
    writer.EncodeAppendedDataOff()
    writer.SetHeaderTypeToUInt64()
    if compressor is None:
        writer.SetCompressorTypeToNone()
    else:
        {"zlib": writer.SetCompressorTypeToZLib, "lz4": writer.SetCompressorTypeToLZ4}[compressor]()
        writer.SetCompressionLevel(compression_level)
    if writer.Write() != 1:
        raise RuntimeError("VTK could not serialise the frame")
    return writer.GetOutputString()


def pvd_text(entries: list[tuple[float, str]]) -> str:
    """A ParaView collection file: one ``DataSet`` per (time in s, file name relative to the
    ``.pvd``), in the order given."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="1.0" byte_order="LittleEndian" header_type="UInt64">',
        "  <Collection>",
    ]
    for t, name in entries:
        lines.append(f'    <DataSet timestep="{float(t)!r}" part="0" file={quoteattr(name)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)
