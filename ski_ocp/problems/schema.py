"""The problem-file schema (pydantic): what a validated problem holds, with defaults.

A problem file names a model (``jumper`` or ``skier``), a task, and the physics and numerics
the task needs. Defaults are the documented ones (``docs/MODELLING.md``), so that a named problem file only
says what is particular to it. A file may ``extends:`` a named problem (or another file) and
override fields; ``--set path=value`` overrides are applied on top, before validation.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


def _check_interval(value, name="interval"):
    if value is None:
        return value
    lo, hi = value
    if lo > hi:
        raise ValueError(f"lower bound {lo} is above the upper bound {hi}")
    return value


Interval = tuple[float, float]


# --------------------------------------------------------------------------- jumper
class LinkTable(_Strict):
    """Explicit link parameters (SPEC 1.3 table); any omitted value keeps the default."""
    l1: float | None = Field(None, gt=0, description="ski rear tip → ankle [m]")
    l2: float | None = Field(None, gt=0, description="legs: ankle → hip [m]")
    l3: float | None = Field(None, gt=0, description="torso+head: hip → shoulder [m]")
    l4: float | None = Field(None, gt=0, description="arms: shoulder → wrist [m]")
    b1: float | None = Field(None, description="CM distance of link 1 from its proximal end [m]")
    b2: float | None = Field(None)
    b3: float | None = Field(None)
    b4: float | None = Field(None)
    m1: float | None = Field(None, gt=0, description="mass [kg]")
    m2: float | None = Field(None, gt=0)
    m3: float | None = Field(None, gt=0)
    m4: float | None = Field(None, gt=0)
    I1: float | None = Field(None, gt=0, description="centroidal inertia [kg m²]")
    I2: float | None = Field(None, gt=0)
    I3: float | None = Field(None, gt=0)
    I4: float | None = Field(None, gt=0)


class Anthropometry(_Strict):
    """Links built from the athlete (SPEC 1.3 fractions)."""
    height: float = Field(1.77, gt=0.5, lt=2.5, description="body height [m]")
    mass: float = Field(60.0, gt=0, description="body mass [kg]")
    equipment_mass: float = Field(12.5, ge=0, description="skis, boots, bindings, suit [kg]")
    ski_length: float = Field(2.57, gt=0, description="ski length [m]")


class JumperBody(_Strict):
    anthropometry: Anthropometry | None = None
    links: LinkTable = Field(default_factory=LinkTable)
    ski_length: float = Field(2.57, gt=0, description="ski length for the ski tip point [m]")
    g: float = Field(9.81, gt=0, description="gravity [m/s²]")


class Hubbard1989Coefficients(_Strict):
    """Overrides of the SPEC 1.4 surrogate's coefficients (names as in ski_ocp.environment.aero)."""
    model_config = ConfigDict(extra="allow")


class Aerodynamics(_Strict):
    kind: Literal["hubbard1989", "table", "none"] = "hubbard1989"
    rho: float = Field(1.1, gt=0, description="air density [kg/m³] (Calgary altitude)")
    lift_scale: float | None = Field(None, gt=0, description="default 1.2 (hubbard1989), 1 (table)")
    drag_scale: float | None = Field(None, gt=0, description="default 0.85 (hubbard1989), 1 (table)")
    coefficients: dict[str, float] = Field(default_factory=dict,
                                           description="other surrogate coefficients by name")
    table: str | None = Field(None, description="CSV grid of L/q, D/q, PM/q (kind: table)")

    @model_validator(mode="after")
    def _table_needs_file(self):
        if self.kind == "table" and not self.table:
            raise ValueError("kind 'table' needs a 'table' CSV file")
        return self


class Wind(_Strict):
    x: float = Field(0.0, description="horizontal wind, + towards the landing [m/s]")
    y: float = Field(0.0, description="vertical wind, + up [m/s]")


class HillSpec(_Strict):
    kind: Literal["icr1992", "profile"] = "icr1992"
    name: str = "k89"
    w: float = Field(89.0, gt=0, description="chord T→K [m]")
    h_over_n: float = Field(0.54, gt=0, description="height/length ratio of T→K")
    s: float = Field(3.2, ge=0, description="take-off edge height above the knoll base F [m]")
    beta_p_deg: float = Field(37.0, gt=0, lt=60, description="landing-slope angle at P and K")
    beta0_deg: float | None = Field(None, ge=0, lt=60, description="knoll angle at F (βP/6)")
    l1: float = Field(12.0, ge=0, description="P = K − l1 along the slope [m]")
    l2: float = Field(15.0, ge=0, description="L = K + l2 along the slope [m]")
    r2: float = Field(95.0, gt=0, description="transition radius [m]")
    x_end: float = Field(250.0, gt=0, description="end of the outrun [m]")
    profile: str | None = Field(None, description="CSV of x, y (kind: profile)")

    @model_validator(mode="after")
    def _profile_needs_file(self):
        if self.kind == "profile" and not self.profile:
            raise ValueError("kind 'profile' needs a 'profile' CSV file")
        return self


class TakeoffSpec(_Strict):
    preset: Literal["hubbard1989", "nykanen1988", "ulaga1988", "edwards1988"] | None = None
    vx: float | None = Field(None, gt=0, description="CM horizontal velocity [m/s]")
    vy: float | None = Field(None, description="CM vertical velocity [m/s]")
    angles_deg: tuple[float, float, float, float] | None = Field(
        None, description="absolute link angles th1..th4 [deg]")
    omega: float | tuple[float, float, float, float] | None = Field(
        None, description="link angular velocity [rad/s], one for all or one per link")
    position: tuple[float, float] = Field((0.0, 0.0), description="ankle position at t=0 [m]")

    @model_validator(mode="after")
    def _complete(self):
        if self.preset is None and (self.vx is None or self.vy is None
                                    or self.angles_deg is None):
            raise ValueError("give a preset or all of vx, vy and angles_deg")
        return self


class Bound(_Strict):
    lb: float
    ub: float

    @model_validator(mode="after")
    def _ordered(self):
        _check_interval((self.lb, self.ub))
        return self


class JumperControls(_Strict):
    ankle_torque: Bound = Field(default_factory=lambda: Bound(lb=-300, ub=300))
    hip_torque: Bound = Field(default_factory=lambda: Bound(lb=-400, ub=400))
    shoulder_torque: Bound = Field(default_factory=lambda: Bound(lb=-150, ub=150))


class JointLimits(_Strict):
    theta_deg: Interval = (5.0, 100.0)
    sigma_deg: Interval = (-15.0, 120.0)
    phi_deg: Interval = (30.0, 240.0)
    rate_limit: float = Field(10.0, gt=0, description="|theta'|,|sigma'|,|phi'| bound [rad/s]")

    _order = field_validator("theta_deg", "sigma_deg", "phi_deg")(_check_interval)


class Landing(_Strict):
    posture: bool = True
    theta_deg: Interval = (45.0, 100.0)
    sigma_deg: Interval = (-15.0, 60.0)
    torso_to_ski_deg: Interval = (20.0, 90.0)
    max_link_rate: float = Field(3.0, gt=0, description="|th_i'| at touchdown [rad/s]")
    clearance: float = Field(0.05, ge=0, description="clearance c of every point [m]")
    clearance_time: float = Field(0.05, gt=0, description="time constant of c(t) [s]")
    equivalent_fall_height: float | None = Field(
        None, gt=0, description="bound on the slope-normal landing speed sqrt(2 g h) [m]")

    _order = field_validator("theta_deg", "sigma_deg", "torso_to_ski_deg")(_check_interval)


class JumperObjective(_Strict):
    kind: Literal["max-distance"] = "max-distance"
    torque_regularisation: float = Field(1e-6, ge=0, description="m per (N m)² s")


class Calibration(_Strict):
    target_distance: float = Field(91.86, gt=0, description="m (seed Fig. 6)")
    target_flight_time: float = Field(3.62, gt=0, description="s (seed)")
    parameters: list[Literal["lift_scale", "drag_scale"]] = ["lift_scale", "drag_scale"]


class Transcription(_Strict):
    method: Literal["lgr", "hermite-simpson", "trapezoidal"] = "lgr"
    degree: int = Field(3, ge=1, le=9)
    intervals: int = Field(60, ge=2, le=2000)
    controls: Literal["constant", "linear"] = "constant"
    dynamics: Literal["implicit", "explicit"] = "implicit"
    refine_tol: float | None = Field(
        None, gt=0, description="mesh refinement: largest interval defect allowed in positions "
        "[m] and angles [rad] (rates: ten times it); needs refine_rounds > 0")
    refine_rounds: int = Field(0, ge=0, le=10, description="re-solves allowed for refinement")


class Solver(_Strict):
    name: Literal["ipopt", "fatrop"] = Field(
        "ipopt", description="NLP solver: ipopt, or fatrop (structure-exploiting interior "
        "point, jumper optimal flights; needs a C compiler; docs/CONTINUATION.md)")
    max_iter: int = Field(1000, ge=1)
    tol: float = Field(1e-8, gt=0)
    linear_solver: Literal["mumps", "ma27", "ma57", "ma86", "ma97"] = "mumps"
    jit: Literal["auto"] | bool = Field(
        "auto", description="compile the NLP functions with the system C compiler (cached "
        "on disk): true compiles before the first solve, auto uses the cache and otherwise "
        "compiles in the background for later solves, false never")
    print_level: int = Field(0, ge=0, le=12)
    options: dict[str, Any] = Field(default_factory=dict, description="extra Ipopt options")


class Guess(_Strict):
    kind: Literal["rigid-flight"] = "rigid-flight"
    multistart: int = Field(1, ge=1, le=50, description="number of initial guesses tried")
    seed: int = 0


class FreeParameter(_Strict):
    lb: float
    ub: float
    init: float | None = None

    @model_validator(mode="after")
    def _ordered(self):
        _check_interval((self.lb, self.ub))
        if self.init is not None and not self.lb <= self.init <= self.ub:
            raise ValueError(f"init {self.init} is outside [{self.lb}, {self.ub}]")
        return self


class SweepSpec(_Strict):
    vary: dict[str, str | list[float]] = Field(
        description="field path → 'start:stop:step' (inclusive) or a list of values")


class JumperProblem(_Strict):
    name: str
    description: str = ""
    model: Literal["jumper"]
    task: Literal["simulate", "rigid-omega", "optimal", "calibrate"] = "optimal"
    jumper: JumperBody = Field(default_factory=JumperBody)
    aerodynamics: Aerodynamics = Field(default_factory=Aerodynamics)
    wind: Wind = Field(default_factory=Wind)
    hill: HillSpec = Field(default_factory=HillSpec)
    takeoff: TakeoffSpec = Field(default_factory=lambda: TakeoffSpec(preset="hubbard1989"))
    controls: JumperControls = Field(default_factory=JumperControls)
    joint_limits: JointLimits = Field(default_factory=JointLimits)
    landing: Landing = Field(default_factory=Landing)
    objective: JumperObjective = Field(default_factory=JumperObjective)
    free_parameters: dict[Literal["omega"], FreeParameter] = Field(default_factory=dict)
    calibration: Calibration | None = None
    transcription: Transcription = Field(default_factory=Transcription)
    solver: Solver = Field(default_factory=Solver)
    guess: Guess = Field(default_factory=Guess)
    simulation_t_max: float = Field(10.0, gt=0, description="forward-simulation horizon [s]")
    sweep: SweepSpec | None = None


# --------------------------------------------------------------------------- skier
class SkierBody(_Strict):
    ski_mass: float = Field(1.5, gt=0, description="ski + boot [kg]")
    ski_length: float = Field(1.9, gt=0, description="[m]")
    leg_mass: float = Field(3.5, gt=0, description="lower leg [kg]")
    leg_length: float = Field(0.43, gt=0, description="[m]")
    body_mass: float = Field(70.0, gt=0, description="upper body (rest of the skier) [kg]")
    body_inertia: tuple[float, float, float] = Field((8.0, 8.0, 2.0),
                                                     description="diag [kg m²]")
    g: float = Field(9.81, gt=0)

    @field_validator("body_inertia")
    @classmethod
    def _positive(cls, v):
        if min(v) <= 0:
            raise ValueError("inertias must be positive")
        return v


class Stroke(_Strict):
    duration: float = Field(1.0, gt=0, description="T [s]")
    v0: float = Field(5.0, gt=0, description="initial glide speed along the ski [m/s]")
    laws: Literal["linear", "cosine", "fourier"] = "linear"
    ski_yaw_deg: float = Field(15.0, gt=-90, lt=90)
    edge_deg: float = 0.0
    track: Literal["time", "incline"] = "time"
    track_rise: float = Field(0.14, description="time-law track height change [m]")
    track_slope_deg: float = Field(2.0, gt=-30, lt=30)
    leg_roll_deg: Interval = (0.0, 45.0)
    leg_pitch_deg: Interval = (-20.0, 20.0)
    extension: Interval = (0.5, 0.9)


class Snow(_Strict):
    mu: float | None = Field(0.03, ge=0, lt=1, description="Coulomb coefficient; null: from data")
    normal_force: Literal["body-weight", "constraint"] = "body-weight"
    epsilon: float = Field(1e-3, gt=0, description="friction smoothing speed [m/s]")
    friction: bool = True


class Air(_Strict):
    rho: float = Field(1.3, gt=0)
    cda: float = Field(0.55, ge=0, description="drag area [m²]")
    drag: bool = True


class PushData(_Strict):
    data: str | None = Field(None, description="force-binding CSV (t, Fx, Fy, Fz, ski frame)")
    harmonics: int = Field(6, ge=1, le=40)
    stroke: int = Field(0, ge=0, description="which detected stroke to replay")


class PushControl(_Strict):
    max_force_body_weights: float = Field(1.5, gt=0)
    extension: Interval = (0.5, 0.95)
    max_work: float = Field(200.0, gt=0, description="net push work bound [J]")
    glide_time: float = Field(0.5, ge=0, description="T_glide for the distance objective [s]")
    speed_gain: float = Field(0.03, description="min-effort: mean-speed gain over no push [m/s]")
    dae: Literal["drift-free", "baumgarte"] = "drift-free"

    _order = field_validator("extension")(_check_interval)


class SkierProblem(_Strict):
    name: str
    description: str = ""
    model: Literal["skier"]
    task: Literal["replay", "max-distance", "min-effort"] = "replay"
    skier: SkierBody = Field(default_factory=SkierBody)
    stroke: Stroke = Field(default_factory=Stroke)
    snow: Snow = Field(default_factory=Snow)
    air: Air = Field(default_factory=Air)
    push: PushData = Field(default_factory=PushData)
    control: PushControl = Field(default_factory=PushControl)
    transcription: Transcription = Field(default_factory=lambda: Transcription(intervals=40))
    solver: Solver = Field(default_factory=Solver)
    sweep: SweepSpec | None = None

    @model_validator(mode="after")
    def _ipopt_only(self):
        if self.solver.name != "ipopt":   # the skier DAE's NLP has no stage-wise layout
            raise ValueError("solver.name: the skier problems are solved by ipopt only")
        return self


Problem = Annotated[Union[JumperProblem, SkierProblem], Field(discriminator="model")]


class _Root(BaseModel):
    problem: Problem






def problem_schema() -> dict:
    """A JSON Schema for editors, one document (jumper or skier by ``model``)."""
    schema = _Root.model_json_schema()
    defs = schema.pop("$defs", {})
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": "ski_ocp problem",
            "oneOf": [{"$ref": "#/$defs/JumperProblem"}, {"$ref": "#/$defs/SkierProblem"}],
            "$defs": defs}
