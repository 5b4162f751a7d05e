"""coffeesim: an SPH liquid simulator that pours coffee, espresso, milk and water.

The Python API: ``load_scene`` / ``Scene`` (the validated scene model), ``Simulation`` (set-up
and the step loop) and ``open_cache`` (a run's frames on disk).
"""

from .runfolder import open_cache
from .scene import Scene, SceneError, default_scene, load_scene, loads_scene, save_scene
from .sim.simulation import Simulation

__all__ = [
    "Scene",
    "SceneError",
    "Simulation",
    "default_scene",
    "load_scene",
    "loads_scene",
    "open_cache",
    "save_scene",
]
__version__ = "0.1.0"
