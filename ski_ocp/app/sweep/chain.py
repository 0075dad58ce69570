"""Solving one chain of neighbouring sweep points in order (the worker side): each point
warm-started from its converged neighbour, a failed one retried cold and then from its other
neighbour; every finished point written at once."""

from __future__ import annotations

import os
import time
from pathlib import Path

from ski_ocp.app.run import run
from ski_ocp.app.sports import SPORTS, register
from ski_ocp.app.sweep.plan import _chain_of
from ski_ocp.app.sweep.points import points_dir, read_point, write_point
from ski_ocp.ocp import jit
from ski_ocp.problems import problem_class
from ski_ocp.results.tables import csv_text, with_phases

# how a continued point was found (jumper/sweep.py and ocp/continuation.py): copied from the
# successful attempt into the point's record
STEP_FIELDS = ("method", "predictor", "prediction_distance", "intermediate_steps",
               "took_intermediate_steps", "halvings", "active_set_changed", "predictor_time_s",
               "corrector", "newton_iterations")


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
    csv, out["phases"] = with_phases(csv_text(res.columns), res.summary.get("phases"))
    return att, out, csv


def _kind_of(entry) -> str:
    """The chain a point belongs to (a sweep chain's ``kind`` in ``app/sports.py``), or
    'generic' (each point solved cold)."""
    d = entry["data"]
    chain = _chain_of(d["model"], d.get("task"))
    return chain.kind if chain is not None else "generic"


def _problem_of(entry):
    """The point's validated problem and its data."""
    d = entry["data"]
    return problem_class(d["model"]).model_validate(d), d


def _exception_attempt(label: str, exc: Exception) -> dict:
    return {"start": label, "status": "exception", "success": False,
            "reason": f"{type(exc).__name__}: {exc}".splitlines()[0]}


class ChainRun:
    """One chain of neighbouring points solved in order (the worker side).

    ``task``: the out folder, the points (key, values, problem data, hash), the keys to skip
    (already finished), ``continuation`` (default True) and the jumper's ``predictor`` and
    ``corrector``. A point starts from the last converged point (``last``); a point that
    fails from there and cold waits (``pending``) for its other neighbour and is retried from
    it once, or is given up when that one fails too. Every finished point is written at once
    (``emit``).
    """

    def __init__(self, task: dict, on_point=None):
        self.out = Path(task["out"])
        self.entries = task["points"]
        self.skip = set(task.get("skip", ()))
        self.continuation = task.get("continuation", True)
        self.options = {"predictor": task.get("predictor", "auto"),
                        "corrector": task.get("corrector", "newton")}
        self.chains = {}     # kind -> chain object, built on first use (app/sports.py)
        self.on_point = on_point
        self.records: list[dict] = []
        self.last = None     # ('solution', Solution) | ('saved', key) of the last converged point
        self.pending = None  # a failed point waiting for its other neighbour: (entry, record)
        self.branch_check = task.get("branch_check", True)
        self.solved = []     # (entry, record, solution) of the chained points solved here

    def run(self) -> list[dict]:
        """Solve every point not skipped; returns the records (with the trajectory text, for
        a parent that does not share the folder)."""
        for entry in self.entries:
            if entry["key"] in self.skip:
                done = read_point(self.out, entry["key"], entry["hash"])
                if done and done.get("success"):
                    self.last = ("saved", entry["key"])
            elif _kind_of(entry) == "generic":
                self._generic(entry)
            else:
                self._chained(entry)
        if self.pending is not None:
            self.emit(*self.pending)
        if self.branch_check and self.continuation:
            self._check_branch()
        jit.finish_background()   # a pool worker's compilers end with its chain
        return self.records

    def emit(self, entry, rec, csv):
        """Write a finished point (its trajectory, then its record) and keep its record (a
        point written again, after a restart, replaces its first record)."""
        rec.update(key=entry["key"], values=dict(entry["values"]),
                   problem_hash=entry["hash"], worker_pid=os.getpid())
        if csv is None:      # no trajectory (a failed point): no phases either
            rec["phases"] = []
        write_point(self.out, rec, csv)
        kept = {"record": rec, "csv": csv}
        for i, old in enumerate(self.records):
            if old["record"]["key"] == entry["key"]:
                self.records[i] = kept
                break
        else:
            self.records.append(kept)
        if self.on_point is not None:
            self.on_point(rec)

    # ---- the best branch ----------------------------------------------------------------
    def _check_branch(self):
        """Compare each end of the chain that was continued (not solved cold) with a cold
        solve there; where the cold one is better (a lower objective beyond the solvers'
        tolerance) the chain followed a worse branch: restart it from the cold solution,
        towards the chain's other end, for as long as that improves the points (their records
        say ``restarted``; the end's record gives the comparison, ``branch_check``)."""
        done = [x for x in self.solved if x[2] is not None]
        if len(done) < 2:
            return
        for end, step in ((len(done) - 1, -1), (0, 1)):
            entry, rec, _ = done[end]
            if rec.get("start") == "cold":
                continue
            kind = _kind_of(entry)
            problem, attempts, best = self._solve(entry, [("cold (branch check)", None)])
            check = {"continued_objective": rec.get("objective"), "cold_objective": None,
                     "cold_status": attempts[-1].get("status"), "restarted": False}
            if best is not None:
                cold_rec, cold_csv, cold_sol = self._record_of(attempts, best, problem, kind)
                check["cold_objective"] = cold_rec.get("objective")
                if _better(cold_rec.get("objective"), rec.get("objective")):
                    check["restarted"] = True
                    cold_rec.update(restarted="cold solve at the chain's end, better than the "
                                    "continued point", branch_check=check)
                    self.emit(entry, cold_rec, cold_csv)
                    done[end] = (entry, cold_rec, cold_sol)
                    check["restarted_points"] = [entry["key"]] + self._restart(
                        done, end, step, cold_sol, kind)
                    return
            rec["branch_check"] = check
            self._rewrite(entry, rec)

    def _restart(self, done, end, step, sol, kind) -> list[str]:
        """Continue from ``sol`` (the cold solution at ``done[end]``) point by point in the
        direction ``step``; a point is replaced while the new branch is better there."""
        keys = []
        i = end + step
        while 0 <= i < len(done):
            entry, rec, _ = done[i]
            problem, attempts, best = self._solve(entry, [("warm (restarted branch)", sol)])
            if best is None:
                break
            new, csv, new_sol = self._record_of(attempts, best, problem, kind)
            if not _better(new.get("objective"), rec.get("objective")):
                break
            new["restarted"] = "continued from the better branch of the chain's end"
            self.emit(entry, new, csv)
            done[i] = (entry, new, new_sol)
            keys.append(entry["key"])
            sol, i = new_sol, i + step
        return keys

    def _rewrite(self, entry, rec):
        """Write a point's record again (its trajectory unchanged)."""
        write_point(self.out, rec, None)
        for i, old in enumerate(self.records):
            if old["record"]["key"] == entry["key"]:
                self.records[i] = {"record": rec, "csv": old["csv"]}

    def _chain(self, entry):
        """The chain object of the point's kind, built on first use."""
        d = entry["data"]
        chain = _chain_of(d["model"], d.get("task"))
        if chain.kind not in self.chains:
            self.chains[chain.kind] = chain.build(**self.options)
        return self.chains[chain.kind]

    def _generic(self, entry):
        """Any other problem: one cold run through the run dispatch."""
        problem, _ = _problem_of(entry)
        try:
            att, numbers, csv = _generic_point(problem)
        except Exception as exc:
            att, numbers, csv = _exception_attempt("cold", exc), {}, None
        rec = {"attempts": [att], "success": att["success"], "status": att["status"],
               "start": "cold", "iterations": att.get("iterations"),
               "solve_time_s": att.get("solve_time_s"), **numbers}
        if not att["success"]:
            rec["reason"] = att.get("reason")
        self.emit(entry, rec, csv if att["success"] else None)

    def _chained(self, entry):
        """A point of a continued chain: warm from the last converged point, then cold; a
        converged point releases the pending one for its retry."""
        kind = _kind_of(entry)
        self._chain(entry)   # built before a saved neighbour's trajectory is read through it
        guesses = []
        if self.last is not None and self.continuation:
            g = self._guess_of(self.last, kind)
            if g is not None:
                guesses.append(("warm" if self.last[0] == "solution"
                                else "warm (saved neighbour)", g))
        guesses.append(("cold", None))
        problem, attempts, best = self._solve(entry, guesses)
        rec, csv, sol = self._record_of(attempts, best, problem, kind)
        if sol is None:
            if not self.continuation:
                self.emit(entry, rec, None)
                return
            if self.pending is not None:     # its other neighbour never converged either
                self.emit(*self.pending)
            self.pending = (entry, rec, None)
            return
        self.last = ("solution", sol)
        self.emit(entry, rec, csv)
        self.solved.append((entry, rec, sol))
        if self.pending is not None:         # retry the failed point from this neighbour
            p_entry, p_rec, _ = self.pending
            self.pending = None
            p_problem, more, p_best = self._solve(p_entry, [("warm (other neighbour)", sol)])
            rec2, csv2, sol2 = self._record_of(p_rec["attempts"] + more, p_best, p_problem,
                                               kind)
            self.emit(p_entry, rec2, csv2)
            # (kept in the chain's order: the retried point lies before this one)
            self.solved.insert(len(self.solved) - 1, (p_entry, rec2, sol2))

    def _solve(self, entry, guesses):
        """Try the guesses in order until one converges: (problem, attempts, best)."""
        problem, data = _problem_of(entry)
        chain = self._chain(entry)
        attempts, best = [], None
        for label, guess in guesses:
            try:
                sol, att, nums = chain.attempt(problem, data, guess, label)
            except Exception as exc:  # a point's failure never stops the sweep
                att, sol, nums = _exception_attempt(label, exc), None, None
            attempts.append(att)
            if att["success"]:
                best = (sol, att, nums)
                break
        return problem, attempts, best

    def _record_of(self, attempts, best, problem, kind):
        """The point's record from its attempts: (record, trajectory CSV, solution)."""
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
        numbers, csv = self.chains[kind].finish(problem, sol, nums)
        csv, numbers["phases"] = with_phases(csv, getattr(sol, "phases", None))
        rec.update(success=True, status=att["status"], start=att["start"],
                   iterations=att["iterations"], solve_time_s=att["solve_time_s"],
                   guess_used=att.get("guess_used"), **numbers)
        rec.update({k: att[k] for k in STEP_FIELDS + ("solve_cpu_s",) if k in att})
        return rec, csv, sol

    def _guess_of(self, src, kind):
        """The warm start from the last converged point: its solution, or the saved
        trajectory of a point finished before a resume."""
        how, val = src
        if how == "solution":
            return val
        return self.chains[kind].guess_from_csv(points_dir(self.out) / f"{val}.csv")


# a cold solve replaces a continued point only if it is better beyond the solvers' tolerance
# (as another start replaces the first in the jumper's multi-start)
BRANCH_TOLERANCE = 1e-7


def _better(objective, than) -> bool:
    """Whether ``objective`` is lower than ``than`` beyond BRANCH_TOLERANCE (relative)."""
    if not isinstance(objective, (int, float)):
        return False
    if not isinstance(than, (int, float)):
        return True
    return objective < than - BRANCH_TOLERANCE * max(1.0, abs(than))


def run_chain(task: dict, on_point=None) -> list[dict]:
    """Solve one chain of neighbouring points in order (worker side; a module-level function
    so that process pools and Dask can pickle it). ``task``: the out folder, the points (key,
    values, problem data, hash) and the keys to skip (already finished). Each finished point
    is written at once; returns the records (with the trajectory text, for a parent that does
    not share the folder). See :class:`ChainRun`."""
    for entry in task.get("sports", ()):
        if entry.model not in SPORTS:   # a sport registered from outside, in the parent
            register(entry)
    return ChainRun(task, on_point).run()
