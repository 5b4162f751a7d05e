"""The wall safety net: the last resort that keeps particle centres out of the wall solids.

After a step's positions are integrated, a particle whose path from its old to its new
position entered a wall solid (a box grown by the margin, or a mesh's signed-distance grid;
geometry/sdf.py) is put back at the margin on the side it came from, its velocity's inward
part reversed times the solid's restitution (``safety_net_kernels.py``). Boxes first, then
the meshes, then the boxes again where a mesh's push led back into a box's margin. It is
counted: the walls' own forces should leave it almost nothing to do (issue 16).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from . import safety_net_kernels

if TYPE_CHECKING:
    from ..geometry.sdf import SignedDistanceGrid


def sdf_push_out(grid: SignedDistanceGrid, x_old: np.ndarray, x: np.ndarray, v: np.ndarray,
                 margin: float, restitution: float, hits: np.ndarray) -> None:  # fmt: skip
    """Keep the centres x (n, 3) [m] at least margin [m] outside the grid's solid, on the side
    of x_old, changing x and v [m/s] in place (``safety_net_kernels.sdf_safety_net``); hits
    (n,) int64 += 1 per corrected particle."""
    safety_net_kernels.sdf_safety_net(
        x_old, x, v, grid.values, grid.origin, grid.cell, grid.band, float(margin),
        float(restitution), hits,
    )  # fmt: skip


class SafetyNet:
    """Keeps particle centres out of the wall solids, at least ``margin`` [m] away: the boxes
    (grown by margin) first, then the signed-distance grids of mesh walls (cups, machines),
    each with its restitution (safety_net_kernels.py)."""

    def __init__(
        self, lo: np.ndarray, hi: np.ndarray, restitution: np.ndarray, margin: float,
        sdfs: Sequence[tuple[SignedDistanceGrid, float]] = (),
    ):  # fmt: skip
        self.solid_lo = np.asarray(lo, dtype=np.float64).reshape(-1, 3)
        self.solid_hi = np.asarray(hi, dtype=np.float64).reshape(-1, 3)
        self.lo = np.ascontiguousarray(self.solid_lo - margin)
        self.hi = np.ascontiguousarray(self.solid_hi + margin)
        self.restitution = np.ascontiguousarray(restitution, dtype=np.float64)
        self.margin = float(margin)
        self.sdfs = [(grid, float(r)) for grid, r in sdfs]

    def apply(self, x_old: np.ndarray, x: np.ndarray, v: np.ndarray) -> int:
        if len(x) == 0:
            return 0
        total = 0
        if len(self.lo):
            hits = np.zeros(len(x), dtype=np.int64)
            safety_net_kernels.box_safety_net(x_old, x, v, self.lo, self.hi, self.restitution, hits)
            total += int(hits.sum())
        for grid, restitution in self.sdfs:
            hits = np.zeros(len(x), dtype=np.int64)
            sdf_push_out(grid, x_old, x, v, self.margin, restitution, hits)
            total += int(hits.sum())
        if self.sdfs and len(self.lo):
            # Where a mesh meets a box (a cup on the table) its push can lead back into the
            # box's margin: a second box pass settles that wedge.
            hits = np.zeros(len(x), dtype=np.int64)
            safety_net_kernels.box_safety_net(x_old, x, v, self.lo, self.hi, self.restitution, hits)
            total += int(hits.sum())
        return total

    def inside_count(self, x: np.ndarray) -> int:
        """How many particle centres x (n, 3) [m] lie inside a wall solid (a box, not grown by
        the margin, or a signed-distance grid's solid)."""
        x = np.asarray(x, dtype=np.float64).reshape(-1, 3)
        inside = np.zeros(len(x), dtype=bool)
        for lo, hi in zip(self.solid_lo, self.solid_hi, strict=True):
            inside |= np.all((x > lo) & (x < hi), axis=1)
        for grid, _ in self.sdfs:
            inside |= grid.inside(x)
        return int(np.count_nonzero(inside))
