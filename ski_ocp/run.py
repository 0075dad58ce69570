"""Run a validated problem: simulate or solve it, and package the outcome as a RunResult."""

from __future__ import annotations

import time

import numpy as np

from . import build
from .problems import JumperProblem, SkierProblem, resolved_yaml
from .results import RunResult

# Seed reference numbers (SPEC 1.7), shown beside ours — never used as results.
SEED_REFERENCE = {
    "hubbard1989-rigid": {"distance_m": 91.86, "flight_time_s": 3.62,
                          "source": "seed 000, Fig. 6 (rigid flight, Table 3)"},
    "hubbard1989-optimal": {"distance_m": 95.3, "flight_time_s": 4.4,
                            "source": "seed 000, Fig. 8c (preliminary optimised flight)"},
    "nykanen1988-optimal": {"distance_m": 89.5, "source": "seed 000, Table 1 (measured, M.N.)"},
    "ulaga1988-optimal": {"distance_m": 72.0,
                          "source": "seed 000, Table 1 (measured, P.U., second round)"},
    "edwards1988-optimal": {"distance_m": 55.0, "flight_time_s": 2.0,
                            "source": "seed 000, Table 1 and text (measured, M.E.)"},
}
SEED_REFERENCE["hubbard1989-rigid-omega"] = SEED_REFERENCE["hubbard1989-rigid"]
SEED_REFERENCE["calibrate-hubbard1989"] = SEED_REFERENCE["hubbard1989-rigid"]

JUMPER_UNITS = {
    "t": "s", "x": "m", "y": "m", "th1": "rad", "th2": "rad", "th3": "rad", "th4": "rad",
    "xd": "m/s", "yd": "m/s", "th1d": "rad/s", "th2d": "rad/s", "th3d": "rad/s",
    "th4d": "rad/s", "Ta": "N m", "Th": "N m", "Ts": "N m", "x_cm": "m", "y_cm": "m",
    "vx_cm": "m/s", "vy_cm": "m/s", "alpha": "rad", "th0": "rad", "theta": "rad",
    "sigma": "rad", "phi": "rad", "L": "N", "D": "N", "PM": "N m", "Fx": "N", "Fy": "N",
    "MB": "N m", "H": "kg m^2/s (angular momentum about the CM)",
    "x_<point>, y_<point>": "m (ski_tail, ski_tip, ankle, hip, shoulder, wrist)",
}


def jumper_columns(jumper, t, q, qd, torques) -> dict[str, np.ndarray]:
    """Trajectory columns of a jumper flight from states and torques at times t."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float).reshape(6, -1)
    qd = np.asarray(qd, dtype=float).reshape(6, -1)
    torques = np.asarray(torques, dtype=float).reshape(3, -1)
    cols = {"t": t}
    for i, n in enumerate(("x", "y", "th1", "th2", "th3", "th4")):
        cols[n] = q[i]
    for i, n in enumerate(("xd", "yd", "th1d", "th2d", "th3d", "th4d")):
        cols[n] = qd[i]
    for i, n in enumerate(("Ta", "Th", "Ts")):
        cols[n] = torques[i]
    from .models.jumper import AERO_OUTPUTS, POINT_NAMES
    N = t.size
    outs = np.array(jumper.functions["outputs"].map(N)(q, qd).full())
    cols.update({"x_cm": outs[0], "y_cm": outs[1], "vx_cm": outs[2], "vy_cm": outs[3]})
    named = dict(zip(AERO_OUTPUTS, outs[4:4 + len(AERO_OUTPUTS)]))
    for n in ("alpha", "th0", "theta", "sigma", "phi", "L", "D", "PM", "Fx", "Fy", "MB"):
        cols[n] = named[n]
    cols["H"] = outs[4 + len(AERO_OUTPUTS)]
    pts = np.array(jumper.functions["points"].map(N)(q).full())
    for k, name in enumerate(POINT_NAMES):
        cols[f"x_{name}"] = pts[0, k::len(POINT_NAMES)]
        cols[f"y_{name}"] = pts[1, k::len(POINT_NAMES)]
    return cols


def _jumper_summary(problem: JumperProblem, **numbers) -> dict:
    ref = SEED_REFERENCE.get(problem.name)
    out = {"problem": problem.name, "description": problem.description, "model": "jumper",
           "task": problem.task, "resolved_problem": problem.model_dump(mode="json")}
    out.update(numbers)
    if ref:
        out["seed_reference"] = ref
    return out


def landing_hardness(jumper, hill, x_ankle, v_cm) -> dict:
    """The CM's slope-normal speed at touchdown and the fall height it is worth, v² / 2g."""
    vn = float(hill.normal_speed(x_ankle, np.asarray(v_cm, dtype=float).ravel()))
    return {"landing_normal_speed_mps": vn,
            "landing_equivalent_fall_height_m": vn ** 2 / (2 * jumper.links["g"])}


def hill_table(hill, x_max=None) -> dict[str, np.ndarray]:
    x_end = hill.x_max if x_max is None else x_max
    x = np.linspace(0.0, x_end, 1001)
    return {"x": x, "y": np.asarray(hill.height(x), dtype=float).ravel(),
            "distance": np.asarray(hill.arc_length(x), dtype=float).ravel()}


def simulate_jumper(problem: JumperProblem, progress=None) -> RunResult:
    from .models.jumper import simulate_flight
    jumper = build.jumper(problem)
    hill = build.hill(problem)
    takeoff = build.takeoff(problem)
    t0 = time.perf_counter()
    flight = simulate_flight(jumper, hill, takeoff, t_max=problem.simulation_t_max)
    elapsed = time.perf_counter() - t0
    landed = flight.touch_point is not None
    t_end = flight.flight_time if landed else flight.t[-1]
    t = np.linspace(0.0, t_end, 401)
    X = flight.dense(t)
    torques = np.array(jumper.functions["rigid_torques"].map(t.size)(X[:6], X[6:]).full())
    cols = jumper_columns(jumper, t, X[:6], X[6:], torques)
    landing = (landing_hardness(jumper, hill, flight.touchdown_x, flight.com_velocity[:, -1])
               if landed else {})
    summary = _jumper_summary(
        problem, status="touchdown" if landed else flight.message, success=landed, **landing,
        objective=None, iterations=0, solve_time_s=elapsed, distance_m=flight.distance,
        flight_time_s=flight.flight_time, touch_point=flight.touch_point,
        ski_angle_to_slope_deg=np.degrees(flight.ski_angle_to_slope),
        takeoff=_takeoff_dict(takeoff))
    return RunResult("jumper", problem.task, landed, summary, cols, JUMPER_UNITS,
                     tables={"hill.csv": hill_table(hill)})


def _takeoff_dict(takeoff) -> dict:
    return {"vx": takeoff.vx, "vy": takeoff.vy, "th_deg": list(takeoff.th_deg),
            "omega": takeoff.omega, "ankle_position": list(takeoff.ankle_position)}


def run(problem, progress=None) -> RunResult:
    """Dispatch a validated problem to its task."""
    if isinstance(problem, JumperProblem):
        if problem.task == "simulate":
            return simulate_jumper(problem, progress)
        from . import jumper_ocp
        return jumper_ocp.run(problem, progress)
    if isinstance(problem, SkierProblem):
        from . import skier_runs
        return skier_runs.run(problem, progress)
    raise TypeError(f"not a problem: {type(problem).__name__}")


__all__ = ["run", "jumper_columns", "hill_table", "SEED_REFERENCE", "resolved_yaml"]
