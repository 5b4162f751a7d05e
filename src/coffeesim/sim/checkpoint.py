"""Checkpoints: what a run needs to go on from a frame exactly as if it had never stopped.

Every frame file carries one (``FrameWriter.write_frame``): every particle field in its
current internal order (``p_<name>``), the time, the step count (which sets the reordering
schedule), the solver's last time step, the run summary's counters (SUMMARY_CARRIED, so a
resumed run's summary adds up), the next particle id, the guards' count of compressed steps
and, with heat, the cup's temperature. Resumed from frame k, a run's later frames come out
byte-identical to those of the run that never stopped.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..runfolder import OutputError, open_cache
from ..scene import scene_to_toml
from ..sph.state import ParticleState

if TYPE_CHECKING:
    from .simulation import Simulation

SUMMARY_CARRIED = ("escaped", "wall_hits", "emitted", "emitted_volume", "pour_skipped")
"""The RunSummary counters a checkpoint carries, as ``summary_<name>`` (int64 or float64 as
the summary's field)."""


def capture(sim: Simulation) -> dict[str, np.ndarray]:
    """The checkpoint of the simulation as it is now (see the module docstring)."""
    out = {f"p_{name}": arr for name, arr in sim.state.fields.items()}
    out["sim_time"] = np.float64(sim.time)
    out["sim_steps"] = np.int64(sim.steps)
    out["solver_last_dt"] = np.float64(sim.solver.last_dt)
    for name in SUMMARY_CARRIED:
        value = getattr(sim.summary, name)
        out[f"summary_{name}"] = np.float64(value) if isinstance(value, float) else np.int64(value)
    out["next_id"] = np.int64(sim.next_id)
    out["guard_compressed_steps"] = np.int64(sim.guards.compressed_steps)
    if sim.heat is not None and sim.heat.cup is not None:
        out["heat_cup_temperature"] = np.float64(sim.heat.cup.temperature)
    return out


def restore(sim: Simulation, checkpoint: dict[str, np.ndarray]) -> None:
    """Puts the simulation (of the same scene) in the state a checkpoint recorded."""
    fields = {k[2:]: np.array(v) for k, v in checkpoint.items() if k.startswith("p_")}
    sim.state = ParticleState(**fields)
    sim.time = float(checkpoint["sim_time"])
    sim.steps = int(checkpoint["sim_steps"])
    sim.solver.last_dt = float(checkpoint["solver_last_dt"])
    for name in SUMMARY_CARRIED:
        kind = type(getattr(sim.summary, name))
        setattr(sim.summary, name, kind(checkpoint[f"summary_{name}"]))
    sim.next_id = int(checkpoint["next_id"])
    sim.guards.compressed_steps = int(checkpoint["guard_compressed_steps"])
    if "heat_cup_temperature" in checkpoint and sim.heat is not None and sim.heat.cup:
        sim.heat.cup.temperature = float(checkpoint["heat_cup_temperature"])
    sim.summary.particles = len(sim.state)


def resume(sim: Simulation, out: Path) -> int:
    """Restores the state of the last frame in the run folder out; returns the index of the
    next frame to write (0: nothing to resume from, start anew)."""
    if not out.exists():
        return 0
    cache = open_cache(out)
    if cache.scene_toml != scene_to_toml(sim.scene):
        raise OutputError(f"cannot resume {out}: it holds a run of a different scene")
    done = len(cache)
    if done == 0:
        return 0
    try:
        restore(sim, cache.state(done - 1))
    except (KeyError, ValueError) as exc:
        raise OutputError(
            f"cannot resume {out}: frame {done - 1} holds an incomplete checkpoint ({exc})"
        ) from None
    return done
