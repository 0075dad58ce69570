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

from dataclasses import dataclass
from typing import Mapping

import casadi as ca
import numpy as np

from ski_ocp.environment.snow import coulomb_friction
from ski_ocp.errors import InputError
from ski_ocp.mechanics.multibody3d import (
    ConstantLaw,
    CosineLaw,
    FourierLaw,
    LinearLaw,
    NumericSystem,
    RigidBody,
    System,
    rotation_zxy,
)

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
