"""The value types and the base of the scene's tables: strict numbers and flags, the ranges
of fractions and temperatures, vectors of a fixed length, and the error of a check that
involves more than one key (``FIELD_ERROR``, which :mod:`coffeesim.scene.io` points at).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
)
from pydantic_core import PydanticCustomError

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


def not_blank(error: str) -> AfterValidator:
    """An after-validator refusing a text of only white space, as the error type ``error``."""

    def check(value: str) -> str:
        if not value.strip():
            raise PydanticCustomError(error, "must not be empty")
        return value

    return AfterValidator(check)


def field_error(field: str, message: str) -> PydanticCustomError:
    """The error of a check across keys, naming the key ``field`` it points at."""
    return PydanticCustomError(
        FIELD_ERROR, "{field}: {message}", {"field": field, "message": message}
    )


class SceneTable(BaseModel):
    """A table of a scene file: frozen, and unknown keys are errors."""

    model_config = ConfigDict(frozen=True, extra="forbid")
