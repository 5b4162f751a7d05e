"""The scene model: what a scene file describes, as frozen, validated pydantic models.

SI units everywhere (m, kg, s, Pa·s, N/m), y is up and the table top is the plane y = 0. Every
table of a scene file is optional and has defaults; unknown keys are errors. Numbers are strict:
``true`` or ``"0.1"`` is not a number, but an integer is accepted where a float is expected.
Vectors are lists of exactly 2 or 3 finite numbers.

Checks that involve more than one key (a smoothing length against the spacing, a tank's max
against its min, the keys a spawn shape needs) raise a ``scene_field`` error whose context names
the key, so that :mod:`coffeesim.scene.io` can point at it.

The tables are defined by section: :mod:`coffeesim.scene.values` (value types), ``liquid``
([liquid], [[spawn]], [[pour]]), ``solids`` ([tank], [table], [cup], [machine], [assets]);
this module holds the run's settings ([simulation], [physics], [output]) and the
:class:`Scene` of them all, and every name stays importable from here.
"""

from __future__ import annotations

from pathlib import PurePosixPath, PureWindowsPath
from typing import Annotated

from pydantic import Field, model_validator

from coffeesim.scene.liquid import Liquid, LiquidSettings, PourSettings, SpawnBlock
from coffeesim.scene.solids import (
    AssetSettings,
    CupSettings,
    MachineSettings,
    TableSettings,
    TankSettings,
)
from coffeesim.scene.values import (
    FIELD_ERROR,
    Flag,
    Fraction,
    Integer,
    Number,
    Positive,
    RoastName,
    SceneTable,
    SolverName,
    Text,
    Vec2,
    Vec3,
    field_error,
    not_blank,
)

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


class SimulationSettings(SceneTable):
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
            raise field_error(
                "smoothing_length",
                f"must be greater than particle_spacing ({s!r}) and at most "
                f"5 × particle_spacing ({5.0 * s!r}) (got {h!r})",
            )
        if not self.min_time_step < self.max_time_step:
            raise field_error(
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


class OutputSettings(SceneTable):
    """[output]: where the run's frames go."""

    dir: Annotated[Text, not_blank("blank_path")] = Field(
        "out/default",
        description="Output folder of the run. Used only as a relative path below the current "
        "folder (a scene file, perhaps from elsewhere, cannot send a run's files anywhere "
        "else); the command line's --out can name any folder.",
    )


class PhysicsSettings(SceneTable):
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


class Scene(SceneTable):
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
