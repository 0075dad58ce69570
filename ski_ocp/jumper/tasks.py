"""The jumper tasks: a validated problem in, a RunResult out (simulate, optimal, rigid-omega,
calibrate; inverse-dynamics and track of a measured flight in ``measured_tasks``)."""

from __future__ import annotations

import time

import numpy as np

from ski_ocp.jumper import build
from ski_ocp.jumper.activation import GENERATOR_UNITS, generator_report
from ski_ocp.jumper.optimal_flight import refine_optimal, solve_optimal, solve_rigid
from ski_ocp.jumper.schema import Calibration, JumperProblem
from ski_ocp.jumper.simulation import simulate_flight
from ski_ocp.jumper.tables import (
    accuracy_numbers,
    hill_table,
    jumper_columns,
    landing_hardness,
    node_table,
    solution_columns,
    solution_numbers,
    summary_of,
    takeoff_dict,
    units_of,
    wind_summary,
)
from ski_ocp.results.phases import span_phase
from ski_ocp.results.record import RunResult


def optimise(problem: JumperProblem, progress=None) -> RunResult:
    """Solve an optimisation task: ``optimal``, ``rigid-omega`` or ``calibrate``."""
    t_start = time.perf_counter()
    setup = build.build_setup(problem)
    if problem.task == "optimal":
        solved = solve_optimal(setup, progress)
        sol, jo, jumper, hill = solved.solution, solved.statement, solved.jumper, solved.hill
        extra = solved.info
        spec = problem.transcription
        if spec.refine_tol is not None and spec.refine_rounds > 0 and sol.success:
            sol, extra["refinement"] = refine_optimal(setup, jo, jumper, sol, progress)
    elif problem.task == "rigid-omega":
        rigid = solve_rigid(setup, ("omega",), None, progress)
        sol, jo, jumper, hill, check = (rigid.solution, rigid.statement, rigid.jumper,
                                        rigid.hill, rigid.check)
        extra = {"touch_history": rigid.history}
        if check is not None:
            extra["forward_simulation_check"] = {"distance_m": check.distance,
                                                 "flight_time_s": check.flight_time,
                                                 "touch_point": check.touch_point}
    elif problem.task == "calibrate":
        cal = problem.calibration or default_calibration()
        free = tuple(cal.parameters)
        rigid = solve_rigid(setup, free, (cal.target_distance, cal.target_flight_time),
                            progress)
        sol, jo, jumper, hill, check = (rigid.solution, rigid.statement, rigid.jumper,
                                        rigid.hill, rigid.check)
        base = setup.aero
        p = {k: float(np.ravel(v)[0]) for k, v in sol.parameters.items()}
        extra = {"touch_history": rigid.history,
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
    takeoff = setup.takeoff
    numbers = solution_numbers(jumper, hill, sol)
    numbers.update(accuracy_numbers(sol))
    numbers.update(extra)
    numbers["takeoff"] = takeoff_dict(takeoff)
    numbers["touch_point"] = "ankle (skis flat)" if jo.kind == "optimal" else jo.touch_point
    numbers["wall_time_s"] = time.perf_counter() - t_start
    if not sol.success:
        numbers["status_message"] = sol.failure_message()
    gens = getattr(jo, "generators", None)
    strength = None if gens is None else gens.strength
    units = units_of(jumper)
    if strength is not None:
        numbers["strength"] = {"model": "generators", "scale": strength.scale}
        units = {**units, **GENERATOR_UNITS}
    summary = summary_of(problem, **numbers)
    cols = solution_columns(jumper, sol, strength=strength)
    if strength is not None:
        summary["strength"].update(generator_report(cols["t"], cols,
                                                    {"flight": np.ones(cols["t"].size, bool)}))
    summary.update(wind_summary(setup, cols))
    return RunResult("jumper", problem.task, bool(sol.success), summary, cols, units,
                     tables={"hill.csv": hill_table(hill), "nodes.csv": node_table(sol)},
                     solution=sol)


def default_calibration():
    return Calibration()


def simulate(problem: JumperProblem, progress=None) -> RunResult:
    """``task: simulate``: the rigid flight (rigid-maintenance torques) to the first contact."""
    setup = build.build_setup(problem)
    jumper, hill, takeoff = setup.jumper, setup.hill, setup.takeoff
    t0 = time.perf_counter()
    flight = simulate_flight(jumper, hill, takeoff, t_max=problem.simulation_t_max)
    elapsed = time.perf_counter() - t0
    landed = flight.touch_point is not None
    t_end = flight.flight_time if landed else flight.t[-1]
    t = np.linspace(0.0, t_end, 401)
    X = flight.dense(t)
    nq = jumper.nq
    torques = np.array(jumper.functions["rigid_torques"].map(t.size)(X[:nq], X[nq:]).full())
    cols = jumper_columns(jumper, t, X[:nq], X[nq:], torques)
    landing = (landing_hardness(jumper, hill, flight.touchdown_x, flight.com_velocity[:, -1])
               if landed else {})
    summary = summary_of(
        problem, status="touchdown" if landed else flight.message, success=landed, **landing,
        objective=None, iterations=0, solve_time_s=elapsed, distance_m=flight.distance,
        flight_time_s=flight.flight_time, touch_point=flight.touch_point,
        ski_angle_to_slope_deg=np.degrees(flight.ski_angle_to_slope),
        takeoff=takeoff_dict(takeoff))
    summary.update(wind_summary(setup, cols))
    return RunResult("jumper", problem.task, landed, summary, cols, units_of(jumper),
                     tables={"hill.csv": hill_table(hill)}, phases=[span_phase("flight", t)])
