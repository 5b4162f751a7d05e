"""The whole run as one USD stage (``usd/run.usdc``), written with Pixar's USD (``usd-core``:
``pxr.Usd``, ``UsdGeom``, ``UsdShade``, ``Sdf``, ``Gf``, ``Vt``; https://openusd.org).

References: the UsdGeom schemas (Mesh, Points, Camera; https://openusd.org/release/api/
usd_geom_page_front.html), the UsdPreviewSurface specification
(https://openusd.org/release/spec_usdpreviewsurface.html) and the crate file format's
incremental save (https://openusd.org/release/glossary.html#crate-file-format).

Prims (``/run`` is the default prim)::

    /run/liquid              UsdGeomMesh: the liquid surface of every frame (the surface
                             ``--format obj`` writes), points m, faceVertexCounts/Indices and
                             vertex normals time-sampled, primvars:displayColor per vertex
                             (linear RGB, the mean of the 4 nearest particles: the liquids' mix)
    /run/particles           UsdGeomPoints: points m, widths m (one particle spacing: the
                             particle's diameter), velocities m/s, ids, primvars:displayColor,
                             primvars:density kg/m³ and one primvar per extra per-particle array
                             (temperature °C, fraction_<liquid>, ...), all time-sampled
    /run/objects/<name>      UsdGeomMesh: cup, machine, table, tank, static, each bound to ...
    /run/materials/<look>    ... a UsdPreviewSurface material (ceramic, glass, metal, plastic,
                             wood; liquid for the surface and particles, reading displayColor)
    /run/cameras/<preset>    UsdGeomCamera per camera preset of ``coffeesim render`` (hyphens
                             become underscores: three_quarter, close_up), placed as the VTK
                             renderer places it for this run

Stage metadata: ``upAxis = "Y"``, ``metersPerUnit = 1``; the time code of a frame is its index
in the run, ``startTimeCode``/``endTimeCode`` are the first and last frame exported and
``timeCodesPerSecond`` = ``framesPerSecond`` = the run's fps.

Streaming: the layer is saved after every frame. A crate (``.usdc``) layer's save is
incremental (it appends what is new) and leaves the saved values on disk, read back on demand,
so memory does not grow with the frame count (measured: 60 frames of 200k points, 129 MB
resident throughout, against 149-263 MB growing when saved once at the end).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..colors import srgb_to_linear
from ..render.cameras import CAMERAS, CameraPose, camera_pose, union_box
from .ply import extra_columns

__all__ = ["STAGE_FILE", "UsdStageWriter", "prim_name"]

STAGE_FILE = "run.usdc"
ROOT = "/run"

ASPECT = 16.0 / 9.0
"""Width over height of the cameras' film (coffeesim render's default 1280x720)."""

FOCAL_LENGTH = 0.5
"""Camera focal length in tenths of a scene unit (USD's convention): 50 mm at 1 m per unit.
Only its ratio to the apertures (the field of view) matters."""

# UsdPreviewSurface inputs per look: the VTK renderer's colours (render.scene_view.LOOKS, sRGB,
# turned linear here), with roughness, metalness and glass's transmission (opacity with an IOR,
# the spec's refraction) for renderers that shade physically.
SURFACES: dict[str, dict[str, float]] = {
    "ceramic": dict(roughness=0.25, metallic=0.0, clearcoat=1.0, clearcoatRoughness=0.05),
    "glass": dict(roughness=0.02, metallic=0.0, opacity=0.1, ior=1.5),
    "metal": dict(roughness=0.35, metallic=1.0),
    "plastic": dict(roughness=0.45, metallic=0.0),
    "wood": dict(roughness=0.7, metallic=0.0),
}
LIQUID_SURFACE = dict(roughness=0.08, metallic=0.0, ior=1.34)
"""The liquid's look: its colour from displayColor, glossy, water's index of refraction."""


def prim_name(name: str) -> str:
    """A valid USD prim or property name for ``name`` (other characters become ``_``)."""
    out = re.sub(r"[^A-Za-z0-9_]", "_", name)
    return out if out and not out[0].isdigit() else f"_{out}"


def _vec3f(a: np.ndarray):
    from pxr import Vt

    return Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(a, dtype=np.float32).reshape(-1, 3))


def _floats(a: np.ndarray):
    from pxr import Vt

    return Vt.FloatArray.FromNumpy(np.ascontiguousarray(a, dtype=np.float32).ravel())


def _ints(a: np.ndarray):
    from pxr import Vt

    return Vt.IntArray.FromNumpy(np.ascontiguousarray(a, dtype=np.int32).ravel())


def _extent(points: np.ndarray, pad: float = 0.0):
    from pxr import Vt

    if len(points) == 0:
        return Vt.Vec3fArray.FromNumpy(np.zeros((2, 3), np.float32))
    p = np.asarray(points, dtype=np.float32)
    return _vec3f(np.stack([p.min(axis=0) - pad, p.max(axis=0) + pad]))


class UsdStageWriter:
    """Writes one run's stage to ``path`` (a new ``.usdc`` file): create it, call
    :meth:`write_objects` and :meth:`write_cameras` once, :meth:`write_frame` per frame (in
    time order), then :meth:`close`. Any pxr error surfaces as an OSError naming the file."""

    def __init__(self, path: str | Path, fps: float, frames: range, spacing: float, info: dict):
        from pxr import Sdf, Usd, UsdGeom

        self.path = Path(path)
        self.spacing = float(spacing)
        layer = Sdf.Layer.CreateNew(str(self.path))
        if layer is None:
            raise OSError(f"cannot create the USD layer {self.path}")
        self._layer = layer
        stage = Usd.Stage.Open(layer)
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
        UsdGeom.SetStageMetersPerUnit(stage, 1.0)
        stage.SetStartTimeCode(frames.start)
        stage.SetEndTimeCode(frames[-1])
        stage.SetTimeCodesPerSecond(float(fps))
        stage.SetFramesPerSecond(float(fps))
        root = UsdGeom.Xform.Define(stage, ROOT)
        stage.SetDefaultPrim(root.GetPrim())
        layer.customLayerData = {"coffeesim": {k: str(v) for k, v in info.items()}}
        self.stage = stage
        self._materials: dict[str, object] = {}

        self.liquid = UsdGeom.Mesh.Define(stage, f"{ROOT}/liquid")
        self.liquid.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)  # a triangle mesh, as is
        self.liquid.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
        self._liquid_color = UsdGeom.PrimvarsAPI(self.liquid).CreatePrimvar(
            "displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex
        )
        self.particles = UsdGeom.Points.Define(stage, f"{ROOT}/particles")
        self.particles.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
        self._particle_vars = UsdGeom.PrimvarsAPI(self.particles)
        liquid = self._material("liquid", None, LIQUID_SURFACE, display_color=True)
        for prim in (self.liquid, self.particles):
            self._bind(prim, liquid)
        self.save()

    # -- materials ------------------------------------------------------------------------------
    def _material(self, name, srgb, inputs, display_color=False):
        from pxr import Gf, Sdf, UsdShade

        if name in self._materials:
            return self._materials[name]
        path = f"{ROOT}/materials/{prim_name(name)}"
        material = UsdShade.Material.Define(self.stage, path)
        shader = UsdShade.Shader.Define(self.stage, f"{path}/surface")
        shader.CreateIdAttr("UsdPreviewSurface")
        colour = shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f)
        if display_color:
            reader = UsdShade.Shader.Define(self.stage, f"{path}/display_color")
            reader.CreateIdAttr("UsdPrimvarReader_float3")
            # a string since USD 20.11 (UsdPreviewSurface spec), a token before
            reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set("displayColor")
            out = reader.CreateOutput("result", Sdf.ValueTypeNames.Float3)
            colour.ConnectToSource(out)
        else:
            colour.Set(Gf.Vec3f(*(float(c) for c in srgb_to_linear(np.asarray(srgb)))))
        for key, value in inputs.items():
            shader.CreateInput(key, Sdf.ValueTypeNames.Float).Set(float(value))
        surface = shader.CreateOutput("surface", Sdf.ValueTypeNames.Token)
        material.CreateSurfaceOutput().ConnectToSource(surface)
        self._materials[name] = material
        return material

    @staticmethod
    def _bind(geom, material) -> None:
        from pxr import UsdShade

        UsdShade.MaterialBindingAPI.Apply(geom.GetPrim()).Bind(material)

    # -- static content -------------------------------------------------------------------------
    def write_objects(self, objects: Sequence) -> None:
        """The scene's solids (cache SceneObjects) as static meshes with their materials."""
        from pxr import UsdGeom

        from ..render.scene_view import LOOKS

        UsdGeom.Scope.Define(self.stage, f"{ROOT}/objects")
        for obj in objects:
            mesh = UsdGeom.Mesh.Define(self.stage, f"{ROOT}/objects/{prim_name(obj.name)}")
            mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
            faces = np.asarray(obj.faces)
            mesh.CreatePointsAttr(_vec3f(obj.vertices))
            mesh.CreateFaceVertexCountsAttr(_ints(np.full(len(faces), 3)))
            mesh.CreateFaceVertexIndicesAttr(_ints(faces))
            mesh.CreateExtentAttr(_extent(obj.vertices))
            mesh.GetPrim().SetCustomDataByKey("coffeesim:model", str(obj.model))
            look = LOOKS[obj.material]
            self._bind(mesh, self._material(obj.material, look["color"], SURFACES[obj.material]))
        self.save()

    def write_cameras(self, framed: np.ndarray, object_boxes: dict[str, np.ndarray]) -> None:
        """A camera per preset, looking at ``framed`` (cameras.scene_box: the cup, tank and the
        run's liquid) as ``coffeesim render`` does; ``object_boxes`` (name -> box, m) place the
        close-up and the top camera's near plane, and bound the far plane."""
        from pxr import UsdGeom

        UsdGeom.Scope.Define(self.stage, f"{ROOT}/cameras")
        everything = union_box([framed, *object_boxes.values()])
        for name in CAMERAS:
            pose = camera_pose(name, framed, object_boxes.get("cup"))
            self._camera(f"{ROOT}/cameras/{prim_name(name)}", pose, everything)
        self.save()

    def _camera(self, path: str, pose: CameraPose, everything: np.ndarray) -> None:
        from pxr import Gf, UsdGeom

        camera = UsdGeom.Camera.Define(self.stage, path)
        eye = Gf.Vec3d(*pose.position)
        # SetLookAt gives the view matrix (world to camera, looking down -z); the prim's
        # transform is its inverse.
        view = Gf.Matrix4d().SetLookAt(eye, Gf.Vec3d(*pose.focal_point), Gf.Vec3d(*pose.up))
        camera.AddTransformOp().Set(view.GetInverse())
        camera.CreateProjectionAttr(UsdGeom.Tokens.perspective)
        vertical = 2.0 * FOCAL_LENGTH * np.tan(np.radians(pose.view_angle) / 2.0)
        camera.CreateFocalLengthAttr(FOCAL_LENGTH)
        camera.CreateVerticalApertureAttr(float(vertical))
        camera.CreateHorizontalApertureAttr(float(vertical * ASPECT))
        corners = np.array(np.meshgrid(*everything.T)).reshape(3, -1).T
        far = 1.5 * float(np.linalg.norm(corners - np.asarray(pose.position), axis=1).max())
        near = pose.near if pose.near is not None else max(1e-3, far * 1e-4)
        camera.CreateClippingRangeAttr(Gf.Vec2f(float(near), far))

    # -- frames ---------------------------------------------------------------------------------
    def write_frame(self, frame, surface: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Frame ``frame`` (a cache Frame) at time code ``frame.index``: ``surface`` is its
        liquid surface (vertices m, faces, unit vertex normals), as the OBJ export has it."""
        from pxr import Sdf, UsdGeom, Vt

        from .driver import nearest_mean

        t = frame.index
        v, f, normals = surface
        mesh = self.liquid
        mesh.GetPointsAttr().Set(_vec3f(v), t)
        mesh.GetFaceVertexCountsAttr().Set(_ints(np.full(len(f), 3)), t)
        mesh.GetFaceVertexIndicesAttr().Set(_ints(f), t)
        mesh.GetNormalsAttr().Set(_vec3f(normals), t)
        mesh.GetExtentAttr().Set(_extent(v), t)
        colours = nearest_mean(v, frame.positions, frame.colors) if len(v) else np.zeros((0, 3))
        self._liquid_color.Set(_vec3f(colours), t)

        n = frame.count
        points = self.particles
        points.GetPointsAttr().Set(_vec3f(frame.positions), t)
        points.GetVelocitiesAttr().Set(_vec3f(frame.velocities), t)
        points.GetWidthsAttr().Set(_floats(np.full(n, self.spacing)), t)
        points.GetIdsAttr().Set(Vt.Int64Array.FromNumpy(np.asarray(frame.ids, np.int64)), t)
        points.GetExtentAttr().Set(_extent(frame.positions, 0.5 * self.spacing), t)
        arrays = {"displayColor": (frame.colors, Sdf.ValueTypeNames.Color3fArray)}
        arrays["density"] = (frame.densities, Sdf.ValueTypeNames.FloatArray)
        taken = ("displayColor", "displayOpacity", "density", "widths", "normals")
        for name, column in extra_columns(frame.extra, n, taken=taken).items():
            arrays[prim_name(name)] = (column, Sdf.ValueTypeNames.FloatArray)
        for name, (values, kind) in arrays.items():
            primvar = self._particle_vars.GetPrimvar(name)
            if not primvar:
                primvar = self._particle_vars.CreatePrimvar(name, kind, UsdGeom.Tokens.vertex)
            vt = _vec3f(values) if kind == Sdf.ValueTypeNames.Color3fArray else _floats(values)
            primvar.Set(vt, t)
        for primvar in self._particle_vars.GetAuthoredPrimvars():
            # an array an earlier frame had and this one lacks: empty here, not held over
            if primvar.GetPrimvarName() not in arrays:
                primvar.Set(_floats(np.zeros(0)), t)
        self.save()

    # -- file -----------------------------------------------------------------------------------
    def save(self) -> None:
        """Write what is new to the file; OSError if USD cannot (a full disk, say)."""
        try:
            saved = self._layer.Save()
        except Exception as exc:  # pxr.Tf.ErrorException carries USD's own message
            raise OSError(f"cannot save the USD stage {self.path}: {exc}") from exc
        if not saved:
            raise OSError(f"cannot save the USD stage {self.path}")

    def close(self) -> None:
        """Save and release the layer (the file can then be moved)."""
        self.save()
        self.stage = None
        self._layer = None
        self._materials.clear()
        self.liquid = self.particles = self._particle_vars = self._liquid_color = None
