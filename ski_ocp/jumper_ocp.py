"""The jumper's optimal-control problems (SPEC 1.5, 3), stated on the OCP engine.

- ``optimal``: joint torques free within bounds, maximise the jump distance along the hill; the
  flight ends with the skis flat on the hill (ankle on the profile, skis parallel to the local
  slope) in a landing posture; every point of the jumper keeps a clearance above the hill on
  the way; joint-angle and joint-rate limits hold.
- ``rigid-omega``: rigid flight (rigid-maintenance torques), the take-off angular velocity omega
  the only decision variable, maximise distance.
- ``calibrate``: rigid flight with the lift and drag scales as decision variables, fitted so
  that the flight reaches the target distance and flight time (the seed's calibration).

The rigid flights end at the first contact of any point with the hill (SPEC 1.5). That event is
not smooth in the decision variables where the touching point changes, so the rigid problems
are stated for a given touching point (its clearance is zero at t_f, every point's is ≥ 0 on
the way) found by forward simulation at the guess; if the optimum is touched first by another
point, the problem is restated for that point and solved again.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import build
from .models.jumper import (POINT_NAMES, Jumper, Takeoff, initial_state, normalised_angles_deg,
                            simulate_flight)
from .ocp import LGR, HermiteSimpson, OCP, Trapezoidal, interval_defects, resimulate
from .ocp.solve import CollocationNLP, Solution
from .problems import JumperProblem
from .results import RunResult

DEG = math.pi / 180.0
Q_NAMES = ("x", "y", "th1", "th2", "th3", "th4")
QD_NAMES = ("xd", "yd", "th1d", "th2d", "th3d", "th4d")
U_NAMES = ("Ta", "Th", "Ts")
Q_KIND = ("position", "position", "angle", "angle", "angle", "angle")
Q_SCALE = (50.0, 20.0, 1.0, 1.0, 1.0, 1.0)
QD_SCALE = (25.0, 15.0, 1.0, 1.0, 1.0, 1.0)


def transcription_of(problem) -> object:
    spec = problem.transcription
    if spec.method == "lgr":
        return LGR(spec.degree, controls=spec.controls)
    if spec.method == "hermite-simpson":
        return HermiteSimpson(controls=spec.controls)
    return Trapezoidal(controls=spec.controls)


def ipopt_options(problem) -> dict:
    s = problem.solver
    opts = {"max_iter": s.max_iter, "tol": s.tol, "linear_solver": s.linear_solver,
            "print_level": s.print_level,
            # from a neighbour's Solution: its primal point (and mu_init 1e-6) only. Measured
            # at vx + 0.5 m/s: 17 iterations; with its multipliers too (warm_start_init_point)
            # 24-55 depending on the pushes and mu_init, against 24 from the rigid flight.
            "warm_start_init_point": "no"}
    opts.update(s.options)
    return opts


@dataclass
class JumperOCP:
    """An OCP statement plus the symbols the jumper problems need to read a solution."""
    ocp: OCP
    q: ca.SX
    qd: ca.SX
    torques: ca.SX | None
    kind: str
    touch_point: str | None = None


def _declare_states(ocp: OCP, q0=None):
    q = ca.vertcat(*[ocp.state(n, scale=s, kind=k) for n, s, k in zip(Q_NAMES, Q_SCALE, Q_KIND)])
    qd = ca.vertcat(*[ocp.state(n, scale=s, kind="velocity") for n, s in zip(QD_NAMES, QD_SCALE)])
    return q, qd


def _aero_loads(jumper: Jumper, q, qd, lift_factor=1.0, drag_factor=1.0):
    """Force at P0 and moment about P0 of the (optionally re-scaled) aerodynamic loads."""
    st = jumper.aero_expressions(q, qd, lift_factor=lift_factor, drag_factor=drag_factor)
    return ca.vertcat(st["Fx"], st["Fy"]), st["MB"]


# Residual scales: the translational rows are forces (~ m g), the rotational rows moments.
RESIDUAL_SCALE = (700.0, 700.0, 100.0, 100.0, 100.0, 30.0)


def _set_dynamics(ocp, jumper, q, qd, torques, F, MB, explicit=False):
    """q' = qd explicitly; M(q) qd' + bias - Q = 0 implicitly (no matrix inverse in the NLP,
    der(qd) are algebraic unknowns), or with ``explicit`` qd' = M(q)^-1 (Q - bias) (the
    symbolic 6x6 solve inside every collocation point; for the benchmark's comparison)."""
    ch = jumper.chain
    for i, name in enumerate(Q_NAMES):
        ocp.set_der(q[i], qd[i])
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    Q = ch.generalized_forces(q, F, MB, torques)
    if explicit:
        qdd = ca.solve(M, Q - b)
        for i in range(6):
            ocp.set_der(qd[i], qdd[i])
        ocp.set_simulation_rhs(ca.vertcat(qd, qdd))
        return qdd
    qdd = ca.vertcat(*[ocp.der(qd[i]) for i in range(6)])
    ocp.set_implicit(ca.mtimes(M, qdd) + b - Q, scale=RESIDUAL_SCALE)
    # explicit form for re-integration checks only
    ocp.set_simulation_rhs(ca.vertcat(qd, ca.solve(M, Q - b)))
    return qdd


def _points(jumper, q):
    return jumper.functions["points"](q)


def _clearances(jumper, hill, q):
    P = _points(jumper, q)
    return [P[1, k] - hill.height(P[0, k]) for k in range(len(POINT_NAMES))]


def _initial_conditions(ocp, jumper, takeoff, q, qd, omega=None):
    """x(0) from the take-off. The take-off state enters as NLP constants ``q0``, ``qd0`` so
    that a sweep over take-off conditions reuses one NLP (and warm-starts it)."""
    q0, qd0 = initial_state(jumper, takeoff)
    q0c = ocp.constant("q0", 6, q0)
    if omega is None:
        qd0c = ocp.constant("qd0", 6, qd0)
        for i in range(6):
            ocp.initial_state(q[i], q0c[i])
            ocp.initial_state(qd[i], qd0c[i])
        return q0, qd0
    for i in range(6):
        ocp.initial_state(q[i], q0c[i])
    # all links at omega; the CM velocity (vx, vy) fixed: xd, yd are linear in omega
    vc = ocp.constant("v_cm0", 2, [takeoff.vx, takeoff.vy])
    unit = np.asarray(jumper.chain.com_velocity(q0, np.array([0, 0, 1.0, 1, 1, 1]))).ravel()
    ocp.initial_state(qd[0], vc[0] - omega * unit[0])
    ocp.initial_state(qd[1], vc[1] - omega * unit[1])
    for i in range(2, 6):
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


def build_optimal(problem: JumperProblem, jumper: Jumper, hill, takeoff: Takeoff,
                  tf_guess: float) -> JumperOCP:
    ocp = OCP()
    q, qd = _declare_states(ocp)
    c = problem.controls
    torques = ca.vertcat(
        ocp.control("Ta", lb=c.ankle_torque.lb, ub=c.ankle_torque.ub, scale=100.0),
        ocp.control("Th", lb=c.hip_torque.lb, ub=c.hip_torque.ub, scale=100.0),
        ocp.control("Ts", lb=c.shoulder_torque.lb, ub=c.shoulder_torque.ub, scale=100.0))
    F, MB = _aero_loads(jumper, q, qd)
    _set_dynamics(ocp, jumper, q, qd, torques, F, MB,
                  explicit=problem.transcription.dynamics == "explicit")
    ocp.free_time(0.5, 10.0, init=tf_guess, scale=_time_scale(tf_guess))
    _initial_conditions(ocp, jumper, takeoff, q, qd)

    t, tf = ocp.time, ocp.final_time
    lim = problem.joint_limits
    theta, sigma, phi = q[3] - q[2], q[3] - q[4], q[4] - q[5]
    ocp.subject_to_path(ca.vertcat(theta, sigma, phi),
                        lb=np.radians([lim.theta_deg[0], lim.sigma_deg[0], lim.phi_deg[0]]),
                        ub=np.radians([lim.theta_deg[1], lim.sigma_deg[1], lim.phi_deg[1]]),
                        name="joint angles")
    rates = ca.vertcat(qd[3] - qd[2], qd[3] - qd[4], qd[4] - qd[5])
    ocp.subject_to_path(rates, lb=-lim.rate_limit, ub=lim.rate_limit, name="joint rates")
    land = problem.landing
    margin = clearance_margin(t, tf, land.clearance, land.clearance_time)
    clear = _clearances(jumper, hill, q)
    body = [clear[POINT_NAMES.index(n)] for n in ("ankle", "hip", "shoulder", "wrist")]
    ski_ends = [clear[POINT_NAMES.index(n)] for n in ("ski_tail", "ski_tip")]
    ocp.subject_to_path(ca.vertcat(*body) - margin, lb=0.0, name="body clearance", scale=0.1)
    # at t_f the ski ends are exempt: flat on a curved transition they cannot both touch
    ocp.subject_to_path(ca.vertcat(*ski_ends) - margin, lb=0.0, name="ski clearance", scale=0.1,
                        at_final=False)

    P = _points(jumper, q)
    x_ankle, y_ankle = P[0, POINT_NAMES.index("ankle")], P[1, POINT_NAMES.index("ankle")]
    ocp.subject_to_final(y_ankle - hill.height(x_ankle), 0.0, 0.0, name="ankle on the hill")
    ocp.subject_to_final(q[2] - ca.atan(hill.slope(x_ankle)), 0.0, 0.0,
                         name="skis parallel to the slope")
    if land.posture:
        ocp.subject_to_final(theta, *np.radians(land.theta_deg), name="landing theta")
        ocp.subject_to_final(sigma, *np.radians(land.sigma_deg), name="landing sigma")
        ocp.subject_to_final(q[4] - q[2], *np.radians(land.torso_to_ski_deg),
                             name="torso above the ski line")
        ocp.subject_to_final(qd[2:6], -land.max_link_rate, land.max_link_rate,
                             name="landing link rates")
    if land.equivalent_fall_height is not None:
        normal_speed = hill.normal_speed(x_ankle, jumper.chain.com_velocity(q, qd))
        ocp.subject_to_final(normal_speed, -np.inf,
                             math.sqrt(2 * jumper.links["g"] * land.equivalent_fall_height),
                             name="landing normal speed")
    ocp.minimize_mayer(-hill.jump_distance(x_ankle), name="distance")
    reg = problem.objective.torque_regularisation
    if reg > 0:
        ocp.minimize_lagrange(reg * ca.sumsqr(torques), name="regulariser")
    return JumperOCP(ocp, q, qd, torques, "optimal")


def build_rigid(problem: JumperProblem, jumper: Jumper, hill, takeoff: Takeoff, tf_guess: float,
                touch_point: str, free=("omega",), targets=None) -> JumperOCP:
    """Rigid flight; decision variables among omega, lift_scale, drag_scale."""
    ocp = OCP()
    q, qd = _declare_states(ocp)
    omega = None
    if "omega" in free:
        spec = problem.free_parameters.get("omega")
        lb, ub = (spec.lb, spec.ub) if spec else (-3.0, 3.0)
        init = spec.init if spec and spec.init is not None else float(np.ravel(takeoff.omega)[0])
        omega = ocp.parameter("omega", lb=lb, ub=ub, init=init)
    lift = ocp.parameter("lift_factor", lb=0.2, ub=5.0, init=1.0) if "lift_scale" in free else 1.0
    drag = ocp.parameter("drag_factor", lb=0.2, ub=5.0, init=1.0) if "drag_scale" in free else 1.0
    torques = ca.vertcat(*[ocp.algebraic(n, scale=100.0) for n in U_NAMES])
    F, MB = _aero_loads(jumper, q, qd, lift, drag)
    qdd = _set_dynamics(ocp, jumper, q, qd, torques, F, MB)
    # rigid-maintenance torques: the four links share one angular acceleration
    ocp.set_implicit(ca.vertcat(qdd[3] - qdd[2], qdd[4] - qdd[2], qdd[5] - qdd[2]), scale=1.0)
    # the simulation rhs above assumed given torques; for re-integration use the rigid ones
    ocp.set_simulation_rhs(_rigid_rhs(jumper, q, qd, F, MB))
    ocp.free_time(0.5, 10.0, init=tf_guess, scale=max(tf_guess, 1.0))
    _initial_conditions(ocp, jumper, takeoff, q, qd, omega=omega)
    clear = ca.vertcat(*_clearances(jumper, hill, q))
    ocp.subject_to_path(clear, lb=0.0, name="clearance", scale=0.1)
    k = POINT_NAMES.index(touch_point)
    ocp.subject_to_final(clear[k], 0.0, 0.0, name=f"touchdown of the {touch_point}")
    P = _points(jumper, q)
    x_ankle = P[0, POINT_NAMES.index("ankle")]
    if targets is None:
        ocp.minimize_mayer(-hill.jump_distance(x_ankle), name="distance")
    else:
        d_target, t_target = targets
        ocp.minimize_mayer(((hill.jump_distance(x_ankle) - d_target) / 1.0) ** 2
                           + ((ocp.final_time - t_target) / 0.1) ** 2, name="misfit")
    return JumperOCP(ocp, q, qd, torques, "rigid", touch_point)


def _rigid_rhs(jumper, q, qd, F, MB):
    """x' for a rigid flight: unknowns xdd, ydd, the common angular acceleration and Ta, Th, Ts."""
    ch = jumper.chain
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    T = ca.SX.sym("T", 3)
    Q = ch.generalized_forces(q, F, MB, T)
    B = ca.jacobian(Q, T)                      # Q is affine in the torques
    Q0 = ca.substitute(Q, T, ca.DM.zeros(3))
    E = ca.DM([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, 1]])
    sol = ca.solve(ca.horzcat(ca.mtimes(M, E), -B), Q0 - b)
    return ca.vertcat(qd, ca.mtimes(E, sol[:3]))


# --------------------------------------------------------------------------- guesses
@dataclass
class RigidGuess:
    """The rigid flight from a take-off, as much of ``models.jumper.Flight`` as a guess needs."""
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    torques: np.ndarray
    flight_time: float
    distance: float
    touch_point: str | None

    @property
    def success(self) -> bool:
        return self.touch_point is not None


_RIGID_INTEGRATORS: dict = {}


def _rigid_integrators(jumper):
    """cvodes on a 0.02 s grid and over one variable step, of the rigid flight x' = f(x)."""
    rhs = jumper.functions["rhs_rigid"]
    key = id(rhs)      # the cached entry holds rhs itself, so the id cannot be reused
    if key not in _RIGID_INTEGRATORS or _RIGID_INTEGRATORS[key][0] is not rhs:
        x, dt = ca.SX.sym("x", 12), ca.SX.sym("dt")
        f = rhs(x, ca.DM.zeros(3))
        opts = {"reltol": 1e-10, "abstol": 1e-10, "max_num_steps": 100000}
        step = ca.integrator("rigid_step", "cvodes", {"x": x, "p": dt, "ode": dt * f}, 0.0, 1.0,
                             opts)
        # the flight is autonomous: one chunk of the grid, called again from where it ended
        chunk = ca.integrator("rigid_chunk", "cvodes", {"x": x, "ode": f}, 0.0,
                              _GUESS_DT * np.arange(1, _GUESS_CHUNK + 1), opts)
        _RIGID_INTEGRATORS[key] = (rhs, step, chunk)
    return _RIGID_INTEGRATORS[key][1:]


_GUESS_DT, _GUESS_CHUNK = 0.02, 25


def rigid_guess(jumper, hill, takeoff, t_max: float = 10.0) -> RigidGuess:
    """The rigid flight (rigid-maintenance torques) to the first contact of any point with the
    hill, integrated by casadi's cvodes on a grid and the touchdown found by the secant method
    on the clearance: the same flight as ``models.jumper.simulate_flight`` (touchdown time
    agrees to ~1e-9 s) without its per-step Python callbacks or scipy's import time."""
    step, chunk = _rigid_integrators(jumper)
    dt = _GUESS_DT
    q0, qd0 = initial_state(jumper, takeoff)
    f_clear = jumper.clearance_function(hill)
    X = np.concatenate([q0, qd0])[:, None]
    C = np.array(f_clear(X[:6]).full())                   # (points, samples)
    below = np.zeros(0, dtype=int)
    while below.size == 0 and (X.shape[1] - 1) * dt < t_max:
        try:
            Xn = np.array(chunk(x0=X[:, -1])["xf"])
        except RuntimeError:   # the integration stopped: keep what is there for the guess
            break
        X = np.hstack([X, Xn])
        C = np.hstack([C, np.array(f_clear.map(Xn.shape[1])(Xn[:6]).full())])
        below = np.flatnonzero((C < 0).any(axis=0))
    grid = dt * np.arange(X.shape[1])
    if below.size == 0:
        m = X.shape[1]
        tq = np.array(jumper.functions["rigid_torques"].map(m)(X[:6], X[6:]).full())
        return RigidGuess(grid[:m], X[:6], X[6:], tq, float("nan"), float("nan"), None)
    k = max(int(below[0]), 1)      # (a point already below the hill at take-off: first step)
    xa = X[:, k - 1]
    best = None
    for point in np.flatnonzero(C[:, k] < 0):
        # secant on the clearance of this point over [t_{k-1}, t_k]
        def clearance(tau, point=point):
            xt = np.array(step(x0=xa, p=tau)["xf"]).ravel()
            return float(f_clear(xt[:6])[point]), xt
        a, b = 0.0, dt
        ca_, cb = float(C[point, k - 1]), float(C[point, k])
        for _ in range(60):
            tau = b - cb * (b - a) / (cb - ca_)
            if not a < tau < b:
                tau = 0.5 * (a + b)
            ct, _ = clearance(tau)
            if abs(ct) < 1e-12 or b - a < 1e-13:
                break
            if ct > 0:
                a, ca_ = tau, ct
            else:
                b, cb = tau, ct
        if best is None or tau < best[0]:
            best = (tau, point)
    tau, point = best
    _, x_td = clearance(tau, point)
    t = np.append(grid[:k], grid[k - 1] + tau)
    X = np.hstack([X[:, :k], x_td[:, None]])
    tq = np.array(jumper.functions["rigid_torques"].map(t.size)(X[:6], X[6:]).full())
    x_ankle = float(np.array(jumper.functions["points"](x_td[:6]).full())[0, POINT_NAMES.index(
        "ankle")])
    return RigidGuess(t, X[:6], X[6:], tq, float(t[-1]), float(hill.jump_distance(x_ankle)),
                      POINT_NAMES[point])


def guess_from_flight(jumper, flight, names_torques=U_NAMES) -> dict:
    """Time samples of a forward flight as an initial guess (states, torques, accelerations)."""
    t = flight.t
    g = {"t": t, "final_time": flight.flight_time}
    for i, n in enumerate(Q_NAMES):
        g[n] = flight.q[i]
    for i, n in enumerate(QD_NAMES):
        g[n] = flight.qd[i]
    for i, n in enumerate(names_torques):
        g[n] = flight.torques[i]
    qdd = np.array(jumper.functions["qdd"].map(t.size)(flight.q, flight.qd, flight.torques).full())
    for i, n in enumerate(QD_NAMES):
        g[f"der({n})"] = qdd[i]
    return g


def _solver_call(problem, nlp: CollocationNLP, guess, progress, constants=None):
    return nlp.solve(guess=guess, solver_options=ipopt_options(problem), jit=problem.solver.jit,
                     callback=progress, constants=constants)


# --------------------------------------------------------------------------- results
def solution_columns(jumper, sol: Solution, n: int = 401):
    from .run import jumper_columns
    t = np.linspace(0.0, sol.final_time, n)
    q = np.vstack([sol.sample(name, t).ravel() for name in Q_NAMES])
    qd = np.vstack([sol.sample(name, t).ravel() for name in QD_NAMES])
    # torques are controls (optimal flight) or algebraics (rigid flights): sample finds both
    torques = np.vstack([sol.sample(name, t).ravel() for name in U_NAMES])
    return jumper_columns(jumper, t, q, qd, torques)


def _accuracy(sol: Solution) -> dict:
    """Largest interval defect by kind (position, angle, velocity), and the whole-flight
    open-loop re-simulation (informative only: the flight is open-loop unstable)."""
    d = interval_defects(sol)
    out = {"max_interval_defect": d.max_by_kind, "worst_interval": d.worst_interval,
           "interval_defect_by_state": d.max_by_state}
    try:
        out["whole_flight_resimulation_deviation"] = resimulate(sol).deviation
    except Exception as exc:  # pragma: no cover - informative only
        out["whole_flight_resimulation_deviation"] = f"not available: {exc}"
    return out


def _final_ankle_x(jumper, sol: Solution):
    """(q at t_f, the ankle's x there) of a solution."""
    qf = np.array([sol.states[n][-1] for n in Q_NAMES]).ravel()
    P = np.array(jumper.functions["points"](qf).full())
    return qf, float(P[0, POINT_NAMES.index("ankle")])


def _ankle_distance(jumper, hill, sol: Solution) -> float:
    return float(hill.jump_distance(_final_ankle_x(jumper, sol)[1]))


def _summary_numbers(jumper, hill, sol: Solution) -> dict:
    qf, xa = _final_ankle_x(jumper, sol)
    out = {"status": sol.status, "success": bool(sol.success), "objective": sol.objective,
           "objective_terms": sol.objective_terms, "iterations": sol.iterations,
           "solve_time_s": sol.timings.get("solve_s"), "build_time_s": sol.timings.get("build_s"),
           "timings": sol.timings, "constraint_violation": sol.constraint_violation,
           "distance_m": float(hill.jump_distance(xa)), "flight_time_s": float(sol.final_time),
           "ski_angle_to_slope_deg": float(np.degrees(qf[2] - math.atan(hill.slope(xa)))),
           "parameters": {k: float(np.ravel(v)[0]) for k, v in sol.parameters.items()},
           "transcription": sol.transcription.describe(), "intervals": sol.mesh.intervals}
    from .run import landing_hardness
    qdf = np.array([sol.states[n][-1] for n in QD_NAMES]).ravel()
    out.update(landing_hardness(jumper, hill, xa, jumper.chain.com_velocity(qf, qdf)))
    return out


def _failure_message(sol: Solution) -> str:
    return (f"solver did not converge: {sol.status} after {sol.iterations} iterations, "
            f"worst constraint violation {sol.constraint_violation:.2e}")


# --------------------------------------------------------------------------- tasks
class OptimalFlight:
    """``task: optimal`` for one problem: the NLP is built once and can be solved again at
    other take-off conditions (they enter as NLP constants), warm-started from a neighbour."""

    def __init__(self, problem: JumperProblem):
        self.problem = problem
        self.jumper, self.hill = build.jumper(problem), build.hill(problem)
        self.takeoff = build.takeoff(problem)
        self._rigid = (self.takeoff, self._rigid_guess(self.takeoff))
        rigid = self._rigid[1]
        tf0 = rigid.flight_time if rigid.success else 3.5
        self.jo = build_optimal(problem, self.jumper, self.hill, self.takeoff, tf0)
        self.nlp = CollocationNLP(self.jo.ocp, transcription_of(problem),
                                  intervals=problem.transcription.intervals)

    def rigid_flight(self, takeoff):
        return simulate_flight(self.jumper, self.hill, takeoff,
                               t_max=self.problem.simulation_t_max)

    def _rigid_guess(self, takeoff):
        if getattr(self, "_rigid", (None,))[0] == takeoff:
            return self._rigid[1]
        return rigid_guess(self.jumper, self.hill, takeoff, t_max=self.problem.simulation_t_max)

    def solve(self, takeoff: Takeoff | None = None, guess=None, progress=None,
              multistart: int | None = None):
        """Best of the starts (the rigid flight first, then rigid flights with other take-off
        omegas); ``guess`` (e.g. a neighbour's Solution) replaces the first start.
        Returns (Solution, info) with the guess used and every start's outcome."""
        takeoff = takeoff or self.takeoff
        problem, jumper, hill = self.problem, self.jumper, self.hill
        n_starts = problem.guess.multistart if multistart is None else multistart
        info = {}
        if guess is None:
            rigid = self._rigid_guess(takeoff)
            label = ("rigid flight from the take-off (rigid-maintenance torques): touchdown "
                     f"{rigid.flight_time:.3f} s, {rigid.distance:.2f} m")
            starts = [(label, guess_from_flight(jumper, rigid))]
        else:
            starts = [("warm start from a neighbouring solution", guess)]
        for k in range(1, n_starts):
            starts.append(_perturbed_guess(jumper, hill, takeoff, problem, k))
        constants = takeoff_constants(jumper, takeoff)
        best, tried = None, []
        for label, g in starts:
            sol = _solver_call(problem, self.nlp, g, progress, constants)
            tried.append({"guess": label, "status": sol.status, "iterations": sol.iterations,
                          "distance_m": _ankle_distance(jumper, hill, sol) if sol.success
                          else None})
            # another start must be better beyond the solver's tolerance to replace the first
            better = best is None or (sol.success and (
                not best[1].success
                or sol.objective < best[1].objective - 1e-7 * abs(best[1].objective)))
            if better:
                best = (label, sol)
        info["guess_used"], info["starts"] = best[0], tried
        return best[1], info


def solve_optimal(problem: JumperProblem, progress=None, guess=None):
    """Solve ``task: optimal``; returns (Solution, JumperOCP, jumper, hill, info, nlp)."""
    flight = OptimalFlight(problem)
    sol, info = flight.solve(guess=guess, progress=progress)
    return sol, flight.jo, flight.jumper, flight.hill, info, flight.nlp


def _perturbed_guess(jumper, hill, takeoff, problem, k):
    """A rigid flight with another take-off omega: a different basin for multi-start."""
    rng = np.random.default_rng(problem.guess.seed + k)
    omega = float(np.ravel(takeoff.omega)[0]) + rng.uniform(-0.4, 0.4)
    alt = Takeoff(takeoff.vx, takeoff.vy, takeoff.th_deg, omega, takeoff.ankle_position)
    fl = rigid_guess(jumper, hill, alt, t_max=problem.simulation_t_max)
    return (f"rigid flight with omega = {omega:.3f} rad/s", guess_from_flight(jumper, fl))


def solve_rigid(problem: JumperProblem, free, targets=None, progress=None, takeoff=None,
                jumper=None):
    jumper = jumper or build.jumper(problem)
    hill, takeoff = build.hill(problem), takeoff or build.takeoff(problem)
    flight = simulate_flight(jumper, hill, takeoff, t_max=problem.simulation_t_max)
    touch = flight.touch_point or "ski_tail"
    history = []
    for _ in range(3):
        jo = build_rigid(problem, jumper, hill, takeoff, flight.flight_time, touch, free, targets)
        nlp = CollocationNLP(jo.ocp, transcription_of(problem),
                             intervals=problem.transcription.intervals)
        sol = _solver_call(problem, nlp, guess_from_flight(jumper, flight), progress)
        history.append({"touch_point": touch, "status": sol.status,
                        "iterations": sol.iterations})
        if not sol.success:
            break
        # check the event with a forward simulation at the optimum
        check = simulate_flight(*_rigid_variant(problem, jumper, takeoff, sol),
                                t_max=problem.simulation_t_max)
        if check.touch_point == touch:
            return sol, jo, jumper, hill, check, history
        touch, flight = check.touch_point, check
    return sol, jo, jumper, hill, None, history


def _rigid_variant(problem, jumper, takeoff, sol):
    """(jumper, hill, takeoff) of a rigid flight with the solution's parameters applied."""
    p = {k: float(np.ravel(v)[0]) for k, v in sol.parameters.items()}
    if "lift_factor" in p or "drag_factor" in p:
        jumper = jumper.with_aero_factors(p.get("lift_factor", 1.0), p.get("drag_factor", 1.0))
    if "omega" in p:
        takeoff = Takeoff(takeoff.vx, takeoff.vy, takeoff.th_deg, p["omega"],
                          takeoff.ankle_position)
    return jumper, build.hill(problem), takeoff


def _refine(problem, jo, jumper, sol, progress):
    """Split the intervals whose re-integration defect exceeds the tolerance and re-solve:
    ``refine_tol`` bounds position [m] and angle [rad] defects, ten times it the rates."""
    from .ocp import refine
    tol = problem.transcription.refine_tol
    res = refine(jo.ocp, sol, {"position": tol, "angle": tol, "default": 10 * tol},
                 max_rounds=problem.transcription.refine_rounds,
                 constants=takeoff_constants(jumper, build.takeoff(problem)),
                 solver_options=ipopt_options(problem), callback=progress)
    return res.solution, {"converged": res.converged, "rounds": res.rounds,
                          "history": res.history, "tolerance": tol}


def run(problem: JumperProblem, progress=None) -> RunResult:
    from .run import JUMPER_UNITS, _jumper_summary, _takeoff_dict, hill_table
    t_start = time.perf_counter()
    if problem.task == "optimal":
        sol, jo, jumper, hill, info, _ = solve_optimal(problem, progress)
        extra = info
        spec = problem.transcription
        if spec.refine_tol is not None and spec.refine_rounds > 0 and sol.success:
            sol, extra["refinement"] = _refine(problem, jo, jumper, sol, progress)
    elif problem.task == "rigid-omega":
        sol, jo, jumper, hill, check, history = solve_rigid(problem, ("omega",), None, progress)
        extra = {"touch_history": history}
        if check is not None:
            extra["forward_simulation_check"] = {"distance_m": check.distance,
                                                 "flight_time_s": check.flight_time,
                                                 "touch_point": check.touch_point}
    elif problem.task == "calibrate":
        cal = problem.calibration or _default_calibration()
        free = tuple(cal.parameters)
        sol, jo, jumper, hill, check, history = solve_rigid(
            problem, free, (cal.target_distance, cal.target_flight_time), progress)
        base = build.aerodynamics(problem)
        p = {k: float(np.ravel(v)[0]) for k, v in sol.parameters.items()}
        extra = {"touch_history": history,
                 "calibrated": {"lift_scale": base.lift_scale * p.get("lift_factor", 1.0),
                                "drag_scale": base.drag_scale * p.get("drag_factor", 1.0)},
                 "targets": {"distance_m": cal.target_distance,
                             "flight_time_s": cal.target_flight_time}}
        if check is not None:
            extra["forward_simulation_check"] = {"distance_m": check.distance,
                                                 "flight_time_s": check.flight_time,
                                                 "touch_point": check.touch_point}
    else:
        raise ValueError(f"not an optimisation task: {problem.task}")
    takeoff = build.takeoff(problem)
    numbers = _summary_numbers(jumper, hill, sol)
    numbers.update(_accuracy(sol))
    numbers.update(extra)
    numbers["takeoff"] = _takeoff_dict(takeoff)
    numbers["touch_point"] = "ankle (skis flat)" if jo.kind == "optimal" else jo.touch_point
    numbers["wall_time_s"] = time.perf_counter() - t_start
    if not sol.success:
        numbers["status_message"] = _failure_message(sol)
    summary = _jumper_summary(problem, **numbers)
    cols = solution_columns(jumper, sol)
    return RunResult("jumper", problem.task, bool(sol.success), summary, cols, JUMPER_UNITS,
                     tables={"hill.csv": hill_table(hill), "nodes.csv": _node_table(sol)})


def _default_calibration():
    from .problems import Calibration
    return Calibration()


def _node_table(sol: Solution) -> dict:
    cols = {"t": np.ravel(sol.t)}
    for n in Q_NAMES + QD_NAMES:
        cols[n] = np.ravel(sol.states[n])
    return cols
