"""Scenes the tests share, as the TOML text of a scene file, and what a run leaves to compare.

Units are the scene file's, SI: lengths and positions in m, times in s, densities in kg/m^3,
viscosities in Pa s, flow rates in m^3/s; y is up and the table top is y = 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import tomli_w

SOLVERS = ("dfsph", "wcsph", "classic")
"""The pressure solvers, in the order the parametrized tests take them."""

ORIGIN = (0.0, 0.0, 0.0)


def scene_toml(**tables: Mapping[str, Any] | Sequence[Mapping[str, Any]]) -> str:
    """The TOML text of a scene file, one keyword per table in the order given.

    A mapping writes the table ``[name]`` with its keys; a list of mappings writes ``[[name]]``
    once for each (``spawn``, ``pour``); a mapping as a key's value is an inline table (a
    pour's ``liquid``). Values are in the scene file's units (SI, see the module).
    """
    lines = []
    for name, table in tables.items():
        for entry in [table] if isinstance(table, Mapping) else table:
            lines.append(f"[{name}]" if isinstance(table, Mapping) else f"[[{name}]]")
            lines += [f"{key} = {_literal(value)}" for key, value in entry.items()]
    return "\n".join(lines) + "\n"


def tank_toml(tank_max, block, center=None, /, *, tank_min=ORIGIN, table=False, **tables) -> str:
    """A box-shaped tank from tank_min to tank_max (its corners, in m) holding one box of liquid
    of size block (m), centred at center (m); by default the block stands in the tank's
    corner at tank_min, its centre at tank_min + block / 2.

    table=False writes ``[table] enabled = false``, so that the tank's floor is the only one;
    table=True leaves the table at its default (on, at y = 0). The keywords ``tank`` and
    ``spawn`` add keys to those tables (``open_top``, ``distribution``, ``velocity``, ...);
    every other keyword is one more table, as :func:`scene_toml` takes it (``simulation``,
    ``liquid``, ``pour``, ``physics``, ...).
    """
    if center is None:
        center = [lo + size / 2 for lo, size in zip(tank_min, block, strict=True)]
    tank_table = {"min": list(tank_min), "max": list(tank_max), **tables.pop("tank", {})}
    spawn = {**tables.pop("spawn", {}), "center": list(center), "size": list(block)}
    table_off = {} if table else {"table": {"enabled": False}}
    first = {name: tables.pop(name) for name in ("simulation", "liquid") if name in tables}
    return scene_toml(**first, tank=tank_table, **table_off, spawn=[spawn], **tables)


def small_still_tank(
    solver: str, spacing: float, surface_tension: float | None = 0.0, **simulation
) -> str:
    """A 4.8 cm cube of water at rest, at spacing (m), standing in the corner of an open
    4.8 x 9.6 x 4.8 cm tank with the table off: a small version of issue 16's still tank
    for the benchmarks that compare solvers on it. Surface tension [N/m] 0 by default (None:
    the preset's); further [simulation] keys (duration in s) as keywords."""
    water = {"preset": "water", "surface_tension": surface_tension}
    return tank_toml(
        (0.048, 0.096, 0.048),
        (0.048, 0.048, 0.048),
        simulation={"solver": solver, "particle_spacing": spacing, **simulation},
        liquid={k: v for k, v in water.items() if v is not None},
        tank={"open_top": True},
    )


def half_full_espresso_cup(spacing: float, duration: float, **simulation) -> str:
    """The built-in espresso cup standing at the origin, filled with espresso to half its
    capacity at spacing (m), run for duration (s) at 10 frames per second; further
    [simulation] keys (``solver``) as keywords."""
    return scene_toml(
        simulation={**simulation, "particle_spacing": spacing, "duration": duration, "fps": 10},
        liquid={"preset": "espresso"},
        cup={"model": "espresso-cup", "position": list(ORIGIN), "fill": 0.5},
    )


def run_example_frames(name: str, frames: int, run_dir: Path) -> None:
    """Run examples/<name>.toml into run_dir for its first ``frames`` frame intervals (so
    frames + 1 frames, the first at t = 0)."""
    from coffeesim.scene import load_scene
    from coffeesim.sim.simulation import Simulation

    path = Path(__file__).resolve().parents[1] / "examples" / f"{name}.toml"
    scene = load_scene(path)
    short = scene.simulation.model_copy(update={"duration": frames / scene.simulation.fps})
    Simulation(scene.model_copy(update={"simulation": short}), base_dir=path.parent).run(run_dir)


def frame_bytes(run_dir: Path) -> list[bytes]:
    """The bytes of each frame file a run wrote into run_dir/frames, in frame order."""
    return [p.read_bytes() for p in sorted((run_dir / "frames").glob("*.npz"))]


def _literal(value: Any) -> str:
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {_literal(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_literal(item) for item in value) + "]"
    return tomli_w.dumps({"v": value})[len("v = ") :].rstrip("\n")
