"""Solving the jumper OCPs: the optimal flight (built once, re-solved at other take-offs,
multi-start) and the rigid flights (restated for the point that touches first)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ski_ocp.jumper import build
from ski_ocp.jumper.build import JumperSetup
from ski_ocp.jumper.guess import (
    first_guess,
    guess_from_flight,
    perturbed_guess,
    perturbed_posture_guess,
    rigid_guess,
    tuck_guesses,
)
from ski_ocp.jumper.model import Jumper
from ski_ocp.jumper.simulation import Flight, simulate_flight
from ski_ocp.jumper.statements import (
    JumperOCP,
    build_optimal,
    build_rigid,
    ipopt_options,
    takeoff_constants,
    transcription_of,
    wind_constants,
)
from ski_ocp.jumper.tables import distance_of
from ski_ocp.jumper.takeoffs import Takeoff
from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.ocp.refine import refine
from ski_ocp.ocp.solution import Solution


def _solver_call(problem, nlp: CollocationNLP, guess, progress, constants=None,
                 cold_start=False):
    return nlp.solve(guess=guess, solver_options=ipopt_options(problem, cold_start),
                     jit=problem.solver.jit, callback=progress, constants=constants,
                     solver=problem.solver.name)


class OptimalFlight:
    """``task: optimal`` for one problem: the NLP is built once and can be solved again at
    other take-off conditions (they enter as NLP constants), warm-started from a neighbour.
    Built from a :class:`~ski_ocp.jumper.build.JumperSetup` (or a validated problem, whose
    setup it builds)."""

    def __init__(self, setup):
        setup = build.setup_of(setup)
        problem = setup.problem
        self.setup, self.problem = setup, problem
        self.jumper, self.hill, self.takeoff = setup.jumper, setup.hill, setup.takeoff
        self._rigid = (self.takeoff, self._rigid_guess(self.takeoff))
        rigid = self._rigid[1]
        if np.ptp(np.ravel(np.asarray(self.takeoff.omega, dtype=float))) > 0:
            rigid = first_guess(self.jumper, self.hill, self.takeoff,
                                t_max=problem.simulation_t_max)[1]
        tf0 = rigid.flight_time if rigid.success else 3.5
        self.jo = build_optimal(problem, self.jumper, self.hill, self.takeoff, tf0)
        self.nlp = CollocationNLP(self.jo.ocp, transcription_of(problem),
                                  intervals=problem.transcription.intervals)

    def _rigid_guess(self, takeoff):
        if getattr(self, "_rigid", (None,))[0] == takeoff:
            return self._rigid[1]
        return rigid_guess(self.jumper, self.hill, takeoff, t_max=self.problem.simulation_t_max)

    def solve(self, takeoff: Takeoff | None = None, guess=None, progress=None,
              multistart: int | None = None, wind=None):
        """Best of the starts (the rigid flight first, then rigid flights with other take-off
        omegas, ``guess.multistart`` in all, then ``solver.starts - 1`` posture flights:
        :meth:`extra_starts`). A five-link take-off whose links turn at different rates (a
        table's) starts from the posture flight and from two tuck flights
        (:func:`~ski_ocp.jumper.guess.tuck_guesses`) instead of the rigid flight. ``guess``
        (e.g. a neighbour's Solution) replaces the first start. ``wind`` (a ``WindField`` with
        the built one's stations) re-solves in another wind. With ``guess`` or ``multistart``
        given (a sweep's point, the benchmark) only ``multistart`` starts are made. Returns
        (Solution, info) with the guess used and every start's outcome."""
        takeoff = takeoff or self.takeoff
        problem, hill = self.problem, self.hill
        jumper = self.jumper if wind is None else self.jumper.with_wind(wind)
        if jumper.wind.x != self.jumper.wind.x:
            raise ValueError("the built NLP has other wind stations: build another flight")
        n_starts = problem.guess.multistart if multistart is None else multistart
        info = {}
        if guess is None and np.ptp(np.ravel(np.asarray(takeoff.omega, dtype=float))) > 0:
            label, fl = first_guess(jumper, hill, takeoff, t_max=problem.simulation_t_max)
            starts = [(label, guess_from_flight(jumper, fl))]
            if multistart is None and jumper.knee:
                # a table's take-off: the flight's optima from it are many, and the whole
                # jump's starts with a tuck (docs/MODELLING.md, "Starts and local optima")
                starts += [(lb, guess_from_flight(jumper, f))
                           for lb, f in tuck_guesses(jumper, hill, takeoff, problem)]
        elif guess is None:
            rigid = (self._rigid_guess(takeoff) if jumper is self.jumper else
                     rigid_guess(jumper, hill, takeoff, t_max=problem.simulation_t_max))
            label = ("rigid flight from the take-off (rigid-maintenance torques): touchdown "
                     f"{rigid.flight_time:.3f} s, {rigid.distance:.2f} m")
            starts = [(label, guess_from_flight(jumper, rigid))]
        else:
            starts = [("warm start from a neighbouring solution", guess)]
        for k in range(1, n_starts):
            starts.append(perturbed_guess(jumper, hill, takeoff, problem, k))
        if guess is None and multistart is None:
            starts += self.extra_starts(jumper, takeoff)
        constants = {**takeoff_constants(jumper, takeoff), **wind_constants(jumper)}
        best, tried = None, []
        for label, g in starts:
            sol = _solver_call(problem, self.nlp, g, progress, constants,
                               cold_start=not isinstance(g, Solution))
            tried.append({"guess": label, "status": sol.status, "iterations": sol.iterations,
                          "distance_m": distance_of(jumper, hill, sol) if sol.success
                          else None})
            # another start must be better beyond the solver's tolerance to replace the first
            better = best is None or (sol.success and (
                not best[1].success
                or sol.objective < best[1].objective - 1e-7 * abs(best[1].objective)))
            if better:
                best = (label, sol)
        info["guess_used"], info["starts"] = best[0], tried
        return best[1], info


    def extra_starts(self, jumper, takeoff) -> list:
        """The starts of ``solver.starts`` beyond the first: (label, guess) of posture
        flights to perturbed postures at perturbed rates (``guess.seed``)."""
        problem = self.problem
        out = []
        for k in range(1, problem.solver.starts):
            label, fl = perturbed_posture_guess(jumper, self.hill, takeoff, problem, k)
            out.append((label, guess_from_flight(jumper, fl)))
        return out


@dataclass
class OptimalSolve:
    """A solved optimal flight: the solution, its statement, the jumper and hill it was
    solved for, the starts tried (``info``: the guess used, every start's outcome) and the
    NLP (to re-solve it)."""
    solution: Solution
    statement: JumperOCP
    jumper: Jumper
    hill: object
    info: dict
    nlp: CollocationNLP


@dataclass
class RigidSolve:
    """A solved rigid flight (``rigid-omega``, ``calibrate``): the solution, its statement
    (for the touching point of the last restatement), the jumper and hill, the forward
    simulation at the optimum that confirmed the touching point (None if none did) and each
    restatement's outcome (``history``)."""
    solution: Solution
    statement: JumperOCP
    jumper: Jumper
    hill: object
    check: Flight | None
    history: list


def solve_optimal(setup: JumperSetup, progress=None, guess=None) -> OptimalSolve:
    """Solve ``task: optimal`` for a setup."""
    flight = OptimalFlight(setup)
    sol, info = flight.solve(guess=guess, progress=progress)
    return OptimalSolve(sol, flight.jo, flight.jumper, flight.hill, info, flight.nlp)


def solve_rigid(setup: JumperSetup, free, targets=None, progress=None, takeoff=None,
                jumper=None) -> RigidSolve:
    """Solve a rigid flight of a setup with the parameters ``free`` (omega, lift_scale,
    drag_scale), to ``targets`` (distance [m], flight time [s]) if given (``calibrate``);
    ``takeoff`` and ``jumper`` replace the setup's."""
    problem = setup.problem
    jumper, hill = jumper or setup.jumper, setup.hill
    takeoff = takeoff or setup.takeoff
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
        variant, variant_takeoff = _rigid_variant(jumper, takeoff, sol)
        check = simulate_flight(variant, hill, variant_takeoff, t_max=problem.simulation_t_max)
        if check.touch_point == touch:
            return RigidSolve(sol, jo, jumper, hill, check, history)
        touch, flight = check.touch_point, check
    return RigidSolve(sol, jo, jumper, hill, None, history)


def _rigid_variant(jumper, takeoff, sol):
    """(jumper, takeoff) of a rigid flight with the solution's parameters applied."""
    p = {k: float(np.ravel(v)[0]) for k, v in sol.parameters.items()}
    if "lift_factor" in p or "drag_factor" in p:
        jumper = jumper.with_aero_factors(p.get("lift_factor", 1.0), p.get("drag_factor", 1.0))
    if "omega" in p:
        takeoff = Takeoff(takeoff.vx, takeoff.vy, takeoff.th_deg, p["omega"],
                          takeoff.ankle_position)
    return jumper, takeoff


def refine_optimal(setup: JumperSetup, jo, jumper, sol, progress):
    """Split the intervals whose re-integration defect exceeds the tolerance and re-solve:
    ``refine_tol`` bounds position [m] and angle [rad] defects, ten times it the rates."""
    problem = setup.problem
    tol = problem.transcription.refine_tol
    res = refine(jo.ocp, sol, {"position": tol, "angle": tol, "default": 10 * tol},
                 max_rounds=problem.transcription.refine_rounds,
                 constants=takeoff_constants(jumper, setup.takeoff),
                 solver_options=ipopt_options(problem), callback=progress)
    return res.solution, {"converged": res.converged, "rounds": res.rounds,
                          "history": res.history, "tolerance": tol}
