"""The ``phases:`` section of a task made of phases (docs/PHASES.md): per phase its mesh, its
transcription and the bounds and guess of its duration.

A sport decides which phases its task has, names them and gives each its defaults::

    JumpPhases = phases_section("JumpPhases", {
        "table": {"intervals": 20, "duration": (0.05, 1.0)},
        "flight": {"intervals": 60, "duration": (1.0, 8.0), "duration_guess": 3.5}})

    class JumpTask(...):
        phases: JumpPhases = Field(default_factory=JumpPhases)

A file then overrides only what it names (``phases: {flight: {intervals: 80}}`` keeps the
flight's other defaults); an unknown phase name is refused; ``ski-ocp show`` prints every phase
with every field filled in (``model_dump``). The engine reads a phase's settings by attribute
(``ocp/options.py::phase_options``).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator

from ski_ocp.problems.schema_common import MAX_DURATION, Finite, Int

__all__ = ["PhaseSettings", "phases_section"]

Duration = Annotated[Finite, Field(gt=0, le=MAX_DURATION)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class PhaseSettings(_Strict):
    """One phase's numerics: mesh, transcription, duration bounds [s] and guess [s]."""
    intervals: Int = Field(20, ge=1, le=2000, description="mesh intervals of the phase")
    method: Literal["lgr", "hermite-simpson", "trapezoidal"] = "lgr"
    degree: Int = Field(3, ge=1, le=9, description="LGR degree")
    controls: Literal["constant", "linear"] = "constant"
    duration: tuple[Duration, Duration] = Field(
        (0.1, 10.0), description="bounds of the phase's duration [s]; equal bounds: a fixed "
        "duration")
    duration_guess: Duration | None = Field(
        None, description="initial guess of the duration [s]; left out: the middle of the "
        "bounds")

    @model_validator(mode="after")
    def _ordered(self):
        lo, hi = self.duration
        if lo > hi:
            raise ValueError(f"duration: lower bound {lo:g} s is above the upper bound {hi:g} s")
        g = self.duration_guess
        if g is not None and not lo <= g <= hi:
            raise ValueError(f"duration_guess {g:g} s is outside the duration bounds "
                             f"[{lo:g}, {hi:g}] s")
        if g is None:   # written out, so that ``show`` prints the guess that is used
            object.__setattr__(self, "duration_guess", 0.5 * (lo + hi))
        return self

    @property
    def fixed(self) -> bool:
        return self.duration[0] == self.duration[1]


def phases_section(model_name: str, defaults: dict[str, dict],
                   description: str = "") -> type[BaseModel]:
    """A pydantic model of a ``phases:`` section with one field per phase, in order.

    Parameters
    ----------
    model_name : str
        The model's name (it appears in the JSON Schema).
    defaults : dict
        {phase name: {PhaseSettings field: default}}, the sport's defaults of each phase; a
        file's values for a phase are merged field by field over them.
    description : str
        What the section is (the JSON Schema's description).
    """
    for phase, values in defaults.items():
        PhaseSettings(**values)     # the sport's own defaults must be valid
        if not phase.isidentifier():
            raise ValueError(f"phase name {phase!r} is not an identifier")

    def fill_defaults(cls, data):
        if not isinstance(data, dict):
            return data
        out = dict(data)
        for phase, values in defaults.items():
            given = out.get(phase, {})
            if isinstance(given, BaseModel):
                continue
            if isinstance(given, dict):
                out[phase] = {**values, **given}
        return out

    # a default instance (pydantic copies it for every model) so that the JSON Schema shows
    # each phase's own defaults
    fields = {phase: (PhaseSettings, Field(PhaseSettings(**values),
                                           description=f"phase '{phase}'"))
              for phase, values in defaults.items()}
    return create_model(
        model_name, __base__=_Strict, __doc__=description or f"the phases {list(defaults)}",
        __validators__={"_fill_defaults": model_validator(mode="before")(
            classmethod(fill_defaults))},
        **fields)
