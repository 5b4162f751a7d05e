"""The desktop window (``coffeesim gui``): PySide6 widgets and a pyvistaqt 3D view over the same
scene model and Simulation as the command line. The only package of coffeesim that imports Qt.

- ``app``: the main window (tabs, File menu, Simulate / Cancel, status bar) and ``run_app``.
- ``forms``: fields bound to the scene (number with slider and unit, vector, choice).
- ``schema``: what the scene schema says about a field; the editor that validates each change.
- ``viewport``: the 3D view, camera presets and the timeline.
- ``worker``: the simulation in a QThread.
"""
