"""Tests of coffeesim.scene: the model, presets, TOML round trips and error messages."""

from __future__ import annotations

import itertools
import json
import math
import typing

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from coffeesim.scene import (
    LIQUID_PRESETS,
    ROASTS,
    Liquid,
    LiquidSettings,
    OutputSettings,
    Scene,
    SceneError,
    SimulationSettings,
    SpawnBlock,
    TableSettings,
    TankSettings,
    default_scene,
    liquid_preset,
    load_scene,
    loads_scene,
    save_scene,
    scene_json_schema,
    scene_to_toml,
)
from coffeesim.scene.io import error_loc, expectation, limit_words
from coffeesim.scene.model import RoastName, is_contained_path
from coffeesim.scene.presets import ROAST_LEVELS, UnknownPresetError


def luminance(rgb: tuple[float, float, float]) -> float:
    # Rec. 709 / sRGB weights apply to linear RGB.
    r, g, b = rgb
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def full_scene() -> Scene:
    """A scene with every key set to a non-default value."""
    return Scene(
        simulation=SimulationSettings(
            solver="wcsph",
            duration=3.5,
            fps=60,
            particle_spacing=0.002,
            smoothing_length=0.0045,
            gravity=(0.1, -9.8, -0.2),
            seed=42,
            cfl=0.4,
            max_time_step=0.001,
            min_time_step=1e-8,
            density_tolerance=0.002,
            divergence_tolerance=0.05,
            max_iterations=250,
            xsph=0.05,
            stiffness=1234.5,
            speed_of_sound=25.0,
            buoyancy=0.3,
            max_speed=12.5,
        ),
        liquid=LiquidSettings(
            preset="espresso",
            density=1025.0,
            viscosity=0.002,
            surface_tension=0.045,
            color=(0.1, 0.05, 0.02),
            roast="dark",
        ),
        tank=TankSettings(
            min=(-0.1, 0.0, -0.1),
            max=(0.1, 0.2, 0.1),
            open_top=False,
            restitution=0.3,
            friction=0.5,
        ),
        table=TableSettings(enabled=False, size=(0.6, 0.4), restitution=0.2, friction=2.0),
        spawn=(
            SpawnBlock(
                shape="box",
                distribution="random",
                center=(0.0, 0.05, 0.0),
                size=(0.04, 0.06, 0.04),
                velocity=(0.0, -1.0, 0.0),
                count=1000,
            ),
            SpawnBlock(
                shape="cylinder",
                distribution="uniform",
                center=(0.05, 0.1, 0.0),
                radius=0.02,
                height=0.05,
                velocity=(0.5, 0.0, 0.0),
                count=77,
            ),
        ),
        output=OutputSettings(dir="out/full scene ü"),
    )


# ---------------------------------------------------------------------------------------------
# Default scene and round trips


def test_default_scene_is_a_double_espresso():
    scene = default_scene()
    assert scene.simulation.solver == "dfsph"
    assert scene.liquid.preset == "espresso"
    assert scene.machine.model == "espresso" and scene.cup.model == "espresso-cup"
    assert scene.cup.position is None  # on the machine's tray
    assert scene.tank is None and scene.spawn == ()
    (pour,) = scene.pour
    assert pour.spout is None and pour.flow_rate == pytest.approx(2e-6)  # 2 x 1 ml/s
    assert 2.0 <= pour.stop <= scene.simulation.duration <= 6.0
    assert scene.output.dir == "out/default"


def test_default_scene_round_trips():
    scene = default_scene()
    assert loads_scene(scene_to_toml(scene)) == scene


def test_full_scene_round_trips_through_a_file(tmp_path):
    scene = full_scene()
    path = tmp_path / "scene.toml"
    save_scene(scene, path)
    assert load_scene(path) == scene
    assert loads_scene(scene_to_toml(scene)) == scene
    # The atomic write leaves no temporary file behind.
    assert [p.name for p in tmp_path.iterdir()] == ["scene.toml"]


def test_save_scene_replaces_an_existing_file(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text("old contents", encoding="utf-8")
    save_scene(default_scene(), str(path))
    assert load_scene(path) == default_scene()


def test_toml_output_omits_unset_values_and_uses_table_arrays():
    text = scene_to_toml(default_scene())
    assert "smoothing_length" not in text
    assert "stiffness" not in text
    assert "[[pour]]" in text and "[cup]" in text and "[machine]" in text
    assert "gravity = [0.0, -9.81, 0.0]" in text
    spawned = scene_to_toml(loads_scene("[[spawn]]\ncenter = [0, 0.1, 0]\nsize = [0.1, 0.1, 0.1]"))
    assert "[[spawn]]" in spawned


def test_a_scene_without_tank_or_spawn_round_trips():
    scene = Scene()
    assert scene.tank is None and scene.spawn == ()
    assert loads_scene(scene_to_toml(scene)) == scene
    assert loads_scene("") == scene


def floats(lo: float, hi: float, **kw) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, **kw)


def vec(n: int, lo: float = -10.0, hi: float = 10.0, **kw) -> st.SearchStrategy[tuple]:
    return st.tuples(*[floats(lo, hi, **kw)] * n)


def optional(strategy: st.SearchStrategy) -> st.SearchStrategy:
    return st.none() | strategy


@st.composite
def spawn_blocks(draw) -> dict:
    block = {
        "shape": draw(st.sampled_from(["box", "cylinder"])),
        "distribution": draw(st.sampled_from(["uniform", "random"])),
        "center": draw(vec(3)),
        "velocity": draw(vec(3)),
        "count": draw(optional(st.integers(1, 10**9))),
    }
    if block["shape"] == "box":
        block["size"] = draw(vec(3, 1e-6, 10.0))
    else:
        block["radius"] = draw(floats(1e-6, 10.0))
        block["height"] = draw(floats(1e-6, 10.0))
    return block


@st.composite
def scene_data(draw) -> dict:
    spacing = draw(floats(1e-4, 0.1))
    factor = draw(optional(floats(1.01, 5.0)))
    max_step = draw(floats(1e-5, 0.1))
    simulation = {
        "solver": draw(st.sampled_from(["classic", "wcsph", "dfsph"])),
        "duration": draw(floats(1e-3, 100.0)),
        "fps": draw(st.integers(1, 1000)),
        "particle_spacing": spacing,
        "smoothing_length": None if factor is None else min(spacing * factor, 5.0 * spacing),
        "gravity": draw(vec(3, -100.0, 100.0)),
        "seed": draw(st.integers(0, 2**63 - 1)),
        "cfl": draw(floats(0.0, 1.0, exclude_min=True)),
        "max_time_step": max_step,
        "min_time_step": max_step * draw(floats(1e-6, 0.99)),
        "density_tolerance": draw(floats(0.0, 0.1, exclude_min=True, exclude_max=True)),
        "divergence_tolerance": draw(floats(0.0, 1.0, exclude_min=True, exclude_max=True)),
        "max_iterations": draw(st.integers(2, 10000)),
        "xsph": draw(floats(0.0, 1.0)),
        "stiffness": draw(optional(floats(1e-3, 1e9))),
        "speed_of_sound": draw(optional(floats(1e-3, 1e4))),
        "buoyancy": draw(floats(0.0, 10.0)),
        "max_speed": draw(optional(floats(1e-3, 1e4))),
    }
    liquid = {
        "preset": draw(st.sampled_from(sorted(LIQUID_PRESETS))),
        "density": draw(optional(floats(100.0, 20000.0))),
        "viscosity": draw(optional(floats(0.0, 1e4))),
        "surface_tension": draw(optional(floats(0.0, 1.0))),
        "color": draw(optional(vec(3, 0.0, 1.0))),
        "roast": draw(st.sampled_from(list(typing.get_args(RoastName)))),
    }
    lo = draw(vec(3))
    extent = draw(vec(3, 1e-3, 10.0))
    tank = {
        "min": lo,
        "max": tuple(a + b for a, b in zip(lo, extent, strict=True)),
        "open_top": draw(st.booleans()),
        "restitution": draw(floats(0.0, 1.0)),
        "friction": draw(floats(0.0, 10.0)),
    }
    table = {
        "enabled": draw(st.booleans()),
        "size": draw(vec(2, 1e-3, 100.0)),
        "restitution": draw(floats(0.0, 1.0)),
        "friction": draw(floats(0.0, 10.0)),
    }
    data = {
        "simulation": simulation,
        "liquid": liquid,
        "tank": draw(optional(st.just(tank))),
        "table": table,
        "spawn": draw(st.lists(spawn_blocks(), max_size=3)),
        "output": {"dir": draw(st.text(min_size=1).filter(str.strip))},
    }

    def without_none(value):
        if isinstance(value, dict):
            return {k: without_none(v) for k, v in value.items() if v is not None}
        if isinstance(value, list):
            return [without_none(v) for v in value]
        return value

    return without_none(data)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene_data())
def test_generated_scenes_round_trip(data):
    scene = Scene.model_validate(data)
    assert loads_scene(scene_to_toml(scene)) == scene


def test_model_copy_and_frozen():
    scene = default_scene()
    changed = scene.model_copy(update={"output": OutputSettings(dir="out/other")})
    assert changed.output.dir == "out/other"
    assert scene.output.dir == "out/default"
    with pytest.raises(ValidationError):
        scene.output.dir = "elsewhere"  # type: ignore[misc]


def test_an_integer_is_accepted_for_a_float():
    scene = loads_scene("[simulation]\nduration = 3\ngravity = [0, -10, 0]\n")
    assert scene.simulation.duration == 3.0
    assert isinstance(scene.simulation.duration, float)
    assert scene.simulation.gravity == (0.0, -10.0, 0.0)


# ---------------------------------------------------------------------------------------------
# JSON schema


def test_json_schema_is_json_with_the_tables_and_units():
    schema = json.loads(json.dumps(scene_json_schema()))
    assert set(schema["properties"]) >= {
        "simulation",
        "liquid",
        "tank",
        "table",
        "spawn",
        "output",
    }
    simulation = schema["$defs"]["SimulationSettings"]["properties"]
    assert "in m" in simulation["particle_spacing"]["description"]
    assert "m/s²" in simulation["gravity"]["description"]
    assert "in s" in simulation["duration"]["description"]
    assert schema["$defs"]["SimulationSettings"]["additionalProperties"] is False
    for name, definition in schema["$defs"].items():
        for key, prop in definition["properties"].items():
            assert prop.get("description"), f"{name}.{key} has no description"


# ---------------------------------------------------------------------------------------------
# Presets and roasts


def test_required_presets_exist():
    assert {"water", "coffee", "espresso", "milk", "skimmed-milk", "cream", "syrup"} <= set(
        LIQUID_PRESETS
    )
    assert LIQUID_PRESETS["coffee"].coffee and LIQUID_PRESETS["espresso"].coffee
    assert not LIQUID_PRESETS["milk"].coffee and not LIQUID_PRESETS["water"].coffee


@pytest.mark.parametrize("name", sorted(LIQUID_PRESETS))
def test_preset_values_are_physical(name):
    preset = liquid_preset(name)
    assert preset.name == name
    assert preset.density > 0 and preset.viscosity > 0 and preset.surface_tension > 0
    assert 500 < preset.density < 2000  # all of these are water-based liquids
    assert all(0.0 <= c <= 1.0 for c in preset.color)
    assert 0.0 <= preset.temperature <= 100.0
    assert preset.description


def test_water_matches_the_handbook():
    water = liquid_preset("water")
    assert water.density == pytest.approx(998.2, abs=0.1)
    assert water.viscosity == pytest.approx(1.0e-3, rel=0.01)
    assert water.surface_tension == pytest.approx(0.0727, rel=0.01)


def test_unknown_preset_lists_the_valid_names():
    with pytest.raises(UnknownPresetError) as info:
        liquid_preset("lava")
    assert isinstance(info.value, KeyError)
    message = str(info.value)
    assert '"lava"' in message
    assert all(f'"{name}"' in message for name in LIQUID_PRESETS)


def test_roasts_match_the_model_and_get_strictly_darker():
    order = list(typing.get_args(RoastName))
    assert list(ROASTS) == order
    lum = [luminance(ROASTS[name]) for name in order]
    assert all(a > b for a, b in itertools.pairwise(lum)), lum
    agtron = [ROAST_LEVELS[name].agtron for name in order]
    assert agtron == sorted(agtron, reverse=True)
    for color in ROASTS.values():
        assert len(color) == 3 and all(0.0 <= c <= 1.0 for c in color)


@pytest.mark.parametrize("preset", ["coffee", "espresso"])
def test_roast_sets_the_colour_of_coffee(preset):
    light = LiquidSettings(preset=preset, roast="light").resolve()
    dark = LiquidSettings(preset=preset, roast="very-dark").resolve()
    assert light.color == ROASTS["light"]
    assert dark.color == ROASTS["very-dark"]
    assert luminance(light.color) > luminance(dark.color)
    assert light.is_coffee


@pytest.mark.parametrize("preset", ["milk", "water", "cream", "syrup", "skimmed-milk"])
def test_roast_does_not_change_other_liquids(preset):
    light = LiquidSettings(preset=preset, roast="light").resolve()
    dark = LiquidSettings(preset=preset, roast="very-dark").resolve()
    assert light.color == dark.color == LIQUID_PRESETS[preset].color
    assert not light.is_coffee


def test_explicit_colour_wins_over_roast():
    liquid = LiquidSettings(preset="espresso", roast="light", color=(0.5, 0.25, 0.1)).resolve()
    assert liquid.color == (0.5, 0.25, 0.1)


def test_overrides_replace_preset_values():
    liquid = LiquidSettings(preset="milk", density=1040, viscosity=0.003).resolve()
    milk = LIQUID_PRESETS["milk"]
    assert isinstance(liquid, Liquid)
    assert liquid.name == "milk"
    assert liquid.density == 1040.0 and liquid.viscosity == 0.003
    assert liquid.surface_tension == milk.surface_tension
    assert liquid.temperature == milk.temperature
    plain = LiquidSettings(preset="milk").resolve()
    assert (plain.density, plain.viscosity) == (milk.density, milk.viscosity)


# ---------------------------------------------------------------------------------------------
# Error messages


BAD_SCENES = [
    # (id, TOML text, expected line, substrings the message must contain)
    (
        "wrong type",
        "[simulation]\nduration = 1.0\nparticle_spacing = true\n",
        3,
        ["[simulation] particle_spacing", "must be a number", "got true"],
    ),
    (
        "string for a number",
        '[simulation]\nparticle_spacing = "0.1"\n',
        2,
        ["particle_spacing", "must be a number", '"0.1"'],
    ),
    (
        "negative spacing",
        "# comment\n\n[simulation]\nfps = 30\n\n\nparticle_spacing = -0.1\n",
        7,
        ["[simulation] particle_spacing: must be more than 0 (got -0.1)"],
    ),
    (
        "zero spacing",
        "[simulation]\nparticle_spacing = 0\n",
        2,
        ["particle_spacing: must be more than 0 (got 0)"],
    ),
    (
        "unknown solver",
        '[simulation]\nsolver = "sph"\n',
        2,
        ["[simulation] solver", '"classic"', '"wcsph"', '"dfsph"', '"sph"'],
    ),
    (
        "unknown preset",
        '[liquid]\npreset = "lava"\n',
        2,
        ["[liquid] preset", 'unknown preset "lava"', '"water"', '"espresso"'],
    ),
    (
        "unknown roast",
        '[liquid]\npreset = "coffee"\nroast = "burnt"\n',
        3,
        ["[liquid] roast", '"medium-dark"', '"burnt"'],
    ),
    (
        "unknown shape",
        '[[spawn]]\nshape = "sphere"\ncenter = [0, 0, 0]\n',
        2,
        ["[[spawn]] #1 shape", '"box"', '"cylinder"', '"sphere"'],
    ),
    (
        "cylinder without radius",
        "[[spawn]]\ncenter = [0, 0.1, 0]\nsize = [0.1, 0.1, 0.1]\n\n"
        '[[spawn]]\nshape = "cylinder"\ncenter = [0, 0.1, 0]\nheight = 0.1\n',
        5,
        ['[[spawn]] #2 radius: required for shape "cylinder"'],
    ),
    (
        "box with radius",
        "[[spawn]]\ncenter = [0, 0.1, 0]\nsize = [0.1, 0.1, 0.1]\nradius = 0.05\n",
        4,
        ["[[spawn]] #1 radius", 'not allowed for shape "box"'],
    ),
    (
        "box without size",
        "[[spawn]]\ncenter = [0, 0.1, 0]\n",
        1,
        ['[[spawn]] #1 size: required for shape "box"'],
    ),
    (
        "tank max below min",
        "[tank]\nmin = [0.0, 0.2, 0.0]\nmax = [0.4, 0.1, 0.1]\n",
        3,
        ["[tank] max", "greater than min", "on y"],
    ),
    (
        "NaN in a vector",
        "[tank]\nmin = [0.0, nan, 0.0]\nmax = [0.4, 0.3, 0.1]\n",
        2,
        ["[tank] min", "finite", "nan"],
    ),
    (
        "vector of wrong length",
        "[simulation]\ngravity = [0.0, -9.81]\n",
        2,
        ["[simulation] gravity", "list of 3 numbers", "[0.0, -9.81]"],
    ),
    (
        "unknown key",
        "[simulation]\nparticle_spaceing = 0.01\n",
        2,
        ["[simulation] particle_spaceing", "unknown key", "did you mean particle_spacing?"],
    ),
    (
        "unknown table",
        "[simulation]\nfps = 30\n\n[simulaton]\nduration = 1.0\n",
        4,
        ["[simulaton]", "unknown table", "did you mean [simulation]?"],
    ),
    (
        "smoothing length too large",
        "[simulation]\nparticle_spacing = 0.01\nsmoothing_length = 0.1\n",
        3,
        ["[simulation] smoothing_length", "5 × particle_spacing", "got 0.1"],
    ),
    (
        "min time step above max",
        "[simulation]\nmax_time_step = 0.001\nmin_time_step = 0.01\n",
        3,
        ["[simulation] min_time_step", "less than max_time_step"],
    ),
    (
        "colour out of range",
        "[liquid]\ncolor = [0.5, 1.5, 0.0]\n",
        2,
        ["[liquid] color", "g must be at most 1", "got 1.5"],
    ),
    (
        "fps not a whole number",
        "[simulation]\nfps = 29.97\n",
        2,
        ["[simulation] fps", "whole number", "29.97"],
    ),
    (
        "spawn written as a single table",
        "[spawn]\ncenter = [0, 0, 0]\n",
        1,
        ["[[spawn]]", "array of tables"],
    ),
    (
        "empty output dir",
        '[output]\ndir = ""\n',
        2,
        ["[output] dir", "empty"],
    ),
]


@pytest.mark.parametrize(
    ("text", "line", "expected"),
    [case[1:] for case in BAD_SCENES],
    ids=[case[0] for case in BAD_SCENES],
)
def test_bad_scene_file_names_file_line_and_key(tmp_path, text, line, expected):
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert f"scene.toml:{line}: " in message
    for part in expected:
        assert part in message
    assert "\n" not in message


def test_loads_scene_names_its_source():
    with pytest.raises(SceneError, match=r"^my scene:2: \[simulation\] fps: must be at least 1"):
        loads_scene("[simulation]\nfps = 0\n", source="my scene")


def test_several_problems_are_all_reported_in_file_order():
    with pytest.raises(SceneError) as info:
        loads_scene("[simulation]\nfps = 0\nduration = -1\n", source="scene.toml")
    assert info.value.problems == (
        "scene.toml:2: [simulation] fps: must be at least 1 (got 0)",
        "scene.toml:3: [simulation] duration: must be more than 0 (got -1)",
    )
    assert str(info.value) == "; ".join(info.value.problems)


def test_limits_are_worded_alike_in_files_and_in_the_windows_units():
    assert expectation("greater_than", {"gt": 0.0}, "", scale=1000.0, unit="mm") == (
        "must be more than 0 mm"
    )
    assert expectation("less_than_equal", {"le": 1e-3}, "", scale=1e6, unit="ml/s") == (
        "must be at most 1000 ml/s"
    )
    assert limit_words("ge", 0.0015, 1000.0, "mm") == "at least 1.5 mm"
    assert expectation("value_error", {}, "Value error, Too hot") == "too hot"


def test_a_check_of_several_keys_is_located_at_the_key_it_names():
    with pytest.raises(ValidationError) as info:
        Scene.model_validate({"tank": {"min": [0.0, 0.2, 0.0], "max": [0.4, 0.1, 0.1]}})
    assert error_loc(info.value.errors()[0]) == ("tank", "max")


def test_unknown_key_in_a_spawn_block():
    text = "[[spawn]]\ncenter = [0, 0, 0]\nsize = [1, 1, 1]\nvelocty = [0, 0, 0]\n"
    with pytest.raises(SceneError) as info:
        loads_scene(text, source="scene.toml")
    assert str(info.value) == (
        "scene.toml:4: [[spawn]] #1 velocty: unknown key (did you mean velocity?)"
    )


def test_dotted_and_inline_tables_are_located():
    for text in ("simulation.fps = 0\n", "simulation = { fps = 0 }\n"):
        with pytest.raises(SceneError, match=r"^scene.toml:1: \[simulation\] fps"):
            loads_scene(text, source="scene.toml")


def test_toml_syntax_error_gives_the_line(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text("[simulation]\nfps = 30\nduration = \n", encoding="utf-8")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert "scene.toml:3: TOML syntax error:" in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path / "missing.toml")
    assert str(info.value).endswith("missing.toml: file not found")


def test_directory_given_as_file(tmp_path):
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path)
    assert str(info.value) == f"{tmp_path}: is a directory, not a scene file"


def test_non_utf8_bytes(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_bytes(b'[liquid]\npreset = "caf\xe9"\n')
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert "scene.toml:2: " in message
    assert "UTF-8" in message and "0xe9" in message


def test_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_bytes(b'\xef\xbb\xbf[liquid]\npreset = "milk"\n')
    assert load_scene(path).liquid.preset == "milk"


def test_scene_error_is_a_value_error():
    assert issubclass(SceneError, ValueError)
    assert math.isclose(loads_scene("").simulation.gravity[1], -9.81)


@pytest.mark.parametrize("path", ["/etc/cron.d", "../up", "a/../../b", "~/x", "C:\\x", "a\\..\\b"])
def test_paths_that_leave_the_current_folder_are_not_contained(path):
    assert not is_contained_path(path)
    # the scene itself may hold it (a user's own file); only using it is refused
    assert loads_scene(f"[output]\ndir = '{path}'\n").output.dir == path


@pytest.mark.parametrize("path", ["out/x", "a b/ü", "./here", "x..y/z"])
def test_relative_paths_below_are_contained(path):
    assert is_contained_path(path)
