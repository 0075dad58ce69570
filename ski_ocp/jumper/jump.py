"""The whole jump: the take-off on the table, then the flight, optimised together
(docs/MODELLING.md).

Two phases of the multi-phase engine (``ski_ocp.ocp.phases``): ``table`` (the five-link jumper's
skis flat on the table, from the in-run crouch to the ankle at the edge, free duration) and
``flight`` (the optimal flight of the jumper, every point above the table's line behind the
edge and above the hill), the state continuous between them. Objective: the jump distance,
with the torque regulariser over both phases.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ski_ocp.jumper import build
from ski_ocp.jumper.activation import (
    GENERATOR_UNITS,
    fit_activations,
    generator_columns,
    generator_report,
    phase_torques,
    strength_of,
    strength_sensitivity,
    uses_generators,
)
from ski_ocp.jumper.build import JumperSetup
from ski_ocp.jumper.guess import guess_from_flight, perturbed_posture_guess, posture_flight
from ski_ocp.jumper.jump_landing import add_landing, approach, landing_columns, landing_numbers
from ski_ocp.jumper.model import Jumper, posture_angles
from ski_ocp.jumper.schema import JumperProblem
from ski_ocp.jumper.statements import (
    build_optimal,
    flight_power_and_energy,
    ipopt_options,
    posture_rates,
    state_names,
    transcription_of,
)
from ski_ocp.jumper.table import (
    JOINT_NAMES,
    build_table_phase,
    centre_of_pressure,
    point_values,
    start_state,
    table_guess,
    table_result,
)
from ski_ocp.jumper.tables import (
    hill_table,
    jumper_columns,
    summary_of,
    units_of,
    wind_summary,
)
from ski_ocp.jumper.takeoffs import Takeoff
from ski_ocp.ocp.accuracy import reintegrated_interval_ends
from ski_ocp.ocp.continuation import Continuation
from ski_ocp.ocp.dae import cumulative_quadrature, quadrature
from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseOCP, MultiPhaseSolution
from ski_ocp.results.record import RunResult
from ski_ocp.results.tables import csv_text


def sampled_guess(sol, n: int = 2001) -> dict:
    """A solution as time samples of its states and controls (a guess for another NLP: a
    Solution of the same mesh would be taken as its raw scaled unknowns, and NLPs built for
    other guesses scale the duration differently)."""
    t = np.linspace(0.0, sol.final_time, n)
    names = [k for k in (*sol.states, *sol.controls, *sol.algebraics) if not k.startswith("der(")]
    return {"t": t, "final_time": sol.final_time,
            **{k: np.asarray(sol.sample(k, t)).reshape(n, -1) for k in names}}


def takeoff_block(jumper: Jumper, q, qd, table=None, activations=None) -> dict:
    """A ``takeoff:`` block of a problem file from a state at the edge: the ankle's position
    [m], the CM velocity (vx, vy) [m/s], the absolute angles [deg] and each link's angular
    rate [rad/s], the table it left (``{angle_deg, length, mu}``) if any, and the torque
    generators' activations (``{<joint>_<ext|flex>: a}``) if any."""
    q, qd = np.asarray(q, dtype=float).ravel(), np.asarray(qd, dtype=float).ravel()
    v_cm = np.asarray(jumper.chain.com_velocity(q, qd), dtype=float).ravel()
    ankle = jumper.points(q)["ankle"]
    block = {"vx": float(v_cm[0]), "vy": float(v_cm[1]),
             "angles_deg": [float(a) for a in np.degrees(q[2:])],
             "omega": [float(w) for w in qd[2:]],
             "position": [float(ankle[0]), float(ankle[1])]}
    if table is not None:
        block["table"] = dict(table)
    if activations:
        block["activations"] = {k: float(v) for k, v in activations.items()}
    return block


def activations_at_end(sol) -> dict:
    """The activations ``{<joint>_<ext|flex>: a}`` at the end of a phase with generators
    ({} without)."""
    return {name[2:]: float(np.ravel(sol.states[name])[-1]) for name in sol.states
            if name.startswith("a_")}


def takeoff_of_block(block: dict) -> Takeoff:
    """The :class:`Takeoff` of a ``takeoff:`` block."""
    return Takeoff(block["vx"], block["vy"], tuple(block["angles_deg"]), tuple(block["omega"]),
                   tuple(block["position"]))


def _state_at_end(sol, jumper):
    q_names, qd_names, _ = state_names(jumper)
    q = np.array([np.ravel(sol.states[n])[-1] for n in q_names])
    qd = np.array([np.ravel(sol.states[n])[-1] for n in qd_names])
    return q, qd


class WholeJump:
    """The whole-jump problem of one problem file: both phases built once; solved again with
    other constants (in-run speed, wind) from a neighbour's solution (a sweep). Built from a
    :class:`~ski_ocp.jumper.build.JumperSetup` (or a validated problem, whose setup it
    builds)."""

    def __init__(self, setup):
        setup = build.setup_of(setup)
        problem = setup.problem
        self.setup, self.problem = setup, problem
        self.jumper, self.hill = setup.jumper, setup.hill
        self.table = setup.table
        self.weight_on_table = (self.jumper.total_mass * self.jumper.links["g"]
                                * math.cos(self.table.gamma))
        spec = problem.table
        self.hold = problem.inrun.hold_crouch
        self.tp = build_table_phase(problem, self.jumper,
                                    objective="hold-crouch" if self.hold else None)
        #: the torque generators (None: box bounds)
        self.strength = strength_of(problem) if uses_generators(problem) else None
        self.table_block = {"angle_deg": spec.angle_deg, "length": spec.length, "mu": spec.mu}
        self._guess, self._tf = None, 3.5
        #: Ipopt's wall time [s] of every solve so far (the first guess's table phase, then
        #: each whole-jump solve)
        self.solve_seconds: list[float] = []
        self._guess = self._first_guess()
        flight = build_optimal(problem, self.jumper, self.hill, None, self._tf, table=spec)
        self.flight = flight
        tr = transcription_of(problem)
        self.mp = MultiPhaseOCP()
        self.mp.add_phase("table", self.tp.ocp, transcription=tr, intervals=spec.intervals)
        self.mp.add_phase("flight", flight.ocp, transcription=tr,
                          intervals=problem.transcription.intervals)
        self.mp.link("table", "flight")
        add_landing(self, tr)       # the landing phase, if the problem has it
        self.nlp = MultiPhaseNLP(self.mp)

    def _first_guess(self) -> dict:
        """The table phase alone, maximising the velocity normal to the table at the edge
        (leaving in a posture the flight admits), then the flight from its edge state steered
        to Table 3's posture (a forward simulation, no NLP): the flight's own optimum from that
        edge state costs hundreds of iterations to a poor local optimum and does not give a
        better whole jump (docs/BENCH.md, "The whole jump's first guess")."""
        problem, jumper = self.problem, self.jumper
        tr = transcription_of(problem)
        if problem.inrun.hold_crouch:
            tp = build_table_phase(problem, jumper, objective="hold-crouch")
        else:
            tp = build_table_phase(problem, jumper, objective="max-normal-velocity",
                                   flight_posture=True)
        nlp = CollocationNLP(tp.ocp, tr, intervals=problem.table.intervals)
        sol_t = nlp.solve(guess=table_guess(jumper, problem), solver_options=ipopt_options(problem))
        self.solve_seconds.append(sol_t.timings["solve_s"])
        q, qd = _state_at_end(sol_t, jumper)
        takeoff = takeoff_of_block(takeoff_block(jumper, q, qd))
        rigid = posture_flight(jumper, self.hill, takeoff, problem.simulation_t_max)
        self._tf = rigid.flight_time if rigid.success else 3.5
        flight_guess = guess_from_flight(jumper, rigid)
        if uses_generators(problem):
            # the activations that make the steered flight's torques (the ankle's is a plain
            # control in the air)
            flight_guess.update(fit_activations(strength_of(problem), rigid.q, rigid.qd,
                                                rigid.torques))
        table_label = ("table phase alone holding the crouch" if problem.inrun.hold_crouch
                       else "table phase alone maximising the take-off's normal velocity")
        flight_label = (f"{rigid.flight_time:.2f} s" if rigid.success
                        else "not landed: 3.5 s assumed")
        self.guess_label = (f"{table_label} ({sol_t.status}), then the flight from its edge "
                            f"state steered to Table 3's posture ({flight_label})")
        return {"table": sampled_guess(sol_t), "flight": flight_guess}

    def constants(self, speed: float | None = None, wind=None) -> dict:
        """NLP constants for another in-run speed [m/s] or wind (a ``WindField`` with the built
        one's stations)."""
        ir = self.problem.inrun
        q0, qd0 = start_state(self.jumper, self.table, ir.speed if speed is None else speed,
                              ir.start_distance, ir.crouch_deg)
        out = {"table_q0": q0, "table_qd0": qd0}
        if wind is not None:
            out["wind"] = wind.values
        return out

    def strength_nlp(self) -> MultiPhaseNLP | None:
        """The whole jump's NLP again with each generator's T0 times its factor, an NLP
        constant of value 1 (``strength_<joint>_<ext|flex>``): the same unknowns and rows as
        :attr:`nlp`, which is solved without them (their product changes the Jacobian's last
        bit; :func:`~ski_ocp.jumper.activation.declare_generators`), built on first use to
        evaluate the strength sensitivities at a solution. None without generators or with a
        landing phase (its generators have no factors)."""
        if self.strength is None or self.landing is not None:
            return None
        if getattr(self, "_strength_nlp", None) is None:
            problem, spec = self.problem, self.problem.table
            tp = build_table_phase(problem, self.jumper,
                                   objective="hold-crouch" if self.hold else None,
                                   strength_factors=True)
            flight = build_optimal(problem, self.jumper, self.hill, None, self._tf, table=spec,
                                   strength_factors=True)
            tr = transcription_of(problem)
            mp = MultiPhaseOCP()
            mp.add_phase("table", tp.ocp, transcription=tr, intervals=spec.intervals)
            mp.add_phase("flight", flight.ocp, transcription=tr,
                         intervals=problem.transcription.intervals)
            mp.link("table", "flight")
            self._strength_nlp = MultiPhaseNLP(mp)
        return self._strength_nlp

    def solve(self, guess=None, constants=None, progress=None):
        """Solve; ``guess`` None starts from the first guess (table alone, rigid flight)."""
        problem = self.problem
        sol = self.nlp.solve(guess=self._guess if guess is None else guess,
                             solver_options=ipopt_options(problem), jit=problem.solver.jit,
                             callback=progress, constants=constants)
        self.solve_seconds.append(sol.timings["solve_s"])
        return sol


# -- results ------------------------------------------------------------------------------------
def _energy_balance_flight(sol, flight, jumper) -> dict:
    """Joint work and air work of the flight against its change of energy [J]."""
    ocp, q, qd, torques = flight.ocp, flight.q, flight.qd, flight.torques
    ch = jumper.chain
    F_MB = jumper.aero_expressions(q, qd)
    rel = [qd[3 + k] - qd[2 + k] for k in range(ch.n - 1)]
    exprs = {"joint": ca.vertcat(*[torques[k] * rel[k] for k in range(ch.n - 1)]),
             "air": F_MB["Fx"] * qd[0] + F_MB["Fy"] * qd[1] + F_MB["MB"] * qd[2],
             "energy": ch.kinetic_energy(q, qd) + ch.potential_energy(q)}
    v = point_values(sol, ocp, exprs)
    work = {name: quadrature(sol, v["joint"][k]) for k, name in enumerate(JOINT_NAMES)}
    air = quadrature(sol, v["air"])
    dE = float(v["energy"][-1] - v["energy"][0])
    return {"joint_work_flight_J": work, "air_work_flight_J": air, "energy_change_flight_J": dE,
            "residual": dE - sum(work.values()) - air}


@dataclass
class IntervalEnergy:
    """A flight's energy balance interval by interval (docs/MODELLING.md, "Energy balances"):
    per mesh interval, the change of kinetic plus potential energy ``energy_change``, the work
    of the joint torques and the air ``work`` (the Radau weights on the collocation points,
    what the transcription integrates) and their difference ``residual``, all [J]; and
    ``collocation_error``: the interval's end energy less the energy its re-integration from
    the same start with the same controls reaches (the collocation error of the energy), and
    ``t`` [s] each interval's start."""
    t: np.ndarray
    energy_change: np.ndarray
    work: np.ndarray
    residual: np.ndarray
    collocation_error: np.ndarray


def flight_energy_by_interval(sol, flight, jumper) -> IntervalEnergy:
    """The energy balance of a flight's solution (a phase of a whole jump, an optimal or a
    rigid flight: ``flight`` its statement) interval by interval, beside the collocation
    error of the energy. The residual of the whole flight (the sum) is as large as the
    collocation error where the mesh does not resolve the motion, and falls with the mesh at
    the transcription's order where the motion is smooth."""
    ocp, q, qd, torques = flight.ocp, flight.q, flight.qd, flight.torques
    F_MB = jumper.aero_expressions(q, qd)
    power, energy = flight_power_and_energy(jumper, q, qd, torques,
                                            (F_MB["Fx"], F_MB["Fy"]), F_MB["MB"])
    v = point_values(sol, ocp, {"power": power, "energy": energy})
    s = len(sol.transcription.state_points)
    E_nodes = np.concatenate([[v["energy"][0]], v["energy"][s::s]])
    dE = np.diff(E_nodes)
    work = np.diff(cumulative_quadrature(sol, v["power"]))
    ends = reintegrated_interval_ends(sol)
    x = sol.nlp.canon.x
    E_fun = ca.Function("energy", [x], [energy]).map(ends.solution.shape[1])
    error = (np.ravel(E_fun(ends.solution).full()) - np.ravel(E_fun(ends.integrated).full()))
    t = sol.final_time * sol.mesh.breakpoints[:-1]
    return IntervalEnergy(t, dE, work, dE - work, error)


def table_clearance_between_points(sol, jumper, gamma, n: int = 2001) -> float:
    """Smallest height of any point behind the edge above the table's line [m] on a fine
    time grid of the flight's first second (between the collocation points too)."""
    t = np.linspace(0.0, min(1.0, sol.final_time), n)
    q_names = state_names(jumper)[0]
    Q = np.vstack([np.ravel(sol.sample(name, t)) for name in q_names])
    P = np.array(jumper.functions["points"].map(n)(Q).full())     # 2 x (points n)
    x, y = P[0], P[1]
    behind = x <= 0
    if not behind.any():
        return float("nan")
    normal = x * math.sin(gamma) + y * math.cos(gamma)
    return float(normal[behind].min())


def active_bounds(sol, problem: JumperProblem, jumper: Jumper, q, qd, torques, ocp,
                  on_table: bool) -> list:
    """The bounds that bind in a phase: torques at their bounds, joint angles and rates at
    their limits (within 1e-4 of the range) at any of the phase's points."""
    c, lim = problem.controls, problem.joint_limits
    names = state_names(jumper)[2]
    bounds = {"Ta": c.ankle_torque, "Tk": c.knee_torque, "Th": c.hip_torque,
              "Ts": c.shoulder_torque}
    out = []
    for k, name in enumerate(names):
        b = bounds[name]
        values = np.ravel(sol.controls.get(name, sol.algebraics.get(name, np.zeros(1))))
        tol = 1e-4 * (b.ub - b.lb)
        if np.any(values >= b.ub - tol) or np.any(values <= b.lb + tol):
            out.append(f"{name} torque")
    theta, sigma, phi, kappa = posture_angles(q, jumper.links)
    rates = posture_rates(jumper, q, qd)
    theta_hi = lim.table_theta_max_deg if on_table else lim.theta_deg[1]
    limits = {"theta": (theta, (lim.theta_deg[0], theta_hi)), "sigma": (sigma, lim.sigma_deg),
              "phi": (phi, lim.phi_deg), "kappa": (kappa, lim.kappa_deg)}
    exprs = {name: e for name, (e, _) in limits.items()}
    exprs["rates"] = rates
    v = point_values(sol, ocp, exprs)
    for name, (_, (lo, hi)) in limits.items():
        vals = np.degrees(v[name][1:])
        if np.any(vals >= hi - 1e-4 * (hi - lo)) or np.any(vals <= lo + 1e-4 * (hi - lo)):
            out.append(f"{name} limit")
    rate_lim = [lim.rate_limit] * 3 + [lim.knee_rate_limit]
    for k, name in enumerate(("theta", "sigma", "phi", "kappa")):
        if np.any(np.abs(v["rates"][k][1:]) >= rate_lim[k] * (1 - 1e-4)):
            out.append(f"{name} rate")
    return out


def jump_numbers(wj: WholeJump, sol, jumper=None) -> dict:
    """The whole jump's numbers (docs/MODELLING.md) from its solution; ``jumper`` (default the
    one ``wj`` was built with) is the jumper in the point's own wind: a sweep's chain keeps
    one WholeJump while the wind's values (NLP constants) change, and a Jumper carries its
    wind in its aerodynamic functions."""
    jumper, problem = jumper or wj.jumper, wj.problem
    sol_t, sol_f = sol.phase("table"), sol.phase("flight")
    res_t = table_result(sol_t, wj.tp, jumper)
    ef = _energy_balance_flight(sol_f, wj.flight, jumper)
    q_t, qd_t = _state_at_end(sol_t, jumper)
    q_f, qd_f = _state_at_end(sol_f, jumper)
    x_ankle = float(jumper.points(q_f)["ankle"][0])
    n = dict(res_t.numbers)
    n.update({
        "distance_m": float(wj.hill.jump_distance(x_ankle)),
        "flight_time_s": float(sol_f.final_time),
        # the landing of the optimal flight (the ankle on the snow, skis flat)
        "touch_point": ("ankle (skis flat)" if wj.flight.kind == "optimal"
                        else wj.flight.touch_point),
        "ski_angle_to_slope_deg": float(np.degrees(q_f[2] - math.atan(wj.hill.slope(x_ankle)))),
        "energy_balance_residual_J": {"table": res_t.energy_residual, "flight": ef["residual"]},
        "joint_work_flight_J": ef["joint_work_flight_J"],
        "air_work_flight_J": ef["air_work_flight_J"],
        "energy_change_flight_J": ef["energy_change_flight_J"],
        "takeoff_state": takeoff_block(jumper, q_t, qd_t, wj.table_block,
                                       activations_at_end(sol_t)),
        "table_clearance_min_m": table_clearance_between_points(sol_f, jumper, wj.table.gamma),
        "active_bounds": {
            "table": [] if wj.hold else active_bounds(sol_t, problem, jumper, wj.tp.q, wj.tp.qd,
                                                      wj.tp.torques, wj.tp.ocp, True),
            "flight": active_bounds(sol_f, problem, jumper, wj.flight.q, wj.flight.qd,
                                    wj.flight.torques, wj.flight.ocp, False)},
        "touchdown_approach": approach(wj, sol_f, jumper),
    })
    if wj.landing is not None:
        n["landing"] = landing_numbers(wj, sol)
    return n


def jump_columns(wj: WholeJump, sol, n_table: int = 101, n_flight: int = 401,
                 jumper=None) -> dict:
    """Trajectory columns over both phases (absolute time; ``on_table`` 1 on the table), with
    the snow's normal force N [N] and centre of pressure c [m] (NaN in the air); ``jumper``
    as for :func:`jump_numbers`."""
    jumper = jumper or wj.jumper
    q_names, qd_names, u_names = state_names(jumper)
    parts = []
    for name, n in (("table", n_table), ("flight", n_flight)):
        ph = sol.phase(name)
        info = sol.phase_info(name)
        t = np.linspace(0.0, ph.final_time, n)
        if name == "flight":
            t = t[1:]        # the edge is the table's last row
        q = np.vstack([np.ravel(ph.sample(k, t)) for k in q_names])
        qd = np.vstack([np.ravel(ph.sample(k, t)) for k in qd_names])
        strength = wj.strength
        acts = {k: np.ravel(ph.sample(k, t)) for k in ph.states if k.startswith("a_")}
        T = phase_torques(ph, t, q, qd, acts, strength, u_names)
        cols = jumper_columns(jumper, info.start + t, q, qd, T)
        if strength is not None:
            cols.update(generator_columns(strength, q, qd, T, acts, jumper.n_links))
        cols["on_table"] = np.full(t.size, 1.0 if name == "table" else 0.0)
        if name == "table":
            lam = np.asarray(ph.sample("lam", t)).reshape(t.size, -1)
            cols["N"] = -lam[:, 0]
            cols["c"] = centre_of_pressure(-lam[:, 0], -lam[:, 1], wj.weight_on_table)
        else:
            cols["N"] = np.full(t.size, np.nan)
            cols["c"] = np.full(t.size, np.nan)
        parts.append(cols)
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


@dataclass
class JumpSolve:
    """A solved whole jump: the built problem, its solution and its numbers
    (docs/MODELLING.md)."""
    whole_jump: WholeJump
    solution: object
    numbers: dict


@dataclass
class BestStart:
    """The better of a whole jump's starts: its solution, its guess's label and every start's
    outcome (guess, status, objective)."""
    solution: object
    label: str
    starts: list


def solve_jump(setup: JumperSetup, progress=None) -> JumpSolve:
    """Build and solve the whole jump of a setup."""
    t0 = time.perf_counter()
    wj = WholeJump(setup)
    best = best_start(wj, progress=progress)
    sol, label, starts = best.solution, best.label, best.starts
    numbers = {"status": sol.status, "success": bool(sol.success), "objective": sol.objective,
               "objective_terms": sol.objective_terms, "iterations": sol.iterations,
               "constraint_violation": sol.constraint_violation,
               # every Ipopt solve of the command: the guesses' and each start's
               "solve_time_s": float(sum(wj.solve_seconds)),
               "solve_time_final_s": sol.timings.get("solve_s"),
               "build_time_s": sol.timings.get("build_s"),
               "guess_used": label, "starts": starts}
    numbers.update(jump_numbers(wj, sol))
    numbers["wall_time_s"] = time.perf_counter() - t0
    return JumpSolve(wj, sol, numbers)


def best_start(wj: WholeJump, progress=None, constants=None) -> BestStart:
    """Solve from the first guess and, with ``guess.multistart`` > 1, also from the optimum
    of the same jump on a coarser mesh (the same setup: only the mesh differs), then from
    ``solver.starts - 1`` perturbed flight postures (:func:`perturbed_start`); the best
    is kept and every start reported."""
    problem = wj.problem
    sol = wj.solve(progress=progress, constants=constants)
    label = wj.guess_label
    starts = [_start_record(wj, label, sol)]
    if problem.guess.multistart > 1:
        # a second start: the optimum of the same jump on a mesh a third as fine
        coarse = problem.model_copy(deep=True)
        coarse.transcription.intervals = max(10, problem.transcription.intervals // 3)
        coarse.table.intervals = max(5, problem.table.intervals // 2)
        wc = WholeJump(replace(wj.setup, problem=coarse))
        sol_c = wc.solve(constants=constants)
        wj.solve_seconds += wc.solve_seconds
        label_c = (f"the optimum on {coarse.transcription.intervals} + "
                   f"{coarse.table.intervals} intervals ({sol_c.status})")
        if sol_c.success:
            guess = {name: sampled_guess(sol_c.phase(name)) for name in wj.mp.phase_names}
            sol2 = wj.solve(guess=guess, progress=progress, constants=constants)
            starts.append(_start_record(wj, label_c, sol2))
            if sol2.success and (not sol.success or sol2.objective
                                 < sol.objective - 1e-7 * abs(sol.objective)):
                sol, label = sol2, label_c
        else:
            # reported too: a start whose coarse stage did not converge was tried
            starts.append({"guess": label_c, "status": f"not started: the coarse stage "
                           f"stopped ({sol_c.status})", "objective": None,
                           "distance_m": None})
    for k in range(1, problem.solver.starts):
        label_k, guess_k = perturbed_start(wj, k)
        sol_k = wj.solve(guess=guess_k, progress=progress, constants=constants)
        starts.append(_start_record(wj, label_k, sol_k))
        if sol_k.success and (not sol.success or sol_k.objective
                              < sol.objective - 1e-7 * abs(sol.objective)):
            sol, label = sol_k, label_k
    return BestStart(sol, label, starts)


def _start_record(wj: WholeJump, label: str, sol) -> dict:
    """One start's outcome: its guess, status, objective and jump distance [m] (None if the
    solver did not converge)."""
    distance = None
    if sol.success:
        q, _ = _state_at_end(sol.phase("flight"), wj.jumper)
        distance = float(wj.hill.jump_distance(float(wj.jumper.points(q)["ankle"][0])))
    return {"guess": label, "status": sol.status,
            "objective": sol.objective if sol.success else None, "distance_m": distance}


def perturbed_start(wj: WholeJump, k: int) -> tuple:
    """(label, guess) of start ``k`` >= 1 of ``solver.starts``: the first guess's table phase,
    then the flight from its edge state steered to a perturbed posture at a perturbed rate
    (:func:`~ski_ocp.jumper.guess.perturbed_posture_guess`)."""
    table = wj._guess["table"]
    q_names, qd_names, _ = state_names(wj.jumper)
    q = np.array([np.ravel(table[n])[-1] for n in q_names])
    qd = np.array([np.ravel(table[n])[-1] for n in qd_names])
    edge = takeoff_of_block(takeoff_block(wj.jumper, q, qd))
    label, fl = perturbed_posture_guess(wj.jumper, wj.hill, edge, wj.problem, k)
    return (f"the first guess's table phase, then the {label}",
            {"table": table, "flight": guess_from_flight(wj.jumper, fl)})


# -- tasks --------------------------------------------------------------------------------------
def jump_task(problem: JumperProblem, progress=None):
    """``task: jump``: the whole jump (table, then flight) optimised together."""
    solved = solve_jump(build.build_setup(problem), progress)
    wj, sol = solved.whole_jump, solved.solution
    summary = summary_of(problem, **solved.numbers)
    if not sol.success:
        summary["status_message"] = f"the solver stopped: {sol.status}"
    cols = jump_columns(wj, sol)
    summary.update(wind_summary(wj.setup, cols))
    units = {**units_of(wj.jumper), **PHASE_UNITS}
    if wj.strength is not None:
        summary["strength"] = strength_summary(wj, sol)
        units.update(GENERATOR_UNITS)
    tables = {"hill.csv": hill_table(wj.hill)}
    if wj.landing is not None:
        tables["landing.csv"] = landing_columns(wj, sol)
    return RunResult("jumper", problem.task, bool(sol.success), summary, cols, units,
                     tables=tables, solution=sol)


def strength_summary(wj: WholeJump, sol, n_table: int = 201, n_flight: int = 801) -> dict:
    """The generators' numbers of a whole jump (docs/MODELLING.md, "Torque generators"): the
    strength scale, per phase and generator the largest share of its available torque used
    and when it runs at 95 % or more, the joint powers and the summed peak power, and the
    generator that limits the take-off, sampled on a fine grid of each phase; and what 10 %
    more strength of each generator and joint is worth in metres of distance
    (``sensitivity_m_per_10pct``: the envelope theorem at the optimum, one gradient,
    :func:`~ski_ocp.jumper.activation.strength_sensitivity`)."""
    cols = jump_columns(wj, sol, n_table, n_flight)
    on_table = cols["on_table"] > 0.5
    # the edge (the table's last row) counts in the table phase
    report = generator_report(cols["t"], cols, {"table": on_table, "flight": ~on_table},
                              wj.jumper.n_links)
    return {"model": "generators", "scale": wj.strength.scale, **report,
            "sensitivity_m_per_10pct": (None if wj.strength_nlp() is None else
                                        strength_sensitivity(sol, "distance_m",
                                                             wj.strength_nlp()))}


PHASE_UNITS = {"on_table": "1 on the table, 0 in the air", "N": "N (snow's normal force)",
               "c": "m (centre of pressure along the ski from the tail)"}


def table_task(problem: JumperProblem, progress=None):
    """``task: table``: the table phase alone, maximising the velocity normal to the table at
    the edge (``objective.kind: max-normal-velocity``) or holding the crouch
    (``hold-crouch``)."""
    t0 = time.perf_counter()
    jumper = build.build_setup(problem).jumper
    tp = build_table_phase(problem, jumper, objective=problem.objective.kind)
    nlp = CollocationNLP(tp.ocp, transcription_of(problem), intervals=problem.table.intervals)
    sol = nlp.solve(guess=table_guess(jumper, problem), solver_options=ipopt_options(problem),
                    callback=progress)
    res = table_result(sol, tp, jumper)
    q, qd = _state_at_end(sol, jumper)
    spec = problem.table
    numbers = {"status": sol.status, "success": bool(sol.success), "objective": sol.objective,
               "objective_terms": sol.objective_terms, "iterations": sol.iterations,
               "constraint_violation": sol.constraint_violation,
               "solve_time_s": sol.timings.get("solve_s"),
               "build_time_s": sol.timings.get("build_s"), **res.numbers,
               "energy_balance_residual_J": {"table": res.energy_residual},
               "takeoff_state": takeoff_block(jumper, q, qd, {"angle_deg": spec.angle_deg,
                                                              "length": spec.length,
                                                              "mu": spec.mu},
                                              activations_at_end(sol)),
               "wall_time_s": time.perf_counter() - t0}
    if problem.objective.kind != "hold-crouch":
        numbers["active_bounds"] = {"table": active_bounds(sol, problem, jumper, tp.q, tp.qd,
                                                           tp.torques, tp.ocp, True)}
    t = np.linspace(0.0, sol.final_time, 201)
    q_names, qd_names, u_names = state_names(jumper)
    q = np.vstack([np.ravel(sol.sample(k, t)) for k in q_names])
    qd = np.vstack([np.ravel(sol.sample(k, t)) for k in qd_names])
    strength = strength_of(problem) if uses_generators(problem) else None
    acts = {k: np.ravel(sol.sample(k, t)) for k in sol.states if k.startswith("a_")}
    T = phase_torques(sol, t, q, qd, acts, strength, u_names)
    cols = jumper_columns(jumper, t, q, qd, T)
    units = {**units_of(jumper), **PHASE_UNITS}
    if strength is not None:
        cols.update(generator_columns(strength, q, qd, T, acts, jumper.n_links))
        numbers["strength"] = {"model": "generators", "scale": strength.scale,
                               **generator_report(t, cols, {"table": np.ones(t.size, bool)})}
        units.update(GENERATOR_UNITS)
    lam = np.asarray(sol.sample("lam", t)).reshape(t.size, -1)
    cols["on_table"] = np.ones(t.size)
    cols["N"] = -lam[:, 0]
    weight = jumper.total_mass * jumper.links["g"] * math.cos(tp.table.gamma)
    cols["c"] = centre_of_pressure(cols["N"], -lam[:, 1], weight)
    return RunResult("jumper", problem.task, bool(sol.success), summary_of(problem, **numbers),
                     cols, units, solution=sol)


# -- sweeps -------------------------------------------------------------------------------------
JUMP_POINT_FIELDS = ("distance_m", "flight_time_s", "table_time_s", "objective",
                     "objective_terms", "constraint_violation", "takeoff_velocity_mps",
                     "takeoff_angular_momentum_kgm2ps", "peak_normal_force_bw",
                     "min_normal_force_N", "cop_range_m", "joint_work_table_J",
                     "energy_balance_residual_J", "table_clearance_min_m", "active_bounds",
                     "takeoff_state", "touchdown_approach", "landing")


def _jump_signature(data: dict) -> str:
    """What the whole jump's NLP depends on: all but the in-run speed and the wind's values
    (its NLP constants); the wind's station positions are part of the NLP."""
    rest = {k: v for k, v in data.items() if k not in ("name", "description", "sweep", "wind")}
    rest["inrun"] = {k: v for k, v in (data.get("inrun") or {}).items() if k != "speed"}
    stations = (data.get("wind") or {}).get("stations")
    rest["wind_stations_x"] = None if stations is None else [s["x"] for s in stations]
    return json.dumps(rest, sort_keys=True)


class JumpChain:
    """Solves whole jumps along a sweep's chain: one built WholeJump while only the in-run
    speed or the wind's values vary (NLP constants), each point continued from its converged
    neighbour along the path of those constants (``ocp/continuation.py``, docs/CONTINUATION.md,
    "Whole jumps"): a prediction (``predictor``: 'auto', 'tangent', 'secant', 'zeroth-order')
    corrected by Newton's method on the KKT equations of an active set where it is accepted
    (``corrector='newton'``), else by Ipopt from the predicted primal point (mu_init 1e-9);
    ``predictor='none'``: Ipopt from the neighbour's primal point (mu_init 1e-6), the
    behaviour before. A cold point is the problem's own multi-start (:func:`best_start`)."""

    def __init__(self, predictor: str = "auto", corrector: str = "newton"):
        self.wj, self.signature = None, None
        self._point = (None, None)      # (problem, setup) of the last point attempted
        self.predictor, self.corrector = predictor, corrector
        self.continuation = None

    def guess_from_csv(self, path):
        """No warm start from a saved trajectory: a resumed chain starts cold."""
        del path
        return None

    def _whole_jump(self, setup, sig, cold: bool = False) -> WholeJump:
        """The chain's WholeJump (and its continuation), built again for a cold point (its
        first guess is the point's own, as ``ski-ocp solve`` makes it) and where the NLP
        differs."""
        if cold or sig != self.signature or self.wj is None:
            self.wj, self.signature = WholeJump(setup), sig
            problem = setup.problem
            self.continuation = None if self.predictor == "none" else Continuation(
                self.wj.nlp, ipopt_options(problem), jit=problem.solver.jit,
                predictor=self.predictor, corrector=self.corrector, ipopt_start="primal")
        return self.wj

    def attempt(self, problem, data, guess, label):
        """One solve; returns (solution | None, attempt record, numbers)."""
        t0, c0 = time.perf_counter(), time.process_time()
        setup = self._setup_of(problem)
        sig = _jump_signature(data)
        if guess is None or sig != self.signature or self.wj is None:
            guess, label = None, "cold"
        wj = self._whole_jump(setup, sig, cold=label == "cold")
        constants = wj.constants(speed=problem.inrun.speed, wind=setup.wind)
        step, cold_label = None, None
        if label == "cold":
            wj.problem = problem
            best = best_start(wj, constants=constants)
            sol, cold_label = best.solution, best.label
        elif (self.continuation is not None and isinstance(guess, MultiPhaseSolution)
              and guess.nlp is wj.nlp and guess.success):
            cont = self.continuation
            sol, step = cont.step(guess, cont.constants_vector(constants))
            if sol is None:     # the chain's cold attempt follows
                sol = guess
        else:
            sol = wj.solve(guess=guess, constants=constants)
        wj.problem = problem
        rec = {"start": label, "status": sol.status, "success": bool(sol.success),
               "iterations": int(sol.iterations), "solve_time_s": time.perf_counter() - t0,
               "solve_cpu_s": time.process_time() - c0,
               "guess_used": cold_label if label == "cold" else
               "warm start from the neighbouring whole jump"}
        if step is not None:
            failed = step.record_into(rec)
            rec["guess_used"] = (f"{step.predictor} prediction from the neighbouring whole "
                                 "jump")
            if failed:
                return None, rec, None
        else:
            rec["method"] = "ipopt-cold" if label == "cold" else "ipopt-warm (neighbour)"
        if not sol.success:
            rec["reason"] = f"the solver stopped: {sol.status}"
        return sol, rec, None

    def _setup_of(self, problem) -> JumperSetup:
        """The point's setup, built once for its attempts and its finish."""
        if self._point[0] is not problem:
            self._point = (problem, build.build_setup(problem))
        return self._point[1]

    def finish(self, problem, sol, nums):
        """The point's numbers and trajectory text."""
        del nums
        setup = self._setup_of(problem)       # the point's own wind, not the chain's first
        numbers = jump_numbers(self.wj, sol, setup.jumper)
        # the objective too: the sweep's branch check compares the chain's ends by it
        numbers.update(objective=sol.objective, objective_terms=sol.objective_terms,
                       constraint_violation=sol.constraint_violation)
        out = {k: numbers[k] for k in JUMP_POINT_FIELDS if k in numbers}
        cols = jump_columns(self.wj, sol, jumper=setup.jumper)
        out.update(wind_summary(setup, cols))
        return out, csv_text(cols)
