"""The scene model: what a scene file describes, as frozen, validated pydantic models.

SI units everywhere (m, kg, s, Pa·s, N/m), y is up and the table top is the plane y = 0. Every
table of a scene file is optional and has defaults; unknown keys are errors. Numbers are strict:
``true`` or ``"0.1"`` is not a number, but an integer is accepted where a float is expected.
Vectors are lists of exactly 2 or 3 finite numbers.

Checks that involve more than one key (a smoothing length against the spacing, a tank's max
against its min, the keys a spawn shape needs) raise a ``scene_field`` error whose context names
the key, so that :mod:`coffeesim.scene.io` can point at it.
"""

from __future__ import annotations

from pathlib import PurePosixPath, PureWindowsPath
from typing import Annotated, Any, Literal

from pydantic import (
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from coffeesim.scene.presets import LIQUID_PRESETS, ROASTS, preset_names

__all__ = [
    "FIELD_ERROR",
    "AssetSettings",
    "CupSettings",
    "Liquid",
    "LiquidSettings",
    "MachineSettings",
    "OutputSettings",
    "PhysicsSettings",
    "PourSettings",
    "RoastName",
    "Scene",
    "SimulationSettings",
    "SolverName",
    "SpawnBlock",
    "TableSettings",
    "TankSettings",
    "Vec2",
    "Vec3",
]

#: Error type of cross-key checks; its context holds ``field`` (the key) and ``message``.
FIELD_ERROR = "scene_field"

SolverName = Literal["classic", "wcsph", "dfsph"]
RoastName = Literal["light", "medium", "medium-dark", "dark", "very-dark"]

# Strict so that a bool or a string is never taken for a number; pydantic still accepts an int.
Number = Annotated[float, Strict(), AllowInfNan(False)]
Integer = Annotated[int, Strict()]
Text = Annotated[str, Strict()]
Flag = Annotated[bool, Strict()]
Positive = Annotated[Number, Field(gt=0.0)]
Fraction = Annotated[Number, Field(ge=0.0, le=1.0)]
LiquidTemperature = Annotated[Number, Field(ge=0.0, le=100.0)]
SolidTemperature = Annotated[Number, Field(ge=-40.0, le=200.0)]


def _vector_of(n: int):
    """A before-validator giving one clear message for a vector of the wrong shape."""
    example = "[x, y, z]" if n == 3 else "[x, z]"

    def check(value: Any) -> Any:
        if not isinstance(value, list | tuple) or len(value) != n:
            raise PydanticCustomError(
                "vector_shape",
                "must be a list of {n} numbers {example}",
                {"n": n, "example": example},
            )
        return value

    return BeforeValidator(check)


Vec3 = Annotated[tuple[Number, Number, Number], _vector_of(3)]
Vec2 = Annotated[tuple[Number, Number], _vector_of(2)]
PositiveVec3 = Annotated[tuple[Positive, Positive, Positive], _vector_of(3)]
PositiveVec2 = Annotated[tuple[Positive, Positive], _vector_of(2)]
Color = Annotated[tuple[Fraction, Fraction, Fraction], _vector_of(3)]


def _field_error(field: str, message: str) -> PydanticCustomError:
    return PydanticCustomError(
        FIELD_ERROR, "{field}: {message}", {"field": field, "message": message}
    )


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class SimulationSettings(_Model):
    """[simulation]: solver, time range, resolution and solver tolerances."""

    solver: SolverName = Field(
        "dfsph",
        description='Pressure solver: "classic" (state-equation SPH of Müller et al. 2003), '
        '"wcsph" (Becker & Teschner 2007) or "dfsph" (Bender & Koschier 2015/2017).',
    )
    duration: Positive = Field(2.0, description="Simulated time, in s.")
    fps: Integer = Field(
        30, ge=1, le=1000, description="Frames written per simulated second, in 1/s."
    )
    particle_spacing: Positive = Field(
        0.005, description="Rest distance between particle centres, in m (particle radius = half)."
    )
    smoothing_length: Positive | None = Field(
        None,
        description="SPH support radius h, in m; must satisfy spacing < h <= 5 × spacing. "
        "Unset: 2 × particle_spacing.",
    )
    gravity: Vec3 = Field((0.0, -9.81, 0.0), description="Gravitational acceleration, in m/s².")
    seed: Integer = Field(0, ge=0, description="Seed of the random distributions (dimensionless).")
    cfl: Number = Field(
        0.5, gt=0.0, le=1.0, description="CFL number of the adaptive time step (dimensionless)."
    )
    max_time_step: Positive = Field(0.005, description="Largest time step, in s.")
    min_time_step: Positive = Field(
        1e-7, description="Smallest time step, in s; must be below max_time_step."
    )
    density_tolerance: Number = Field(
        0.001,
        gt=0.0,
        lt=0.1,
        description="DFSPH: allowed mean density error, as a fraction of the rest density "
        "(dimensionless; 0.001 = 0.1 %).",
    )
    divergence_tolerance: Number = Field(
        0.01,
        gt=0.0,
        lt=1.0,
        description="DFSPH: allowed mean divergence (density change) error, as a fraction of "
        "the rest density per time step (dimensionless).",
    )
    max_iterations: Integer = Field(
        100, ge=2, le=10000, description="Most iterations per pressure solve (dimensionless)."
    )
    xsph: Fraction = Field(0.0, description="XSPH velocity smoothing ε (dimensionless, 0 = off).")
    stiffness: Positive | None = Field(
        None,
        description="Classic solver: stiffness k of p = k(ρ − ρ0), in m²/s² (Pa per kg/m³). "
        "Unset: derived from the speed of sound.",
    )
    speed_of_sound: Positive | None = Field(
        None,
        description="Numerical speed of sound for wcsph and classic, in m/s. "
        "Unset: 10 × the largest expected speed.",
    )
    buoyancy: Number = Field(
        0.0,
        ge=0.0,
        description="Classic solver: buoyancy coefficient b of f = b(ρ − ρ0)g (Kelager 2006), "
        "dimensionless.",
    )
    artificial_viscosity: Number | None = Field(
        None,
        ge=0.0,
        le=2.0,
        description="WCSPH and classic: Monaghan (1992) artificial viscosity alpha, "
        "dimensionless; these explicit solvers need it to stay stable at low physical "
        "viscosity. Unset: 0.1 for wcsph and classic, 0 for dfsph.",
    )
    max_speed: Positive | None = Field(
        None,
        description="A particle faster than this, in m/s, stops the run as a blow-up. "
        "Unset: derived by the simulation.",
    )

    @model_validator(mode="after")
    def _check_ranges(self) -> SimulationSettings:
        h, s = self.smoothing_length, self.particle_spacing
        if h is not None and not s < h <= 5.0 * s:
            raise _field_error(
                "smoothing_length",
                f"must be greater than particle_spacing ({s!r}) and at most "
                f"5 × particle_spacing ({5.0 * s!r}) (got {h!r})",
            )
        if not self.min_time_step < self.max_time_step:
            raise _field_error(
                "min_time_step",
                f"must be less than max_time_step ({self.max_time_step!r}) "
                f"(got {self.min_time_step!r})",
            )
        return self

    @property
    def support_radius(self) -> float:
        """The SPH support radius h in m: ``smoothing_length``, or 2 × spacing when unset."""
        if self.smoothing_length is not None:
            return self.smoothing_length
        return 2.0 * self.particle_spacing


class Liquid(_Model):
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


class LiquidSettings(_Model):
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


class TankSettings(_Model):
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
                raise _field_error(
                    "max",
                    f"must be greater than min on every axis, but on {axis} "
                    f"max {hi!r} <= min {lo!r}",
                )
        return self


class TableSettings(_Model):
    """[table]: the table top, the plane y = 0 under everything."""

    enabled: Flag = Field(True, description="True: the table top y = 0 is a solid boundary.")
    size: PositiveVec2 = Field(
        (1.0, 1.0),
        description="Extents of the table top along x and z, centred on the origin, in m.",
    )
    restitution: Fraction = Field(
        0.1, description="Fraction of the normal speed kept on a hit (dimensionless, 0 to 1)."
    )
    friction: Number = Field(
        1.0,
        ge=0.0,
        le=10.0,
        description="Friction as a multiple of the liquid's viscosity "
        "(dimensionless; 0 = free slip).",
    )


class SpawnBlock(_Model):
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
                raise _field_error("size", 'required for shape "box"')
            for key in ("radius", "height"):
                if getattr(self, key) is not None:
                    raise _field_error(key, 'not allowed for shape "box" (a box takes size)')
        else:
            for key in ("radius", "height"):
                if getattr(self, key) is None:
                    raise _field_error(key, 'required for shape "cylinder"')
            if self.size is not None:
                raise _field_error(
                    "size", 'not allowed for shape "cylinder" (a cylinder takes radius and height)'
                )
        return self


class _PlacedModel(_Model):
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
    restitution: Fraction = Field(
        0.1, description="Fraction of the normal speed kept on a hit (dimensionless, 0 to 1)."
    )
    friction: Number = Field(
        1.0,
        ge=0.0,
        le=10.0,
        description="Friction as a multiple of the liquid's viscosity "
        "(dimensionless; 0 = free slip).",
    )
    material: Literal["auto", "ceramic", "glass", "metal", "plastic"] = Field(
        "auto",
        description='How the model looks in renders; "auto": the built-in glass is glass, '
        "other cups ceramic, machines metal.",
    )

    @field_validator("model", check_fields=False)
    @classmethod
    def _model_given(cls, value: str) -> str:
        if not value.strip():
            raise PydanticCustomError("blank_model", "must not be empty")
        return value


class CupSettings(_PlacedModel):
    """[cup]: the cup the liquid goes into."""

    model: Text = Field(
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

    model: Text = Field(
        "espresso",
        description='A built-in machine ("espresso", "drip"), "none", or a mesh file (OBJ, STL, '
        "PLY, GLB) by path or by name in the [assets] folder (a user model has no spouts: "
        "give each [[pour]] its position, direction and diameter).",
    )


class PourSettings(_Model):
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
            raise _field_error(
                "stop", f"must be later than start ({self.start!r}) (got {self.stop!r})"
            )
        if self.position is not None:
            if self.diameter is None:
                raise _field_error("diameter", "required when position is given")
            if self.spout is not None:
                raise _field_error(
                    "spout", "not allowed with position (the pour comes from position)"
                )
        elif self.direction is not None or self.diameter is not None:
            key = "direction" if self.direction is not None else "diameter"
            raise _field_error(
                key, "needs position as well (unset: the machine's spout gives all three)"
            )
        if self.direction is not None and sum(c * c for c in self.direction) < 1e-12:
            raise _field_error("direction", "must not be the zero vector")
        return self


class AssetSettings(_Model):
    """[assets]: where mesh files named in [cup] and [machine] are looked for."""

    dir: Text = Field(
        "models",
        description="Folder, relative to the scene file, searched for a model given by name "
        '(e.g. model = "my-cup" finds models/my-cup.obj, .stl, .ply or .glb).',
    )


def is_contained_path(value: str) -> bool:
    """True for a relative path that stays below the current folder (no root, drive, home or
    '..'): the only output folders a scene file may name by itself."""
    unix = PurePosixPath(value.replace("\\", "/"))
    return not (
        "\x00" in value
        or unix.is_absolute()
        or PureWindowsPath(value).drive
        or value.startswith("~")
        or ".." in unix.parts
    )


class OutputSettings(_Model):
    """[output]: where the run's frames go."""

    dir: Text = Field(
        "out/default",
        description="Output folder of the run. Used only as a relative path below the current "
        "folder (a scene file, perhaps from elsewhere, cannot send a run's files anywhere "
        "else); the command line's --out can name any folder.",
    )

    @field_validator("dir")
    @classmethod
    def _not_blank(cls, value: str) -> str:
        if not value.strip():
            raise PydanticCustomError("blank_path", "must not be empty")
        return value


class PhysicsSettings(_Model):
    """[physics]: mixing of liquids and heat transfer (coffeesim.sph.mixing_cleary1999 and
    coffeesim.sph.heat_cleary1999)."""

    mixing: Flag | None = Field(
        None,
        description="Diffusion of the liquid fractions between particles. Unset: on when the "
        "scene has two or more liquids ([liquid] and [[pour]] liquid).",
    )
    heat: Flag | None = Field(
        None,
        description="Heat conduction in the liquid and heat loss to walls and air. Unset: on "
        "when the scene gives a temperature ([liquid], [[pour]] or [cup] temperature) and "
        "the liquid, pour, cup and air temperatures are not all equal.",
    )
    mixing_diffusivity: Annotated[Number, Field(ge=0.0, le=1e-2)] = Field(
        1e-9,
        description="Diffusivity of the liquid fractions, in m²/s. The default is molecular "
        "(small solutes in water, about 0.5-1e-9 m²/s): at particle spacings of millimetres it "
        "mixes nothing visible within a run; mixing then comes from the flow alone. Raise it "
        "(1e-5 to 1e-4 m²/s) for the eddy diffusivity of a turbulent pour.",
    )
    air_temperature: Annotated[Number, Field(ge=-40.0, le=60.0)] = Field(
        20.0, description="Temperature of the air and of walls other than the cup, in °C."
    )
    air_heat_transfer: Annotated[Number, Field(ge=0.0, le=1e4)] = Field(
        10.0,
        description="Heat-transfer coefficient from the free surface to the air, in W/(m² K) "
        "(free convection of air, 2-25 W/(m² K): Incropera & DeWitt, Fundamentals of Heat "
        "and Mass Transfer, table 1.1). Evaporation is not modelled: above about 60 °C it "
        "loses as much again or more; raise this to include it.",
    )
    wall_heat_transfer: Annotated[Number, Field(ge=0.0, le=1e5)] = Field(
        200.0,
        description="Heat-transfer coefficient from the liquid to a wall (cup, tank, table), "
        "in W/(m² K) (estimate inside the free-convection range of liquids, 50-1000 W/(m² K), "
        "Incropera & DeWitt table 1.1; a 4 mm ceramic wall alone conducts about 400).",
    )


class Scene(_Model):
    """A whole scene: every table is optional and has defaults."""

    simulation: SimulationSettings = Field(
        default_factory=SimulationSettings, description="Solver, time range and resolution."
    )
    liquid: LiquidSettings = Field(
        default_factory=LiquidSettings, description="The liquid: a preset and overrides."
    )
    tank: TankSettings | None = Field(None, description="Optional box container.")
    table: TableSettings = Field(
        default_factory=TableSettings, description="The table top, the plane y = 0."
    )
    spawn: tuple[SpawnBlock, ...] = Field(
        (), description="Liquid present at t = 0 ([[spawn]] blocks, any number)."
    )
    cup: CupSettings | None = Field(
        None, description="The cup; unset: none (a scene file's [cup] table adds one)."
    )
    machine: MachineSettings | None = Field(None, description="The coffee machine; unset: none.")
    pour: tuple[PourSettings, ...] = Field(
        (), description="Streams poured during the run ([[pour]] blocks, any number)."
    )
    physics: PhysicsSettings = Field(
        default_factory=PhysicsSettings, description="Mixing of liquids and heat transfer."
    )
    assets: AssetSettings = Field(
        default_factory=AssetSettings, description="Where model files are found by name."
    )
    output: OutputSettings = Field(
        default_factory=OutputSettings, description="Where the frames go."
    )

    def pour_liquids(self) -> tuple[LiquidSettings, ...]:
        """The liquid table of each [[pour]], in order."""
        return tuple(p.liquid_settings(self.liquid) for p in self.pour)

    def liquids(self) -> tuple[Liquid, ...]:
        """The distinct liquids of the scene, the [liquid] first, then the pours' in order.

        Two tables that resolve to the same values are one liquid (a cold and a steamed milk
        pour are one liquid at two temperatures)."""
        out = [self.liquid.resolve()]
        for settings in self.pour_liquids():
            liquid = settings.resolve()
            if liquid not in out:
                out.append(liquid)
        return tuple(out)

    @property
    def mixing_on(self) -> bool:
        """Whether the liquid fractions diffuse ([physics] mixing, or two liquids)."""
        if self.physics.mixing is not None:
            return self.physics.mixing
        return len(self.liquids()) > 1

    @property
    def heat_on(self) -> bool:
        """Whether temperature is simulated ([physics] heat, or a temperature difference)."""
        if self.physics.heat is not None:
            return self.physics.heat
        given = [self.liquid.temperature, *(p.temperature for p in self.pour)]
        given += [s.temperature for s in self.pour_liquids()]
        if self.cup is not None:
            given.append(self.cup.temperature)
        if all(t is None for t in given):
            return False
        return len(set(self.temperatures())) > 1

    def temperatures(self) -> list[float]:
        """The start temperatures in °C of the [liquid], each pour, the cup (if any), the air."""
        out = [self.liquid.start_temperature]
        for pour, settings in zip(self.pour, self.pour_liquids(), strict=True):
            out.append(
                pour.temperature if pour.temperature is not None else settings.start_temperature
            )
        if self.cup is not None:
            cup = self.cup.temperature
            out.append(cup if cup is not None else self.physics.air_temperature)
        out.append(self.physics.air_temperature)
        return out
