"""Whether Blender's Python module (bpy) loads here, asked of a child process (its bundled
libraries stay out of the test session): the tests that need it skip, with this reason, where
it does not."""

from __future__ import annotations

import functools
import importlib.util
import subprocess
import sys

INSTALL = "pip install -e '.[blender]'"


@functools.cache
def bpy_missing() -> str | None:
    """None if ``import bpy`` works in a child Python; else why not, in one line."""
    if importlib.util.find_spec("bpy") is None:
        return (
            f"Blender as a Python module (bpy) is not installed: {INSTALL} (bpy wheels exist "
            "for Python 3.11 on Linux x86-64, macOS and Windows)"
        )
    done = subprocess.run(
        [sys.executable, "-c", "import bpy"], capture_output=True, text=True, timeout=120
    )
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        return (
            f"bpy is installed but does not load: {last} (as root, bash .ci/system-deps.sh "
            "installs the X libraries it needs)"
        )
    return None
