"""The landing: the skis' plastic impact on the profile and the snow carrying the jumper
(docs/MODELLING.md, "Landing").

The jumper (four or five links, ``q = [x, y, th1, ...]`` with ``(x, y)`` the ski tail P0)
lands when its skis lie on the profile ``y = h(x)``: two holonomic constraints,

    C1 = y_a - h(x_a) = 0                 (the ankle P1 on the profile)
    C2 = th1 - atan h'(x_a) = 0           (the skis parallel to the local slope)

with the ankle ``(x_a, y_a) = (x + l1 cos th1, y + l1 sin th1)``. On a curved profile the
straight ski then touches at the binding only (a tangent), as at the flight's touchdown. Their
Jacobian ``J = dC/dq`` (2 x nq) carries both the impact and the snow's reaction:

- **Impact** (plastic): ``M (q'+ - q'-) = J^T Lambda``, ``J q'+ = 0``, one linear KKT system
  ``[M, -J^T; J, 0] [q'+; Lambda] = [M q'-; 0]``. The skis' velocity normal to the slope at
  the ankle and their rotation relative to the slope drop to zero; the rest follows. The
  kinetic energy lost is ``(1/2) (q'+ - q'-)^T M (q'+ - q'-) >= 0`` (``q'+^T J^T Lambda = 0``).
- **Reaction** while the skis slide on the profile: ``M q'' + bias = Q + J^T lam`` with
  ``J q'' + J' q' = 0``. The snow's generalised force ``J^T lam`` is read as a force on the skis
  (its components along the slope's normal n and tangent t at the ankle: the normal force N and
  a tangential part that is zero on a straight slope) and its moment about the ski tail; the
  centre of pressure ``c`` (along the ski from the tail, as on the take-off table) is that
  moment over N, since the tail lies on the ski's line.

Friction ``mu N`` acts along the slope against the ankle's sliding, on the ski's line (no moment
about the tail); the air forces, if asked for, are the flight's (the aerodynamic surrogate at
the landing posture). The constraint forces do no work (the profile does not move), so on a
landing phase joint work + friction work + air work = the change of T + V.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ski_ocp.jumper.activation import activation_names, fit_activations
from ski_ocp.jumper.model import Jumper
from ski_ocp.jumper.squat import ACTIVATION_RATE, ACTIVATION_RATE_WEIGHT, ACTIVATION_WEIGHT
from ski_ocp.jumper.strength import DIRECTIONS, Strength, joints_of
from ski_ocp.ocp import OCP

#: Speed below which friction's direction is smoothed [m/s] (as on the take-off table).
FRICTION_SMOOTHING = 0.05


@dataclass(frozen=True)
class Impact:
    """The plastic impact at touchdown (SI units).

    Attributes
    ----------
    qd_plus : ndarray
        Generalised velocities just after the impact.
    multipliers : ndarray
        ``Lambda`` of the KKT system (the impulses conjugate to C1 [N s] and C2 [N m s]).
    normal_impulse : float
        The snow's impulse on the skis along the slope's outward normal at the ankle [N s].
    tangential_impulse : float
        Its component along the slope (zero on a straight slope) [N s].
    moment_impulse : float
        The snow's angular impulse on the skis about the ankle [N m s] (counter-clockwise
        positive; negative when the ski tips are pressed down first).
    energy_lost : float
        Kinetic energy lost in the impact ``T(q'-) - T(q'+)`` [J].
    normal_speed : float
        The ankle's speed into the slope before the impact [m/s] (positive towards the snow).
    cm_normal_speed : float
        The CM's speed into the slope (at the ankle's slope) before the impact [m/s].
    """

    qd_plus: np.ndarray
    multipliers: np.ndarray
    normal_impulse: float
    tangential_impulse: float
    moment_impulse: float
    energy_lost: float
    normal_speed: float
    cm_normal_speed: float

    def equivalent_fall_height(self, g: float = 9.81) -> float:
        """``EFH = v_perp^2 / 2 g`` [m] of the CM's speed into the slope (the point-mass
        measure of skijumpdesign, Moore & Hubbard)."""
        v = max(self.cm_normal_speed, 0.0)
        return v * v / (2.0 * g)


@dataclass(frozen=True)
class Reaction:
    """The snow's reaction on the skis during a landing phase, at one state (SI units).

    ``normal_force`` N [N] along the slope's outward normal at the ankle, ``tangential_force``
    [N] the constraint's force along the slope (zero on a straight slope; friction is not part
    of it), ``friction`` [N] the friction force along the slope's tangent (negative: against a
    forward slide), ``tail_moment`` N c [N m] the moment of the snow's load about the ski tail,
    ``centre_of_pressure`` c [m] along the ski from the tail (NaN where N is not positive),
    ``qdd`` the generalised accelerations, ``torques`` the joint torques, ``multipliers`` lam.
    """

    normal_force: float
    tangential_force: float
    friction: float
    tail_moment: float
    centre_of_pressure: float
    qdd: np.ndarray
    torques: np.ndarray
    multipliers: np.ndarray


def _as_column(value, n):
    return np.asarray(value, dtype=float).reshape(n)


class SnowContact:
    """The jumper's skis on a profile: the contact's constraints, the impact map and the
    snow's reaction (module docstring).

    Parameters
    ----------
    jumper : Jumper
        Four- or five-link jumper.
    hill : object
        A profile with ``height(x)`` and ``slope(x)`` accepting CasADi symbols (a ``Hill``,
        e.g. ``ski_ocp.jumper.hills.load_hill("innsbruck-hs130")``).
    mu : float
        Ski-snow friction coefficient for the reaction (the impact has no friction).
    air : bool
        Include the flight's air forces in the reaction (they need the jumper to move
        relative to the air).
    """

    def __init__(self, jumper: Jumper, hill, mu: float = 0.0, air: bool = False):
        self.jumper = jumper
        self.hill = hill
        self.mu = float(mu)
        self.air = bool(air)
        ch = jumper.chain
        nq, nt = ch.nq, ch.n - 1
        q, qd = ca.SX.sym("q", nq), ca.SX.sym("qd", nq)
        qdd = ca.SX.sym("qdd", nq)
        torques = ca.SX.sym("torques", nt)
        C = self.constraints(q)
        J = ca.jacobian(C, q)
        self._frame = ca.Function("frame", [q], [self._frame_expr(q)])
        self.constraint_function = ca.Function("contact_constraints", [q], [C], ["q"], ["C"])
        self.jacobian_function = ca.Function("contact_jacobian", [q], [J], ["q"], ["J"])

        # impact: [M, -J^T; J, 0] [qd+; Lambda] = [M qd-; 0]
        M = ch.mass_matrix(q)
        kkt = ca.blockcat([[M, -J.T], [J, ca.SX.zeros(2, 2)]])
        sol = ca.solve(kkt, ca.vertcat(ca.mtimes(M, qd), ca.SX.zeros(2)))
        qd_plus, Lam = sol[:nq], sol[nq:]
        dqd = qd_plus - qd
        lost = 0.5 * ca.mtimes([dqd.T, M, dqd])
        impulse = self._load_components(q, ca.mtimes(J.T, Lam))
        self.impact_function = ca.Function(
            "landing_impact", [q, qd], [qd_plus, Lam, impulse, lost],
            ["q", "qd_minus"], ["qd_plus", "Lambda", "impulse", "energy_lost"])

        # reaction: M qdd + bias = Q + J^T lam + friction(lam), J qdd + J' qd = 0
        b = ch.bias(q, qd)
        if self.air:
            aero = jumper.aero_state(q, qd)
            F, MB = ca.vertcat(aero["Fx"], aero["Fy"]), aero["MB"]
        else:
            F, MB = ca.SX.zeros(2), ca.SX(0)
        Q_air = ch.generalized_forces(q, F, MB, ca.SX.zeros(nt))
        B = ca.DM(ch.torque_map)
        n_vec, t_vec = self._frame_expr(q)[:, 0], self._frame_expr(q)[:, 1]
        # the friction's generalised force is linear in lam: -mu d N(lam) [t, 0, ...]
        v_slide = ca.dot(t_vec, self._ankle_velocity(q, qd))
        direction = v_slide / ca.sqrt(v_slide ** 2 + FRICTION_SMOOTHING ** 2)
        N_row = ca.mtimes(n_vec.T, J[:, :2].T)                     # N = N_row lam
        fric_dir = ca.vertcat(t_vec, ca.SX.zeros(nq - 2))
        Ff = -self.mu * direction * ca.mtimes(fric_dir, N_row)      # nq x 2
        Jdot_qd = ca.jtimes(ca.mtimes(J, qd), q, qd)
        G = J.T + Ff                                               # lam -> generalised force

        # accelerations and torques given: lam by least squares on the dynamics
        resid = ca.mtimes(M, qdd) + b - Q_air - ca.mtimes(B, torques)
        lam_ls = ca.solve(ca.mtimes(G.T, G), ca.mtimes(G.T, resid))
        self._reaction_given_qdd = ca.Function(
            "reaction_given_qdd", [q, qd, qdd, torques],
            [lam_ls, self._reaction_out(q, J, lam_ls, direction)])

        # torques given: the constrained forward dynamics
        kkt_fd = ca.blockcat([[M, -G], [J, ca.SX.zeros(2, 2)]])
        z = ca.solve(kkt_fd, ca.vertcat(Q_air + ca.mtimes(B, torques) - b, -Jdot_qd))
        self.dynamics_function = ca.Function(
            "landing_dynamics", [q, qd, torques], [z[:nq], z[nq:]],
            ["q", "qd", "torques"], ["qdd", "lam"])
        self._reaction_given_torques = ca.Function(
            "reaction_given_torques", [q, qd, torques],
            [z[:nq], z[nq:], self._reaction_out(q, J, z[nq:], direction)])

        # posture held: every link turns with one angular acceleration, torques follow
        D = ca.DM.zeros(nt, nq)
        for k in range(nt):
            D[k, 2 + k], D[k, 3 + k] = -1.0, 1.0
        kkt_hold = ca.blockcat([[M, -G, -B], [J, ca.SX.zeros(2, 2), ca.SX.zeros(2, nt)],
                                [D, ca.SX.zeros(nt, 2), ca.SX.zeros(nt, nt)]])
        zh = ca.solve(kkt_hold, ca.vertcat(Q_air - b, -Jdot_qd, ca.SX.zeros(nt)))
        self._reaction_held = ca.Function(
            "reaction_posture_held", [q, qd],
            [zh[:nq], zh[nq:nq + 2], zh[nq + 2:],
             self._reaction_out(q, J, zh[nq:nq + 2], direction)])

    # -- geometry ------------------------------------------------------------------------------
    def ankle(self, q):
        """The ankle P1 = P0 + l1 (cos th1, sin th1) [m] (symbolic or numeric)."""
        l1 = self.jumper.links["l1"]
        if isinstance(q, (ca.SX, ca.MX)):
            return ca.vertcat(q[0] + l1 * ca.cos(q[2]), q[1] + l1 * ca.sin(q[2]))
        return np.array([q[0] + l1 * np.cos(q[2]), q[1] + l1 * np.sin(q[2])])

    def _ankle_velocity(self, q, qd):
        l1 = self.jumper.links["l1"]
        return ca.vertcat(qd[0] - l1 * ca.sin(q[2]) * qd[2], qd[1] + l1 * ca.cos(q[2]) * qd[2])

    def constraints(self, q):
        """(C1, C2) of the module docstring: the ankle's height above the profile [m] and the
        skis' angle to the local slope [rad] (CasADi expressions in ``q``)."""
        a = self.ankle(q)
        return ca.vertcat(a[1] - self.hill.height(a[0]), q[2] - ca.atan(self.hill.slope(a[0])))

    def jacobian(self, q) -> np.ndarray:
        """``J = dC/dq`` (2 x nq) at ``q``."""
        return np.array(self.jacobian_function(_as_column(q, self.jumper.nq)).full())

    def _frame_expr(self, q):
        """[n, t]: the slope's unit outward normal and its unit tangent (forward) at the
        ankle's x."""
        s = self.hill.slope(self.ankle(q)[0])
        r = ca.sqrt(1.0 + s ** 2)
        return ca.horzcat(ca.vertcat(-s, 1.0) / r, ca.vertcat(1.0, s) / r)

    def frame(self, q) -> tuple:
        """(n, t) at the ankle's x of ``q``: unit outward normal and forward tangent."""
        nt = np.array(self._frame(_as_column(q, self.jumper.nq)).full())
        return nt[:, 0], nt[:, 1]

    def _load_components(self, q, gen):
        """(along n, along t, moment about the ankle) of a generalised load ``gen`` on the
        skis: ``gen[:2]`` is the force, ``gen[2]`` its moment about the tail P0."""
        nt = self._frame_expr(q)
        l1 = self.jumper.links["l1"]
        e_perp = ca.vertcat(-ca.sin(q[2]), ca.cos(q[2]))
        moment_ankle = gen[2] - l1 * ca.dot(e_perp, gen[:2])
        return ca.vertcat(ca.dot(nt[:, 0], gen[:2]), ca.dot(nt[:, 1], gen[:2]), moment_ankle)

    def _reaction_out(self, q, J, lam, direction):
        """[N, tangential constraint force, friction, N c about the tail]."""
        nt = self._frame_expr(q)
        snow = ca.mtimes(J.T, lam)
        N = ca.dot(nt[:, 0], snow[:2])
        return ca.vertcat(N, ca.dot(nt[:, 1], snow[:2]), -self.mu * direction * N, snow[2])

    # -- the impact ----------------------------------------------------------------------------
    def impact(self, q, qd_minus) -> Impact:
        """The plastic impact of the skis landing at ``q`` with velocities ``qd_minus``.

        Parameters
        ----------
        q : array (nq,)
            Coordinates at touchdown (the skis on the profile: C(q) = 0).
        qd_minus : array (nq,)
            Generalised velocities just before the impact [m/s, rad/s].

        Returns
        -------
        Impact
        """
        nq = self.jumper.nq
        q, qd_minus = _as_column(q, nq), _as_column(qd_minus, nq)
        qd_plus, Lam, imp, lost = (np.array(v.full()).ravel()
                                   for v in self.impact_function(q, qd_minus))
        n, _ = self.frame(q)
        l1 = self.jumper.links["l1"]
        v_ankle = qd_minus[:2] + l1 * qd_minus[2] * np.array([-np.sin(q[2]), np.cos(q[2])])
        v_cm = np.asarray(self.jumper.chain.com_velocity(q, qd_minus), dtype=float).ravel()
        return Impact(qd_plus, Lam, float(imp[0]), float(imp[1]), float(imp[2]),
                      float(lost[0]), float(-n @ v_ankle), float(-n @ v_cm))

    # -- the reaction --------------------------------------------------------------------------
    def _reaction(self, lam, out, qdd, torques) -> Reaction:
        N, tang, fric, Nc = (float(v) for v in np.array(out.full()).ravel())
        c = Nc / N if N > 0 else float("nan")
        return Reaction(N, tang, fric, Nc, c, np.array(qdd, dtype=float).ravel(),
                        np.array(torques, dtype=float).ravel(),
                        np.array(lam.full()).ravel())

    def reaction(self, q, qd, qdd, torques) -> Reaction:
        """The snow's reaction for a given state, accelerations and joint torques: the
        multipliers from the equations of motion (least squares; exact on a trajectory that
        satisfies them).

        Parameters
        ----------
        q, qd, qdd : array (nq,)
            Coordinates, velocities and accelerations (SI units).
        torques : array (n-1,)
            Joint torques [N m] (four links Ta, Th, Ts; five links Ta, Tk, Th, Ts).
        """
        nq, nt = self.jumper.nq, self.jumper.n_links - 1
        args = (_as_column(q, nq), _as_column(qd, nq), _as_column(qdd, nq),
                _as_column(torques, nt))
        lam, out = self._reaction_given_qdd(*args)
        return self._reaction(lam, out, args[2], args[3])

    def reaction_for_torques(self, q, qd, torques) -> Reaction:
        """The accelerations and the snow's reaction for given joint torques [N m] (the
        constrained equations of motion solved at ``(q, qd)``)."""
        nq, nt = self.jumper.nq, self.jumper.n_links - 1
        tq = _as_column(torques, nt)
        qdd, lam, out = self._reaction_given_torques(_as_column(q, nq), _as_column(qd, nq), tq)
        return self._reaction(lam, out, np.array(qdd.full()).ravel(), tq)

    def reaction_posture_held(self, q, qd) -> Reaction:
        """The snow's reaction when the joint torques hold the posture (every link's angular
        acceleration equal, hence equal to the skis' that the profile imposes); the torques
        are in ``Reaction.torques``."""
        nq = self.jumper.nq
        qdd, lam, tq, out = self._reaction_held(_as_column(q, nq), _as_column(qd, nq))
        return self._reaction(lam, out, np.array(qdd.full()).ravel(),
                              np.array(tq.full()).ravel())


def touchdown_state(contact: SnowContact, x_ankle: float, posture) -> np.ndarray:
    """Coordinates with the skis on the profile: the ankle at ``x_ankle`` [m] on it, the skis
    along the local slope, and the other links' absolute angles ``posture`` [rad] (th2 ...)."""
    hill, l1 = contact.hill, contact.jumper.links["l1"]
    th1 = float(np.arctan(hill.slope(x_ankle)))
    ankle = np.array([x_ankle, float(hill.height(x_ankle))])
    tail = ankle - l1 * np.array([np.cos(th1), np.sin(th1)])
    q = np.concatenate([tail, [th1], np.asarray(posture, dtype=float).ravel()])
    if q.size != contact.jumper.nq:
        raise ValueError(f"posture needs {contact.jumper.nq - 3} angles, got {q.size - 3}")
    return q


# -- the landing phase ---------------------------------------------------------------------------
#: Box bounds of the joint torques [N m] until the landing uses the torque generators: the
#: flight's defaults (four links Ta, Th, Ts; five links Ta, Tk, Th, Ts).
TORQUE_BOUNDS = {4: (300.0, 400.0, 150.0), 5: (300.0, 600.0, 400.0, 150.0)}
#: The end of the landing (docs/MODELLING.md, "Landing"): the CM's speed normal to the slope
#: [m/s], every joint's rate [rad/s], the knee's flexion [deg].
END_NORMAL_SPEED = 0.05
END_JOINT_RATE = 0.5
END_KNEE_DEG = 120.0
#: Knee flexion bounds on the way [deg] (those of the flight and the table).
KNEE_DEG = (0.0, 130.0)
#: With the torque generators the landing takes the squat jump's bound on the activations'
#: rates (ACTIVATION_RATE) and its weights of the activations and their rates in the objective
#: (ACTIVATION_WEIGHT, ACTIVATION_RATE_WEIGHT; a whole jump's landing takes the flight's rate
#: weight), imported from ski_ocp.jumper.squat (docs/MODELLING.md, "Torque generators").


@dataclass
class LandingPhase:
    """A landing phase's OCP and the symbols its results are read with (SI units):
    ``work`` holds the states ``W_joint``, ``W_friction``, ``W_air`` [J] that integrate the
    powers, ``energy`` is T + V [J] in the phase's symbols."""

    ocp: OCP
    contact: SnowContact
    q: ca.SX
    qd: ca.SX
    torques: ca.SX
    lam: ca.SX
    normal_force: ca.SX
    tail_moment: ca.SX
    energy: ca.SX
    work: dict
    impact: Impact
    q0: np.ndarray                # coordinates at touchdown
    qd0: np.ndarray               # velocities just after the impact
    qd_minus: np.ndarray          # velocities just before it
    strength: Strength | None = None


def landing_phase(contact: SnowContact, q_touchdown=None, qd_minus=None, *,
                  duration=(0.15, 1.0), torque_bounds=None, regularisation: float = 1e-4,
                  max_force_bw: float | None = None, strength: Strength | None = None,
                  activation_rate: float = ACTIVATION_RATE,
                  activation_rate_weight: float = ACTIVATION_RATE_WEIGHT, air_loads=None,
                  limits=None) -> LandingPhase:
    """The landing phase from a touchdown state as an OCP (docs/MODELLING.md, "Landing").

    The skis slide on the profile (the contact's two constraints, in the stabilised index-2
    form ``q' = v + J^T gamma_c``, ``M v' = Q + J^T lam + friction``, ``C = 0``, ``J v = 0``),
    with friction ``mu N`` and, if the contact has them, the air forces; the joint torques are
    controls within box bounds, or, given a ``strength``, the torque generators' (states
    ``a_<joint>_<ext|flex>`` in [0, 1] named as in the air, their rates the controls; free
    at a touchdown given here, carried on from the flight by a whole jump's impact map). The snow's
    N >= 0 and its centre of pressure lies on the ski (between the tail and the tip) at every
    point; the knee stays within :data:`KNEE_DEG`. The
    phase starts just after the plastic impact of ``qd_minus`` and ends, at a free time within
    ``duration``, when the jumper has stopped sinking: the CM's velocity normal to the slope
    within :data:`END_NORMAL_SPEED` of the skis' (zero), every joint rate at most
    :data:`END_JOINT_RATE`, the knee at most :data:`END_KNEE_DEG`. Objective: the torques'
    effort ``regularisation * int sum T^2 dt`` (with generators, ``ACTIVATION_WEIGHT int
    sum a^2 dt + activation_rate_weight int sum a'^2 dt``).

    Parameters
    ----------
    contact : SnowContact
        The jumper, the profile, friction and air.
    q_touchdown, qd_minus : array (nq,), optional
        The touchdown's coordinates (skis on the profile) and velocities before the impact.
        None: the phase's start is left to a linkage (the landing of a whole jump: the
        flight's end through the impact map, :func:`impact_map`); ``impact``, ``q0``,
        ``qd0`` and ``qd_minus`` of the result are then None.
    duration : (float, float)
        Bounds of the phase's duration [s].
    torque_bounds : sequence, optional
        Bounds of the joint torques [N m], one per joint: a number b (within ±b) or a pair
        (lb, ub) (default :data:`TORQUE_BOUNDS`). The torque model is ``torque_bounds`` (box)
        or ``strength`` (the generators), by the same statement either way.
    regularisation : float
        Weight of the effort [1/(N^2 m^2 s)].
    max_force_bw : float, optional
        Upper bound on N in body weights.
    strength : Strength, optional
        The jumper's torque generators (``ski_ocp.jumper.strength``) instead of box bounds.
    activation_rate : float
        Bound on the activations' rates [1/s] (with ``strength``).
    activation_rate_weight : float
        Weight of the activations' rates in the objective [m s] (with ``strength``; a whole
        jump's landing takes its flight's, ``strength.flight_rate_weight``).
    air_loads : callable, optional
        ``(ocp, q, qd) -> (F, MB)``: the air's force at the ski tail and moment about it
        (e.g. the flight's, with the wind as the NLP's constant); default the contact's
        (``contact.air``).
    limits : callable, optional
        ``(ocp, q, qd) -> None``: further path constraints (joint-angle limits).
    """
    jumper = contact.jumper
    ch = jumper.chain
    nq, nt = ch.nq, ch.n - 1
    names = ("x", "y") + tuple(f"th{i}" for i in range(1, ch.n + 1))
    linked = q_touchdown is None
    impact = None if linked else contact.impact(q_touchdown, qd_minus)
    bounds = TORQUE_BOUNDS[ch.n] if torque_bounds is None else tuple(torque_bounds)
    bounds = [(-b, b) if np.ndim(b) == 0 else tuple(b) for b in bounds]
    torque_names = ("Ta", "Tk", "Th", "Ts") if jumper.knee else ("Ta", "Th", "Ts")

    ocp = OCP("landing")
    q = ca.vertcat(*[ocp.state(n, scale=s, kind="position" if i < 2 else "angle")
                     for i, (n, s) in enumerate(zip(names, (50.0, 20.0) + (1.0,) * ch.n))])
    qd = ca.vertcat(*[ocp.state(f"{n}d", scale=s, kind="velocity")
                      for n, s in zip(names, (25.0, 15.0) + (1.0,) * ch.n)])
    work_names = ("W_joint", "W_friction", "W_air")
    work = {n: ocp.state(n, scale=100.0) for n in work_names}
    if strength is None:
        torques = ca.vertcat(*[ocp.control(n, lb=lo, ub=hi, scale=100.0)
                               for n, (lo, hi) in zip(torque_names, bounds)])
    else:
        # one activation state a_<joint>_<ext|flex> per generator, named as in the air
        # (ski_ocp.jumper.activation), so that a whole jump's impact map carries them on
        acts, rates = {}, {}
        for j in joints_of(ch.n):
            for d in DIRECTIONS:
                acts[f"{j}_{d}"] = ocp.state(f"a_{j}_{d}", lb=0.0, ub=1.0,
                                             init=0.3 if d == "ext" else 0.0)
        for j in joints_of(ch.n):
            for d in DIRECTIONS:
                rates[f"{j}_{d}"] = ocp.control(f"da_{j}_{d}", lb=-activation_rate,
                                                ub=activation_rate, scale=10.0)
                ocp.set_der(acts[f"{j}_{d}"], rates[f"{j}_{d}"])
        a_e = ca.vertcat(*[acts[f"{j}_ext"] for j in joints_of(ch.n)])
        a_f = ca.vertcat(*[acts[f"{j}_flex"] for j in joints_of(ch.n)])
        da_e = ca.vertcat(*[rates[f"{j}_ext"] for j in joints_of(ch.n)])
        da_f = ca.vertcat(*[rates[f"{j}_flex"] for j in joints_of(ch.n)])
        torques = strength.function(ch.n)(q[2:], qd[2:], a_e, a_f)[0]
    lam = ocp.algebraic("lam", 2, scale=1000.0)
    slack = ocp.algebraic("gamma_c", 2, scale=1e-3)

    C = contact.constraints(q)
    J = ca.jacobian(C, q)
    nt_frame = contact._frame_expr(q)
    n_vec, t_vec = nt_frame[:, 0], nt_frame[:, 1]
    if air_loads is not None:
        F, MB = air_loads(ocp, q, qd)
    elif contact.air:
        aero = jumper.aero_state(q, qd)
        F, MB = ca.vertcat(aero["Fx"], aero["Fy"]), aero["MB"]
    else:
        F, MB = ca.SX.zeros(2), ca.SX(0)
    snow = ca.mtimes(J.T, lam)
    N = ca.dot(n_vec, snow[:2])
    v_slide = ca.dot(t_vec, contact._ankle_velocity(q, qd))
    direction = v_slide / ca.sqrt(v_slide ** 2 + FRICTION_SMOOTHING ** 2)
    friction = -contact.mu * N * direction * t_vec
    Q = ch.generalized_forces(q, F + friction, MB, torques)
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    for i in range(nq):
        ocp.set_der(q[i], qd[i] + ca.mtimes(J[:, i].T, slack))
    qdd = ca.vertcat(*[ocp.der(qd[i]) for i in range(nq)])
    ocp.set_implicit(ca.mtimes(M, qdd) + b - Q - snow,
                     scale=(700.0, 700.0, 100.0) + (100.0,) * (nq - 4) + (30.0,))
    ocp.set_implicit(C, scale=(0.01, 0.01))
    ocp.set_implicit(ca.mtimes(J, qd), scale=(0.1, 0.1))
    rel_rates = ca.vertcat(*[qd[3 + k] - qd[2 + k] for k in range(nt)])
    ocp.set_der(work["W_joint"], ca.dot(torques, rel_rates))
    ocp.set_der(work["W_friction"], ca.dot(friction, qd[:2]))
    ocp.set_der(work["W_air"], F[0] * qd[0] + F[1] * qd[1] + MB * qd[2])

    # the snow pushes, under the ski: N >= 0, 0 <= c <= ski length (c = N c / N from the tail)
    weight = jumper.total_mass * jumper.links["g"]
    ocp.subject_to_path(N, lb=0.0, ub=np.inf if max_force_bw is None else max_force_bw * weight,
                        name="normal force", scale=1000.0)
    ocp.subject_to_path(ca.vertcat(snow[2], N * jumper.ski_length - snow[2]), lb=0.0,
                        name="centre of pressure on the ski", scale=1000.0)
    if jumper.knee:
        ocp.subject_to_path(q[4] - q[3], *np.radians(KNEE_DEG), name="knee flexion")
        ocp.subject_to_final(q[4] - q[3], -np.inf, np.radians(END_KNEE_DEG),
                             name="knee at the end")

    if limits is not None:
        limits(ocp, q, qd)
    # start: just after the impact (or where a linkage puts it)
    if not linked:
        for i in range(nq):
            ocp.initial_state(q[i], float(q_touchdown[i]))
            ocp.initial_state(qd[i], float(impact.qd_plus[i]))
    for w in work.values():
        ocp.initial_state(w, 0.0)
    # end: the jumper has stopped sinking and holds its posture
    v_cm = ch.com_velocity(q, qd)
    ocp.subject_to_final(ca.dot(n_vec, v_cm), -END_NORMAL_SPEED, END_NORMAL_SPEED,
                         name="CM not sinking")
    ocp.subject_to_final(rel_rates, -END_JOINT_RATE, END_JOINT_RATE, name="joints at rest")
    ocp.free_time(duration[0], duration[1], init=0.5 * sum(duration), scale=0.25)
    if strength is not None:
        ocp.minimize_lagrange(ACTIVATION_WEIGHT * (ca.sumsqr(a_e) + ca.sumsqr(a_f)),
                              name="activations")
        ocp.minimize_lagrange(float(activation_rate_weight)
                              * (ca.sumsqr(da_e) + ca.sumsqr(da_f)), name="activation rates")
    elif regularisation > 0:
        ocp.minimize_lagrange(regularisation * ca.sumsqr(torques), name="effort")
    energy = ch.kinetic_energy(q, qd) + ch.potential_energy(q)
    if linked:
        return LandingPhase(ocp, contact, q, qd, torques, lam, N, snow[2], energy, work, None,
                            None, None, None, strength)
    return LandingPhase(ocp, contact, q, qd, torques, lam, N, snow[2], energy, work, impact,
                        np.asarray(q_touchdown, dtype=float).ravel(), impact.qd_plus,
                        np.asarray(qd_minus, dtype=float).ravel(), strength)


def impact_map(phase: LandingPhase, state_names: tuple, previous_states=()):
    """The linkage map of a whole jump's touchdown (``MultiPhaseOCP.link(..., map=...)``):
    the coordinates continuous, the velocities those after the plastic impact of the flight's
    (``SnowContact.impact_function``), and every other state the landing shares by name and
    size with the previous phase (``previous_states``, e.g. the activations) continuous; the
    work states start at zero (the landing's own initial conditions).

    Parameters
    ----------
    phase : LandingPhase
        A landing phase built without a touchdown state (its start left to the linkage).
    state_names : (tuple, tuple)
        The coordinates' and the velocities' names (those of the flight: x, y, th1, ...).
    previous_states : iterable of (name, size)
        The previous phase's states.
    """
    q_names, qd_names = state_names
    impact = phase.contact.impact_function
    own = {v.name: v.size for v in phase.ocp.states}
    shared = [n for n, size in previous_states
              if own.get(n) == size and n not in (*q_names, *qd_names, *phase.work)]

    def phi(xa, p):
        del p
        q = ca.vertcat(*[xa[n] for n in q_names])
        qd = ca.vertcat(*[xa[n] for n in qd_names])
        qd_plus = impact(q, qd)[0]
        out = {n: xa[n] for n in q_names}
        out.update({n: qd_plus[i] for i, n in enumerate(qd_names)})
        out.update({n: xa[n] for n in shared})
        return out
    return phi


def landing_guess(phase: LandingPhase, n: int = 41, duration: float | None = None,
                  q0=None, qd0=None) -> dict:
    """A guess for a landing phase: the touchdown posture held, the ankle sliding along the
    profile at its speed after the impact, the snow's reaction of the posture held; ``q0``,
    ``qd0`` (default the phase's own) the state just after the impact."""
    contact, jumper = phase.contact, phase.contact.jumper
    lb, ub, _ = phase.ocp.final_time_bounds
    T = float(duration or 0.5 * (lb + ub))
    q0 = phase.q0 if q0 is None else np.asarray(q0, dtype=float).ravel()
    qd0 = phase.qd0 if qd0 is None else np.asarray(qd0, dtype=float).ravel()
    _, t0 = contact.frame(q0)
    l1 = jumper.links["l1"]
    speed = float(t0 @ (qd0[:2] + l1 * qd0[2] * np.array([-np.sin(q0[2]), np.cos(q0[2])])))
    x_a0 = float(contact.ankle(q0)[0])
    relative = q0[3:] - q0[2]
    t = np.linspace(0.0, T, n)
    guess = {"t": t, "final_time": T}
    rows = {k: [] for k in ("q", "qd", "lam", "torques")}
    for tk in t:
        x_a = x_a0 + speed * tk * float(t0[0])
        th1 = float(np.arctan(contact.hill.slope(x_a)))
        q = touchdown_state(contact, x_a, th1 + relative)
        _, tan = contact.frame(q)
        G = np.zeros((jumper.nq, 3))
        G[0, 0] = G[1, 1] = 1.0
        G[2:, 2] = 1.0
        null = np.linalg.svd(contact.jacobian(q) @ G)[2][-1]
        qd = G @ null
        v_a = qd[:2] + l1 * qd[2] * np.array([-np.sin(q[2]), np.cos(q[2])])
        qd = qd * speed / float(tan @ v_a)
        r = contact.reaction_posture_held(q, qd)
        rows["q"].append(q)
        rows["qd"].append(qd)
        rows["lam"].append(r.multipliers)
        rows["torques"].append(r.torques)
    names = ("x", "y") + tuple(f"th{i}" for i in range(1, jumper.n_links + 1))
    Q, QD = np.array(rows["q"]), np.array(rows["qd"])
    for i, name in enumerate(names):
        guess[name] = Q[:, i]
        guess[f"{name}d"] = QD[:, i]
    guess["lam"] = np.array(rows["lam"])
    TQ = np.array(rows["torques"])
    if phase.strength is None:
        torque_names = ("Ta", "Tk", "Th", "Ts") if jumper.knee else ("Ta", "Th", "Ts")
        for k, name in enumerate(torque_names):
            guess[name] = TQ[:, k]
    else:
        # the activations that make the posture-held torques (each joint's extensor or flexor)
        guess.update(fit_activations(phase.strength, Q.T, QD.T, TQ.T, jumper.n_links))
        for name in activation_names(joints_of(jumper.n_links)):
            guess["d" + name] = np.zeros(n)
    for name in phase.work:
        guess[name] = np.zeros(n)
    return guess


@dataclass
class LandingResult:
    """A solved landing phase read at the solution's points (t0 and the collocation points),
    and its numbers (SI units; forces also in body weights ``m g``)."""

    t: np.ndarray
    normal_force: np.ndarray        # N [N]
    centre_of_pressure: np.ndarray  # c [m] along the ski from the tail
    knee_deg: np.ndarray | None     # knee flexion [deg] (five links)
    impact: Impact
    joint_work: float               # [J]
    friction_work: float            # [J]
    air_work: float                 # [J]
    energy_change: float            # T + V at the end minus just before the impact [J]
    numbers: dict

    @property
    def energy_residual(self) -> float:
        """ΔE - (joint work + friction work + air work - impact loss) [J]."""
        return self.energy_change - (self.joint_work + self.friction_work + self.air_work
                                     - self.impact.energy_lost)


def landing_result(sol, phase: LandingPhase) -> LandingResult:
    """N, c, the knee and the energy balance of a solved landing phase (``sol`` a Solution of
    ``phase.ocp``): peak N in body weights and its time after touchdown, the deepest knee
    flexion, the impact's loss and impulse, the EFH at touchdown."""
    jumper = phase.contact.jumper
    ch = jumper.chain
    names = ("x", "y") + tuple(f"th{i}" for i in range(1, ch.n + 1))
    Q = np.array([np.asarray(sol.states[n], dtype=float).ravel() for n in names])
    QD = np.array([np.asarray(sol.states[f"{n}d"], dtype=float).ravel() for n in names])
    lam = np.asarray(sol.algebraics["lam"], dtype=float).reshape(-1, 2).T
    f = ca.Function("snow", [phase.q, phase.lam], [phase.normal_force, phase.tail_moment])
    N, Nc = (np.array(v.full()).ravel() for v in f.map(Q.shape[1])(Q, lam))
    weight = jumper.total_mass * jumper.links["g"]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(N > 0.01 * weight, Nc / N, np.nan)
    knee = np.degrees(Q[4] - Q[3]) if jumper.knee else None
    work = {n: float(np.asarray(sol.states[n], dtype=float).ravel()[-1]) for n in phase.work}
    e_before = float(ch.kinetic_energy(phase.q0, phase.qd_minus)
                     + ch.potential_energy(phase.q0))
    e_end = float(ch.kinetic_energy(Q[:, -1], QD[:, -1]) + ch.potential_energy(Q[:, -1]))
    interior = slice(1, None)           # t0 is not a collocation point: its N is extrapolated
    k_peak = 1 + int(np.argmax(N[interior]))
    imp = phase.impact
    numbers = {
        "landing_time_s": float(sol.final_time),
        "peak_normal_force_bw": float(N[k_peak] / weight),
        "peak_normal_force_time_s": float(sol.t[k_peak]),
        "deepest_knee_flexion_deg": None if knee is None else float(np.max(knee)),
        "efh_touchdown_m": imp.equivalent_fall_height(jumper.links["g"]),
        "impact_energy_loss_J": imp.energy_lost,
        "impact_normal_impulse_Ns": imp.normal_impulse,
        "impact_moment_impulse_Nms": imp.moment_impulse,
        "joint_work_landing_J": work["W_joint"],
        "friction_work_landing_J": work["W_friction"],
        "air_work_landing_J": work["W_air"],
        "energy_change_landing_J": e_end - e_before,
    }
    res = LandingResult(sol.t, N, c, knee, imp, work["W_joint"], work["W_friction"],
                        work["W_air"], e_end - e_before, numbers)
    numbers["energy_balance_residual_landing_J"] = res.energy_residual
    return res

