"""Initial guesses for the jumper OCPs: the rigid flight from a take-off to the first contact
with the hill, and time samples of a flight as a guess."""

from __future__ import annotations

import numpy as np

from ski_ocp.jumper.simulation import Flight, simulate_flight
from ski_ocp.jumper.statements import state_names
from ski_ocp.jumper.takeoffs import Takeoff


def rigid_guess(jumper, hill, takeoff, t_max: float = 10.0) -> Flight:
    """The rigid flight (rigid-maintenance torques) from a take-off to the first contact of any
    point with the hill, ``t_max`` [s] at most: ``simulate_flight`` without torques (casadi's
    cvodes on a 0.02 s grid and the touchdown), the first guess of the optimal flight."""
    # a guess needs no 1e-12 tolerances; at 1e-10 the named optima are bit for bit those
    # found before the rigid flight had one integrator (nykanen1988-optimal moves 1.7e-7 m
    # at 1e-12: Ipopt's tolerance, from another start)
    return simulate_flight(jumper, hill, takeoff, t_max=t_max, rtol=1e-10, atol=1e-10)


#: The flight posture a first guess steers to: Table 3's relative angles of Hubbard et al.
#: (1989) [deg]: four links (theta, sigma, phi) = (20, 20, 165); five links (th2 - th1,
#: kappa, th3 - th4, phi) = (20, 0, 20, 165), the knee straight.
GUESS_POSTURE_DEG = {4: (20.0, 20.0, 165.0), 5: (20.0, 0.0, 20.0, 165.0)}


def posture_flight(jumper, hill, takeoff, t_max: float = 10.0) -> Flight:
    """A flight whose joints are steered to Table 3's posture (critically damped at 8 rad/s;
    the torques are what realises it), to the first contact of any point with the hill.

    The first guess from a take-off whose links turn at different rates (a whole jump's
    take-off state): a rigid flight would keep its joints spinning at those rates."""
    n = jumper.n_links
    signs = np.array((1.0, -1.0, -1.0) if n == 4 else (1.0, 1.0, -1.0, -1.0))
    target = np.radians(GUESS_POSTURE_DEG[n])
    w, nq = 8.0, jumper.nq

    def rel_acc(_t, x):
        r = signs * np.diff(x[2:nq])
        r_dot = signs * np.diff(x[nq + 2:])
        return -2 * w * r_dot - w ** 2 * (r - target)

    return simulate_flight(jumper, hill, takeoff, posture=rel_acc, t_max=t_max, rtol=1e-8,
                           atol=1e-8)


def first_guess(jumper, hill, takeoff, t_max: float = 10.0) -> tuple:
    """(label, Flight): the rigid flight, or, when the take-off's links turn at different
    rates, the flight steered to Table 3's posture (:func:`posture_flight`)."""
    omega = np.ravel(np.asarray(takeoff.omega, dtype=float))
    if np.ptp(omega) == 0.0:
        fl = rigid_guess(jumper, hill, takeoff, t_max=t_max)
        return ("rigid flight from the take-off (rigid-maintenance torques): touchdown "
                f"{fl.flight_time:.3f} s, {fl.distance:.2f} m"), fl
    fl = posture_flight(jumper, hill, takeoff, t_max=t_max)
    return ("flight from the take-off steered to Table 3's posture (its links turn at "
            f"different rates): touchdown {fl.flight_time:.3f} s, {fl.distance:.2f} m"), fl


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
