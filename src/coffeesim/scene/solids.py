"""The solids of a scene: the tank ([tank]), the table top ([table]), the cup ([cup]) and the
coffee machine ([machine]) with where their mesh files are found ([assets]). SI units.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from coffeesim.scene.values import (
    Flag,
    Fraction,
    Number,
    PositiveVec2,
    SceneTable,
    SolidTemperature,
    Text,
    Vec3,
    field_error,
    not_blank,
)

ModelName = Annotated[Text, not_blank("blank_model")]
"""A cup's or machine's model: a built-in name, "none" or a mesh file."""

# The wall material of the table, the cup and the machine (the tank's reads "wall hit").
Restitution = Annotated[
    Fraction,
    Field(description="Fraction of the normal speed kept on a hit (dimensionless, 0 to 1)."),
]
Friction = Annotated[
    Number,
    Field(
        ge=0.0,
        le=10.0,
        description="Friction as a multiple of the liquid's viscosity "
        "(dimensionless; 0 = free slip).",
    ),
]


class TankSettings(SceneTable):
    """[tank]: an optional axis-aligned box container."""

    min: Vec3 = Field(description="Lower corner of the box interior, in m.")
    max: Vec3 = Field(
        description="Upper corner of the box interior, in m; above min on every axis."
    )
    open_top: Flag = Field(True, description="True: no lid, liquid may leave through the top.")
    restitution: Fraction = Field(
        0.1, description="Fraction of the normal speed kept on a wall hit (dimensionless, 0 to 1)."
    )
    friction: Number = Field(
        1.0,
        ge=0.0,
        le=10.0,
        description="Wall friction as a multiple of the liquid's viscosity "
        "(dimensionless; 0 = free slip).",
    )

    @model_validator(mode="after")
    def _check_box(self) -> TankSettings:
        for axis, lo, hi in zip("xyz", self.min, self.max, strict=True):
            if not hi > lo:
                raise field_error(
                    "max",
                    f"must be greater than min on every axis, but on {axis} "
                    f"max {hi!r} <= min {lo!r}",
                )
        return self


class TableSettings(SceneTable):
    """[table]: the table top, the plane y = 0 under everything."""

    enabled: Flag = Field(True, description="True: the table top y = 0 is a solid boundary.")
    size: PositiveVec2 = Field(
        (1.0, 1.0),
        description="Extents of the table top along x and z, centred on the origin, in m.",
    )
    restitution: Restitution = 0.1
    friction: Friction = 1.0


class _PlacedModel(SceneTable):
    """What a cup and a machine share: a model, where it stands, and its wall material."""

    position: Vec3 | None = Field(
        None, description="Where the model's origin goes, in m (see the table's default)."
    )
    rotation: Vec3 = Field(
        (0.0, 0.0, 0.0),
        description="Rotation about x, then y, then z, in degrees (applied after scale).",
    )
    scale: Annotated[Number, Field(gt=0.0, le=1000.0)] = Field(
        1.0, description="Uniform scale of the model (dimensionless; 0.001 for a file in mm)."
    )
    restitution: Restitution = 0.1
    friction: Friction = 1.0
    material: Literal["auto", "ceramic", "glass", "metal", "plastic"] = Field(
        "auto",
        description='How the model looks in renders; "auto": the built-in glass is glass, '
        "other cups ceramic, machines metal.",
    )


class CupSettings(_PlacedModel):
    """[cup]: the cup the liquid goes into."""

    model: ModelName = Field(
        "espresso-cup",
        description='A built-in cup ("espresso-cup", "cup", "mug", "glass"), "none", or a mesh '
        "file (OBJ, STL, PLY, GLB) by path or by name in the [assets] folder. The model's "
        "origin is the centre of its base.",
    )
    fill: Fraction = Field(
        0.0,
        description="Fraction of the cup's capacity filled with the liquid, at rest, at t = 0 "
        "(dimensionless, 0 to 1).",
    )
    temperature: SolidTemperature | None = Field(
        None,
        description="Temperature of the cup at t = 0, in °C (-40 to 200); the liquid warms or "
        "cools it and the air cools it from outside. Unset: [physics] air_temperature.",
    )
    heat_capacity: Annotated[Number, Field(gt=0.0, le=1e7)] | None = Field(
        None,
        description="Heat capacity of the whole cup, in J/K. Unset: its model's volume times "
        "its material's density and specific heat (ceramic 2,400 kg/m³ and 1,050 J/(kg K), "
        "glass 2,500 and 840, metal 7,900 and 500, plastic 900 and 1,700): about 300 J/K for "
        "the mug. A very large value (1e7) holds the cup at its temperature.",
    )


class MachineSettings(_PlacedModel):
    """[machine]: the coffee machine the pours come from."""

    model: ModelName = Field(
        "espresso",
        description='A built-in machine ("espresso", "drip"), "none", or a mesh file (OBJ, STL, '
        "PLY, GLB) by path or by name in the [assets] folder (a user model has no spouts: "
        "give each [[pour]] its position, direction and diameter).",
    )


class AssetSettings(SceneTable):
    """[assets]: where mesh files named in [cup] and [machine] are looked for."""

    dir: Text = Field(
        "models",
        description="Folder, relative to the scene file, searched for a model given by name "
        '(e.g. model = "my-cup" finds models/my-cup.obj, .stl, .ply or .glb).',
    )
