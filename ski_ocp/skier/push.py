"""The skate skier's push-profile optimal-control problems (docs/MODELLING.md), on the OCP engine.

The dissertation's leg-extension driver is replaced by an actuated prismatic knee: the skier DAE of
``models/skier.py`` with ``drive_extension=False`` has 16 constraints on 18 coordinates, two
degrees of freedom (the glide s along the ski line and the slider d = |R3 - R2| along the
lower leg's axis), and the control is the leg force ``F_leg(t) >= 0`` pushing the lower leg
and the upper body apart along that axis, with power ``F_leg d'``. Snow friction uses the
normal constraint force (the track-height multiplier) inside the dynamics, air drag acts on
the upper body, gravity on everything. The DAE is collocated by ``ocp/dae.py`` (drift-free
stabilised index-2 form by default, Baumgarte on request).

Problems (task of the ``SkierProblem``):

- ``max-distance``: maximise ``X_cm(T) - X_cm(0) + v_X,cm(T) T_glide``;
- ``min-effort``: minimise ``int F_leg^2 dt`` with a mean CoM X speed at least ``speed_gain``
  above that of the no-push reference (the same stroke with the leg held at l = l(0) by the
  dissertation's extension driver, simulated first).

Both: one stroke of duration T from a glide at v0 along the ski with l(0) = extension[0],
d'(0) = 0; ``0 <= F_leg <= max_force_body_weights m g``, ``l`` within ``control.extension``,
net push work ``int F_leg d' dt <= max_work``. The friction coefficient, drag area, work
budget, glide time, initial state and speed target are OCP constants, so one built NLP serves
a whole sweep (``nlp.solve(constants=...)``).
"""

from __future__ import annotations

import ctypes
import os
import time
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.mechanics.multibody3d import NumericSystem
from ski_ocp.mechanics.multibody3d import simulate as simulate_dae
from ski_ocp.ocp.accuracy import interval_defects
from ski_ocp.ocp.dae import (
    MultibodyDAE,
    add_multibody_dynamics,
    constraint_drift,
    quadrature,
    set_index1_simulation,
)
from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.ocp.options import ipopt_options
from ski_ocp.ocp.statement import OCP
from ski_ocp.skier.build import PUSH_TASKS, SkierSetup
from ski_ocp.skier.model import TRACK_HEIGHT, SkaterParameters, Skier
from ski_ocp.skier.simulation import simulate
from ski_ocp.skier.tables import coordinate_columns

TASKS = PUSH_TASKS
SKIER_MUMPS = {"mumps_pivot_order": 5, "mumps_pivtol": 1e-4, "mumps_mem_percent": 400}
# Ipopt options for the skier DAE whatever the linear solver. constr_mult_init_max 0: the
# least-squares estimate of the constraint multipliers costs one KKT factorisation per stage
# and exceeds Ipopt's bound anyway, so it was thrown away (y0 = 0); min_refinement_steps 0:
# iterative refinement only where the residual ratio asks for it (Ipopt still checks every
# solve). Same iterates and optima, less time (docs/BENCH.md, "Ipopt options of the skier").
SKIER_IPOPT = {"constr_mult_init_max": 0, "min_refinement_steps": 0}
# the coarse stage of a cold solve_push by task (see solve_push)
COARSE_INTERVALS = {"max-distance": 0, "min-effort": 10}


def skier_solver(solver) -> tuple[dict, bool | str]:
    """(Ipopt options, JIT setting) of the skater's NLPs from a problem's ``solver:`` section:
    SKIER_IPOPT and, for MUMPS, SKIER_MUMPS under the section's own options; the BLAS set to
    one thread (see ``single_threaded_blas``); ``solver.jit`` as the skater reads it."""
    ipopt = ipopt_options(solver, **SKIER_IPOPT,
                          **(SKIER_MUMPS if solver.linear_solver == "mumps" else {}))
    single_threaded_blas()
    return ipopt, skier_jit(solver.jit)


def skier_jit(jit):
    """The skier's reading of ``solver.jit``: true and false as given; ``auto`` (the default)
    uses a library an earlier ``solver.jit: true`` run left in the cache and otherwise solves
    interpreted, without starting a compile (the jumper's ``auto`` compiles in the background):
    the skater's libraries take long to compile, which the command would wait for at its end,
    for a solve that compiled is only some 25 % faster (docs/BENCH.md, "JIT of the skier")."""
    return "cached" if jit == "auto" else jit


def single_threaded_blas() -> bool:
    """Run the BLAS under casadi's MUMPS on one thread (OpenBLAS' default is one per core).

    The skier DAE's KKT systems have dense fronts of a few hundred rows, where OpenBLAS'
    threads spin: they slowed the factorisations and made the result depend on thread timing
    (docs/BENCH.md, "One BLAS thread for the skier"). Process-wide and idempotent; returns
    False where casadi's OpenBLAS is not found (other platforms, other builds).
    """
    path = os.path.join(os.path.dirname(ca.__file__), "libcasadi-tp-openblas.so.0")
    try:
        lib = ctypes.CDLL(path)
        lib.openblas_set_num_threads(1)
    except (OSError, AttributeError):
        return False
    return True


# --------------------------------------------------------------------------------------------
# settings from the problem file

class Resistances:
    """The friction coefficient and drag area in force for a settings dataclass with
    ``params``, ``friction`` and ``drag`` (0 where switched off): the push's and the cycle's."""

    @property
    def mu(self) -> float:
        return self.params.mu if self.friction else 0.0

    @property
    def CdA(self) -> float:
        return self.params.CdA if self.drag else 0.0


@dataclass(kw_only=True)
class StrokeSettings(Resistances):
    """The settings the push problems and the cycle share (keyword fields): the DAE's form,
    friction and drag on or off, the transcription and its mesh, Ipopt's options and the
    JIT."""
    dae: str
    friction: bool
    drag: bool
    transcription: object
    intervals: int
    ipopt: dict
    jit: bool | str = False           # skier_jit(solver.jit) (ocp/jit.py)


@dataclass
class PushSettings(StrokeSettings):
    """Everything the push problems read from a validated SkierProblem."""
    params: SkaterParameters          # the actuated model (drive_extension False)
    task: str
    v0: float
    extension0: float                 # l(0)
    extension_bounds: tuple
    max_force: float                  # N
    max_work: float
    glide_time: float
    speed_gain: float


def settings(setup: SkierSetup) -> PushSettings:
    """The push problems' settings from a skier setup (:func:`~ski_ocp.skier.build.build_setup`
    checked the start extension, the friction coefficient and the transcription)."""
    problem = setup.problem
    if problem.task not in TASKS:
        raise InputError(f"the push OCP solves {TASKS}, not {problem.task!r}", field="task")
    l0, (lo, hi) = setup.extension0, setup.extension_bounds
    opts = dict(setup.parameters)
    opts["duration"] = problem.stroke.duration
    mu = problem.snow.mu
    params = replace(SkaterParameters(), mu=mu, drive_extension=False, **opts)
    c, s = problem.control, problem.solver
    # MUMPS for the skier DAE's KKT systems (SKIER_MUMPS): METIS ordering and a pivot
    # tolerance of 1e-4 (stabler pivots, fewer re-factorisations), and the workspace the
    # delayed pivots need (docs/MODELLING.md, "Solver speed of the skier problems").
    ipopt, jit = skier_solver(s)
    tr = setup.transcription
    return PushSettings(params=params, task=problem.task, v0=problem.stroke.v0, extension0=l0,
                        extension_bounds=(lo, hi),
                        max_force=c.max_force_body_weights * params.body_weight,
                        max_work=c.max_work, glide_time=c.glide_time, speed_gain=c.speed_gain,
                        dae=c.dae, friction=problem.snow.friction, drag=problem.air.drag,
                        transcription=tr, intervals=problem.transcription.intervals, ipopt=ipopt,
                        jit=jit)


# --------------------------------------------------------------------------------------------
# the no-push reference stroke

def reference_stroke(st: PushSettings, t_eval=None):
    """The same stroke with the leg held at l(0) by the dissertation's extension driver, no push."""
    ref_params = replace(st.params, drive_extension=True, mu=st.mu, CdA=st.CdA,
                         leg_extension=(st.extension0, st.extension0))
    t_eval = np.linspace(0.0, ref_params.duration, 401) if t_eval is None else t_eval
    return simulate(st.v0, ref_params.duration, push=None, friction=st.friction, drag=st.drag,
                    t_eval=t_eval, skier=Skier(ref_params))


# --------------------------------------------------------------------------------------------
# the OCP

@dataclass
class PushOCP:
    ocp: OCP
    mv: object                 # MultibodyVariables
    skier: Skier
    F: ca.SX                   # the OCP control F_leg
    W: ca.SX                   # push-work state
    settings: PushSettings
    outputs: ca.Function       # point outputs (see _output_function)
    output_names: list
    constants: dict            # name -> value used at build
    # (intervals, status, iterations, solve_s) per solve
    stages: list = field(default_factory=list)
    forces: object = None      # the statement's ExtraForces (the poles), if any


class ModelSymbols(NamedTuple):
    """The push model's symbols: the leg force, the friction coefficient and drag area (the
    model is built per unit of them) and the constraint multipliers."""
    F: ca.SX
    mu: ca.SX
    CdA: ca.SX
    lam: ca.SX


class PushForces(NamedTuple):
    """The push model's generalised forces by kind (gravity, friction, drag, leg), the snow's
    normal force and the friction and drag forces."""
    Q: dict
    N: object
    friction: ca.SX
    drag: ca.SX


def _model_symbols(skier: Skier) -> ModelSymbols:
    s = skier.system
    F_sym = ca.SX.sym("F_leg_model")
    mu_sym, cda_sym = ca.SX.sym("mu_model"), ca.SX.sym("CdA_model")
    lam = ca.SX.sym("lam", s.m)
    return ModelSymbols(F_sym, mu_sym, cda_sym, lam)


def _forces(skier: Skier, F_sym, mu_sym, cda_sym, lam) -> PushForces:
    """Generalised forces with friction and drag linear in mu and CdA (built with 1.0)."""
    s, p = skier.system, skier.params
    N = (skier.normal_force_from_multipliers(lam) if p.normal_force == "constraint"
         else p.body_weight)
    # Skier was built with mu = CdA = 1, so these are per unit of the coefficients
    f_fric = mu_sym * skier.friction_force(N)
    f_drag = cda_sym * skier.drag_force()
    Q = {"gravity": sum(s.point_force(b, ca.DM([0, 0, -b.mass * p.g])) for b in s.bodies),
         "friction": s.point_force(skier.ski, f_fric), "drag": s.point_force(skier.upper, f_drag),
         "leg": skier.leg_force(F_sym)}
    return PushForces(Q, N, f_fric, f_drag)


class ExtraForces:
    """Further generalised forces on the skier in a push or cycle statement (the poles,
    ``skier/poles.py``): :meth:`declare` adds their controls and parameters to the statement
    before its dynamics and returns the generalised force (model symbols, 18) with the map of
    its own model symbols to OCP symbols (``add_multibody_dynamics(..., extra=...)``);
    :meth:`constrain` adds their constraints after the dynamics and returns their work on the
    skier (an OCP expression at the final time, 0 for none), which the statement's work budget
    counts beside the leg's."""

    def declare(self, ocp: OCP, skier: Skier, q0) -> tuple:
        raise NotImplementedError

    def constrain(self, ocp: OCP, mv, work_bound) -> ca.SX:
        raise NotImplementedError

    def power(self, mv) -> ca.SX:
        """Their power on the skier, an OCP expression (after :meth:`declare`)."""
        raise NotImplementedError


def build_push_ocp(st: PushSettings, reference=None, dae: str | None = None,
                   forces: ExtraForces | None = None) -> PushOCP:
    """The OCP of ``st.task``; ``reference`` (the no-push stroke) is needed for min-effort.
    ``forces`` adds further generalised forces (the poles) to the dynamics and their work to
    the budget ``int F_leg d' dt + W_extra <= max_work``; without them, the push alone."""
    method = dae or st.dae
    unit = replace(st.params, mu=1.0, CdA=1.0)
    skier = Skier(unit)
    s = skier.system
    F_sym, mu_sym, cda_sym, lam = _model_symbols(skier)
    Q, N, f_fric, f_drag = _forces(skier, F_sym, mu_sym, cda_sym, lam)
    q0, qd0 = Skier(st.params).consistent_actuated_state(st.v0, st.extension0, 0.0)
    ocp = OCP(name="stroke")
    T = st.params.duration
    ocp.fixed_time(T)
    mu_c = ocp.constant("mu", 1, st.mu)
    cda_c = ocp.constant("CdA", 1, st.CdA)
    work_c = ocp.constant("max_work", 1, st.max_work)
    glide_c = ocp.constant("glide_time", 1, st.glide_time)
    q_init = ocp.constant("q_init", s.n, q0)
    v_init = ocp.constant("v_init", s.n, qd0)
    bw = st.params.body_weight
    F = ocp.control("F_leg", lb=0.0, ub=st.max_force, scale=bw, init=0.9 * bw)
    Qtot = Q["gravity"] + Q["friction"] + Q["drag"] + Q["leg"]
    extra = {F_sym: F, mu_sym: mu_c, cda_sym: cda_c}
    if forces is not None:
        Q_extra, extra_map = forces.declare(ocp, skier, q0)
        Qtot, extra = Qtot + Q_extra, {**extra, **extra_map}
    Qtot = Qtot + s.quadratic_velocity_vector()
    dae_model = MultibodyDAE(s.q, s.qd, s.t, lam, s.mass_matrix(), Qtot, s.C(), s.constraint_names)
    mv = add_multibody_dynamics(ocp, dae_model, method, extra=extra,
                                q_scale=1.0, v_scale=1.0, lam_scale=100.0, residual_scale=100.0,
                                q_init=q0, v_init=qd0)
    W = ocp.state("W_push", scale=100.0, kind="energy")
    d_rate = mv.expr(skier.slider_rate())
    ocp.set_der(W, F * d_rate)
    # the accuracy check re-integrates each interval in the index-1 form (cheap, in C)
    set_index1_simulation(ocp, mv, {"W_push": F * d_rate})
    ocp.initial_state(mv.q, q_init)
    ocp.initial_state(mv.v, v_init)
    ocp.initial_state(W, 0.0)
    lo, hi = st.extension_bounds
    ocp.subject_to_path(mv.expr(skier.extension_length()), lo, hi, name="extension")
    W_extra = 0.0 if forces is None else forces.constrain(ocp, mv, work_c)
    ocp.subject_to_final(W + W_extra - work_c, -np.inf, 0.0, scale=100.0, name="work budget")
    com, vcom = mv.expr(s.centre_of_mass()), mv.expr(s.centre_of_mass_velocity())
    x0_cm = float(np.asarray(ca.Function("c", [s.q], [s.centre_of_mass()])(q0)).ravel()[0])
    constants = {"mu": st.mu, "CdA": st.CdA, "max_work": st.max_work, "glide_time": st.glide_time,
                 "q_init": q0, "v_init": qd0}
    if st.task == "max-distance":
        ocp.minimize_mayer(-(com[0] - x0_cm + vcom[0] * glide_c), name="-distance")
    else:
        if reference is None:
            raise ValueError("min-effort needs the no-push reference stroke")
        target = reference.distance / T + st.speed_gain
        speed_c = ocp.constant("mean_speed_min", 1, target)
        constants["mean_speed_min"] = target
        ocp.subject_to_final((com[0] - x0_cm) / T - speed_c, 0.0, np.inf, name="mean speed")
        ocp.minimize_lagrange((F / bw) ** 2, name="effort")
    outputs, names = _output_function(skier, F_sym, mu_sym, cda_sym, lam, N, f_fric, f_drag)
    return PushOCP(ocp, mv, skier, F, W, st, outputs, names, constants)


def constants_for(po: PushOCP, v0: float | None = None, **changes) -> tuple[dict, object]:
    """Constants of ``po``'s NLP for another initial glide speed (and/or mu, CdA, max_work,
    glide_time), so that a sweep re-solves one built NLP: the consistent initial state for
    ``v0`` and, for min-effort, the speed target from that speed's own no-push stroke.
    Returns (constants, reference stroke of the new settings)."""
    st = replace(po.settings, v0=po.settings.v0 if v0 is None else float(v0))
    c = dict(po.constants)
    for k, v in changes.items():
        if k not in ("mu", "CdA", "max_work", "glide_time"):
            raise InputError("not a push-OCP constant", field=k)
        c[k] = float(v)
    params = replace(st.params, mu=c["mu"] if st.friction else 0.0,
                     CdA=c["CdA"] if st.drag else 0.0)
    st = replace(st, params=params)
    q0, qd0 = Skier(st.params).consistent_actuated_state(st.v0, st.extension0, 0.0)
    c["q_init"], c["v_init"] = q0, qd0
    ref = reference_stroke(st)
    if "mean_speed_min" in c:
        c["mean_speed_min"] = ref.distance / st.params.duration + st.speed_gain
    return c, ref


def _output_function(skier, F_sym, mu_sym, cda_sym, lam, N, f_fric, f_drag):
    """Named pointwise outputs of (q, v, t, lam, F, mu, CdA): what the result tables hold."""
    s = skier.system
    v1, v3 = s.body(skier.ski).Rd, s.body(skier.upper).Rd
    e_leg = (s.body(skier.upper).R - s.body(skier.leg).R) / skier.slider_length()
    Cq_v = ca.mtimes(s.Cq(), s.qd)
    outs = {"com": s.centre_of_mass(), "com_velocity": s.centre_of_mass_velocity(),
            "s": skier.glide_coordinate,
            "sd": ca.mtimes(ca.jacobian(skier.glide_coordinate, s.q), s.qd),
            "N": N if isinstance(N, ca.SX) else ca.SX(N), "friction": f_fric, "drag": f_drag,
            "push": F_sym * e_leg, "l": skier.extension_length(), "d": skier.slider_length(),
            "d_d": skier.slider_rate(),
            "power_push": F_sym * skier.slider_rate(), "power_friction": ca.dot(f_fric, v1),
            "power_drag": ca.dot(f_drag, v3),
            "kinetic_energy": 0.5 * ca.mtimes([s.qd.T, s.mass_matrix(), s.qd]),
            "potential_energy": s.potential_energy(skier.params.g)}
    for k, c in enumerate(s.constraints):
        if c.rheonomic:
            # power of driver k on the system: -lam_k Cq_k q' (= lam_k Ct_k on C' = 0)
            outs[f"power_{c.name}"] = -lam[k] * Cq_v[k]
    for group, idx in s.groups().items():
        sel = ca.DM.zeros(s.m)
        sel[idx] = 1
        Qg = -ca.mtimes(s.Cq().T, lam * sel)
        outs[f"reaction_{group}"] = Qg[12:15]          # net force of the group on body 3
    f = ca.Function("push_outputs", [s.q, s.qd, s.t, lam, F_sym, mu_sym, cda_sym],
                    list(outs.values()),
                    ["q", "qd", "t", "lam", "F", "mu", "CdA"], list(outs))
    return f, list(outs)


# --------------------------------------------------------------------------------------------
# initial guess from the reference stroke

def guess_from_reference(po: PushOCP, ref) -> dict:
    """States, multipliers and a leg force from the no-push stroke (leg held at l(0)).

    The reference's first 16 constraints are those of the actuated model; its extension
    driver's reaction on the upper body, projected on the leg axis, is the leg force that
    would hold l fixed, a feasible-looking F_leg(t).
    """
    s = po.skier.system
    R3, R2 = ref.q[12:15], ref.q[6:9]
    e = (R3 - R2) / np.linalg.norm(R3 - R2, axis=0)
    F_hold = np.sum(ref.reactions["leg_extension"][2] * e, axis=0)
    F_hold = np.clip(F_hold, 0.0, po.settings.max_force)
    work = np.concatenate([[0.0], np.cumsum(np.diff(ref.t) * 0.0)])
    return {"t": ref.t, "q": ref.q.T, "v": ref.qd.T, "der(v)": ref.qdd.T, "lam": ref.lam[:s.m].T,
            "F_leg": F_hold, "W_push": work}


# --------------------------------------------------------------------------------------------
# evaluation of a solution

@dataclass
class PushStroke:
    """A solved push stroke: columns at the solution's state points, budget, drift."""
    columns: dict
    energy: dict
    drift: object
    distance: float
    objective_distance: float
    final_speed: float
    mean_speed: float


def evaluate(po: PushOCP, sol, constants: dict | None = None) -> PushStroke:
    c = dict(po.constants)
    c.update(constants or {})
    s = po.skier.system
    q, v = np.atleast_2d(sol.states["q"]), np.atleast_2d(sol.states["v"])
    lam, F = np.atleast_2d(sol.algebraics["lam"]), np.asarray(sol.controls["F_leg"])
    nt = sol.t.size
    res = po.outputs.map(nt)(q.T, v.T, sol.t[None, :], lam.T, F[None, :], c["mu"], c["CdA"])
    out = {n: np.array(r) for n, r in zip(po.output_names, res)}
    cols = coordinate_columns(sol.t, s.coordinate_labels(), q, v)
    for i, a in enumerate("xyz"):
        cols[f"{a}_cm"] = out["com"][i]
    for i, a in enumerate("xyz"):
        cols[f"v{a}_cm"] = out["com_velocity"][i]
    cols["speed_cm"] = np.linalg.norm(out["com_velocity"], axis=0)
    cols["s"], cols["sd"], cols["N"] = (out["s"].ravel(), out["sd"].ravel(),
                                        np.broadcast_to(out["N"].ravel(), (nt,)).copy())
    for kind in ("friction", "drag", "push"):
        for i, a in enumerate("xyz"):
            cols[f"{kind}_{a}"] = out[kind][i]
    for name in po.output_names:
        if name.startswith("reaction_"):
            for i, a in enumerate("xyz"):
                cols[f"{name}_{a}"] = out[name][i]
    drift = constraint_drift(sol, po.mv)
    cols["drift_position"] = np.max(np.abs(drift.position), axis=1)
    cols["drift_velocity"] = np.max(np.abs(drift.velocity), axis=1)
    cols["kinetic_energy"] = out["kinetic_energy"].ravel()
    cols["potential_energy"] = out["potential_energy"].ravel()
    power_names = [n for n in po.output_names if n.startswith("power_")]
    for n in power_names:
        cols[n] = out[n].ravel()
    cols["F_leg"], cols["l"], cols["d"], cols["d_d"] = (F, out["l"].ravel(), out["d"].ravel(),
                                                        out["d_d"].ravel())
    cols["W_push"] = np.asarray(sol.states["W_push"])
    # energy budget: works by the collocation quadrature, energies from the end states
    work = {n[len("power_"):]: quadrature(sol, cols[n]) for n in power_names}
    drivers = sum(v for k, v in work.items() if k not in ("push", "friction", "drag"))
    dKE = float(cols["kinetic_energy"][-1] - cols["kinetic_energy"][0])
    dPE = float(cols["potential_energy"][-1] - cols["potential_energy"][0])
    balance = work["push"] + drivers + work["friction"] + work["drag"] - dPE - dKE
    energy = {"push_work_J": work["push"], "driver_work_J": drivers,
              "driver_work_by_driver_J": {k: v for k, v in work.items()
                                          if k not in ("push", "friction", "drag")},
              "friction_loss_J": -work["friction"], "drag_loss_J": -work["drag"],
              "potential_change_J": dPE, "kinetic_change_J": dKE, "balance_residual_J": balance,
              "push_work_state_J": float(cols["W_push"][-1]),
              "effort_N2s": quadrature(sol, F ** 2)}
    distance = float(cols["x_cm"][-1] - cols["x_cm"][0])
    T = sol.final_time
    return PushStroke(cols, energy, drift, distance,
                      distance + float(cols["vx_cm"][-1]) * c["glide_time"],
                      float(cols["speed_cm"][-1]), distance / T)


def interval_check(sol, rtol=1e-8, atol=1e-10) -> dict:
    """The quick accuracy check of a solved push: every mesh interval re-integrated from the
    solution's state at its start with its own F_leg (cvodes on the index-1 form, the
    solution's constants) against the solution's state at its end; the largest defect by
    kind (position [m, rad], velocity [m/s, rad/s], energy [J]) and the worst interval."""
    t0 = time.perf_counter()
    d = interval_defects(sol, rtol=rtol, atol=atol)
    return {"max_interval_defect": d.max_by_kind, "worst_interval": d.worst_interval,
            "integrator": d.integrator, "rtol": rtol, "wall_time_s": time.perf_counter() - t0}


def resimulation(po: PushOCP, sol, constants: dict | None = None, rtol=1e-10, atol=1e-11):
    """Forward simulation of the index-1 DAE (no projection, no stabilisation) with the
    optimal F_leg(t): its drift and how far it ends from the collocation solution."""
    c = dict(po.constants)
    c.update(constants or {})
    st = po.settings
    sk = Skier(replace(st.params, mu=c["mu"], CdA=c["CdA"]))
    s, p = sk.system, sk.params
    F_sym = ca.SX.sym("F_leg")
    coupled = p.normal_force == "constraint" and c["mu"] > 0
    Q = sk.generalised_forces(friction=c["mu"] > 0 and not coupled, drag=c["CdA"] > 0)
    Qe = Q["gravity"] + Q["friction"] + Q["drag"] + sk.leg_force(F_sym)
    B = None
    if coupled:
        grad = ca.jacobian(s.constraints[TRACK_HEIGHT].expr, s.body(sk.ski).R)
        B = ca.SX.zeros(s.n, s.m)
        B[:, TRACK_HEIGHT] = -ca.norm_2(grad) * s.point_force(sk.ski, sk.friction_force(1.0))
    num = NumericSystem(s, Qe, F_sym, B)
    if coupled:
        num.unilateral = TRACK_HEIGHT
    q0, v0 = np.asarray(c["q_init"], float), np.asarray(c["v_init"], float)
    T = sol.final_time
    nodes = T * sol.mesh.breakpoints
    t_eval = np.unique(np.concatenate([np.linspace(0, T, 81), nodes]))
    U = np.asarray(sol.blocks["U"]).ravel()

    def push(t):
        k = int(np.clip(sol.mesh.interval_of(np.array([t / T]))[0], 0, U.size - 1))
        return np.array([U[k]])

    t0 = time.perf_counter()
    traj = simulate_dae(num, q0, v0, t_eval, push, rtol=rtol, atol=atol, projection=False,
                        max_step=float(np.min(np.diff(nodes))) / 4)
    f_com = ca.Function("com", [s.q, s.qd], [s.centre_of_mass(), s.centre_of_mass_velocity()])
    com, vcom = (np.array(x) for x in f_com.map(t_eval.size)(traj.q, traj.qd))
    qT_sol = np.atleast_2d(sol.states["q"])[-1]
    return {"max_position_drift": float(np.max(np.abs(traj.drift_position))),
            "max_velocity_drift": float(np.max(np.abs(traj.drift_velocity))),
            "distance_m": float(com[0, -1] - com[0, 0]),
            "final_speed_mps": float(np.linalg.norm(vcom[:, -1])),
            "max_final_coordinate_deviation": float(np.max(np.abs(traj.q[:, -1] - qT_sol))),
            "wall_time_s": time.perf_counter() - t0, "t": t_eval, "com": com}


# --------------------------------------------------------------------------------------------
# solving and the RunResult

@dataclass
class PushSolve:
    """A solved push: its OCP, the NLP, the solution and the no-push reference stroke."""
    po: PushOCP
    nlp: CollocationNLP
    solution: object
    reference: object


def solve_push(st: PushSettings, reference=None, dae: str | None = None, progress=None,
               intervals: int | None = None, guess=None, nlp=None, po=None, constants=None,
               coarse_intervals: int | None = None) -> PushSolve:
    """Build (unless given) and solve.

    Without a ``guess`` the problem is first solved on ``coarse_intervals`` (default: the
    task's ``COARSE_INTERVALS``; 0 for none) from the no-push stroke and that optimum
    interpolated onto the requested mesh. Under the old solver options (AMD ordering, threaded
    BLAS) that stage was needed: skate-push-max-distance at 40 intervals took 22 + 33
    iterations (11 s) instead of 106-165 (90-100 s) from the reference stroke directly. Under
    the current ones (SKIER_MUMPS, SKIER_IPOPT, one BLAS thread) max-distance goes straight to
    the same optimum (|delta| < 3e-13 m and m/s) in fewer iterations and less time: 28 instead
    of 21 + 27 (2.8 s instead of 3.2 s of Ipopt time, median of 3) at 40 intervals, the same
    at v0 = 4 ... 6 m/s, at 20 and 80 intervals and with max_work 40 J. Min-effort keeps the
    coarse stage: directly it is 0.1 s faster at 40 intervals but 0.5 s slower at 80, and its
    optimum moves by 7e-9 m.
    """
    if coarse_intervals is None:
        coarse_intervals = COARSE_INTERVALS.get(st.task, 10)
    if reference is None:
        reference = reference_stroke(st)
    if po is None:
        po = build_push_ocp(st, reference, dae)
    n_target = nlp.sizes["N"] if nlp is not None else (intervals or st.intervals)
    g = guess
    if g is None:
        g = guess_from_reference(po, reference)
        if coarse_intervals and n_target > coarse_intervals:
            coarse = CollocationNLP(po.ocp, st.transcription, coarse_intervals)
            sc = coarse.solve(guess=g, solver_options=st.ipopt, callback=progress,
                              constants=constants, jit=st.jit)
            po.stages.append({"intervals": coarse_intervals, "status": sc.status,
                              "iterations": sc.iterations, "solve_s": sc.timings["solve_s"]})
            if sc.success:
                g = sc
    if nlp is None:
        nlp = CollocationNLP(po.ocp, st.transcription, n_target)
    sol = nlp.solve(guess=g, solver_options=st.ipopt, callback=progress, constants=constants,
                    jit=st.jit)
    po.stages.append({"intervals": n_target, "status": sol.status, "iterations": sol.iterations,
                      "solve_s": sol.timings["solve_s"]})
    return PushSolve(po, nlp, sol, reference)


def point_numbers(po: PushOCP, sol, constants: dict | None = None,
                  reference=None) -> tuple[dict, PushStroke]:
    """The scalar results of one solved push stroke, under the names of ``run``'s summary:
    distances with and without the glide term beside the no-push reference (of the same
    constants), the push profile's peak, timing, impulse and work, the energy budget and the
    drift. What a sweep point records; ``constants`` as given to ``nlp.solve`` (default: the
    build's), ``reference`` the no-push stroke at those constants (computed if None).
    Returns (numbers, PushStroke)."""
    c = dict(po.constants)
    c.update(constants or {})
    st = po.settings
    ps = evaluate(po, sol, c)
    v0 = float(ps.columns["sd"][0])      # the glide speed the constants start from
    if reference is None:
        params = replace(st.params, mu=c["mu"], CdA=c["CdA"])
        reference = reference_stroke(replace(st, v0=v0, params=params))
    T, bw = sol.final_time, st.params.body_weight
    ref = reference
    ref_obj = ref.distance + float(ref.com_velocity[0, -1]) * c["glide_time"]
    F = ps.columns["F_leg"]
    push_work = ps.energy["push_work_J"]
    out = {
        "status": sol.status, "success": bool(sol.success), "objective": sol.objective,
        "iterations": sol.iterations, "nlp_constraint_violation": sol.constraint_violation,
        "dae": st.dae, "intervals": sol.nlp.sizes["N"] if sol.nlp is not None else None,
        "v0_mps": v0, "duration_s": T, "ski_yaw_deg": st.params.ski_yaw_deg,
        "mu": c["mu"], "CdA": c["CdA"], "max_work_J": c["max_work"],
        "glide_time_s": c["glide_time"],
        "distance_m": ps.distance, "distance_with_glide_m": ps.objective_distance,
        "final_speed_mps": ps.final_speed, "final_vx_cm_mps": float(ps.columns["vx_cm"][-1]),
        "mean_vx_cm_mps": ps.mean_speed,
        "no_push_distance_m": ref.distance, "no_push_distance_with_glide_m": ref_obj,
        "no_push_final_speed_mps": ref.final_speed,
        "distance_gain_m": ps.distance - ref.distance,
        "distance_with_glide_gain_m": ps.objective_distance - ref_obj,
        "distance_with_glide_gain_percent": 100.0 * (ps.objective_distance - ref_obj) / ref_obj,
        "mean_speed_gain_mps": ps.mean_speed - ref.distance / T,
        "peak_F_leg_N": float(np.max(F)), "peak_F_leg_body_weights": float(np.max(F)) / bw,
        "t_peak_F_leg_s": float(sol.t[int(np.argmax(F))]),
        "push_impulse_Ns": quadrature(sol, F),
        "mean_F_leg_body_weights": quadrature(sol, F) / T / bw,
        "push_work_J": push_work,
        "push_work_centroid_s": (quadrature(sol, sol.t * ps.columns["power_push"])
                                 / max(abs(push_work), 1e-12)),
        "effort_N2s": ps.energy["effort_N2s"],
        "driver_work_J": ps.energy["driver_work_J"],
        "friction_loss_J": ps.energy["friction_loss_J"],
        "drag_loss_J": ps.energy["drag_loss_J"], "kinetic_change_J": ps.energy["kinetic_change_J"],
        "potential_change_J": ps.energy["potential_change_J"],
        "energy_balance_residual_J": ps.energy["balance_residual_J"],
        "max_extension_m": float(np.max(ps.columns["l"])),
        "min_extension_m": float(np.min(ps.columns["l"])),
        "max_constraint_drift": ps.drift.max_position, "max_velocity_drift": ps.drift.max_velocity,
        "max_drift_at_nodes": ps.drift.max_position_at_nodes,
        "max_velocity_drift_at_nodes": ps.drift.max_velocity_at_nodes,
    }
    out.update(_force_bound_timing(po, sol))
    if "mean_speed_min" in c:
        out["mean_speed_target_mps"] = float(c["mean_speed_min"])
    return out, ps


def _force_bound_timing(po: PushOCP, sol, rel_tol: float = 1e-4) -> dict:
    """When the push sits on its upper bound F_leg = max_force: the first time it gets there
    and the total time it stays. Where the optimum saturates the bound on several intervals,
    the time of the largest F_leg (``t_peak_F_leg_s``) is picked by solver noise among equal
    values; these two are not. From the per-interval controls (piecewise constant or, for
    linear controls, their interval means)."""
    T = sol.final_time
    edges = T * np.asarray(sol.mesh.breakpoints, dtype=float)
    U = np.asarray(sol.blocks["U"], dtype=float).reshape(edges.size - 1, -1).mean(axis=1)
    at = U >= po.settings.max_force * (1.0 - rel_tol)
    h = np.diff(edges)
    return {"t_F_leg_at_bound_s": float(edges[:-1][at][0]) if at.any() else None,
            "F_leg_at_bound_duration_s": float(h[at].sum())}


