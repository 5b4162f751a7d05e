"""The one 3D view of a scene: its solids in their materials, the liquid as shaded particles or
as its reconstructed surface in the liquid's own colour, a time label and camera presets.

The same class draws offscreen images for ``coffeesim render`` (a ``pyvista.Plotter`` with
``off_screen=True``) and, given the window's ``pyvistaqt`` interactor as its plotter, the GUI's
viewport. It only draws what it is given: frames and solids come from the run folder
(``coffeesim.runfolder``), so it never needs the simulation.

Colours: frames carry linear RGB; VTK shades in display values, so they are sRGB-encoded here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pyvista as pv

from ..colors import linear_to_srgb8
from ..geometry.solids import SceneObject
from .cameras import CAMERAS, TEMPERATURE_MAP, VIEWS, bounds_of, camera_pose, scene_box

# How each material looks under the default light kit: a diffuse colour (sRGB), how shiny it is
# and how transparent. Glass is mostly transparent with a strong, tight highlight; glazed
# ceramic is off-white with a soft sheen; brushed steel is grey and broadly specular.
LOOKS: dict[str, dict] = {
    "ceramic": dict(color=(0.93, 0.92, 0.89), ambient=0.30, diffuse=0.85, specular=0.35,
                    specular_power=40.0, opacity=1.0),
    "glass": dict(color=(0.82, 0.90, 0.95), ambient=0.15, diffuse=0.45, specular=1.0,
                  specular_power=90.0, opacity=0.3),
    "metal": dict(color=(0.72, 0.73, 0.75), ambient=0.20, diffuse=0.60, specular=0.70,
                  specular_power=50.0, opacity=1.0),
    "plastic": dict(color=(0.13, 0.13, 0.14), ambient=0.20, diffuse=0.80, specular=0.30,
                    specular_power=20.0, opacity=1.0),
    "wood": dict(color=(0.52, 0.36, 0.22), ambient=0.25, diffuse=0.80, specular=0.08,
                 specular_power=10.0, opacity=1.0),
}  # fmt: skip

LIQUID_LOOK = dict(ambient=0.25, diffuse=0.75, specular=0.55, specular_power=45.0)

PARTICLE_SIZE = 1.15
"""Drawn sphere diameter as a multiple of the particle spacing: a particle stands for s³ of
liquid, whose equal-volume sphere is 1.24 s across; slightly less keeps single drops legible."""

_SCALARS = "values"

COLOUR_BAR = dict(position_x=0.83, position_y=0.2, width=0.035, height=0.6)
"""Where the colour bar sits, as fractions of the picture (x from the left, y from the
bottom)."""


@dataclass(frozen=True)
class ScalarColors:
    """Colour the liquid by a value per particle (n,): ``title`` names it and its unit on the
    colour bar, ``limits`` (low, high) are held fixed so every frame of a video shares one
    scale, ``cmap`` is a matplotlib colour map."""

    values: np.ndarray
    title: str
    limits: tuple[float, float]
    cmap: str = TEMPERATURE_MAP

    def ticks(self) -> int:
        """Labels on the bar: a round step (1, 2, 5, 10, 20, 25 or 50) giving at most 8."""
        lo, hi = self.limits
        for step in (1.0, 2.0, 5.0, 10.0, 20.0, 25.0, 50.0):
            n = (hi - lo) / step
            if n <= 7 and abs(n - round(n)) < 1e-9:
                return round(n) + 1
        return 5

    def mesh_args(self) -> dict:
        return dict(
            scalars=_SCALARS, cmap=self.cmap, clim=self.limits, show_scalar_bar=True,
            scalar_bar_args=dict(
                title=self.title, vertical=True, **COLOUR_BAR, color="#3a3530", fmt="%.0f",
                n_labels=self.ticks(), title_font_size=14, label_font_size=12,
            ),
        )  # fmt: skip


def _polydata(obj: SceneObject) -> pv.PolyData:
    faces = np.hstack([np.full((len(obj.faces), 1), 3, dtype=np.int64), obj.faces]).ravel()
    return pv.PolyData(np.asarray(obj.vertices, dtype=np.float64), faces)


class SceneView:
    """A PyVista view of one run: call :meth:`show_objects` once, then :meth:`show_frame` per
    frame, :meth:`set_camera` for a preset, and :meth:`image` for the picture.

    plotter: an existing ``pyvista.Plotter`` (the GUI's interactor); default an offscreen one of
    ``size`` (width, height) pixels.
    """

    def __init__(self, plotter: pv.Plotter | None = None, size: tuple[int, int] = (1280, 720)):
        self.plotter = plotter or pv.Plotter(off_screen=True, window_size=list(size))
        self.plotter.set_background("#c9c4bc", top="#f6f4f0")
        # Software EGL has no FXAA; 4× multisampling smooths edges for about 1.5× the cost.
        self.plotter.enable_anti_aliasing("msaa", multi_samples=4)
        self.objects: list[SceneObject] = []
        self.spacing = 0.0
        self.scene_box: np.ndarray | None = None  # what the "scene" presets frame, [[lo],[hi]] m
        self._liquid_actor = None
        self._edges: dict = {}  # glass silhouettes by object name
        self._camera = "three-quarter"

    # -- content ------------------------------------------------------------------------------
    def show_objects(self, objects: Sequence[SceneObject], spacing: float) -> None:
        """Draw the run's solids (replacing earlier ones); spacing [m] sizes the particles."""
        for obj in self.objects:
            self.plotter.remove_actor(f"object:{obj.name}")
            self.plotter.remove_actor(self._edges.pop(obj.name, None))
        self.objects = list(objects)
        self.spacing = float(spacing)
        for obj in self.objects:
            look = LOOKS[obj.material]
            mesh = _polydata(obj)
            self.plotter.add_mesh(
                mesh, name=f"object:{obj.name}", smooth_shading=True,
                split_sharp_edges=True, feature_angle=40.0, **look,
            )  # fmt: skip
            if obj.material == "glass":
                # Glass is seen by its edges, where light meets it at a grazing angle and
                # reflects most (Fresnel): a thin silhouette line draws them.
                self._edges[obj.name] = self.plotter.add_silhouette(
                    mesh, color="#7d8c96", line_width=1.5
                )
        if any(LOOKS[o.material]["opacity"] < 1.0 for o in self.objects):
            # Transparent glass in front of liquid needs order-independent blending.
            self.plotter.enable_depth_peeling(number_of_peels=4)

    def object_box(self, name: str) -> np.ndarray | None:
        for obj in self.objects:
            if obj.name == name:
                return bounds_of(obj.vertices)
        return None

    def frame_scene(self, liquid_boxes: Sequence[np.ndarray | None] = ()) -> None:
        """Set what the whole-scene presets frame: the cup, the tank and the given liquid
        bounds; the machine only when there is nothing else (cameras.scene_box)."""
        boxes = {o.name: bounds_of(o.vertices) for o in self.objects}
        self.scene_box = scene_box(boxes, liquid_boxes)

    def show_frame(
        self,
        positions: np.ndarray,
        colors: np.ndarray,
        view: str = "particles",
        time: float | None = None,
        surface=None,
        scalars: ScalarColors | None = None,
    ) -> None:
        """Draw the liquid of one frame: positions [m] (n, 3), linear RGB colours (n, 3).

        view "particles" draws shaded spheres of the spacing's size; "surface" draws the mesh
        given as ``surface`` (a trimesh.Trimesh reconstructed from these particles), coloured
        per vertex by its nearest particles. ``scalars`` colours by a per-particle value on a
        colour map with a colour bar instead of by ``colors``.
        """
        if view not in VIEWS:
            raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
        self.plotter.remove_actor("liquid")
        self._liquid_actor = None
        for title in list(self.plotter.scalar_bars.keys()):
            self.plotter.remove_scalar_bar(title)
        if scalars is None:
            per_particle, colouring = colors, dict(scalars="rgb", rgb=True)
        else:
            per_particle = np.asarray(scalars.values, dtype=np.float32).reshape(-1, 1)
            colouring = scalars.mesh_args()
        if view == "particles" and len(positions):
            cloud = pv.PolyData(np.asarray(positions, dtype=np.float32))
            cloud[colouring["scalars"]] = _encoded(per_particle, scalars)
            self._liquid_actor = self.plotter.add_mesh(
                cloud, name="liquid", render_points_as_spheres=True,
                point_size=self._point_size(), **colouring, **LIQUID_LOOK,
            )  # fmt: skip
        elif view == "surface" and surface is not None and len(surface.faces):
            mesh = pv.wrap(surface)
            mesh[colouring["scalars"]] = _encoded(
                _vertex_values(surface.vertices, positions, per_particle), scalars
            )
            self.plotter.add_mesh(
                mesh, name="liquid", smooth_shading=True, **colouring, **LIQUID_LOOK
            )
        if time is not None:
            self.plotter.add_text(
                f"t = {time:.2f} s", position=(12, 10), font_size=12, color="#3a3530",
                name="time",
            )  # fmt: skip

    # -- camera -------------------------------------------------------------------------------
    def set_camera(self, name: str) -> None:
        """Look from a preset of CAMERAS at its target (call frame_scene first)."""
        if name not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {name!r}")
        if self.scene_box is None:
            self.frame_scene()
        pose = camera_pose(name, self.scene_box, self.object_box("cup"))
        cam = self.plotter.camera
        cam.view_angle = pose.view_angle
        cam.focal_point = pose.focal_point
        cam.position = pose.position
        cam.up = pose.up
        self.plotter.reset_camera_clipping_range()
        if pose.near is not None:
            cam.clipping_range = (pose.near, cam.clipping_range[1])
        self._camera = name
        if self._liquid_actor is not None:
            self._liquid_actor.prop.point_size = self._point_size()

    def _point_size(self) -> float:
        """Sphere diameter in pixels for a particle at the focal distance."""
        cam = self.plotter.camera
        dist = float(np.linalg.norm(np.subtract(cam.position, cam.focal_point)))
        height = float(self.plotter.window_size[1])
        px_per_m = height / (2.0 * dist * math.tan(math.radians(cam.view_angle) / 2))
        return max(2.0, PARTICLE_SIZE * self.spacing * px_per_m)

    # -- output -------------------------------------------------------------------------------
    def image(self) -> np.ndarray:
        """The current picture, (height, width, 3) uint8 sRGB."""
        self.plotter.render()
        return np.asarray(self.plotter.screenshot(return_img=True))

    def world_to_pixel(self, point) -> tuple[int, int]:
        """Pixel (column, row from the top) where a point [m] appears in :meth:`image`."""
        ren = self.plotter.renderer
        ren.SetWorldPoint(*map(float, point), 1.0)
        ren.WorldToDisplay()
        x, y, _ = ren.GetDisplayPoint()
        height = self.plotter.window_size[1]
        return round(x), round(height - 1 - y)

    def close(self) -> None:
        self.plotter.close()


def _vertex_values(vertices: np.ndarray, positions: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Per surface vertex, the mean of its 4 nearest particles' values (n, k): a colour or a
    temperature shades smoothly over a mix instead of taking one particle's."""
    from ..export.driver import nearest_mean

    return nearest_mean(vertices, positions, values, k=4)


def _encoded(values: np.ndarray, scalars: ScalarColors | None) -> np.ndarray:
    """What VTK is given: sRGB bytes for linear colours, the plain values for a colour map."""
    return linear_to_srgb8(values) if scalars is None else values.ravel()


__all__ = ["LOOKS", "ScalarColors", "SceneView", "bounds_of"]  # bounds_of: from cameras
