"""The run folder's former import path, ``coffeesim.sim.cache``, for code written against it
(the USD exporter and Cycles renderer of issue 19, on their own branch): every name it had
still resolves. New code imports :mod:`coffeesim.runfolder` and
:mod:`coffeesim.geometry.solids`."""

from .. import runfolder
from ..geometry import solids


def __getattr__(name: str):
    for home in (runfolder, solids):
        if name in home.__all__:
            return getattr(home, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
