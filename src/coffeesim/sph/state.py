"""The particle state: a set of named per-particle arrays.

Every quantity a particle carries lives in ``fields`` under a name, so new ones (per-liquid
fractions, temperature, a solver's warm-start values) slot in and are reordered, appended
and removed together with positions and velocities. Standard names and units:

- ``x`` positions [m], (n, 3) float64
- ``v`` velocities [m/s], (n, 3) float64
- ``mass`` [kg], (n,)
- ``density`` [kg/m^3], (n,), the last SPH estimate
- ``color`` linear RGB, (n, 3) float32
- ``id`` stable particle ids, (n,) int64

``version`` changes whenever particles are added, removed, reordered or put somewhere by
hand (``place``), and no two states share one: what is built from a state's particles (the
solver's neighbour lists) checks it and is rebuilt when it changed.
"""

from __future__ import annotations

from itertools import count

import numpy as np

_versions = count(1)
"""Source of ParticleState versions, unique over all the states of the process."""


class ParticleState:
    """Named arrays of equal length n (the particle count)."""

    def __init__(self, **fields: np.ndarray):
        self.fields: dict[str, np.ndarray] = {}
        self.version = next(_versions)
        for name, arr in fields.items():
            self.add(name, arr)

    def __len__(self) -> int:
        return len(next(iter(self.fields.values()))) if self.fields else 0

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]

    def __contains__(self, name: str) -> bool:
        return name in self.fields

    def add(self, name: str, array: np.ndarray) -> None:
        """Adds or replaces a field (a contiguous array whose first axis is the particle)."""
        array = np.ascontiguousarray(array)
        if self.fields and len(array) != len(self):
            raise ValueError(f"field {name!r} has {len(array)} entries for {len(self)} particles")
        self.fields[name] = array

    def ensure(self, name: str, shape_tail=(), dtype=np.float64, fill=0.0) -> np.ndarray:
        """The field `name`, created filled with `fill` if the state does not have it yet."""
        if name not in self.fields:
            self.fields[name] = np.full((len(self), *shape_tail), fill, dtype=dtype)
        return self.fields[name]

    def reorder(self, perm: np.ndarray) -> None:
        """Permutes every field: particle k becomes old particle perm[k]."""
        for name, arr in self.fields.items():
            self.fields[name] = np.ascontiguousarray(arr[perm])
        self.version = next(_versions)

    def keep(self, mask: np.ndarray) -> None:
        """Keeps only the particles where mask is true (e.g. to drop escaped particles)."""
        for name, arr in self.fields.items():
            self.fields[name] = np.ascontiguousarray(arr[mask])
        self.version = next(_versions)

    def append(self, other: ParticleState) -> None:
        """Adds other's particles at the end; fields missing on either side are zero-filled."""
        names = set(self.fields) | set(other.fields)
        for name in sorted(names):
            a = self.fields.get(name)
            b = other.fields.get(name)
            if a is None:
                a = np.zeros((len(self), *b.shape[1:]), dtype=b.dtype)
            if b is None:
                b = np.zeros((len(other), *a.shape[1:]), dtype=a.dtype)
            self.fields[name] = np.ascontiguousarray(np.concatenate([a, b]))
        self.version = next(_versions)

    def place(self, where: np.ndarray, x: np.ndarray, v: np.ndarray) -> None:
        """Puts the particles selected by ``where`` (a mask or indices) at positions x [m]
        with velocities v [m/s], outside a solver's step (a pour guiding its new liquid)."""
        self.fields["x"][where] = x
        self.fields["v"][where] = v
        self.version = next(_versions)
