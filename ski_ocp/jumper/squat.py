"""The lab jump that calibrates the jumper's strength: a squat jump (docs/MODELLING.md,
"Torque generators").

The five-link jumper in ski boots on level ground: the skis are off and link 1 (the feet) is
welded to the ground, flat (``th1 = 0``), so the jump lifts links 2-5 (shanks, thighs,
torso+head, arms) on a fixed ankle. From the in-run crouch, at rest, with the activations that
hold it, the torque generators (:mod:`ski_ocp.jumper.strength`) push until the vertical ankle
reaction reaches zero; the jump height is the ballistic rise of links 2-5's CM after that,
``h = v_y,cm^2 / (2 g)``. The lab protocol: no countermovement (the CM's vertical velocity
``>= 0`` throughout), the push starting at once and lasting at most 0.5 s, the feet unable to
pull (vertical reaction ``>= 0``); no air.

The OCP (``ski_ocp.ocp``): states the link angles ``th2..th5`` and rates, the activations
``a_ext``, ``a_flex`` (one per joint: ankle, knee, hip, shoulder); controls the activation
rates (``|a'| <= 20 /s``); free duration; maximise h with the regulariser
``1e-3 int sum a^2 dt + 1e-5 int sum a'^2 dt``.

:func:`calibrate_scale` finds the strength scale (every T0 multiplied) with which the squat
jump reaches a measured height.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError, SolverError
from ski_ocp.jumper.model import DEFAULT_KNEE_LINKS, Jumper, jumper_chain, posture_angles
from ski_ocp.jumper.strength import FACTOR_PREFIX, JOINTS, Strength, declare_strength_factors
from ski_ocp.mechanics.planar_chain import PlanarChain
from ski_ocp.ocp import LGR, OCP, Solution, solve

#: The in-run crouch (absolute link angles th1..th5 [deg]); the squat jump turns it so that
#: the feet lie flat (th1 = 0), keeping every joint angle.
INRUN_CROUCH_DEG = (-10.0, 55.0, 165.0, 15.0, 190.0)
#: Bounds on the posture angles during the push [deg] (theta: ankle -> hip line against the
#: feet; sigma: that line against the torso; phi: shoulder; kappa: knee flexion), those of the
#: jumper's take-off on the table (docs/PROBLEMS.md, ``joint_limits``).
POSTURE_BOUNDS_DEG = {"theta": (5.0, 150.0), "sigma": (-15.0, 120.0), "phi": (30.0, 240.0),
                      "kappa": (0.0, 130.0)}
#: Largest activation rate [1/s]: a full ramp takes at least 50 ms.
ACTIVATION_RATE = 20.0
#: The lab protocol's longest push [s].
MAX_DURATION = 0.5
#: The joints that may only extend with ``push="at-once"`` (their extensors concentric from
#: the start: the legs straighten from the crouch, never flex further first).
EXTENDING_JOINTS = ("knee", "hip")
#: The readings of "the push starts at once" (docs/MODELLING.md, "The squat jump"):
#: ``"cm"`` the CM's vertical velocity >= 0 only; ``"at-once"`` also the legs' joints extend
#: from the start (no joint countermovement).
PUSHES = ("cm", "at-once")
#: Regulariser weights: activations squared (co-contraction costs) and their rates squared.
ACTIVATION_WEIGHT = 1e-3
ACTIVATION_RATE_WEIGHT = 1e-5


def flat_crouch_deg(crouch_deg=INRUN_CROUCH_DEG) -> np.ndarray:
    """The crouch's five absolute angles [deg] turned so that the feet are flat (th1 = 0), with
    the joint angles wrapped as the jumper's posture angles are (theta, kappa, the hip in
    (-180, 180], phi in [0, 360); the in-run crouch: (0, 65, 175, 25, -160))."""
    th = np.asarray(crouch_deg, dtype=float)
    if th.shape != (5,):
        raise InputError("the crouch needs the five link angles th1..th5", field="crouch_deg")

    def pm180(a):
        return 180.0 - (180.0 - a) % 360.0          # into (-180, 180]
    a2 = pm180(th[1] - th[0])
    a3 = a2 + pm180(th[2] - th[1])
    a4 = a3 - pm180(th[2] - th[3])
    return np.array([0.0, a2, a3, a4, a4 - (th[3] - th[4]) % 360.0])


@dataclass
class SquatJump:
    """The squat-jump OCP and the symbols its solution is read with."""

    ocp: OCP
    chain: PlanarChain          # links 2-5 on the fixed ankle
    strength: Strength
    th: ca.SX                   # th2..th5 [rad]
    thd: ca.SX
    a_ext: ca.SX
    a_flex: ca.SX
    outputs: ca.Function        # (states, factors) -> the per-node values of
    #                             :func:`squat_jump_values`
    th0: np.ndarray             # the start's th2..th5 [rad]
    #: the generators' strength factors (NLP constants ``strength_<name>``, value 1), in the
    #: order :attr:`outputs` reads them: the extensors, then the flexors, joint by joint
    factor_names: tuple = ()


@dataclass
class SquatJumpResult:
    """A solved squat jump.

    Attributes
    ----------
    height : float
        Jump height ``v_y,cm^2 / (2 g)`` of links 2-5's CM at the end of the push [m].
    duration : float
        The push [s].
    peak_power : float
        Largest sum of the joint powers ``T omega`` over the push [W].
    body_mass : float
        Mass of links 2-5 [kg] (the body less the feet).
    joint_work : dict
        Work of each joint's torque over the push [J] (ankle, knee, hip, shoulder).
    energy_change : float
        Change of links 2-5's kinetic plus potential energy [J].
    values : dict
        Per-node arrays (``t`` and the columns of :func:`squat_jump_values`).
    solution : Solution
        The engine's solution.
    scale : float
        The strength scale solved with.
    """

    height: float
    duration: float
    peak_power: float
    body_mass: float
    joint_work: dict
    energy_change: float
    values: dict = field(repr=False)
    solution: Solution = field(repr=False)
    scale: float = 1.0

    @property
    def peak_power_per_kg(self) -> float:
        """Peak power per kg of the body (links 2-5) [W/kg]."""
        return self.peak_power / self.body_mass

    @property
    def energy_residual(self) -> float:
        """ΔE - joint work [J] (zero up to the collocation error: the reaction does no work)."""
        return self.energy_change - sum(self.joint_work.values())


#: Per-node outputs, in the order of :attr:`SquatJump.outputs`: name -> rows.
VALUE_ROWS = (("reaction", 2), ("v_cm", 2), ("r_cm", 2), ("energy", 1), ("torques", 4),
              ("Tmax_ext", 4), ("Tmax_flex", 4), ("angles", 4), ("omega_ext", 4),
              ("joint_power", 4), ("posture", 4))


def build_squat_jump(strength: Strength | None = None, jumper: Jumper | None = None,
                     crouch_deg=INRUN_CROUCH_DEG, max_duration: float = MAX_DURATION,
                     activation_rate: float = ACTIVATION_RATE, push: str = "cm") -> SquatJump:
    """The squat jump as an OCP on the engine (module docstring).

    Parameters
    ----------
    strength : Strength, optional
        The generators (default: :meth:`Strength.default`).
    jumper : Jumper, optional
        A five-link jumper (default: the Table 3 jumper with knees); only links 2-5 and g are
        used.
    crouch_deg : sequence of 5 floats
        The start's absolute link angles [deg], turned so that the feet are flat.
    max_duration : float
        Longest push [s].
    activation_rate : float
        Bound on ``|a'|`` [1/s].
    push : {"cm", "at-once"}
        ``"cm"``: no countermovement of the CM (its vertical velocity >= 0); ``"at-once"``:
        and the knee and hip extend from the start (``EXTENDING_JOINTS``: their extensors'
        concentric rates >= 0 throughout), so the push starts from the crouch itself.

    Returns
    -------
    SquatJump
    """
    if push not in PUSHES:
        raise InputError(f"must be one of {', '.join(PUSHES)}, not {push!r}", field="push")
    strength = Strength.default() if strength is None else strength
    links = jumper.links if jumper is not None else DEFAULT_KNEE_LINKS
    if "l5" not in links:
        raise InputError("the squat jump needs the five-link jumper (jumper.knee: true)",
                         field="jumper.knee")
    fun = strength.function(5)
    chain = PlanarChain(jumper_chain(links).links[1:], g=links["g"])
    g = links["g"]
    th0 = np.radians(flat_crouch_deg(crouch_deg))[1:]

    ocp = OCP(name="squat-jump")
    th = ocp.state("th", 4, init=th0, kind="angle")
    thd = ocp.state("thd", 4, lb=-30.0, ub=30.0, scale=5.0, kind="velocity")
    a_e = ocp.state("a_ext", 4, lb=0.0, ub=1.0, init=0.3)
    a_f = ocp.state("a_flex", 4, lb=0.0, ub=1.0, init=0.0)
    da_e = ocp.control("da_ext", 4, lb=-activation_rate, ub=activation_rate, scale=10.0)
    da_f = ocp.control("da_flex", 4, lb=-activation_rate, ub=activation_rate, scale=10.0)

    th_all = ca.vertcat(0.0, th)
    thd_all = ca.vertcat(0.0, thd)
    # each generator's factor on its T0 (NLP constants, value 1): T = (a factor) T_max
    factors = declare_strength_factors(ocp, JOINTS)
    factor_names = tuple(f"{j}_{d}" for d in ("ext", "flex") for j in JOINTS)
    f_e = ca.vertcat(*[factors[f"{j}_ext"] for j in JOINTS])
    f_f = ca.vertcat(*[factors[f"{j}_flex"] for j in JOINTS])
    T, T_ext, T_flex, angles, omega_e = fun(th_all, thd_all, a_e * f_e, a_f * f_f)
    T_ext, T_flex = T_ext * f_e, T_flex * f_f
    # links 2-5 with the ankle fixed at the origin: q = [x_ankle, y_ankle, th2..th5]
    q, qd = ca.vertcat(0.0, 0.0, th), ca.vertcat(0.0, 0.0, thd)
    M, b = chain.mass_matrix(q), chain.bias(q, qd)
    # the ground acts on link 2 at the ankle through the ankle torque (the moment at the
    # chain's base) and the reaction R (the force there)
    Q = chain.generalized_forces(q, ca.DM.zeros(2), T[0], T[1:])
    thdd = ca.solve(M[2:, 2:], Q[2:] - b[2:])
    reaction = ca.mtimes(M[:2, 2:], thdd) + b[:2]           # R = (M q'' + bias)[x, y]
    ocp.set_der(th, thd)
    ocp.set_der(thd, thdd)
    ocp.set_der(a_e, da_e)
    ocp.set_der(a_f, da_f)

    r_cm, v_cm = chain.com(q), chain.com_velocity(q, qd)
    energy = chain.kinetic_energy(q, qd) + chain.potential_energy(q)
    # the chain's joint k turns link k + 1 against link k; link 1 is the ground (th1' = 0)
    rel_rates = thd_all[1:] - thd_all[:-1]
    power = T * rel_rates
    theta, sigma, phi, kappa = posture_angles(ca.vertcat(0.0, 0.0, th_all), links)
    posture = ca.vertcat(theta, sigma, phi, kappa)

    # start: the crouch at rest, held (zero accelerations) by free activations
    ocp.initial_state(th, th0)
    ocp.initial_state(thd, np.zeros(4))
    ocp.subject_to_initial(thdd, 0.0, 0.0, name="crouch held")
    weight = chain.total_mass * g
    ocp.subject_to_path(reaction[1], lb=0.0, scale=weight, name="feet cannot pull")
    ocp.subject_to_path(v_cm[1], lb=0.0, name="no countermovement")
    if push == "at-once":
        rows = [JOINTS.index(j) for j in EXTENDING_JOINTS]
        ocp.subject_to_path(ca.vertcat(*[omega_e[k] for k in rows]), lb=0.0,
                            name="the legs extend from the start")
    names = ("theta", "sigma", "phi", "kappa")
    ocp.subject_to_path(posture, lb=np.radians([POSTURE_BOUNDS_DEG[n][0] for n in names]),
                        ub=np.radians([POSTURE_BOUNDS_DEG[n][1] for n in names]),
                        name="posture bounds")
    # end: the reaction reaches zero (take-off)
    ocp.subject_to_final(reaction[1], 0.0, 0.0, scale=weight, name="take-off")
    ocp.free_time(0.05, float(max_duration), init=min(0.3, float(max_duration)), scale=0.3)

    ocp.minimize_mayer(-v_cm[1] ** 2 / (2.0 * g), name="jump height")
    ocp.minimize_lagrange(ACTIVATION_WEIGHT * (ca.sumsqr(a_e) + ca.sumsqr(a_f)),
                          name="activations")
    ocp.minimize_lagrange(ACTIVATION_RATE_WEIGHT * (ca.sumsqr(da_e) + ca.sumsqr(da_f)),
                          name="activation rates")

    x = ca.vertcat(th, thd, a_e, a_f)
    outputs = ca.Function("squat_values", [x, ca.vertcat(f_e, f_f)],
                          [reaction, v_cm, r_cm, energy, T, T_ext, T_flex, angles, omega_e,
                           power, posture])
    return SquatJump(ocp, chain, strength, th, thd, a_e, a_f, outputs, th0, factor_names)


def squat_guess(sj: SquatJump, duration: float = 0.3, n: int = 31) -> dict:
    """A guess: the crouch opening towards a straight posture over ``duration`` [s], the
    extensors half on."""
    t = np.linspace(0.0, duration, n)
    stand = np.radians([90.0, 90.0, 90.0, -90.0])
    s = 0.5 * (1 - np.cos(np.pi * t / duration))
    ds = 0.5 * np.pi / duration * np.sin(np.pi * t / duration)
    # open only part of the way: the push ends before the joints straighten
    th = sj.th0[None, :] + 0.6 * s[:, None] * (stand - sj.th0)[None, :]
    thd = 0.6 * ds[:, None] * (stand - sj.th0)[None, :]
    return {"t": t, "final_time": duration, "th": th, "thd": thd,
            "a_ext": np.full((n, 4), 0.5), "a_flex": np.zeros((n, 4)),
            "da_ext": np.zeros((n, 4)), "da_flex": np.zeros((n, 4))}


def squat_jump_values(sj: SquatJump, sol: Solution) -> dict:
    """Per-node arrays of a solution (at ``sol.t``: t0 and the collocation points):
    ``reaction`` (2, nodes) [N], ``v_cm``, ``r_cm``, ``energy`` [J], ``torques`` (chain's),
    ``Tmax_ext``, ``Tmax_flex`` [N m], ``angles`` (anatomical), ``omega_ext`` [rad/s],
    ``joint_power`` [W] (4, nodes; ankle, knee, hip, shoulder), ``posture`` (theta, sigma, phi,
    kappa) and the states and controls."""
    x = np.hstack([np.asarray(sol.states[n], dtype=float).reshape(sol.t.size, -1)
                   for n in ("th", "thd", "a_ext", "a_flex")]).T
    solved = ({} if sol.nlp is None
              else sol.nlp.constants_by_name(sol.constant_values))
    factors = np.array([float(np.ravel(solved.get(FACTOR_PREFIX + n, 1.0))[0])
                        for n in sj.factor_names])
    out = sj.outputs.map(sol.t.size)(x, np.tile(factors[:, None], (1, sol.t.size)))
    values = {"t": np.asarray(sol.t, dtype=float)}
    for (name, _), v in zip(VALUE_ROWS, out):
        values[name] = np.array(v.full())
    for name in ("th", "thd", "a_ext", "a_flex"):
        values[name] = np.asarray(sol.states[name], dtype=float).reshape(sol.t.size, -1).T
    for name in ("da_ext", "da_flex"):
        values[name] = np.asarray(sol.controls[name], dtype=float).reshape(sol.t.size, -1).T
    return values


def quadrature(sol: Solution, values) -> float:
    """Integral over the push of a quantity given at the solution's points (t0 first): the
    Radau weights of each interval on its collocation points (what the transcription itself
    integrates), or the trapezoidal rule for a transcription whose states are not collocated
    at the interval ends."""
    values = np.asarray(values, dtype=float).ravel()
    tr = sol.transcription
    if np.array_equal(tr.points, tr.state_points):
        s = len(tr.state_points)
        h = sol.final_time * sol.mesh.lengths
        return float(np.sum(h[:, None] * tr.weights[None, :] * values[1:].reshape(-1, s)))
    return float(np.trapezoid(values, sol.t))


def solve_squat_jump(scale: float = 1.0, strength: Strength | None = None,
                     jumper: Jumper | None = None, intervals: int = 30, degree: int = 3,
                     guess=None, max_duration: float = MAX_DURATION,
                     solver_options: dict | None = None, push: str = "cm") -> SquatJumpResult:
    """Solve the squat jump at a strength ``scale`` (module docstring).

    Parameters
    ----------
    scale : float
        Multiplies every generator's T0 (replaces ``strength.scale``).
    strength : Strength, optional
        The generators (default: :meth:`Strength.default`).
    jumper : Jumper, optional
        A five-link jumper (default: the Table 3 jumper with knees).
    intervals, degree : int
        The LGR mesh: intervals over the push and the collocation degree.
    guess : Solution or dict, optional
        Initial guess (default: :func:`squat_guess`); a neighbouring scale's
        ``SquatJumpResult.solution`` warm-starts.
    max_duration : float
        Longest push [s].
    solver_options : dict, optional
        Ipopt options on top of the defaults.
    push : {"cm", "at-once"}
        The reading of the lab protocol's push (:func:`build_squat_jump`).

    Returns
    -------
    SquatJumpResult

    Raises
    ------
    SolverError
        If Ipopt does not converge (the failed solution attached).
    """
    base = Strength.default() if strength is None else strength
    sj = build_squat_jump(base.with_scale(scale), jumper, max_duration=max_duration,
                          push=push)
    # honour_original_bounds: Ipopt's relaxed bounds would let an activation end 1e-8 past
    # [0, 1], and the torque past its envelope by as much times T_max
    opts = {"print_level": 0, "sb": "yes", "tol": 1e-9, "max_iter": 1000,
            "honor_original_bounds": "yes"}
    opts.update(solver_options or {})
    sol = solve(sj.ocp, LGR(degree), intervals=intervals,
                guess=squat_guess(sj) if guess is None else guess, solver_options=opts)
    if not sol.success:
        raise SolverError(f"squat jump at scale {scale:g}: {sol.failure_message()}", sol)
    v = squat_jump_values(sj, sol)
    g = sj.chain.g
    vy = float(v["v_cm"][1, -1])
    work = {j: quadrature(sol, v["joint_power"][k]) for k, j in enumerate(JOINTS)}
    interior = slice(1, None)
    return SquatJumpResult(height=vy ** 2 / (2.0 * g), duration=float(sol.final_time),
                           peak_power=float(np.max(np.sum(v["joint_power"][:, interior],
                                                          axis=0))),
                           body_mass=sj.chain.total_mass, joint_work=work,
                           energy_change=float(v["energy"][0, -1] - v["energy"][0, 0]),
                           values=v, solution=sol, scale=float(scale))


def calibrate_scale(target_height: float, strength: Strength | None = None,
                    jumper: Jumper | None = None, bracket=(1.0, 2.0), xtol: float = 1e-5,
                    tried: dict | None = None, **solve_options) -> float:
    """The strength scale with which the squat jump reaches ``target_height`` [m].

    A root of ``height(scale) - target`` by Brent's method over whole solves, each warm-started
    from the nearest scale solved so far; the bracket is widened (by factors of 2) until it
    holds the root.

    Parameters
    ----------
    target_height : float
        The measured squat-jump height [m].
    strength, jumper
        As :func:`solve_squat_jump`.
    bracket : (float, float)
        First scales tried.
    xtol : float
        Tolerance on the scale.
    tried : dict, optional
        Filled with every scale solved, scale -> :class:`SquatJumpResult`.
    **solve_options
        Passed to :func:`solve_squat_jump` (``intervals``, ``degree``, ``max_duration``...).

    Returns
    -------
    float
    """
    from scipy.optimize import brentq

    if isinstance(target_height, bool) or not isinstance(target_height, numbers.Real) \
            or not math.isfinite(target_height) or not target_height > 0:
        raise InputError(f"must be a positive height [m], not {target_height!r}",
                         field="strength.calibrate_to_jump_height_m")
    solved: dict[float, SquatJumpResult] = {} if tried is None else tried

    def height(scale: float) -> float:
        if scale not in solved:
            near = min(solved, key=lambda s: abs(s - scale)) if solved else None
            solved[scale] = solve_squat_jump(
                scale, strength, jumper, guess=None if near is None else solved[near].solution,
                **solve_options)
        return solved[scale].height - target_height

    lo, hi = (float(b) for b in bracket)
    widenings = 8
    while not height(lo) <= 0.0 <= height(hi):
        if widenings == 0:
            raise InputError(f"no strength scale in [{lo:g}, {hi:g}] reaches "
                             f"{target_height:g} m", field="strength.calibrate_to_jump_height_m")
        widenings -= 1
        if height(lo) > 0.0:
            lo /= 2.0
        else:
            hi *= 2.0
    return float(brentq(height, lo, hi, xtol=xtol))
