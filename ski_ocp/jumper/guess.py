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


def staged_posture_flight(jumper, hill, takeoff, stages, rate: float = 8.0,
                          t_max: float = 10.0) -> Flight:
    """A flight whose joints are steered (critically damped at ``rate`` [rad/s]) to one
    posture after another: ``stages`` is a list of ``(t_end [s], angles [deg])`` in the
    angles of ``GUESS_POSTURE_DEG``, the last stage's posture held to the touchdown."""
    n, nq = jumper.n_links, jumper.nq
    signs = np.array((1.0, -1.0, -1.0) if n == 4 else (1.0, 1.0, -1.0, -1.0))
    ends = [float(t) for t, _ in stages]
    targets = [np.radians(np.asarray(a, dtype=float)) for _, a in stages]
    w = float(rate)

    def rel_acc(t, x):
        k = next((i for i, t_end in enumerate(ends) if t < t_end), len(ends) - 1)
        r = signs * np.diff(x[2:nq])
        r_dot = signs * np.diff(x[nq + 2:])
        return -2 * w * r_dot - w ** 2 * (r - targets[k])

    return simulate_flight(jumper, hill, takeoff, posture=rel_acc, t_max=t_max, rtol=1e-8,
                           atol=1e-8)


#: The tuck the whole jump's optimal flight (box torques) starts with, in the angles of
#: ``GUESS_POSTURE_DEG`` [deg]: within 0.15 s of the edge the knee reaches its flexion bound
#: (the knee's entry is that bound), the shanks close on the skis, the arms swing forward;
#: Table 3's posture follows by 0.3 s (docs/MODELLING.md, "Starts and local optima").
TUCK_DEG = (40.0, None, 40.0, 200.0)
#: (duration of the tuck [s], steering rate [rad/s]) of the tuck starts.
TUCK_STARTS = ((0.15, 16.0), (0.18, 20.0))


def tuck_guesses(jumper, hill, takeoff, problem) -> list:
    """[(label, Flight)]: flights from a table's take-off (five links) steered to the tuck of
    ``TUCK_DEG``, the knee at ``joint_limits.kappa_deg``'s upper bound, then to Table 3's
    posture; one per entry of ``TUCK_STARTS``."""
    knee = float(problem.joint_limits.kappa_deg[1])
    tuck = (TUCK_DEG[0], knee, TUCK_DEG[2], TUCK_DEG[3])
    out = []
    for duration, rate in TUCK_STARTS:
        fl = staged_posture_flight(jumper, hill, takeoff,
                                   [(duration, tuck), (np.inf, GUESS_POSTURE_DEG[5])],
                                   rate=rate, t_max=problem.simulation_t_max)
        out.append((f"flight from the take-off tucked (knee {knee:g} deg) for {duration:g} s "
                    f"at {rate:g} rad/s, then steered to Table 3's posture: touchdown "
                    f"{fl.flight_time:.3f} s, {fl.distance:.2f} m", fl))
    return out


def perturbed_posture_guess(jumper, hill, takeoff, problem, k: int) -> tuple:
    """(label, Flight) of start ``k`` >= 1 of ``solver.starts``: a posture flight to Table 3's
    posture with each steered angle moved by up to 10 deg (the knee stays straight) and a
    steering rate from 5 to 14 rad/s, drawn from ``guess.seed``: another basin of the
    flight's local optima."""
    rng = np.random.default_rng([problem.guess.seed, k, 7])
    base = np.asarray(GUESS_POSTURE_DEG[jumper.n_links], dtype=float)
    moved = np.ones(base.size) if jumper.n_links == 4 else np.array([1.0, 0.0, 1.0, 1.0])
    target = base + moved * rng.uniform(-10.0, 10.0, base.size)
    rate = float(rng.uniform(5.0, 14.0))
    fl = staged_posture_flight(jumper, hill, takeoff, [(np.inf, target)], rate=rate,
                               t_max=problem.simulation_t_max)
    shown = ", ".join(f"{a:.1f}" for a in target)
    return (f"flight steered to the posture ({shown}) deg at {rate:.1f} rad/s: touchdown "
            f"{fl.flight_time:.3f} s, {fl.distance:.2f} m"), fl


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
