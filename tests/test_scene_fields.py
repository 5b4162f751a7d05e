"""The scene schema field by field and edits by path (coffeesim.scene.fields): what the window's
forms show and check, tested without Qt or a display."""

from __future__ import annotations

import subprocess
import sys

import pytest

from coffeesim.scene import Scene, default_scene
from coffeesim.scene.fields import (
    FieldSpec,
    Problem,
    edit_scene,
    field_spec,
    get_path,
    set_field,
    set_path,
    unit_of,
)


def test_the_module_needs_no_qt():
    # In a fresh interpreter: this session may have loaded Qt for the window's tests.
    probe = (
        "import sys, coffeesim.scene.fields; "
        "print(any(m.startswith('PySide6') for m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


# -- what the schema says about a field -------------------------------------------------------


def test_a_field_has_the_schemas_title_unit_and_bounds():
    spec = field_spec(("liquid", "density"))
    assert spec == FieldSpec(
        path=("liquid", "density"),
        title="Density",
        description="Override of the rest density, in kg/m³ (100 to 20000).",
        unit="kg/m³",
        kind="number",
        minimum=100.0,
        maximum=20000.0,
        optional=True,  # unset: the preset's value
    )


def test_a_strict_bound_an_integer_and_a_choice():
    assert field_spec(("simulation", "particle_spacing")).exclusive_minimum == 0.0
    iterations = field_spec(("simulation", "max_iterations"))
    assert (iterations.kind, iterations.unit, iterations.minimum) == ("integer", "", 2)
    solver = field_spec(("simulation", "solver"))
    assert solver.choices == ("classic", "wcsph", "dfsph")
    assert not solver.optional


def test_a_vector_component_inherits_the_vectors_text():
    component = field_spec(("spawn", 0, "size", 1))
    assert component.title == field_spec(("spawn", 0, "size")).title == "Size"
    assert (component.kind, component.unit, component.exclusive_minimum) == ("number", "m", 0.0)
    assert field_spec(("machine", "rotation", 2)).unit == "°"  # degrees, shown as a sign


@pytest.mark.parametrize(
    ("description", "unit"),
    [
        ("Simulated time, in s.", "s"),
        ("Override of the dynamic viscosity, in Pa·s (0 to 1e4).", "Pa·s"),
        ("Rotation about x, then y, then z, in degrees (applied after scale).", "°"),
        ("Fraction of the capacity, in the cup (dimensionless, 0 to 1).", ""),
        ("Extents in [x, y, z].", ""),
        ("A name.", ""),
    ],
)
def test_the_unit_comes_from_the_description(description, unit):
    assert unit_of(description) == unit


def test_the_range_in_words_in_a_display_unit():
    spacing = field_spec(("simulation", "particle_spacing"))
    assert spacing.range_text() == "more than 0 m"
    assert spacing.range_text(scale=1000.0, unit="mm") == "more than 0 mm"
    fill = field_spec(("cup", "fill"))
    assert fill.range_text() == "at least 0, at most 1"


# -- paths into the scene ---------------------------------------------------------------------


def test_get_path_reads_models_lists_and_dicts():
    scene = default_scene()
    assert get_path(scene, ("cup", "model")) == scene.cup.model
    assert get_path(scene, ("spawn", 99, "size")) is None  # no such block: unset
    assert get_path({"a": [{"b": 1}]}, ("a", 0, "b")) == 1
    assert get_path({"a": None}, ("a", "b")) is None


def test_set_path_copies_and_adds_an_unset_table():
    data = {"simulation": {"duration": 1.0}, "spawn": [{"size": (1, 2, 3)}]}
    out = set_path(data, ("spawn", 0, "size", 1), 5)
    assert out == {"simulation": {"duration": 1.0}, "spawn": [{"size": [1, 5, 3]}]}
    assert data["spawn"][0]["size"] == (1, 2, 3)  # the original is untouched
    assert set_path({"cup": None}, ("cup", "fill"), 0.5) == {"cup": {"fill": 0.5}}


# -- edits --------------------------------------------------------------------------------------


def test_an_accepted_edit_is_a_new_validated_scene():
    scene = default_scene()
    edited = set_field(scene, ("simulation", "duration"), 2.5)
    assert isinstance(edited, Scene)
    assert edited.simulation.duration == 2.5
    assert scene.simulation.duration != 2.5  # scenes are immutable
    assert edited == Scene.model_validate(edited.model_dump(mode="python"))


def test_a_refused_edit_is_the_schemas_reason():
    scene = default_scene()
    problem = set_field(scene, ("simulation", "particle_spacing"), -0.001)
    assert problem == Problem(
        loc=("simulation", "particle_spacing"),
        kind="greater_than",
        ctx={"gt": 0.0},
        message="Input should be greater than 0",
    )
    assert str(problem) == "simulation.particle_spacing: must be more than 0"
    assert problem.words(scale=1000.0, unit="mm") == "must be more than 0 mm"
    wrong_type = set_field(scene, ("simulation", "duration"), "soon")
    assert str(wrong_type) == "simulation.duration: must be a number"


def test_edit_scene_takes_any_change_of_the_data():
    scene = default_scene()

    def no_spawn(data: dict) -> dict:
        return {**data, "spawn": []}

    edited = edit_scene(scene, no_spawn)
    assert isinstance(edited, Scene)
    assert edited.spawn == ()
    assert isinstance(edit_scene(scene, lambda data: {**data, "colour": 1}), Problem)
