"""The skier tasks: a validated problem in, a RunResult out (the dissertation's stroke replay,
the push optimisations)."""

from __future__ import annotations

import time

import numpy as np

from ski_ocp.ocp.dae import cumulative_quadrature, quadrature
from ski_ocp.results.phases import span_phase
from ski_ocp.results.record import RunResult
from ski_ocp.skier import build, forcedata, v2
from ski_ocp.skier.cycle import evaluate as evaluate_cycle
from ski_ocp.skier.cycle import settings as cycle_settings
from ski_ocp.skier.cycle import solve_cycle, two_strokes
from ski_ocp.skier.push import (
    evaluate,
    interval_check,
    point_numbers,
    reference_stroke,
    resimulation,
    settings,
    solve_push,
)
from ski_ocp.skier.replay import ReplayConfig, replay_stroke
from ski_ocp.skier.schema import SkierProblem
from ski_ocp.skier.tables import SKIER_UNITS, optimised, simulation_columns

#: the units of a cycle's columns (the skier's and the cycle's own)
CYCLE_UNITS = {**SKIER_UNITS, "F_leg": "N (leg actuator, along the lower leg)",
               "l": "m (|R3 - R1|)", "d": "m (slider |R3 - R2|)", "d_d": "m/s", "l_d": "m/s",
               "W_budget": "J (push plus drivers)", "power_*": "W"}


def replay(problem: SkierProblem, progress=None) -> RunResult:
    t0 = time.perf_counter()
    setup = build.build_setup(problem)
    opts = setup.parameters
    mu = problem.snow.mu
    cfg = ReplayConfig(v0=problem.stroke.v0, force_file=problem.push.data,
                       stroke=problem.push.stroke, n_harmonics=problem.push.harmonics,
                       duration=problem.stroke.duration, mu=mu,
                       friction=problem.snow.friction, drag=problem.air.drag,
                       skier={k: v for k, v in opts.items() if k != "duration"})
    rep = replay_stroke(cfg, strokes=setup.force_strokes)
    sim, ref = rep.simulation, rep.reference
    summary = {"problem": problem.name, "description": problem.description, "model": "skier",
               "task": problem.task, "resolved_problem": problem.model_dump(mode="json"),
               "optimised": optimised(problem.task),
               "status": "simulated", "objective": None, "iterations": 0,
               "solve_time_s": time.perf_counter() - t0}
    summary.update(rep.summary())
    summary["work_J"] = sim.work()
    summary["no_push_work_J"] = ref.work()
    cols = simulation_columns(sim)
    ref_cols = simulation_columns(ref)
    seg = rep.segment
    tau = seg.t - seg.t[0]
    fit_table = {"t": tau, "Fx_data": seg.Fx, "Fy_data": seg.Fy, "Fz_data": seg.Fz}
    for k in ("Fx", "Fy", "Fz"):
        fit_table[f"{k}_fit"] = np.array([float(rep.fits[k](ti)) for ti in tau])
    return RunResult("skier", problem.task, True, summary, cols, SKIER_UNITS,
                     tables={"reference_no_push.csv": ref_cols, "force_fit.csv": fit_table},
                     phases=[span_phase("stroke", cols["t"])])


def _reference_columns(ref) -> dict:
    cols = simulation_columns(ref)
    cols["l"] = np.full(ref.t.size, ref.params.leg_extension[0])
    return cols


def optimise(problem: SkierProblem, progress=None) -> RunResult:
    """Solve a push problem (``task: max-distance`` or ``min-effort``)."""
    t_start = time.perf_counter()
    st = settings(build.build_setup(problem))
    if progress is not None and hasattr(progress, "status"):
        progress.status("no-push reference stroke")
    ref = reference_stroke(st)
    solved = solve_push(st, ref, progress=progress)
    po, sol, ref = solved.po, solved.solution, solved.reference
    # the quick check always; the 1e-10 re-simulation and the Baumgarte variant on request
    full = problem.control.checks == "full"
    check = interval_check(sol)
    resim = resimulation(po, sol) if full else None
    comparison = None
    if full and st.dae == "drift-free":
        # the Baumgarte form beside it, on the same mesh, started from the optimum
        if progress is not None and hasattr(progress, "status"):
            progress.status("Baumgarte variant for comparison")
        baumgarte = solve_push(st, ref, dae="baumgarte", guess=sol)
        pb, solb = baumgarte.po, baumgarte.solution
        pbs = evaluate(pb, solb)
        comparison = {"dae": "baumgarte", "alpha_beta": list(pb.mv.baumgarte),
                      "status": solb.status,
                      "success": bool(solb.success), "iterations": solb.iterations,
                      "solve_time_s": solb.timings["solve_s"], "distance_m": pbs.distance,
                      "distance_with_glide_m": pbs.objective_distance, "drift": pbs.drift.to_dict()}
    T = st.params.duration
    ref_work = ref.work()
    ref_drivers = sum(v for k, v in ref_work.items() if k.startswith("leg_") or k == "track_height")
    # the scalar numbers a sweep point records, then what only a single run reports
    numbers, ps = point_numbers(po, sol, reference=ref)
    summary = {
        "problem": problem.name, "description": problem.description, "model": "skier",
        "task": problem.task, "resolved_problem": problem.model_dump(mode="json"),
        "optimised": optimised(problem.task),
        "objective_terms": sol.objective_terms,
        "solve_time_s": sum(x["solve_s"] for x in po.stages),
        "build_time_s": sol.timings["build_s"],
        "solve_stages": po.stages, "transcription": st.transcription.describe(),
    }
    summary.update(numbers)
    summary.update({
        "wall_time_s": time.perf_counter() - t_start,
        "no_push_final_vx_cm_mps": float(ref.com_velocity[0, -1]),
        "no_push_mean_vx_cm_mps": ref.distance / T,
        "drift_at_nodes": {"position": ps.drift.max_position_at_nodes,
                           "velocity": ps.drift.max_velocity_at_nodes},
        "drift_by_constraint": ps.drift.worst(),
        "checks": problem.control.checks, "interval_check": check,
        "resimulation": (None if resim is None else
                         {k: v for k, v in resim.items() if k not in ("t", "com")}),
        "dae_comparison": comparison,
        "energy_budget_J": ps.energy,
        "no_push_energy_budget_J": {
            "driver_work_J": ref_drivers,
            "extension_driver_work_J": ref_work.get("leg_extension", 0.0),
            "friction_loss_J": -ref_work["friction"], "drag_loss_J": -ref_work["drag"],
            "potential_change_J": float(ref.energy["potential"][-1] - ref.energy["potential"][0]),
            "kinetic_change_J": float(ref.energy["kinetic"][-1] - ref.energy["kinetic"][0])},
        "timings": sol.timings,
    })
    # the synthetic (noise-free) force-binding shape Fz(t), the "measured" push of the dissertation,
    # and the same shape scaled to the optimum's mean leg force, for comparison
    fz_bw = forcedata.synthetic_stroke_shape(sol.t / T)[1]
    shape = fz_bw * st.params.body_weight
    grid = np.linspace(0.0, 1.0, 2001)
    mean_opt = quadrature(sol, ps.columns["F_leg"]) / T
    shape_scaled = shape * mean_opt / (np.mean(forcedata.synthetic_stroke_shape(grid)[1])
                                       * st.params.body_weight)
    opt_table = {"t": sol.t, "F_leg": ps.columns["F_leg"], "measured_Fz_synthetic": shape,
                 "measured_shape_scaled": shape_scaled,
                 "l": ps.columns["l"], "d": ps.columns["d"], "d_d": ps.columns["d_d"]}
    node_t = sol.final_time * sol.mesh.breakpoints
    budget = {"t": node_t}
    for name in [n for n in ps.columns if n.startswith("power_")]:
        budget[f"work_{name[6:]}"] = cumulative_quadrature(sol, ps.columns[name])
    units = dict(SKIER_UNITS)
    units.update({"F_leg": "N (leg actuator, along the lower leg)", "l": "m (|R3 - R1|)",
                  "d": "m (slider |R3 - R2|)", "d_d": "m/s", "W_push": "J"})
    success = bool(sol.success)
    return RunResult("skier", problem.task, success, summary, ps.columns, units,
                     tables={"reference_no_push.csv": _reference_columns(ref),
                             "optimal_push.csv": opt_table, "work_budget.csv": budget},
                     solution=sol)


def cycle(problem: SkierProblem, progress=None) -> RunResult:
    """Solve the steady skating cycle (``task: cycle-max-speed``); with a ``poles:`` section
    the V2 cycle (``skier/v2.py``)."""
    t_start = time.perf_counter()
    st = cycle_settings(build.build_setup(problem))
    if st.poles is not None:
        return v2_cycle(problem, st, t_start, progress)
    cs = solve_cycle(st, progress=progress)
    numbers, cols = evaluate_cycle(cs)
    sol = cs.stroke
    summary = _cycle_summary(problem, st, cs.solution, cs.co.stages, cs.parameters, numbers,
                             t_start)
    node_t = sol.final_time * sol.mesh.breakpoints
    budget = {"t": node_t}
    for name in [n for n in cols if n.startswith("power_")]:
        budget[f"work_{name[6:]}"] = cumulative_quadrature(sol, cols[name])
    return _cycle_result(problem, cs.solution, summary, numbers, cols, dict(CYCLE_UNITS),
                         budget, sol)


def _cycle_summary(problem: SkierProblem, st, solved, stages: list, parameters: dict,
                   numbers: dict, t_start: float) -> dict:
    """The summary of a solved cycle, with or without poles: the problem, the solve's stages,
    timings and parameters (``solved``: the whole problem's solution) and the cycle's
    ``numbers``; the wall time counted from ``t_start``."""
    summary = {
        "problem": problem.name, "description": problem.description, "model": "skier",
        "task": problem.task, "resolved_problem": problem.model_dump(mode="json"),
        "optimised": optimised(problem.task),
        "objective_terms": solved.objective_terms,
        "solve_time_s": sum(x["solve_s"] for x in stages),
        "build_time_s": solved.timings.get("build_s"),
        "solve_stages": stages, "transcription": st.transcription.describe(),
        "parameters": parameters,
    }
    summary.update(numbers)
    summary["wall_time_s"] = time.perf_counter() - t_start
    summary["timings"] = solved.timings
    if not solved.success:
        summary["status_message"] = (f"solver did not converge: {solved.status} after "
                                     f"{solved.iterations} iterations")
    return summary


def _cycle_result(problem: SkierProblem, solved, summary: dict, numbers: dict, cols: dict,
                  units: dict, budget: dict, solution) -> RunResult:
    """A cycle's RunResult: its columns, with the two strokes' top view, the stroke's energy
    flow and the work budget as tables (``solved``: the whole problem's solution, whose
    success it reports; ``solution``: the one the result keeps)."""
    view = two_strokes(cols, np.radians(numbers["ski_yaw_deg"]))
    return RunResult("skier", problem.task, bool(solved.success), summary, cols, units,
                     tables={"two_strokes.csv": {k: v for k, v in view.items()
                                                 if k != "yaw_deg"},
                             "cycle_energy.csv": cycle_energy_table(numbers),
                             "work_budget.csv": budget},
                     solution=solution)


def cycle_energy_table(numbers: dict) -> dict:
    """The energy flow of one stroke [J], one column per term (one row): sources (push,
    drivers' positive work) positive, sinks (drivers' negative work, friction, drag, potential
    change, transfer loss) negative; they sum to zero up to the residual. With poles, their
    work on the body is a source too (the posture reset charged to the budget is not an energy
    flow of the stroke)."""
    d = numbers["driver_work_J"]
    rows = [("push", numbers["push_work_J"]), ("drivers_positive", d["positive"]),
            ("drivers_negative", d["negative"]), ("friction", numbers["friction_work_J"]),
            ("drag", numbers["drag_work_J"]), ("potential", -numbers["potential_change_J"]),
            ("transfer", -numbers["transfer_loss_J"]),
            *([("poles", numbers["pole_work_J"])] if "pole_work_J" in numbers else []),
            ("residual", -numbers["energy_balance_residual_J"])]
    return {f"{name}_J": np.array([value]) for name, value in rows}


def v2_cycle(problem: SkierProblem, st, t_start: float, progress=None) -> RunResult:
    """The V2 cycle: the stroke as a poling phase and a leg-only phase (``skier/v2.py``)."""
    vs = v2.solve_v2(st, progress=progress)
    numbers, cols = v2.evaluate(vs)
    mps = vs.solution
    summary = _cycle_summary(problem, st, mps, vs.vo.stages, vs.parameters, numbers, t_start)
    units = {**CYCLE_UNITS, "W_budget": "J (push, drivers and poles)",
             "F_pole": "N (both poles, along the line tip -> shoulder)",
             "pole_length": "m (|shoulder - tip|)", "pole_length_rate": "m/s",
             "pole_force_*": "N (world frame)", "shoulder_*": "m", "pole_tip_*": "m",
             "snow_across_*": "N (the snow's reaction across the ski, world frame)"}
    budget = v2.work_table(vs)
    return _cycle_result(problem, mps, summary, numbers, cols, units, budget, mps)
