"""The lab tasks of the jumper's strength (docs/MODELLING.md, "Torque generators"):
``squat-jump`` (the squat jump of :mod:`ski_ocp.jumper.squat` at ``strength.scale``) and
``calibrate-strength`` (the scale with which it reaches ``strength.calibrate_to_jump_height_m``,
then that athlete's whole jump, ``strength.calibrate_whole_jump``)."""

from __future__ import annotations

import json
import time

import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.jumper import build
from ski_ocp.jumper.activation import strength_of, strength_sensitivity
from ski_ocp.jumper.jump import jump_task
from ski_ocp.jumper.schema import JumperProblem
from ski_ocp.jumper.squat import calibrate_scale, solve_squat_jump
from ski_ocp.jumper.strength import ANGLE_NAMES, JOINTS, extensor_signs
from ski_ocp.jumper.tables import summary_of
from ski_ocp.problems.loading import load
from ski_ocp.results.record import RunResult

#: Lab values the squat jump is compared with (never results): imitation jumps of national
#: ski jumpers and squat-jump peak power of trained men.
LAB_VALUES = {"jump_height_in_ski_boots_m": 0.28, "jump_height_in_shoes_m": [0.43, 0.46],
              "peak_power_W_per_kg": [50.0, 60.0]}
#: The whole jump a calibrated athlete jumps (with the calibration's jumper and scale).
WHOLE_JUMP_PROBLEM = "jump-hubbard1989"

SQUAT_UNITS = {"t": "s", "th2": "rad", "th3": "rad", "th4": "rad", "th5": "rad",
               "th2d": "rad/s", "th3d": "rad/s", "th4d": "rad/s", "th5d": "rad/s",
               "delta, kappa, eta, phi": "rad (ankle dorsiflexion, knee flexion, hip flexion, "
                                         "shoulder)",
               "<angle>_rate": "rad/s",
               "T_<joint>": "N m (positive: the extensor's direction)",
               "a_<joint>_<ext|flex>": "activation, 0..1",
               "Tmax_<joint>_<ext|flex>": "N m (available torque of the generator)",
               "P_<joint>": "W (joint power T omega_ext)", "Rx, Ry": "N (ground on the ankle)",
               "x_cm, y_cm": "m (links 2-5, ankle at the origin)", "vx_cm, vy_cm": "m/s",
               "x_ankle, y_ankle": "m"}


def _solve_options(problem: JumperProblem) -> dict:
    tr, so = problem.transcription, problem.solver
    if tr.method != "lgr":
        raise InputError("the squat jump is solved with LGR collocation only",
                         field="transcription.method")
    opts = {k: getattr(so, k) for k in ("tol", "max_iter") if k in so.model_fields_set}
    return {"intervals": tr.intervals, "degree": tr.degree, "solver_options": opts}


def squat_columns(result) -> dict:
    """Trajectory columns of a solved squat jump (per node: t0 and the collocation points)."""
    v = result.values
    cols = {"t": v["t"]}
    for k in range(4):
        cols[f"th{k + 2}"] = v["th"][k]
    for k in range(4):
        cols[f"th{k + 2}d"] = v["thd"][k]
    signs = extensor_signs(5)
    for k, j in enumerate(JOINTS):
        cols[ANGLE_NAMES[j]] = v["angles"][k]
    for k, j in enumerate(JOINTS):
        # omega_ext = -d(angle)/dt for ankle, knee, hip; +d(phi)/dt for the shoulder
        rate_sign = 1.0 if j == "shoulder" else -1.0
        cols[f"{ANGLE_NAMES[j]}_rate"] = rate_sign * v["omega_ext"][k]
    for k, j in enumerate(JOINTS):
        cols[f"T_{j}"] = signs[k] * v["torques"][k]
    for k, j in enumerate(JOINTS):
        cols[f"a_{j}_ext"] = v["a_ext"][k]
        cols[f"a_{j}_flex"] = v["a_flex"][k]
        cols[f"Tmax_{j}_ext"] = v["Tmax_ext"][k]
        cols[f"Tmax_{j}_flex"] = v["Tmax_flex"][k]
    for k, j in enumerate(JOINTS):
        cols[f"P_{j}"] = v["joint_power"][k]
    cols["Rx"], cols["Ry"] = v["reaction"][0], v["reaction"][1]
    cols["x_cm"], cols["y_cm"] = v["r_cm"][0], v["r_cm"][1]
    cols["vx_cm"], cols["vy_cm"] = v["v_cm"][0], v["v_cm"][1]
    cols["x_ankle"] = np.zeros_like(v["t"])
    cols["y_ankle"] = np.zeros_like(v["t"])
    return cols


def squat_numbers(result) -> dict:
    """The squat jump's numbers for solution.json (with ``strength.sensitivity_m_per_10pct``,
    the height per +10 % of each generator's T0: :func:`~ski_ocp.jumper.activation.
    strength_sensitivity`)."""
    sol = result.solution
    v = result.values
    T = np.array([v["torques"][k] * s for k, s in enumerate(extensor_signs(5))])
    share = {}
    for k, j in enumerate(JOINTS):
        for d, env in (("ext", v["Tmax_ext"][k]), ("flex", v["Tmax_flex"][k])):
            used = np.maximum(T[k], 0.0) if d == "ext" else np.maximum(-T[k], 0.0)
            share[f"{j}_{d}"] = float(np.max(used / env))
    out = {"jump_height_m": result.height, "push_duration_s": result.duration,
           "peak_power_W": result.peak_power, "peak_power_W_per_kg": result.peak_power_per_kg,
           "body_mass_kg": result.body_mass, "joint_work_J": dict(result.joint_work),
           "energy_change_J": result.energy_change,
           "energy_balance_residual_J": result.energy_residual,
           "takeoff_vy_cm_mps": float(v["v_cm"][1, -1]),
           "largest_share_used": share, "strength_scale": result.scale,
           "objective": float(sol.objective), "iterations": int(sol.iterations),
           "solve_time_s": float(sol.timings.get("solve_s", 0.0)), "lab_values": LAB_VALUES,
           # what 10 % more strength of each generator is worth in metres of height
           "strength": {"sensitivity_m_per_10pct": strength_sensitivity(sol, "jump_height_m")}}
    return out


def _result(problem, result, extra, t_start) -> RunResult:
    numbers = squat_numbers(result)
    numbers.update(extra)
    numbers["status"] = result.solution.status
    numbers["success"] = True
    numbers["wall_time_s"] = time.perf_counter() - t_start
    summary = summary_of(problem, **numbers)
    return RunResult("jumper", problem.task, True, summary, squat_columns(result), SQUAT_UNITS,
                     solution=result.solution)


def squat_jump_task(problem: JumperProblem, progress=None) -> RunResult:
    """``task: squat-jump``: the lab squat jump at ``strength.scale``."""
    del progress
    t_start = time.perf_counter()
    setup = build.build_setup(problem)
    result = solve_squat_jump(problem.strength_scale(), strength_of(problem), setup.jumper,
                              **_solve_options(problem))
    return _result(problem, result, {}, t_start)


def calibrate_strength_task(problem: JumperProblem, progress=None) -> RunResult:
    """``task: calibrate-strength``: the scale with which the squat jump reaches
    ``strength.calibrate_to_jump_height_m``; the result folder holds the squat jump at it and,
    with ``strength.calibrate_whole_jump``, that athlete's whole jump's numbers."""
    t_start = time.perf_counter()
    setup = build.build_setup(problem)
    strength = strength_of(problem)
    options = _solve_options(problem)
    target = problem.strength.calibrate_to_jump_height_m
    tried: dict = {}
    scale = calibrate_scale(target, strength, setup.jumper, tried=tried, xtol=1e-6, **options)
    near = min(tried, key=lambda s: abs(s - scale))
    result = solve_squat_jump(scale, strength, setup.jumper, guess=tried[near].solution,
                              **options)
    extra = {"calibrated_strength_scale": scale, "target_jump_height_m": target,
             "heights_tried": [{"scale": s, "jump_height_m": r.height}
                               for s, r in sorted(tried.items())]}
    if problem.strength.calibrate_whole_jump:
        extra["whole_jump"] = calibrated_whole_jump(problem, scale, progress)
    out = _result(problem, result, extra, t_start)
    whole = extra.get("whole_jump")
    if whole is not None and not whole["success"]:
        # the calibration stands; the athlete's whole jump did not converge: say so
        out.success = False
        out.summary["success"] = False
        out.summary["status"] = whole["status"]
        out.summary["status_message"] = (f"the calibrated athlete's whole jump "
                                         f"({WHOLE_JUMP_PROBLEM}) did not converge: "
                                         f"{whole['status']}")
    return out


def calibrated_whole_jump(problem: JumperProblem, scale: float, progress=None) -> dict:
    """The whole jump (``WHOLE_JUMP_PROBLEM``) of the athlete a calibration found: the
    calibration's jumper at the strength ``scale``; its take-off and distance for
    solution.json (``whole_jump``)."""
    jumper = json.dumps(problem.jumper.model_dump(mode="json", exclude_unset=True))
    jump_problem = load(WHOLE_JUMP_PROBLEM, [f"strength.scale={scale!r}",
                                             f"jumper={jumper}"])[0]
    res = jump_task(jump_problem, progress)
    s = res.summary
    limits = (s.get("strength") or {}).get("limits_takeoff") or {}
    return {"problem": WHOLE_JUMP_PROBLEM, "strength_scale": scale, "status": s["status"],
            "success": bool(res.success), "iterations": s.get("iterations"),
            "distance_m": s.get("distance_m"),
            "takeoff_v_normal_mps": (s.get("takeoff_velocity_mps") or {}).get("v_normal"),
            "table_time_s": s.get("table_time_s"),
            "peak_normal_force_bw": s.get("peak_normal_force_bw"),
            "limits_takeoff": limits.get("generator")}
