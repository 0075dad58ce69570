"""Torque generators with activation in the jumper's OCPs: the table phase and the flight of the
whole jump and the five-link jumper's flights (docs/MODELLING.md, "Torque generators").

Each generator ``<joint>_<ext|flex>`` adds an activation state ``a_<joint>_<ext|flex>`` in
[0, 1] and its rate ``da_<joint>_<ext|flex>`` as a control, ``|a'| <= ACTIVATION_RATE``; the
joint's chain torque is ``c_k (a_e T_max,e(theta, omega_e) - a_f T_max,f(theta, omega_f))``
(:mod:`ski_ocp.jumper.strength`, its sign mapping ``c``). The regulariser is
``1e-3 int sum a^2 dt + 1e-5 int sum a'^2 dt`` (co-contraction costs; smooth activations).

In the air the ankle is the binding's, not the anatomical joint: it keeps the box bound of
``controls.ankle_torque`` as a plain control (``box_joints``); a locked knee's torque stays
the reaction that holds it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ski_ocp.jumper.model import Jumper
from ski_ocp.jumper.schema import JumperProblem
from ski_ocp.jumper.squat import ACTIVATION_RATE_WEIGHT, ACTIVATION_WEIGHT
from ski_ocp.jumper.strength import (
    ANGLE_NAMES,
    DIRECTIONS,
    FACTOR_PREFIX,
    GENERATOR_NAMES,
    JOINTS,
    Strength,
    declare_strength_factors,
    extensor_signs,
    joints_of,
)
from ski_ocp.ocp.sensitivity import envelope_sensitivity
from ski_ocp.ocp.statement import OCP

#: Activation guesses: the extensors partly on, the flexors nearly off.
ACTIVATION_INIT = {"ext": 0.3, "flex": 0.05}


#: The five-link jumper's chain torques (ski_ocp.jumper.statements.KNEE_U_NAMES).
TORQUE_NAMES = ("Ta", "Tk", "Th", "Ts")


def strength_of(problem: JumperProblem) -> Strength:
    """The problem's generators: the defaults times ``strength.scale`` (resolved) with its
    overrides."""
    spec = problem.strength
    overrides = {name: {k: v for k, v in gen.model_dump().items() if v is not None}
                 for name, gen in spec.generators.items()}
    return Strength.default(problem.strength_scale(), overrides,
                            5 if problem.jumper.knee else 4)


def uses_generators(problem: JumperProblem) -> bool:
    """The problem's joints are driven by torque generators (``strength.model``, resolved)."""
    return problem.strength_model() == "generators"


def activation_names(joints) -> list:
    """``a_<joint>_<dir>`` of the joints, extensor first."""
    return [f"a_{j}_{d}" for j in joints for d in DIRECTIONS]


@dataclass
class GeneratorTorques:
    """The generators of one phase: the joints they drive, the activation states and their
    rates by generator name (``<joint>_<dir>``), the chain's joint torques (every joint, the
    box ones' controls included), the available torques by joint and the generators' strength
    factors by name (NLP constants, value 1: ``strength.declare_strength_factors``)."""

    strength: Strength
    joints: tuple                 # joints with generators in this phase
    box_joints: tuple             # joints with a plain torque control (the ankle in the air)
    activations: dict             # name -> SX state
    rates: dict                   # name -> SX control
    torques: ca.SX                # chain torques, one per joint of the jumper
    tmax_ext: dict                # joint -> SX
    tmax_flex: dict
    factors: dict = field(default_factory=dict)    # name -> SX constant (T0's factor)

    def regulariser(self, rate_weight: float = ACTIVATION_RATE_WEIGHT) -> ca.SX:
        """``1e-3 sum a^2 + rate_weight sum a'^2`` (the integrand; the rates' weight 1e-5 on
        the table, ``strength.flight_rate_weight`` in the air)."""
        a = ca.vertcat(*self.activations.values())
        da = ca.vertcat(*self.rates.values())
        return ACTIVATION_WEIGHT * ca.sumsqr(a) + float(rate_weight) * ca.sumsqr(da)


def declare_generators(ocp: OCP, problem: JumperProblem, jumper: Jumper, q, qd,
                       box_joints=(), activation_rate: float | None = None,
                       strength_factors: bool = False) -> GeneratorTorques:
    """Activation states and rate controls of the five-link jumper's generators on ``ocp``
    and the chain's joint torques they make; the joints in ``box_joints`` get a plain control
    within ``controls``' bound instead, a locked knee an algebraic reaction (as
    :func:`ski_ocp.jumper.statements.joint_torques`). ``strength_factors``: each generator's
    T0 times its factor, an NLP constant of value 1 (``strength.declare_strength_factors``),
    for the twin NLP that evaluates the strength sensitivities: the NLP that is solved has
    none, because ``(a factor) T_max`` at factor 1, equal in value, changes the rounding of
    the Jacobian in the last bit (1e-15), and a whole jump's hundreds of iterations then take
    another path."""
    n = jumper.n_links
    strength = strength_of(problem)
    rate = (problem.strength.activation_rate if activation_rate is None
            else float(activation_rate))
    names = TORQUE_NAMES
    all_joints = joints_of(n)
    c = problem.controls
    bounds = {"ankle": c.ankle_torque, "knee": c.knee_torque, "hip": c.hip_torque,
              "shoulder": c.shoulder_torque}
    lo, hi = problem.joint_limits.kappa_deg
    reaction = ("knee",) if lo == hi else ()          # statements.knee_locked
    joints = tuple(j for j in all_joints if j not in box_joints and j not in reaction)
    factors = declare_strength_factors(ocp, joints) if strength_factors else {}
    acts, rates = {}, {}
    a_e, a_f = [], []
    for j in all_joints:
        if j not in joints:
            a_e.append(0.0)
            a_f.append(0.0)
            continue
        for d, col in (("ext", a_e), ("flex", a_f)):
            a = ocp.state(f"a_{j}_{d}", lb=0.0, ub=1.0, init=ACTIVATION_INIT[d])
            acts[f"{j}_{d}"] = a
            # the factor times T0: T = (a factor) T_max, T_max proportional to T0
            col.append(a * factors[f"{j}_{d}"] if factors else a)
    for j in joints:
        for d in DIRECTIONS:
            da = ocp.control(f"da_{j}_{d}", lb=-rate, ub=rate, scale=10.0)
            ocp.set_der(acts[f"{j}_{d}"], da)
            rates[f"{j}_{d}"] = da
    th, thd = q[2:2 + n], qd[2:2 + n]
    T, t_ext, t_flex, _, _ = strength.function(n)(th, thd, ca.vertcat(*a_e), ca.vertcat(*a_f))
    torques = []
    for k, j in enumerate(all_joints):
        if j in joints:
            torques.append(T[k])
        elif j in reaction:
            torques.append(ocp.algebraic(names[k], scale=100.0))
        else:
            b = bounds[j]
            torques.append(ocp.control(names[k], lb=b.lb, ub=b.ub, scale=100.0))
    return GeneratorTorques(strength, joints, tuple(j for j in box_joints if j in all_joints),
                            acts, rates, ca.vertcat(*torques),
                            {j: t_ext[k] * factors.get(f"{j}_ext", 1.0)
                             for k, j in enumerate(all_joints)},
                            {j: t_flex[k] * factors.get(f"{j}_flex", 1.0)
                             for k, j in enumerate(all_joints)},
                            factors)


def box_regulariser(problem: JumperProblem, gt: GeneratorTorques, jumper: Jumper):
    """The torque regulariser's integrand on the phase's plain torque controls (the ankle in
    the air), zero without one."""
    reg = problem.objective.torque_regularisation
    joints = joints_of(jumper.n_links)
    box = [gt.torques[joints.index(j)] for j in gt.box_joints]
    if reg <= 0 or not box:
        return None
    return reg * ca.sumsqr(ca.vertcat(*box))


def fit_activations(strength: Strength, q, qd, torques, n_links: int = 5) -> dict:
    """Activations that make given chain torques (rows: the jumper's joints) at the states
    ``q``, ``qd`` (rows: coordinates, columns: samples): ``a_e = T / T_max,e`` for an extensor
    torque, ``a_f = -T / T_max,f`` for a flexor one, clipped to [0, 1]. Keyed
    ``a_<joint>_<dir>`` (a guess)."""
    q, qd = np.atleast_2d(q), np.atleast_2d(qd)
    nt = q.shape[1]
    ones = np.ones((n_links - 1, nt))
    out = strength.evaluate(q[2:], qd[2:], ones, np.zeros_like(ones), n_links)
    signs = np.asarray(extensor_signs(n_links))
    T = np.asarray(torques, dtype=float).reshape(n_links - 1, nt) * signs[:, None]
    acts = {}
    for k, j in enumerate(joints_of(n_links)):
        acts[f"a_{j}_ext"] = np.clip(np.maximum(T[k], 0.0) / out["Tmax_ext"][k], 0.0, 1.0)
        acts[f"a_{j}_flex"] = np.clip(np.maximum(-T[k], 0.0) / out["Tmax_flex"][k], 0.0, 1.0)
    return acts


__all__ = ["ACTIVATION_INIT", "GeneratorTorques", "JOINTS", "activation_names",
           "box_regulariser", "declare_generators", "fit_activations", "strength_of",
           "uses_generators"]


# -- results ------------------------------------------------------------------------------------
def phase_torques(ph, t, q, qd, acts: dict, strength, u_names) -> np.ndarray:
    """The chain's joint torques (one row per joint) of a phase at times ``t``: its torque
    controls or algebraic variables where it has them (box bounds, the ankle in the air, a
    held posture), the generators' torques from the activations ``acts`` elsewhere."""
    known = {**ph.controls, **ph.algebraics}
    if strength is None or all(k in known for k in u_names):
        return np.vstack([np.ravel(ph.sample(k, t)) for k in u_names])
    n = q.shape[0] - 2
    zeros = np.zeros(t.size)
    a_e = np.vstack([acts.get(f"a_{j}_ext", zeros) for j in joints_of(n)])
    a_f = np.vstack([acts.get(f"a_{j}_flex", zeros) for j in joints_of(n)])
    made = strength.evaluate(q[2:], qd[2:], a_e, a_f, n)["torques"]
    return np.vstack([np.ravel(ph.sample(k, t)) if k in known else made[i]
                      for i, k in enumerate(u_names)])


#: A generator's share of its available torque at or above which it is reported saturated.
SATURATED_SHARE = 0.95


def generator_columns(strength: Strength, q, qd, torques, activations: dict,
                      n_links: int = 5) -> dict:
    """Trajectory columns of the generators at samples (columns of ``q``, ``qd``; chain
    torques ``torques`` one row per joint; ``activations`` ``{a_<joint>_<dir>: samples}`` of
    the phase's generators): ``T_<joint>`` (positive: the extensor's direction),
    ``a_<joint>_<dir>`` and ``Tmax_<joint>_<dir>`` (NaN for a joint the phase drives with a
    plain torque: the ankle in the air), the anatomical angles ``delta, eta`` (``kappa`` and
    ``phi`` are the posture columns) and every angle's rate ``<angle>_rate`` [rad, rad/s]."""
    q, qd = np.atleast_2d(q), np.atleast_2d(qd)
    nt = q.shape[1]
    ones = np.ones((n_links - 1, nt))
    out = strength.evaluate(q[2:], qd[2:], ones, np.zeros_like(ones), n_links)
    signs = extensor_signs(n_links)
    T = np.asarray(torques, dtype=float).reshape(n_links - 1, nt)
    cols = {}
    nan = np.full(nt, np.nan)
    for k, j in enumerate(joints_of(n_links)):
        cols[f"T_{j}"] = signs[k] * T[k]
    for k, j in enumerate(joints_of(n_links)):
        driven = f"a_{j}_ext" in activations
        for d, env in (("ext", out["Tmax_ext"][k]), ("flex", out["Tmax_flex"][k])):
            cols[f"a_{j}_{d}"] = (np.asarray(activations[f"a_{j}_{d}"], dtype=float).ravel()
                                  if driven else nan)
            cols[f"Tmax_{j}_{d}"] = env if driven else nan
    for k, j in enumerate(joints_of(n_links)):
        name = ANGLE_NAMES[j]
        if name in ("delta", "eta"):
            cols[name] = out["angles"][k]
        # omega_ext = -d(angle)/dt for ankle, knee, hip; +d(phi)/dt for the shoulder
        cols[f"{name}_rate"] = (1.0 if j == "shoulder" else -1.0) * out["omega_ext"][k]
    return cols


GENERATOR_UNITS = {
    "T_<joint>": "N m (ankle, knee, hip, shoulder; positive: the extensor's direction)",
    "a_<joint>_<ext|flex>": "activation 0..1 (NaN: no generator in that phase, the ankle in "
                            "the air)",
    "Tmax_<joint>_<ext|flex>": "N m (available torque of the generator at the joint's angle "
                               "and rate)",
    "delta": "rad (ankle dorsiflexion, 90 deg - (th2 - th1))",
    "eta": "rad (hip flexion, th3 - th4)",
    "<delta|kappa|eta|phi>_rate": "rad/s",
}


def generator_report(t, cols: dict, phase_of, n_links: int = 5) -> dict:
    """Per phase and generator: the largest share ``|T| / T_max`` used, the spans of time
    [s] it runs at ``SATURATED_SHARE`` or more; per phase and joint the power ``T omega``
    (peak [W], work [J], trapezoidal over the samples); per phase the summed peak power [W];
    and the generator that limits the take-off (the one saturated longest on the table).
    ``cols``: :func:`generator_columns` at the times ``t``; ``phase_of``: ``{phase: mask of
    the samples}``."""
    t = np.asarray(t, dtype=float)
    joints = joints_of(n_links)
    report = {}
    for phase, mask in phase_of.items():
        tp = t[mask]
        share, saturated, power = {}, {}, {}
        total = np.zeros(tp.size)
        for j in joints:
            T = cols[f"T_{j}"][mask]
            omega = cols[f"{ANGLE_NAMES[j]}_rate"][mask] * (1.0 if j == "shoulder" else -1.0)
            p = T * omega
            total = total + p
            power[j] = {"peak_W": float(np.max(p)), "work_J": float(np.trapezoid(p, tp))}
            if np.all(np.isnan(cols[f"a_{j}_ext"][mask])):
                continue
            for d, used in (("ext", np.maximum(T, 0.0)), ("flex", np.maximum(-T, 0.0))):
                s = used / cols[f"Tmax_{j}_{d}"][mask]
                share[f"{j}_{d}"] = float(np.max(s))
                saturated[f"{j}_{d}"] = _spans(tp, s >= SATURATED_SHARE)
        report[phase] = {"largest_share": share, "saturated_s": saturated,
                         "joint_power": power, "summed_peak_power_W": float(np.max(total))}
    table = report.get("table")
    if table is not None and not table["largest_share"]:
        # a posture held on the table: its torques are inside the envelopes, no activations
        report["limits_takeoff"] = None
    elif table is not None:
        longest = {n: sum(b - a for a, b in spans) for n, spans in table["saturated_s"].items()}
        best = max(longest, key=longest.get) if longest else None
        report["limits_takeoff"] = (
            {"generator": best, "saturated_for_s": longest[best],
             "largest_share": table["largest_share"][best]}
            if best is not None and longest[best] > 0 else
            {"generator": max(table["largest_share"], key=table["largest_share"].get),
             "saturated_for_s": 0.0,
             "largest_share": max(table["largest_share"].values())})
    return report


#: The step of a generator's strength the sensitivities are given for: +10 % of its T0.
SENSITIVITY_STEP = 0.1


def strength_sensitivity(sol, quantity: str, nlp=None) -> dict | None:
    """What 10 % more strength of each generator is worth, in metres of ``quantity`` (the
    jump distance of a whole jump, the height of a squat jump): ``0.1 dQ/d(factor)`` of each
    generator's factor on its T0 (NLP constants ``strength_<joint>_<ext|flex>``, value 1) at
    the solve's optimum, and each joint's (its two generators together), the joints ranked;
    None for a failed solve or one without generators (docs/MODELLING.md, "Strength
    sensitivities").

    By the envelope theorem (:func:`ski_ocp.ocp.sensitivity.envelope_sensitivity`): the
    objective is ``-Q`` plus the activations' regularisers, which do not depend on T0, so
    ``dJ*/d(factor) = -dQ/d(factor)`` but for the change of the regularisers' value as the
    optimum moves (their weights are 1e-3 and 1e-5: the finite differences of re-solves agree
    to a few per cent and better, tests/jumper/test_strength_sensitivity.py). First order, at
    this local optimum: a larger step may change the active bounds or the optimum found.
    Generators of a phase without factors (the landing's) are not included. ``nlp``: the
    solve's twin with the factors (:func:`declare_generators`' ``strength_factors``), where
    the solved NLP has none (:func:`ski_ocp.ocp.sensitivity.envelope_sensitivity`)."""
    if not sol.success or sol.nlp is None:
        return None
    grad = envelope_sensitivity(sol, nlp)
    per_gen = {name: -SENSITIVITY_STEP * float(np.ravel(grad[FACTOR_PREFIX + name])[0])
               for name in GENERATOR_NAMES if FACTOR_PREFIX + name in grad}
    if not per_gen:
        return None
    per_joint = {}
    for name, value in per_gen.items():
        joint = name.rsplit("_", 1)[0]
        per_joint[joint] = per_joint.get(joint, 0.0) + value
    return {"quantity": quantity, "step": "+10 % of the generator's T0",
            "generators": per_gen, "joints": per_joint,
            "joints_ranked": sorted(per_joint, key=per_joint.get, reverse=True),
            "largest_generator": max(per_gen, key=per_gen.get),
            "method": "envelope theorem at the optimum (first order, local)"}


def _spans(t, flags) -> list:
    """[[start, end], ...] [s] of the runs of True in ``flags`` at times ``t``."""
    spans, start = [], None
    for k, f in enumerate(flags):
        if f and start is None:
            start = t[k]
        if not f and start is not None:
            spans.append([float(start), float(t[k - 1])])
            start = None
    if start is not None:
        spans.append([float(start), float(t[-1])])
    return spans
