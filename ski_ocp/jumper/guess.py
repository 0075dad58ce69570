"""Initial guesses for the jumper OCPs: the rigid flight from a take-off to the first contact
with the hill, and time samples of a flight as a guess."""

from __future__ import annotations

import numpy as np

from ski_ocp.jumper.model import Flight, Takeoff, simulate_flight
from ski_ocp.jumper.statements import state_names


def rigid_guess(jumper, hill, takeoff, t_max: float = 10.0) -> Flight:
    """The rigid flight (rigid-maintenance torques) from a take-off to the first contact of any
    point with the hill, ``t_max`` [s] at most: ``simulate_flight`` without torques (casadi's
    cvodes on a 0.02 s grid and the touchdown), the first guess of the optimal flight."""
    # a guess needs no 1e-12 tolerances; at 1e-10 the named optima are bit for bit those
    # found before the rigid flight had one integrator (nykanen1988-optimal moves 1.7e-7 m
    # at 1e-12: Ipopt's tolerance, from another start)
    return simulate_flight(jumper, hill, takeoff, t_max=t_max, rtol=1e-10, atol=1e-10)


def guess_from_flight(jumper, flight, names_torques=None) -> dict:
    """Time samples of a forward flight as an initial guess (states, torques, accelerations)."""
    q_names, qd_names, u_names = state_names(jumper)
    names_torques = u_names if names_torques is None else names_torques
    t = flight.t
    g = {"t": t, "final_time": flight.flight_time}
    for i, n in enumerate(q_names):
        g[n] = flight.q[i]
    for i, n in enumerate(qd_names):
        g[n] = flight.qd[i]
    for i, n in enumerate(names_torques):
        g[n] = flight.torques[i]
    qdd = np.array(jumper.functions["qdd"].map(t.size)(flight.q, flight.qd, flight.torques).full())
    for i, n in enumerate(qd_names):
        g[f"der({n})"] = qdd[i]
    return g


def perturbed_guess(jumper, hill, takeoff, problem, k):
    """A rigid flight with another take-off omega: a different basin for multi-start."""
    rng = np.random.default_rng(problem.guess.seed + k)
    omega = float(np.ravel(takeoff.omega)[0]) + rng.uniform(-0.4, 0.4)
    alt = Takeoff(takeoff.vx, takeoff.vy, takeoff.th_deg, omega, takeoff.ankle_position)
    fl = rigid_guess(jumper, hill, alt, t_max=problem.simulation_t_max)
    return (f"rigid flight with omega = {omega:.3f} rad/s", guess_from_flight(jumper, fl))
