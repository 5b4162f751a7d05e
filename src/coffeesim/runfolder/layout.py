"""The run folder's format: its file names, what ``run.json`` and a frame hold, and the one
error its writer and reader raise.

Layout of a run folder::

    run_dir/
      scene.toml          the resolved scene, exactly as given to the writer
      run.json            format, version, status, message, counts, timings, the run summary,
                          and what a reader needs without the scene (below)
      frames/000000.npz   one file per frame, six-digit zero-padded index starting at 0
      objects/            the scene's solids as the run placed them, written once at the start:
                          one binary PLY surface mesh per solid (cup.ply, machine.ply,
                          table.ply, tank.ply), in m, scene coordinates, y up, and
                          objects.json (name, model, material and file of each)

What ``run.json`` says for readers (so that none of them parses the scene again or rebuilds
its world):

- ``fps``: frames per simulated second (1/s);
- ``particle_spacing``: the particle spacing (m), which sizes the drawn particles and the
  reconstructed surface;
- ``temperature_span``: ``[low, high]`` (°C), the lowest and highest start temperature of the
  scene (liquid, pours, cup, air), which bound every temperature of the run; ``null`` for a
  run without heat;
- ``fields``: every per-particle array the frames hold, as name -> trailing shape (``[3]`` a
  vector per particle, ``[]`` a number);
- ``objects``: the solids in ``objects/``: name, model, material and file (relative to the run
  folder) of each.

Runs written before these fields existed (format 1 without them) still open: the reader then
learns them once from ``scene.toml``, the first frame and ``objects/objects.json``.

Per frame: ``time`` (float64 scalar, s), ``index`` (int64 scalar), ``positions`` (n, 3) m,
``velocities`` (n, 3) m/s, ``densities`` (n,) kg/m^3, ``colors`` (n, 3) linear RGB, ``ids`` (n,)
stable particle ids, plus any extra named arrays (``fraction_<liquid>`` mass fractions,
``temperature`` °C, ...). Floating arrays are stored as float32; integer and boolean arrays keep
their dtype. A frame may also carry a checkpoint, the simulation's exact state (entries named
``state__<name>``, stored with their own dtype, float64 included), from which ``--resume``
continues a run.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

__all__ = [
    "DERIVED",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "REQUIRED_ARRAYS",
    "STATUSES",
    "OutputError",
    "frame_filename",
]

FORMAT_NAME = "coffeesim-run"
FORMAT_VERSION = 1
"""The fields readers need were added to format 1 without a new version: an older coffeesim
reads a run of today as it always did, ignoring them."""

SCENE_FILE = "scene.toml"
RUN_FILE = "run.json"
FRAMES_DIR = "frames"
OBJECTS_DIR = "objects"
OBJECTS_FILE = "objects.json"
DERIVED = ("preview.mp4", "render.mp4", "export")
"""What coffeesim makes from a run inside its folder by default (the preview video, the
render, the exports): replaced runs lose these too, so none of them shows another run."""

STATUSES = ("running", "finished", "cancelled", "failed")
FINAL_STATUSES = STATUSES[1:]

# name -> trailing shape (the leading dimension is the particle count n)
REQUIRED_ARRAYS: Mapping[str, tuple[int, ...]] = MappingProxyType(
    {
        "positions": (3,),
        "velocities": (3,),
        "densities": (),
        "colors": (3,),
        "ids": (),
    }
)
SCALARS = ("time", "index")
STATE_PREFIX = "state__"

FRAME_RE = re.compile(r"^(\d{6,})\.npz$")
ENTRY_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class OutputError(RuntimeError):
    """A run folder or one of its files cannot be written or read (one line, names the path)."""


def frame_filename(index: int) -> str:
    """File name of frame ``index`` inside ``frames/`` (``000042.npz``)."""
    return f"{index:06d}.npz"


def reason(exc: BaseException) -> str:
    """The words of an exception for a one-line error (an OSError's without its errno)."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc) or type(exc).__name__


def list_frames(frames_dir: Path) -> set[int]:
    """The indices of the complete frame files in frames_dir (none if it is missing)."""
    try:
        names = os.listdir(frames_dir)
    except FileNotFoundError:
        return set()
    except OSError as exc:
        raise OutputError(f"cannot read {frames_dir}: {reason(exc)}") from exc
    found = set()
    for name in names:
        m = FRAME_RE.match(name)
        if m:
            found.add(int(m.group(1)))
    return found


def count_contiguous(indices: set[int]) -> int:
    """How many frames 0, 1, ... k-1 are all there (the run's frames end at the first gap)."""
    n = 0
    while n in indices:
        n += 1
    return n
