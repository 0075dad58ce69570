"""Batch sweeps of a problem over one or more fields (``ski-ocp sweep``).

A sweep varies fields of a problem (``--vary takeoff.vx=22:26:0.5``, or the problem file's
``sweep: vary:`` block): a range ``start:stop:step`` (inclusive, float-safe) or a comma list;
several varied fields make a grid. Every point is the problem with those values set, validated
before anything is solved (a bad point is bad input: exit 2, nothing solved).

Continuation. The points are put in a line in which each point neighbours the previous one
(the grid is walked as a snake), the line is cut into as many contiguous *chains* as there are
workers, and each chain is solved in order on one worker, every point warm-started from its
converged neighbour (primal values and multipliers: the jumper's take-off enters the NLP as
constants, so one NLP serves the whole chain). A point that fails is retried cold (the rigid
flight guess), then from its other neighbour once that one has converged; only then it is
marked failed, with its reason. A failure never stops the sweep.

Skier push problems (``task: max-distance`` / ``min-effort``) continue the same way: the
initial glide speed, mu, the drag area, the work budget and the glide time are constants of
the push NLP (``skier_ocp.constants_for``), so a chain varying only those re-solves one built
NLP from its neighbour's optimum; varying anything else (the ski yaw, the mesh) rebuilds the
NLP for the point and still starts from the neighbour's trajectory. A cold start is
``skier_ocp.solve_push`` from the point's own no-push stroke (via the coarse mesh, as
``ski-ocp solve`` does, without the Baumgarte comparison solve). The records and
``summary.csv`` carry the stroke's numbers (``SKIER_POINT_FIELDS``). Other problems (the
skier replay, jumper simulations) run each point cold through ``ski_ocp.app.run.run``.

Execution. ``workers=1``: in this process. ``workers=N``: a process pool (``spawn`` context:
Ipopt is not thread-safe, and forked CasADi state is not to be trusted). ``scheduler=ADDRESS``:
the same chains on a Dask distributed cluster (dask is optional, imported only then; the
workers must be able to import ``ski_ocp`` and, to resume, share the output folder).

Resumability. Every finished point is written as it completes, atomically: first its
trajectory ``points/<key>.csv``, then ``points/<key>.json`` (the JSON is the mark of a finished
point; a point without it is recomputed, never half-read). The JSON carries a hash of the
point's fully resolved problem, so ``--resume`` skips only points solved for the same problem.
``summary.csv`` is rebuilt from the point files, one row per point of the sweep.

Sensitivity (jumper ``task: optimal``): d(distance)/d(vx) and d(distance)/d(vy) at the nominal
take-off (the problem's own), by finite differences over the sweep and by central differences
of re-solves, and from the NLP's parametric sensitivity — see :func:`parametric_sensitivity`.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import csv
import ctypes
import hashlib
import json
import math
import multiprocessing as mp
import os
import platform
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ski_ocp import problems
from ski_ocp.app.run import run
from ski_ocp.app.sweep_plots import plot_sweep
from ski_ocp.app.sweep_points import points_dir, read_point, write_point
from ski_ocp.errors import InputError, Interrupted
from ski_ocp.jumper.jump import JumpChain
from ski_ocp.jumper.sweep import JumperChain, sweep_sensitivity
from ski_ocp.jumper.wind_study import readme_lines as wind_readme_lines
from ski_ocp.jumper.wind_study import varies_wind, wind_study
from ski_ocp.ocp import jit
from ski_ocp.problems.schema import JumperProblem, SkierProblem
from ski_ocp.results.store import WRITTEN_BY, check_target
from ski_ocp.results.tables import csv_text, dumps, jsonable, rows_text, write_atomic
from ski_ocp.skier.sweep import SKIER_POINT_FIELDS, SKIER_PUSH_TASKS, SkierChain

POINT_FIELDS = ("key", "status", "success", "distance_m", "flight_time_s", "iterations",
                "solve_time_s", "start", "attempts", "max_interval_defect", "reason",
                "method", "took_intermediate_steps", "prediction_distance")
# how a continued point was found (jumper/sweep.py and ocp/continuation.py): copied from the
# successful attempt into the point's record
STEP_FIELDS = ("method", "predictor", "prediction_distance", "intermediate_steps",
               "took_intermediate_steps", "halvings", "active_set_changed", "predictor_time_s",
               "corrector")


def point_fields(kind: str) -> tuple[str, ...]:
    """The summary columns (after key and the varied fields) of a sweep of this kind."""
    return POINT_FIELDS + (SKIER_POINT_FIELDS if kind == "skier-push" else ())


# --------------------------------------------------------------------------- definition
@dataclass(frozen=True)
class Axis:
    """One varied field: its dotted path in the problem and its values, in order."""
    path: str
    values: tuple[float, ...]


def format_value(v: float) -> str:
    """Canonical text of a varied value (12 significant digits: 22.5, 22, -0.25)."""
    v = float(v)
    if v == 0.0:
        v = 0.0  # no '-0'
    return format(v, ".12g")


def parse_values(spec, path: str, unique: bool = True) -> tuple[float, ...]:
    """``'start:stop:step'`` (inclusive of stop when the steps land on it within 1e-9 of a
    step), ``'v1,v2,...'``, a single number, or a list of numbers (repeats allowed only when
    not ``unique``: fields varied together)."""
    def bad(msg):
        return InputError(msg, field=f"--vary {path}")
    if isinstance(spec, (list, tuple)):
        items = list(spec)
    elif isinstance(spec, (int, float)) and not isinstance(spec, bool):
        items = [spec]
    elif isinstance(spec, str):
        text = spec.strip()
        if not text:
            raise bad("no values given")
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise bad(f"a range is start:stop:step, got '{text}'")
            try:
                start, stop, step = (float(x) for x in parts)
            except ValueError:
                raise bad(f"range bounds must be numbers, got '{text}'") from None
            if not all(map(math.isfinite, (start, stop, step))):
                raise bad(f"range bounds must be finite, got '{text}'")
            if step == 0 or (stop - start) * step < 0:
                raise bad(f"step {step:g} does not lead from {start:g} to {stop:g}")
            span = (stop - start) / step   # inf for 0:1e308:1e-300
            if not span <= 100000:
                raise bad(f"range '{text}' has more than 100000 points")
            n = int(math.floor(span + 1e-9))
            if n > 100000:
                raise bad(f"range '{text}' has more than 100000 points")
            # k*step from start (not repeated addition): no drift; rounding to 12 digits makes
            # 22 + 3*0.1 the same point as the literal 22.3
            return tuple(float(f"{start + k * step:.12g}") for k in range(n + 1))
        items = [x for x in text.split(",")]
    else:
        raise bad(f"cannot read values {spec!r}")
    out = []
    for x in items:
        try:
            if isinstance(x, bool):
                raise ValueError
            v = float(x.strip() if isinstance(x, str) else x)
        except (TypeError, ValueError):
            raise bad(f"not a number: '{x}'") from None
        if not math.isfinite(v):
            raise bad(f"not a finite number: '{x}'")
        out.append(float(f"{v:.12g}"))
    if not out:
        raise bad("no values given")
    if unique and len(set(out)) != len(out):
        raise bad("repeated values")
    return tuple(out)


def parse_vary(text: str) -> Axis:
    """``PATH=START:STOP:STEP`` or ``PATH=V1,V2,...`` (one ``--vary`` flag)."""
    if "=" not in text:
        raise InputError(f"expects PATH=START:STOP:STEP or PATH=V1,V2,..., got '{text}'",
                         field="--vary")
    path, spec = text.split("=", 1)
    path = path.strip()
    if not path or any(not p or not p.replace("_", "").isalnum() for p in path.split(".")):
        raise InputError(f"bad field path '{path}'", field="--vary")
    return Axis(path, parse_values(spec, path))


@dataclass(frozen=True)
class Point:
    """One point of a sweep: the varied values, by path, in axis order."""
    values: tuple[tuple[str, float], ...]

    @property
    def key(self) -> str:
        return ",".join(f"{p}={format_value(v)}" for p, v in self.values)

    def value(self, path):
        return dict(self.values)[path]


def continuation_order(axes: list[Axis]) -> list[Point]:
    """All grid points in a line where consecutive points are grid neighbours (a snake: the
    inner axis runs forward, then backward, ...), so each can start from the previous one."""
    lines = [[]]
    for depth, axis in enumerate(axes):
        new = []
        for i, prefix in enumerate(lines):
            vals = axis.values if i % 2 == 0 else axis.values[::-1]
            new.extend(prefix + [(axis.path, v)] for v in vals)
        lines = new
    return [Point(tuple(x)) for x in lines]


def together_points(axes: list[Axis], file=None) -> list[Point]:
    """Fields varied together (``sweep: together: true``): point k takes value k of every
    axis, in the order given (list them so that neighbours are close: continuation)."""
    n = {len(a.values) for a in axes}
    if len(n) != 1:
        raise InputError("fields varied together need the same number of values, got "
                         + ", ".join(f"{a.path}: {len(a.values)}" for a in axes),
                         file=file, field="sweep.vary")
    return [Point(tuple((a.path, a.values[k]) for a in axes)) for k in range(n.pop())]


def split_chains(points: list, n: int) -> list[list]:
    """Cut the ordered line into ``n`` contiguous chains of near-equal length."""
    n = max(1, min(n, len(points)))
    base, extra = divmod(len(points), n)
    chains, start = [], 0
    for i in range(n):
        size = base + (1 if i < extra else 0)
        chains.append(points[start:start + size])
        start += size
    return chains


@dataclass
class SweepPlan:
    """A validated sweep: the nominal problem, the axes, every point's problem (as JSON data)."""
    name: str
    source: str
    problem: object                 # the nominal (unvaried) validated problem
    axes: list[Axis]
    points: list[Point]             # in continuation order
    point_data: dict                # key -> resolved problem (model_dump(mode='json'))
    point_hash: dict                # key -> hash of the resolved problem
    out: Path
    overrides: list = field(default_factory=list)

    @property
    def kind(self) -> str:
        p = self.problem
        if p.model == "jumper" and p.task == "optimal":
            return "jumper-optimal"
        if p.model == "jumper" and p.task == "jump":
            return "jumper-jump"
        if p.model == "skier" and p.task in SKIER_PUSH_TASKS:
            return "skier-push"
        return "generic"


def _problem_hash(data: dict) -> str:
    data = {k: v for k, v in data.items() if k not in ("name", "description", "sweep")}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def plan_sweep(problem_ref, vary: list[str] | None = None, overrides: list[str] | None = None,
               out=None) -> SweepPlan:
    """Read the problem, the axes (``vary`` flags, else the file's ``sweep:`` block) and
    validate every point. Raises InputError for anything wrong."""
    data, lines, path = problems.load_raw(problem_ref)
    try:
        problems.apply_overrides(data, overrides)
    except InputError as err:
        raise InputError(err.message, file=path, field=err.field) from None
    nominal = problems.validate(copy.deepcopy(data), file=path, lines=lines)
    problems.check_files(nominal, path, lines)
    if vary:
        axes = [parse_vary(v) for v in vary]
    elif nominal.sweep is not None:
        together = nominal.sweep.together
        axes = [Axis(p, parse_values(spec, p, unique=not together))
                for p, spec in nominal.sweep.vary.items()]
    else:
        raise InputError("nothing to vary: give --vary PATH=START:STOP:STEP or a 'sweep:' block",
                         file=path, field="sweep")
    if not axes:
        raise InputError("the sweep varies no field", file=path, field="sweep.vary")
    seen = set()
    for a in axes:
        if a.path in seen:
            raise InputError("varied twice", field=f"--vary {a.path}")
        seen.add(a.path)
    if not vary and nominal.sweep is not None and nominal.sweep.together:
        points = together_points(axes, path)
    else:
        points = continuation_order(axes)
    if len(points) > 20000:
        raise InputError(f"{len(points)} points: more than 20000", field="--vary")
    point_data, point_hash = {}, {}
    for pt in points:
        d = copy.deepcopy(data)
        try:
            problems.apply_overrides(d, [f"{p}={v!r}" for p, v in pt.values])
        except InputError as err:
            raise InputError(err.message, file=path, field=f"--vary {err.field}") from None
        try:
            pb = problems.validate(d, file=path, lines=lines)
        except InputError as err:
            raise InputError(f"at {pt.key}: {err.message}", file=path, field=err.field,
                             line=err.line) from None
        if pt.key in point_data:
            raise InputError(f"two points share the key {pt.key}", field="--vary")
        dumped = pb.model_dump(mode="json")
        point_data[pt.key] = dumped
        point_hash[pt.key] = _problem_hash(dumped)
    name = nominal.name
    out = Path(out) if out else Path("runs") / "sweeps" / name
    return SweepPlan(name, str(path), nominal, axes, points, point_data, point_hash, out,
                     list(overrides or []))


# --------------------------------------------------------------------------- point files


# --------------------------------------------------------------------------- solving a chain
def _die_with_parent():
    """Pool workers must not outlive a killed sweep (they would keep writing points):
    ask Linux to send them SIGKILL when their parent dies."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is handled by the parent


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
    chains = {"jumper-optimal": JumperChain(task.get("predictor", "auto")),
              "jumper-jump": JumpChain(), "skier-push": SkierChain()}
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
        if d["model"] == "jumper" and d.get("task") == "optimal":
            return "jumper-optimal"
        if d["model"] == "jumper" and d.get("task") == "jump":
            return "jumper-jump"
        if d["model"] == "skier" and d.get("task") in SKIER_PUSH_TASKS:
            return "skier-push"
        return "generic"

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


# --------------------------------------------------------------------------- executors
class _SerialExecutor:
    """workers=1: in this process, chain after chain."""
    name = "serial"

    def __init__(self, on_point):
        self.on_point = on_point

    def run(self, tasks, poll):
        return [run_chain(t, self.on_point) for t in tasks]

    def close(self):
        pass


class _PoolExecutor:
    """A process pool with the 'spawn' start method (no forked Ipopt/CasADi state)."""
    name = "process pool (spawn)"

    def __init__(self, workers):
        self._cf = cf
        self.pool = cf.ProcessPoolExecutor(max_workers=workers,
                                           mp_context=mp.get_context("spawn"),
                                           initializer=_die_with_parent)

    def run(self, tasks, poll):
        futs = [self.pool.submit(run_chain, t) for t in tasks]
        while True:
            done, _ = self._cf.wait(futs, timeout=0.5)
            poll()
            if len(done) == len(futs):
                return [f.result() for f in futs]

    def close(self, kill=False):
        if kill:
            for p in list(getattr(self.pool, "_processes", {}).values()):
                if p.is_alive():
                    p.terminate()
        self.pool.shutdown(wait=not kill, cancel_futures=True)


class _DaskExecutor:
    """The chains as tasks on a Dask distributed cluster."""

    def __init__(self, address, timeout=20.0):
        try:
            from dask.distributed import Client
        except ImportError:
            raise InputError("--scheduler needs dask.distributed (pip install 'dask[distributed]')",
                             field="--scheduler") from None
        try:
            self.client = Client(address, timeout=f"{timeout}s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot connect to the Dask scheduler at {address}: {exc}",
                             field="--scheduler") from None
        self.name = f"dask ({address})"

    def threads(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def run(self, tasks, poll):
        futs = [self.client.submit(run_chain, t, pure=False) for t in tasks]
        try:
            while not all(f.done() for f in futs):
                time.sleep(0.5)
                poll()
            return [f.result() for f in futs]
        finally:
            self.futs = futs

    def close(self, kill=False):
        for f in getattr(self, "futs", []):
            if kill:
                f.cancel()
        self.client.close()


# --------------------------------------------------------------------------- progress
class _Progress:
    """Points done, failed, ETA on stderr (rich); silent when not wanted."""

    def __init__(self, total, already, enabled):
        self.enabled = enabled
        self.done, self.failed = already, 0
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        self.bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("failed {task.fields[failed]}"), TimeElapsedColumn(),
                            TextColumn("ETA"), TimeRemainingColumn(),
                            console=Console(file=sys.stderr), transient=True)
        self.bar.start()
        self.task = self.bar.add_task("sweep", total=total, completed=already, failed=0)

    def update(self, done, failed):
        self.done, self.failed = done, failed
        if self.enabled:
            self.bar.update(self.task, completed=done, failed=failed)

    def close(self):
        if self.enabled:
            self.bar.stop()


# --------------------------------------------------------------------------- running
@dataclass
class SweepResult:
    plan: SweepPlan
    rows: list[dict]
    wall_time_s: float
    executor: str
    chains: int
    skipped: int
    sensitivity: dict | None = None
    figures: list = field(default_factory=list)
    wind_study: dict | None = None

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if not r.get("success")]

    @property
    def missing(self) -> list[str]:
        return [r["key"] for r in self.rows if r.get("status") == "missing"]


def _tasks(plan: SweepPlan, chains: list[list[Point]], skip: set) -> list[dict]:
    return [{"out": str(plan.out), "skip": sorted(skip & {p.key for p in ch}),
             "points": [{"key": p.key, "values": list(p.values), "data": plan.point_data[p.key],
                         "hash": plan.point_hash[p.key]} for p in ch]}
            for ch in chains]


def run_sweep(plan: SweepPlan, workers: int = 1, scheduler: str | None = None,
              resume: bool = False, figures: bool = True, sensitivity: bool = True,
              show_progress: bool = False, continuation: bool = True,
              connect_timeout: float = 20.0, formats=None,
              predictor: str = "auto") -> SweepResult:
    """Solve every point of the plan (skipping finished ones with ``resume``), then write
    summary.csv, figures, sensitivity.json and README.md into ``plan.out``.
    ``continuation=False`` solves every point cold (for benchmarks); ``predictor``: how a
    jumper point is predicted from its neighbour: 'auto' (the default: the secant on a line of
    points, else the KKT tangent), 'tangent', 'secant', 'zeroth-order', or 'none' (Ipopt from
    the neighbour's primal point); see ``ocp/continuation.py``."""
    if workers < 1:
        raise InputError("must be at least 1", field="--workers")
    out = plan.out = check_target(plan.out, owned=is_sweep_folder)
    pdir = points_dir(out)
    try:
        pdir.mkdir(parents=True, exist_ok=True)
        write_atomic(out / SWEEP_MARK, dumps({"written_by": WRITTEN_BY, "sweep": plan.name})
                     + "\n")
    except OSError as exc:
        raise InputError(f"cannot write the sweep folder: {exc.strerror or exc}",
                         file=out, field="--out") from None
    _clean_point_staging(pdir)
    keys = {p.key for p in plan.points}
    if resume:
        skip = {k for k in keys if read_point(out, k, plan.point_hash[k]) is not None}
    else:
        skip = set()
        for k in keys:  # a fresh sweep: this sweep's old point files go
            for ext in (".json", ".csv"):
                (pdir / f"{k}{ext}").unlink(missing_ok=True)
    t0 = time.perf_counter()
    executor = None
    if scheduler:
        executor = _DaskExecutor(scheduler, connect_timeout)
        n_chains = workers if workers > 1 else executor.threads()
    elif workers > 1:
        n_chains = workers
    else:
        n_chains = 1
    todo = [p for p in plan.points if p.key not in skip]
    chains = split_chains(plan.points, n_chains)
    chains = [ch for ch in chains if any(p.key not in skip for p in ch)]
    progress = _Progress(len(plan.points), len(skip), show_progress and bool(todo))
    seen_fail = {"n": 0, "done": len(skip)}

    def on_point(rec):
        seen_fail["done"] += 1
        seen_fail["n"] += 0 if rec.get("success") else 1
        progress.update(seen_fail["done"], seen_fail["n"])

    finished, failed_keys = set(skip), set()

    def poll():  # pool/Dask workers write the point files; count them (each read once)
        for k in keys - finished:
            rec = read_point(out, k, plan.point_hash[k])
            if rec is not None:
                finished.add(k)
                if not rec.get("success"):
                    failed_keys.add(k)
        progress.update(len(finished), len(failed_keys))

    if executor is None:
        executor = _SerialExecutor(on_point) if workers == 1 else _PoolExecutor(workers)
    results, killed = [], True
    try:
        if chains:
            tasks = _tasks(plan, chains, skip)
            for t in tasks:
                t["continuation"] = continuation
                t["predictor"] = predictor
            results = executor.run(tasks, poll)
        killed = False
    finally:
        progress.close()
        if isinstance(executor, _SerialExecutor):
            executor.close()
        else:
            executor.close(kill=killed)
    # a worker that did not share the folder: write what it returned
    for chain_records in results:
        for item in chain_records:
            rec = item["record"]
            if read_point(out, rec["key"], rec["problem_hash"]) is None:
                write_point(out, rec, item["csv"])
    wall = time.perf_counter() - t0
    rows = collect(plan)
    result = SweepResult(plan, rows, wall, getattr(executor, "name", "serial"), len(chains),
                         len(skip))
    write_summary(plan, rows)
    if sensitivity and plan.kind == "jumper-optimal":
        result.sensitivity = sweep_sensitivity(plan, rows)
        write_atomic(out / "sensitivity.json", dumps(result.sensitivity) + "\n")
    if figures:
        result.figures = plot_sweep(plan, rows, result.sensitivity, formats=formats)
    if plan.kind == "jumper-optimal" and varies_wind(a.path for a in plan.axes):
        result.wind_study = wind_study(
            [{"key": p.key, "data": plan.point_data[p.key],
              "record": read_point(out, p.key, plan.point_hash[p.key]),
              "trajectory": points_dir(out) / f"{p.key}.csv"} for p in plan.points],
            out, figures=figures)
    write_readme(result)
    return result


SWEEP_MARK = "sweep.json"


def is_sweep_folder(path: Path) -> bool:
    """True if ``path`` holds a sweep that ski_ocp wrote: its ``sweep.json`` mark, or (sweeps
    written before the mark) a ``points/`` folder beside a ``summary.csv``."""
    path = Path(path)
    try:
        mark = json.loads((path / SWEEP_MARK).read_text(encoding="utf-8"))
        if isinstance(mark, dict) and mark.get("written_by") == WRITTEN_BY:
            return True
    except (OSError, ValueError):
        pass
    return (path / "points").is_dir() and (path / "summary.csv").is_file()


def _clean_point_staging(pdir: Path) -> None:
    """Temporary point files (``.KEY.json.XXXX``) of a killed sweep are never read; drop them."""
    for p in pdir.glob(".*"):
        if p.is_file() and (".json." in p.name or ".csv." in p.name):
            p.unlink(missing_ok=True)


def collect(plan: SweepPlan) -> list[dict]:
    """One row per point of the sweep, rebuilt from the point files (grid order)."""
    rows = []
    order = sorted(plan.points, key=lambda p: tuple(v for _, v in p.values))
    for p in order:
        rec = read_point(plan.out, p.key, plan.point_hash[p.key])
        row = {"key": p.key, **{path: v for path, v in p.values}}
        if rec is None:
            row.update(status="missing", success=False, reason="not computed")
        else:
            row.update({k: rec.get(k) for k in point_fields(plan.kind) if k != "key"})
            row["attempts"] = len(rec.get("attempts") or [])
        rows.append(row)
    return rows


def write_summary(plan: SweepPlan, rows: list[dict]) -> Path:
    cols = ["key"] + [a.path for a in plan.axes] + [c for c in point_fields(plan.kind)
                                                      if c != "key"]
    path = plan.out / "summary.csv"
    write_atomic(path, rows_text(rows, cols))
    return path


def read_summary(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# --------------------------------------------------------------------------- sensitivity


# --------------------------------------------------------------------------- reporting
def _fmt(v, spec=".3f"):
    return "—" if v is None else format(v, spec)


def sensitivity_lines(sens: dict | None) -> list[str]:
    if not sens or "d_distance_d_vx" not in sens:
        return [] if not sens else [f"sensitivity: {sens.get('note', 'not available')}"]
    n = sens["nominal"]
    lines = [f"sensitivity at the nominal take-off vx = {n['vx']:g} m/s, vy = {n['vy']:g} m/s "
             f"(distance {n['distance_m']:.3f} m):",
             "  d(distance)/d(v)  [m per m/s]   parametric (IFT)   envelope   FD re-solves   "
             "FD sweep"]
    for var in ("vx", "vy"):
        e = sens[f"d_distance_d_{var}"]
        sw = e.get("finite_difference_sweep", {}).get("value")
        lines.append(f"  {var:<31} {_fmt(e['parametric_ift']):>16} "
                     f"{_fmt(e['envelope']['distance_estimate']):>10} "
                     f"{_fmt(e['finite_difference_resolves']['value']):>14} {_fmt(sw):>10}")
    v = sens["vy_plus_1_1"]
    lines.append(f"  +1.1 m/s vertical take-off velocity: ours {_fmt(v['resolved_m'], '+.2f')} m "
                 f"(re-solved), {_fmt(v['linear_m'], '+.2f')} m (linear); seed ≈ "
                 f"+{v['seed_m']:g} m ({v['seed_source']})")
    return lines


def _push_readme_table(rows) -> list[str]:
    """The skier push sweep's table: the stroke's gain over the no-push stroke and the push."""
    lines = ["Distances are of the CoM in X: over the stroke, and with the glide term "
             "`v_X,cm(T) T_glide` (the objective); gains are over the no-push stroke at the same "
             "point. Iterations: every Ipopt iteration of the point (a cold start's coarse "
             "stage too); warm points start from their neighbour's optimum on the same NLP "
             "when only OCP constants vary.", "",
             "| point | status | start | distance + glide [m] | gain [m] | gain [%] | "
             "final speed [m/s] | peak F_leg [N] | at t [s] | push work [J] | work centroid "
             "[s] | iterations | solve [s] | max drift at nodes |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['key']} | {r.get('status')} | {r.get('start') or ''} | "
            f"{_fmt(r.get('distance_with_glide_m'), '.4f')} | "
            f"{_fmt(r.get('distance_with_glide_gain_m'), '.5f')} | "
            f"{_fmt(r.get('distance_with_glide_gain_percent'), '.3f')} | "
            f"{_fmt(r.get('final_speed_mps'), '.4f')} | {_fmt(r.get('peak_F_leg_N'), '.1f')} | "
            f"{_fmt(r.get('t_peak_F_leg_s'), '.3f')} | {_fmt(r.get('push_work_J'), '.2f')} | "
            f"{_fmt(r.get('push_work_centroid_s'), '.3f')} | "
            f"{r.get('iterations') if r.get('iterations') is not None else ''} | "
            f"{_fmt(r.get('solve_time_s'), '.2f')} | {_fmt(r.get('max_drift_at_nodes'), '.1e')} |")
    return lines


def write_readme(result: SweepResult) -> Path:
    plan, rows = result.plan, result.rows
    ok = [r for r in rows if r.get("success")]
    axes = ", ".join(f"{a.path} ∈ {{{', '.join(format_value(v) for v in a.values)}}}"
                     for a in plan.axes)
    try:
        source = os.path.relpath(plan.source)
    except ValueError:
        source = plan.source
    lines = [f"# Sweep `{plan.name}`", "",
             f"Problem `{source}`" + (f" with {' '.join(plan.overrides)}"
                                           if plan.overrides else ""), "",
             f"Varied: {axes} — {len(rows)} points, {len(ok)} solved, "
             f"{len(rows) - len(ok)} failed.", "",
             f"Run: {result.executor}, {result.chains} chain(s), {result.skipped} point(s) "
             f"resumed from files, wall time of this invocation {result.wall_time_s:.1f} s; "
             f"sum of the points' solve times "
             f"{sum(r.get('solve_time_s') or 0 for r in rows):.1f} s.",
             "",
             "Files: `summary.csv` (one row per point), `points/<key>.json` and "
             "`points/<key>.csv` (each point's record and trajectory), figures `*.png`"
             + (", `sensitivity.json`." if plan.kind == "jumper-optimal" else "."), ""]
    if plan.kind == "skier-push":
        lines += _push_readme_table(rows)
    else:
        lines += ["| point | status | start | distance [m] | flight time [s] | iterations | "
                  "solve [s] | max interval defect |", "|---|---|---|---|---|---|---|---|"]
    for r in rows if plan.kind != "skier-push" else ():
        lines.append(f"| {r['key']} | {r.get('status')} | {r.get('start') or ''} | "
                     f"{_fmt(r.get('distance_m'))} | {_fmt(r.get('flight_time_s'))} | "
                     f"{r.get('iterations') if r.get('iterations') is not None else ''} | "
                     f"{_fmt(r.get('solve_time_s'), '.2f')} | "
                     f"{_fmt(r.get('max_interval_defect'), '.1e')} |")
    failed = [r for r in rows if not r.get("success")]
    if failed:
        lines += ["", "Failed points:"] + [f"- {r['key']}: {r.get('reason')}" for r in failed]
    lines += wind_readme_lines(result.wind_study)
    if result.sensitivity:
        lines += ["", "## Sensitivity", "", "```"] + sensitivity_lines(result.sensitivity) \
            + ["```", "", result.sensitivity.get("method", "")]
    path = plan.out / "README.md"
    write_atomic(path, "\n".join(lines) + "\n")
    return path


# --------------------------------------------------------------------------- CLI
def run_sweep_cli(args) -> int:
    """``ski-ocp sweep``: 0 every point solved, 1 some failed, 2 bad input."""
    plan = plan_sweep(args.problem, vary=args.vary, overrides=args.set, out=args.out)
    quiet = getattr(args, "quiet", False) or getattr(args, "json", False)
    show = not quiet and sys.stderr.isatty()
    previous = signal.getsignal(signal.SIGTERM)

    def on_term(signum, frame):  # SIGTERM like Ctrl-C: stop workers, keep finished points
        raise Interrupted(signum)
    try:
        signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not the main thread
        previous = None
    try:
        result = run_sweep(plan, workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, figures=not args.no_figures,
                           show_progress=show, formats=getattr(args, "format", None),
                           predictor=getattr(args, "predictor", None) or "auto")
    except OSError as exc:   # a full disk, a folder made read-only meanwhile: finished points stay
        raise InputError(f"cannot write the sweep: {exc.strerror or exc}", file=plan.out,
                         field="--out") from None
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    failed = result.failed
    if getattr(args, "json", False):
        print(json.dumps(jsonable({
            "sweep": plan.name, "output": str(plan.out), "points": len(result.rows),
            "solved": len(result.rows) - len(failed), "failed": [r["key"] for r in failed],
            "resumed": result.skipped, "wall_time_s": result.wall_time_s,
            "summary": str(plan.out / "summary.csv"),
            "sensitivity": {k: result.sensitivity[k] for k in
                            ("nominal", "d_distance_d_vx", "d_distance_d_vy", "vy_plus_1_1")
                            if k in (result.sensitivity or {})}})))
    elif not quiet:
        print(f"sweep {plan.name}: {len(result.rows) - len(failed)}/{len(result.rows)} points "
              f"solved in {result.wall_time_s:.1f} s ({result.executor}, {result.chains} "
              f"chain(s), {result.skipped} resumed)")
        # columns as wide as their longest entry: keys of grids outgrow any fixed width
        wk, ws, wst = (max((len(str(f(r))) for r in result.rows), default=0) for f in (
            lambda r: r["key"], lambda r: r.get("status"), lambda r: r.get("start") or ""))
        for r in result.rows:
            print(f"  {r['key']:<{wk}}  {str(r.get('status')):<{ws}}  "
                  f"{r.get('start') or '':<{wst}}  "
                  f"distance {_fmt(r.get('distance_m'))} m  iterations {r.get('iterations')}")
        for line in sensitivity_lines(result.sensitivity):
            print(line)
        print(f"written to {plan.out}")
    for r in failed:
        print(f"ski-ocp: point {r['key']} failed: {r.get('reason')}", file=sys.stderr)
    return 1 if failed else 0


# --------------------------------------------------------------------------- benchmark
def bench_sweep(problem="hubbard1989-optimal", vary="takeoff.vx=22:26:0.25", overrides=None,
                out="results/sweeps/bench", report="results/sweeps/BENCH_SWEEP.md") -> dict:
    """Time one sweep three ways: serial with continuation, 2 workers with continuation,
    serial with every point cold; write the numbers as Markdown into ``report``."""
    runs = {}
    for label, workers, cont in (("serial, warm-started chain", 1, True),
                                 ("2 workers, warm-started chains", 2, True),
                                 ("serial, every point cold", 1, False)):
        plan = plan_sweep(problem, vary=[vary], overrides=overrides,
                          out=Path(out) / label.split(",")[0].replace(" ", "-") / str(cont))
        res = run_sweep(plan, workers=workers, figures=False, sensitivity=False,
                        continuation=cont)
        runs[label] = res
    ser, par, cold = runs.values()

    def its(rows, start):
        v = [r["iterations"] for r in rows if r.get("success") and r.get("start") == start]
        return (float(np.mean(v)) if v else float("nan")), len(v)
    warm_it, n_warm = its(ser.rows, "warm")
    cold_it, n_cold = its(cold.rows, "cold")
    first_it, _ = its(ser.rows, "cold")
    solve_warm = [r["solve_time_s"] for r in ser.rows if r.get("start") == "warm"]
    solve_cold = [r["solve_time_s"] for r in cold.rows if r.get("success")]
    same = max(abs(a["distance_m"] - b["distance_m"]) for a, b in zip(ser.rows, cold.rows)
               if a.get("success") and b.get("success"))
    same_par = max(abs(a["distance_m"] - b["distance_m"]) for a, b in zip(ser.rows, par.rows)
                   if a.get("success") and b.get("success"))
    nums = {"points": len(ser.rows), "vary": vary, "problem": problem,
            "overrides": list(overrides or []),
            "wall_s": {k: v.wall_time_s for k, v in runs.items()},
            "failed": {k: len(v.failed) for k, v in runs.items()},
            "mean_iterations_warm": warm_it, "warm_points": n_warm,
            "mean_iterations_cold": cold_it, "cold_points": n_cold,
            "mean_solve_s_warm": float(np.mean(solve_warm)) if solve_warm else None,
            "mean_solve_s_cold": float(np.mean(solve_cold)) if solve_cold else None,
            "speedup_2_workers": ser.wall_time_s / par.wall_time_s,
            "speedup_continuation": cold.wall_time_s / ser.wall_time_s,
            "max_distance_difference_warm_vs_cold_m": same,
            "max_distance_difference_1_vs_2_workers_m": same_par,
            "cpus": os.cpu_count(), "python": platform.python_version()}
    lines = [
        "# Sweep benchmark", "",
        f"`python -m ski_ocp.app.bench_sweep` — {problem} over {vary} ({len(ser.rows)} points"
        + (f", {' '.join(overrides)}" if overrides else ", default mesh") + f"), "
        f"{os.cpu_count()} CPU(s), Python {platform.python_version()}. Wall times include "
        "building the NLP (once per chain) and starting worker processes; no figures, no "
        "sensitivity.", "",
        "| run | wall time [s] | failed points |", "|---|---|---|"]
    for k, v in runs.items():
        lines.append(f"| {k} | {v.wall_time_s:.1f} | {len(v.failed)} |")
    lines += [
        "",
        f"- mean Ipopt iterations: warm-started {warm_it:.1f} ({n_warm} points), cold "
        f"{cold_it:.1f} ({n_cold} points; the chain's own cold first point: {first_it:.0f})",
        f"- mean solve time per point: warm {_fmt(nums['mean_solve_s_warm'], '.2f')} s, cold "
        f"{_fmt(nums['mean_solve_s_cold'], '.2f')} s",
        f"- speed-up of 2 workers over 1: {nums['speedup_2_workers']:.2f}x; of continuation "
        f"over cold starts: {nums['speedup_continuation']:.2f}x",
        f"- same optima: largest distance difference warm vs cold {same:.1e} m, 1 vs 2 workers "
        f"{same_par:.1e} m", ""]
    write_atomic(Path(report), "\n".join(lines))
    write_atomic(Path(report).with_suffix(".json"), dumps(nums) + "\n")
    return nums
