"""The jumper's problem-file sections (pydantic; Hubbard et al. 1989, docs/PROBLEMS.md): links,
aerodynamics, wind, hill, take-off, controls, landing, calibration, measured flights, and
``JumperProblem``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, PrivateAttr, ValidationError, field_validator, model_validator

from ski_ocp.errors import InputError
from ski_ocp.problems.hills import read_hill_file, shipped_hill
from ski_ocp.problems.schema_common import (
    MAX_DENSITY,
    MAX_DURATION,
    MAX_INERTIA,
    MAX_LENGTH,
    MAX_MASS,
    MAX_RATE,
    MAX_SPEED,
    Angle,
    Bound,
    Coordinate,
    Finite,
    Guess,
    Int,
    Interval,
    ProblemName,
    Rate,
    Solver,
    SweepSpec,
    Transcription,
    _check_interval,
    _field_error,
    _Strict,
)


class LinkTable(_Strict):
    """Explicit link parameters (defaults: docs/MODELLING.md); an omitted one keeps its default."""
    l1: Finite | None = Field(None, gt=0, le=MAX_LENGTH, description="ski rear tip → ankle [m]")
    l2: Finite | None = Field(None, gt=0, le=MAX_LENGTH, description="legs: ankle → hip [m]")
    l3: Finite | None = Field(None, gt=0, le=MAX_LENGTH,
        description="torso+head: hip → shoulder [m]")
    l4: Finite | None = Field(None, gt=0, le=MAX_LENGTH, description="arms: shoulder → wrist [m]")
    b1: Finite | None = Field(None, ge=-MAX_LENGTH, le=MAX_LENGTH, description=(
        "CM distance of link 1 from its proximal end [m]; within [-0.5 l, 1.5 l] of its link"))
    b2: Finite | None = Field(None, ge=-MAX_LENGTH, le=MAX_LENGTH)
    b3: Finite | None = Field(None, ge=-MAX_LENGTH, le=MAX_LENGTH)
    b4: Finite | None = Field(None, ge=-MAX_LENGTH, le=MAX_LENGTH)
    m1: Finite | None = Field(None, gt=0, le=MAX_MASS, description="mass [kg]")
    m2: Finite | None = Field(None, gt=0, le=MAX_MASS)
    m3: Finite | None = Field(None, gt=0, le=MAX_MASS)
    m4: Finite | None = Field(None, gt=0, le=MAX_MASS)
    I1: Finite | None = Field(None, gt=0, le=MAX_INERTIA, description="centroidal inertia [kg m²]")
    I2: Finite | None = Field(None, gt=0, le=MAX_INERTIA)
    I3: Finite | None = Field(None, gt=0, le=MAX_INERTIA)
    I4: Finite | None = Field(None, gt=0, le=MAX_INERTIA)
    # the jumper with knees (jumper.knee: true) numbers its links 1 skis, 2 shanks, 3 thighs,
    # 4 torso+head, 5 arms
    l5: Finite | None = Field(None, gt=0, le=MAX_LENGTH,
        description="five-link jumper: arms, shoulder → wrist [m]")
    b5: Finite | None = Field(None, ge=-MAX_LENGTH, le=MAX_LENGTH)
    m5: Finite | None = Field(None, gt=0, le=MAX_MASS)
    I5: Finite | None = Field(None, gt=0, le=MAX_INERTIA)


class Anthropometry(_Strict):
    """Links built from the athlete (Winter/Dempster fractions, docs/MODELLING.md)."""
    height: Finite = Field(1.77, gt=0.5, lt=2.5, description="body height [m]")
    mass: Finite = Field(60.0, gt=0, le=MAX_MASS, description="body mass [kg]")
    equipment_mass: Finite = Field(12.5, ge=7.0, le=100,
        description="skis, boots, bindings, suit [kg]; at least the 7 kg pair of skis")
    ski_length: Finite = Field(2.57, gt=0, le=MAX_LENGTH, description="ski length [m]")


class JumperBody(_Strict):
    knee: bool = Field(False, description="five-link jumper: the legs split at the knee into "
                       "shanks and thighs (docs/MODELLING.md); take-off angles th1..th5")
    anthropometry: Anthropometry | None = None
    links: LinkTable = Field(default_factory=LinkTable)
    ski_length: Finite = Field(2.57, gt=0, le=MAX_LENGTH,
        description="ski length for the ski tip point [m]")
    g: Finite = Field(9.81, gt=0, le=30, description="gravity [m/s²]")


class Aerodynamics(_Strict):
    kind: Literal["hubbard1989", "table", "none"] = "hubbard1989"
    rho: Finite = Field(1.1, gt=0, le=MAX_DENSITY,
        description="air density [kg/m³] (Calgary altitude)")
    lift_scale: Finite | None = Field(None, gt=0, le=10,
        description="default 1.2 (hubbard1989), 1 (table)")
    drag_scale: Finite | None = Field(None, gt=0, le=10,
        description="default 0.85 (hubbard1989), 1 (table)")
    coefficients: dict[str, Annotated[Finite, Field(ge=-1e4, le=1e4)]] = Field(
        default_factory=dict, description="other surrogate coefficients by name")
    table: str | None = Field(None, description="CSV grid of L/q, D/q, PM/q (kind: table)")

    @model_validator(mode="after")
    def _table_needs_file(self):
        if self.kind == "table" and not self.table:
            raise ValueError("kind 'table' needs a 'table' CSV file")
        return self


class WindStation(_Strict):
    """One station of a wind field (docs/WIND.md): its position and the wind there."""
    x: Finite = Field(ge=-2000, le=2000, description="position along the hill: the CM's x [m]")
    wx: Finite = Field(ge=-MAX_SPEED, le=MAX_SPEED,
                       description="horizontal wind, + towards the landing [m/s]")
    wy: Finite = Field(ge=-MAX_SPEED, le=MAX_SPEED, description="vertical wind, + up [m/s]")


class Wind(_Strict):
    """A constant wind ``{x, y}`` or a field of stations ``{stations: [{x, wx, wy}, ...]}``,
    piecewise linear in the CM's x between stations and constant outside; stations are
    numbered from 0 in error messages and field paths (``wind.stations.0.wx``)."""
    x: Finite = Field(0.0, ge=-MAX_SPEED, le=MAX_SPEED,
                      description="constant horizontal wind, + towards the landing "
                      "(tailwind) [m/s]")
    y: Finite = Field(0.0, ge=-MAX_SPEED, le=MAX_SPEED,
                      description="constant vertical wind, + up [m/s]")
    stations: list[WindStation] | None = Field(
        None, description="wind field: stations with x strictly increasing (replaces x, y)")
    measure_at: list[Finite] | None = Field(
        None, description="FIS measuring positions along x [m] (default 15, 30, 45, 60, 75)")

    @field_validator("stations")
    @classmethod
    def _stations_ordered(cls, v):
        if v is None:
            return v
        if not v:
            raise ValueError("a wind field needs at least one station")
        for k in range(1, len(v)):
            if not v[k].x > v[k - 1].x:
                raise _field_error((k, "x"), f"station x must increase strictly ({v[k].x:g} "
                                   f"after station {k - 1} at {v[k - 1].x:g})", v[k].x)
        return v

    @field_validator("measure_at")
    @classmethod
    def _positions_ordered(cls, v):
        if v is None:
            return v
        if not v:
            raise ValueError("give at least one measuring position or leave it out")
        for k in range(1, len(v)):
            if not v[k] > v[k - 1]:
                raise _field_error((k,), f"measuring positions must increase strictly ({v[k]:g} "
                                   f"after {v[k - 1]:g})", v[k])
        return v

    @model_validator(mode="after")
    def _one_form(self):
        # x = y = 0 with stations is what a dumped problem holds: not a second wind
        if self.stations is not None and (self.x or self.y):
            raise ValueError("give either x, y (a constant wind) or stations, not both")
        return self


#: the fields of the ICR-1992-style generator, not read by a certified hill (kind icr2008)
ICR1992_FIELDS = ("w", "h_over_n", "s", "beta_p_deg", "beta0_deg", "l1", "l2", "r2", "x_end")


class HillSpec(_Strict):
    """The landing hill: the ICR-1992-style generator (``icr1992``, default ``k89``), a
    surveyed profile (``profile``), or a certified hill (``icr2008``, docs/HILLS.md): a shipped
    hill by name (``hill: innsbruck-hs130``, short for ``{kind: icr2008, name: ...}``), a hill
    file (``file:``) or the certificate inline (``certificate:``)."""
    kind: Literal["icr1992", "profile", "icr2008"] = "icr1992"
    name: str = Field("k89", max_length=200, description="the hill's name; kind icr2008 "
                      "without file or certificate: a shipped hill (docs/HILLS.md)")
    file: str | None = Field(None, description="kind icr2008: a hill file (YAML), relative to "
                             "the problem file")
    certificate: dict[str, Finite | None] | None = Field(
        None, description="kind icr2008: the certificate's fields inline, as in a hill file "
        "(w, h_over_n or h and n, s, alpha_deg, t, ...; docs/HILLS.md)")
    w: Finite = Field(89.0, gt=0, le=300, description="chord T→K [m]")
    h_over_n: Finite = Field(0.54, gt=0, le=1, description="height/length ratio of T→K")
    s: Finite = Field(3.2, ge=0, le=20,
        description="take-off edge height above the knoll base F [m]")
    beta_p_deg: Finite = Field(37.0, gt=0, lt=60, description="landing-slope angle at P and K")
    beta0_deg: Finite | None = Field(None, ge=0, lt=60, description="knoll angle at F (βP/6)")
    l1: Finite = Field(12.0, ge=0, le=100, description="P = K − l1 along the slope [m]")
    l2: Finite = Field(15.0, ge=0, le=100, description="L = K + l2 along the slope [m]")
    r2: Finite = Field(95.0, gt=0, le=1000, description="transition radius [m]")
    x_end: Finite = Field(250.0, gt=0, le=1000, description="end of the outrun [m]")
    profile: str | None = Field(None, description="CSV of x, y (kind: profile)")
    hill_size: Finite | None = Field(None, gt=0, description="hill size HS [m] for the FIS wind "
                                    "compensation (default: arc length F to L of icr1992; "
                                    "a profile has none unless given)")

    @model_validator(mode="before")
    @classmethod
    def _shipped_name(cls, data):
        """``hill: innsbruck-hs130`` names a shipped hill; ``derived`` (the points ``ski-ocp
        show`` writes out) is recomputed from the certificate, never read."""
        if isinstance(data, str):
            return {"kind": "icr2008", "name": data}
        if isinstance(data, dict) and "derived" in data:
            data = {k: v for k, v in data.items() if k != "derived"}
        return data

    @model_validator(mode="after")
    def _profile_needs_file(self):
        if self.kind == "profile" and not self.profile:
            raise ValueError("kind 'profile' needs a 'profile' CSV file")
        if self.kind == "icr2008" and self.file is not None and self.certificate is not None:
            raise ValueError("give a certified hill's 'file' or its 'certificate', not both")
        return self


class TableSpec(_Strict):
    """The take-off table (docs/MODELLING.md): straight, falling towards the edge at (0, 0)."""
    angle_deg: Finite = Field(10.0, ge=0, le=30, description="inclination γ [deg]")
    length: Finite = Field(6.0, gt=0, le=30, description="length along the table [m]")
    mu: Finite = Field(0.03, ge=0, lt=1, description="ski-snow friction coefficient")
    intervals: Int = Field(20, ge=2, le=2000,
                           description="collocation intervals of the table phase")


class Inrun(_Strict):
    """The start of the table phase: the in-run crouch sliding at the in-run speed."""
    speed: Finite = Field(23.5, gt=0, le=MAX_SPEED, description="in-run speed v_in [m/s]")
    start_distance: Finite = Field(6.0, gt=0, le=30,
        description="the ankle's distance before the edge along the table at the start [m]")
    crouch_deg: tuple[Angle, Angle, Angle, Angle, Angle] = Field(
        (-10.0, 55.0, 165.0, 15.0, 190.0),
        description="in-run crouch: absolute angles th1..th5 [deg] (th1 = -γ on the table)")
    free_crouch: bool = Field(False, description="leave the crouch free within the joint "
                              "bounds (zero joint rates) instead of prescribing it")
    hold_crouch: bool = Field(False, description="task jump: hold the posture on the table "
                              "(no extension; the torques keep it), the flight optimised")


#: The torque generators' names (ski_ocp.jumper.strength.GENERATOR_NAMES): ankle_ext is
#: plantarflexion, ankle_flex dorsiflexion.
_GENERATOR_NAMES = ("ankle_ext", "ankle_flex", "knee_ext", "knee_flex", "hip_ext", "hip_flex",
                    "shoulder_ext", "shoulder_flex")


class TakeoffSpec(_Strict):
    preset: Literal["hubbard1989", "nykanen1988", "ulaga1988", "edwards1988"] | None = None
    vx: Finite | None = Field(None, gt=0, le=MAX_SPEED, description="CM horizontal velocity [m/s]")
    vy: Finite | None = Field(None, ge=-MAX_SPEED, le=MAX_SPEED,
        description="CM vertical velocity [m/s]")
    angles_deg: tuple[Angle, ...] | None = Field(
        None, description="absolute link angles th1..th4 [deg] (th1..th5 for the jumper with "
        "knees)")
    omega: Rate | tuple[Rate, ...] | None = Field(
        None, description="link angular velocity [rad/s], one for all or one per link")
    position: tuple[Coordinate, Coordinate] = Field((0.0, 0.0),
        description="ankle position at t=0 [m]")
    table: TableSpec | None = Field(
        None, description="the table this take-off left (a whole jump's takeoff_state): the "
        "flight keeps above its line")
    activations: dict[Literal[_GENERATOR_NAMES], Annotated[Finite, Field(ge=0, le=1)]] | None \
        = Field(None, description="the torque generators' activations at the take-off (a "
                "whole jump's takeoff_state with generators): a flight with generators starts "
                "from them (the ankle's are the table's: in the air the binding holds the ski)")

    @field_validator("angles_deg", "omega")
    @classmethod
    def _one_per_link(cls, v):
        if isinstance(v, tuple) and len(v) not in (4, 5):
            raise ValueError(f"{len(v)} values: give one per link (4, or 5 with knees)")
        return v

    @model_validator(mode="after")
    def _complete(self):
        if self.preset is None and (self.vx is None or self.vy is None
                                    or self.angles_deg is None):
            raise ValueError("give a preset or all of vx, vy and angles_deg")
        return self


class JumperControls(_Strict):
    ankle_torque: Bound = Field(default_factory=lambda: Bound(lb=-300, ub=300))
    knee_torque: Bound = Field(default_factory=lambda: Bound(lb=-600, ub=600),
                               description="five-link jumper, both legs [N m]")
    hip_torque: Bound = Field(default_factory=lambda: Bound(lb=-400, ub=400))
    shoulder_torque: Bound = Field(default_factory=lambda: Bound(lb=-150, ub=150))


class JointLimits(_Strict):
    theta_deg: Interval = (5.0, 100.0)
    sigma_deg: Interval = (-15.0, 120.0)
    phi_deg: Interval = (30.0, 240.0)
    rate_limit: Finite = Field(10.0, gt=0, le=MAX_RATE,
        description="|theta'|,|sigma'|,|phi'| bound [rad/s]")
    kappa_deg: Interval = Field((0.0, 130.0), description="five-link jumper: knee flexion "
                                "[deg]; equal bounds lock the knee at that angle")
    knee_rate_limit: Finite = Field(15.0, gt=0, le=MAX_RATE, description="|kappa'| [rad/s]")
    table_theta_max_deg: Finite = Field(150.0, ge=0, le=180,
        description="upper bound of theta on the table (the in-run crouch) [deg]")

    _order = field_validator("theta_deg", "sigma_deg", "phi_deg", "kappa_deg")(_check_interval)


class Landing(_Strict):
    posture: bool = True
    theta_deg: Interval = (45.0, 100.0)
    sigma_deg: Interval = (-15.0, 60.0)
    torso_to_ski_deg: Interval = (20.0, 90.0)
    kappa_deg: Interval = Field((0.0, 60.0), description="five-link jumper: knee at touchdown")
    max_link_rate: Finite = Field(3.0, gt=0, le=MAX_RATE,
        description="|th_i'| at touchdown [rad/s]")
    clearance: Finite = Field(0.05, ge=0, le=1, description="clearance c of every point [m]")
    clearance_time: Finite = Field(0.05, gt=0, le=MAX_DURATION,
        description="time constant of c(t) [s]")
    equivalent_fall_height: Finite | None = Field(
        None, gt=0, le=100, description="bound on the slope-normal landing speed sqrt(2 g h) [m]")
    phase: bool | None = Field(
        None, description="task jump: the skis land after the touchdown (a plastic impact, "
        "then a landing phase on the profile, docs/MODELLING.md, \"Landing\"); default on "
        "on a certified hill (hill.kind icr2008), off on the others")
    max_force_bw: Finite | None = Field(
        None, gt=0, le=50, description="task jump with the landing phase: bound on the snow's "
        "normal force N in body weights m g")
    max_impact_impulse_Ns: Finite | None = Field(
        None, gt=0, le=10000, description="task jump with the landing phase: bound on the "
        "touchdown impact's normal impulse on the skis [N s] (the plastic impact dissipates "
        "for free: a straight-legged touchdown stops the whole body's normal motion in it)")

    _order = field_validator("theta_deg", "sigma_deg", "torso_to_ski_deg",
                             "kappa_deg")(_check_interval)


class JumperObjective(_Strict):
    kind: Literal["max-distance", "max-normal-velocity", "hold-crouch"] = Field(
        "max-distance", description="max-distance (flights, whole jump); the table phase "
        "alone (task: table): max-normal-velocity at the edge, or hold-crouch")
    torque_regularisation: Finite = Field(1e-6, ge=0, le=1, description="m per (N m)² s")


class Calibration(_Strict):
    target_distance: Finite = Field(91.86, gt=0, le=1000,
                                    description="m (Hubbard et al. 1989, Fig. 6)")
    target_flight_time: Finite = Field(3.62, gt=0, le=MAX_DURATION,
                                       description="s (Hubbard et al. 1989)")
    parameters: list[Literal["lift_scale", "drag_scale"]] = ["lift_scale", "drag_scale"]


class FreeParameter(_Strict):
    lb: Rate
    ub: Rate
    init: Rate | None = None

    @model_validator(mode="after")
    def _ordered(self):
        _check_interval((self.lb, self.ub))
        if self.init is not None and not self.lb <= self.init <= self.ub:
            raise ValueError(f"init {self.init} is outside [{self.lb}, {self.ub}]")
        return self


_C3D_AXES = ("X", "Y", "Z", "-X", "-Y", "-Z")
_MarkerLabel = Annotated[str, Field(min_length=1, max_length=200)]


class C3DMarkers(_Strict):
    """Labels of the markers in a C3D file, by role (each defaults to its role's name)."""
    ski_tail: _MarkerLabel = Field("ski_tail", description="rear end of the skis (x, y)")
    ski_tip: _MarkerLabel = Field("ski_tip", description="front end of the skis (th1)")
    ankle: _MarkerLabel = Field("ankle", description="ankle joint (th2 with the hip)")
    knee: _MarkerLabel = Field("knee", description="knee joint (the five-link jumper only: th2 "
                               "with the ankle, th3 with the hip)")
    hip: _MarkerLabel = Field("hip", description="hip joint")
    shoulder: _MarkerLabel = Field("shoulder", description="shoulder joint")
    wrist: _MarkerLabel = Field("wrist",
                                description="wrist (th4 with the shoulder; th5 with knees)")


class C3DOptions(_Strict):
    """How a C3D file's markers become the film (see docs/MEASURED_FLIGHTS.md)."""
    axes: tuple[Literal[_C3D_AXES], Literal[_C3D_AXES]] = Field(
        ("X", "Z"), description="the lab axes pointing forward and up (X, Y, Z, or -X ...)")
    markers: C3DMarkers = Field(default_factory=C3DMarkers)

    @field_validator("axes")
    @classmethod
    def _two_axes(cls, v):
        if v[0].lstrip("-") == v[1].lstrip("-"):
            raise ValueError(f"forward and up are the same lab axis ({v[0]}, {v[1]})")
        return v


class Measurement(_Strict):
    """A measured flight (CSV: t, th1..th4, optionally x, y and/or x_cm, y_cm; or a C3D file
    of markers)."""
    file: str = Field(description="measured-flight CSV or C3D file (.c3d), relative to the "
                      "problem file")
    sigma_angle: Finite = Field(0.01, gt=0, description="angle standard deviation [rad]")
    sigma_position: Finite = Field(0.02, gt=0, description="position standard deviation [m]")
    estimate: list[Literal["lift_scale", "drag_scale", "pm_scale"]] = Field(
        default_factory=list, description="track: aerodynamic scales fitted as parameters")
    torque_regularisation: Finite = Field(
        0.0, ge=0, description="track: weight of the torque-size integral ∫(Ta²+Th²+Ts²) dt "
        "[(N m)^-2 s^-1]; the first version's objective (1e-6 with "
        "torque_rate_regularisation 0), an option: its torques follow the noise")
    torque_rate_regularisation: Finite = Field(
        1e-6, ge=0, description="track: > 0 (the default) makes the torques states and adds "
        "this weight times ∫(Ta'²+Th'²+Ts'²) dt [(N m/s)^-2 s^-1]; 0: the torques are "
        "controls")
    ignore_unknown_columns: bool = Field(
        False, description="skip columns other than t, th1..th4, x, y, x_cm, y_cm")
    edge_time: Finite = Field(0.1, ge=0, description="inverse dynamics: samples this close to "
                             "either end are left out of the scale fit [s]")
    add_noise_seed: Int | None = Field(
        None, ge=0, description="add Gaussian noise of sigma_angle and sigma_position to the "
        "file's values, from numpy default_rng(seed): noise-level studies on a noise-free film")
    c3d: C3DOptions = Field(default_factory=C3DOptions,
                            description="C3D files: lab axes and marker labels")

    @field_validator("estimate")
    @classmethod
    def _once(cls, v):
        if len(set(v)) != len(v):
            raise ValueError("a scale is named twice")
        return v


#: The lab tasks of the jumper's strength (docs/MODELLING.md, "Torque generators").
STRENGTH_TASKS = ("squat-jump", "calibrate-strength")
#: The tasks whose five-link jumper has torque generators unless ``strength.model: box``.
GENERATOR_TASKS = ("jump", "table", "optimal", *STRENGTH_TASKS)
#: The default five-link jumper's strength scale: the one with which its lab squat jump
#: (task squat-jump, 30 intervals) reaches 0.30 m, computed by task calibrate-strength
#: (problems/calibrate-strength.yaml; problems/squat-jump.yaml carries the same value).
CALIBRATED_SCALE = 1.7303

#: The weight of the activations' rates in the air [m s] (``strength.flight_rate_weight:
#: auto``): with the table's 1e-5 the flight's activations alternate from one 42 ms interval
#: to the next, 100 times as much makes them smooth for 0.5 m of distance (docs/MODELLING.md).
FLIGHT_RATE_WEIGHT = 1e-3
#: The flight's energy guard with generators [J] (``strength.energy_guard_J: auto``).
ENERGY_GUARD_J = 10.0
#: The tasks whose solve is a multi-start over guesses (``solver.starts``).
MULTISTART_TASKS = ("optimal", "jump")


class JumperSolver(Solver):
    """The solver section of a jumper problem: the common one and ``starts``."""
    starts: Int = Field(1, ge=1, le=20, description=(
        "starts from different first guesses (perturbed flight postures; docs/MODELLING.md, "
        "\"Starts and local optima\"): the best is kept and every start reported (tasks "
        "optimal and jump)"))


class GeneratorOverride(_Strict):
    """One torque generator's parameters replacing the default's (docs/MODELLING.md, "Torque
    generators"); an omitted one keeps its default."""
    T0: Finite | None = Field(None, gt=0, le=1e5,
                              description="isometric torque, both sides of the body [N m]")
    omega_max: Finite | None = Field(None, gt=0, le=1e4,
                                     description="concentric rate where the torque vanishes "
                                     "[rad/s] (a model parameter, not a bound on the joint: "
                                     "large values make the torque independent of the rate)")
    omega_c_ratio: Finite | None = Field(None, gt=0, le=100,
                                         description="omega_c / omega_max (Hill's curvature)")
    theta_opt_deg: Angle | None = Field(None, description="angle of the largest torque [deg]")
    sigma_deg: Finite | None = Field(None, gt=0, le=1e4, description="width of the angle "
                                     "term [deg]")


class StrengthSpec(_Strict):
    """The athlete's strength: box bounds on the joint torques (``controls``) or torque
    generators with activation (docs/MODELLING.md, "Torque generators"). Omitted, ``model``
    is ``generators`` for the five-link jumper's flights, whole jump, table and lab jump and
    ``box`` for the four-link jumper; ``scale`` is the five-link jumper's calibrated scale
    (ski_ocp.jumper.activation.CALIBRATED_SCALE) on the whole jump, the table and the
    flights, 1 on the lab tasks."""
    model: Literal["box", "generators"] | None = Field(
        None, description="box: the torque bounds of 'controls'; generators: torque "
        "generators with activation; omitted: generators for the five-link jumper (jump, "
        "table, optimal, squat-jump, calibrate-strength), box otherwise")
    scale: Finite | None = Field(None, gt=0, le=100,
                                 description="multiplies every generator's T0; omitted: the "
                                 "five-link jumper's calibrated scale (calibrate-strength to a "
                                 "0.30 m squat jump)")
    generators: dict[Literal[_GENERATOR_NAMES], GeneratorOverride] = Field(
        default_factory=dict, description="per-generator overrides of the defaults")
    activation_rate: Finite = Field(20.0, gt=0, le=1e6, description="bound on the "
                                    "activations' rates |a'| [1/s] (20: a full ramp takes "
                                    "50 ms); whole jump, table and flights")
    energy_guard_J: Literal["auto"] | Annotated[Finite, Field(gt=0, le=1e6)] | None = Field(
        "auto", description="the flight's energy balance (the joints' and the air's work "
        "against the change of kinetic and potential energy) held within this many joules "
        "at every collocation point, so that the controls cannot chatter with the mesh and "
        "gain energy from its collocation error (docs/MODELLING.md, \"The flight's energy "
        "guard\"); auto: 10 J with generators, off with the box; null: off")
    flight_rate_weight: Literal["auto"] | Annotated[Finite, Field(ge=0, le=1)] = Field(
        "auto", description="generators after the edge (the flight and the landing): the "
        "weight of the activations' rates in the objective, w * int sum a'^2 dt [m s]; "
        "auto: 1e-3 (with the table's and the lab jump's 1e-5 the flight's activations "
        "alternate with its mesh, docs/MODELLING.md, \"Smooth activations in the air\"); "
        "1e-5: the table's")
    unloaded_edge: bool = Field(
        True, description="generators, whole jump and table: the skis leave the table "
        "unloaded (N = 0 at the edge) and the crouch is held at the start (zero joint "
        "accelerations), as torques made by activations cannot jump; false drops both "
        "(for comparisons with the box, whose torque controls jump at the edge)")
    calibrate_whole_jump: bool = Field(
        True, description="task calibrate-strength: then solve the calibrated athlete's "
        "whole jump (jump-hubbard1989 with this jumper at the scale found; minutes) and "
        "report its take-off and distance")
    calibrate_to_jump_height_m: Finite | None = Field(
        None, gt=0, le=3, description="task calibrate-strength: the measured squat-jump "
        "height [m] the scale is found for")


#: What a certified hill's certificate gives the table phase: (section, field) -> the
#: certificate's field.
HILL_TAKEOFF_FIELDS = {("table", "angle_deg"): "alpha_deg", ("table", "length"): "t",
                       ("inrun", "speed"): "v0"}


def hill_takeoff_values(spec: HillSpec) -> dict:
    """The table angle, table length and in-run speed a certified hill's certificate gives
    ((section, field) -> value, the numbers it has): from its inline certificate, its hill
    file or the shipped hill it names. A hill that cannot be read gives none here (the hill
    itself is refused, naming file and field, when its profile is built)."""
    if spec.kind != "icr2008":
        return {}
    if spec.certificate is not None:
        fields = spec.certificate
    else:
        try:
            path = (Path(spec.file) if spec.file is not None
                    else shipped_hill(spec.name) if spec.name != "k89" else None)
            fields = {} if path is None else read_hill_file(path).fields
        except InputError:
            return {}
    out = {}
    for key, name in HILL_TAKEOFF_FIELDS.items():
        value = fields.get(name)
        if (isinstance(value, (int, float)) and not isinstance(value, bool)
                and math.isfinite(value)):
            out[key] = float(value)
    return out


def landing_phase_on(problem) -> bool:
    """Whether the whole jump (task jump) has the landing phase: ``landing.phase`` as given,
    else on for a certified hill (``hill.kind: icr2008``) and off on the others (k89 and a
    surveyed profile keep the whole jump that ends at the touchdown)."""
    if problem.task != "jump":
        return False
    if problem.landing.phase is not None:
        return bool(problem.landing.phase)
    return problem.hill.kind == "icr2008"


class JumperProblem(_Strict):
    name: ProblemName
    description: str = ""
    model: Literal["jumper"]
    task: Literal["simulate", "rigid-omega", "optimal", "calibrate", "inverse-dynamics",
                  "track", "jump", "table", "squat-jump", "calibrate-strength"] = "optimal"
    jumper: JumperBody = Field(default_factory=JumperBody)
    aerodynamics: Aerodynamics = Field(default_factory=Aerodynamics)
    wind: Wind = Field(default_factory=Wind)
    hill: HillSpec = Field(default_factory=HillSpec)
    takeoff: TakeoffSpec = Field(default_factory=lambda: TakeoffSpec(preset="hubbard1989"))
    table: TableSpec = Field(default_factory=TableSpec,
                             description="take-off table (tasks jump and table)")
    inrun: Inrun = Field(default_factory=Inrun, description="start of the table phase")
    controls: JumperControls = Field(default_factory=JumperControls)
    joint_limits: JointLimits = Field(default_factory=JointLimits)
    landing: Landing = Field(default_factory=Landing)
    strength: StrengthSpec = Field(default_factory=StrengthSpec,
                                   description="box torque bounds or torque generators "
                                   "(docs/MODELLING.md, \"Torque generators\")")
    objective: JumperObjective = Field(default_factory=JumperObjective)
    free_parameters: dict[Literal["omega"], FreeParameter] = Field(default_factory=dict)
    calibration: Calibration | None = None
    measurement: Measurement | None = None
    transcription: Transcription = Field(default_factory=Transcription)
    solver: JumperSolver = Field(default_factory=JumperSolver)
    guess: Guess = Field(default_factory=Guess)
    simulation_t_max: Finite = Field(10.0, gt=0, le=MAX_DURATION,
        description="forward-simulation horizon [s]")
    sweep: SweepSpec | None = None
    # which table and in-run values came from a certified hill, and which the problem gave
    _takeoff_origin: dict | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _measured_tasks_need_data(self):
        if self.task in ("inverse-dynamics", "track") and self.measurement is None:
            raise ValueError(f"task '{self.task}' needs a 'measurement' section with a file")
        return self

    @model_validator(mode="after")
    def _takeoff_from_the_hill(self):
        """On a certified hill the table phase takes the hill's table (t, α) and in-run speed
        (v0) where the problem gives none of its own (:func:`hill_takeoff_values`); the
        in-run crouch, if not given either, turns with the table (the same posture relative
        to the skis)."""
        if self.task not in ("jump", "table") or self.hill.kind != "icr2008":
            return self
        from_hill, given = {}, {}
        hill = hill_takeoff_values(self.hill)
        for (section, key), value in hill.items():
            spec = getattr(self, section)
            if key in spec.model_fields_set:
                given[f"{section}.{key}"] = getattr(spec, key)
                continue
            try:
                setattr(spec, key, float(value))
            except ValidationError:
                raise _field_error(("hill",), f"the hill's {HILL_TAKEOFF_FIELDS[section, key]}"
                                   f" = {value:g} is outside the range of {section}.{key}; "
                                   f"give {section}.{key}", value) from None
            from_hill[f"{section}.{key}"] = float(value)
        if "table.angle_deg" in from_hill and "crouch_deg" not in self.inrun.model_fields_set:
            turn = -self.table.angle_deg - self.inrun.crouch_deg[0]
            self.inrun.crouch_deg = tuple(a + turn for a in self.inrun.crouch_deg)
        self._takeoff_origin = {"from_hill": from_hill, "given": given}
        return self

    @model_validator(mode="after")
    def _links_of_the_jumper(self):
        """A take-off's angles and rates are one per link: four links, or five with knees."""
        n = 5 if self.jumper.knee else 4
        what = "the five-link jumper (jumper.knee: true)" if n == 5 else "the four-link jumper"
        to = self.takeoff
        if to.angles_deg is not None and len(to.angles_deg) != n:
            raise _field_error(("takeoff", "angles_deg"), f"{len(to.angles_deg)} angles for "
                               f"{what}: give th1..th{n}", to.angles_deg)
        if isinstance(to.omega, tuple) and len(to.omega) != n:
            raise _field_error(("takeoff", "omega"), f"{len(to.omega)} rates for {what}: give "
                               f"one number or {n}", to.omega)
        st = self.strength
        if st.model == "generators" and n != 5:
            raise _field_error(("strength", "model"), "the four-link jumper keeps the box "
                               "torque bounds (the generators are the five-link jumper's: "
                               "jumper.knee: true)", st.model)
        if st.model == "generators" and self.task not in GENERATOR_TASKS:
            raise _field_error(("strength", "model"), f"task '{self.task}' keeps the box "
                               "torque bounds (generators: tasks "
                               f"{', '.join(GENERATOR_TASKS)})", st.model)
        for name in self.strength.generators:
            if n != 5 and name.startswith("knee_"):
                raise _field_error(("strength", "generators", name), "the four-link jumper "
                                   "has no knee (jumper.knee: true)", name)
        if self.task in STRENGTH_TASKS:
            if "model" in self.strength.model_fields_set and self.strength.model == "box":
                raise _field_error(("strength", "model"), f"task '{self.task}' needs the "
                                   "torque generators (strength.model: generators)", "box")
            if (self.task == "calibrate-strength"
                    and self.strength.calibrate_to_jump_height_m is None):
                raise _field_error(("strength", "calibrate_to_jump_height_m"),
                                   "task 'calibrate-strength' needs the measured squat-jump "
                                   "height [m]", None)
        if self.task in ("jump", "table", *STRENGTH_TASKS) and n != 5:
            raise _field_error(("jumper", "knee"), f"task '{self.task}' needs the five-link "
                               "jumper (jumper.knee: true)", self.jumper.knee)
        kind = self.objective.kind
        if self.task in STRENGTH_TASKS:
            return self
        if (self.task == "table") != (kind in ("max-normal-velocity", "hold-crouch")):
            raise _field_error(("objective", "kind"), f"'{kind}' is not an objective of task "
                               f"'{self.task}' (the table phase alone: max-normal-velocity "
                               "or hold-crouch; flights and the whole jump: max-distance)", kind)
        if self.task in ("jump", "table"):
            ir, tb = self.inrun, self.table
            if ir.start_distance > tb.length:
                raise _field_error(("inrun", "start_distance"),
                                   f"the ankle starts {ir.start_distance:g} m before the edge, "
                                   f"beyond the {tb.length:g} m table", ir.start_distance)
            # the table is the in-run's last part, about 0.25 v_in long (FIS ICR 1992): one
            # longer than 0.5 v_in [m per m/s] leaves no in-run at that speed
            if tb.length > 0.5 * ir.speed:
                raise _field_error(("table", "length"),
                                   f"a {tb.length:g} m table is longer than the in-run allows "
                                   f"at {ir.speed:g} m/s (at most 0.5 v_in = "
                                   f"{0.5 * ir.speed:g} m; FIS: about 0.25 v_in)", tb.length)
        return self

    def strength_model(self) -> str:
        """``strength.model``, its default resolved: torque generators for the five-link
        jumper's tasks in ``GENERATOR_TASKS``, box bounds otherwise."""
        if self.strength.model is not None:
            return self.strength.model
        return "generators" if self.jumper.knee and self.task in GENERATOR_TASKS else "box"

    def energy_guard(self) -> float | None:
        """``strength.energy_guard_J``, ``auto`` resolved: 10 J with generators, None (off)
        with the box."""
        guard = self.strength.energy_guard_J
        if guard == "auto":
            return ENERGY_GUARD_J if self.strength_model() == "generators" else None
        return None if guard is None else float(guard)

    def flight_rate_weight(self) -> float:
        """``strength.flight_rate_weight``, ``auto`` resolved (``FLIGHT_RATE_WEIGHT``)."""
        w = self.strength.flight_rate_weight
        return FLIGHT_RATE_WEIGHT if w == "auto" else float(w)

    def unloaded_edge(self) -> bool:
        """The table's edge and start conditions of the generators (``strength.unloaded_edge``
        with generators; the box has none)."""
        return self.strength_model() == "generators" and self.strength.unloaded_edge

    def strength_scale(self) -> float:
        """``strength.scale``, its default resolved: the five-link jumper's calibrated scale
        (``CALIBRATED_SCALE``), 1 for the four-link jumper."""
        if self.strength.scale is not None:
            return float(self.strength.scale)
        return CALIBRATED_SCALE if self.jumper.knee else 1.0

    def unused_fields(self) -> dict[str, str]:
        """Field path → why this problem does not read it: a file or an override that gives
        one is refused (``problems.loading.refuse_unused``), rather than ignored."""
        out = {}
        task = f"task '{self.task}'"
        if self.task in ("jump", "table"):
            out["takeoff"] = (f"{task} starts from the in-run and finds its own take-off "
                              "(the flights read it)")
        else:
            for section in ("inrun", "table"):
                out[section] = f"{task} has no table phase (tasks jump and table read it)"
        if self.strength_model() == "box":
            # strength.model itself is checked by the validator (generators where they are not
            # available is an error; box where it is the default changes nothing)
            why = (f"{task} of the {'five' if self.jumper.knee else 'four'}-link jumper keeps "
                   "the box torque bounds of 'controls' (strength.model 'box'; the five-link "
                   f"jumper's tasks {', '.join(GENERATOR_TASKS)} have torque generators)")
            out.update(dict.fromkeys(("strength.scale", "strength.generators",
                                      "strength.calibrate_to_jump_height_m",
                                      "strength.activation_rate",
                                      "strength.flight_rate_weight", "takeoff.activations"),
                                     why))
        elif self.task not in STRENGTH_TASKS:
            out["strength.calibrate_to_jump_height_m"] = (
                f"{task} solves at strength.scale (task calibrate-strength reads it)")
        if self.task in STRENGTH_TASKS:
            lab = f"{task} is the lab squat jump, with the torque generators"
            out["strength.activation_rate"] = lab + " at its own 20 /s"
            out["strength.flight_rate_weight"] = lab + " on the ground (its rates' weight 1e-5)"
            out.update(dict.fromkeys(("takeoff", "controls", "joint_limits", "landing",
                                      "objective",
                                      "free_parameters", "simulation_t_max"),
                                     lab + " from the default in-run crouch (it reads "
                                     "jumper, strength, transcription and solver)"))
            if self.task == "squat-jump":
                out["strength.calibrate_to_jump_height_m"] = (
                    f"{task} solves at strength.scale (task calibrate-strength reads it)")
        if self.task == "table" and self.strength_model() == "generators":
            out["strength.flight_rate_weight"] = (f"{task} has no flight (its activations' "
                                                  "rates weigh 1e-5, as on a whole jump's table)")
        if self.task not in MULTISTART_TASKS:
            out["solver.starts"] = (f"{task} has one start (tasks optimal and jump read "
                                    "solver.starts)")
        if self.task != "jump":
            why = (f"{task} has no landing phase (task jump reads landing.phase and "
                   "landing.max_force_bw)")
            out.update({"landing.phase": why, "landing.max_force_bw": why,
                        "landing.max_impact_impulse_Ns": why})
        elif self.landing.phase is False:
            why = "the whole jump ends at the touchdown (landing.phase: false)"
            out.update({"landing.max_force_bw": why, "landing.max_impact_impulse_Ns": why})
        if self.task != "calibrate":
            out["calibration"] = f"{task} calibrates nothing (task calibrate reads it)"
        if self.task not in ("inverse-dynamics", "track"):
            out["measurement"] = (f"{task} reads no measured flight (tasks inverse-dynamics "
                                  "and track do)")
        if self.hill.kind == "icr2008":
            why = ("a certified hill (hill.kind icr2008) is built from its certificate "
                   "(docs/HILLS.md)")
            out.update({f"hill.{k}": why for k in ICR1992_FIELDS + ("profile",)})
        else:
            why = f"hill.kind '{self.hill.kind}' reads no certificate (kind icr2008 does)"
            out.update({"hill.file": why, "hill.certificate": why})
        if not self.jumper.knee:
            knee = "the four-link jumper has no knee (jumper.knee: true reads it)"
            out.update(dict.fromkeys(("controls.knee_torque", "joint_limits.kappa_deg",
                                      "joint_limits.knee_rate_limit", "landing.kappa_deg",
                                      "jumper.links.l5", "jumper.links.b5", "jumper.links.m5",
                                      "jumper.links.I5"), knee))
        return out
