"""The take-off table: the five-link jumper's skis flat on the table (docs/MODELLING.md).

The table is straight, falling at the angle ``gamma`` towards the edge T = (0, 0): its line is
``y = -x tan(gamma)`` for x <= 0, with the unit tangent ``t = (cos gamma, -sin gamma)`` (down
the table, towards the edge) and the unit normal ``n = (sin gamma, cos gamma)``. On it the skis
lie flat, two holonomic constraints on the coordinates ``q = [x, y, th1, ..., th5]``::

    C1 = x sin(gamma) + y cos(gamma) = 0       (the ski tail P0 on the table's line)
    C2 = th1 + gamma = 0                        (the skis along it)

The equations of motion take the augmented form ``M q'' + Cq^T lam = Q`` (Lagrange multipliers
``lam``), written in the stabilised index-2 form of Gear, Gupta & Leimkuhler (1985) that
``ski_ocp.ocp.dae`` uses: ``q' = v + Cq^T gamma_c``, ``M v' + Cq^T lam = Q``, ``C = 0``,
``Cq v = 0``. The constraint force ``-Cq^T lam`` is the snow's normal force N acting on the ski
at the centre of pressure c, measured along the ski from the tail: its generalised force is
``N [sin gamma, cos gamma, c, 0, ...]`` on the constraint, so

    N = -lam1,        N c = -lam2.

Friction ``mu N`` acts along the table against the sliding (at the contact on the ski's line,
so it has no moment about the tail on the table); the air forces are those of the flight at the
table posture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ski_ocp.jumper.activation import (
    ACTIVATION_INIT,
    activation_names,
    declare_generators,
    strength_of,
    uses_generators,
)
from ski_ocp.jumper.model import Jumper, posture_angles
from ski_ocp.jumper.schema import JumperProblem
from ski_ocp.jumper.statements import (
    aero_loads,
    declare_states,
    joint_constraints,
    joint_torques,
    muscle_torques,
    state_names,
)
from ski_ocp.jumper.strength import declare_strength_factors, extensor_signs, joints_of
from ski_ocp.jumper.takeoffs import normalised_angles_deg
from ski_ocp.ocp.dae import quadrature
from ski_ocp.ocp.statement import OCP

#: Speed below which friction's direction is smoothed [m/s] (the jumper slides at ~23 m/s).
FRICTION_SMOOTHING = 0.05
#: The centre of pressure is reported where the snow carries at least this share of the body
#: weight: N c and N hold to the solver's tolerance, so c = N c / N is undefined as N -> 0.
COP_MIN_LOAD = 0.01


def centre_of_pressure(N, Nc, weight):
    """c = N c / N [m] where N >= COP_MIN_LOAD x ``weight`` [N], NaN elsewhere."""
    N, Nc = np.asarray(N, dtype=float), np.asarray(Nc, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(N >= COP_MIN_LOAD * weight, Nc / N, np.nan)


@dataclass(frozen=True)
class Table:
    """A straight take-off table: inclination ``gamma`` [rad], ``length`` [m] along it up to
    the edge at (0, 0), ski-snow friction coefficient ``mu``."""

    gamma: float
    length: float
    mu: float = 0.03

    @property
    def tangent(self) -> np.ndarray:
        """Unit vector down the table, towards the edge."""
        return np.array([math.cos(self.gamma), -math.sin(self.gamma)])

    @property
    def normal(self) -> np.ndarray:
        """Unit normal of the table, pointing up out of the snow."""
        return np.array([math.sin(self.gamma), math.cos(self.gamma)])

    def point(self, distance_before_edge: float) -> np.ndarray:
        """The point of the table's line ``distance_before_edge`` [m] before the edge."""
        return -float(distance_before_edge) * self.tangent

    def to_dict(self) -> dict:
        """The ``table:`` block of a problem (degrees)."""
        return {"angle_deg": math.degrees(self.gamma), "length": self.length, "mu": self.mu}


def table_of(problem: JumperProblem) -> Table:
    """The problem's ``table:`` section as a :class:`Table`."""
    spec = problem.table
    return Table(math.radians(spec.angle_deg), spec.length, spec.mu)


def constraints(table: Table, q):
    """(C1, C2): the ski tail's height above the table's line [m] and the skis' angle to it
    [rad]; both zero while the skis lie flat on the table."""
    return ca.vertcat(q[0] * math.sin(table.gamma) + q[1] * math.cos(table.gamma),
                      q[2] + table.gamma)


def start_state(jumper: Jumper, table: Table, speed: float, start_distance: float,
                crouch_deg) -> tuple:
    """``(q0, qd0)`` at the start of the table phase: the ankle ``start_distance`` [m] before
    the edge, skis flat on the table, the crouch's angles [deg], every point moving along the
    table at ``speed`` [m/s] (zero joint rates)."""
    th = np.radians(normalised_angles_deg(crouch_deg))
    ankle = table.point(start_distance)
    tail = ankle - jumper.links["l1"] * table.tangent
    q0 = np.concatenate([tail, th])
    qd0 = np.concatenate([speed * table.tangent, np.zeros(jumper.n_links)])
    return q0, qd0


@dataclass
class TablePhase:
    """The table phase's OCP and the symbols its results are read with."""

    ocp: OCP
    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    lam: ca.SX
    torques: ca.SX
    table: Table
    normal_force: ca.SX
    cop_moment: ca.SX             # N c [N m]
    friction_power: ca.SX         # [W]
    air_power: ca.SX              # [W]
    joint_power: ca.SX            # [W], one per joint
    energy: ca.SX                 # T + V [J]
    #: the torque generators (ski_ocp.jumper.activation), None with box bounds
    generators: object = None


def build_table_phase(problem: JumperProblem, jumper: Jumper, objective: str | None = None,
                      duration_guess: float | None = None,
                      flight_posture: bool = False,
                      strength_factors: bool = False) -> TablePhase:
    """The table phase as an OCP (docs/MODELLING.md).

    Parameters
    ----------
    problem : JumperProblem
        Its ``table``, ``inrun``, ``controls`` and ``joint_limits`` sections are used.
    jumper : Jumper
        The five-link jumper.
    objective : str, optional
        ``"max-normal-velocity"`` (maximise the CM's velocity normal to the table at the edge,
        v_perp [m/s]), ``"hold-crouch"`` (every joint held: the torques are those that keep
        the posture), or None (no objective term but the torque regulariser: the whole jump
        adds its own).
    duration_guess : float, optional
        Initial guess of the duration [s] (default: the length over the in-run speed).
    flight_posture : bool
        Leave the table in a posture the flight's joint limits admit (theta at most its flight
        bound at the edge): the table phase alone as a first guess of the whole jump.
    strength_factors : bool
        The generators' T0 times their factors, NLP constants of value 1
        (:func:`ski_ocp.jumper.activation.declare_generators`: the twin NLP of the strength
        sensitivities); a held table always has them (``T / f <= T_max``, exact at f = 1).

    Returns
    -------
    TablePhase
    """
    table = table_of(problem)
    ir = problem.inrun
    ocp = OCP(name="table")
    q, qd = declare_states(ocp, jumper.n_links)
    hold = objective == "hold-crouch"
    gens = (declare_generators(ocp, problem, jumper, q, qd, strength_factors=strength_factors)
            if uses_generators(problem) and not hold else None)
    if hold:
        torques = ca.vertcat(*[ocp.algebraic(n, scale=100.0) for n in state_names(jumper)[2]])
        if uses_generators(problem):
            # the torques that hold the posture inside the generators' envelopes (at rest:
            # their isometric torques at the posture); the activations that make them would
            # be four equalities at every point on eight activations driven by piecewise
            # constant rates, more rows than unknowns, so the held table has none and the
            # flight's start free
            n = jumper.n_links
            ones, zeros = ca.DM.ones(n - 1), ca.DM.zeros(n - 1)
            _, t_ext, t_flex, _, _ = strength_of(problem).function(n)(q[2:], qd[2:], ones,
                                                                      zeros)
            anatomical = ca.DM(extensor_signs(n)) * torques
            # each generator's factor f on its T0 (NLP constants, value 1), as in the flight:
            # T <= f T_max written T / f <= T_max, which leaves the envelope's own derivatives
            # as they were (at f = 1 the NLP's numbers are the same to the last bit)
            factors = declare_strength_factors(ocp, joints_of(n))
            f_e = ca.vertcat(*[factors[f"{j}_ext"] for j in joints_of(n)])
            f_f = ca.vertcat(*[factors[f"{j}_flex"] for j in joints_of(n)])
            ocp.subject_to_path(ca.vertcat(t_ext - anatomical / f_e, t_flex + anatomical / f_f),
                                lb=0.0, scale=100.0,
                                name="held inside the generators' envelopes")
    elif gens is not None:
        torques = gens.torques
    else:
        torques = joint_torques(ocp, problem, jumper)
    lam = ocp.algebraic("lam", 2, scale=1000.0)
    slack = ocp.algebraic("gamma_c", 2, scale=1e-3)
    ch = jumper.chain
    nq = ch.nq
    C = constraints(table, q)
    Cq = ca.jacobian(C, q)
    F, MB = aero_loads(jumper, q, qd, ocp=ocp)
    N, Nc = -lam[0], -lam[1]
    tan = table.tangent
    v_slide = qd[0] * tan[0] + qd[1] * tan[1]
    direction = v_slide / ca.sqrt(v_slide ** 2 + FRICTION_SMOOTHING ** 2)
    friction = -table.mu * N * direction * ca.DM(tan)
    Q = ch.generalized_forces(q, F + friction, MB, torques)
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    for i in range(nq):
        ocp.set_der(q[i], qd[i] + ca.mtimes(Cq[:, i].T, slack))
    qdd = ca.vertcat(*[ocp.der(qd[i]) for i in range(nq)])
    ocp.set_implicit(ca.mtimes(M, qdd) + ca.mtimes(Cq.T, lam) + b - Q,
                     scale=(700.0, 700.0, 100.0, 100.0, 100.0, 100.0, 30.0))
    ocp.set_implicit(C, scale=(0.01, 0.01))
    ocp.set_implicit(ca.mtimes(Cq, qd), scale=(0.1, 0.1))
    if hold:
        ocp.set_implicit(ca.vertcat(*[qdd[i] - qdd[2] for i in range(3, nq)]), scale=1.0)
    else:
        theta = joint_constraints(ocp, problem, jumper, q, qd, qdd,
                                  theta_max_deg=problem.joint_limits.table_theta_max_deg)[0]
        if flight_posture:
            ocp.subject_to_final(theta, -np.inf, math.radians(problem.joint_limits.theta_deg[1]),
                                 name="flight's theta at the edge")
            # and the knee nearly straight, as the flight wants it
            ocp.subject_to_final(q[4] - q[3], -np.inf, math.radians(30.0),
                                 name="knee nearly straight at the edge")

    # start: the crouch, sliding at the in-run speed
    q0, qd0 = start_state(jumper, table, ir.speed, ir.start_distance, ir.crouch_deg)
    q0c = ocp.constant("table_q0", nq, q0)
    qd0c = ocp.constant("table_qd0", nq, qd0)
    fixed = range(nq) if not ir.free_crouch else range(3)
    for i in fixed:
        ocp.initial_state(q[i], q0c[i])
    for i in range(nq):
        ocp.initial_state(qd[i], qd0c[i])
    if ir.free_crouch:
        # the crouch free within the table's joint bounds (the path bounds skip t0)
        lim = problem.joint_limits
        theta, sigma, phi, kappa = posture_angles(q, jumper.links)
        ocp.subject_to_initial(ca.vertcat(theta, sigma, phi, kappa),
                               lb=np.radians([lim.theta_deg[0], lim.sigma_deg[0],
                                              lim.phi_deg[0], lim.kappa_deg[0]]),
                               ub=np.radians([lim.table_theta_max_deg, lim.sigma_deg[1],
                                              lim.phi_deg[1], lim.kappa_deg[1]]),
                               name="in-run crouch within bounds")

    # the snow pushes, and only where the ski lies on the table: 0 <= c <= min(tip, edge)
    tail_before_edge = -(q[0] * tan[0] + q[1] * tan[1])
    ocp.subject_to_path(N, lb=0.0, name="normal force", scale=1000.0)
    ocp.subject_to_path(ca.vertcat(Nc, N * jumper.ski_length - Nc,
                                   N * tail_before_edge - Nc),
                        lb=0.0, name="centre of pressure on the ski", scale=1000.0)

    if problem.unloaded_edge() and not hold:
        # torques made by activations cannot jump: the skis leave the table unloaded (N = 0
        # at the edge), and the start holds the crouch (zero joint accelerations); both on
        # the accelerations and the snow's force the states give (boundary rows see states).
        # A posture held to the edge cannot leave unloaded (the rigid jumper's N is its
        # weight less the lift): there the ankle's torque in the air, a plain control, jumps
        qdd_x, lam_x = contact_accelerations(table, jumper, q, qd, gens.torques, F, MB)
        ocp.subject_to_final(-lam_x[0], 0.0, 0.0, scale=1000.0, name="unloaded at the edge")
        ocp.subject_to_initial(qdd_x[3:] - qdd_x[2], 0.0, 0.0, name="crouch held")

    # end: the ankle at the edge
    ankle = jumper.functions["points"](q)[:, jumper.point_names.index("ankle")]
    ocp.subject_to_final(ankle[0], 0.0, 0.0, name="ankle at the edge")
    T_guess = duration_guess or ir.start_distance / ir.speed
    ocp.free_time(0.05, 2.0, init=T_guess, scale=0.25)

    v_cm = ch.com_velocity(q, qd)
    v_normal = v_cm[0] * math.sin(table.gamma) + v_cm[1] * math.cos(table.gamma)
    reg = problem.objective.torque_regularisation
    if hold and ir.free_crouch:
        # the crouch nearest the in-run crouch that can be held to the edge (the posture is
        # constant, so its value at the end is the crouch's)
        th_in = np.radians(normalised_angles_deg(ir.crouch_deg))
        ocp.minimize_mayer(100.0 * ca.sumsqr(ca.diff(q[2:]) - np.diff(th_in)),
                           name="distance from the in-run crouch")
    if objective == "max-normal-velocity":
        ocp.minimize_mayer(-v_normal, name="normal velocity at the edge")
    if gens is not None:
        ocp.minimize_lagrange(gens.regulariser(), name="activations")
    elif reg > 0:
        ocp.minimize_lagrange(reg * ca.sumsqr(torques if hold else
                                              muscle_torques(problem, torques)),
                              name="regulariser")

    # power of each force on the table (constraint forces do no work: scleronomic)
    rel_rates = [qd[3 + k] - qd[2 + k] for k in range(ch.n - 1)]
    joint_power = ca.vertcat(*[torques[k] * rel_rates[k] for k in range(ch.n - 1)])
    friction_power = ca.dot(friction, qd[:2])
    air_power = F[0] * qd[0] + F[1] * qd[1] + MB * qd[2]
    energy = ch.kinetic_energy(q, qd) + ch.potential_energy(q)
    return TablePhase(ocp, q, qd, qdd, lam, torques, table, N, Nc, friction_power, air_power,
                      joint_power, energy, gens)


def contact_accelerations(table: Table, jumper: Jumper, q, qd, torques, F, MB) -> tuple:
    """``(q'', lam)`` of the skis flat on the table at a state, given the joint torques, the
    air's force ``F`` at the tail and moment ``MB``: ``M q'' + Cq^T lam = Q(lam)`` with
    ``Cq q'' = 0`` (the constraints are linear in q), friction ``mu N`` in ``Q`` (N = -lam1)
    against the sliding. The table phase's own equations at a state, solved explicitly (its
    boundary rows see states only)."""
    ch = jumper.chain
    C = constraints(table, q)
    Cq = ca.jacobian(C, q)
    lam = ca.SX.sym("lam", 2)
    tan = table.tangent
    v_slide = qd[0] * tan[0] + qd[1] * tan[1]
    direction = v_slide / ca.sqrt(v_slide ** 2 + FRICTION_SMOOTHING ** 2)
    friction = -table.mu * (-lam[0]) * direction * ca.DM(tan)
    Q = ch.generalized_forces(q, F + friction, MB, torques)
    dQ = ca.jacobian(Q, lam)                         # Q is affine in lam (friction)
    Q0 = ca.substitute(Q, lam, ca.DM.zeros(2))
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    nq = ch.nq
    A = ca.vertcat(ca.horzcat(M, Cq.T - dQ), ca.horzcat(Cq, ca.DM.zeros(2, 2)))
    sol = ca.solve(A, ca.vertcat(Q0 - b, ca.DM.zeros(2)))
    return sol[:nq], sol[nq:]


def table_guess(jumper: Jumper, problem: JumperProblem, n: int = 41) -> dict:
    """A guess for the table phase: the crouch sliding down the table at the in-run speed,
    the ankle reaching the edge, the snow carrying the jumper's weight under its CM."""
    table, ir = table_of(problem), problem.inrun
    q0, qd0 = start_state(jumper, table, ir.speed, ir.start_distance, ir.crouch_deg)
    T = ir.start_distance / ir.speed
    t = np.linspace(0.0, T, n)
    q = q0[:, None] + np.outer(qd0, t)
    q_names, qd_names, u_names = state_names(jumper)
    g = {"t": t, "final_time": T}
    for i, name in enumerate(q_names):
        g[name] = q[i]
        g[qd_names[i]] = np.full(n, qd0[i])
    weight = jumper.total_mass * jumper.links["g"] * math.cos(table.gamma)
    r_cm = np.asarray(jumper.chain.com(q0)).ravel()
    c = float(np.clip((r_cm - q0[:2]) @ table.tangent, 0.1, jumper.ski_length - 0.1))
    g["lam"] = np.column_stack([np.full(n, -weight), np.full(n, -weight * c)])
    for name in u_names:
        g[name] = np.zeros(n)
    if uses_generators(problem) and problem.objective.kind != "hold-crouch" \
            and not problem.inrun.hold_crouch:
        for name in activation_names(JOINT_NAMES):
            g[name] = np.full(n, ACTIVATION_INIT[name.rsplit("_", 1)[1]])
    return g


# -- results ------------------------------------------------------------------------------------
def point_values(sol, ocp: OCP, exprs: dict) -> dict:
    """Expressions in the symbols of ``ocp`` (states, controls, algebraics, der(state),
    constants) evaluated at every point of its solution ``sol`` (t0 and the collocation
    points, as ``sol.t``); vector expressions give (rows, points) arrays."""
    syms, cols = [], []
    for name, var in ocp.variables.items():
        if var.role == "parameter":
            continue
        values = {"state": sol.states, "control": sol.controls,
                  "algebraic": sol.algebraics}[var.role].get(name)
        if values is None:
            continue
        syms.append(var.symbol)
        cols.append(np.asarray(values, dtype=float).reshape(sol.t.size, -1))
    for name, var in ocp.variables.items():
        if var.role == "state" and f"der({name})" in sol.algebraics:
            syms.append(ocp.der(var.symbol))
            cols.append(np.asarray(sol.algebraics[f"der({name})"]).reshape(sol.t.size, -1))
    const_syms = [sym for sym, _ in ocp.constants.values()]
    const_vals = sol.constant_values if const_syms else []
    f = ca.Function("values", [ca.vertcat(*syms), ca.vertcat(*const_syms)],
                    [ca.vertcat(*[ca.vec(e) for e in exprs.values()])])
    data = np.hstack(cols).T
    out = np.array(f.map(sol.t.size)(data, ca.DM(const_vals)).full())
    result, row = {}, 0
    for name, e in exprs.items():
        n = ca.vec(e).numel()
        result[name] = out[row:row + n] if n > 1 else out[row]
        row += n
    return result


@dataclass
class TableResult:
    """The table phase read from a solution: time histories at the solution's points (t0 and
    the collocation points) and the numbers of docs/MODELLING.md."""

    t: np.ndarray
    normal_force: np.ndarray        # N [N]
    centre_of_pressure: np.ndarray  # c [m] along the ski from the tail
    tail_before_edge: np.ndarray    # [m]
    drift_position: np.ndarray      # |C| [m, rad], (2, points)
    drift_velocity: np.ndarray      # |C'| [m/s, rad/s]
    joint_work: dict                # [J] per joint
    friction_work: float            # [J]
    air_work: float                 # [J]
    energy_change: float            # [J]
    numbers: dict

    @property
    def energy_residual(self) -> float:
        """ΔE - (joint work + friction work + air work) [J]."""
        return self.energy_change - (sum(self.joint_work.values()) + self.friction_work
                                     + self.air_work)


JOINT_NAMES = ("ankle", "knee", "hip", "shoulder")


def table_result(sol, tp: TablePhase, jumper: Jumper) -> TableResult:
    """N, c, constraint drift, work of every force and the edge's numbers of a table phase."""
    q, qd = tp.q, tp.qd
    ch = jumper.chain
    C = constraints(tp.table, q)
    tan = tp.table.tangent
    v_cm = ch.com_velocity(q, qd)
    exprs = {"N": tp.normal_force, "Nc": tp.cop_moment,
             "tail": -(q[0] * tan[0] + q[1] * tan[1]),
             "C": C, "Cdot": ca.mtimes(ca.jacobian(C, q), qd),
             "joint_power": tp.joint_power, "friction_power": tp.friction_power,
             "air_power": tp.air_power, "energy": tp.energy, "v_cm": v_cm,
             "H": ch.angular_momentum_about_com(q, qd)}
    v = point_values(sol, tp.ocp, exprs)
    N, Nc = v["N"], v["Nc"]
    weight = jumper.total_mass * jumper.links["g"] * math.cos(tp.table.gamma)
    c = centre_of_pressure(N, Nc, weight)
    work = {name: quadrature(sol, v["joint_power"][k]) for k, name in enumerate(JOINT_NAMES)}
    friction = quadrature(sol, v["friction_power"])
    air = quadrature(sol, v["air_power"])
    dE = float(v["energy"][-1] - v["energy"][0])
    g = tp.table.gamma
    vx, vy = (float(a) for a in v["v_cm"][:, -1])
    interior = slice(1, None)          # t0 is not a collocation point: its N is extrapolated
    numbers = {
        "table_time_s": float(sol.final_time),
        "takeoff_velocity_mps": {"vx": vx, "vy": vy,
                                 "v_normal": vy * math.cos(g) + vx * math.sin(g)},
        "takeoff_angular_momentum_kgm2ps": float(v["H"][-1]),
        "peak_normal_force_bw": float(np.max(N[interior]) / weight),
        "min_normal_force_N": float(np.min(N[interior])),
        "cop_range_m": [float(np.nanmin(c[interior])), float(np.nanmax(c[interior]))],
        "joint_work_table_J": work,
        "friction_work_table_J": friction,
        "air_work_table_J": air,
        "energy_change_table_J": dE,
        "constraint_drift_table": {"position": float(np.max(np.abs(v["C"][:, interior]))),
                                   "velocity": float(np.max(np.abs(v["Cdot"][:, interior])))},
    }
    res = TableResult(sol.t, N, c, v["tail"], np.abs(v["C"]), np.abs(v["Cdot"]), work,
                      friction, air, dE, numbers)
    numbers["energy_balance_residual_table_J"] = res.energy_residual
    return res
