"""Camera presets and liquid views of the renderer, as plain data (no VTK): the CLI and the
GUI list them without loading the renderer, and every renderer (VTK's scene view, Cycles, the
USD stage's cameras) places a preset through :func:`camera_pose`, so all of them frame a run
alike. Lengths in m, scene coordinates (y up, the table top at y = 0)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

VIEWS = ("particles", "surface")
"""How the liquid is drawn: shaded particles, or its reconstructed surface."""

COLOR_BY = ("liquid", "temperature")
"""What the liquid's colour shows: its own colour (a mix shades between its liquids), or its
temperature on a colour map with a colour bar."""

TEMPERATURE_MAP = "coolwarm"
"""Matplotlib colour map for temperature: blue (cool) to red (hot), light in the middle, so
a warm drink against cooler walls reads at a glance."""

VIEW_ANGLE = 30.0
"""Vertical field of view [deg] of every preset."""


@dataclass(frozen=True)
class CameraPreset:
    """Where a preset looks from: a direction from the focus towards the eye, the up vector,
    what it frames ("scene": cup, liquid, tank; "cup": the cup alone) and a zoom margin."""

    direction: tuple[float, float, float]
    up: tuple[float, float, float]
    target: str
    margin: float


CAMERAS: dict[str, CameraPreset] = {
    "front": CameraPreset((0.0, 0.15, 1.0), (0.0, 1.0, 0.0), "scene", 1.2),
    "side": CameraPreset((1.0, 0.15, 0.0), (0.0, 1.0, 0.0), "scene", 1.2),
    "top": CameraPreset((0.0, 1.0, 0.0), (0.0, 0.0, -1.0), "scene", 1.05),
    "three-quarter": CameraPreset((0.75, 0.5, 1.0), (0.0, 1.0, 0.0), "scene", 1.2),
    "close-up": CameraPreset((0.45, 1.35, 1.0), (0.0, 1.0, 0.0), "cup", 1.1),
}


@dataclass(frozen=True)
class CameraPose:
    """Where a preset camera stands [m]: eye, the point it looks at, its up vector, its
    vertical field of view [deg], and, for ``top``, the near clipping distance [m] that cuts
    away what is above the cup's rim (None: the renderer's own)."""

    position: tuple[float, float, float]
    focal_point: tuple[float, float, float]
    up: tuple[float, float, float]
    view_angle: float
    near: float | None = None


def bounds_of(points: np.ndarray, stray: float = 0.01) -> np.ndarray | None:
    """Axis-aligned box [[lo], [hi]] [m] of points (n, 3) leaving out the outermost `stray`
    fraction on each axis (a few splashed drops should not zoom the camera out); None for no
    points."""
    if len(points) == 0:
        return None
    p = np.asarray(points, dtype=np.float64)
    q = stray if len(p) * stray >= 2 else 0.0
    return np.quantile(p, [q, 1.0 - q], axis=0)


def union_box(boxes: Sequence[np.ndarray | None]) -> np.ndarray | None:
    """The box [[lo], [hi]] holding every given box (None ones left out); None for none."""
    boxes = [b for b in boxes if b is not None]
    if not boxes:
        return None
    stacked = np.stack(boxes)
    return np.stack([stacked[:, 0].min(axis=0), stacked[:, 1].max(axis=0)])


FOCUS_SAMPLES = 12
"""Frames of a run read up front to find where the liquid goes, so the camera frames the
whole pour."""


def run_liquid_box(cache) -> np.ndarray | None:
    """Where the liquid goes during the whole run in ``cache`` (a RunCache), [[lo], [hi]] m:
    :func:`bounds_of` the particles of FOCUS_SAMPLES frames spread over it, pooled; None if
    they hold none."""
    sample = np.unique(np.linspace(0, len(cache) - 1, FOCUS_SAMPLES).round().astype(int))
    pooled = np.concatenate([cache[int(i)].positions for i in sample])
    return bounds_of(pooled)


DEFAULT_BOX = np.array([[-0.05, 0.0, -0.05], [0.05, 0.1, 0.05]])
"""What the presets frame [m] when a scene has neither cup, tank, liquid nor machine."""


def scene_box(
    object_boxes: dict[str, np.ndarray | None], liquid_boxes: Sequence[np.ndarray | None] = ()
) -> np.ndarray:
    """What the whole-scene presets frame: the cup, the tank and the given liquid bounds; the
    machine only when there is nothing else (it is context, not the subject)."""
    box = union_box([object_boxes.get("cup"), object_boxes.get("tank"), *liquid_boxes])
    if box is None:
        box = union_box([object_boxes.get("machine")])
    return DEFAULT_BOX.copy() if box is None else box


def run_framing(objects, cache) -> tuple[np.ndarray, dict[str, np.ndarray | None]]:
    """How ``coffeesim render`` frames a run: (the box the whole-scene presets frame, each
    solid's box by name), from the solids ``objects`` (SceneObjects) and where the liquid goes
    during the whole run in ``cache`` (:func:`run_liquid_box`)."""
    boxes = {o.name: bounds_of(o.vertices) for o in objects}
    return scene_box(boxes, [run_liquid_box(cache)]), boxes


def camera_pose(name: str, framed: np.ndarray, cup: np.ndarray | None = None) -> CameraPose:
    """Place preset ``name`` of CAMERAS: it looks at the centre of its target (``framed``, the
    box :func:`scene_box` gives, or for "cup" presets the ``cup`` box when there is one) from
    the distance at which the box's bounding sphere, times the preset's margin, fills the
    vertical field of view VIEW_ANGLE."""
    if name not in CAMERAS:
        raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {name!r}")
    preset = CAMERAS[name]
    box = framed
    if preset.target == "cup" and cup is not None:
        box = cup
    box = np.asarray(box, dtype=np.float64)
    centre = box.mean(axis=0)
    radius = max(0.5 * float(np.linalg.norm(box[1] - box[0])), 1e-3)
    d = np.asarray(preset.direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    dist = preset.margin * radius / math.sin(math.radians(VIEW_ANGLE / 2))
    eye = centre + dist * d
    near = None
    if name == "top":
        # From above, a machine hides the cup: start the view just above the cup's rim (or
        # the framed box), so what is higher (group head, spouts) is cut away.
        ceiling = cup[1][1] + 0.25 * (cup[1][1] - cup[0][1]) if cup is not None else box[1][1]
        near = max(1e-4, float(eye[1] - max(ceiling, centre[1] + 1e-3)))
    return CameraPose(
        tuple(float(v) for v in eye), tuple(float(v) for v in centre), preset.up, VIEW_ANGLE,
        near,
    )  # fmt: skip


__all__ = [
    "CAMERAS",
    "COLOR_BY",
    "DEFAULT_BOX",
    "FOCUS_SAMPLES",
    "TEMPERATURE_MAP",
    "VIEWS",
    "VIEW_ANGLE",
    "CameraPose",
    "CameraPreset",
    "bounds_of",
    "camera_pose",
    "run_framing",
    "run_liquid_box",
    "scene_box",
    "union_box",
]
