"""Spatial rigid-body systems in absolute Euler-angle coordinates (CasADi SX).

Each body ``i`` has six coordinates ``q_i = [Rx, Ry, Rz, phi, theta, psi]``: the position ``R``
of its origin, which is its centre of mass, and the ZXY Euler angles of its rotation

    A = Rz(psi) Rx(phi) Ry(theta)        (yaw psi, roll phi, pitch theta),

so that a point with body-frame coordinates ``u`` is at ``R + A u``. Joints and drivers are
constraint equations ``C(q, t) = 0`` collected in the order they are added. The equations of
motion are those of the augmented formulation (docs/MODELLING.md):

    [ M    Cq^T ] [ q'' ]   [ Qe + Qv ]
    [ Cq   0    ] [ lam ] = [ Qd      ],      Qd = -(Cq q')_q q' - 2 Cqt q' - Ctt,

i.e. ``M q'' + Cq^T lam = Qe + Qv``: the generalised constraint (reaction) forces are
``-Cq^T lam``, the power of constraint ``k`` on the system is ``-lam_k Cq_k q' = lam_k Ct_k``
(only rheonomic drivers do work). ``M`` and ``Qv`` come from the kinetic energy
``T = sum_i 1/2 m_i R_i'.R_i' + 1/2 w_i^T I_i w_i`` with the body-frame angular velocity
``w_i = G(phi, theta) [phi', theta', psi']`` of the Euler-angle kinematics, by Lagrange:
``M = d2T/dq'2`` and ``Qv = dT/dq - (d(M q')/dq) q'``.

Time ``t`` is a symbol like the coordinates, so every expression here can be used in a
direct-collocation transcription as well as in a forward simulation. Numeric work (consistent
initial conditions, projection, forward integration) is in :func:`simulate` and
:class:`MinimalCoordinates` and goes through cached ``casadi.Function`` objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import casadi as ca
import numpy as np

COORDINATE_NAMES = ("Rx", "Ry", "Rz", "phi", "theta", "psi")


# --------------------------------------------------------------------------------------------
# rotation kinematics

def _is_symbolic(x) -> bool:
    return isinstance(x, (ca.SX, ca.MX, ca.DM))


def _cos(x):
    return ca.cos(x) if _is_symbolic(x) else np.cos(x)


def _sin(x):
    return ca.sin(x) if _is_symbolic(x) else np.sin(x)


def rot_x(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def rot_y(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def rot_z(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def rotation_zxy(phi, theta, psi):
    """``A = Rz(psi) Rx(phi) Ry(theta)`` (yaw, roll, pitch)."""
    return ca.mtimes([rot_z(psi), rot_x(phi), rot_y(theta)])


def body_angular_velocity(phi, theta, phid, thetad, psid):
    """Body-frame angular velocity of the ZXY sequence from the Euler-angle rates.

    ``w = A^T (psi' e_z) + Ry^T (phi' e_x) + theta' e_y``: each rate turns about its own
    intermediate axis (yaw about the world z, roll about the once-turned x, pitch about the
    body's y). Singular at ``phi = +-90 deg``.
    """
    ez_body = ca.mtimes((ca.mtimes(rot_x(phi), rot_y(theta))).T, ca.DM([0, 0, 1]))
    ex_body = ca.mtimes(rot_y(theta).T, ca.DM([1, 0, 0]))
    return psid * ez_body + phid * ex_body + thetad * ca.DM([0, 1, 0])


# --------------------------------------------------------------------------------------------
# driver laws: callables of (symbolic or numeric) time

@dataclass(frozen=True)
class LinearLaw:
    """``start + (end - start) t / duration`` (the dissertation's laws, eqs. 2.13-2.20)."""
    start: float
    end: float
    duration: float

    def __call__(self, t):
        return self.start + (self.end - self.start) * t / self.duration


@dataclass(frozen=True)
class CosineLaw:
    """``start + (end - start) (1 - cos(pi t / duration)) / 2``: zero rate at 0 and duration."""
    start: float
    end: float
    duration: float

    def __call__(self, t):
        return self.start + (self.end - self.start) * 0.5 * (1 - _cos(np.pi * t / self.duration))


@dataclass(frozen=True)
class FourierLaw:
    """``a0 + sum_k a_k cos(2 pi k t / period) + b_k sin(2 pi k t / period)``."""
    a0: float
    a: tuple[float, ...]
    b: tuple[float, ...]
    period: float

    def __call__(self, t):
        value = self.a0
        w = 2 * np.pi / self.period
        for k, (ak, bk) in enumerate(zip(self.a, self.b), start=1):
            value = value + ak * _cos(k * w * t) + bk * _sin(k * w * t)
        return value

    @classmethod
    def half_cosine(cls, start: float, end: float, duration: float) -> "FourierLaw":
        """The cosine law written as a one-harmonic series of period ``2 duration``."""
        return cls((start + end) / 2, (-(end - start) / 2,), (0.0,), 2 * duration)


@dataclass(frozen=True)
class ConstantLaw:
    value: float

    def __call__(self, t):
        return self.value + 0 * t


# --------------------------------------------------------------------------------------------
# bodies and systems

@dataclass
class RigidBody:
    """A rigid body with its origin at its centre of mass.

    ``inertia`` is the centroidal inertia tensor in the body frame (3x3, or its diagonal).
    """
    name: str
    mass: float
    inertia: Sequence

    def __post_init__(self):
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape == (3,):
            inertia = np.diag(inertia)
        if inertia.shape != (3, 3):
            raise ValueError(f"body {self.name}: inertia must be 3x3 or a diagonal of 3")
        self.inertia = inertia

    @staticmethod
    def slender_rod_inertia(mass: float, length: float, axis: str) -> np.ndarray:
        """Centroidal inertia of a thin rod of ``length`` along the local ``axis``."""
        transverse = mass * length ** 2 / 12.0
        diag = [transverse] * 3
        diag["xyz".index(axis)] = 0.0
        return np.diag(diag)


@dataclass
class Constraint:
    name: str
    group: str
    expr: ca.SX          # scalar expression in System.q and System.t
    rheonomic: bool


@dataclass
class BodyState:
    """Symbolic position, rotation and velocity of one body inside a System."""
    index: int
    R: ca.SX
    angles: ca.SX
    A: ca.SX
    Rd: ca.SX
    omega_body: ca.SX


class System:
    """Bodies plus constraints; all expressions in the symbols ``q``, ``qd``, ``t``.

    Coordinates are ordered body by body, ``[R1x, R1y, R1z, phi1, theta1, psi1, R2x, ...]``.
    """

    def __init__(self, bodies: Sequence[RigidBody]):
        self.bodies = list(bodies)
        self.n = 6 * len(self.bodies)
        self.q = ca.SX.sym("q", self.n)
        self.qd = ca.SX.sym("qd", self.n)
        self.t = ca.SX.sym("t")
        self.constraints: list[Constraint] = []
        self._states = {}
        for i, body in enumerate(self.bodies):
            qi = self.q[6 * i:6 * i + 6]
            qdi = self.qd[6 * i:6 * i + 6]
            phi, theta, psi = qi[3], qi[4], qi[5]
            self._states[body.name] = BodyState(
                index=i, R=qi[0:3], angles=qi[3:6], A=rotation_zxy(phi, theta, psi), Rd=qdi[0:3],
                omega_body=body_angular_velocity(phi, theta, qdi[3], qdi[4], qdi[5]))
        self._cache: dict = {}

    # -- bookkeeping ----------------------------------------------------------------------
    def body(self, name_or_body) -> BodyState:
        name = name_or_body.name if isinstance(name_or_body, RigidBody) else name_or_body
        return self._states[name]

    def coordinate_index(self, body, coord: str) -> int:
        return 6 * self.body(body).index + COORDINATE_NAMES.index(coord)

    def coordinate_labels(self) -> list[str]:
        return [f"{c}{i + 1}" for i in range(len(self.bodies)) for c in COORDINATE_NAMES]

    @property
    def m(self) -> int:
        return len(self.constraints)

    @property
    def constraint_names(self) -> list[str]:
        return [c.name for c in self.constraints]

    def groups(self) -> dict[str, list[int]]:
        """Constraint indices per joint/driver group, in order of appearance."""
        out: dict[str, list[int]] = {}
        for k, c in enumerate(self.constraints):
            out.setdefault(c.group, []).append(k)
        return out

    # -- kinematics -----------------------------------------------------------------------
    def point_position(self, body, local_point) -> ca.SX:
        s = self.body(body)
        return s.R + ca.mtimes(s.A, ca.DM(local_point))

    def total_mass(self) -> float:
        return float(sum(b.mass for b in self.bodies))

    def centre_of_mass(self) -> ca.SX:
        return sum(b.mass * self.body(b).R for b in self.bodies) / self.total_mass()

    def centre_of_mass_velocity(self) -> ca.SX:
        return sum(b.mass * self.body(b).Rd for b in self.bodies) / self.total_mass()

    # -- constraints ----------------------------------------------------------------------
    def _invalidate(self):
        self._cache.clear()

    def constraint(self, expr, name: str, group: str | None = None) -> None:
        """Any scalar constraint ``expr(q, t) = 0`` (e.g. an inclined track)."""
        expr = ca.SX(expr)
        if expr.shape != (1, 1):
            raise ValueError(f"constraint {name}: expression must be scalar, got {expr.shape}")
        rheonomic = ca.depends_on(expr, self.t)
        self.constraints.append(Constraint(name, group or name, expr, bool(rheonomic)))
        self._invalidate()

    def fix_coordinate(self, body, coord: str, value: float, name: str | None = None,
                       group: str | None = None) -> None:
        self.constraint(self.q[self.coordinate_index(body, coord)] - value,
                        name or f"{self.body(body).index + 1}.{coord}", group)

    def planar_contact(self, body, edge_angle: float, pitch: float, yaw: float,
                       line_through=(0.0, 0.0), group: str = "planar_contact") -> None:
        """Ski-type contact: fixed roll, pitch, yaw, and no sideways slip (dissertation eqs.
        2.3-2.6).

        The body's origin stays on the horizontal line through ``line_through`` with heading
        ``yaw``: ``(Rx - x0) sin(psi) - (Ry - y0) cos(psi) = 0``.
        """
        s = self.body(body)
        self.fix_coordinate(body, "phi", edge_angle, f"{group}.roll", group)
        self.fix_coordinate(body, "theta", pitch, f"{group}.pitch", group)
        self.fix_coordinate(body, "psi", yaw, f"{group}.yaw", group)
        x0, y0 = line_through
        psi = s.angles[2]
        self.constraint((s.R[0] - x0) * ca.sin(psi) - (s.R[1] - y0) * ca.cos(psi),
                        f"{group}.no_lateral_slip", group)

    def spherical(self, b1, r1P, b2, r2P, group: str = "spherical") -> None:
        """Point ``r1P`` of body 1 coincides with point ``r2P`` of body 2 (dissertation eq. 2.7)."""
        gap = self.point_position(b1, r1P) - self.point_position(b2, r2P)
        for k, axis in enumerate("xyz"):
            self.constraint(gap[k], f"{group}.{axis}", group)

    def prismatic(self, b1, b2, axis_local_b1=(0, 0, 1), point1=(0, 0, 0), point2=(0, 0, 0),
                  group: str = "prismatic") -> None:
        """Slider along ``axis_local_b1`` of body 1; body frames taken as aligned at rest.

        Following the dissertation (eqs. 2.8-2.12): with ``h1, h2`` the two body-1 directions normal
        to the axis ``h`` and ``g, g1`` body 2's copies of ``h`` and ``h1``, the constraints
        are ``h1.g = h2.g = h2.g1 = 0`` (no relative rotation) and ``h1.d = h2.d = 0``
        (no translation across the axis) with ``d`` from point 1 to point 2.
        """
        axis = np.asarray(axis_local_b1, dtype=float)
        axis = axis / np.linalg.norm(axis)
        trial = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
        n1 = np.cross(axis, np.cross(trial, axis))
        n1 /= np.linalg.norm(n1)
        n2 = np.cross(axis, n1)
        A1, A2 = self.body(b1).A, self.body(b2).A
        h1, h2 = ca.mtimes(A1, ca.DM(n1)), ca.mtimes(A1, ca.DM(n2))
        g, g1 = ca.mtimes(A2, ca.DM(axis)), ca.mtimes(A2, ca.DM(n1))
        d = self.point_position(b2, point2) - self.point_position(b1, point1)
        self.constraint(ca.dot(h1, g), f"{group}.rot1", group)
        self.constraint(ca.dot(h2, g), f"{group}.rot2", group)
        self.constraint(ca.dot(h2, g1), f"{group}.rot3", group)
        self.constraint(ca.dot(h1, d), f"{group}.trans1", group)
        self.constraint(ca.dot(h2, d), f"{group}.trans2", group)

    def drive_coordinate(self, body, coord: str, law: Callable, name: str | None = None,
                         group: str | None = None) -> None:
        """Rheonomic driver ``q_coord = law(t)``."""
        name = name or f"drive.{coord}{self.body(body).index + 1}"
        self.constraint(self.q[self.coordinate_index(body, coord)] - law(self.t), name, group)

    def drive_distance(self, b1, point1, b2, point2, law: Callable, name: str = "distance",
                       group: str | None = None) -> None:
        """Rheonomic driver ``|r2 - r1| = law(t)`` between two body points (dissertation
        eq. 2.21)."""
        d = self.point_position(b2, point2) - self.point_position(b1, point1)
        self.constraint(ca.sqrt(ca.dot(d, d)) - law(self.t), name, group)

    def drive_height_on_incline(self, body, slope: float, heading: float, height0: float = 0.0,
                                through=(0.0, 0.0), name: str = "incline_height",
                                group: str | None = None) -> None:
        """Body origin on a plane rising at angle ``slope`` along the horizontal ``heading``.

        ``Rz = height0 + tan(slope) ((Rx - x0) cos(heading) + (Ry - y0) sin(heading))``;
        ``slope`` and ``heading`` [rad] may be numbers or casadi symbols (a yaw or a slope
        that an optimisation chooses or a sweep varies).
        """
        s = self.body(body)
        x0, y0 = through
        along = (s.R[0] - x0) * _cos(heading) + (s.R[1] - y0) * _sin(heading)
        rise = ca.tan(slope) if _is_symbolic(slope) else np.tan(slope)
        self.constraint(s.R[2] - height0 - rise * along, name, group)

    # -- dynamics (symbolic) --------------------------------------------------------------
    def kinetic_energy(self) -> ca.SX:
        T = 0
        for b in self.bodies:
            s = self.body(b)
            w = s.omega_body
            T = T + 0.5 * b.mass * ca.dot(s.Rd, s.Rd) + 0.5 * ca.mtimes([w.T, ca.DM(b.inertia), w])
        return T

    def potential_energy(self, g: float = 9.81) -> ca.SX:
        return sum(b.mass * g * self.body(b).R[2] for b in self.bodies)

    def mass_matrix(self) -> ca.SX:
        if "M" not in self._cache:
            T = self.kinetic_energy()
            self._cache["M"] = ca.simplify(ca.hessian(T, self.qd)[0])
        return self._cache["M"]

    def quadratic_velocity_vector(self) -> ca.SX:
        """``Qv = dT/dq - (d(M q')/dq) q'`` (moved to the right-hand side of M q'' = ...)."""
        if "Qv" not in self._cache:
            T = self.kinetic_energy()
            p = ca.mtimes(self.mass_matrix(), self.qd)
            self._cache["Qv"] = ca.gradient(T, self.q) - ca.mtimes(ca.jacobian(p, self.q), self.qd)
        return self._cache["Qv"]

    def C(self) -> ca.SX:
        return ca.vertcat(*[c.expr for c in self.constraints])

    def Cq(self) -> ca.SX:
        return ca.jacobian(self.C(), self.q)

    def Ct(self) -> ca.SX:
        return ca.jacobian(self.C(), self.t)

    def Qd(self) -> ca.SX:
        """``Qd = -(Cq q')_q q' - 2 Cqt q' - Ctt``, so that ``Cq q'' = Qd`` on ``C'' = 0``."""
        if "Qd" not in self._cache:
            Cq_qd = ca.mtimes(self.Cq(), self.qd)
            Ct = self.Ct()
            self._cache["Qd"] = (-ca.mtimes(ca.jacobian(Cq_qd, self.q), self.qd)
                                 - 2 * ca.jacobian(Cq_qd, self.t) - ca.jacobian(Ct, self.t))
        return self._cache["Qd"]

    def velocity_constraint(self) -> ca.SX:
        """``C' = Cq q' + Ct``."""
        return ca.mtimes(self.Cq(), self.qd) + self.Ct()

    def point_force(self, body, force, local_point=(0.0, 0.0, 0.0)) -> ca.SX:
        """Generalised force of a world-frame ``force`` at a body point: ``(dr_P/dq)^T F``."""
        r = self.point_position(body, local_point)
        return ca.mtimes(ca.jacobian(r, self.q).T, ca.vertcat(force))

    def force_between(self, b1, point1, b2, point2, magnitude) -> ca.SX:
        """Equal and opposite forces pushing the two points apart by ``magnitude`` (> 0)."""
        d = self.point_position(b2, point2) - self.point_position(b1, point1)
        e = d / ca.sqrt(ca.dot(d, d))
        return (self.point_force(b2, magnitude * e, point2)
                + self.point_force(b1, -magnitude * e, point1))

    def augmented_residual(self, qdd, lam, Qe) -> ca.SX:
        """Residual of dissertation eq. 2.1, for collocation:
        ``[M q'' + Cq^T lam - Qe - Qv; Cq q'' - Qd]``."""
        M, Cq = self.mass_matrix(), self.Cq()
        return ca.vertcat(ca.mtimes(M, qdd) + ca.mtimes(Cq.T, lam) - Qe
                          - self.quadratic_velocity_vector(),
                          ca.mtimes(Cq, qdd) - self.Qd())

    def function(self, name: str, outputs: dict, extra_inputs: dict | None = None) -> ca.Function:
        """A ``casadi.Function`` of ``(q, qd, t, *extra)`` with named outputs."""
        extra_inputs = extra_inputs or {}
        names = ["q", "qd", "t", *extra_inputs]
        syms = [self.q, self.qd, self.t, *extra_inputs.values()]
        return ca.Function(name, syms, list(outputs.values()), names, list(outputs))


# --------------------------------------------------------------------------------------------
# numeric solution

class NumericSystem:
    """Cached numeric evaluation of a System with a generalised-force model.

    ``Qe`` is an SX expression in ``q, qd, t`` and the symbols ``params`` (e.g. a push force,
    supplied at each evaluation). ``Qe_per_lam`` optionally couples the force to the
    multipliers, ``Qe_total = Qe + Qe_per_lam @ lam`` (friction proportional to a computed
    normal force), which keeps the augmented system linear in ``[q'', lam]``.
    """

    def __init__(self, system: System, Qe, params: ca.SX | None = None, Qe_per_lam=None):
        self.system = system
        self.params = params if params is not None else ca.SX.sym("p", 0)
        s = system
        Qe_per_lam = Qe_per_lam if Qe_per_lam is not None else ca.SX.zeros(s.n, s.m)
        ins = [s.q, s.qd, s.t, self.params]
        self.f_terms = ca.Function("terms", ins, [s.mass_matrix(), s.Cq(),
                                                  Qe + s.quadratic_velocity_vector(),
                                                  s.Qd(), Qe_per_lam])
        # the same five terms as one dense column (one conversion to numpy per evaluation:
        # the integrators call accelerations thousands of times)
        terms = self.f_terms(*ins)
        self._f_stacked = ca.Function("terms_stacked", ins, [ca.vertcat(
            *[ca.vec(ca.densify(x)) for x in terms])])
        self._term_shapes = [x.shape for x in terms]
        self.f_C = ca.Function("C", [s.q, s.t], [s.C(), s.Cq()])
        self.f_Cd = ca.Function("Cd", [s.q, s.qd, s.t], [s.velocity_constraint(), s.Ct()])
        self.n, self.m = s.n, s.m
        # index k of a unilateral coupling: if the solve gives lam_k > 0 (a pulling normal
        # force), the lam-coupled force is dropped and the system solved again (lift-off)
        self.unilateral: int | None = None

    def accelerations(self, q, qd, t, p=(), baumgarte: tuple[float, float] | None = None,
                      lam_coupling=True):
        """Solve dissertation eq. 2.1 for ``(q'', lam)``; Baumgarte adds ``-2 a C' - b^2 C`` to
        Qd."""
        M, Cq, F, Qd, B = self._terms(q, qd, t, p)
        if baumgarte is not None:
            alpha, beta = baumgarte
            C = np.asarray(self.f_C(q, t)[0]).ravel()
            Cd = np.asarray(self.f_Cd(q, qd, t)[0]).ravel()
            Qd = Qd - (2 * alpha * Cd + beta ** 2 * C)[:, None]
        n, m = self.n, self.m
        K = np.zeros((n + m, n + m))
        K[:n, :n] = M
        K[:n, n:] = Cq.T - (B if lam_coupling else 0.0)
        K[n:, :n] = Cq
        rhs = np.concatenate([F.ravel(), Qd.ravel()])
        x = np.linalg.solve(K, rhs)
        if lam_coupling and self.unilateral is not None and x[n + self.unilateral] > 0:
            K[:n, n:] = Cq.T
            x = np.linalg.solve(K, rhs)
        return x[:n], x[n:]

    def _terms(self, q, qd, t, p):
        """M, Cq, F (= Qe + Qv), Qd and Qe_per_lam at one state, as numpy arrays."""
        flat = self._f_stacked(q, qd, t, np.asarray(p, dtype=float)).full().ravel()
        out, k = [], 0
        for rows, cols in self._term_shapes:
            out.append(flat[k:k + rows * cols].reshape((rows, cols), order="F"))
            k += rows * cols
        return out

    def project(self, q, qd, t, tol=1e-13, max_iter=20):
        """Minimum-norm projection onto ``C = 0`` (Newton) and then onto ``C' = 0``."""
        q = np.array(q, dtype=float)
        if self.m == 0:
            return q, np.asarray(qd, dtype=float)
        for _ in range(max_iter):
            C, Cq = (np.asarray(x) for x in self.f_C(q, t))
            C = C.ravel()
            if np.max(np.abs(C)) < tol:
                break
            q = q - Cq.T @ np.linalg.solve(Cq @ Cq.T, C)
        C, Cq = (np.asarray(x) for x in self.f_C(q, t))
        Cd = np.asarray(self.f_Cd(q, qd, t)[0]).ravel()
        qd = np.asarray(qd, dtype=float) - Cq.T @ np.linalg.solve(Cq @ Cq.T, Cd)
        return q, qd

    def consistent_state(self, q_guess, t, extra_position=None, extra_velocity=None,
                         tol=1e-13, max_iter=50):
        """Solve ``[C(q,t); g(q) - g0] = 0`` and ``[Cq; g_q] q' = [-Ct; g0']`` (square systems).

        ``extra_position = (g_fun, g0)`` and ``extra_velocity = g0'`` fix the free coordinates:
        ``g_fun(q) -> (g, g_q)`` numerically, with as many rows as degrees of freedom.
        """
        g_fun, g0 = extra_position
        q = np.array(q_guess, dtype=float)
        for it in range(max_iter):
            C, Cq = (np.asarray(x) for x in self.f_C(q, t))
            g, gq = g_fun(q)
            r = np.concatenate([C.ravel(), np.atleast_1d(g) - np.atleast_1d(g0)])
            if np.max(np.abs(r)) < tol:
                break
            J = np.vstack([Cq, np.atleast_2d(gq)])
            q = q - np.linalg.solve(J, r)
        else:
            raise RuntimeError("consistent initial positions: Newton did not converge "
                               f"(|r| = {np.max(np.abs(r)):.2e})")
        C, Cq = (np.asarray(x) for x in self.f_C(q, t))
        _, gq = g_fun(q)
        Ct = np.asarray(self.f_Cd(q, np.zeros(self.n), t)[1]).ravel()
        J = np.vstack([Cq, np.atleast_2d(gq)])
        qd = np.linalg.solve(J, np.concatenate([-Ct, np.atleast_1d(extra_velocity)]))
        return q, qd

    def drift(self, q, qd, t):
        C = np.asarray(self.f_C(q, t)[0]).ravel()
        Cd = np.asarray(self.f_Cd(q, qd, t)[0]).ravel()
        return C, Cd


@dataclass
class Trajectory:
    """Raw DAE trajectory: states, multipliers, drift, and the projection corrections."""
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    lam: np.ndarray
    drift_position: np.ndarray
    drift_velocity: np.ndarray
    max_projection_correction: float
    n_steps: int
    status: str = "success"
    messages: list = field(default_factory=list)


def simulate(num: NumericSystem, q0, qd0, t_eval, push: Callable | None = None,
             rtol=1e-10, atol=1e-11, projection=True, baumgarte=None, max_step=np.inf,
             lam_coupling=True) -> Trajectory:
    """Integrate the index-1 form of dissertation eq. 2.1 with DOP853.

    Drift control: with ``projection`` the state is projected back onto ``C = 0, C' = 0``
    after every accepted step (and the output samples, interpolated within a step, are
    projected too); ``baumgarte=(alpha, beta)`` adds Baumgarte stabilisation, usable alone
    or with projection. ``push(t)`` returns the parameter vector ``p`` of the force model.
    """
    n = num.n
    t_eval = np.asarray(t_eval, dtype=float)
    p_of_t = (lambda t: ()) if push is None else push

    def rhs(t, y):
        qdd, _ = num.accelerations(y[:n], y[n:], t, p_of_t(t), baumgarte, lam_coupling)
        return np.concatenate([y[n:], qdd])

    def record(t, y):
        q, qd = y[:n], y[n:]
        if projection:
            q, qd = num.project(q, qd, t)
        return q, qd

    out_q, out_qd = [], []
    max_corr = 0.0
    y = np.concatenate([q0, qd0])
    k = 0
    if np.isclose(t_eval[0], 0.0) or t_eval[0] <= 0.0:
        out_q.append(np.array(q0))
        out_qd.append(np.array(qd0))
        k = 1
    from scipy.integrate import DOP853
    solver = DOP853(rhs, 0.0, y, float(t_eval[-1]), rtol=rtol, atol=atol, max_step=max_step)
    n_steps = 0
    while k < len(t_eval):
        msg = solver.step()
        n_steps += 1
        if solver.status == "failed":
            raise RuntimeError(f"DAE integration failed at t = {solver.t:.4f}: {msg}")
        dense = solver.dense_output()
        while k < len(t_eval) and t_eval[k] <= solver.t + 1e-14:
            yk = dense(t_eval[k]) if t_eval[k] < solver.t else solver.y
            q, qd = record(t_eval[k], yk)
            out_q.append(q)
            out_qd.append(qd)
            k += 1
        if projection and solver.status == "running":
            q, qd = num.project(solver.y[:n], solver.y[n:], solver.t)
            ynew = np.concatenate([q, qd])
            max_corr = max(max_corr, float(np.max(np.abs(ynew - solver.y))))
            solver.y = ynew
            solver.f = rhs(solver.t, ynew)
        if solver.status == "finished":
            break
    Q, QD = np.array(out_q).T, np.array(out_qd).T
    qdd = np.zeros_like(Q)
    lam = np.zeros((num.m, Q.shape[1]))
    dpos = np.zeros((num.m, Q.shape[1]))
    dvel = np.zeros((num.m, Q.shape[1]))
    for j, tj in enumerate(t_eval):
        qdd[:, j], lam[:, j] = num.accelerations(Q[:, j], QD[:, j], tj, p_of_t(tj), None,
                                                 lam_coupling)
        dpos[:, j], dvel[:, j] = num.drift(Q[:, j], QD[:, j], tj)
    return Trajectory(t_eval, Q, QD, qdd, lam, dpos, dvel, max_corr, n_steps)


class MinimalCoordinates:
    """The same system in its free coordinates ``s = g(q)`` (one per degree of freedom).

    Given ``(s, t)`` the constraints plus ``g(q) = s`` fix ``q`` (Newton); with
    ``Phi = [C; g - s]`` and ``J = Phi_q^{-1} [0; I]`` the velocities are
    ``q' = Phi_q^{-1} [-Ct; s']`` and ``q'' = J s'' + gamma``. Projecting Lagrange's
    equations on ``J`` (``J^T Cq^T = 0`` removes the multipliers) gives the ODE
    ``(J^T M J) s'' = J^T (Qe + Qv - M gamma)``: an independent route to the same motion,
    with ``J^T M J`` the effective mass.
    """

    def __init__(self, num: NumericSystem, free_coordinates: ca.SX):
        s = num.system
        self.num = num
        g = ca.vertcat(free_coordinates)
        self.k = g.shape[0]
        gq = ca.jacobian(g, s.q)
        Phi_q = ca.vertcat(s.Cq(), gq)
        gamma_rhs = ca.vertcat(s.Qd(), -ca.mtimes(ca.jacobian(ca.mtimes(gq, s.qd), s.q), s.qd))
        self.f_g = ca.Function("g", [s.q], [g, gq])
        self.f_Phi = ca.Function("Phi", [s.q, s.qd, s.t], [Phi_q, gamma_rhs, s.Ct()])

    def positions(self, s_val, t, q_guess):
        q = np.array(q_guess, dtype=float)
        for _ in range(50):
            C, Cq = (np.asarray(x) for x in self.num.f_C(q, t))
            g, gq = (np.asarray(x) for x in self.f_g(q))
            r = np.concatenate([C.ravel(), g.ravel() - np.atleast_1d(s_val)])
            if np.max(np.abs(r)) < 1e-14:
                break
            q = q - np.linalg.solve(np.vstack([Cq, gq]), r)
        return q

    def state(self, s_val, sd, t, q_guess):
        """``q, q', J, gamma`` at ``(s, s', t)``."""
        n = self.num.n
        q = self.positions(s_val, t, q_guess)
        Phi_q, _, Ct = (np.asarray(x) for x in self.f_Phi(q, np.zeros(n), t))
        qd = np.linalg.solve(Phi_q, np.concatenate([-Ct.ravel(), np.atleast_1d(sd)]))
        _, gamma_rhs, _ = (np.asarray(x) for x in self.f_Phi(q, qd, t))
        gamma = np.linalg.solve(Phi_q, gamma_rhs.ravel())
        E = np.zeros((n, self.k))
        E[n - self.k:, :] = np.eye(self.k)
        J = np.linalg.solve(Phi_q, E)
        return q, qd, J, gamma

    def effective_mass(self, s_val, sd, t, q_guess):
        q, qd, J, _ = self.state(s_val, sd, t, q_guess)
        M = np.asarray(self.num.f_terms(q, qd, t, np.zeros(self.num.params.shape[0]))[0])
        return J.T @ M @ J

    def acceleration(self, s_val, sd, t, q_guess, p=()):
        q, qd, J, gamma = self.state(s_val, sd, t, q_guess)
        M, _, F, _, _ = (np.asarray(x)
                         for x in self.num.f_terms(q, qd, t, np.asarray(p, dtype=float)))
        sdd = np.linalg.solve(J.T @ M @ J, J.T @ (F.ravel() - M @ gamma))
        return sdd, q, qd
