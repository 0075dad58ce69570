"""V2 (G3) skating: the steady cycle with a double-pole push on every stroke
(docs/MODELLING.md, "Skating with poles").

The stroke of ``skier/cycle.py`` becomes two phases of the multi-phase engine
(``ocp/phases/``):

- ``poling`` (free duration ``T_pole`` within the poles' bounds): the leg pushes and both poles
  push together with ``0 <= F_p <= F_p,max`` along the line from the tips to the shoulder
  point (``skier/poles.py``); the tips are planted on the track plane from the stroke's start
  posture at the plant angle and stay fixed; the arms' reach bounds
  ``l(0) <= l <= l(0) + reach``; the poles' work ``W_pole = int F_p l' dt`` is at most
  ``max_work_share P T``;
- ``leg`` (duration ``T - T_pole``): the leg alone, the driver laws at the stroke's time
  ``t + T_pole``.

The phases join by continuity of the state (q, v and the budget's work); the leg phase's end
joins the poling phase's start through the cycle's ``mirror o transfer`` (unchanged), so the
steady state is ``v0+ = v0``. The stroke time T is fixed, the split ``T_pole`` free (a
parameter ``pole_time`` both phases share; each phase's free duration is tied to it).

Work budget: ``int F_leg d' dt + W_drivers + W_pole + W_reset <= P T`` with the posture reset
``W_reset = max(0, -dE_posture)`` (the transfer puts the body back into the start posture;
lifting a body that ended the stroke lower relative to the track costs that potential energy),
written as a parameter ``W_reset >= 0``, ``W_reset >= -dE_posture`` which the budget keeps at
its least. Maximise v0.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.ocp.dae import MultibodyDAE, constraint_drift, cumulative_quadrature, quadrature
from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseOCP
from ski_ocp.ocp.statement import OCP
from ski_ocp.skier import cycle as C
from ski_ocp.skier.build import LEG_MIN_SHARE
from ski_ocp.skier.poles import (
    PoleForces,
    PoleShare,
    snow_reaction_across,
)
from ski_ocp.skier.transfer import StartPosture, cycle_map_function, ski_direction

POLING, LEG = "poling", "leg"
PHASES = (POLING, LEG)


@dataclass
class V2OCP:
    """The two-phase stroke: the phases' statements and multibody variables, the model, the
    poles, the settings and the pointwise output functions."""
    phases: dict               # name -> OCP
    mv: dict                   # name -> MultibodyVariables
    dynamics: dict             # name -> cycle.StrokeDynamics
    model: C.StrokeModel
    forces: PoleForces
    settings: C.CycleSettings
    posture: StartPosture
    duration_bounds: tuple     # (lb, ub, guess) of T_pole [s]
    outputs: ca.Function
    output_names: list
    pole_outputs: ca.Function  # (q, qd, F, tip) -> shoulder, length, rate, direction, force, ...
    reaction: ca.Function      # (q, lam) -> the snow's force across the ski [N]
    constants: dict
    formulation: str = "cyclic"
    stages: list = field(default_factory=list)

    @property
    def skier(self):
        return self.model.skier


def pole_duration_bounds(st: C.CycleSettings) -> tuple[float, float, float]:
    """(lb, ub, guess) of the poling phase's duration [s]: the poles' bounds within the stroke,
    the leg phase keeping at least ``LEG_MIN_SHARE`` of it; the guess the settings' or a
    quarter of the stroke, within the bounds."""
    T = st.duration
    lo, hi = st.poles.duration_bounds(T)
    hi = min(hi, (1.0 - LEG_MIN_SHARE) * T)
    if lo > hi:
        raise InputError(f"the poling phase needs at least {lo} s, the stroke lasts {T} s "
                         f"(the leg phase at least {LEG_MIN_SHARE:.0%} of it)",
                         field="poles.min_duration")
    guess = st.pole_duration_guess if st.pole_duration_guess is not None else 0.25 * T
    return lo, hi, float(np.clip(guess, lo, hi))


def _relative_potential(skier, g: float):
    """Potential energy of the posture relative to the track: ``E_p - m g R1z`` [J]."""
    s = skier.system
    m = sum(b.mass for b in s.bodies)
    return s.potential_energy(g) - m * g * s.body(skier.ski).R[2]


def build_v2_ocp(st: C.CycleSettings) -> V2OCP:
    """The two phases' statements (see the module doc)."""
    if st.poles is None:
        raise InputError("the V2 cycle needs a poles: section", field="poles")
    if st.formulation != "cyclic":
        raise InputError("the V2 cycle is cyclic (two phases linked by the transfer)",
                         field="cycle.formulation")
    model = C.stroke_model(st)
    skier, sym = model.skier, model.symbols
    s = skier.system
    posture = StartPosture.of(st.params, st.extension0)
    T = st.duration
    lo, hi, guess = pole_duration_bounds(st)

    # the poling phase
    p1 = OCP(name=POLING)
    p1.free_time(lo, hi, init=guess, scale=0.1)
    c1 = C.declare_cycle_constants(p1, st)
    t_pole1 = p1.parameter("pole_time", lb=lo, ub=hi, init=guess, scale=0.1)
    forces = PoleForces(st.poles, psi=sym["psi"], slope=sym["slope"])
    d1 = C.stroke_dynamics(p1, st, model, c1, forces=forces)
    forces.constrain(p1, d1.mv, c1["power"] * T)
    p1.subject_to_final(p1.final_time - t_pole1, 0.0, 0.0, name="poling time")

    # the leg phase
    p2 = OCP(name=LEG)
    p2.free_time(T - hi, T - lo, init=T - guess, scale=0.1)
    c2 = C.declare_cycle_constants(p2, st)
    t_pole2 = p2.parameter("pole_time", lb=lo, ub=hi, init=guess, scale=0.1)
    d2 = C.stroke_dynamics(p2, st, model, c2, time_offset=t_pole2)
    mv2 = d2.mv
    p2.subject_to_final(p2.final_time + t_pole2 - T, 0.0, 0.0, name="stroke time")
    # the posture reset: the start posture's relative potential energy is a constant
    e_rel = ca.Function("e_rel", [s.q], [_relative_potential(skier, st.params.g)])
    e_start = float(e_rel(posture.q))
    W_reset = p2.parameter("W_reset", lb=0.0, init=0.0, scale=100.0)
    dE_posture = mv2.expr(_relative_potential(skier, st.params.g)) - e_start
    p2.subject_to_final(W_reset + dE_posture, 0.0, np.inf, scale=100.0, name="posture reset")
    p2.subject_to_final(d2.W + W_reset - c2["power"] * T, -np.inf, 0.0, scale=100.0,
                        name="work budget")
    v0_plus = ca.dot(mv2.v[12:15], ski_direction(c2["psi"], c2["slope"], -1))
    p2.minimize_mayer(-v0_plus, name="-v0")

    outputs, names = C._output_function(skier, sym["F"], sym["mu"], sym["CdA"], sym["psi"],
                                        sym["slope"], sym["lam"], model.forces.friction,
                                        model.forces.drag)
    reaction = ca.Function("snow_across", [s.q, sym["lam"]],
                           [snow_reaction_across(skier, sym["lam"])], ["q", "lam"], ["force"])
    constants = {"mu": st.mu, "CdA": st.CdA, "power_w": st.power, "track_slope": st.slope}
    if not st.yaw_free:
        constants["ski_yaw"] = st.yaw
    return V2OCP({POLING: p1, LEG: p2}, {POLING: d1.mv, LEG: mv2}, {POLING: d1, LEG: d2},
                 model, forces, st, posture, (lo, hi, guess), outputs, names,
                 forces.poles.function(), reaction, constants)


def two_phase_problem(vo: V2OCP, meshes: dict | None = None) -> MultiPhaseOCP:
    """The two phases joined (continuity of q, v and the budget's work) and the leg phase's
    end linked to the poling phase's start by the cycle's transfer map."""
    st = vo.settings
    meshes = meshes or {POLING: st.pole_intervals, LEG: st.intervals}
    cmap = cycle_map_function(st.params, st.extension0)

    def to_next_stroke(xa, p):
        q0, qd0, _ = cmap(xa["q"], xa["v"], p["ski_yaw"], p["track_slope"])
        return {"q": q0, "v": qd0, "W_budget": 0.0}

    mp = MultiPhaseOCP()
    mp.add_phase(POLING, vo.phases[POLING], st.transcription, meshes[POLING])
    mp.add_phase(LEG, vo.phases[LEG], st.transcription, meshes[LEG])
    mp.link(POLING, LEG, states=["q", "v", "W_budget"], name="release")
    mp.cyclic(map=to_next_stroke, name="transfer")
    return mp


def make_nlp(vo: V2OCP, meshes: dict | None = None) -> MultiPhaseNLP:
    return MultiPhaseNLP(two_phase_problem(vo, meshes))


# --------------------------------------------------------------------------------------------
# initial guess: the cycle without poles, split at the guessed release

def _split_guess(vo: V2OCP, stroke, parameters: dict, t_pole: float, n: int = 61) -> dict:
    """A one-phase stroke (a Solution on [0, T]) as the two phases' guesses, split at
    ``t_pole``; the poles idle, planted from its start posture."""
    T = stroke.final_time
    names = [*stroke.states, *stroke.controls, *stroke.algebraics]
    plant = vo.forces.poles.plant_function()
    psi = float(np.ravel(parameters.get("ski_yaw", vo.settings.yaw))[0])
    q0 = np.asarray(stroke.sample("q", 0.0)).ravel()
    tip, l0, _ = (np.array(x).ravel() for x in plant(q0, psi, vo.settings.slope))
    common = {k: v for k, v in parameters.items() if k in ("ski_yaw",)}
    common.update({"pole_time": t_pole})
    out = {}
    for name, (a, b) in ((POLING, (0.0, t_pole)), (LEG, (t_pole, T))):
        t = np.linspace(a, b, n)
        g = {"t": t - a, "final_time": b - a, **common}
        for v in names:
            g[v] = np.asarray(stroke.sample(v, t)).reshape(n, -1)
        out[name] = g
    out[POLING].update({"F_pole": np.zeros(n), "W_pole": np.zeros(n), "pole_tip": tip,
                        "pole_plant_length": float(l0[0])})
    out[LEG]["W_reset"] = 0.0
    return out


def guess_from_cycle(vo: V2OCP, cs: C.CycleSolve, t_pole: float | None = None) -> dict:
    """The two phases' guesses from a solved cycle without poles (``cycle.solve_cycle``),
    split at ``t_pole`` (default the poling duration's guess)."""
    t = vo.duration_bounds[2] if t_pole is None else float(t_pole)
    return _split_guess(vo, cs.stroke, cs.parameters, t)


@dataclass
class V2Solve:
    vo: V2OCP
    nlp: MultiPhaseNLP
    solution: object           # MultiPhaseSolution
    parameters: dict


def solve_v2(st: C.CycleSettings, vo: V2OCP | None = None, nlp=None, guess=None,
             constants: dict | None = None, progress=None, coarse_intervals: int = 10) -> V2Solve:
    """Build (unless given) and solve the V2 cycle. Without a ``guess``: the cycle without
    poles solved on ``coarse_intervals`` from its no-push stroke (``cycle.solve_cycle``), split
    at the guessed release, the poles idle. (A coarse stage of the two phases in between was
    tried and dropped: on the 3° incline it led the fine solve to a slower local optimum after
    hundreds of iterations, while from the cycle without poles the fine solve converges in some
    30.) A ``guess`` is a V2 solution (a ``MultiPhaseSolution``), the two phases' guesses or a
    solved cycle without poles (``cycle.CycleSolve``, split at the guessed release)."""
    vo = vo or build_v2_ocp(st)
    nlp = nlp or make_nlp(vo)
    opts = st.ipopt
    g = guess
    if isinstance(g, C.CycleSolve):
        g = guess_from_cycle(vo, g)
    if g is None:
        legs = replace(st, poles=None, intervals=coarse_intervals or st.intervals)
        co = C.build_cycle_ocp(legs)
        base = C.solve_cycle(legs, co=co, constants={k: v for k, v in (constants or {}).items()
                                                     if k in co.constants},
                             coarse_intervals=0, progress=progress)
        vo.stages += co.stages
        g = guess_from_cycle(vo, base)
    sol = nlp.solve(guess=g, solver_options=opts, callback=progress, constants=constants,
                    jit=st.jit)
    vo.stages.append({"intervals": st.intervals + st.pole_intervals, "status": sol.status,
                      "iterations": sol.iterations, "solve_s": sol.timings["solve_s"]})
    return V2Solve(vo, nlp, sol, dict(sol.parameters))


# --------------------------------------------------------------------------------------------
# evaluation

def _numeric_dae(mv, d: C.StrokeDynamics, sym: dict, psi: float, slope: float,
                 offset: float | None):
    dae = mv.dae
    keys, vals = [sym["psi"], sym["slope"]], [psi, slope]
    if d.offset is not None:
        keys.append(d.offset)
        vals.append(offset)
    k, v = ca.vertcat(*keys), ca.DM(vals)
    Cn, Qn, Mn = (ca.substitute([x], [k], [v])[0] for x in (dae.C, dae.Q, dae.M))
    return replace(mv, dae=MultibodyDAE(dae.q, dae.qd, dae.t, dae.lam, Mn, Qn, Cn, dae.names))


def _phase_columns(vo: V2OCP, sol, c: dict, psi: float, slope: float, t0: float) -> dict:
    """A phase's columns: the stroke's (``cycle.stroke_columns``) and the snow's force across
    the ski."""
    cols = C.stroke_columns(vo, sol, c, psi, slope, t0)
    q, lam = np.atleast_2d(sol.states["q"]), np.atleast_2d(sol.algebraics["lam"])
    snow = np.array(vo.reaction.map(sol.t.size)(q.T, lam.T))
    for i, a in enumerate("xyz"):
        cols[f"snow_across_{a}"] = snow[i]
    return cols


def _pole_columns(vo: V2OCP, sol) -> dict:
    q, v = np.atleast_2d(sol.states["q"]), np.atleast_2d(sol.states["v"])
    F = np.asarray(sol.controls["F_pole"])
    tip = np.ravel(sol.parameters["pole_tip"])
    nt = sol.t.size
    out = vo.pole_outputs.map(nt)(q.T, v.T, F[None, :], tip)
    names = vo.pole_outputs.name_out()
    o = {n: np.array(r) for n, r in zip(names, out)}
    cols = {"F_pole": F, "pole_length": o["length"].ravel(), "pole_length_rate": o["rate"].ravel(),
            "power_pole": o["power"].ravel()}
    for i, a in enumerate("xyz"):
        cols[f"pole_force_{a}"] = o["force"][i]
        cols[f"shoulder_{a}"] = o["shoulder"][i]
        cols[f"pole_tip_{a}"] = np.full(nt, tip[i])
    return cols


def _join(a: dict, b: dict) -> dict:
    """Two phases' columns one after the other, the leg phase's first row (the release, the
    poling phase's last state by continuity) left out; a column of the poling phase only is
    zero in the leg phase (the pole force after release) or NaN."""
    keys = list(a) + [k for k in b if k not in a]
    na, nb = len(a["t"]), len(b["t"]) - 1
    out = {}
    for k in keys:
        fill = 0.0 if k in ("F_pole", "power_pole") or k.startswith("pole_force_") else np.nan
        x = np.asarray(a[k]) if k in a else np.full(na, fill)
        y = np.asarray(b[k])[1:] if k in b else np.full(nb, fill)
        out[k] = np.concatenate([x, y])
    return out


def _value(vs: V2Solve, c: dict, name: str) -> float:
    if name in vs.parameters:
        return float(np.ravel(vs.parameters[name])[0])
    return float(c[name])


def _active_time(sol, F, threshold: float) -> float:
    """Time during which the piecewise-constant ``F`` exceeds ``threshold`` [s]."""
    s = len(sol.transcription.state_points)
    per = np.asarray(F, dtype=float)[1:].reshape(-1, s)
    h = sol.final_time * sol.mesh.lengths
    return float(np.sum(h[np.max(per, axis=1) > threshold]))


def evaluate(vs: V2Solve, constants: dict | None = None) -> tuple[dict, dict]:
    """Numbers and columns of a solved V2 cycle: the cycle's (``cycle.evaluate``: steady and
    mean speed, the work of the push, the drivers, friction and drag, the potential change,
    the transfer loss, the energy balance, periodicity, drift) with the poles' work, the
    posture reset, the poling time and the time the poles push, the peak pole force, the
    arms' extension at release, the pole share of propulsion and the tip's check.

    Returns (numbers, columns over both phases on the stroke's time)."""
    vo, mps = vs.vo, vs.solution
    st = vo.settings
    c = dict(vo.constants)
    c.update(constants or {})
    psi, slope = _value(vs, c, "ski_yaw"), float(c["track_slope"])
    s1, s2 = mps.phase(POLING), mps.phase(LEG)
    T1, T2 = s1.final_time, s2.final_time
    cols1 = _phase_columns(vo, s1, c, psi, slope, 0.0)
    cols1.update(_pole_columns(vo, s1))
    cols2 = _phase_columns(vo, s2, c, psi, slope, T1)
    cols = _join(cols1, cols2)
    sym = vo.model.symbols
    drift1 = constraint_drift(s1, _numeric_dae(vo.mv[POLING], vo.dynamics[POLING], sym, psi,
                                               slope, None))
    drift2 = constraint_drift(s2, _numeric_dae(vo.mv[LEG], vo.dynamics[LEG], sym, psi, slope, T1))
    for key, attr in (("drift_position", "position"), ("drift_velocity", "velocity")):
        d1, d2 = (np.max(np.abs(getattr(d, attr)), axis=1) for d in (drift1, drift2))
        cols[key] = np.concatenate([d1, d2[1:]])

    def work(name):
        w1 = quadrature(s1, cols1[name]) if name in cols1 else 0.0
        return w1 + quadrature(s2, cols2[name]) if name in cols2 else w1

    powers = [n for n in cols1 if n.startswith("power_")]
    W = {n[len("power_"):]: work(n) for n in powers}
    pd1, pd2 = cols1["power_drivers"], cols2["power_drivers"]
    drv_pos = quadrature(s1, np.maximum(pd1, 0.0)) + quadrature(s2, np.maximum(pd2, 0.0))
    drv_neg = quadrature(s1, np.minimum(pd1, 0.0)) + quadrature(s2, np.minimum(pd2, 0.0))
    q1, v1 = np.atleast_2d(s1.states["q"]), np.atleast_2d(s1.states["v"])
    q2, v2 = np.atleast_2d(s2.states["q"]), np.atleast_2d(s2.states["v"])
    (v0, v0_plus, q0_next, qd0_next, KE0, KET, dPE, transfer_loss, climb,
     steady_change) = C.stroke_ends(st, psi, slope, cols1, cols2, v1[0], q2[-1], v2[-1])
    posture_change = dPE - climb
    W_pole = W["pole"]
    balance = (W["push"] + W["drivers"] + W_pole + W["friction"] + W["drag"] - dPE
               - transfer_loss - steady_change)
    W_reset = max(0.0, float(np.ravel(vs.parameters["W_reset"])[0]))   # Ipopt: within 1e-8
    T = T1 + T2
    distance = float(cols2["x_cm"][-1] - cols1["x_cm"][0])
    bw = st.params.body_weight
    poles = st.poles
    F_p = cols1["F_pole"]
    Fp_max = poles.max_force(bw)
    l0 = float(np.ravel(s1.parameters["pole_plant_length"])[0])
    tip = np.ravel(s1.parameters["pole_tip"])
    plant_tip, plant_l, plant_h = (np.array(x).ravel() for x in
                                   vo.forces.poles.plant_function()(q1[0], psi, slope))
    # the force's line through the tip at every point: |(R_S - tip) x f| / (|R_S - tip| |f|)
    R_S = np.vstack([cols1[f"shoulder_{a}"] for a in "xyz"])
    f = np.vstack([cols1[f"pole_force_{a}"] for a in "xyz"])
    arm = R_S - tip[:, None]
    cross = np.linalg.norm(np.cross(arm.T, f.T), axis=1)
    scale = np.linalg.norm(arm, axis=0) * np.maximum(np.linalg.norm(f, axis=0), 1e-300)
    line_off = float(np.max(np.where(np.linalg.norm(f, axis=0) > 0, cross / scale, 0.0)))
    # the pole share of propulsion: forward impulses, the leg's the snow's reaction across
    # the ski, its positive forward part, over both phases (the collocation quadrature)
    pole_imp = quadrature(s1, cols1["pole_force_x"])
    leg_imp = (quadrature(s1, np.maximum(cols1["snow_across_x"], 0.0))
               + quadrature(s2, np.maximum(cols2["snow_across_x"], 0.0)))
    share = PoleShare(pole_imp, leg_imp, pole_imp / (pole_imp + leg_imp)
                      if pole_imp + leg_imp != 0 else float("nan"))
    budget = W["push"] + W["drivers"] + W_pole + W_reset
    lo_T, hi_T, _ = vo.duration_bounds
    tol = 1e-4
    active = []
    F = np.concatenate([cols1["F_leg"], cols2["F_leg"]])
    if np.max(F) >= st.max_force * (1 - tol):
        active.append("F_leg <= max_force")
    if np.min(F) <= st.max_force * tol:
        active.append("F_leg >= 0")
    lo, hi = st.extension_bounds
    if np.max(cols["l"]) >= hi - tol:
        active.append("extension <= max")
    if np.min(cols["l"][1:]) <= lo + tol:
        active.append("extension >= min")
    if budget >= st.power * T - 1e-3 * max(1.0, st.power * T):
        active.append("work budget")
    if Fp_max > 0 and np.max(F_p) >= Fp_max * (1 - tol):
        active.append("F_pole <= max_force")
    if np.max(cols1["pole_length"]) >= l0 + poles.reach - 1e-4:
        active.append("pole reach")
    if poles.max_work(st.power * T) > 0 and W_pole >= poles.max_work(st.power * T) - 1e-3:
        active.append("pole work share")
    if T1 <= lo_T * (1 + 1e-6):
        active.append("T_pole >= min")
    if T1 >= hi_T * (1 - 1e-6):
        active.append("T_pole <= max")
    if W_reset > 1e-3:                    # charged (a joule's thousandth: not the solver's)
        active.append("posture reset")
    if st.yaw_free:
        if psi <= st.yaw_bounds[0] + 1e-6:
            active.append("ski_yaw >= min")
        if psi >= st.yaw_bounds[1] - 1e-6:
            active.append("ski_yaw <= max")
    pos = [max(d.max_position, 0.0) for d in (drift1, drift2)]
    vel = [max(d.max_velocity, 0.0) for d in (drift1, drift2)]
    numbers = {
        "status": mps.status, "success": bool(mps.success), "objective": mps.objective,
        "iterations": mps.iterations, "formulation": "cyclic, two phases (poling, leg)",
        "steady_speed_mps": v0, "v0_plus_mps": v0_plus, "mean_speed_mps": distance / T,
        "stroke_time_s": T, "ski_yaw_deg": float(np.degrees(psi)),
        "track_slope_deg": float(np.degrees(slope)), "power_w": float(c["power_w"]),
        "work_budget_J": float(c["power_w"]) * T,
        "push_work_J": W["push"],
        "driver_work_J": {"net": W["drivers"], "positive": drv_pos, "negative": drv_neg,
                          "by_driver": {k[len("driver_"):]: v for k, v in W.items()
                                        if k.startswith("driver_")}},
        "pole_work_J": W_pole, "posture_reset_work_J": W_reset,
        "pole_work_bound_J": poles.max_work(st.power * T),
        "budget_spent_J": budget,
        "friction_work_J": W["friction"], "drag_work_J": W["drag"],
        "potential_change_J": dPE,
        "potential_change_split_J": {"track_climb": climb, "posture_reset": posture_change},
        "kinetic_change_J": KET - KE0,
        "transfer_loss_J": transfer_loss,
        "energy_balance_residual_J": balance,
        "periodicity_residual": {"speed_mps": abs(v0_plus - v0),
                                 "posture": float(np.max(np.abs(q1[0] - q0_next))),
                                 "velocity_mps": float(np.max(np.abs(v1[0] - qd0_next)))},
        "peak_force_N": float(np.max(F)), "peak_force_body_weights": float(np.max(F)) / bw,
        "final_extension_m": float(cols2["l"][-1]),
        "final_extension_rate_mps": float(cols2["l_d"][-1]),
        "distance_m": distance, "active_bounds": active,
        "max_constraint_drift": max(pos), "max_velocity_drift": max(vel),
        "max_drift_at_nodes": max(d.max_position_at_nodes for d in (drift1, drift2)),
        "max_velocity_drift_at_nodes": max(d.max_velocity_at_nodes for d in (drift1, drift2)),
        "intervals": {POLING: int(s1.mesh.intervals), LEG: int(s2.mesh.intervals)},
        "poles": {
            "poling_time_s": T1, "poling_time_bounds_s": [lo_T, hi_T],
            "pushing_time_s": _active_time(s1, F_p, 1e-3 * bw),
            "peak_force_N": float(np.max(F_p)),
            "peak_force_body_weights": float(np.max(F_p)) / bw,
            "max_force_body_weights": poles.max_force_body_weights,
            "work_J": W_pole, "plant_length_m": l0,
            "plant_height_m": float(plant_h[0]),
            "length_at_release_m": float(cols1["pole_length"][-1]),
            "reach_used_m": float(cols1["pole_length"][-1] - l0), "reach_m": poles.reach,
            "pole_impulse_Ns": share.pole_impulse, "leg_impulse_Ns": share.leg_impulse,
            "pole_share": share.share,
            "tip": tip.tolist(), "tip_plant_residual_m": float(np.max(np.abs(tip - plant_tip))),
            "force_line_off_tip": line_off,
        },
    }
    numbers["transfer_gain_mps"] = C.transfer_gain(v2[-1], psi, slope)
    return numbers, cols


def work_table(vs: V2Solve, constants: dict | None = None) -> dict:
    """The running work of every power at the mesh nodes of both phases (the release node
    once), on the stroke's time [J]: ``work_push``, ``work_drivers``, ``work_pole``, ..."""
    vo = vs.vo
    c = dict(vo.constants)
    c.update(constants or {})
    psi, slope = _value(vs, c, "ski_yaw"), float(c["track_slope"])
    parts, t0 = [], 0.0
    for name in PHASES:
        sol = vs.solution.phase(name)
        cols = _phase_columns(vo, sol, c, psi, slope, t0)
        if name == POLING:
            cols.update(_pole_columns(vo, sol))
        part = {"t": t0 + sol.final_time * sol.mesh.breakpoints}
        for n in (n for n in cols if n.startswith("power_")):
            part["work_" + n[len("power_"):]] = cumulative_quadrature(sol, cols[n])
        parts.append(part)
        t0 += sol.final_time
    first, second = parts
    out = {}
    for key in first:
        run = second.get(key, np.zeros(second["t"].size))
        if key != "t":
            run = run + first[key][-1]
        out[key] = np.concatenate([first[key], run[1:]])
    return out
