"""Inflow emitters: a stream of liquid entering through a circular nozzle at a set flow rate.

A nozzle is a disc (centre, unit direction, diameter). The emitter fills the disc with a square
lattice at the particle spacing s (at least one site, the centre) and sends out one layer of
those N sites every ``interval`` = N s³ / Q seconds, moving at u = s / interval along the
direction, so the layers leave one spacing apart, each particle stands for the volume s³ of
the lattice the liquid has at rest, and the emitted volume is Q × time to within one layer.
This is how SPlisHSPlasH's emitters work (Bender et al., SPlisHSPlasH documentation, "Emitter"),
with the layer count derived from the time: the particles a step emits depend only on the
step's time interval, so a run continued from a checkpoint emits exactly what an
uninterrupted run does.

A new particle is held on its straight exit path, at the exit velocity, for its first
GUIDED_LAYERS layer intervals (SPlisHSPlasH's emitters likewise move particles kinematically
until they leave the emitter): the nozzle is an inflow, so nothing (adhesion to the spout,
cohesion with a drop hanging below it) pulls liquid back into the place the next layer is
emitted, which would put two particles almost on top of each other.

The exit speed u follows from the flow rate and the lattice's cross-section N s², which differs
from the nozzle's area when the nozzle spans only a few spacings; keeping the flow rate exact
is what a pour is for, so u gives way (``speed`` tells what it is).
"""

from __future__ import annotations

import math

import numpy as np

GUIDED_LAYERS = 2
"""Layer intervals a new particle is held on its exit path (it then is two spacings out)."""


def disc_lattice(diameter: float, spacing: float) -> np.ndarray:
    """In-plane offsets (k, 2) [m] of the square-lattice sites within a disc of the diameter.

    The lattice is centred on the disc, or shifted by half a spacing when that fits more
    sites in (an even number of sites across fits a disc better); never empty.
    """
    r = 0.5 * diameter
    n = math.ceil(r / spacing) + 1
    best = np.zeros((1, 2))
    for shift in (0.0, 0.5):
        g = (np.arange(-n, n + 1) + shift) * spacing
        u, v = np.meshgrid(g, g, indexing="ij")
        pts = np.stack([u.ravel(), v.ravel()], axis=1)
        inside = pts[(pts**2).sum(axis=1) <= r * r * (1 + 1e-9)]
        if len(inside) > len(best) or (len(inside) == len(best) and shift == 0.0):
            best = inside if len(inside) else best
    return best


def _plane_basis(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to direction and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(direction[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    a = np.cross(direction, helper)
    a /= np.linalg.norm(a)
    return a, np.cross(direction, a)


class Emitter:
    """One nozzle pouring between start and stop (see the module docstring).

    position [m] (3,), direction (3,) (normalised here), diameter [m], flow_rate [m³/s],
    start and stop [s] (stop may be inf), spacing [m].
    """

    def __init__(self, position, direction, diameter, flow_rate, start, stop, spacing):
        self.position = np.asarray(position, dtype=np.float64)
        d = np.asarray(direction, dtype=np.float64)
        self.direction = d / np.linalg.norm(d)
        self.diameter = float(diameter)
        self.flow_rate = float(flow_rate)
        self.start = float(start)
        self.stop = float(stop)
        a, b = _plane_basis(self.direction)
        uv = disc_lattice(self.diameter, spacing)
        self.layer = self.position + uv[:, :1] * a + uv[:, 1:] * b  # sites of one layer [m]
        self.layer_volume = len(uv) * spacing**3  # m^3
        self.interval = self.layer_volume / self.flow_rate  # s between layers
        self.speed = spacing / self.interval  # m/s, exit speed

    @property
    def layer_size(self) -> int:
        """Particles per layer."""
        return len(self.layer)

    def layers_by(self, t: float) -> int:
        """Layers emitted by time t [s]. Layer k leaves at start + (k + 1/2) × interval, for the
        times before stop: the middle of the time its volume takes to flow, so the volume
        emitted by any time is within half a layer of Q × (time poured)."""
        poured = min(t, self.stop) - self.start
        if poured <= 0.0:
            return 0
        return max(0, math.ceil(poured / self.interval - 0.5))

    def emitted_volume(self, t: float) -> float:
        """Volume [m³] emitted by time t [s]."""
        return self.layers_by(t) * self.layer_volume

    @property
    def guide_time(self) -> float:
        """How long [s] a new particle is held on its exit path."""
        return GUIDED_LAYERS * self.interval

    def emit(self, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Particles of the layers that leave in (t0, t1] [s], placed where they are at t1.

        Returns positions [m] (k, 3), velocities [m/s] (k, 3) and the times [s] (k,) they
        left: a layer that left at t_k has moved u (t1 - t_k) along the direction.
        """
        first, last = self.layers_by(t0), self.layers_by(t1)
        if last <= first:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        times = self.start + (np.arange(first, last) + 0.5) * self.interval
        shift = (self.speed * (t1 - times))[:, None, None] * self.direction
        x = (self.layer[None, :, :] + shift).reshape(-1, 3)
        v = np.broadcast_to(self.speed * self.direction, x.shape).copy()
        return x, v, np.repeat(times, self.layer_size)
