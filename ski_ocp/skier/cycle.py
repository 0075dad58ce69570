"""Steady skating: the push stroke as a cycle (docs/MODELLING.md, "Steady skating").

One stroke cannot propel the three-body skier: the snow's reaction has no component along the
gliding ski and the leg force is internal, so the CoM's momentum along the ski line changes only
through friction, drag and the slope. A skater is propelled because the next stroke glides on
the other ski (``skier/transfer.py``): the sideways velocity the push gives the body becomes,
on the new ski's line, forward speed. The cycle is ONE stroke on ski A linked to itself through
``mirror o transfer``; steady skating is ``v0+ = v0``.

The stroke is the push model of ``skier/push.py`` (actuated prismatic leg, 18-coordinate
augmented DAE in its drift-free transcription) with cosine driver laws, friction with N = body
weight, drag, gravity and the track as an incline along the ski line (slope a, default 0). It
starts in the start posture with every body gliding at ``v0 e_A``; l(0) = extension[0],
d'(0) = 0; ``0 <= F_leg <= max_force``, ``l`` within ``control.extension``. Work budget per
stroke: push plus drivers (the prescribed roll and pitch are muscles too),
``int F_leg d' dt + W_drivers <= P T``. Maximise v0. The ski yaw psi is a constant or a
decision within bounds; the stroke time T is a parameter of the problem (left free it runs to a
bound, so the model does not determine it).

Two formulations of the same problem:

- ``cyclic`` (default): one phase of the multi-phase engine (``ocp/phases/``) linked to itself by
  ``mp.cyclic(map=...)``: x(0) = cycle_map(x(T)); maximise ``v0+ = v3(T) . e_B``;
- ``single-phase``: v0 a parameter, x(0) the start posture at ``v0``, the final constraint
  ``v3(T) . e_B = v0``; maximise v0. Kept as an independent cross-check (same v0).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.ocp.dae import (
    MultibodyDAE,
    add_multibody_dynamics,
    constraint_drift,
    quadrature,
)
from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseOCP
from ski_ocp.ocp.statement import OCP
from ski_ocp.skier.build import CYCLE_TASK, SkierSetup
from ski_ocp.skier.model import SkaterParameters, Skier
from ski_ocp.skier.poles import PoleSettings
from ski_ocp.skier.push import (
    StrokeSettings,
    _forces,
    _model_symbols,
    skier_solver,
)
from ski_ocp.skier.simulation import simulate
from ski_ocp.skier.tables import coordinate_columns
from ski_ocp.skier.transfer import StartPosture, cycle_map_function, ski_direction

TASK = CYCLE_TASK
PHASE = "stroke"
FORMULATIONS = ("cyclic", "single-phase")


@dataclass
class CycleSettings(StrokeSettings):
    """Everything the cycle reads from a validated SkierProblem (angles in rad)."""
    params: SkaterParameters          # the actuated model (drive_extension False)
    yaw: float                        # the fixed yaw, or the initial guess of a free one
    yaw_free: bool
    yaw_bounds: tuple
    slope: float
    power: float                      # W
    extension0: float
    extension_bounds: tuple
    max_force: float                  # N
    v0_guess: float
    formulation: str
    poles: PoleSettings | None = None  # V2 skating (skier/v2.py); None: the leg alone
    pole_intervals: int = 6           # the poling phase's mesh
    pole_duration_guess: float | None = None

    @property
    def duration(self) -> float:
        return self.params.duration


def settings(setup: SkierSetup) -> CycleSettings:
    """The cycle's settings from a skier setup (:func:`~ski_ocp.skier.build.build_setup`
    checked the track, the friction coefficient, the start extension, a fixed yaw and the
    transcription)."""
    problem = setup.problem
    if problem.task != TASK:
        raise InputError(f"the cycle solves {TASK!r}, not {problem.task!r}", field="task")
    opts = dict(setup.parameters)
    opts["duration"] = problem.stroke.duration
    params = replace(SkaterParameters(), mu=problem.snow.mu, drive_extension=False, **opts)
    c, cy, s = problem.control, problem.cycle, problem.solver
    l0, (lo, hi) = setup.extension0, setup.extension_bounds
    yaw_lo, yaw_hi = (np.radians(float(x)) for x in cy.yaw_bounds_deg)
    yaw = np.radians(problem.stroke.ski_yaw_deg)
    if cy.free_yaw and not yaw_lo <= yaw <= yaw_hi:
        yaw = 0.5 * (yaw_lo + yaw_hi)
    tr = setup.transcription
    # the push problems' solver settings (see push.skier_solver)
    ipopt, jit = skier_solver(s)
    pl = problem.poles
    poles = None if pl is None else PoleSettings(
        length=pl.length, reach=pl.reach, plant_angle_deg=pl.plant_angle_deg,
        max_force_body_weights=pl.max_force_body_weights, max_work_share=pl.max_work_share,
        min_duration=pl.min_duration, max_duration=pl.max_duration)
    extra = {} if pl is None else {"poles": poles, "pole_intervals": pl.intervals,
                                   "pole_duration_guess": pl.duration_guess}
    return CycleSettings(**extra, params=params, yaw=float(yaw), yaw_free=cy.free_yaw,
                         yaw_bounds=(float(yaw_lo), float(yaw_hi)),
                         slope=float(np.radians(problem.stroke.track_slope_deg)),
                         power=cy.power_w, extension0=l0, extension_bounds=(lo, hi),
                         max_force=c.max_force_body_weights * params.body_weight,
                         v0_guess=cy.v0_guess, formulation=cy.formulation, dae=c.dae,
                         friction=problem.snow.friction, drag=problem.air.drag,
                         transcription=tr, intervals=problem.transcription.intervals,
                         ipopt=ipopt, jit=jit)


# --------------------------------------------------------------------------------------------
# the stroke's statement

@dataclass
class CycleOCP:
    ocp: OCP
    mv: object                 # MultibodyVariables
    skier: Skier               # built with symbolic yaw and slope (unit mu, CdA)
    settings: CycleSettings
    formulation: str
    posture: StartPosture
    symbols: dict              # model symbols: F, mu, CdA, psi, slope, lam
    ocp_symbols: dict          # their OCP counterparts
    outputs: ca.Function
    output_names: list
    constants: dict
    stages: list = field(default_factory=list)


def _driver_power(skier: Skier, lam):
    """Power of each rheonomic driver on the system, ``-lam_k (Cq q')_k`` (= lam_k Ct_k on
    the velocity constraint), by constraint name."""
    s = skier.system
    Cq_v = ca.mtimes(s.Cq(), s.qd)
    return {c.name: -lam[k] * Cq_v[k] for k, c in enumerate(s.constraints) if c.rheonomic}


@dataclass
class StrokeModel:
    """The stroke's model in its own symbols: the skier built per unit friction coefficient and
    drag area with a symbolic yaw and slope, its symbols (``F, mu, CdA, psi, slope, lam``) and
    forces (``push._forces``)."""
    skier: Skier
    symbols: dict
    forces: object


def stroke_model(st: CycleSettings) -> StrokeModel:
    psi_m, slope_m = ca.SX.sym("psi_model"), ca.SX.sym("slope_model")
    unit = replace(st.params, mu=1.0, CdA=1.0)
    skier = Skier(unit, yaw=psi_m, slope=slope_m)
    F_m, mu_m, cda_m, lam = _model_symbols(skier)
    return StrokeModel(skier, {"F": F_m, "mu": mu_m, "CdA": cda_m, "psi": psi_m,
                               "slope": slope_m, "lam": lam},
                       _forces(skier, F_m, mu_m, cda_m, lam))


def declare_cycle_constants(ocp: OCP, st: CycleSettings) -> dict:
    """The stroke statement's constants (mu, CdA, the power, the slope) and the yaw (a
    parameter when free), as OCP symbols by the model symbols' names."""
    out = {"mu": ocp.constant("mu", 1, st.mu), "CdA": ocp.constant("CdA", 1, st.CdA),
           "power": ocp.constant("power_w", 1, st.power),
           "slope": ocp.constant("track_slope", 1, st.slope)}
    if st.yaw_free:
        out["psi"] = ocp.parameter("ski_yaw", lb=st.yaw_bounds[0], ub=st.yaw_bounds[1],
                                   init=st.yaw, scale=0.1)
    else:
        out["psi"] = ocp.constant("ski_yaw", 1, st.yaw)
    return out


def stroke_dynamics(ocp: OCP, st: CycleSettings, model: StrokeModel, c: dict, forces=None,
                    time_offset=None, v0_guess: float | None = None):
    """The stroke's leg force, dynamics, work state and extension bounds in ``ocp`` (after
    :func:`declare_cycle_constants`, whose symbols ``c`` are).

    ``forces`` (a ``push.ExtraForces``, the poles) adds its generalised force to the dynamics
    (declared before them) and its power to the budget's work; ``time_offset`` (an OCP
    expression) is the phase's start within the stroke, so that the driver laws see the
    stroke's time ``t + time_offset`` (a phase after the first). Returns a
    :class:`StrokeDynamics`: ``W_budget' = F_leg d' +`` the drivers' power ``+`` the further
    forces' power."""
    skier, sym, fr = model.skier, model.symbols, model.forces
    s = skier.system
    Q = fr.Q
    posture = StartPosture.of(st.params, st.extension0)
    bw = st.params.body_weight
    F = ocp.control("F_leg", lb=0.0, ub=st.max_force, scale=bw, init=0.9 * bw)
    Qtot = Q["gravity"] + Q["friction"] + Q["drag"] + Q["leg"]
    extra = {sym["F"]: F, sym["mu"]: c["mu"], sym["CdA"]: c["CdA"], sym["psi"]: c["psi"],
             sym["slope"]: c["slope"]}
    if forces is not None:
        Q_extra, extra_map = forces.declare(ocp, skier, None)
        Qtot, extra = Qtot + Q_extra, {**extra, **extra_map}
    Qtot = Qtot + s.quadratic_velocity_vector()
    M, C = s.mass_matrix(), s.C()
    if time_offset is not None:
        tau = ca.SX.sym("stroke_time_offset")
        M, Qtot, C = (ca.substitute(x, s.t, s.t + tau) for x in (M, Qtot, C))
        extra[tau] = time_offset
    dae_model = MultibodyDAE(s.q, s.qd, s.t, sym["lam"], M, Qtot, C, s.constraint_names)
    v0 = st.v0_guess if v0_guess is None else v0_guess
    q0_guess = np.array(ca.DM(posture.coordinates(st.yaw))).ravel()
    qd0_guess = np.array(ca.DM(posture.rates(st.yaw, st.slope, v0))).ravel()
    mv = add_multibody_dynamics(ocp, dae_model, st.dae, extra=extra,
                                q_scale=1.0, v_scale=1.0, lam_scale=100.0, residual_scale=100.0,
                                q_init=q0_guess, v_init=qd0_guess)
    # one state for the budget's work, push plus drivers (their parts come from quadrature)
    W = ocp.state("W_budget", scale=100.0, kind="energy")
    drivers = sum(_driver_power(skier, sym["lam"]).values())
    if time_offset is not None:
        drivers = ca.substitute(drivers, s.t, s.t + tau)
    rate = F * mv.expr(skier.slider_rate()) + mv.expr(drivers)
    if forces is not None:
        rate = rate + forces.power(mv)
    ocp.set_der(W, rate)
    lo, hi = st.extension_bounds
    ocp.subject_to_path(mv.expr(skier.extension_length()), lo, hi, name="extension")
    return StrokeDynamics(F, mv, W, dae_model, tau if time_offset is not None else None)


class StrokeDynamics(NamedTuple):
    """What :func:`stroke_dynamics` declared: the leg force, the multibody variables, the
    budget's work state, the DAE in model symbols and the model symbol of the time offset
    (None without one)."""
    F: ca.SX
    mv: object
    W: ca.SX
    dae: MultibodyDAE
    offset: ca.SX | None


def build_cycle_ocp(st: CycleSettings, formulation: str | None = None) -> CycleOCP:
    """The stroke's OCP in either formulation (see the module doc)."""
    form = formulation or st.formulation
    if form not in FORMULATIONS:
        raise InputError(f"must be one of {FORMULATIONS}, got {form!r}", field="cycle.formulation")
    model = stroke_model(st)
    skier, sym = model.skier, model.symbols
    posture = StartPosture.of(st.params, st.extension0)

    ocp = OCP(name=PHASE)
    T = st.duration
    ocp.fixed_time(T)
    c = declare_cycle_constants(ocp, st)
    psi, slope_c, power_c = c["psi"], c["slope"], c["power"]
    F, mv, W, _, _ = stroke_dynamics(ocp, st, model, c)
    ocp.subject_to_final(W - power_c * T, -np.inf, 0.0, scale=100.0, name="work budget")
    v3_T = mv.v[12:15]
    v0_plus = ca.dot(v3_T, ski_direction(psi, slope_c, -1))
    constants = {"mu": st.mu, "CdA": st.CdA, "power_w": st.power, "track_slope": st.slope}
    if not st.yaw_free:
        constants["ski_yaw"] = st.yaw
    if form == "single-phase":
        v0 = ocp.parameter("v0", lb=0.0, ub=30.0, init=st.v0_guess)
        ocp.initial_state(mv.q, posture.coordinates(psi))
        ocp.initial_state(mv.v, posture.rates(psi, slope_c, v0))
        ocp.initial_state(W, 0.0)
        ocp.subject_to_final(v0_plus - v0, 0.0, 0.0, name="steady state")
        ocp.minimize_mayer(-v0, name="-v0")
    else:
        ocp.minimize_mayer(-v0_plus, name="-v0")
    outputs, names = _output_function(skier, sym["F"], sym["mu"], sym["CdA"], sym["psi"],
                                      sym["slope"], sym["lam"], model.forces.friction,
                                      model.forces.drag)
    return CycleOCP(ocp, mv, skier, st, form, posture, dict(sym),
                    {"F": F, "mu": c["mu"], "CdA": c["CdA"], "psi": psi, "slope": slope_c},
                    outputs, names, constants)


def cyclic_problem(co: CycleOCP) -> MultiPhaseOCP:
    """The stroke linked to itself through mirror o transfer (x(0) = cycle_map(x(T)))."""
    st = co.settings
    cmap = cycle_map_function(st.params, st.extension0)

    def to_next_stroke(xa, p):
        q0, qd0, _ = cmap(xa["q"], xa["v"], p["ski_yaw"], p["track_slope"])
        return {"q": q0, "v": qd0, "W_budget": 0.0}

    mp = MultiPhaseOCP()
    mp.add_phase(PHASE, co.ocp, co.settings.transcription, co.settings.intervals)
    mp.cyclic(map=to_next_stroke, name="transfer")
    return mp


def _output_function(skier, F_m, mu_m, cda_m, psi_m, slope_m, lam, f_fric, f_drag):
    """Named pointwise outputs of (q, qd, t, lam, F, mu, CdA, psi, slope)."""
    s = skier.system
    v1, v3 = s.body(skier.ski).Rd, s.body(skier.upper).Rd
    drivers = _driver_power(skier, lam)
    outs = {"com": s.centre_of_mass(), "com_velocity": s.centre_of_mass_velocity(),
            "friction": f_fric, "drag": f_drag, "l": skier.extension_length(),
            "d": skier.slider_length(), "d_d": skier.slider_rate(),
            "l_d": ca.mtimes(ca.jacobian(skier.extension_length(), s.q), s.qd),
            "power_push": F_m * skier.slider_rate(), "power_friction": ca.dot(f_fric, v1),
            "power_drag": ca.dot(f_drag, v3),
            "power_drivers": sum(drivers.values()),
            "kinetic_energy": s.kinetic_energy(),
            "potential_energy": s.potential_energy(skier.params.g)}
    for name, p in drivers.items():
        outs[f"power_driver_{name}"] = p
    f = ca.Function("cycle_outputs", [s.q, s.qd, s.t, lam, F_m, mu_m, cda_m, psi_m, slope_m],
                    list(outs.values()),
                    ["q", "qd", "t", "lam", "F", "mu", "CdA", "psi", "slope"], list(outs))
    return f, list(outs)


# --------------------------------------------------------------------------------------------
# initial guess: the stroke with the leg held at l(0), no push

def reference_stroke(st: CycleSettings, yaw: float | None = None, v0: float | None = None):
    """The stroke with the leg held at l(0) by the dissertation's extension driver, no push, from a
    glide at ``v0`` along ski A (``st.v0_guess``) at yaw ``yaw`` (``st.yaw``)."""
    yaw = st.yaw if yaw is None else yaw
    v0 = st.v0_guess if v0 is None else v0
    p = replace(st.params, drive_extension=True, mu=st.mu, CdA=st.CdA,
                leg_extension=(st.extension0, st.extension0), ski_yaw_deg=float(np.degrees(yaw)),
                track_slope_deg=float(np.degrees(st.slope)))
    t_eval = np.linspace(0.0, p.duration, 201)
    # the replay's v0 is s' (horizontal speed along the heading): v0 along the line is
    # v0 cos(slope) of it
    return simulate(v0 * np.cos(st.slope), p.duration, push=None, friction=st.friction,
                    drag=st.drag, t_eval=t_eval, skier=Skier(p))


def guess_from_reference(co: CycleOCP, ref) -> dict:
    """States, multipliers and the leg force that holds l(0), from the no-push stroke."""
    s = co.skier.system
    R3, R2 = ref.q[12:15], ref.q[6:9]
    e = (R3 - R2) / np.linalg.norm(R3 - R2, axis=0)
    F_hold = np.clip(np.sum(ref.reactions["leg_extension"][2] * e, axis=0), 0.0,
                     co.settings.max_force)
    g = {"t": ref.t, "q": ref.q.T, "v": ref.qd.T, "der(v)": ref.qdd.T, "lam": ref.lam[:s.m].T,
         "F_leg": F_hold, "W_budget": np.zeros(ref.t.size)}
    if co.formulation == "single-phase":
        g["v0"] = co.settings.v0_guess
    if co.settings.yaw_free:
        g["ski_yaw"] = co.settings.yaw
    return g


# --------------------------------------------------------------------------------------------
# solving

@dataclass
class CycleSolve:
    co: CycleOCP
    nlp: object                # CollocationNLP or MultiPhaseNLP
    solution: object           # the raw solution (Solution or MultiPhaseSolution)
    stroke: object             # the stroke's Solution
    parameters: dict


def make_nlp(co: CycleOCP, intervals: int | None = None):
    n = intervals or co.settings.intervals
    if co.formulation == "single-phase":
        return CollocationNLP(co.ocp, co.settings.transcription, n)
    mp = cyclic_problem(co)
    if n != co.settings.intervals:
        mp = mp.with_meshes({PHASE: n})
    return MultiPhaseNLP(mp)


def _stroke_of(co, sol):
    return sol if co.formulation == "single-phase" else sol.phase(PHASE)


def _guess_for(co, g):
    return g if co.formulation == "single-phase" else {PHASE: g}


def solve_cycle(st: CycleSettings, formulation: str | None = None, co: CycleOCP | None = None,
                nlp=None, guess=None, constants: dict | None = None, progress=None,
                coarse_intervals: int = 10) -> CycleSolve:
    """Build (unless given) and solve the cycle. Without a ``guess``: the no-push stroke at
    ``v0_guess``, solved first on ``coarse_intervals`` and interpolated onto the mesh (as the
    push problems do)."""
    co = co or build_cycle_ocp(st, formulation)
    nlp = nlp or make_nlp(co)
    opts = st.ipopt
    g = guess
    if g is None:
        ref = reference_stroke(st)
        g = _guess_for(co, guess_from_reference(co, ref))
        if coarse_intervals and st.intervals > coarse_intervals:
            coarse = make_nlp(co, coarse_intervals)
            sc = coarse.solve(guess=g, solver_options=opts, callback=progress,
                              constants=constants, jit=st.jit)
            co.stages.append({"intervals": coarse_intervals, "status": sc.status,
                              "iterations": sc.iterations, "solve_s": sc.timings["solve_s"]})
            if sc.success:
                g = _stroke_of(co, sc)
                g = _guess_for(co, g)
    elif co.formulation != "single-phase" and not hasattr(guess, "phases"):
        g = _guess_for(co, guess)
    sol = nlp.solve(guess=g, solver_options=opts, callback=progress, constants=constants,
                    jit=st.jit)
    co.stages.append({"intervals": st.intervals, "status": sol.status,
                      "iterations": sol.iterations, "solve_s": sol.timings["solve_s"]})
    stroke = _stroke_of(co, sol)
    return CycleSolve(co, nlp, sol, stroke, dict(sol.parameters))


# --------------------------------------------------------------------------------------------
# evaluation

def _value(co: CycleOCP, cs: CycleSolve, c: dict, name: str) -> float:
    if name in cs.parameters:
        return float(np.ravel(cs.parameters[name])[0])
    return float(c[name])


def stroke_columns(co, sol, c: dict, psi: float, slope: float, t0: float = 0.0) -> dict:
    """The trajectory columns of a solved stroke, or of a phase of it that starts at ``t0`` [s]
    of the stroke: the time on the stroke's clock, the coordinates and their rates, the CoM's
    position and velocity, the leg's lengths and rates, the energies, the leg force and every
    power, by the statement's pointwise outputs (``co``: the cycle's statement, or the V2
    cycle's; ``c``: its constants' values with the yaw ``psi`` and slope ``slope`` [rad])."""
    q, v = np.atleast_2d(sol.states["q"]), np.atleast_2d(sol.states["v"])
    lam, F = np.atleast_2d(sol.algebraics["lam"]), np.asarray(sol.controls["F_leg"])
    nt = sol.t.size
    t = sol.t + t0
    res = co.outputs.map(nt)(q.T, v.T, t[None, :], lam.T, F[None, :], c["mu"], c["CdA"],
                             psi, slope)
    out = {n: np.array(r) for n, r in zip(co.output_names, res)}
    cols = coordinate_columns(t, co.skier.system.coordinate_labels(), q, v)
    for i, a in enumerate("xyz"):
        cols[f"{a}_cm"] = out["com"][i]
        cols[f"v{a}_cm"] = out["com_velocity"][i]
    cols["speed_cm"] = np.linalg.norm(out["com_velocity"], axis=0)
    for n in ("l", "d", "d_d", "l_d", "kinetic_energy", "potential_energy"):
        cols[n] = out[n].ravel()
    cols["F_leg"] = F
    for n in co.output_names:
        if n.startswith("power_"):
            cols[n] = out[n].ravel()
    return cols


class StrokeEnds(NamedTuple):
    """What a stroke's first and last points give the cycle (:func:`stroke_ends`)."""
    v0: float                  # the steady speed: body 3's velocity at 0 along ski A [m/s]
    v0_plus: float             # the next stroke's: v3(T) . e_B after the transfer [m/s]
    q0_next: np.ndarray        # the next stroke's start, the transfer's coordinates
    qd0_next: np.ndarray       # and rates
    KE0: float                 # kinetic energy at 0 and at T [J]
    KET: float
    dPE: float                 # potential energy's change over the stroke [J]
    transfer_loss: float       # KE(T) - m v0+^2 / 2 [J]
    climb: float               # the track's climb, m g (R1z(T) - R1z(0)) [J]
    steady_change: float       # m (v0+^2 - v0^2) / 2 [J]


def stroke_ends(st: CycleSettings, psi: float, slope: float, first: dict, last: dict, v_first,
                q_last, v_last) -> StrokeEnds:
    """The transfer onto the next stroke and the stroke's energies from its columns at the
    start (``first``, with the rates ``v_first`` there) and at the end (``last``, with the
    coordinates ``q_last`` and rates ``v_last``), yaw ``psi`` and slope ``slope`` [rad]; the
    cycle's one stroke gives both, the V2 cycle its poling and its leg phase."""
    m = st.params.total_mass
    cmap = cycle_map_function(st.params, st.extension0)
    q0_next, qd0_next, v0_plus = (np.array(x).ravel() for x in cmap(q_last, v_last, psi, slope))
    v0_plus = float(v0_plus[0])
    e_A = np.array(ca.DM(ski_direction(psi, slope, 1))).ravel()
    v0 = float(np.dot(v_first[12:15], e_A))
    KE0, KET = float(first["kinetic_energy"][0]), float(last["kinetic_energy"][-1])
    dPE = float(last["potential_energy"][-1] - first["potential_energy"][0])
    transfer_loss = KET - 0.5 * m * v0_plus ** 2
    climb = m * st.params.g * float(last["Rz1"][-1] - first["Rz1"][0])
    steady_change = 0.5 * m * (v0_plus ** 2 - v0 ** 2)
    return StrokeEnds(v0, v0_plus, q0_next, qd0_next, KE0, KET, dPE, transfer_loss, climb,
                      steady_change)


def evaluate(cs: CycleSolve, constants: dict | None = None) -> tuple[dict, dict]:
    """Numbers and columns of a solved cycle: the steady speed, the mean speed, the energy
    flow of one stroke (push, drivers with their positive and negative parts, friction, drag,
    potential change, transfer loss) and its residual, the periodicity residual, the drift.

    Works by quadrature of the powers at the collocation points (the transcription's own rule);
    energies from the end states; the transfer from ``transfer.cycle_map_function``.
    Returns (numbers, columns).
    """
    co, sol = cs.co, cs.stroke
    st = co.settings
    c = dict(co.constants)
    c.update(constants or {})
    psi = _value(co, cs, c, "ski_yaw")
    slope = float(c["track_slope"])
    q, v = np.atleast_2d(sol.states["q"]), np.atleast_2d(sol.states["v"])
    cols = stroke_columns(co, sol, c, psi, slope)
    F = cols["F_leg"]
    powers = [n for n in co.output_names if n.startswith("power_")]
    drift = constraint_drift(sol, _numeric_dae(co, psi, slope))
    cols["drift_position"] = np.max(np.abs(drift.position), axis=1)
    cols["drift_velocity"] = np.max(np.abs(drift.velocity), axis=1)

    work = {n[len("power_"):]: quadrature(sol, cols[n]) for n in powers}
    p_drv = cols["power_drivers"]
    drv_pos, drv_neg = quadrature(sol, np.maximum(p_drv, 0.0)), quadrature(sol, np.minimum(p_drv,
                                                                                          0.0))
    (v0, v0_plus, q0_next, qd0_next, KE0, KET, dPE, transfer_loss, climb,
     steady_change) = stroke_ends(st, psi, slope, cols, cols, v[0], q[-1], v[-1])
    balance = (work["push"] + work["drivers"] + work["friction"] + work["drag"] - dPE
               - transfer_loss - steady_change)
    posture_res = float(np.max(np.abs(q[0] - q0_next)))
    velocity_res = float(np.max(np.abs(v[0] - qd0_next)))
    T = sol.final_time
    distance = float(cols["x_cm"][-1] - cols["x_cm"][0])
    bw = st.params.body_weight
    lo, hi = st.extension_bounds
    tol = 1e-4
    active = []
    if np.max(F) >= st.max_force * (1 - tol):
        active.append("F_leg <= max_force")
    if np.min(F) <= st.max_force * tol:
        active.append("F_leg >= 0")
    if np.max(cols["l"]) >= hi - tol:
        active.append("extension <= max")
    if np.min(cols["l"][1:]) <= lo + tol:
        active.append("extension >= min")
    budget = work["push"] + work["drivers"]
    if budget >= st.power * T - 1e-3 * max(1.0, st.power * T):
        active.append("work budget")
    if st.yaw_free:
        if psi <= st.yaw_bounds[0] + 1e-6:
            active.append("ski_yaw >= min")
        if psi >= st.yaw_bounds[1] - 1e-6:
            active.append("ski_yaw <= max")
    numbers = {
        "status": sol.status if hasattr(sol, "status") else cs.solution.status,
        "success": bool(cs.solution.success), "objective": cs.solution.objective,
        "iterations": cs.solution.iterations, "formulation": co.formulation,
        "steady_speed_mps": v0, "v0_plus_mps": v0_plus, "mean_speed_mps": distance / T,
        "stroke_time_s": T, "ski_yaw_deg": float(np.degrees(psi)),
        "track_slope_deg": float(np.degrees(slope)), "power_w": float(c["power_w"]),
        "work_budget_J": float(c["power_w"]) * T,
        "push_work_J": work["push"],
        "driver_work_J": {"net": work["drivers"], "positive": drv_pos, "negative": drv_neg,
                          "by_driver": {k[len("driver_"):]: v for k, v in work.items()
                                        if k.startswith("driver_")}},
        "friction_work_J": work["friction"], "drag_work_J": work["drag"],
        "potential_change_J": dPE,
        # the track's climb (the whole mass rising with the ski) and the body raised on the
        # leg, which the transfer's reset to the start posture discards
        "potential_change_split_J": {"track_climb": climb,
                                     "posture_reset": dPE - climb},
        "kinetic_change_J": KET - KE0,
        "transfer_loss_J": transfer_loss,
        "energy_balance_residual_J": balance,
        "periodicity_residual": {"speed_mps": abs(v0_plus - v0), "posture": posture_res,
                                 "velocity_mps": velocity_res},
        "peak_force_N": float(np.max(F)), "peak_force_body_weights": float(np.max(F)) / bw,
        "final_extension_m": float(cols["l"][-1]), "final_extension_rate_mps": float(
            cols["l_d"][-1]),
        "distance_m": distance, "active_bounds": active,
        "max_constraint_drift": drift.max_position, "max_velocity_drift": drift.max_velocity,
        "max_drift_at_nodes": drift.max_position_at_nodes,
        "max_velocity_drift_at_nodes": drift.max_velocity_at_nodes,
        "intervals": int(sol.mesh.intervals),
    }
    numbers["transfer_gain_mps"] = transfer_gain(v[-1], psi, slope)
    return numbers, cols


def _numeric_dae(co: CycleOCP, psi: float, slope: float):
    """The stroke's multibody variables with the yaw and slope of a solution put in (the drift
    report evaluates the constraints in the model's own symbols)."""
    d = co.mv.dae
    sym = ca.vertcat(co.symbols["psi"], co.symbols["slope"])
    val = ca.DM([psi, slope])
    C, Q = (ca.substitute([x], [sym], [val])[0] for x in (d.C, d.Q))
    return replace(co.mv, dae=MultibodyDAE(d.q, d.qd, d.t, d.lam, d.M, Q, C, d.names))


def transfer_gain(v_T, psi: float, slope: float) -> float:
    """How much of v0+ the transfer's redirection gives: ``v3(T) . e_B`` minus the speed body 3
    would keep if the next ski pointed along the old one (``v3(T) . e_A``) [m/s]."""
    v3 = np.asarray(v_T, dtype=float)[12:15]
    e_A = np.array(ca.DM(ski_direction(psi, slope, 1))).ravel()
    e_B = np.array(ca.DM(ski_direction(psi, slope, -1))).ravel()
    return float(np.dot(v3, e_B) - np.dot(v3, e_A))


def timed_solve(st: CycleSettings, **kwargs) -> tuple[CycleSolve, float]:
    t0 = time.perf_counter()
    cs = solve_cycle(st, **kwargs)
    return cs, time.perf_counter() - t0


def two_strokes(cols: dict, psi: float) -> dict:
    """The top view of two consecutive strokes from one solved stroke's columns: stroke 1 on
    ski A as solved, stroke 2 on ski B its mirror image (Y -> -Y) translated so that body 3
    keeps its horizontal position at the step (as the transfer does). Returns arrays
    ``t`` (both strokes, 0 .. 2T), ``ski_x, ski_y`` (ski origins), ``body_x, body_y``,
    ``com_x, com_y`` and ``stroke`` (1 or 2) [m, s]."""
    T = float(cols["t"][-1])
    x1, y1 = np.asarray(cols["Rx1"]), np.asarray(cols["Ry1"])
    b_x, b_y = np.asarray(cols["Rx3"]), np.asarray(cols["Ry3"])
    c_x, c_y = np.asarray(cols["x_cm"]), np.asarray(cols["y_cm"])
    dx, dy = b_x[-1] - b_x[0], b_y[-1] - (-b_y[0])

    def second(x, y):
        return x + dx, -y + dy

    out = {"t": np.concatenate([cols["t"], T + np.asarray(cols["t"])]),
           "stroke": np.concatenate([np.ones(x1.size), 2 * np.ones(x1.size)])}
    for key, (x, y) in (("ski", (x1, y1)), ("body", (b_x, b_y)), ("com", (c_x, c_y))):
        x2, y2 = second(x, y)
        out[f"{key}_x"], out[f"{key}_y"] = np.concatenate([x, x2]), np.concatenate([y, y2])
    out["yaw_deg"] = float(np.degrees(psi))
    return out
