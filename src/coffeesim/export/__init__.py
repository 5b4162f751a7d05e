"""Exports of a run folder for other tools: particle sequences and liquid-surface meshes.

- ``ply.py``: binary PLY point clouds (particles with velocity, density, colour, id and extra
  arrays) and PLY triangle meshes.
- ``vtk.py``: VTK PolyData ``.vtp`` per frame and the ParaView ``.pvd`` time series.
- ``obj.py``: Wavefront OBJ triangle meshes.
- ``surface.py``: the liquid surface reconstructed from the particles.
- ``driver.py``: :func:`export_run`, which writes a whole export folder (used by
  ``coffeesim export`` and the GUI); its docstring describes the folder layout.

Units are SI throughout (m, m/s, kg/m³, s), y up, the table top at y = 0.
"""

from coffeesim.export.driver import (
    FORMATS,
    ExportCancelled,
    ExportError,
    ExportResult,
    check_frames,
    export_run,
    frame_file,
    parse_formats,
)

__all__ = [
    "FORMATS",
    "ExportCancelled",
    "ExportError",
    "ExportResult",
    "check_frames",
    "export_run",
    "frame_file",
    "parse_formats",
]
