"""The liquid of a scene: what it is ([liquid], resolved to a :class:`Liquid`), where it is at
the start ([[spawn]] blocks) and what is poured during the run ([[pour]]). SI units.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from coffeesim.scene.presets import LIQUID_PRESETS, ROASTS, preset_names
from coffeesim.scene.values import (
    Color,
    Integer,
    LiquidTemperature,
    Number,
    Positive,
    PositiveVec3,
    RoastName,
    SceneTable,
    Text,
    Vec3,
    field_error,
)


class Liquid(SceneTable):
    """A resolved liquid: a preset with the scene's overrides and roast applied."""

    name: str = Field(description="Name of the preset the liquid started from.")
    density: Positive = Field(description="Rest density, in kg/m³.")
    viscosity: Annotated[Number, Field(ge=0.0)] = Field(description="Dynamic viscosity, in Pa·s.")
    surface_tension: Annotated[Number, Field(ge=0.0)] = Field(
        description="Surface tension, in N/m."
    )
    color: Color = Field(description="Linear RGB colour, each channel in [0, 1].")
    scattering: Positive = Field(
        1.0, description="Relative light-scattering strength (whole milk 1), for colour mixing."
    )
    is_coffee: bool = Field(description="True for coffee-type liquids (colour follows the roast).")
    temperature: Number | None = Field(
        None, description="Temperature the preset values hold at, in °C (None: unknown)."
    )
    thermal_conductivity: Positive = Field(
        0.598, description="Thermal conductivity, in W/(m K) (default: water at 20 °C)."
    )
    heat_capacity: Positive = Field(
        4182.0, description="Isobaric specific heat capacity, in J/(kg K) (default: water)."
    )
    viscosity_activation: Positive | None = Field(
        None,
        description="Arrhenius temperature E/R of the viscosity, in K; None: the viscosity "
        "follows water's ratio with temperature.",
    )


class LiquidSettings(SceneTable):
    """[liquid]: a preset, optional overrides of its values, and the roast of a coffee."""

    preset: Text = Field("water", description="Name of a liquid preset (see coffeesim presets).")
    density: Annotated[Number, Field(ge=100.0, le=20000.0)] | None = Field(
        None, description="Override of the rest density, in kg/m³ (100 to 20000)."
    )
    viscosity: Annotated[Number, Field(ge=0.0, le=1e4)] | None = Field(
        None, description="Override of the dynamic viscosity, in Pa·s (0 to 1e4)."
    )
    surface_tension: Annotated[Number, Field(ge=0.0, le=1.0)] | None = Field(
        None, description="Override of the surface tension, in N/m (0 to 1)."
    )
    color: Color | None = Field(
        None,
        description="Override of the colour, linear RGB each in [0, 1]; wins over the roast.",
    )
    roast: RoastName = Field(
        "medium",
        description="Roast level, which sets the colour of a coffee-type liquid "
        "(no effect on other liquids).",
    )
    scattering: Annotated[Number, Field(gt=0.0, le=100.0)] | None = Field(
        None,
        description="Override of how strongly the liquid scatters light, relative to whole "
        "milk (1); it sets how a mix looks (Kubelka-Munk): milk 1, espresso 0.05, coffee 0.01.",
    )
    temperature: LiquidTemperature | None = Field(
        None,
        description="Temperature of the liquid at t = 0 and of pours of it, in °C (0 to 100); "
        "the preset's values are shifted to it by the laws in coffeesim.sph.liquid_properties. "
        "Unset: the preset's temperature, and no heat transfer unless [physics] heat = true.",
    )
    thermal_conductivity: Annotated[Number, Field(gt=0.0, le=10.0)] | None = Field(
        None, description="Override of the thermal conductivity, in W/(m K)."
    )
    heat_capacity: Annotated[Number, Field(ge=100.0, le=20000.0)] | None = Field(
        None, description="Override of the specific heat capacity, in J/(kg K)."
    )

    @field_validator("preset")
    @classmethod
    def _known_preset(cls, name: str) -> str:
        if name not in LIQUID_PRESETS:
            raise PydanticCustomError(
                "unknown_preset",
                "unknown preset {name}; valid presets: {valid}",
                {"name": f'"{name}"', "valid": preset_names()},
            )
        return name

    def resolve(self) -> Liquid:
        """The liquid this table describes: preset values, then overrides, then the roast."""
        preset = LIQUID_PRESETS[self.preset]
        if self.color is not None:
            color = self.color
        elif preset.coffee:
            color = ROASTS[self.roast]
        else:
            color = preset.color
        return Liquid(
            name=preset.name,
            density=preset.density if self.density is None else self.density,
            viscosity=preset.viscosity if self.viscosity is None else self.viscosity,
            surface_tension=(
                preset.surface_tension if self.surface_tension is None else self.surface_tension
            ),
            color=color,
            scattering=preset.scattering if self.scattering is None else self.scattering,
            is_coffee=preset.coffee,
            temperature=preset.temperature,
            thermal_conductivity=(
                preset.thermal_conductivity
                if self.thermal_conductivity is None
                else self.thermal_conductivity
            ),
            heat_capacity=preset.heat_capacity
            if self.heat_capacity is None
            else self.heat_capacity,
            viscosity_activation=preset.viscosity_activation,
        )

    @property
    def start_temperature(self) -> float:
        """Temperature of this liquid when it enters the scene, in °C: ``temperature``, or the
        preset's (the temperature its values hold at) when unset."""
        if self.temperature is not None:
            return self.temperature
        return LIQUID_PRESETS[self.preset].temperature


class SpawnBlock(SceneTable):
    """[[spawn]]: liquid present at t = 0, a box or a cylinder (axis along y)."""

    shape: Literal["box", "cylinder"] = Field(
        "box",
        description='"box" (takes size) or "cylinder" (takes radius and height, axis along y).',
    )
    distribution: Literal["uniform", "random"] = Field(
        "uniform",
        description='"uniform": lattice at particle_spacing; "random": uniformly random positions.',
    )
    center: Vec3 = Field(description="Centre of the shape, in m.")
    size: PositiveVec3 | None = Field(
        None, description="Box only: full extents along x, y, z, in m."
    )
    radius: Positive | None = Field(None, description="Cylinder only: radius, in m.")
    height: Positive | None = Field(None, description="Cylinder only: height along y, in m.")
    velocity: Vec3 = Field((0.0, 0.0, 0.0), description="Initial velocity, in m/s.")
    count: Annotated[Integer, Field(gt=0)] | None = Field(
        None, description="Exact particle count (mainly for random); unset: from the spacing."
    )

    @model_validator(mode="after")
    def _check_shape(self) -> SpawnBlock:
        if self.shape == "box":
            if self.size is None:
                raise field_error("size", 'required for shape "box"')
            for key in ("radius", "height"):
                if getattr(self, key) is not None:
                    raise field_error(key, 'not allowed for shape "box" (a box takes size)')
        else:
            for key in ("radius", "height"):
                if getattr(self, key) is None:
                    raise field_error(key, 'required for shape "cylinder"')
            if self.size is not None:
                raise field_error(
                    "size", 'not allowed for shape "cylinder" (a cylinder takes radius and height)'
                )
        return self


class PourSettings(SceneTable):
    """[[pour]]: a stream of liquid from a nozzle at a set flow rate."""

    spout: Annotated[Integer, Field(ge=1)] | None = Field(
        None,
        description="Which spout of the machine, counting from 1; unset: all of them, sharing "
        "the flow rate. Not used when position is given.",
    )
    position: Vec3 | None = Field(
        None, description="Centre of the nozzle opening, in m; unset: the machine's spout."
    )
    direction: Vec3 | None = Field(
        None,
        description="Direction of the stream (normalised by coffeesim); with position only, "
        "unset: straight down.",
    )
    diameter: Positive | None = Field(
        None, description="Nozzle diameter, in m; required with position (unset: the spout's)."
    )
    flow_rate: Annotated[Number, Field(gt=0.0, le=1e-3)] = Field(
        2.0e-6,
        description="Volume flow of the whole pour, in m³/s (2e-6 = 2 ml/s; at most 1 l/s).",
    )
    start: Annotated[Number, Field(ge=0.0)] = Field(
        0.0, description="When the pour starts, in s of simulated time."
    )
    stop: Positive | None = Field(
        None, description="When it stops, in s; unset: at the end of the run."
    )
    liquid: Text | LiquidSettings | None = Field(
        None,
        description='What is poured: a liquid preset name (e.g. "milk"; a coffee takes the '
        "[liquid] roast), or a full liquid table like [liquid]. Unset: the [liquid]. A liquid "
        "other than the [liquid] makes a mixing scene (see [physics] mixing).",
    )
    temperature: LiquidTemperature | None = Field(
        None,
        description="Temperature of the poured liquid, in °C (0 to 100). Unset: its liquid's "
        "temperature.",
    )

    @field_validator("liquid")
    @classmethod
    def _known_liquid(cls, value):
        if isinstance(value, str) and value not in LIQUID_PRESETS:
            raise PydanticCustomError(
                "unknown_preset",
                "unknown preset {name}; valid presets: {valid}",
                {"name": f'"{value}"', "valid": preset_names()},
            )
        return value

    def liquid_settings(self, scene_liquid: LiquidSettings) -> LiquidSettings:
        """The liquid table this pour pours, given the scene's [liquid]."""
        if self.liquid is None:
            return scene_liquid
        if isinstance(self.liquid, str):
            if self.liquid == scene_liquid.preset:
                return scene_liquid
            return LiquidSettings(preset=self.liquid, roast=scene_liquid.roast)
        return self.liquid

    @model_validator(mode="after")
    def _check_pour(self) -> PourSettings:
        if self.stop is not None and not self.stop > self.start:
            raise field_error(
                "stop", f"must be later than start ({self.start!r}) (got {self.stop!r})"
            )
        if self.position is not None:
            if self.diameter is None:
                raise field_error("diameter", "required when position is given")
            if self.spout is not None:
                raise field_error(
                    "spout", "not allowed with position (the pour comes from position)"
                )
        elif self.direction is not None or self.diameter is not None:
            key = "direction" if self.direction is not None else "diameter"
            raise field_error(
                key, "needs position as well (unset: the machine's spout gives all three)"
            )
        if self.direction is not None and sum(c * c for c in self.direction) < 1e-12:
            raise field_error("direction", "must not be the zero vector")
        return self
