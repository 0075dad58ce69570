"""The skier's problem-file sections (pydantic; the skate-skiing dissertation, docs/PROBLEMS.md):
body, stroke, snow, air, push data and control, and ``SkierProblem``."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from ski_ocp.problems.schema_common import (
    MAX_DENSITY,
    MAX_DURATION,
    MAX_LENGTH,
    MAX_MASS,
    MAX_SPEED,
    Extension,
    Finite,
    Inertia,
    Int,
    Interval,
    ProblemName,
    Solver,
    SweepSpec,
    Transcription,
    _check_interval,
    _Strict,
)


class SkierBody(_Strict):
    ski_mass: Finite = Field(1.5, gt=0, le=MAX_MASS, description="ski + boot [kg]")
    ski_length: Finite = Field(1.9, gt=0, le=MAX_LENGTH, description="[m]")
    leg_mass: Finite = Field(3.5, gt=0, le=MAX_MASS, description="lower leg [kg]")
    leg_length: Finite = Field(0.43, gt=0, le=MAX_LENGTH, description="[m]")
    body_mass: Finite = Field(70.0, gt=0, le=MAX_MASS,
        description="upper body (rest of the skier) [kg]")
    body_inertia: tuple[Inertia, Inertia, Inertia] = Field((8.0, 8.0, 2.0),
                                                     description="diag [kg m²]")
    g: Finite = Field(9.81, gt=0, le=30, description="gravity [m/s²]")

    @field_validator("body_inertia")
    @classmethod
    def _positive(cls, v):
        if min(v) <= 0:
            raise ValueError("inertias must be positive")
        return v


class Stroke(_Strict):
    duration: Finite = Field(1.0, gt=0, le=MAX_DURATION, description="T [s]")
    v0: Finite = Field(5.0, gt=0, le=MAX_SPEED,
        description="initial glide speed along the ski [m/s]")
    laws: Literal["linear", "cosine", "fourier"] = "linear"
    ski_yaw_deg: Finite = Field(15.0, gt=-90, lt=90)
    edge_deg: Finite = Field(0.0, gt=-90, lt=90, description="[deg]")
    track: Literal["time", "incline"] = "time"
    track_rise: Finite = Field(0.14, ge=-MAX_LENGTH, le=MAX_LENGTH,
        description="time-law track height change [m]")
    track_slope_deg: Finite = Field(2.0, gt=-30, lt=30)
    leg_roll_deg: Interval = (0.0, 45.0)
    leg_pitch_deg: Interval = (-20.0, 20.0)
    extension: tuple[Extension, Extension] = (0.5, 0.9)


class Snow(_Strict):
    mu: Finite | None = Field(0.03, ge=0, lt=1, description="Coulomb coefficient; null: from data")
    normal_force: Literal["body-weight", "constraint"] = "body-weight"
    epsilon: Finite = Field(1e-3, gt=0, le=1, description="friction smoothing speed [m/s]")
    friction: bool = True


class Air(_Strict):
    rho: Finite = Field(1.3, gt=0, le=MAX_DENSITY, description="air density [kg/m³]")
    cda: Finite = Field(0.55, ge=0, le=10, description="drag area [m²]")
    drag: bool = True


class PushData(_Strict):
    data: str | None = Field(None, description="force-binding CSV (t, Fx, Fy, Fz, ski frame)")
    harmonics: Int = Field(6, ge=1, le=40)
    stroke: Int = Field(0, ge=0, le=10000, description="which detected stroke to replay")


class PushControl(_Strict):
    max_force_body_weights: Finite = Field(1.5, gt=0, le=20)
    extension: tuple[Extension, Extension] = (0.5, 0.95)
    max_work: Finite = Field(200.0, gt=0, le=1e5, description="net push work bound [J]")
    glide_time: Finite = Field(0.5, ge=0, le=MAX_DURATION,
        description="T_glide for the distance objective [s]")
    speed_gain: Finite = Field(0.03, ge=-MAX_SPEED, le=MAX_SPEED,
        description="min-effort: mean-speed gain over no push [m/s]")
    dae: Literal["drift-free", "baumgarte"] = "drift-free"
    checks: Literal["quick", "full"] = Field(
        "quick", description="quick: every interval re-integrated from its start with its own "
        "push (cvodes, rtol 1e-8); full: also the whole stroke re-simulated (DOP853, rtol "
        "1e-10) and the Baumgarte form solved beside the drift-free one for comparison")

    _order = field_validator("extension")(_check_interval)


class CycleControl(_Strict):
    """The steady skating cycle (task cycle-max-speed; docs/MODELLING.md, "Steady skating")."""
    power_w: Finite = Field(250.0, gt=0, le=5000,
        description="mean power P of the work budget: push plus drivers <= P T [W]")
    free_yaw: bool = Field(False, description="the optimiser chooses the ski yaw within "
                           "yaw_bounds_deg (else stroke.ski_yaw_deg)")
    yaw_bounds_deg: tuple[Annotated[Finite, Field(gt=0, lt=90)],
                          Annotated[Finite, Field(gt=0, lt=90)]] = (5.0, 35.0)
    v0_guess: Finite = Field(4.0, gt=0, le=MAX_SPEED,
        description="glide speed of the initial guess (the no-push stroke) [m/s]")
    formulation: Literal["cyclic", "single-phase"] = Field(
        "cyclic", description="cyclic: one phase linked to itself by the transfer map; "
        "single-phase: v0 a parameter with v0+ = v0 as a final constraint (a cross-check)")

    _order = field_validator("yaw_bounds_deg")(_check_interval)


class PolesSection(_Strict):
    """Both poles pushing together in a V2 (G3) stroke (task cycle-max-speed;
    docs/MODELLING.md, "Skating with poles"): the stroke becomes a poling phase of free
    duration and a leg-only phase."""
    length: Finite = Field(1.55, gt=0, le=MAX_LENGTH,
        description="pole length [m] (about 0.88 of the skier's height)")
    reach: Finite = Field(0.65, ge=0, le=MAX_LENGTH,
        description="the arms' reach: l(0) <= l <= l(0) + reach, l = |shoulder - tip| [m]")
    plant_angle_deg: Finite = Field(75.0, gt=0, lt=90,
        description="angle of the line tip -> shoulder with the track plane at the plant [deg]")
    max_force_body_weights: Finite = Field(0.6, ge=0, le=20,
        description="bound of the pole force F_p (both poles) [m g] (ski_ocp's default)")
    max_work_share: Finite = Field(0.5, ge=0, le=1,
        description="the poles' work at most this share of the budget P T (ski_ocp's default)")
    min_duration: Finite = Field(0.1, gt=0, le=MAX_DURATION,
        description="shortest poling phase [s]")
    max_duration: Finite | None = Field(None, gt=0, le=MAX_DURATION,
        description="longest poling phase [s]; null: the stroke (less the leg phase's 1 %)")
    duration_guess: Finite | None = Field(None, gt=0, le=MAX_DURATION,
        description="initial guess of the poling duration [s]; null: 0.25 T within the bounds")
    intervals: Int = Field(6, ge=1, le=2000,
        description="mesh intervals of the poling phase (the leg phase: transcription.intervals)")

    @model_validator(mode="after")
    def _durations(self):
        if self.max_duration is not None and self.max_duration < self.min_duration:
            raise ValueError(f"max_duration: must not be below min_duration "
                             f"({self.min_duration}), got {self.max_duration}")
        return self


class SkierProblem(_Strict):
    name: ProblemName
    description: str = ""
    model: Literal["skier"]
    task: Literal["replay", "max-distance", "min-effort", "cycle-max-speed"] = "replay"
    skier: SkierBody = Field(default_factory=SkierBody)
    stroke: Stroke = Field(default_factory=Stroke)
    snow: Snow = Field(default_factory=Snow)
    air: Air = Field(default_factory=Air)
    push: PushData = Field(default_factory=PushData)
    control: PushControl = Field(default_factory=PushControl)
    cycle: CycleControl = Field(default_factory=CycleControl)
    poles: PolesSection | None = Field(None, description="V2 skating with poles (the cycle); "
                                       "null: no poles")
    transcription: Transcription = Field(default_factory=lambda: Transcription(intervals=40))
    solver: Solver = Field(default_factory=Solver)
    sweep: SweepSpec | None = None

    @model_validator(mode="after")
    def _ipopt_only(self):
        if self.solver.name != "ipopt":   # the skier DAE's NLP has no stage-wise layout
            raise ValueError("solver.name: the skier problems are solved by ipopt only")
        return self

    def unused_fields(self) -> dict[str, str]:
        """Field path → why this problem does not read it: a file or an override that gives
        one is refused (``problems.loading.refuse_unused``), rather than ignored."""
        if self.task != "cycle-max-speed":
            why = (f"task '{self.task}' is one stroke, not a steady cycle (task "
                   "cycle-max-speed reads it)")
            return {"cycle": why, "poles": why}
        return {}
