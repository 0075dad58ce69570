"""Run a validated problem: simulate or solve it, and package the outcome as a RunResult."""

from __future__ import annotations

import math

import numpy as np

from ski_ocp.environment.wind import fis_numbers
from ski_ocp.jumper.activation import generator_columns, phase_torques
from ski_ocp.jumper.build import JumperSetup
from ski_ocp.jumper.schema import JumperProblem
from ski_ocp.jumper.statements import state_names
from ski_ocp.jumper.takeoffs import TAKEOFFS
from ski_ocp.ocp.accuracy import interval_defects, resimulate
from ski_ocp.ocp.solution import Solution

# The source papers' numbers (Hubbard et al. 1989), shown beside ours — never used as results.
PUBLISHED_REFERENCE = {
    "hubbard1989-rigid": {"distance_m": 91.86, "flight_time_s": 3.62,
                          "source": "Hubbard et al. 1989, Fig. 6 (rigid flight, Table 3)"},
    "hubbard1989-optimal": {"distance_m": 95.3, "flight_time_s": 4.4,
                            "source": "Hubbard et al. 1989, Fig. 8c (preliminary optimised "
                                      "flight)"},
    "nykanen1988-optimal": {"distance_m": 89.5,
                            "source": "Hubbard et al. 1989, Table 1 (measured, M.N.)"},
    "ulaga1988-optimal": {"distance_m": 72.0,
                          "source": "Hubbard et al. 1989, Table 1 (measured, P.U., second round)"},
    "edwards1988-optimal": {"distance_m": 55.0, "flight_time_s": 2.0,
                            "source": "Hubbard et al. 1989, Table 1 and text (measured, M.E.)"},
}
PUBLISHED_REFERENCE["hubbard1989-rigid-omega"] = PUBLISHED_REFERENCE["hubbard1989-rigid"]
PUBLISHED_REFERENCE["calibrate-hubbard1989"] = PUBLISHED_REFERENCE["hubbard1989-rigid"]

JUMPER_UNITS = {
    "t": "s", "x": "m", "y": "m", "th1": "rad", "th2": "rad", "th3": "rad", "th4": "rad",
    "xd": "m/s", "yd": "m/s", "th1d": "rad/s", "th2d": "rad/s", "th3d": "rad/s",
    "th4d": "rad/s", "Ta": "N m", "Th": "N m", "Ts": "N m", "x_cm": "m", "y_cm": "m",
    "vx_cm": "m/s", "vy_cm": "m/s", "alpha": "rad", "th0": "rad", "theta": "rad",
    "sigma": "rad", "phi": "rad", "L": "N", "D": "N", "PM": "N m", "Fx": "N", "Fy": "N",
    "MB": "N m", "H": "kg m^2/s (angular momentum about the CM)",
    "x_<point>, y_<point>": "m (ski_tail, ski_tip, ankle, hip, shoulder, wrist)",
}
#: Units of the five-link jumper's columns (link 2 shanks, 3 thighs, 4 torso, 5 arms).
KNEE_UNITS = {**JUMPER_UNITS, "th5": "rad", "th5d": "rad/s", "Tk": "N m",
              "kappa": "rad (knee flexion, 0 straight)",
              "x_<point>, y_<point>": "m (ski_tail, ski_tip, ankle, knee, hip, shoulder, wrist)"}


def units_of(jumper) -> dict:
    """The column units of a four- or five-link jumper's trajectory."""
    return KNEE_UNITS if jumper.knee else JUMPER_UNITS


def jumper_columns(jumper, t, q, qd, torques) -> dict[str, np.ndarray]:
    """Trajectory columns of a jumper flight from states and torques at times t."""
    t = np.asarray(t, dtype=float)
    q_names, qd_names, u_names = state_names(jumper)
    q = np.asarray(q, dtype=float).reshape(jumper.nq, -1)
    qd = np.asarray(qd, dtype=float).reshape(jumper.nq, -1)
    torques = np.asarray(torques, dtype=float).reshape(len(u_names), -1)
    cols = {"t": t}
    for i, n in enumerate(q_names):
        cols[n] = q[i]
    for i, n in enumerate(qd_names):
        cols[n] = qd[i]
    for i, n in enumerate(u_names):
        cols[n] = torques[i]
    N = t.size
    outs = np.array(jumper.functions["outputs"].map(N)(q, qd).full())
    cols.update({"x_cm": outs[0], "y_cm": outs[1], "vx_cm": outs[2], "vy_cm": outs[3]})
    names = jumper.aero_outputs
    named = dict(zip(names, outs[4:4 + len(names)]))
    for n in ("alpha", "th0", "theta", "sigma", "phi", "L", "D", "PM", "Fx", "Fy", "MB"):
        cols[n] = named[n]
    if jumper.knee:
        cols["kappa"] = named["kappa"]
    cols["H"] = outs[4 + len(names)]
    pts = np.array(jumper.functions["points"].map(N)(q).full())
    points = jumper.point_names
    for k, name in enumerate(points):
        cols[f"x_{name}"] = pts[0, k::len(points)]
        cols[f"y_{name}"] = pts[1, k::len(points)]
    return cols


# what each task optimises, as a result names it (``optimised``; the command line prints it):
# the quantity, the summary field holding its value, its unit and the sense; None: nothing
# is optimised, and why
OBJECTIVES = {
    "simulate": (None, "a forward simulation"),
    "inverse-dynamics": (None, "inverse dynamics of the film, scale factors by least squares"),
    "optimal": ("jump distance", "distance_m", "m", "maximised"),
    "rigid-omega": ("jump distance, the take-off angular velocity free", "distance_m", "m",
                    "maximised"),
    "jump": ("jump distance", "distance_m", "m", "maximised"),
    "calibrate": ("misfit to the target distance and flight time", "objective", "",
                  "minimised"),
    "track": ("weighted misfit to the film plus the torque penalty", "objective", "",
              "minimised"),
    "table": ("velocity normal to the table at the edge", "takeoff_velocity_mps.v_normal",
              "m/s", "maximised"),
    "squat-jump": ("squat-jump height (links 2-5's CM rise after the push)", "jump_height_m",
                   "m", "maximised"),
    "calibrate-strength": ("squat-jump height at the calibrated strength scale (the scale is "
                           "found to reach the target)", "jump_height_m", "m", "maximised"),
    "table hold-crouch": ("torques holding the crouch (regulariser)", "objective", "",
                          "minimised"),
}


def optimised(problem: JumperProblem) -> dict:
    """What the problem's task optimises: ``quantity``, ``field`` (of the summary), ``unit``,
    ``sense``; or ``quantity`` None and ``why``."""
    key = problem.task
    if key == "table" and problem.objective.kind == "hold-crouch":
        key = "table hold-crouch"
    entry = OBJECTIVES[key]
    if entry[0] is None:
        return {"quantity": None, "why": entry[1]}
    return dict(zip(("quantity", "field", "unit", "sense"), entry))


def summary_of(problem: JumperProblem, **numbers) -> dict:
    ref = PUBLISHED_REFERENCE.get(problem.name)
    out = {"problem": problem.name, "description": problem.description, "model": "jumper",
           "task": problem.task, "resolved_problem": problem.model_dump(mode="json"),
           "optimised": optimised(problem)}
    out.update(numbers)
    if ref and is_published_takeoff(problem):
        out["published_reference"] = ref
    return out


def is_published_takeoff(problem: JumperProblem) -> bool:
    """True if the problem starts from its take-off preset unchanged: only then do Hubbard et
    al.'s numbers for that take-off apply (``--set takeoff.vy=-1.5`` is another jump)."""
    spec = problem.takeoff
    base = TAKEOFFS.get(spec.preset) if spec.preset else None
    if base is None:
        return False
    same = [(spec.vx, base.vx), (spec.vy, base.vy), (spec.angles_deg, base.th_deg),
            (spec.omega, base.omega)]
    return (all(given is None or np.allclose(given, published) for given, published in same)
            and np.allclose(spec.position, base.ankle_position))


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


def takeoff_dict(takeoff) -> dict:
    return {"vx": takeoff.vx, "vy": takeoff.vy, "th_deg": list(takeoff.th_deg),
            "omega": takeoff.omega, "ankle_position": list(takeoff.ankle_position)}


def solution_columns(jumper, sol: Solution, n: int = 401, strength=None):
    """Trajectory columns of a flight's solution; with ``strength`` (its torque generators)
    the torques they make from the activations and the generators' columns
    (``activation.generator_columns``)."""
    t = np.linspace(0.0, sol.final_time, n)
    q_names, qd_names, u_names = state_names(jumper)
    q = np.vstack([sol.sample(name, t).ravel() for name in q_names])
    qd = np.vstack([sol.sample(name, t).ravel() for name in qd_names])
    if strength is None:
        # torques are controls (optimal flight) or algebraics (rigid flights): sample finds
        # both
        torques = np.vstack([sol.sample(name, t).ravel() for name in u_names])
        return jumper_columns(jumper, t, q, qd, torques)
    acts = {k: np.ravel(sol.sample(k, t)) for k in sol.states if k.startswith("a_")}
    torques = phase_torques(sol, t, q, qd, acts, strength, u_names)
    cols = jumper_columns(jumper, t, q, qd, torques)
    cols.update(generator_columns(strength, q, qd, torques, acts, jumper.n_links))
    return cols


def accuracy_numbers(sol: Solution) -> dict:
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


def final_ankle_x(jumper, sol: Solution):
    """(q at t_f, the ankle's x there) of a solution."""
    qf = np.array([sol.states[n][-1] for n in state_names(jumper)[0]]).ravel()
    P = np.array(jumper.functions["points"](qf).full())
    return qf, float(P[0, jumper.point_names.index("ankle")])


def distance_of(jumper, hill, sol: Solution) -> float:
    return float(hill.jump_distance(final_ankle_x(jumper, sol)[1]))


def solution_numbers(jumper, hill, sol: Solution) -> dict:
    qf, xa = final_ankle_x(jumper, sol)
    out = {"status": sol.status, "success": bool(sol.success), "objective": sol.objective,
           "objective_terms": sol.objective_terms, "iterations": sol.iterations,
           "solve_time_s": sol.timings.get("solve_s"), "build_time_s": sol.timings.get("build_s"),
           "timings": sol.timings, "constraint_violation": sol.constraint_violation,
           "distance_m": float(hill.jump_distance(xa)), "flight_time_s": float(sol.final_time),
           "ski_angle_to_slope_deg": float(np.degrees(qf[2] - math.atan(hill.slope(xa)))),
           "parameters": {k: float(np.ravel(v)[0]) for k, v in sol.parameters.items()},
           "transcription": sol.transcription.describe(), "intervals": sol.mesh.intervals}
    qdf = np.array([sol.states[n][-1] for n in state_names(jumper)[1]]).ravel()
    out.update(landing_hardness(jumper, hill, xa, jumper.chain.com_velocity(qf, qdf)))
    return out


def wind_summary(setup: JumperSetup, cols) -> dict:
    """The wind of a flight as FIS measures it: the tangential wind at each measuring
    position the CM passes, their mean TWG [m/s], the hill size HS [m] and the FIS wind
    compensation TWG (HS - 36)/20 [m] (``docs/WIND.md``), from the trajectory columns."""
    return fis_numbers(setup.wind, setup.hill_size, cols["x_cm"], cols["vx_cm"], cols["vy_cm"],
                       cols["t"], setup.measuring_positions)


def node_table(sol: Solution) -> dict:
    cols = {"t": np.ravel(sol.t)}
    for n in sol.states:
        if n in ("x", "y", "xd", "yd") or n.startswith("th"):
            cols[n] = np.ravel(sol.states[n])
    return cols
