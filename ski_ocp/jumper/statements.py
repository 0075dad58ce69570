"""The jumper's optimal-control problems (docs/MODELLING.md), stated on the OCP engine.

- ``optimal``: joint torques free within bounds, maximise the jump distance along the hill; the
  flight ends with the skis flat on the hill (ankle on the profile, skis parallel to the local
  slope) in a landing posture; every point of the jumper keeps a clearance above the hill on
  the way; joint-angle and joint-rate limits hold.
- ``rigid-omega``: rigid flight (rigid-maintenance torques), the take-off angular velocity omega
  the only decision variable, maximise distance.
- ``calibrate``: rigid flight with the lift and drag scales as decision variables, fitted so
  that the flight reaches the target distance and flight time (Hubbard et al.'s calibration).

The rigid flights end at the first contact of any point with the hill. That event is
not smooth in the decision variables where the touching point changes, so the rigid problems
are stated for a given touching point (its clearance is zero at t_f, every point's is ≥ 0 on
the way) found by forward simulation at the guess; if the optimum is touched first by another
point, the problem is restated for that point and solved again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import numpy as np

from ski_ocp.jumper.activation import box_regulariser, declare_generators, uses_generators
from ski_ocp.jumper.model import Jumper, posture_angles
from ski_ocp.jumper.schema import JumperProblem
from ski_ocp.jumper.takeoffs import Takeoff, initial_state
from ski_ocp.ocp.options import ipopt_options as _ipopt_options
from ski_ocp.ocp.options import transcription_of as _transcription_of
from ski_ocp.ocp.statement import OCP

DEG = math.pi / 180.0
Q_NAMES = ("x", "y", "th1", "th2", "th3", "th4")
QD_NAMES = ("xd", "yd", "th1d", "th2d", "th3d", "th4d")
U_NAMES = ("Ta", "Th", "Ts")
Q_KIND = ("position", "position", "angle", "angle", "angle", "angle")
Q_SCALE = (50.0, 20.0, 1.0, 1.0, 1.0, 1.0)
QD_SCALE = (25.0, 15.0, 1.0, 1.0, 1.0, 1.0)
#: The five-link jumper's joint torques: ankle, knee, hip, shoulder (link i on link i+1).
KNEE_U_NAMES = ("Ta", "Tk", "Th", "Ts")


class StateNames(NamedTuple):
    """The names of a jumper's coordinates, their rates and its joint torques."""
    coordinates: tuple
    rates: tuple
    torques: tuple


def state_names(jumper: Jumper) -> StateNames:
    """The coordinate, rate and joint-torque names of a four- or five-link jumper."""
    n = jumper.n_links
    q = ("x", "y") + tuple(f"th{i}" for i in range(1, n + 1))
    return StateNames(q, tuple(f"{name}d" for name in q),
                      KNEE_U_NAMES if jumper.knee else U_NAMES)


def knee_locked(problem) -> bool:
    """The five-link jumper's knee held at one angle (equal ``joint_limits.kappa_deg``
    bounds): the knee torque is then the reaction that keeps it there, not a control."""
    lo, hi = problem.joint_limits.kappa_deg
    return bool(problem.jumper.knee and lo == hi)


def transcription_of(problem):
    """The transcription of a problem's ``transcription:`` section."""
    return _transcription_of(problem.transcription)


# A cold start (from the rigid flight, or the tracking fit from its guess) solves each barrier
# subproblem to 100 mu, not Ipopt's 10 mu, before mu falls: fewer iterations to the same optima
# on the named flights, the sweeps and the tracking fits (docs/BENCH.md, "Cold starts of the
# jumper"). Warm starts and the continuation's corrector keep Ipopt's value.
COLD_START_IPOPT = {"barrier_tol_factor": 100}


def ipopt_options(problem, cold_start: bool = False) -> dict:
    """Ipopt options of a jumper problem: a warm start from a neighbour's Solution takes its
    primal point (and mu_init 1e-6) only, not its multipliers, which cost iterations
    (docs/BENCH.md, "Warm starts of the jumper"). ``cold_start``: with ``COLD_START_IPOPT``
    (the problem's own ``solver.options`` still on top)."""
    extra = dict(COLD_START_IPOPT if cold_start else {})
    if uses_generators(problem):
        # Ipopt's relaxed bounds would let an activation end 1e-8 past [0, 1], and the torque
        # past its envelope by as much times T_max (as the squat jump)
        extra["honor_original_bounds"] = "yes"
    return _ipopt_options(problem.solver, warm_start_init_point="no", **extra)


@dataclass
class JumperOCP:
    """An OCP statement plus the symbols the jumper problems need to read a solution."""
    ocp: OCP
    q: ca.SX
    qd: ca.SX
    torques: ca.SX | None
    kind: str
    touch_point: str | None = None
    #: the torque generators (ski_ocp.jumper.activation), None with box bounds
    generators: object = None


def _declare_states(ocp: OCP, n_links: int = 4):
    extra = n_links - 4
    q_names, qd_names = Q_NAMES, QD_NAMES
    if extra:
        q_names = Q_NAMES + tuple(f"th{i}" for i in range(5, n_links + 1))
        qd_names = tuple(f"{n}d" for n in q_names)
    q = ca.vertcat(*[ocp.state(n, scale=s, kind=k) for n, s, k in
                     zip(q_names, Q_SCALE + (1.0,) * extra, Q_KIND + ("angle",) * extra)])
    qd = ca.vertcat(*[ocp.state(n, scale=s, kind="velocity")
                      for n, s in zip(qd_names, QD_SCALE + (1.0,) * extra)])
    return q, qd


def _aero_loads(jumper: Jumper, q, qd, lift_factor=1.0, drag_factor=1.0, ocp=None):
    """Force at P0 and moment about P0 of the (optionally re-scaled) aerodynamic loads. With
    ``ocp``, the wind's station values enter as the NLP constant ``wind`` (a wind sweep then
    re-solves one NLP); the station positions are part of the NLP."""
    values = None if ocp is None else ocp.constant("wind", 2 * jumper.wind.stations,
                                                  jumper.wind.values)
    st = jumper.aero_expressions(q, qd, lift_factor=lift_factor, drag_factor=drag_factor,
                                 wind_values=values)
    return ca.vertcat(st["Fx"], st["Fy"]), st["MB"]


def wind_constants(jumper: Jumper) -> dict:
    """Value of the NLP constant of the jumper's wind (for re-solving one NLP in other wind)."""
    return {"wind": jumper.wind.values}


# Residual scales: the translational rows are forces (~ m g), the rotational rows moments.
RESIDUAL_SCALE = (700.0, 700.0, 100.0, 100.0, 100.0, 30.0)
KNEE_RESIDUAL_SCALE = (700.0, 700.0, 100.0, 100.0, 100.0, 100.0, 30.0)


def _set_dynamics(ocp, jumper, q, qd, torques, F, MB, explicit=False):
    """q' = qd explicitly; M(q) qd' + bias - Q = 0 implicitly (no matrix inverse in the NLP,
    der(qd) are algebraic unknowns), or with ``explicit`` qd' = M(q)^-1 (Q - bias) (the
    symbolic 6x6 solve inside every collocation point; for the benchmark's comparison)."""
    ch = jumper.chain
    for i in range(ch.nq):
        ocp.set_der(q[i], qd[i])
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    Q = ch.generalized_forces(q, F, MB, torques)
    if explicit:
        qdd = ca.solve(M, Q - b)
        for i in range(ch.nq):
            ocp.set_der(qd[i], qdd[i])
        ocp.set_simulation_rhs(ca.vertcat(qd, qdd))
        return qdd
    qdd = ca.vertcat(*[ocp.der(qd[i]) for i in range(ch.nq)])
    ocp.set_implicit(ca.mtimes(M, qdd) + b - Q,
                     scale=KNEE_RESIDUAL_SCALE if jumper.knee else RESIDUAL_SCALE)
    # explicit form for re-integration checks only
    ocp.set_simulation_rhs(ca.vertcat(qd, ca.solve(M, Q - b)))
    return qdd


def _points(jumper, q):
    return jumper.functions["points"](q)


def _clearances(jumper, hill, q):
    P = _points(jumper, q)
    return [P[1, k] - hill.height(P[0, k]) for k in range(len(jumper.point_names))]


def _initial_conditions(ocp, jumper, takeoff, q, qd, omega=None):
    """x(0) from the take-off. The take-off state enters as NLP constants ``q0``, ``qd0`` so
    that a sweep over take-off conditions reuses one NLP (and warm-starts it)."""
    q0, qd0 = initial_state(jumper, takeoff)
    nq = jumper.nq
    q0c = ocp.constant("q0", nq, q0)
    if omega is None:
        qd0c = ocp.constant("qd0", nq, qd0)
        for i in range(nq):
            ocp.initial_state(q[i], q0c[i])
            ocp.initial_state(qd[i], qd0c[i])
        return q0, qd0
    for i in range(nq):
        ocp.initial_state(q[i], q0c[i])
    # all links at omega; the CM velocity (vx, vy) fixed: xd, yd are linear in omega
    vc = ocp.constant("v_cm0", 2, [takeoff.vx, takeoff.vy])
    unit = np.asarray(jumper.chain.com_velocity(q0, np.r_[0.0, 0.0, np.ones(nq - 2)])).ravel()
    ocp.initial_state(qd[0], vc[0] - omega * unit[0])
    ocp.initial_state(qd[1], vc[1] - omega * unit[1])
    for i in range(2, nq):
        ocp.initial_state(qd[i], omega)
    return q0, qd0


def takeoff_constants(jumper, takeoff) -> dict:
    """Values of the NLP constants of a take-off (for re-solving one NLP at another take-off)."""
    q0, qd0 = initial_state(jumper, takeoff)
    return {"q0": q0, "qd0": qd0}


def clearance_margin(t, tf, clearance, time_constant):
    """c(t) = c (1 - exp(-(tf - t)/tau)): touching is landing, so before tf keep clear."""
    return clearance * (1.0 - ca.exp(-(tf - t) / time_constant))


def _time_scale(tf_guess: float) -> float:
    """Scale of t_f: the power of two nearest the guess. Scales are baked into the compiled NLP
    functions, so a scale that follows the guess exactly would make every take-off (every CLI
    run of a sweep point) compile its own library; this one is shared by nearby take-offs."""
    return float(2.0 ** round(math.log2(min(max(tf_guess, 0.5), 10.0))))


def joint_torques(ocp: OCP, problem: JumperProblem, jumper: Jumper):
    """The joint torques as controls within the problem's bounds: (Ta, Th, Ts), or (Ta, Tk,
    Th, Ts) for the jumper with knees; a locked knee's torque is an algebraic variable (the
    reaction that holds it, see :func:`knee_locked`)."""
    c = problem.controls
    Ta = ocp.control("Ta", lb=c.ankle_torque.lb, ub=c.ankle_torque.ub, scale=100.0)
    if jumper.knee:
        if knee_locked(problem):
            Tk = ocp.algebraic("Tk", scale=100.0)
        else:
            Tk = ocp.control("Tk", lb=c.knee_torque.lb, ub=c.knee_torque.ub, scale=100.0)
    Th = ocp.control("Th", lb=c.hip_torque.lb, ub=c.hip_torque.ub, scale=100.0)
    Ts = ocp.control("Ts", lb=c.shoulder_torque.lb, ub=c.shoulder_torque.ub, scale=100.0)
    if jumper.knee:
        return ca.vertcat(Ta, Tk, Th, Ts)
    return ca.vertcat(Ta, Th, Ts)


def muscle_torques(problem: JumperProblem, torques):
    """The torques the regulariser penalises: all but a locked knee's reaction."""
    if knee_locked(problem):
        return ca.vertcat(torques[0], torques[2], torques[3])
    return torques


def posture_rates(jumper: Jumper, q, qd):
    """(theta', sigma', phi'[, kappa']) [rad/s]: the posture angles' rates."""
    angles = [a for a in posture_angles(q, jumper.links) if a is not None]
    if not jumper.knee:
        return ca.vertcat(qd[3] - qd[2], qd[3] - qd[4], qd[4] - qd[5])
    return ca.mtimes(ca.jacobian(ca.vertcat(*angles), q), qd)


def joint_constraints(ocp: OCP, problem: JumperProblem, jumper: Jumper, q, qd, qdd,
                      theta_max_deg=None):
    """Joint-angle and joint-rate limits on the path (theta's upper bound replaced by
    ``theta_max_deg`` on the table); a locked knee keeps kappa'' = 0 instead."""
    lim = problem.joint_limits
    theta, sigma, phi, kappa = posture_angles(q, jumper.links)
    theta_hi = lim.theta_deg[1] if theta_max_deg is None else theta_max_deg
    angles, lo, hi = [theta, sigma, phi], [lim.theta_deg[0], lim.sigma_deg[0],
                                           lim.phi_deg[0]], [theta_hi, lim.sigma_deg[1],
                                                             lim.phi_deg[1]]
    locked = knee_locked(problem)
    if jumper.knee and not locked:
        angles.append(kappa)
        lo.append(lim.kappa_deg[0])
        hi.append(lim.kappa_deg[1])
    ocp.subject_to_path(ca.vertcat(*angles), lb=np.radians(lo), ub=np.radians(hi),
                        name="joint angles")
    rates = posture_rates(jumper, q, qd)
    rate_lim = np.full(rates.numel(), lim.rate_limit)
    if jumper.knee:
        rate_lim[3] = lim.knee_rate_limit
        if locked:
            rates, rate_lim = rates[:3], rate_lim[:3]
    ocp.subject_to_path(rates, lb=-rate_lim, ub=rate_lim, name="joint rates")
    if locked:
        ocp.set_implicit(qdd[4] - qdd[3], scale=1.0)
    return theta, sigma, phi, kappa


def set_locked_knee_simulation_rhs(ocp: OCP, jumper: Jumper, q, qd, torques, F, MB):
    """x' for re-integration with the knee locked: q'' and the knee's reaction torque Tk from
    ``M q'' - B_k Tk = Q(Tk = 0) - bias`` and ``kappa'' = 0``."""
    ch = jumper.chain
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    Q = ch.generalized_forces(q, F, MB, torques)
    Tk = torques[1]
    B = ca.jacobian(Q, Tk)
    Q0 = ca.substitute(Q, Tk, 0)
    row = ca.DM.zeros(1, ch.nq)
    row[4], row[3] = 1.0, -1.0
    A = ca.vertcat(ca.horzcat(M, -B), ca.horzcat(row, ca.DM.zeros(1, 1)))
    sol = ca.solve(A, ca.vertcat(Q0 - b, 0))
    ocp.set_simulation_rhs(ca.vertcat(qd, sol[:ch.nq]))


def body_and_ski_points(jumper: Jumper, values):
    """``values`` (one per named point) split into the body's points and the two ski ends."""
    names = jumper.point_names
    body = [values[k] for k, n in enumerate(names) if n not in ("ski_tail", "ski_tip")]
    skis = [values[names.index(n)] for n in ("ski_tail", "ski_tip")]
    return body, skis


def flight_constraints(ocp: OCP, problem: JumperProblem, jumper: Jumper, hill, q, qd, qdd,
                       table=None):
    """The flight's path and landing constraints and its distance (docs/MODELLING.md);
    ``table`` (angle [rad], length [m]) adds: every point behind the edge (x <= 0) above
    the table's line. Returns the ankle's x at t_f."""
    t, tf = ocp.time, ocp.final_time
    theta, sigma, phi, kappa = joint_constraints(ocp, problem, jumper, q, qd, qdd)
    land = problem.landing
    margin = clearance_margin(t, tf, land.clearance, land.clearance_time)
    body, ski_ends = body_and_ski_points(jumper, _clearances(jumper, hill, q))
    ocp.subject_to_path(ca.vertcat(*body) - margin, lb=0.0, name="body clearance", scale=0.1)
    # at t_f the ski ends are exempt: flat on a curved transition they cannot both touch
    ocp.subject_to_path(ca.vertcat(*ski_ends) - margin, lb=0.0, name="ski clearance", scale=0.1,
                        at_final=False)
    if table is not None:
        ocp.subject_to_path(table_clearances(jumper, q, table[0]), lb=0.0,
                            name="table clearance", scale=0.1)

    P = _points(jumper, q)
    ankle = jumper.point_names.index("ankle")
    x_ankle, y_ankle = P[0, ankle], P[1, ankle]
    ocp.subject_to_final(y_ankle - hill.height(x_ankle), 0.0, 0.0, name="ankle on the hill")
    ocp.subject_to_final(q[2] - ca.atan(hill.slope(x_ankle)), 0.0, 0.0,
                         name="skis parallel to the slope")
    if land.posture:
        torso = q[5] if jumper.knee else q[4]
        ocp.subject_to_final(theta, *np.radians(land.theta_deg), name="landing theta")
        ocp.subject_to_final(sigma, *np.radians(land.sigma_deg), name="landing sigma")
        ocp.subject_to_final(torso - q[2], *np.radians(land.torso_to_ski_deg),
                             name="torso above the ski line")
        ocp.subject_to_final(qd[2:jumper.nq], -land.max_link_rate, land.max_link_rate,
                             name="landing link rates")
        if jumper.knee and not knee_locked(problem):
            ocp.subject_to_final(kappa, *np.radians(land.kappa_deg), name="landing knee")
    if land.equivalent_fall_height is not None:
        normal_speed = hill.normal_speed(x_ankle, jumper.chain.com_velocity(q, qd))
        ocp.subject_to_final(normal_speed, -np.inf,
                             math.sqrt(2 * jumper.links["g"] * land.equivalent_fall_height),
                             name="landing normal speed")
    return x_ankle


def table_clearances(jumper: Jumper, q, gamma, points=None):
    """Height [m] of the named points above the table's line ``y = -x tan(gamma)``, measured
    normal to it, for points behind the edge (x <= 0). Ahead of the edge the table has ended:
    ``100 max(x, 0)^2`` is added, exactly zero behind the edge and continuously
    differentiable, so the constraint hands over to the hill's without a jump at x = 0."""
    P = _points(jumper, q) if points is None else points
    out = []
    for k in range(P.shape[1]):
        x, y = P[0, k], P[1, k]
        normal = x * math.sin(gamma) + y * math.cos(gamma)
        out.append(normal + 100.0 * ca.fmax(x, 0) ** 2)
    return ca.vertcat(*out)


def build_optimal(problem: JumperProblem, jumper: Jumper, hill, takeoff: Takeoff | None,
                  tf_guess: float, table=None, strength_factors: bool = False) -> JumperOCP:
    """The optimal flight from ``takeoff`` (None: the initial state is left to a linkage, the
    flight phase of a whole jump); ``table`` (a ``TableSpec``) keeps every point behind the
    edge above that table (default: the take-off's own ``table``); ``strength_factors``: the
    generators' T0 times NLP constants of value 1 (the twin NLP of the strength
    sensitivities, :func:`~ski_ocp.jumper.activation.declare_generators`)."""
    ocp = OCP(name="flight")
    q, qd = _declare_states(ocp, jumper.n_links)
    gens = None
    if uses_generators(problem):
        # in the air the binding holds the ski: the ankle keeps its box bound
        gens = declare_generators(ocp, problem, jumper, q, qd, box_joints=("ankle",),
                                  strength_factors=strength_factors)
        torques = gens.torques
    else:
        torques = joint_torques(ocp, problem, jumper)
    # the take-off's constants first: they keep their places among the NLP's constants
    if takeoff is not None:
        _initial_conditions(ocp, jumper, takeoff, q, qd)
        if gens is not None and problem.takeoff.activations:
            # a whole jump's take-off: the activations it left the edge with
            for name, a in gens.activations.items():
                if name in problem.takeoff.activations:
                    ocp.initial_state(a, problem.takeoff.activations[name])
    F, MB = _aero_loads(jumper, q, qd, ocp=ocp)
    qdd = _set_dynamics(ocp, jumper, q, qd, torques, F, MB,
                        explicit=problem.transcription.dynamics == "explicit")
    if knee_locked(problem):
        set_locked_knee_simulation_rhs(ocp, jumper, q, qd, torques, F, MB)
    if gens is not None and ocp.simulation_rhs is not None:
        # the activations follow their rates (declared after q and qd, in this order)
        ocp.set_simulation_rhs(ca.vertcat(ocp.simulation_rhs, *gens.rates.values()))
    if problem.energy_guard() is not None:
        energy_guard(ocp, jumper, q, qd, torques, F, MB, problem.energy_guard())
    ocp.free_time(0.5, 10.0, init=tf_guess, scale=_time_scale(tf_guess))
    table = problem.takeoff.table if table is None else table
    x_ankle = flight_constraints(ocp, problem, jumper, hill, q, qd, qdd,
                                 table=None if table is None else
                                 (math.radians(table.angle_deg), table.length))
    ocp.minimize_mayer(-hill.jump_distance(x_ankle), name="distance")
    if gens is not None:
        ocp.minimize_lagrange(gens.regulariser(problem.flight_rate_weight()),
                              name="activations")
        box = box_regulariser(problem, gens, jumper)
        if box is not None:
            ocp.minimize_lagrange(box, name="regulariser")
        return JumperOCP(ocp, q, qd, torques, "optimal", generators=gens)
    reg = problem.objective.torque_regularisation
    if reg > 0:
        ocp.minimize_lagrange(reg * ca.sumsqr(muscle_torques(problem, torques)),
                              name="regulariser")
    return JumperOCP(ocp, q, qd, torques, "optimal")


def flight_power_and_energy(jumper: Jumper, q, qd, torques, F, MB):
    """The power of the joint torques and the air loads (force ``F`` at P0, moment ``MB``) on
    the flying chain [W], and its kinetic plus potential energy [J], at a state."""
    ch = jumper.chain
    power = (ca.sum1(ca.vertcat(*[torques[k] * (qd[3 + k] - qd[2 + k])
                                  for k in range(ch.n - 1)]))
             + F[0] * qd[0] + F[1] * qd[1] + MB * qd[2])
    return power, ch.kinetic_energy(q, qd) + ch.potential_energy(q)


def energy_guard(ocp: OCP, jumper: Jumper, q, qd, torques, F, MB, tolerance: float):
    """Hold the flight's energy balance within ``tolerance`` [J] at every collocation point
    (docs/MODELLING.md, "The flight's energy guard"): a state ``flight_work`` accumulates the
    power of the joint torques and the air loads from the kinetic plus potential energy at
    t = 0, and ``energy - flight_work`` stays within the tolerance. The exact motion meets it
    with any tolerance (its energy changes by the work done on it); a collocated motion whose
    polynomials are too wild for the mesh, which gains or loses energy from the collocation
    error, does not. Declared after every other state (the re-integration's right-hand side
    gains the power last)."""
    power, energy = flight_power_and_energy(jumper, q, qd, torques, F, MB)
    w = ocp.state("flight_work", scale=1e4)
    ocp.set_der(w, power)
    ocp.guess_state_from(w, energy)
    ocp.subject_to_initial(w - energy, 0.0, 0.0, scale=100.0, name="flight work at the edge")
    ocp.subject_to_path(energy - w, -tolerance, tolerance, scale=tolerance,
                        name="flight energy guard")
    if ocp.simulation_rhs is not None:
        ocp.set_simulation_rhs(ca.vertcat(ocp.simulation_rhs, power))


def build_rigid(problem: JumperProblem, jumper: Jumper, hill, takeoff: Takeoff, tf_guess: float,
                touch_point: str, free=("omega",), targets=None) -> JumperOCP:
    """Rigid flight; decision variables among omega, lift_scale, drag_scale."""
    ocp = OCP(name="flight")
    q, qd = _declare_states(ocp, jumper.n_links)
    omega = None
    if "omega" in free:
        spec = problem.free_parameters.get("omega")
        lb, ub = (spec.lb, spec.ub) if spec else (-3.0, 3.0)
        init = spec.init if spec and spec.init is not None else float(np.ravel(takeoff.omega)[0])
        omega = ocp.parameter("omega", lb=lb, ub=ub, init=init)
    lift = ocp.parameter("lift_factor", lb=0.2, ub=5.0, init=1.0) if "lift_scale" in free else 1.0
    drag = ocp.parameter("drag_factor", lb=0.2, ub=5.0, init=1.0) if "drag_scale" in free else 1.0
    torques = ca.vertcat(*[ocp.algebraic(n, scale=100.0) for n in state_names(jumper)[2]])
    _initial_conditions(ocp, jumper, takeoff, q, qd, omega=omega)
    F, MB = _aero_loads(jumper, q, qd, lift, drag, ocp=ocp)
    qdd = _set_dynamics(ocp, jumper, q, qd, torques, F, MB)
    # rigid-maintenance torques: the links share one angular acceleration
    ocp.set_implicit(ca.vertcat(*[qdd[i] - qdd[2] for i in range(3, jumper.nq)]), scale=1.0)
    # the simulation rhs above assumed given torques; for re-integration use the rigid ones
    ocp.set_simulation_rhs(_rigid_rhs(jumper, q, qd, F, MB))
    ocp.free_time(0.5, 10.0, init=tf_guess, scale=max(tf_guess, 1.0))
    clear = ca.vertcat(*_clearances(jumper, hill, q))
    ocp.subject_to_path(clear, lb=0.0, name="clearance", scale=0.1)
    k = jumper.point_names.index(touch_point)
    ocp.subject_to_final(clear[k], 0.0, 0.0, name=f"touchdown of the {touch_point}")
    P = _points(jumper, q)
    x_ankle = P[0, jumper.point_names.index("ankle")]
    if targets is None:
        ocp.minimize_mayer(-hill.jump_distance(x_ankle), name="distance")
    else:
        d_target, t_target = targets
        ocp.minimize_mayer(((hill.jump_distance(x_ankle) - d_target) / 1.0) ** 2
                           + ((ocp.final_time - t_target) / 0.1) ** 2, name="misfit")
    return JumperOCP(ocp, q, qd, torques, "rigid", touch_point)


def _rigid_rhs(jumper, q, qd, F, MB):
    """x' for a rigid flight: unknowns xdd, ydd, the common angular acceleration and the joint
    torques."""
    ch = jumper.chain
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    T = ca.SX.sym("T", ch.n - 1)
    Q = ch.generalized_forces(q, F, MB, T)
    B = ca.jacobian(Q, T)                      # Q is affine in the torques
    Q0 = ca.substitute(Q, T, ca.DM.zeros(ch.n - 1))
    E = ca.DM([[1, 0, 0], [0, 1, 0]] + [[0, 0, 1]] * ch.n)
    sol = ca.solve(ca.horzcat(ca.mtimes(M, E), -B), Q0 - b)
    return ca.vertcat(qd, ca.mtimes(E, sol[:3]))


# public names for the other jumper statements (tracking a measured flight, the table)
declare_states = _declare_states
set_dynamics = _set_dynamics
aero_loads = _aero_loads
initial_conditions = _initial_conditions
clearances = _clearances
time_scale = _time_scale
