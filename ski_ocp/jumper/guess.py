"""Initial guesses for the jumper OCPs: the rigid flight from a take-off, integrated by cvodes
to the first contact with the hill, and time samples of a flight as a guess."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ski_ocp.errors import check_interrupt
from ski_ocp.jumper.model import POINT_NAMES, Takeoff, initial_state
from ski_ocp.jumper.statements import Q_NAMES, QD_NAMES, U_NAMES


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
            check_interrupt()  # Ctrl-C inside the integrator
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


def perturbed_guess(jumper, hill, takeoff, problem, k):
    """A rigid flight with another take-off omega: a different basin for multi-start."""
    rng = np.random.default_rng(problem.guess.seed + k)
    omega = float(np.ravel(takeoff.omega)[0]) + rng.uniform(-0.4, 0.4)
    alt = Takeoff(takeoff.vx, takeoff.vy, takeoff.th_deg, omega, takeoff.ankle_position)
    fl = rigid_guess(jumper, hill, alt, t_max=problem.simulation_t_max)
    return (f"rigid flight with omega = {omega:.3f} rad/s", guess_from_flight(jumper, fl))
