"""The whole jump's landing (docs/MODELLING.md, "Landing"): a third phase ``landing`` after the
flight, joined to it by the skis' plastic impact at touchdown (a map linkage of the
multi-phase engine, docs/PHASES.md), the skis sliding on the profile while the legs absorb
the landing; and its numbers, its trajectory table and the approach to the touchdown.

:func:`add_landing` is the hook :class:`~ski_ocp.jumper.jump.WholeJump` calls once its table
and flight phases are linked. The landing's joint torques come from the same torque model as
the rest of the whole jump (:func:`landing_torque_model`): the box bounds of ``controls`` or,
with ``strength.model: generators``, the torque generators with activation states
(``ski_ocp.jumper.strength``), through the one statement of
:func:`~ski_ocp.jumper.landing.landing_phase`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np

from ski_ocp.jumper.activation import (
    generator_columns,
    phase_torques,
    strength_of,
    uses_generators,
)
from ski_ocp.jumper.landing import (
    LandingPhase,
    SnowContact,
    impact_map,
    landing_guess,
    landing_phase,
    landing_result,
    touchdown_state,
)
from ski_ocp.jumper.model import posture_angles
from ski_ocp.jumper.schema import landing_phase_on
from ski_ocp.jumper.statements import aero_loads, state_names
from ski_ocp.jumper.tables import jumper_columns

#: Collocation intervals of the landing phase (its transcription is the whole jump's).
LANDING_INTERVALS = 15
#: Bounds of the landing phase's duration [s].
LANDING_DURATION = (0.15, 1.0)
#: Weight of the landing's torque effort [1/(N^2 m^2 s)]: the stand-alone landing's. With the
#: whole jump's 1e-6 the landing's torques are nearly free and Ipopt cycles without converging
#: (measured on jump-innsbruck: 240 iterations at a primal infeasibility of 0.2-2); with 1e-4
#: it converges (137 iterations).
LANDING_REGULARISATION = 1e-4
#: The approach to the touchdown is read over the flight's last APPROACH_S seconds [s].
APPROACH_S = 0.2


def landing_torque_model(problem) -> dict:
    """The landing's torque model, the whole jump's: ``{"torque_bounds": ...}`` (the box
    bounds of ``controls``, one (lb, ub) per joint) or ``{"strength": Strength}`` (the torque
    generators of ``strength:``, with ``strength.model: generators``)."""
    if uses_generators(problem):
        return {"strength": strength_of(problem),
                "activation_rate": problem.strength.activation_rate,
                "activation_rate_weight": problem.flight_rate_weight()}
    c = problem.controls
    return {"torque_bounds": [(b.lb, b.ub) for b in (c.ankle_torque, c.knee_torque,
                                                     c.hip_torque, c.shoulder_torque)]}


def _landing_limits(problem, jumper, hill):
    """The landing's path limits besides its own: the joint-angle limits of the table phase
    (theta up to the in-run's bound, sigma, phi as in flight; the knee's bounds are the
    landing's) and every point of the body (knee, hip, shoulder, wrist) above the profile —
    without it the jumper folds through the snow behind its skis."""
    lim = problem.joint_limits
    names = jumper.point_names
    body = [k for k, n in enumerate(names) if n not in ("ski_tail", "ski_tip", "ankle")]

    def limits(ocp, q, qd):
        del qd
        theta, sigma, phi, _ = posture_angles(q, jumper.links)
        ocp.subject_to_path(ca.vertcat(theta, sigma, phi),
                            lb=np.radians([lim.theta_deg[0], lim.sigma_deg[0], lim.phi_deg[0]]),
                            ub=np.radians([lim.table_theta_max_deg, lim.sigma_deg[1],
                                           lim.phi_deg[1]]), name="joint angles")
        P = jumper.functions["points"](q)
        ocp.subject_to_path(ca.vertcat(*[P[1, k] - hill.height(P[0, k]) for k in body]),
                            lb=0.0, name="body above the snow", scale=0.1)
    return limits


def add_landing(wj, transcription) -> LandingPhase | None:
    """Add the landing phase to a whole jump's multi-phase problem (``wj.mp``, its table and
    flight phases added and linked) when the problem has it (``landing.phase``, default on on
    a certified hill): the phase ``landing``, the impact map from the flight's end, and its
    first guess from the flight's (``wj._guess``). Sets and returns ``wj.landing`` (None
    without the landing)."""
    problem, jumper = wj.problem, wj.jumper
    wj.landing = None
    if not landing_phase_on(problem):
        return None
    contact = SnowContact(jumper, wj.hill, mu=problem.table.mu, air=True)
    phase = landing_phase(
        contact, duration=LANDING_DURATION,
        regularisation=LANDING_REGULARISATION,
        max_force_bw=problem.landing.max_force_bw,
        air_loads=lambda ocp, q, qd: aero_loads(jumper, q, qd, ocp=ocp),
        limits=_landing_limits(problem, jumper, wj.hill), **landing_torque_model(problem))
    names = state_names(jumper)
    wj.mp.add_phase("landing", phase.ocp, transcription=transcription,
                    intervals=LANDING_INTERVALS)
    flight_states = [(v.name, v.size) for v in wj.flight.ocp.states]
    wj.mp.link("flight", "landing", map=impact_map(phase, names[:2], flight_states),
               name="touchdown impact")
    bound = problem.landing.max_impact_impulse_Ns
    if bound is not None:
        impact = contact.impact_function

        def normal_impulse(xa, xb, p):
            del xb, p
            q = ca.vertcat(*[xa[n] for n in names[0]])
            qd = ca.vertcat(*[xa[n] for n in names[1]])
            return impact(q, qd)[2][0]
        wj.mp.linkage("flight", "landing", normal_impulse, lb=-np.inf, ub=bound, scale=100.0,
                      name="touchdown impulse")
    wj.landing = phase
    if wj._guess is not None and "flight" in wj._guess:
        wj._guess["landing"] = first_landing_guess(phase, wj._guess["flight"], jumper)
    return phase


def first_landing_guess(phase: LandingPhase, flight_guess: dict, jumper) -> dict:
    """The landing's guess from the flight's: its last posture put on the profile at its
    ankle's x (skis along the slope, the joints' angles kept), its velocities through the
    impact, then held (:func:`~ski_ocp.jumper.landing.landing_guess`)."""
    q_names, qd_names, _ = state_names(jumper)
    q = np.array([float(np.ravel(flight_guess[n])[-1]) for n in q_names])
    qd = np.array([float(np.ravel(flight_guess[n])[-1]) for n in qd_names])
    contact = phase.contact
    x_a = float(contact.ankle(q)[0])
    th1 = math.atan(float(contact.hill.slope(x_a)))
    q_td = touchdown_state(contact, x_a, th1 + (q[3:] - q[2]))
    imp = contact.impact(q_td, qd)
    return landing_guess(phase, q0=q_td, qd0=imp.qd_plus)


# -- results ------------------------------------------------------------------------------------
def _touchdown(sol_f, jumper):
    q_names, qd_names, _ = state_names(jumper)
    q = np.array([float(np.ravel(sol_f.states[n])[-1]) for n in q_names])
    qd = np.array([float(np.ravel(sol_f.states[n])[-1]) for n in qd_names])
    return q, qd


def solved_landing(wj, sol) -> tuple:
    """(the landing phase completed with its touchdown, its
    :class:`~ski_ocp.jumper.landing.LandingResult`) of a solved whole jump: the impact of the
    flight's end state, N, c, the knee and the energy balance."""
    phase = wj.landing
    q, qd_minus = _touchdown(sol.phase("flight"), wj.jumper)
    imp = phase.contact.impact(q, qd_minus)
    done = replace(phase, impact=imp, q0=q, qd0=imp.qd_plus, qd_minus=qd_minus)
    return done, landing_result(sol.phase("landing"), done)


def approach(wj, sol_f, jumper, seconds: float = APPROACH_S) -> dict:
    """The flight's approach to the touchdown over its last ``seconds``: the skis' largest
    angle to the local slope (at the ankle; + nose up) [deg] and how long the ski tail rides
    the clearance (its height above the profile within 1 cm of the clearance c(t)) [s]: the
    tail-low pivot of a flight that ends at the touchdown (docs/MODELLING.md) shows as a large
    angle with the tail on the clearance."""
    land = wj.problem.landing
    tf = float(sol_f.final_time)
    t = np.linspace(max(0.0, tf - seconds), tf, 201)
    q_names = state_names(jumper)[0]
    Q = np.vstack([np.ravel(sol_f.sample(n, t)) for n in q_names])
    P = np.array(jumper.functions["points"].map(t.size)(Q).full())
    names = jumper.point_names
    k_ankle, k_tail = names.index("ankle"), names.index("ski_tail")
    x_a = P[0, k_ankle::len(names)]
    slope = np.array([float(wj.hill.slope(x)) for x in x_a])
    ski_to_slope = np.degrees(Q[2] - np.arctan(slope))
    x_t, y_t = P[0, k_tail::len(names)], P[1, k_tail::len(names)]
    gap = y_t - np.array([float(wj.hill.height(x)) for x in x_t])
    margin = land.clearance * (1.0 - np.exp(-(tf - t) / land.clearance_time))
    riding = (gap - margin < 0.01) & (t < tf - 1e-9)
    return {"ski_to_slope_max_deg": float(np.max(ski_to_slope)),
            "ski_to_slope_at_start_deg": float(ski_to_slope[0]),
            "tail_on_clearance_s": float(np.count_nonzero(riding) * (t[1] - t[0])),
            "seconds": float(t[-1] - t[0])}


def point_mass_landing(hill, velocity, g: float = 9.81, position=(0.0, 0.0)) -> dict:
    """skijumpdesign's measure for the same hill and take-off: a point mass launched from the
    edge ``position`` [m] with the CM's velocity there ``velocity`` (vx, vy) [m/s], no air,
    until it meets the profile; its distance (arc from F) [m], landing x [m], flight time
    [s], speed normal to the slope there [m/s] and ``EFH = v_perp^2 / 2 g`` [m]."""
    x0, y0 = position
    vx, vy = (float(v) for v in velocity)

    def gap(t):
        return y0 + vy * t - 0.5 * g * t * t - float(hill.height(x0 + vx * t))
    ts = np.linspace(1e-3, 15.0, 3001)
    k = next(i for i, t in enumerate(ts) if gap(t) < 0)
    lo, hi = ts[k - 1], ts[k]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) > 0 else (lo, mid)
    t = 0.5 * (lo + hi)
    x = x0 + vx * t
    s = float(hill.slope(x))
    n = np.array([-s, 1.0]) / math.hypot(1.0, s)
    v_perp = float(-n @ np.array([vx, vy - g * t]))
    return {"distance_m": float(hill.jump_distance(x)), "x_m": float(x), "flight_time_s": t,
            "normal_speed_mps": v_perp, "efh_m": v_perp ** 2 / (2.0 * g)}


def point_mass_landing_at(hill, velocity, x_landing: float, g: float = 9.81,
                          position=(0.0, 0.0)) -> dict:
    """skijumpdesign's EFH at a given landing point (its ``calculate_efh``): the point mass
    launched from the edge in the direction of ``velocity`` (vx, vy) [m/s], no air, its speed
    chosen so that it lands at ``x_landing`` [m]; :func:`point_mass_landing`'s numbers and
    the launch speed ``speed_mps``."""
    vx, vy = (float(v) for v in velocity)
    direction = np.array([vx, vy]) / math.hypot(vx, vy)

    def short(speed):           # how far before x_landing the point lands [m]
        return point_mass_landing(hill, speed * direction, g, position)["x_m"] - x_landing
    # the landing point moves down the hill with the speed: regula falsi (Illinois) on it
    lo, hi = 0.5, 100.0
    f_lo, f_hi = short(lo), short(hi)
    speed, side = lo, 0
    for _ in range(100):
        speed = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        f = short(speed)
        if abs(f) < 1e-9:
            break
        if f < 0:
            lo, f_lo = speed, f
            f_hi = 0.5 * f_hi if side == -1 else f_hi
            side = -1
        else:
            hi, f_hi = speed, f
            f_lo = 0.5 * f_lo if side == 1 else f_lo
            side = 1
    return {**point_mass_landing(hill, speed * direction, g, position), "speed_mps": speed}


def landing_numbers(wj, sol) -> dict:
    """The landing's numbers (docs/MODELLING.md, "Landing"): the touchdown's EFH, the
    impact's energy loss and impulse, peak N in body weights and its time after touchdown,
    the deepest knee flexion, the landing phase's energy balance (joint work + friction + air
    - impact loss = ΔE) and its duration; skijumpdesign's point-mass measures (no air) for the
    jump's take-off velocity (``point_mass``) and for its take-off angle at the speed that lands
    where the jumper touched down (``point_mass_same_landing``)."""
    done, res = solved_landing(wj, sol)
    out = dict(res.numbers)
    out["impact_tangential_impulse_Ns"] = done.impact.tangential_impulse
    out["touchdown_normal_speed_mps"] = done.impact.cm_normal_speed
    out["weight_N"] = wj.jumper.total_mass * wj.jumper.links["g"]
    q_t, qd_t = _touchdown(sol.phase("table"), wj.jumper)        # the state at the edge
    v_cm = np.asarray(wj.jumper.chain.com_velocity(q_t, qd_t), dtype=float).ravel()
    g = wj.jumper.links["g"]
    out["point_mass"] = point_mass_landing(wj.hill, v_cm, g)
    x_touchdown = float(done.contact.ankle(done.q0)[0])
    out["point_mass_same_landing"] = point_mass_landing_at(wj.hill, v_cm, x_touchdown, g)
    return out


def landing_columns(wj, sol, jumper=None, n: int = 121) -> dict:
    """The landing phase's trajectory (absolute time, the jumper's columns as in flight) with
    the snow's normal force N [N], its centre of pressure c [m] from the ski tail and the
    time after touchdown ``t_landing`` [s]: the ``landing.csv`` table of a whole jump."""
    jumper = jumper or wj.jumper
    phase = wj.landing
    ph, info = sol.phase("landing"), sol.phase_info("landing")
    q_names, qd_names, u_names = state_names(jumper)
    t = np.linspace(0.0, ph.final_time, n)
    Q = np.vstack([np.ravel(ph.sample(k, t)) for k in q_names])
    QD = np.vstack([np.ravel(ph.sample(k, t)) for k in qd_names])
    acts = {k: np.ravel(ph.sample(k, t)) for k in ph.states if k.startswith("a_")}
    T = phase_torques(ph, t, Q, QD, acts, phase.strength, u_names)
    cols = jumper_columns(jumper, info.start + t, Q, QD, T)
    if phase.strength is not None:
        cols.update(generator_columns(phase.strength, Q, QD, T, acts, jumper.n_links))
    lam = np.asarray(ph.sample("lam", t)).reshape(n, -1).T
    f = ca.Function("snow", [phase.q, phase.lam], [phase.normal_force, phase.tail_moment])
    N, Nc = (np.array(v.full()).ravel() for v in f.map(n)(Q, lam))
    weight = jumper.total_mass * jumper.links["g"]
    with np.errstate(divide="ignore", invalid="ignore"):
        cols["c"] = np.where(N > 0.01 * weight, Nc / N, np.nan)
    cols["N"] = N
    # at the touchdown itself the snow acts by the impact's impulse; N is read at t > 0 (t0
    # is not a collocation point: its algebraic value is an extrapolation)
    cols["N"][0] = cols["c"][0] = np.nan
    cols["t_landing"] = t
    return cols


LANDING_UNITS = {"t_landing": "s after touchdown", "N": "N (snow's normal force)",
                 "c": "m (centre of pressure along the ski from the tail)"}
