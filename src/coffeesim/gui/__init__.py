"""The desktop window (``coffeesim gui``): PySide6 widgets and a pyvistaqt 3D view over the same
scene model and Simulation as the command line. The only package of coffeesim that imports Qt.

- ``app``: the main window (tabs, File menu with recent files, Simulate / Cancel, status bar)
  and ``run_app``.
- ``forms``: fields bound to the scene (number with slider and unit, vector, choice).
- ``gallery``: the Coffee tab's machine and cup galleries and their thumbnail loader.
- ``thumbnails``: the gallery pictures, rendered offscreen and cached on disk (no Qt; also run
  as ``python -m coffeesim.gui.thumbnails``).
- ``jobs``: File > Export and Render video: their dialogs and background jobs.
- ``render_job``: the render's child process (no Qt).
- ``editor``: the scene being edited, emitting ``changed``; its edits and the schema's word on
  each field are Qt-free, in ``coffeesim.scene.fields``.
- ``viewport``: the 3D view, camera presets, particles or surface, and the timeline.
- ``worker``: the simulation in a QThread.
"""
