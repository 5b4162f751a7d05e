"""The Help tab: how to use the window, what each field does and accepts (from the schema,
through the fields themselves), and the liquid presets' values."""

from __future__ import annotations

from collections.abc import Iterable

from PySide6.QtWidgets import QWidget

from ...scene import LIQUID_PRESETS

HELP_INTRO = """
<h2>coffeesim</h2>
<p>Pick a liquid on the <b>Main</b> tab (or set its density, viscosity and surface tension
yourself), a machine, a cup and the pour on <b>Coffee</b>, and press <b>Simulate</b>. The view on
the right shows the scene before the run, the liquid while it runs, and afterwards the timeline
under it scrubs and plays the frames. Drag in the view to orbit, scroll to zoom; the
<i>Camera</i> menu jumps to a preset.</p>
<p>Every field says what it is and what it accepts when you hover over it. A value outside the
allowed range is refused: the field keeps its old value, turns red, and its tooltip says why.
Changing a value that a preset set makes the liquid <i>custom</i> (Reset goes back to the
preset's values).</p>
<p>On <b>Coffee</b>, click a machine and a cup; the last tile, <i>Your file…</i>, takes a mesh
file of your own (OBJ, STL, PLY, GLB; set its <i>Scale</i> to 0.001 if it was modelled in
millimetres). Untick the cup's <i>Position</i> box to place the cup yourself.</p>
<p><b>File</b> saves the scene as a TOML file that <code>coffeesim run scene.toml</code> runs the
same way, and opens one (<i>Open recent</i> lists the last eight); <b>Open run folder</b> replays
any run, from here or from the command line, and shows its scene in the tabs.
<b>Export…</b> writes the last run's frames as particle files (PLY, VTK for ParaView) or
surface meshes (OBJ, PLY), and <b>Render video…</b>
makes an MP4, GIF or PNG stills of it, each with a progress dialog you can cancel (a cancelled
one leaves no partial file). The view's <i>Liquid</i> menu shows the particles or the liquid's
surface, reconstructed for the frame shown. Each Simulate writes its frames into a new folder
of this session, shown in the status bar. Small spacings make many particles: 1.5 mm is the
default scene's, 5&nbsp;mm to 1&nbsp;cm runs in seconds.</p>
"""


def help_html(fields: Iterable[tuple[str, str, QWidget]]) -> str:
    """The Help tab's page: how to use the window, then a row for each field (tab, label,
    widget: the window's ``fields``) with its unit, allowed values and what it does, then the
    liquid presets' values."""
    rows = []
    for tab, label, widget in fields:
        spec = getattr(widget, "spec", None)
        if spec is None:
            continue
        unit = getattr(widget, "unit", spec.unit) or "–"
        scale = getattr(widget, "scale", 1.0)
        allowed = spec.range_text(scale, unit if unit != "–" else "")
        allowed = allowed or ", ".join(spec.choices) or "any number"
        rows.append(
            f"<tr><td>{tab}</td><td><b>{label}</b></td><td>{unit}</td><td>{allowed}</td>"
            f"<td>{spec.description}</td></tr>"
        )
    table = (
        "<h3>What each parameter does</h3><table border='1' cellspacing='0' "
        "cellpadding='3'><tr><th>Tab</th><th>Field</th><th>Unit</th><th>Allowed</th>"
        f"<th>What it does</th></tr>{''.join(rows)}</table>"
    )
    presets = "".join(
        f"<tr><td><b>{n}</b></td><td>{p.density:g}</td><td>{p.viscosity:g}</td>"
        f"<td>{p.surface_tension:g}</td><td>{p.description}</td></tr>"
        for n, p in LIQUID_PRESETS.items()
    )
    presets = (
        "<h3>Sensible values: the liquid presets</h3><table border='1' cellspacing='0' "
        "cellpadding='3'><tr><th>Preset</th><th>kg/m³</th><th>Pa·s</th><th>N/m</th>"
        f"<th></th></tr>{presets}</table>"
    )
    return HELP_INTRO + table + presets
