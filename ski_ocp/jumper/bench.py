"""The jumper's benchmark cases (``ski-ocp bench`` and ``python -m
ski_ocp.app.bench.continuation``; named by its registration in ``app/sports.py``): the optimal
flight's build, Ipopt solve and one warm-started sweep point measured apart, the rigid flights
from the named take-offs as forward simulations, the sweeps timed as path-following and Ipopt
against Fatrop on the named optimal flights."""

from __future__ import annotations

import statistics
import time

from ski_ocp import problems
from ski_ocp.environment.hill import Hill
from ski_ocp.jumper.guess import guess_from_flight, rigid_guess
from ski_ocp.jumper.model import Jumper
from ski_ocp.jumper.optimal_flight import OptimalFlight
from ski_ocp.jumper.simulation import simulate_flight
from ski_ocp.jumper.statements import ipopt_options
from ski_ocp.jumper.tables import distance_of
from ski_ocp.jumper.takeoffs import TAKEOFFS, Takeoff

WARM_DVX = 0.5           # m/s: the sweep-takeoff-vx step
#: the sweeps the continuation benchmark times: (named problem, --vary or None)
CONTINUATION_SWEEPS = (("sweep-takeoff-vx", None), ("hubbard1989-optimal",
                                                     "takeoff.vx=22:26:0.1"),
                       # the whole jump with box bounds (docs/CONTINUATION.md, "Whole jumps")
                       ("jump-hubbard1989-box", "inrun.speed=23.5:24.5:0.25"))
QUICK_CONTINUATION_SWEEPS = (("hubbard1989-optimal", "takeoff.vx=23:24:0.25"),
                             ("hubbard1989-optimal", "takeoff.vx=23:23.5:0.1"),
                             ("jump-hubbard1989-box", "inrun.speed=23.5:23.75:0.25"))
#: the named problems Ipopt and Fatrop are compared on
SOLVER_PROBLEMS = ("hubbard1989-optimal", "nykanen1988-optimal", "ulaga1988-optimal",
                   "edwards1988-optimal")


def measure(problem, spec: dict, out: dict) -> bool:
    """The optimal flight measured stage by stage into ``out`` (setup, NLP build, Ipopt
    split into function evaluations and the rest, a warm-started sweep point at take-off vx
    + 0.5 m/s unless ``spec["warm"]`` is false); False for the other tasks (timed whole)."""
    if problem.task != "optimal":
        return False
    t0 = time.perf_counter()
    flight = OptimalFlight(problem)
    out["setup_s"] = time.perf_counter() - t0 - flight.nlp.build_s
    out["build_s"] = flight.nlp.build_s
    sol, info = flight.solve(multistart=1)
    stats = {k: float(v) for k, v in sol.timings.items()}
    out.update(success=bool(sol.success), status=sol.status, iterations=sol.iterations,
               solve_s=stats["solve_s"], nlp_eval_s=stats["nlp_eval_s"],
               ipopt_rest_s=stats["linear_algebra_s"],
               eval_share=stats["nlp_eval_s"] / stats["solve_s"] if stats["solve_s"] else None,
               distance_m=distance_of(flight.jumper, flight.hill, sol),
               objective=sol.objective, messages=list(sol.messages),
               jit=any("compiled in" in m for m in sol.messages),
               n_variables=flight.nlp.nw, n_constraints=flight.nlp.ng)
    if spec.get("warm", True) and sol.success:
        base = flight.takeoff
        near = Takeoff(base.vx + WARM_DVX, base.vy, base.th_deg, base.omega,
                       base.ankle_position)
        t1 = time.perf_counter()
        warm, _ = flight.solve(takeoff=near, guess=sol, multistart=1)
        out.update(warm_s=time.perf_counter() - t1, warm_solve_s=warm.timings["solve_s"],
                   warm_iterations=warm.iterations, warm_success=bool(warm.success),
                   warm_distance_m=distance_of(flight.jumper, flight.hill, warm))
    return True


def forward_simulations(repeat: int = 1) -> dict:
    """Wall time [s] of the rigid flight from every named take-off to touchdown on k89, in this
    process (the rigid-flight functions built once before); medians over ``repeat``."""
    jumper, hill = Jumper(), Hill.k89()
    simulate_flight(jumper, hill, TAKEOFFS["hubbard1989"])       # build the functions once
    flights = {}
    for name, takeoff in TAKEOFFS.items():
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            f = simulate_flight(jumper, hill, takeoff)
            times.append(time.perf_counter() - t0)
        flights[name] = {"wall_s": statistics.median(times), "flight_time_s": f.flight_time,
                         "distance_m": f.distance, "success": bool(f.success)}
    return {"rigid_flights": flights}


def simulations_markdown(sims: dict) -> list[str]:
    """The rows of the forward-simulation table for the rigid flights."""
    return [f"| rigid flight, {name} take-off, to touchdown ({f['distance_m']:.2f} m) | "
            f"{f['flight_time_s']:.3f} | {f['wall_s']:.3f} |"
            for name, f in sims.get("rigid_flights", {}).items()]


def solvers(names=SOLVER_PROBLEMS, overrides=(), repeat=3) -> list[dict]:
    """Ipopt and Fatrop on the same NLP of each named jumper problem, from the rigid-flight
    guess: iterations, median solve time over ``repeat`` solves (after one untimed solve that
    compiles), time per iteration, and the optimum (to show both found the same)."""
    rows = []
    for name in names:
        problem = problems.load(name, list(overrides) or None)[0]
        flight = OptimalFlight(problem)
        guess = guess_from_flight(flight.jumper, rigid_guess(
            flight.jumper, flight.hill, flight.takeoff, t_max=problem.simulation_t_max))
        opts = ipopt_options(problem)
        for solver in ("ipopt", "fatrop"):
            t0 = time.perf_counter()
            flight.nlp.solve(guess=guess, solver_options=opts, jit=True, solver=solver)
            first = time.perf_counter() - t0
            times = []
            for _ in range(repeat):
                sol = flight.nlp.solve(guess=guess, solver_options=opts, jit=True,
                                       solver=solver)
                times.append(sol.timings["solve_s"])
            med = statistics.median(times)
            rows.append({"problem": name, "solver": solver, "status": sol.status,
                         "iterations": sol.iterations, "solve_s_median": med,
                         "solve_s": times, "s_per_iteration": med / max(sol.iterations, 1),
                         "first_call_s": first, "overrides": list(overrides),
                         "distance_m": distance_of(flight.jumper, flight.hill, sol)
                         if sol.success else None, "final_time_s": sol.final_time})
    return rows
