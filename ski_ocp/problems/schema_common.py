"""The problem-file schema's common parts (pydantic): strict models, finite numbers and
plausibility limits (docs/PROBLEMS.md), transcription, solver, guess and sweep sections, problem
names."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import InitErrorDetails, PydanticCustomError

from ski_ocp.errors import InputError
from ski_ocp.problems.ipopt import check_ipopt_options, check_linear_solver
from ski_ocp.problems.sweep_values import parse_values


class _Strict(BaseModel):
    # defer_build: a model's validator is built when first used (a jumper solve never builds the
    # skier's), which lowers the cost of importing the schema by about a quarter
    model_config = ConfigDict(extra="forbid", validate_assignment=True, defer_build=True)
    # where each field was given (file, line), filled by problems.loading.load
    _origins: dict | None = PrivateAttr(default=None)


def _check_interval(value):
    if value is None:
        return value
    lo, hi = value
    if lo > hi:
        raise ValueError(f"lower bound {lo} is above the upper bound {hi}")
    return value


# Every number of a problem is finite and a number: NaN, ±inf, booleans and numeric strings are
# refused (``strict`` still takes an int where a float goes). Upper bounds below are physical
# plausibility limits (docs/PROBLEMS.md), chosen wide so that no athlete or hill is excluded
# but 1e308 kg is.
Finite = Annotated[float, Field(strict=True, allow_inf_nan=False)]


def _not_bool_or_text(value):
    if isinstance(value, (bool, str)):
        raise ValueError(f"a whole number is required (got {value!r:.40})")
    return value


# a whole number; 20.0 (a sweep's float range) is taken, True and "20" are not
Int = Annotated[int, BeforeValidator(_not_bool_or_text)]
Angle = Annotated[Finite, Field(ge=-360, le=360)]
Interval = tuple[Angle, Angle]

MAX_MASS = 500.0        # kg, one link or body
MAX_LENGTH = 10.0       # m, one segment
MAX_INERTIA = 100.0     # kg m²
MAX_SPEED = 60.0        # m/s, take-off, glide and wind speeds
MAX_DURATION = 60.0     # s, any horizon
MAX_DENSITY = 2.0       # kg/m³, air
MAX_TORQUE = 5000.0     # N m
MAX_RATE = 50.0         # rad/s
Rate = Annotated[Finite, Field(ge=-MAX_RATE, le=MAX_RATE)]
Inertia = Annotated[Finite, Field(gt=0, le=MAX_INERTIA)]
Coordinate = Annotated[Finite, Field(ge=-1000, le=1000)]
# leg extension |R3 - R1| [m]: a leg folded to nothing has no initial posture
Extension = Annotated[Finite, Field(ge=0.05, le=MAX_LENGTH)]


def _field_error(loc: tuple, message: str, value):
    """A validation error located at ``loc`` below the field being validated."""
    detail = InitErrorDetails(type=PydanticCustomError("value_error", message), loc=loc,
                              input=value)
    return ValidationError.from_exception_data("Wind", [detail])


class Bound(_Strict):
    lb: Finite = Field(ge=-MAX_TORQUE, le=MAX_TORQUE, description="[N m]")
    ub: Finite = Field(ge=-MAX_TORQUE, le=MAX_TORQUE, description="[N m]")

    @model_validator(mode="after")
    def _ordered(self):
        _check_interval((self.lb, self.ub))
        return self


class Transcription(_Strict):
    method: Literal["lgr", "hermite-simpson", "trapezoidal"] = "lgr"
    degree: Int = Field(3, ge=1, le=9)
    intervals: Int = Field(60, ge=2, le=2000)
    controls: Literal["constant", "linear"] = "constant"
    dynamics: Literal["implicit", "explicit"] = "implicit"
    refine_tol: Finite | None = Field(
        None, gt=0, le=1,
        description="mesh refinement: largest interval defect allowed in positions "
        "[m] and angles [rad] (rates: ten times it); needs refine_rounds > 0")
    refine_rounds: Int = Field(0, ge=0, le=10, description="re-solves allowed for refinement")


class Solver(_Strict):
    name: Literal["ipopt", "fatrop"] = Field(
        "ipopt", description="NLP solver: ipopt, or fatrop (structure-exploiting interior "
        "point, for the optimal flights; needs a C compiler; docs/CONTINUATION.md)")
    max_iter: Int = Field(1000, ge=1, le=100000)
    tol: Finite = Field(1e-8, gt=0, le=1)
    linear_solver: Literal["mumps", "ma27", "ma57", "ma77", "ma86", "ma97", "spral"] = Field(
        "mumps", description="Ipopt's linear solver; only those this Ipopt build can load pass")
    jit: Literal["auto"] | bool = Field(
        "auto", description="compile the NLP functions with the system C compiler (cached "
        "on disk): true compiles before the first solve, auto uses the cache and otherwise "
        "compiles in the background for later solves (the skating problems: uses the cache "
        "only), false "
        "never")
    print_level: Int = Field(0, ge=0, le=12)
    options: dict[str, Any] = Field(default_factory=dict, description="extra Ipopt options")

    _solver = field_validator("linear_solver")(check_linear_solver)
    _options = field_validator("options")(check_ipopt_options)


class Guess(_Strict):
    kind: Literal["rigid-flight"] = "rigid-flight"
    multistart: Int = Field(1, ge=1, le=50, description="number of initial guesses tried")
    seed: Int = Field(0, ge=0, le=2**32 - 1)


class SweepSpec(_Strict):
    vary: dict[str, str | list[Finite]] = Field(
        description="field path → 'start:stop:step' (inclusive) or a list of values")
    together: bool = Field(False, description="vary the fields together (point k takes value k "
                           "of every list, all of one length) instead of over a grid")
    corrector: Literal["newton", "ipopt"] = Field(
        "newton", description="how a continued point (an optimal flight) is corrected from "
        "its prediction: newton (Newton's method on the KKT equations of the neighbour's "
        "active set, Ipopt where it is not accepted; docs/CONTINUATION.md) or ipopt")

    @model_validator(mode="before")
    @classmethod
    def _values_readable(cls, data):
        """Each field's values read as a sweep reads them (a range with an infinite bound, a
        NaN in a list), with the field's own message rather than the union type's."""
        if isinstance(data, dict) and isinstance(data.get("vary"), dict):
            for path, spec in data["vary"].items():
                if isinstance(path, str):
                    _sweep_values(path, spec, unique=False)
        return data

    @model_validator(mode="after")
    def _values_distinct(self):
        """Repeated values only where the fields vary together (``together`` as validated)."""
        if not self.together:
            for path, spec in self.vary.items():
                _sweep_values(path, spec, unique=True)
        return self


def _sweep_values(path: str, spec, unique: bool):
    try:
        return parse_values(spec, path, unique=unique, field=path)
    except InputError as err:
        raise _field_error(("vary", path), err.message, spec) from None


def _problem_name(name: str) -> str:
    """A problem's name names its default result folder: a plain folder name, never a path."""
    if not name or len(name) > 100:
        raise ValueError("must be 1 to 100 characters long")
    if "/" in name or "\\" in name or name.startswith("."):
        raise ValueError(f"'{name}' is a path, not a name (no '/', '\\' or leading '.')")
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        raise ValueError("contains control characters")
    return name


ProblemName = Annotated[str, AfterValidator(_problem_name)]
