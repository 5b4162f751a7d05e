"""The USD stage opens in real Blender (``bpy``, Blender as a Python module): its own USD
importer (File > Import > USD) reads the frame range, the liquid's changing mesh, the cup's
material and the cameras. Blender runs in a child process, so that its own bundled libraries
(USD, OpenImageIO, LLVM) never share a process with the test session's."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from blender_python import bpy_missing
from coffeesim.export import export_run
from coffeesim.render.cameras import CAMERAS
from test_export import make_run

pytest.importorskip(
    "pxr", reason="Pixar's USD library (usd-core) is not installed: pip install -e '.[usd]'"
)
if bpy_missing() is not None:
    pytest.skip(bpy_missing(), allow_module_level=True)

IMPORT = """
import json, sys
import bpy

bpy.ops.wm.read_factory_settings(use_empty=True)
result = bpy.ops.wm.usd_import(filepath=sys.argv[1])
scene = bpy.context.scene
liquid = bpy.data.objects["liquid"]
counts = {}
for f in range(scene.frame_start, scene.frame_end + 1):
    scene.frame_set(f)
    counts[f] = len(liquid.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.vertices)
cup = bpy.data.objects["cup"]
scene.frame_set(scene.frame_end)
shown = liquid.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
liquid_material = bpy.data.materials["liquid"].node_tree
print(json.dumps({
    "liquid_attributes": sorted(shown.attributes.keys()),
    "liquid_shader": sorted(
        (link.from_node.type, getattr(link.from_node, "attribute_name", ""), link.to_socket.name)
        for link in liquid_material.links
    ),
    "result": sorted(result),
    "frames": [scene.frame_start, scene.frame_end],
    "counts": counts,
    "cup_materials": [m.name for m in cup.data.materials if m],
    "cup_shader": [n.type for n in cup.data.materials[0].node_tree.nodes],
    "cameras": {o.name: o.data.angle_y for o in bpy.data.objects if o.type == "CAMERA"},
}))
"""


def blender(script: str, *args: str) -> dict:
    """Run ``script`` in a child Python that imports bpy; its last stdout line, as JSON."""
    done = subprocess.run(
        [sys.executable, "-c", script, *args], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_stage_opens_in_blender(tmp_path):
    import math

    import numpy as np
    from pxr import Usd, UsdGeom

    run = make_run(tmp_path / "run", sizes=(0, 27, 64, 125))
    export_run(run, tmp_path / "out", ["usd"])
    stage_file = tmp_path / "out" / "usd" / "run.usdc"
    got = blender(IMPORT, str(stage_file))
    assert got["result"] == ["FINISHED"]
    assert got["frames"] == [0, 3]  # the run's frames 0-3
    stage = Usd.Stage.Open(str(stage_file))
    points = UsdGeom.Mesh(stage.GetPrimAtPath("/run/liquid")).GetPointsAttr()
    want = {str(t): len(points.Get(t)) for t in range(4)}
    assert got["counts"] == want
    assert want["0"] == 0 and len(set(want.values())) == 4  # the count changes every frame
    assert got["cup_materials"] == ["ceramic"]
    # the liquids' mix colour arrives as a vertex colour that the liquid's material reads
    assert "displayColor" in got["liquid_attributes"]
    assert ["ATTRIBUTE", "displayColor", "Base Color"] in got["liquid_shader"]
    assert "BSDF_PRINCIPLED" in got["cup_shader"]  # UsdPreviewSurface as Blender's Principled
    assert set(got["cameras"]) == {name.replace("-", "_") for name in CAMERAS}
    # Blender's camera sees the preset's 30° vertical field of view
    np.testing.assert_allclose(list(got["cameras"].values()), math.radians(30.0), rtol=1e-5)
