"""The run folder: what a run leaves on disk (frames, checkpoints, solids, ``run.json``), its
writer (the simulation's) and its reader (everyone else's: exporters, renderer, window, CLI).

:func:`open_cache` opens a run folder for reading; :class:`FrameWriter` writes one. The
layout and what ``run.json`` says: :mod:`coffeesim.runfolder.layout`.
"""

from .atomic import unwritable_reason
from .layout import (
    FORMAT_NAME,
    FORMAT_VERSION,
    REQUIRED_ARRAYS,
    STATUSES,
    OutputError,
    frame_filename,
)
from .reader import Frame, RunCache, open_cache
from .writer import FrameWriter

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "REQUIRED_ARRAYS",
    "STATUSES",
    "Frame",
    "FrameWriter",
    "OutputError",
    "RunCache",
    "frame_filename",
    "open_cache",
    "unwritable_reason",
]
