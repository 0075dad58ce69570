"""Three-body skate skier (docs/MODELLING.md): ski, lower leg, upper body.

Coordinates ``q = [R1x, R1y, R1z, phi1, theta1, psi1, R2x, ..., psi3]`` (18): body 1 the ski
with boot (slender rod along its local x), body 2 the lower leg (rod along its local z),
body 3 the rest of the skier with its origin at the skier's centre of mass. X forward along
the track, Y left, Z up; rotations ``A = Rz(psi) Rx(phi) Ry(theta)``.

The 17 constraints (dissertation Table 2.1), in the order of the multipliers ``lam``:

====  ==========================  =======================================================
0-3   ``ski_snow``                phi1 = edge, theta1 = 0, psi1 = ski yaw, no lateral slip
4-6   ``ankle``                   spherical, ``R1 + A1 r1P = R2 + A2 r2P``
7-11  ``knee``                    prismatic along the leg's local z (3 rotations, 2 slides)
12    ``track_height``            ``R1z = z(t)`` (dissertation) or the inclined plane in position
13-15 ``leg_roll/pitch/yaw``      ``phi2, theta2, psi2`` follow their laws of t
16    ``leg_extension``           ``|R3 - R1| = l(t)``
====  ==========================  =======================================================

leaving one degree of freedom, the glide along the ski line, measured by
``s = R1x cos(psi1) + R1y sin(psi1)`` (horizontal distance along the ski heading); the
initial glide speed ``v0`` is ``s'`` at t = 0 (the ski's speed along its line).

Known properties of this system (checked in ``tests/skier/test_skier_model.py``):
every rotation is prescribed, so a change of ``s`` at fixed t translates the whole skier
along the ski line and the effective mass of ``s`` is the total mass (75 kg); inertias only
affect reactions. Only force components along the ski line change the glide: a
world-vertical push does nothing, and with the track height prescribed in time gravity does
no work on the glide. Hence also the inclined track in position (``track="incline"``).

Forces (docs/MODELLING.md): gravity; smoothed Coulomb friction on the ski, ``f = -mu N v1 /
sqrt(v1.v1 + eps^2)``, applied at the ski's centre of mass with ``v1`` the ski's velocity
(dissertation eq. 2.23), N the body weight (the dissertation's default) or the snow's normal
reaction computed from the track-height multiplier ``lam[12]``: the constraint force on the ski
is ``-lam12 grad_R1 C13``, so ``N = -lam12 |grad_R1 C13|`` (= ``-lam12`` on the dissertation's
track, ``-lam12 / cos(slope)`` on the incline); air drag on body 3 ``-1/2 rho CdA |v3| v3``; a
push force given in the ski frame, ``A1 F``, on body 3's centre of mass.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Callable, Mapping

import casadi as ca
import numpy as np

from ski_ocp.environment.snow import coulomb_friction
from ski_ocp.errors import InputError
from ski_ocp.mechanics.multibody3d import (
    ConstantLaw,
    CosineLaw,
    FourierLaw,
    LinearLaw,
    MinimalCoordinates,
    NumericSystem,
    RigidBody,
    System,
    rotation_zxy,
)
from ski_ocp.mechanics.multibody3d import simulate as simulate_dae
from ski_ocp.skier import forcedata

TRACK_HEIGHT = 12  # index of the track-height constraint (its multiplier gives N)
LAW_KINDS = ("linear", "cosine", "fourier")


@dataclass
class SkaterParameters:
    """All parameters of the skier model (defaults of docs/MODELLING.md; angles in degrees)."""
    ski_mass: float = 1.5
    ski_length: float = 1.9
    leg_mass: float = 3.5
    leg_length: float = 0.43
    body_mass: float = 70.0
    body_inertia: tuple = (8.0, 8.0, 2.0)
    ankle_on_ski: tuple = (-0.05, 0.0, 0.10)
    ankle_on_leg: tuple = (0.0, 0.0, -0.215)
    edge_angle_deg: float = 0.0
    ski_pitch_deg: float = 0.0
    ski_yaw_deg: float = 15.0
    leg_yaw_deg: float | None = None          # None: equal to the ski yaw
    # "time": R1z = z(t) (dissertation); "incline": in position
    track: str = "time"
    track_height: tuple = (0.0, 0.14)         # z(0), z(T) of the time law [m]
    track_slope_deg: float = 2.0              # incline, uphill along the ski line
    leg_roll_deg: tuple = (0.0, 45.0)
    leg_pitch_deg: tuple = (-20.0, 20.0)
    leg_extension: tuple = (0.5, 0.9)         # |R3 - R1| [m]
    duration: float = 1.0
    law: str = "linear"                       # "linear" (dissertation), "cosine", "fourier"
    fourier_laws: Mapping | None = None       # driver name -> (a0, a, b, period) for law="fourier"
    g: float = 9.81
    mu: float = 0.03
    friction_eps: float = 1e-3
    normal_force: str = "body_weight"         # or "constraint" (track-height multiplier)
    rho: float = 1.3
    CdA: float = 0.55
    drag_eps: float = 1e-6
    drive_extension: bool = True              # False: leave the extension free (actuated leg)

    def __post_init__(self):
        if self.normal_force == "body-weight":  # the YAML spelling
            self.normal_force = "body_weight"
        if self.track not in ("time", "incline"):
            raise InputError(f"must be 'time' or 'incline', got {self.track!r}", field="track")
        if self.law not in LAW_KINDS:
            raise InputError(f"must be one of {LAW_KINDS}, got {self.law!r}", field="law")
        if self.normal_force not in ("body_weight", "constraint"):
            raise InputError(f"must be 'body_weight' or 'constraint', got {self.normal_force!r}",
                             field="normal_force")
        if self.duration <= 0:
            raise InputError("must be positive", field="duration")

    @property
    def total_mass(self) -> float:
        return self.ski_mass + self.leg_mass + self.body_mass

    @property
    def body_weight(self) -> float:
        return self.total_mass * self.g


class Skier:
    """The symbolic skier: System (bodies + 17 constraints) and force expressions.

    Symbols: ``system.q, system.qd, system.t`` and ``push`` (3, ski frame). Force
    expressions are generalised (18-vectors); ``lam`` (17) enters only through the friction
    with ``normal_force="constraint"``.
    """

    def __init__(self, params: SkaterParameters | None = None, yaw=None, slope=None):
        """``yaw`` and ``slope`` (casadi symbols [rad], optional) replace the parameters'
        ``ski_yaw_deg`` and ``track_slope_deg`` in the constraints: a ski yaw that an
        optimisation chooses, a slope that a sweep varies on one built problem."""
        self.params = p = params or SkaterParameters()
        self.ski = RigidBody("ski", p.ski_mass,
                             RigidBody.slender_rod_inertia(p.ski_mass, p.ski_length, "x"))
        self.leg = RigidBody("leg", p.leg_mass,
                             RigidBody.slender_rod_inertia(p.leg_mass, p.leg_length, "z"))
        self.upper = RigidBody("upper_body", p.body_mass, p.body_inertia)
        self.system = s = System([self.ski, self.leg, self.upper])
        self.push = ca.SX.sym("F_push", 3)
        self.ski_yaw = np.radians(p.ski_yaw_deg) if yaw is None else yaw
        self.track_slope = np.radians(p.track_slope_deg) if slope is None else slope
        leg_yaw = self.ski_yaw if p.leg_yaw_deg is None else np.radians(p.leg_yaw_deg)

        s.planar_contact(self.ski, np.radians(p.edge_angle_deg), np.radians(p.ski_pitch_deg),
                         self.ski_yaw, group="ski_snow")
        s.spherical(self.ski, p.ankle_on_ski, self.leg, p.ankle_on_leg, group="ankle")
        s.prismatic(self.leg, self.upper, (0, 0, 1), group="knee")
        if p.track == "time":
            s.drive_coordinate(self.ski, "Rz", self.law("track_height", *p.track_height),
                               name="track_height", group="track_height")
        else:
            s.drive_height_on_incline(self.ski, self.track_slope, self.ski_yaw,
                                      name="track_height", group="track_height")
        s.drive_coordinate(self.leg, "phi", self.law("leg_roll", *np.radians(p.leg_roll_deg)),
                           name="leg_roll", group="leg_roll")
        s.drive_coordinate(self.leg, "theta", self.law("leg_pitch", *np.radians(p.leg_pitch_deg)),
                           name="leg_pitch", group="leg_pitch")
        s.drive_coordinate(self.leg, "psi", ConstantLaw(leg_yaw), name="leg_yaw", group="leg_yaw")
        if p.drive_extension:
            s.drive_distance(self.ski, (0, 0, 0), self.upper, (0, 0, 0),
                             self.law("leg_extension", *p.leg_extension),
                             name="leg_extension", group="leg_extension")
        R1, psi1 = s.body(self.ski).R, s.body(self.ski).angles[2]
        self.glide_coordinate = R1[0] * ca.cos(psi1) + R1[1] * ca.sin(psi1)
        self._numeric: dict = {}

    # -- driver laws ----------------------------------------------------------------------
    def law(self, name: str, start: float, end: float):
        p = self.params
        if p.law == "linear":
            return LinearLaw(float(start), float(end), p.duration)
        if p.law == "cosine":
            return CosineLaw(float(start), float(end), p.duration)
        custom = (p.fourier_laws or {}).get(name)
        if custom is None:
            return FourierLaw.half_cosine(float(start), float(end), p.duration)
        a0, a, b, period = custom
        return FourierLaw(float(a0), tuple(a), tuple(b), float(period))

    # -- forces ---------------------------------------------------------------------------
    def ski_velocity(self):
        return self.system.body(self.ski).Rd

    def normal_force_from_multipliers(self, lam):
        """N = -lam12 |d C13 / d R1| (positive when the snow pushes the ski up)."""
        grad = ca.jacobian(self.system.constraints[TRACK_HEIGHT].expr, self.system.body(self.ski).R)
        return -lam[TRACK_HEIGHT] * ca.norm_2(grad)

    def friction_force(self, normal_force=None):
        """World-frame friction on the ski; ``normal_force`` defaults to body weight."""
        N = self.params.body_weight if normal_force is None else normal_force
        return coulomb_friction(self.ski_velocity(), N, self.params.mu, self.params.friction_eps)

    def drag_force(self):
        v3 = self.system.body(self.upper).Rd
        speed = ca.sqrt(ca.dot(v3, v3) + self.params.drag_eps ** 2)
        return -0.5 * self.params.rho * self.params.CdA * speed * v3

    def push_force_world(self, push_ski_frame=None):
        F = self.push if push_ski_frame is None else ca.vertcat(push_ski_frame)
        return ca.mtimes(self.system.body(self.ski).A, F)

    def generalised_forces(self, friction=True, drag=True, lam=None):
        """Dict of generalised forces (18-vectors): gravity, friction, drag, push.

        With ``normal_force="constraint"`` friction needs ``lam`` (symbolic multipliers).
        """
        s, p = self.system, self.params
        out = {"gravity": sum(s.point_force(b, ca.DM([0, 0, -b.mass * p.g])) for b in s.bodies)}
        if friction:
            N = None
            if p.normal_force == "constraint":
                if lam is None:
                    raise ValueError("friction from the normal constraint force needs lam")
                N = self.normal_force_from_multipliers(lam)
            out["friction"] = s.point_force(self.ski, self.friction_force(N))
        else:
            out["friction"] = ca.SX.zeros(s.n)
        out["drag"] = s.point_force(self.upper, self.drag_force()) if drag else ca.SX.zeros(s.n)
        out["push"] = s.point_force(self.upper, self.push_force_world())
        return out

    def equations(self, friction=True, drag=True) -> dict:
        """Symbols and SX expressions of dissertation eq. 2.1, for a collocation transcription.

        Returns ``q, qd, qdd, t, lam, push`` (symbols), ``M, Qv, Qe, C, Cq, Ct, Qd, Cdot``
        and ``residual = [M qdd + Cq^T lam - Qe - Qv; Cq qdd - Qd]``; ``Qe`` contains ``lam``
        when friction uses the normal constraint force.
        """
        s = self.system
        lam = ca.SX.sym("lam", s.m)
        qdd = ca.SX.sym("qdd", s.n)
        Q = self.generalised_forces(friction, drag, lam=lam)
        Qe = Q["gravity"] + Q["friction"] + Q["drag"] + Q["push"]
        return {"q": s.q, "qd": s.qd, "qdd": qdd, "t": s.t, "lam": lam, "push": self.push,
                "M": s.mass_matrix(), "Qv": s.quadratic_velocity_vector(), "Qe": Qe, "forces": Q,
                "C": s.C(), "Cq": s.Cq(), "Ct": s.Ct(), "Qd": s.Qd(),
                "Cdot": s.velocity_constraint(),
                "residual": s.augmented_residual(qdd, lam, Qe), "glide": self.glide_coordinate,
                "com": s.centre_of_mass(), "com_velocity": s.centre_of_mass_velocity()}

    # -- numerics -------------------------------------------------------------------------
    def numeric(self, friction=True, drag=True) -> NumericSystem:
        key = (friction, drag)
        if key not in self._numeric:
            s, p = self.system, self.params
            coupled = friction and p.normal_force == "constraint"
            Q = self.generalised_forces(friction and not coupled, drag)
            Qe = Q["gravity"] + Q["friction"] + Q["drag"] + Q["push"]
            B = None
            if coupled:
                # friction = (per unit of lam12) mu |grad| J1^T v/|v|_eps, linear in lam12
                grad = ca.jacobian(s.constraints[TRACK_HEIGHT].expr, s.body(self.ski).R)
                unit = s.point_force(self.ski, self.friction_force(1.0))
                B = ca.SX.zeros(s.n, s.m)
                B[:, TRACK_HEIGHT] = -ca.norm_2(grad) * unit
            num = NumericSystem(s, Qe, self.push, B)
            if coupled:
                num.unilateral = TRACK_HEIGHT
            self._numeric[key] = num
        return self._numeric[key]

    def initial_guess(self) -> np.ndarray:
        """A rough configuration at t = 0 for Newton: ski at the origin, leg on the ankle."""
        p = self.params
        law_roll = self.law("leg_roll", *np.radians(p.leg_roll_deg))
        law_pitch = self.law("leg_pitch", *np.radians(p.leg_pitch_deg))
        phi2, theta2 = float(law_roll(0.0)), float(law_pitch(0.0))
        psi2 = self.ski_yaw if p.leg_yaw_deg is None else np.radians(p.leg_yaw_deg)
        A1 = np.array(ca.DM(rotation_zxy(np.radians(p.edge_angle_deg), np.radians(p.ski_pitch_deg),
                                         self.ski_yaw)))
        A2 = np.array(ca.DM(rotation_zxy(phi2, theta2, psi2)))
        R1 = np.array([0.0, 0.0, p.track_height[0] if p.track == "time" else 0.0])
        ankle = R1 + A1 @ np.array(p.ankle_on_ski)
        R2 = ankle - A2 @ np.array(p.ankle_on_leg)
        R3 = R2 + A2 @ np.array([0, 0, 0.25])
        return np.concatenate([R1, [np.radians(p.edge_angle_deg), np.radians(p.ski_pitch_deg),
                                    self.ski_yaw],
                               R2, [phi2, theta2, psi2], R3, [phi2, theta2, psi2]])

    def consistent_initial_state(self, v0: float, s0: float = 0.0, t0: float = 0.0):
        """``q, q'`` with all 17 constraints at position and velocity level, ``s = s0, s' = v0``."""
        num = self.numeric(False, False)
        if num.m != num.n - 1:
            raise ValueError(f"{num.n - num.m} degrees of freedom: the glide alone does not fix "
                             "the state")
        f_s = ca.Function("s", [self.system.q],
                          [self.glide_coordinate,
                           ca.jacobian(self.glide_coordinate, self.system.q)])

        def g(q):
            val, jac = f_s(q)
            return float(val), np.asarray(jac)

        return num.consistent_state(self.initial_guess(), t0, (g, s0), v0)

    # -- actuated prismatic leg (docs/MODELLING.md: drive_extension=False, 2 DoF s and d) ----------
    def slider_length(self):
        """``d = |R3 - R2|``: the slider along the lower leg's axis (the knee's prismatic
        joint keeps R3 - R2 on that axis, so this is the signed length while d > 0)."""
        s = self.system
        d = s.body(self.upper).R - s.body(self.leg).R
        return ca.sqrt(ca.dot(d, d))

    def slider_rate(self):
        """``d'`` in the symbols ``q, qd``."""
        s = self.system
        return ca.mtimes(ca.jacobian(self.slider_length(), s.q), s.qd)

    def extension_length(self):
        """``l = |R3 - R1|``, the dissertation's leg extension (eq. 2.21), which follows from d."""
        s = self.system
        d = s.body(self.upper).R - s.body(self.ski).R
        return ca.sqrt(ca.dot(d, d))

    def leg_force(self, magnitude):
        """Generalised force of the leg actuator: ``magnitude`` (> 0 pushes) along the leg
        axis, equal and opposite on the lower leg and the upper body; its power is F d'."""
        return self.system.force_between(self.leg, (0, 0, 0), self.upper, (0, 0, 0), magnitude)

    def consistent_actuated_state(self, v0: float, extension: float, slider_rate: float = 0.0,
                                  s0: float = 0.0, t0: float = 0.0):
        """``q, q'`` of the actuated-leg system (2 DoF): ``s = s0, l = extension`` at
        position level, ``s' = v0, d' = slider_rate`` at velocity level, all 16 constraints."""
        if self.params.drive_extension:
            raise ValueError("consistent_actuated_state needs drive_extension=False")
        num = self.numeric(False, False)
        s = self.system
        pos = ca.vertcat(self.glide_coordinate, self.extension_length())
        vel = ca.vertcat(self.glide_coordinate, self.slider_length())
        f_pos = ca.Function("g_pos", [s.q], [pos, ca.jacobian(pos, s.q)])
        f_vel = ca.Function("g_vel", [s.q], [ca.jacobian(vel, s.q)])

        def g(q):
            val, jac = f_pos(q)
            return np.asarray(val).ravel(), np.asarray(jac)

        q, _ = num.consistent_state(self.initial_guess(), t0, (g, [s0, extension]), [v0, 0.0])
        Cq = np.asarray(num.f_C(q, t0)[1])
        Ct = np.asarray(num.f_Cd(q, np.zeros(num.n), t0)[1]).ravel()
        J = np.vstack([Cq, np.asarray(f_vel(q))])
        qd = np.linalg.solve(J, np.concatenate([-Ct, [v0, slider_rate]]))
        return q, qd



# --------------------------------------------------------------------------------------------
# forward simulation

@dataclass
class StrokeSimulation:
    """A simulated stroke. Arrays are (rows x len(t)); multipliers in constraint order."""
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    lam: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    glide: np.ndarray                 # s
    glide_speed: np.ndarray           # s'
    reactions: dict                   # group -> (3 bodies, 3, len(t)) net constraint force per body
    normal_force: np.ndarray          # snow normal reaction from lam[12]
    forces: dict                      # world-frame friction (ski), drag (body 3), push (body 3)
    power: dict                       # W: each driver, friction, drag, push
    energy: dict                      # J: kinetic, potential
    drift_position: np.ndarray        # C(q, t), per constraint
    drift_velocity: np.ndarray        # Cq q' + Ct
    max_drift: float
    max_velocity_drift: float
    max_projection_correction: float
    constraint_names: list
    coordinate_names: list
    params: SkaterParameters
    n_steps: int
    wall_time: float

    @property
    def final_speed(self) -> float:
        """Speed of the skier's CoM at the end of the stroke (3-D)."""
        return float(np.linalg.norm(self.com_velocity[:, -1]))

    @property
    def distance(self) -> float:
        """CoM travel in X over the stroke."""
        return float(self.com[0, -1] - self.com[0, 0])

    def work(self) -> dict:
        """Time integrals of ``power`` (trapezoidal on the output grid)."""
        return {k: float(np.trapezoid(v, self.t)) for k, v in self.power.items()}

    def summary(self) -> dict:
        return {"max_constraint_drift": self.max_drift,
                "max_velocity_drift": self.max_velocity_drift,
                "final_speed_mps": self.final_speed, "distance_m": self.distance,
                "final_glide_speed_mps": float(self.glide_speed[-1]),
                "duration_s": float(self.t[-1] - self.t[0])}


def _split_options(options: dict):
    names = {f.name for f in fields(SkaterParameters)}
    model = {k: v for k, v in options.items() if k in names}
    solver = {k: v for k, v in options.items() if k not in names}
    allowed = {"rtol", "atol", "projection", "baumgarte", "max_step", "params", "skier"}
    unknown = set(solver) - allowed
    if unknown:
        raise InputError(f"unknown option(s) {sorted(unknown)}", field="simulate")
    return model, solver


def _make_skier(duration, model_opts, solver_opts) -> Skier:
    if solver_opts.get("skier") is not None:
        return solver_opts["skier"]
    base = solver_opts.get("params") or SkaterParameters()
    return Skier(replace(base, duration=duration, **model_opts))


def simulate(v0: float, duration: float = 1.0, push: Callable | None = None, friction: bool = True,
             drag: bool = True, t_eval=None, **options) -> StrokeSimulation:
    """Forward simulation of one stroke of the skier DAE (the default skier).

    ``v0`` is the ski's initial glide speed ``s'(0)``; ``push(t) -> (Fx, Fy, Fz)`` in the ski
    frame on body 3, or None. ``options``: any :class:`SkaterParameters` field (``law``,
    ``track``, ``normal_force``, ``ski_yaw_deg``, ...), or integrator settings ``rtol``,
    ``atol``, ``projection`` (default True: project onto C = 0, C' = 0 after every step),
    ``baumgarte`` ((alpha, beta) or None), ``max_step``; ``params=SkaterParameters(...)``
    as a base, or ``skier=Skier(...)`` to reuse a built model.
    """
    t_start = time.perf_counter()
    model_opts, solver_opts = _split_options(options)
    skier = _make_skier(duration, model_opts, solver_opts)
    duration = skier.params.duration
    t_eval = np.linspace(0.0, duration, 201) if t_eval is None else np.asarray(t_eval, dtype=float)
    if t_eval[0] != 0.0 or np.any(np.diff(t_eval) <= 0) or t_eval[-1] > duration + 1e-12:
        raise InputError("must increase from 0 to at most the duration", field="t_eval")
    num = skier.numeric(friction, drag)
    q0, qd0 = skier.consistent_initial_state(v0)
    push_fun = ((lambda t: np.zeros(3)) if push is None
                else (lambda t: np.asarray(push(t), dtype=float)))
    traj = simulate_dae(num, q0, qd0, t_eval, push_fun, rtol=solver_opts.get("rtol", 1e-10),
                        atol=solver_opts.get("atol", 1e-11),
                        projection=solver_opts.get("projection", True),
                        baumgarte=solver_opts.get("baumgarte"),
                        max_step=solver_opts.get("max_step", np.inf))
    return _postprocess(skier, traj, push_fun, friction, drag, time.perf_counter() - t_start)


def _postprocess(skier: Skier, traj, push_fun, friction, drag, wall) -> StrokeSimulation:
    s, p = skier.system, skier.params
    lam_sym = ca.SX.sym("lam", s.m)
    Qc = -ca.mtimes(s.Cq().T, lam_sym)  # generalised constraint forces
    groups = s.groups()
    react_exprs = []
    for idx in groups.values():
        sel = ca.DM.zeros(s.m)
        sel[idx] = 1
        Qg = -ca.mtimes(s.Cq().T, lam_sym * sel)
        react_exprs.append(ca.vertcat(*[Qg[6 * i:6 * i + 3] for i in range(len(s.bodies))]))
    drivers = [k for k, c in enumerate(s.constraints) if c.rheonomic]
    Cq_qd = ca.mtimes(s.Cq(), s.qd)
    driver_power = [-lam_sym[k] * Cq_qd[k] for k in drivers]
    N_expr = skier.normal_force_from_multipliers(lam_sym)
    use_N = friction and p.normal_force == "constraint"
    f_fric = skier.friction_force(N_expr if use_N else None) if friction else ca.SX.zeros(3)
    f_drag = skier.drag_force() if drag else ca.SX.zeros(3)
    f_push = skier.push_force_world()
    v1, v3 = s.body(skier.ski).Rd, s.body(skier.upper).Rd
    outs = [s.centre_of_mass(), s.centre_of_mass_velocity(), skier.glide_coordinate,
            ca.mtimes(ca.jacobian(skier.glide_coordinate, s.q), s.qd), N_expr, f_fric, f_drag,
            f_push,
            ca.dot(f_fric, v1), ca.dot(f_drag, v3), ca.dot(f_push, v3),
            ca.vertcat(*driver_power) if driver_power else ca.SX.zeros(0),
            0.5 * ca.mtimes([s.qd.T, s.mass_matrix(), s.qd]), s.potential_energy(p.g),
            ca.vertcat(*react_exprs), Qc]
    f = ca.Function("post", [s.q, s.qd, s.t, lam_sym, skier.push], outs)
    nt = len(traj.t)
    cols = [f(traj.q[:, j], traj.qd[:, j], traj.t[j], traj.lam[:, j], push_fun(traj.t[j]))
            for j in range(nt)]

    def stack(i):
        return np.hstack([np.asarray(c[i]) for c in cols])

    ng = len(groups)
    R = stack(14).reshape(ng, len(s.bodies), 3, nt)
    reactions = {g: R[k] for k, g in enumerate(groups)}
    power = {s.constraints[k].name: stack(11)[i] for i, k in enumerate(drivers)}
    power.update(friction=stack(8).ravel(), drag=stack(9).ravel(), push=stack(10).ravel())
    return StrokeSimulation(
        t=traj.t, q=traj.q, qd=traj.qd, qdd=traj.qdd, lam=traj.lam, com=stack(0),
        com_velocity=stack(1), glide=stack(2).ravel(), glide_speed=stack(3).ravel(),
        reactions=reactions, normal_force=stack(4).ravel(),
        forces={"friction": stack(5), "drag": stack(6), "push": stack(7)}, power=power,
        energy={"kinetic": stack(12).ravel(), "potential": stack(13).ravel()},
        drift_position=traj.drift_position, drift_velocity=traj.drift_velocity,
        max_drift=float(np.max(np.abs(traj.drift_position))),
        max_velocity_drift=float(np.max(np.abs(traj.drift_velocity))),
        max_projection_correction=traj.max_projection_correction,
        constraint_names=s.constraint_names, coordinate_names=s.coordinate_labels(), params=p,
        n_steps=traj.n_steps, wall_time=wall)


@dataclass
class MinimalSimulation:
    t: np.ndarray
    glide: np.ndarray
    glide_speed: np.ndarray
    q: np.ndarray
    qd: np.ndarray


def simulate_minimal(v0: float, duration: float = 1.0, push: Callable | None = None,
                     friction: bool = True, drag: bool = True, t_eval=None, rtol=1e-11,
                     atol=1e-12, **options) -> MinimalSimulation:
    """The same stroke with the glide ``s`` as the only coordinate (validation of the DAE).

    ``(J^T M J) s'' = J^T (Qe + Qv - M gamma)`` (see ``MinimalCoordinates``); the other 17
    coordinates come from the constraints at each ``(s, t)``. Needs N = body weight.
    """
    from scipy.integrate import solve_ivp

    model_opts, solver_opts = _split_options(options)
    skier = _make_skier(duration, model_opts, solver_opts)
    if friction and skier.params.normal_force == "constraint":
        raise InputError("the minimal-coordinate form has no multipliers: use N = body weight",
                         field="normal_force")
    duration = skier.params.duration
    t_eval = np.linspace(0.0, duration, 201) if t_eval is None else np.asarray(t_eval, dtype=float)
    minimal = MinimalCoordinates(skier.numeric(friction, drag), skier.glide_coordinate)
    q0, _ = skier.consistent_initial_state(v0)
    guess = {"q": q0}
    push_fun = ((lambda t: np.zeros(3)) if push is None
                else (lambda t: np.asarray(push(t), dtype=float)))

    def rhs(t, y):
        sdd, q, _ = minimal.acceleration(y[0], y[1], t, guess["q"], push_fun(t))
        guess["q"] = q
        return [y[1], float(sdd[0])]

    sol = solve_ivp(rhs, (0.0, duration), [0.0, v0], method="DOP853", t_eval=t_eval, rtol=rtol,
                    atol=atol)
    qs, qds = [], []
    g = q0
    for sv, sdv, tv in zip(sol.y[0], sol.y[1], sol.t):
        q, qd, _, _ = minimal.state(sv, sdv, tv, g)
        g = q
        qs.append(q)
        qds.append(qd)
    return MinimalSimulation(sol.t, sol.y[0], sol.y[1], np.array(qs).T, np.array(qds).T)


# --------------------------------------------------------------------------------------------
# skate-stroke-replay: synthetic force-binding data fitted per stroke, applied as the push

@dataclass
class ReplayConfig:
    """Settings of ``skate-stroke-replay`` ; everything else is the default skier."""
    v0: float = 5.0
    # None: the shipped problems/data/synthetic_force_binding.csv
    force_file: str | None = None
    stroke: int = 0                     # which segmented stroke to replay
    n_harmonics: int = 6
    threshold: float | None = None      # N; None: 10 % of the peak Fz
    duration: float | None = None       # None: the stroke's loaded duration
    apply_push: bool = True
    # None: mean Fy/Fz of the replayed stroke (dissertation eq. 2.24)
    mu: float | None = 0.03
    friction: bool = True
    drag: bool = True
    n_samples: int = 201
    skier: dict = field(default_factory=dict)   # SkaterParameters overrides


@dataclass
class StrokeReplay:
    config: ReplayConfig
    simulation: StrokeSimulation        # with the fitted push (or without, if apply_push is off)
    reference: StrokeSimulation         # the same stroke without push
    data: object                        # ForceBindingData (whole file)
    segment: object                     # the replayed stroke's samples, time from its start
    fits: dict                          # "Fx", "Fy", "Fz" -> FourierSeries
    mu: float

    def summary(self) -> dict:
        sim, ref = self.simulation, self.reference
        return {"max_constraint_drift": sim.max_drift, "max_velocity_drift": sim.max_velocity_drift,
                "final_speed_mps": sim.final_speed, "distance_m": sim.distance,
                "no_push_final_speed_mps": ref.final_speed, "no_push_distance_m": ref.distance,
                "v0_mps": self.config.v0, "duration_s": float(sim.t[-1]), "mu": self.mu,
                "stroke": self.config.stroke, "n_harmonics": self.config.n_harmonics,
                "fit_residual_rms_N": {k: f.residual_rms for k, f in self.fits.items()},
                "force_file": str(self.data.source)}


def default_force_file() -> Path:
    return Path(__file__).resolve().parents[2] / "problems" / "data" / "synthetic_force_binding.csv"


def replay_stroke(config: ReplayConfig | Mapping | None = None) -> StrokeReplay:
    """Run ``skate-stroke-replay``: fit one stroke of force-binding data, simulate with it."""

    if config is None:
        config = ReplayConfig()
    elif isinstance(config, Mapping):
        known = {f.name for f in fields(ReplayConfig)}
        unknown = set(config) - known
        if unknown:
            raise InputError(f"unknown field(s) {sorted(unknown)}", field="skate-stroke-replay")
        config = ReplayConfig(**config)
    if config.force_file:
        path = Path(config.force_file)
        if not path.is_absolute() and not path.exists():
            # problem files name their data relative to the problems/ folder
            path = default_force_file().parents[1] / path
        data = forcedata.read_force_binding(path)  # InputError if missing or malformed
    else:
        path = default_force_file()
        # installed without the problems/ folder: the same synthetic record, regenerated
        data = (forcedata.read_force_binding(path) if path.exists()
                else forcedata.synthetic_force_binding())
    strokes = forcedata.segment_strokes(data, threshold=config.threshold)
    if not 0 <= config.stroke < len(strokes):
        # the problem's field: the loader puts its file and line in front (problems.located)
        raise InputError(f"stroke {config.stroke} requested, {len(strokes)} found in {path} "
                         "(numbered from 0)", field="push.stroke")
    segment = strokes[config.stroke]
    period = float(segment.t[-1] - segment.t[0])
    tau = segment.t - segment.t[0]
    fits = {name: forcedata.fourier_fit(tau, getattr(segment, name), period, config.n_harmonics)
            for name in ("Fx", "Fy", "Fz")}
    mu = forcedata.friction_coefficient(segment, threshold=0.0) if config.mu is None else config.mu
    skier_opts = dict(config.skier)
    skier_opts["mu"] = mu
    duration = config.duration or period
    params = replace(SkaterParameters(), duration=duration, **skier_opts)
    skier = Skier(params)

    def push(t):
        if t > period:
            return np.zeros(3)
        return np.array([float(fits[k](t)) for k in ("Fx", "Fy", "Fz")])

    t_eval = np.linspace(0.0, duration, config.n_samples)
    common = dict(duration=duration, friction=config.friction, drag=config.drag, t_eval=t_eval,
                  skier=skier)
    sim = simulate(config.v0, push=push if config.apply_push else None, **common)
    ref = simulate(config.v0, push=None, **common) if config.apply_push else sim
    return StrokeReplay(config, sim, ref, data, segment, fits, params.mu)
