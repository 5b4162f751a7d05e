"""Photoreal pictures of a run through Blender's Cycles path tracer (``bpy``, Blender as a
Python module from PyPI; https://docs.blender.org/api/current/), headless on the CPU.

The scene is built in Blender from the run folder alone, as the VTK renderer's is: the solids
(``objects/``) in physically based materials, the liquid's surface reconstructed per frame
(``export.surface``, the surface ``--format obj`` writes) and the camera presets placed by
``cameras.camera_pose``, so a Cycles still frames the run as ``coffeesim render`` does. The
scene's y-up coordinates sit under one root object turned +90° about x, as Blender's own USD
importer does for a y-up stage.

Materials (Blender's Principled BSDF, after Burley 2012 "Physically-based shading at Disney"
and the OpenPBR surface it follows in Blender 4+):

- glass: full transmission at IOR 1.5, no roughness: it refracts what is behind and inside;
- ceramic: the VTK look's glaze colour, a clear coat (the glaze) over a body with subsurface
  scattering (Burley's diffusion profile, Christensen & Burley 2015) over 1.5 mm;
- metal: brushed steel, metallic with roughness 0.3; plastic: dark and rough; wood: a wave
  texture's wavering bands (the grain) between two browns;
- liquid: a water-like interface (IOR 1.34, Hale & Querry 1973) whose inside absorbs by the
  liquid's colour (Beer-Lambert: the absorption coefficient -ln(c)/d per channel makes a
  depth d = ``ABSORPTION_DEPTH`` of liquid transmit the colour c; Cycles' volume absorption).
  Scattering liquids (milk, a latte's mix) are drawn by subsurface scattering instead,
  blended per vertex by how much the liquid there scatters (the presets' ``scattering``,
  whole milk 1, mixed by the particles' fractions), so the mix in a cup shades between them.

Lighting: a soft studio world (the VTK view's background colours) and one large area light
above and in front. The denoiser is OpenImageDenoise (Intel) when the build has it.
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from ..colors import srgb_to_linear

__all__ = [
    "ABSORPTION_DEPTH",
    "BLENDER_INSTALL",
    "DEFAULT_SAMPLES",
    "CyclesScene",
    "bpy_available",
    "cycles_images",
    "milkiness",
    "particle_scattering",
]

DEFAULT_SAMPLES = 16
"""Path-traced samples per pixel by default: with OpenImageDenoise, a 1280x720 still of the
default scene's end frame costs 97 CPU seconds on this 2-core machine, under the issue's two
minutes when the two cores are free (benchmarks/README.md)."""

BLENDER_INSTALL = 'pip install "coffeesim[blender]"'

ABSORPTION_DEPTH = 0.025
"""m: the depth of liquid through which the transmitted light has the liquid's colour: about
twice an espresso's depth in its cup, the way down to the bottom and back up."""

MILKY = (0.05, 0.3)
"""Scattering strengths (the liquid presets' ``scattering``, whole milk 1) between which a
liquid goes from clear and absorbing (water 0.001, coffee 0.01, espresso 0.05) to scattering
(skimmed milk 0.5, milk 1): the two shaders blend by a smooth step over this range."""

LIQUID_IOR = 1.34
WORLD_COLORS = ("#f6f4f0", "#c9c4bc")  # sRGB, top and bottom, as the VTK view's background
WORLD_STRENGTH = 0.35
"""The world's light: with the key light, a white glaze just short of white in Standard view."""
LIGHT_POWER = 10.0
"""W per m² of the scene's extent squared: the key light's power, so that it lights a cup
alike however large the scene around it is."""


def bpy_available() -> bool:
    """Whether Blender's Python module can be imported here."""
    return importlib.util.find_spec("bpy") is not None


def _linear(srgb) -> tuple[float, float, float, float]:
    c = srgb_to_linear(np.asarray(srgb, dtype=np.float64))
    return (float(c[0]), float(c[1]), float(c[2]), 1.0)


def _hex(code: str) -> tuple[float, float, float, float]:
    return _linear([int(code[k : k + 2], 16) / 255.0 for k in (1, 3, 5)])


def absorption(color) -> tuple[tuple[float, float, float, float], float]:
    """Cycles' Volume Absorption (colour, density [1/m]) for a liquid of linear colour ``color``.

    Cycles absorbs σ = density · (1 − colour) per m; Beer-Lambert's σ = −ln(c) / d lets a depth
    d of liquid transmit c. The density is the largest σ, the colour what makes the others."""
    c = np.clip(np.asarray(color, dtype=np.float64), 1e-4, 1.0)
    sigma = -np.log(c) / ABSORPTION_DEPTH
    density = float(max(sigma.max(), 1e-6))
    rgb = 1.0 - sigma / density
    return (float(rgb[0]), float(rgb[1]), float(rgb[2]), 1.0), density


def milkiness(scattering: np.ndarray) -> np.ndarray:
    """Per scattering strength, 0 for a clear, absorbing liquid, 1 for a milky one (MILKY)."""
    x = np.clip((np.asarray(scattering, float) - MILKY[0]) / (MILKY[1] - MILKY[0]), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def particle_scattering(frame, liquids: Sequence) -> np.ndarray:
    """Each particle's scattering strength (n,): its liquids' (scene.Liquid ``scattering``)
    weighted by its ``fraction_<liquid>`` arrays, or the one liquid's when the frame has none."""
    from ..sph.mixing_cleary1999 import liquid_array_names

    names = liquid_array_names(liquids)
    strength = np.array([liq.scattering for liq in liquids], dtype=np.float64)
    if len(liquids) > 1 and all(name in frame.extra for name in names):
        fractions = np.stack([np.asarray(frame.extra[name], float) for name in names], axis=1)
        return fractions @ strength
    return np.full(frame.count, strength[0])


def _look_at(position, focal_point, up) -> np.ndarray:
    """4x4 transform of a camera at ``position`` looking at ``focal_point`` (its local -z) with
    ``up`` (its local +y), as Blender and USD cameras look."""
    eye = np.asarray(position, dtype=np.float64)
    back = eye - np.asarray(focal_point, dtype=np.float64)
    back /= np.linalg.norm(back)
    right = np.cross(np.asarray(up, dtype=np.float64), back)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, np.cross(back, right), back, eye
    return m


class CyclesScene:
    """One Blender scene of a run's solids, lights and a camera preset; :meth:`picture` renders
    a frame's liquid into it. ``threads``: CPU threads (0: all); ``samples`` per pixel."""

    def __init__(
        self,
        objects: Sequence,
        size: tuple[int, int],
        samples: int = DEFAULT_SAMPLES,
        threads: int = 0,
    ):
        from .video import RenderError

        try:
            import bpy
            from mathutils import Matrix
        except ImportError as exc:  # installed, but a library it links to is missing
            raise RenderError(
                f"Blender's Python module (bpy) is installed but cannot load: {exc} (on Debian, "
                "bash .ci/system-deps.sh installs the X libraries it needs)"
            ) from None
        self.bpy = bpy
        self._Matrix = Matrix
        bpy.ops.wm.read_factory_settings(use_empty=True)
        # Cycles' own module exists once bpy has loaded its add-on.
        import _cycles

        scene = bpy.context.scene
        self.scene = scene
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
        scene.cycles.samples = int(samples)
        scene.cycles.use_denoising = bool(_cycles.with_openimagedenoise)
        if _cycles.with_openimagedenoise:
            scene.cycles.denoiser = "OPENIMAGEDENOISE"
            # OpenImageDenoise's "high" quality took 14-19 s of a 640x360 still on one busy
            # core, "balanced" (its network for previews) about 5 s; the stills looked alike.
            scene.cycles.denoising_prefilter = "ACCURATE"
            scene.cycles.denoising_quality = "BALANCED"
        # Enough transmission bounces for light through a glass wall, into the liquid and out
        # through the far wall; few diffuse and glossy ones (they cost most, show least), and
        # no caustics (noise that denoising cannot remove at these sample counts).
        cycles = scene.cycles
        cycles.max_bounces, cycles.transmission_bounces = 8, 8
        cycles.diffuse_bounces, cycles.glossy_bounces, cycles.volume_bounces = 2, 3, 0
        cycles.caustics_reflective = cycles.caustics_refractive = False
        cycles.blur_glossy = 1.0
        scene.render.resolution_x, scene.render.resolution_y = (int(v) for v in size)
        scene.render.resolution_percentage = 100
        scene.render.threads_mode = "FIXED" if threads else "AUTO"
        if threads:
            scene.render.threads = int(threads)
        scene.render.image_settings.file_format = "PNG"
        scene.render.image_settings.color_mode = "RGB"
        # Standard (sRGB) display: a diffuse liquid under white light shows the colour the
        # frames carry, as the VTK pictures do.
        scene.view_settings.view_transform = "Standard"
        scene.view_settings.look = "None"

        # y up (the scene's) -> z up (Blender's): +90° about x.
        self.root = bpy.data.objects.new("run", None)
        self.root.rotation_euler = (math.pi / 2, 0.0, 0.0)
        scene.collection.objects.link(self.root)
        self._materials: dict[str, object] = {}
        for obj in objects:
            mesh = self._mesh(obj.name, obj.vertices, obj.faces, sharp_angle=40.0)
            mesh.materials.append(self._material(obj.material))
            self._link(obj.name, mesh)
        self._world()
        self._light(objects)
        liquid_mesh = bpy.data.meshes.new("liquid")
        liquid_mesh.materials.append(self._liquid_material())
        self.liquid = self._link("liquid", liquid_mesh)
        self.particles = None
        cam = bpy.data.cameras.new("camera")
        cam.sensor_fit = "VERTICAL"
        self.camera = self._link("camera", cam)
        scene.camera = self.camera

    # -- building blocks ----------------------------------------------------------------------
    def _link(self, name: str, data):
        obj = self.bpy.data.objects.new(name, data)
        obj.parent = self.root
        self.scene.collection.objects.link(obj)
        return obj

    def _mesh(self, name, vertices, faces, sharp_angle: float | None = None, mesh=None):
        """A Blender mesh of triangles (vertices m, scene coordinates); smooth-shaded, with
        edges sharper than ``sharp_angle`` degrees kept sharp (a cup's rim, a machine's edges)."""
        v = np.ascontiguousarray(vertices, dtype=np.float32).reshape(-1, 3)
        f = np.ascontiguousarray(faces, dtype=np.int32).reshape(-1, 3)
        if mesh is None:
            mesh = self.bpy.data.meshes.new(name)
        else:
            mesh.clear_geometry()
        mesh.vertices.add(len(v))
        mesh.vertices.foreach_set("co", v.ravel())
        mesh.loops.add(f.size)
        mesh.loops.foreach_set("vertex_index", f.ravel())
        mesh.polygons.add(len(f))
        mesh.polygons.foreach_set("loop_start", np.arange(0, f.size, 3, dtype=np.int32))
        mesh.update()
        mesh.shade_smooth()
        if sharp_angle is not None:
            mesh.set_sharp_from_angle(angle=math.radians(sharp_angle))
        return mesh

    def _nodes(self, name: str):
        mat = self.bpy.data.materials.new(name)
        with contextlib.suppress(AttributeError):  # always node-based from Blender 5.0
            mat.use_nodes = True
        tree = mat.node_tree
        tree.nodes.clear()
        out = tree.nodes.new("ShaderNodeOutputMaterial")
        return mat, tree, out

    def _principled(self, tree, **inputs):
        node = tree.nodes.new("ShaderNodeBsdfPrincipled")
        # Burley's diffusion profile (Christensen & Burley 2015) costs a third of a random
        # walk here, and a glaze's or milk's few millimetres do not need more.
        node.subsurface_method = "BURLEY"
        for key, value in inputs.items():
            node.inputs[key].default_value = value
        return node

    def _material(self, look: str):
        if look in self._materials:
            return self._materials[look]
        from .scene_view import LOOKS

        mat, tree, out = self._nodes(look)
        colour = _linear(LOOKS[look]["color"])
        if look == "glass":
            bsdf = self._principled(
                tree, **{"Base Color": (0.98, 0.99, 1.0, 1.0), "Transmission Weight": 1.0,
                         "IOR": 1.5, "Roughness": 0.0},
            )  # fmt: skip
        elif look == "ceramic":
            bsdf = self._principled(
                tree, **{"Base Color": colour, "Roughness": 0.35, "Subsurface Weight": 0.4,
                         "Subsurface Radius": (1.0, 0.9, 0.8), "Subsurface Scale": 0.0015,
                         "Coat Weight": 1.0, "Coat Roughness": 0.04},
            )  # fmt: skip
        elif look == "metal":
            bsdf = self._principled(
                tree, **{"Base Color": colour, "Metallic": 1.0, "Roughness": 0.3}
            )
        elif look == "wood":
            bsdf = self._principled(tree, **{"Roughness": 0.55})
            rings = tree.nodes.new("ShaderNodeTexWave")  # the grain: bands along x, wavering
            rings.wave_type = "BANDS"
            rings.bands_direction = "X"
            rings.inputs["Scale"].default_value = 6.0
            rings.inputs["Distortion"].default_value = 12.0
            rings.inputs["Detail"].default_value = 4.0
            rings.inputs["Detail Scale"].default_value = 1.5
            ramp = tree.nodes.new("ShaderNodeValToRGB")
            ramp.color_ramp.elements[0].color = _linear((0.42, 0.27, 0.15))
            ramp.color_ramp.elements[1].color = colour
            tree.links.new(rings.outputs["Fac"], ramp.inputs["Fac"])
            tree.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
        else:  # plastic
            bsdf = self._principled(tree, **{"Base Color": colour, "Roughness": 0.45})
        tree.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
        self._materials[look] = mat
        return mat

    def _liquid_material(self):
        mat, tree, out = self._nodes("liquid")
        attr = tree.nodes.new("ShaderNodeAttribute")
        attr.attribute_name = "displayColor"
        milky = tree.nodes.new("ShaderNodeAttribute")
        milky.attribute_name = "milkiness"
        clear = self._principled(
            tree, **{"Base Color": (1.0, 1.0, 1.0, 1.0), "Transmission Weight": 1.0,
                     "IOR": LIQUID_IOR, "Roughness": 0.02},
        )  # fmt: skip
        scattering = self._principled(
            tree, **{"Roughness": 0.15, "Subsurface Weight": 1.0, "Subsurface Scale": 0.002,
                     "IOR": LIQUID_IOR},
        )  # fmt: skip
        tree.links.new(attr.outputs["Color"], scattering.inputs["Base Color"])
        tree.links.new(attr.outputs["Color"], scattering.inputs["Subsurface Radius"])
        mix = tree.nodes.new("ShaderNodeMixShader")
        tree.links.new(milky.outputs["Fac"], mix.inputs["Fac"])
        tree.links.new(clear.outputs["BSDF"], mix.inputs[1])
        tree.links.new(scattering.outputs["BSDF"], mix.inputs[2])
        tree.links.new(mix.outputs["Shader"], out.inputs["Surface"])
        self.absorb = tree.nodes.new("ShaderNodeVolumeAbsorption")
        tree.links.new(self.absorb.outputs["Volume"], out.inputs["Volume"])
        return mat

    def _world(self) -> None:
        world = self.bpy.data.worlds.new("studio")
        with contextlib.suppress(AttributeError):
            world.use_nodes = True
        tree = world.node_tree
        tree.nodes.clear()
        out = tree.nodes.new("ShaderNodeOutputWorld")
        # A vertical gradient (Blender z up): the light top colour above, the darker below.
        coords = tree.nodes.new("ShaderNodeTexCoord")
        sep = tree.nodes.new("ShaderNodeSeparateXYZ")
        ramp = tree.nodes.new("ShaderNodeMapRange")
        ramp.inputs["From Min"].default_value = -0.2
        ramp.inputs["From Max"].default_value = 0.6
        gradient = tree.nodes.new("ShaderNodeValToRGB")
        gradient.color_ramp.elements[0].color = _hex(WORLD_COLORS[1])
        gradient.color_ramp.elements[1].color = _hex(WORLD_COLORS[0])
        bg = tree.nodes.new("ShaderNodeBackground")
        bg.inputs["Strength"].default_value = WORLD_STRENGTH
        tree.links.new(coords.outputs["Generated"], sep.inputs["Vector"])
        tree.links.new(sep.outputs["Z"], ramp.inputs["Value"])
        tree.links.new(ramp.outputs["Result"], gradient.inputs["Fac"])
        tree.links.new(gradient.outputs["Color"], bg.inputs["Color"])
        tree.links.new(bg.outputs["Background"], out.inputs["Surface"])
        # A smooth gradient needs no detailed importance map (1024 px by default: about 3 s of
        # set-up per picture here).
        world.cycles.sampling_method = "MANUAL"
        world.cycles.sample_map_resolution = 64
        self.scene.world = world

    def _light(self, objects: Sequence) -> None:
        """One large soft area light above and in front of the scene's solids (y up)."""
        boxes = [np.stack([o.vertices.min(axis=0), o.vertices.max(axis=0)]) for o in objects]
        if boxes:
            lo = np.min([b[0] for b in boxes], axis=0)
            hi = np.max([b[1] for b in boxes], axis=0)
        else:
            lo, hi = np.array([-0.1, 0.0, -0.1]), np.array([0.1, 0.2, 0.1])
        centre = 0.5 * (lo + hi)
        reach = max(float(np.linalg.norm(hi - lo)), 0.2)
        light = self.bpy.data.lights.new("key", type="AREA")
        light.shape = "DISK"
        light.size = 0.6 * reach
        light.energy = LIGHT_POWER * reach**2  # W: the same light on the cup at any scene size
        obj = self._link("key", light)
        position = centre + reach * np.array([0.3, 1.2, 0.8])
        obj.matrix_parent_inverse = self._Matrix.Identity(4)
        obj.matrix_basis = self._Matrix(_look_at(position, centre, (0.0, 1.0, 0.0)).tolist())

    # -- per picture --------------------------------------------------------------------------
    def set_camera(self, pose) -> None:
        """Place the camera at a cameras.CameraPose (scene coordinates, m)."""
        cam = self.camera
        cam.matrix_basis = self._Matrix(_look_at(pose.position, pose.focal_point, pose.up).tolist())
        cam.data.angle_y = math.radians(pose.view_angle)
        cam.data.clip_start = pose.near if pose.near is not None else 1e-3
        cam.data.clip_end = 100.0

    def set_liquid(self, vertices, faces, colors, milky) -> None:
        """The liquid's surface (vertices m, faces) with a linear RGB colour and a
        :func:`milkiness` per vertex."""
        mesh = self._mesh("liquid", vertices, faces, mesh=self.liquid.data)
        n = len(mesh.vertices)
        if n:
            rgba = np.ones((n, 4), dtype=np.float32)
            rgba[:, :3] = colors
            attr = mesh.attributes.new("displayColor", "FLOAT_COLOR", "POINT")
            attr.data.foreach_set("color", rgba.ravel())
            milk = mesh.attributes.new("milkiness", "FLOAT", "POINT")
            milk.data.foreach_set("value", np.asarray(milky, dtype=np.float32))
            # the volume absorbs by the colour of the absorbing (not milky) liquid
            weight = 1.0 - np.asarray(milky, dtype=np.float64)
            dark = (colors * weight[:, None]).sum(axis=0) / max(weight.sum(), 1e-9)
            colour, density = absorption(dark if weight.sum() > 1e-6 else colors.mean(axis=0))
            self.absorb.inputs["Color"].default_value = colour
            self.absorb.inputs["Density"].default_value = density

    def set_particles(self, positions, colors, radius: float) -> None:
        """The particles as spheres of ``radius`` m (Cycles' point clouds, made from a mesh's
        vertices by a Mesh to Points geometry-nodes modifier), each in its linear RGB colour,
        shaded opaque as the VTK view's are (a sphere a millimetre across absorbs nothing)."""
        bpy = self.bpy
        if self.particles is None:
            self.particles = self._link("particles", bpy.data.meshes.new("particles"))
            group = bpy.data.node_groups.new("mesh_to_points", "GeometryNodeTree")
            group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
            group.interface.new_socket(
                "Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry"
            )
            into, out = group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")
            self._to_points = group.nodes.new("GeometryNodeMeshToPoints")
            # the points do not take the mesh's materials: they get theirs here
            material = group.nodes.new("GeometryNodeSetMaterial")
            material.inputs["Material"].default_value = self._particle_material()
            group.links.new(into.outputs[0], self._to_points.inputs["Mesh"])
            group.links.new(self._to_points.outputs["Points"], material.inputs["Geometry"])
            group.links.new(material.outputs["Geometry"], out.inputs[0])
            self.particles.modifiers.new("points", "NODES").node_group = group
        self._to_points.inputs["Radius"].default_value = float(radius)
        mesh = self.particles.data
        mesh.clear_geometry()
        p = np.ascontiguousarray(positions, dtype=np.float32).reshape(-1, 3)
        mesh.vertices.add(len(p))
        mesh.vertices.foreach_set("co", p.ravel())
        mesh.update()
        if len(p):
            rgba = np.ones((len(p), 4), dtype=np.float32)
            rgba[:, :3] = colors
            attr = mesh.attributes.new("displayColor", "FLOAT_COLOR", "POINT")
            attr.data.foreach_set("color", rgba.ravel())

    def _particle_material(self):
        mat, tree, out = self._nodes("particles")
        attr = tree.nodes.new("ShaderNodeAttribute")
        attr.attribute_name = "displayColor"
        bsdf = self._principled(tree, **{"Roughness": 0.25, "IOR": LIQUID_IOR})
        tree.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
        tree.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
        return mat

    def picture(self) -> np.ndarray:
        """Render the scene: (height, width, 3) uint8 sRGB."""
        import imageio.v2 as imageio

        from .video import RenderError

        with tempfile.TemporaryDirectory(prefix="coffeesim-cycles-") as tmp:
            path = Path(tmp) / "still.png"
            self.scene.render.filepath = str(path)
            try:
                self.bpy.ops.render.render(write_still=True)
                return np.asarray(imageio.imread(path))[..., :3]
            except (RuntimeError, OSError) as exc:  # bpy reports its errors as RuntimeError
                reason = " ".join(str(exc).split()) or type(exc).__name__
                raise RenderError(f"Cycles could not render the picture: {reason}") from None

    def close(self) -> None:
        self.bpy.ops.wm.read_factory_settings(use_empty=True)


def cycles_images(
    cache, objects, indices: range, size, camera: str, spacing: float, samples: int,
    liquids: Sequence, threads: int = 0, view: str = "surface",
) -> Iterator[np.ndarray]:  # fmt: skip
    """The pictures of frames ``indices`` of the run in ``cache`` through camera preset
    ``camera``, framed as coffeesim render frames the run (its liquid over the whole run);
    ``view`` "surface" (the reconstructed surface) or "particles" (spheres 1.15 spacings
    across, as the VTK view draws them); ``liquids``: the scene's (Scene.liquids())."""
    from ..export.driver import nearest_mean
    from ..export.surface import reconstruct_surface
    from .cameras import camera_pose, run_framing
    from .scene_view import PARTICLE_SIZE

    framed, boxes = run_framing(objects, cache)
    scene = CyclesScene(objects, size, samples=samples, threads=threads)
    try:
        scene.set_camera(camera_pose(camera, framed, boxes.get("cup")))
        for i in indices:
            frame = cache[i]
            if view == "particles":
                scene.set_particles(frame.positions, frame.colors, 0.5 * PARTICLE_SIZE * spacing)
            elif frame.count:
                mesh = reconstruct_surface(frame.positions, spacing, solids=tuple(objects))
                v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
                colours = nearest_mean(v, frame.positions, frame.colors) if len(v) else v
                scattering = particle_scattering(frame, liquids)[:, None]
                milky = milkiness(nearest_mean(v, frame.positions, scattering)[:, 0])
                scene.set_liquid(v, f, colours, milky)
            else:
                empty = np.zeros((0, 3))
                scene.set_liquid(empty, np.zeros((0, 3), int), empty, np.zeros(0))
            yield scene.picture()
    finally:
        scene.close()
