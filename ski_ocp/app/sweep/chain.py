"""Solving one chain of neighbouring sweep points in order (the worker side): each point
warm-started from its converged neighbour, a failed one retried cold and then from its other
neighbour; every finished point written at once."""

from __future__ import annotations

import os
import time
from pathlib import Path

from ski_ocp.app.run import run
from ski_ocp.app.sweep.plan import _chain_of
from ski_ocp.app.sweep.points import points_dir, read_point, write_point
from ski_ocp.ocp import jit
from ski_ocp.problems.schema_jumper import JumperProblem
from ski_ocp.problems.schema_skier import SkierProblem
from ski_ocp.results.tables import csv_text

# how a continued point was found (jumper/sweep.py and ocp/continuation.py): copied from the
# successful attempt into the point's record
STEP_FIELDS = ("method", "predictor", "prediction_distance", "intermediate_steps",
               "took_intermediate_steps", "halvings", "active_set_changed", "predictor_time_s",
               "corrector")


def _generic_point(problem):
    """Any other problem (skier, jumper simulate/rigid/calibrate): one cold run."""
    t0 = time.perf_counter()
    res = run(problem)
    s = res.summary
    defect = s.get("max_interval_defect")
    if isinstance(defect, dict):
        vals = [v for v in defect.values() if isinstance(v, (int, float))]
        defect = max(vals) if vals else None
    att = {"start": "cold", "status": s.get("status"), "success": bool(res.success),
           "iterations": s.get("iterations"), "solve_time_s": time.perf_counter() - t0}
    if not res.success:
        att["reason"] = s.get("status_message") or str(s.get("status"))
    out = {"distance_m": s.get("distance_m"), "flight_time_s": s.get("flight_time_s"),
           "objective": s.get("objective"), "max_interval_defect": defect}
    # measured flights: the fitted scales and their standard errors are the point's result
    out.update({k: s[k] for k in ("parameters", "parameter_std_errors", "residual_rms_sigma")
                if k in s})
    return att, out, csv_text(res.columns)


def run_chain(task: dict, on_point=None) -> list[dict]:
    """Solve one chain of neighbouring points in order (worker side). ``task``: the out folder,
    the points (key, values, problem data, hash) and the keys to skip (already finished).
    Each finished point is written at once; returns the records (with the trajectory text,
    for a parent that does not share the folder)."""
    out, entries, skip = Path(task["out"]), task["points"], set(task.get("skip", ()))
    options = {"predictor": task.get("predictor", "auto")}
    chains = {}   # kind -> chain object, built on first use
    records = []
    last = None  # ('solution', Solution) | ('saved', key) of the last converged point
    pending = None  # a failed point waiting for its other neighbour: (entry, record)

    def problem_of(entry):
        d = entry["data"]
        return (JumperProblem if d["model"] == "jumper" else SkierProblem).model_validate(d), d

    def emit(entry, rec, csv):
        rec.update(key=entry["key"], values=dict(entry["values"]),
                   problem_hash=entry["hash"], worker_pid=os.getpid())
        write_point(out, rec, csv)
        records.append({"record": rec, "csv": csv})
        if on_point is not None:
            on_point(rec)

    def kind_of(entry):
        d = entry["data"]
        chain = _chain_of(d["model"], d.get("task"))
        if chain is None:
            return "generic"
        if chain.kind not in chains:
            chains[chain.kind] = chain.build(**options)
        return chain.kind

    def solve_chained(entry, guesses):
        problem, data = problem_of(entry)
        chain = chains[kind_of(entry)]
        attempts, best = [], None
        for label, guess in guesses:
            try:
                sol, att, nums = chain.attempt(problem, data, guess, label)
            except Exception as exc:  # a point's failure never stops the sweep
                att = {"start": label, "status": "exception", "success": False,
                       "reason": f"{type(exc).__name__}: {exc}".splitlines()[0]}
                sol, nums = None, None
            attempts.append(att)
            if att["success"]:
                best = (sol, att, nums)
                break
        return problem, attempts, best

    def record_of(attempts, best, problem, kind):
        rec = {"attempts": attempts, "total_iterations": sum(a.get("iterations") or 0
                                                            for a in attempts),
               "total_solve_time_s": sum(a.get("solve_time_s") or 0.0 for a in attempts)}
        if best is None:
            a = attempts[-1]
            rec.update(success=False, status=a["status"], start=a["start"],
                       iterations=a.get("iterations"), solve_time_s=a.get("solve_time_s"),
                       reason="; ".join(f"{x['start']}: {x.get('reason', x['status'])}"
                                        for x in attempts))
            return rec, None, None
        sol, att, nums = best
        numbers, csv = chains[kind].finish(problem, sol, nums)
        rec.update(success=True, status=att["status"], start=att["start"],
                   iterations=att["iterations"], solve_time_s=att["solve_time_s"],
                   guess_used=att.get("guess_used"), **numbers)
        rec.update({k: att[k] for k in STEP_FIELDS if k in att})
        return rec, csv, sol

    def guess_of(src, kind):
        if src is None:
            return None
        how, val = src
        if how == "solution":
            return val
        return chains[kind].guess_from_csv(points_dir(out) / f"{val}.csv")

    for entry in entries:
        key = entry["key"]
        if key in skip:
            done = read_point(out, key, entry["hash"])
            last = ("saved", key) if done and done.get("success") else last
            continue
        kind = kind_of(entry)
        if kind == "generic":
            problem, _ = problem_of(entry)
            try:
                att, numbers, csv = _generic_point(problem)
            except Exception as exc:
                att = {"start": "cold", "status": "exception", "success": False,
                       "reason": f"{type(exc).__name__}: {exc}".splitlines()[0]}
                numbers, csv = {}, None
            rec = {"attempts": [att], "success": att["success"], "status": att["status"],
                   "start": "cold", "iterations": att.get("iterations"),
                   "solve_time_s": att.get("solve_time_s"), **numbers}
            if not att["success"]:
                rec["reason"] = att.get("reason")
            emit(entry, rec, csv if att["success"] else None)
            continue
        guesses = []
        if last is not None and task.get("continuation", True):
            g = guess_of(last, kind)
            if g is not None:
                guesses.append(("warm" if last[0] == "solution" else "warm (saved neighbour)", g))
        guesses.append(("cold", None))
        problem, attempts, best = solve_chained(entry, guesses)
        rec, csv, sol = record_of(attempts, best, problem, kind)
        if sol is None:
            if not task.get("continuation", True):
                emit(entry, rec, None)
                continue
            if pending is not None:          # its other neighbour never converged either
                emit(*pending)
            pending = (entry, rec, None)
            continue
        last = ("solution", sol)
        emit(entry, rec, csv)
        if pending is not None:              # retry the failed point from this neighbour
            p_entry, p_rec, _ = pending
            pending = None
            p_problem, more, p_best = solve_chained(
                p_entry, [("warm (other neighbour)", sol)])
            rec2, csv2, sol2 = record_of(p_rec["attempts"] + more, p_best, p_problem, kind)
            emit(p_entry, rec2, csv2)
    if pending is not None:
        emit(*pending)
    jit.finish_background()   # a pool worker's compilers end with its chain
    return records
