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
skier replay, jumper simulations) run each point cold through ``ski_ocp.run.run``.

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

import copy
import ctypes
import hashlib
import json
import math
import os
import signal
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .errors import InputError

# Seed 000 (SPEC 1.7): "1.1 m/s larger vertical takeoff velocity ... increases jump distance in
# the neighborhood of 7 m". Shown beside our numbers, never used as a result.
SEED_SENSITIVITY = {"delta_vy_mps": 1.1, "delta_distance_m": 7.0,
                    "source": "seed 000 (Hubbard et al. 1989), discussion of Table 2; SPEC 1.7"}

POINT_FIELDS = ("key", "status", "success", "distance_m", "flight_time_s", "iterations",
                "solve_time_s", "start", "attempts", "max_interval_defect", "reason")
# skier push sweeps add the stroke's numbers (names of skier_ocp.point_numbers)
SKIER_POINT_FIELDS = ("distance_with_glide_m", "final_speed_mps", "no_push_distance_m",
                      "no_push_distance_with_glide_m", "distance_gain_m",
                      "distance_with_glide_gain_m", "distance_with_glide_gain_percent",
                      "mean_speed_gain_mps", "peak_F_leg_N", "peak_F_leg_body_weights",
                      "t_peak_F_leg_s", "t_F_leg_at_bound_s", "F_leg_at_bound_duration_s",
                      "push_impulse_Ns", "push_work_J",
                      "push_work_centroid_s", "mean_F_leg_body_weights", "max_extension_m",
                      "driver_work_J", "friction_loss_J", "drag_loss_J",
                      "energy_balance_residual_J", "objective", "max_constraint_drift",
                      "max_velocity_drift", "max_drift_at_nodes", "nlp_reused",
                      "final_mesh_iterations", "total_iterations")
# problem fields that enter the skier push NLP only as constants (skier_ocp.constants_for):
# a chain that varies only these re-solves one built NLP
PUSH_CONSTANT_FIELDS = (("stroke", "v0"), ("snow", "mu"), ("air", "cda"),
                        ("control", "max_work"), ("control", "glide_time"))
SKIER_PUSH_TASKS = ("max-distance", "min-effort")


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


def parse_values(spec, path: str) -> tuple[float, ...]:
    """``'start:stop:step'`` (inclusive of stop when the steps land on it within 1e-9 of a
    step), ``'v1,v2,...'``, a single number, or a list of numbers."""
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
            n = int(math.floor((stop - start) / step + 1e-9))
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
    if len(set(out)) != len(out):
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
    from . import problems
    data, lines, path = problems.load_raw(problem_ref)
    try:
        problems.apply_overrides(data, overrides)
    except InputError as err:
        raise InputError(err.message, file=path, field=err.field) from None
    nominal = problems.validate(copy.deepcopy(data), file=path, lines=lines)
    problems._check_files(nominal, path, lines)
    if vary:
        axes = [parse_vary(v) for v in vary]
    elif nominal.sweep is not None:
        axes = [Axis(p, parse_values(spec, p)) for p, spec in nominal.sweep.vary.items()]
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
    out = Path(out) if out else Path("results") / "sweeps" / name
    return SweepPlan(name, str(path), nominal, axes, points, point_data, point_hash, out,
                     list(overrides or []))


# --------------------------------------------------------------------------- point files
def points_dir(out) -> Path:
    return Path(out) / "points"


def read_point(out, key: str, expected_hash: str | None = None) -> dict | None:
    """The finished record of a point, or None if it is absent, unreadable, for another
    problem (hash) or missing its trajectory. Never a partial record: files are atomic."""
    d = points_dir(out)
    try:
        rec = json.loads((d / f"{key}.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or rec.get("key") != key:
        return None
    if expected_hash is not None and rec.get("problem_hash") != expected_hash:
        return None
    if rec.get("success") and not (d / f"{key}.csv").exists():
        return None
    return rec


def write_point(out, record: dict, csv: str | None):
    """Trajectory first, then the JSON that marks the point finished (both atomic)."""
    from .results import dumps, write_atomic
    d = points_dir(out)
    if csv is not None:
        write_atomic(d / f"{record['key']}.csv", csv)
    write_atomic(d / f"{record['key']}.json", dumps(record) + "\n")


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


def _nlp_signature(data: dict) -> str:
    """What the jumper NLP depends on: everything but the take-off (NLP constants)."""
    rest = {k: v for k, v in data.items()
            if k not in ("takeoff", "name", "description", "sweep")}
    return json.dumps(rest, sort_keys=True)


def _guess_from_csv(path: Path):
    """A primal warm start from a saved neighbour's trajectory (after a resume)."""
    from .jumper_ocp import Q_NAMES, QD_NAMES, U_NAMES
    from .results import read_csv
    try:
        cols = read_csv(path)
    except (OSError, ValueError, IndexError):
        return None
    g = {"t": cols["t"], "final_time": float(cols["t"][-1])}
    for n in Q_NAMES + QD_NAMES + U_NAMES:
        if n in cols:
            g[n] = cols[n]
    return g


class _JumperChain:
    """Solves jumper optimal points, reusing one OptimalFlight while only the take-off varies."""

    def __init__(self):
        self.flight, self.signature = None, None

    def guess_from_csv(self, path: Path):
        return _guess_from_csv(path)

    def flight_for(self, problem, data):
        from .jumper_ocp import OptimalFlight
        sig = _nlp_signature(data)
        if sig != self.signature:
            self.flight, self.signature = OptimalFlight(problem), sig
        return self.flight

    def attempt(self, problem, data, guess, label):
        """One solve; returns (Solution | None, attempt record, numbers)."""
        from . import build
        from .jumper_ocp import _failure_message, _summary_numbers
        t0 = time.perf_counter()
        flight = self.flight_for(problem, data)
        takeoff = build.takeoff(problem)
        if guess is None:
            sol, info = flight.solve(takeoff=takeoff)
            label = "cold"
        else:
            sol, info = flight.solve(takeoff=takeoff, guess=guess, multistart=1)
        nums = _summary_numbers(flight.jumper, flight.hill, sol)
        rec = {"start": label, "status": sol.status, "success": bool(sol.success),
               "iterations": int(sol.iterations), "solve_time_s": time.perf_counter() - t0,
               "guess_used": info.get("guess_used")}
        if not sol.success:
            rec["reason"] = _failure_message(sol)
        return sol, rec, nums

    def finish(self, problem, sol, nums):
        from .jumper_ocp import solution_columns
        from .ocp import interval_defects
        from .results import csv_text
        flight = self.flight
        out = {"distance_m": nums["distance_m"], "flight_time_s": nums["flight_time_s"],
               "objective": nums["objective"], "objective_terms": nums["objective_terms"],
               "ski_angle_to_slope_deg": nums["ski_angle_to_slope_deg"],
               "constraint_violation": nums["constraint_violation"]}
        try:
            d = interval_defects(sol)
            out["interval_defect_by_kind"] = d.max_by_kind
            out["max_interval_defect"] = float(d.max)
        except Exception as exc:  # informative only; a point is not lost over it
            out["max_interval_defect"] = None
            out["interval_defect_note"] = f"not available: {exc}"
        return out, csv_text(solution_columns(flight.jumper, sol))


def _push_signature(data: dict) -> str:
    """What the skier push NLP depends on: everything but its constants (v0, mu, CdA, work
    budget, glide time), the name and the sweep block."""
    rest = copy.deepcopy({k: v for k, v in data.items()
                          if k not in ("name", "description", "sweep")})
    for section, key in PUSH_CONSTANT_FIELDS:
        if isinstance(rest.get(section), dict):
            rest[section].pop(key, None)
    return json.dumps(rest, sort_keys=True)


def _push_guess_from_csv(path: Path, labels):
    """A primal warm start from a saved neighbour's push trajectory (after a resume): the
    coordinates, their rates, F_leg and the work state; multipliers start from their init."""
    from .results import read_csv
    try:
        cols = read_csv(path)
        g = {"t": cols["t"], "final_time": float(cols["t"][-1]),
             "q": np.column_stack([cols[n] for n in labels]),
             "v": np.column_stack([cols[n + "_d"] for n in labels]),
             "F_leg": cols["F_leg"], "W_push": cols["W_push"]}
    except (OSError, ValueError, IndexError, KeyError):
        return None
    return g


class _SkierChain:
    """Solves skier push points (skate-push-max-distance / -min-effort), reusing one built NLP
    while only OCP constants vary (``PUSH_CONSTANT_FIELDS``: a v0 sweep), rebuilding it when
    anything else changes (e.g. the ski yaw). Warm: the neighbour's Solution (primal values
    and, on the same NLP, multipliers). Cold: ``skier_ocp.solve_push`` from the point's own
    no-push stroke (via the coarse mesh), as ``ski-ocp solve`` does — without the Baumgarte
    comparison solve, which a sweep point does not need (the drift-free numbers are the
    result)."""

    def __init__(self):
        self.po, self.nlp, self.signature = None, None, None
        self.current = None      # (settings, constants, reference, nlp reused?) of the point

    def setup(self, problem, data):
        from .ocp.solve import CollocationNLP
        from .skier_ocp import build_push_ocp, constants_for, reference_stroke, settings
        st = settings(problem)
        sig = _push_signature(data)
        reused = sig == self.signature and self.po is not None
        if reused:
            c, ref = constants_for(self.po, v0=st.v0, mu=st.mu, CdA=st.CdA,
                                   max_work=st.max_work, glide_time=st.glide_time)
            # the objective's X_cm(0) is a number of the build: reuse only at the same start
            # position (v0 moves the initial velocity, not the position)
            reused = np.allclose(c["q_init"], self.po.constants["q_init"], atol=1e-12)
        if not reused:
            ref = reference_stroke(st)
            self.po = build_push_ocp(st, ref)
            self.nlp = CollocationNLP(self.po.ocp, st.transcription, st.intervals)
            self.signature = sig
            c = dict(self.po.constants)
        self.current = (st, c, ref, reused)
        return self.current

    def attempt(self, problem, data, guess, label):
        from .skier_ocp import point_numbers, solve_push
        t0 = time.perf_counter()
        st, c, ref, reused = self.setup(problem, data)
        po, nlp = self.po, self.nlp
        n_before = len(po.stages)
        if guess is None:
            _, _, sol, _ = solve_push(st, ref, po=po, nlp=nlp, constants=c)
            label = "cold"
        else:
            sol = nlp.solve(guess=guess, solver_options=st.ipopt, constants=c)
            po.stages.append({"intervals": nlp.sizes["N"], "status": sol.status,
                              "iterations": sol.iterations, "solve_s": sol.timings["solve_s"]})
        stages = po.stages[n_before:]
        self.last_attempt = rec = {
            "start": label, "status": sol.status, "success": bool(sol.success),
            # every Ipopt iteration of this attempt (a cold start's coarse stage too)
            "iterations": int(sum(x["iterations"] for x in stages)),
            "final_mesh_iterations": int(sol.iterations), "stages": stages,
            "nlp_reused": bool(reused), "solve_time_s": time.perf_counter() - t0}
        nums = None
        if sol.success:
            nums = point_numbers(po, sol, c, ref)
        else:
            rec["reason"] = (f"solver did not converge: {sol.status} after {sol.iterations} "
                             f"iterations, worst constraint violation "
                             f"{sol.constraint_violation:.2e}")
        return sol, rec, nums

    def finish(self, problem, sol, nums):
        from .results import csv_text
        numbers, ps = nums
        out = {k: v for k, v in numbers.items()
               if k not in ("status", "success", "iterations")}
        # the DAE's quality is its constraint drift (in the record); the interval
        # re-integration of the index-1 DAE (~8 s a point at 40 intervals) is left to
        # ``ski-ocp solve``
        out["max_interval_defect"] = None
        out["nlp_reused"] = self.current[3]
        out["final_mesh_iterations"] = self.last_attempt["final_mesh_iterations"]
        return out, csv_text(ps.columns)

    def guess_from_csv(self, path: Path):
        from .models.skier import SkaterParameters, Skier
        # the coordinate labels are those of the model, whatever its parameters
        labels = (self.po.skier if self.po is not None
                  else Skier(SkaterParameters())).system.coordinate_labels()
        return _push_guess_from_csv(path, labels)


def _generic_point(problem):
    """Any other problem (skier, jumper simulate/rigid/calibrate): one cold run."""
    from .results import csv_text
    from .run import run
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
    return att, out, csv_text(res.columns)


_TEST_POINT_DELAY = float(os.environ.get("SKI_OCP_TEST_POINT_DELAY", "0") or 0)


def run_chain(task: dict, on_point=None) -> list[dict]:
    """Solve one chain of neighbouring points in order (worker side). ``task``: the out folder,
    the points (key, values, problem data, hash) and the keys to skip (already finished).
    Each finished point is written at once; returns the records (with the trajectory text,
    for a parent that does not share the folder)."""
    from .problems import JumperProblem, SkierProblem
    out, entries, skip = Path(task["out"]), task["points"], set(task.get("skip", ()))
    chains = {"jumper-optimal": _JumperChain(), "skier-push": _SkierChain()}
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
        if _TEST_POINT_DELAY:  # test hook: keeps a sweep running long enough to be killed
            time.sleep(_TEST_POINT_DELAY)

    def kind_of(entry):
        d = entry["data"]
        if d["model"] == "jumper" and d.get("task") == "optimal":
            return "jumper-optimal"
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
        import concurrent.futures as cf
        import multiprocessing as mp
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
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                   TimeElapsedColumn, TimeRemainingColumn)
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
              connect_timeout: float = 20.0) -> SweepResult:
    """Solve every point of the plan (skipping finished ones with ``resume``), then write
    summary.csv, figures, sensitivity.json and README.md into ``plan.out``.
    ``continuation=False`` solves every point cold (for benchmarks)."""
    if workers < 1:
        raise InputError("must be at least 1", field="--workers")
    out = plan.out
    pdir = points_dir(out)
    pdir.mkdir(parents=True, exist_ok=True)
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
        from .results import dumps, write_atomic
        write_atomic(out / "sensitivity.json", dumps(result.sensitivity) + "\n")
    if figures:
        from .sweep_plots import plot_sweep
        result.figures = plot_sweep(plan, rows, result.sensitivity)
    write_readme(result)
    return result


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
    import csv
    import io

    from .results import write_atomic
    cols = ["key"] + [a.path for a in plan.axes] + [c for c in point_fields(plan.kind)
                                                      if c != "key"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        vals = []
        for c in cols:
            v = r.get(c)
            if isinstance(v, float):
                v = f"{v:.10g}" if math.isfinite(v) else ""
            elif v is None:
                v = ""
            vals.append(v)
        w.writerow(vals)
    path = plan.out / "summary.csv"
    write_atomic(path, buf.getvalue())
    return path


def read_summary(path) -> list[dict]:
    import csv
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# --------------------------------------------------------------------------- sensitivity
def _to_scipy(M):
    import casadi as ca
    import scipy.sparse as sp
    M = ca.DM(M)
    r, c = M.sparsity().get_triplet()
    return sp.csc_matrix((np.array(M.nonzeros()), (r, c)), shape=M.shape)


def parametric_sensitivity(sol, active_tol: float = 1e-6) -> dict:
    """d(solution)/d(constants) of a converged collocation NLP by the implicit-function theorem.

    At a KKT point with strict complementarity, the active set (equality rows, inequality rows
    and variable bounds whose multipliers exceed ``active_tol``) is locally constant, and
    differentiating  ∇_w L(w, λ; c) = 0,  g_A(w; c) = 0  (bound-active variables fixed) gives

        [ H_FF   J_AFᵀ ] [dw_F]      [ ∂(∇_w L)/∂c |_F ]
        [ J_AF   0     ] [dλ_A] = −  [ ∂g_A/∂c         ]

    with H the Hessian of the Lagrangian f + λᵀg, J the constraint Jacobian — the very
    functions Ipopt used. Collocation repeats some path-constraint rows at shared points, so
    the active Jacobian can lose rank; a tiny regularisation (1e-9 on the multiplier block,
    1e-10 on H) returns the least-norm multipliers without changing dw. CasADi's own nlpsol
    derivative fails on this NLP (mapped MX with user-supplied derivatives), hence this
    explicit form.

    Returns the derivatives of every objective term w.r.t. every constant (``dterms_dc``,
    terms × constants), of the objective (``dJ_dc``) and the envelope theorem's ∂L/∂c at the
    solution (``envelope_dJ_dc``, an independent check of ``dJ_dc``).
    """
    import casadi as ca
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    nlp, b = sol._nlp, sol._blocks
    w = np.asarray(nlp.pack(b["tf"], b["p"], b["x0"], b["Xc"], b["Z"], b["U"])).ravel()
    c, lam_g, lam_x = sol._constants, sol._lam_g, sol._lam_x
    W, C, f, g = nlp._nlp["x"], nlp._nlp["p"], nlp._nlp["f"], nlp._nlp["g"]
    lam = ca.MX.sym("lam", nlp.ng) if isinstance(W, ca.MX) else ca.SX.sym("lam", nlp.ng)
    L = f + ca.dot(lam, g)
    deriv = getattr(nlp, "_derivative_options", {}) or {}
    if "hess_lag" in deriv and "jac_g" in deriv:
        H = _to_scipy(deriv["hess_lag"](w, c, 1.0, lam_g))
        J = _to_scipy(deriv["jac_g"](w, c)[1])
    else:
        H = _to_scipy(ca.Function("H", [W, C, lam], [ca.hessian(L, W)[0]])(w, c, lam_g))
        J = _to_scipy(ca.Function("J", [W, C], [ca.jacobian(g, W)])(w, c))
    if sp.tril(H, -1).nnz == 0 and sp.triu(H, 1).nnz:   # upper triangle only
        H = H + sp.triu(H, 1).T
    terms = nlp.terms_fun(W, C)
    F = ca.Function("sens_c", [W, C, lam],
                    [ca.jacobian(ca.gradient(L, W), C), ca.jacobian(g, C), ca.jacobian(L, C),
                     ca.jacobian(terms, W), ca.jacobian(terms, C)])
    B, Gc, Lc, Tw, Tc = [np.array(ca.DM(x)) for x in F(w, c, lam_g)]
    eq = nlp.lbg == nlp.ubg
    active = eq | (np.abs(lam_g) > active_tol)
    fixed = np.abs(lam_x) > active_tol
    Fi, Ai = np.where(~fixed)[0], np.where(active)[0]
    K = sp.bmat([[H[Fi][:, Fi] + 1e-10 * sp.eye(Fi.size), J[Ai][:, Fi].T],
                 [J[Ai][:, Fi], -1e-9 * sp.eye(Ai.size)]]).tocsc()
    rhs = -np.vstack([B[Fi], Gc[Ai]])
    X = spla.splu(K).solve(rhs)
    dw = np.zeros((nlp.nw, c.size))
    dw[Fi] = X[:Fi.size]
    dterms = Tw @ dw + Tc
    names = list(nlp.term_names)
    return {"terms": names, "dterms_dc": dterms, "dJ_dc": dterms.sum(axis=0),
            "envelope_dJ_dc": Lc.ravel(), "dw_dc": dw,
            "active_inequalities": int((active & ~eq).sum()), "active_bounds": int(fixed.sum()),
            "active_tol": active_tol}


def _constant_offset(nlp, name) -> int:
    off = 0
    for cname, (sym, _) in nlp.ocp.constants.items():
        if cname == name:
            return off
        off += sym.numel()
    raise KeyError(name)


def _sweep_fd(plan: SweepPlan, rows, path, nominal_value, other_nominal):
    """d(distance)/d(field) at the nominal value from the sweep's own points: the derivative
    at the nominal value of the quadratic through the three converged points nearest to it
    (along ``path``, the other axes at their nominal values)."""
    pts = []
    for r in rows:
        if not r.get("success") or r.get("distance_m") is None:
            continue
        if any(abs(float(r[p]) - v) > 1e-9 for p, v in other_nominal.items()):
            continue
        pts.append((float(r[path]), float(r["distance_m"])))
    if len(pts) < 2:
        return {"value": None, "note": "fewer than two converged points on this line"}
    lo, hi = min(p[0] for p in pts), max(p[0] for p in pts)
    pts.sort(key=lambda p: abs(p[0] - nominal_value))
    use = sorted(pts[:3])
    x, y = np.array([p[0] for p in use]), np.array([p[1] for p in use])
    deg = min(2, len(use) - 1)
    coef = np.polyfit(x - nominal_value, y, deg)
    out = {"value": float(coef[-2]), "points": [list(p) for p in use],
           "method": f"derivative at the nominal value of the degree-{deg} polynomial through "
                     "the converged sweep points nearest to it"}
    if not lo <= nominal_value <= hi:
        out["note"] = f"nominal value outside the swept range [{lo:g}, {hi:g}]: extrapolated"
    return out


def sweep_sensitivity(plan: SweepPlan, rows, h: float = 0.01) -> dict:
    """d(distance)/d(vx), d(distance)/d(vy) at the nominal take-off, three ways (see module)."""
    from . import build
    from .jumper_ocp import OptimalFlight, _summary_numbers, takeoff_constants
    problem = plan.problem
    flight = OptimalFlight(problem)
    nominal = build.takeoff(problem)
    t0 = time.perf_counter()
    sol, info = flight.solve(takeoff=nominal)
    res = {"nominal": {"vx": nominal.vx, "vy": nominal.vy, "omega": nominal.omega,
                       "status": sol.status}}
    if not sol.success:
        res["note"] = "the nominal point did not converge: no sensitivity"
        return res
    nums = _summary_numbers(flight.jumper, flight.hill, sol)
    terms = dict(sol.objective_terms)
    res["nominal"].update(distance_m=nums["distance_m"], flight_time_s=nums["flight_time_s"],
                          objective=sol.objective, regulariser=terms.get("regulariser", 0.0),
                          guess_used=info.get("guess_used"))

    def distance_at(vx, vy):
        to = replace(nominal, vx=vx, vy=vy)
        s, _ = flight.solve(takeoff=to, guess=sol, multistart=1)
        if not s.success:
            s, _ = flight.solve(takeoff=to)
        return _summary_numbers(flight.jumper, flight.hill, s)["distance_m"] if s.success \
            else None

    ps = parametric_sensitivity(sol)
    nlp = flight.nlp
    base = takeoff_constants(flight.jumper, nominal)

    def direction(var):
        """dc/dv: the constants are linear in the take-off velocity (qd0 = CM velocity minus
        the rotational part, so d xd0/d vx = d yd0/d vy = 1 and q0 does not move)."""
        moved = takeoff_constants(flight.jumper,
                                  replace(nominal, **{var: getattr(nominal, var) + 1.0}))
        dc = np.zeros(ps["dterms_dc"].shape[1])
        for name, value in moved.items():
            k = _constant_offset(nlp, name)
            diff = np.ravel(value) - np.ravel(base[name])
            dc[k:k + diff.size] = diff
        return dc

    names = ps["terms"]
    i_dist = names.index("distance")
    i_reg = names.index("regulariser") if "regulariser" in names else None
    for var in ("vx", "vy"):
        dc = direction(var)
        ift = -float(ps["dterms_dc"][i_dist] @ dc)
        d_reg = float(ps["dterms_dc"][i_reg] @ dc) if i_reg is not None else 0.0
        env_J = float(ps["envelope_dJ_dc"] @ dc)
        plus = distance_at(nominal.vx + (h if var == "vx" else 0.0),
                           nominal.vy + (h if var == "vy" else 0.0))
        minus = distance_at(nominal.vx - (h if var == "vx" else 0.0),
                            nominal.vy - (h if var == "vy" else 0.0))
        fd = (plus - minus) / (2 * h) if plus is not None and minus is not None else None
        # one-sided differences too: they differ where the active set changes nearby (a kink)
        fwd = (plus - nums["distance_m"]) / h if plus is not None else None
        bwd = (nums["distance_m"] - minus) / h if minus is not None else None
        entry = {
            "parametric_ift": ift,
            "envelope": {"dJ_dc": env_J, "ift_dJ_dc": float(ps["dJ_dc"] @ dc),
                         "d_regulariser": d_reg, "distance_estimate": -env_J + d_reg},
            "finite_difference_resolves": {"value": fd, "h": h, "forward": fwd,
                                           "backward": bwd},
        }
        path = f"takeoff.{var}"
        if any(a.path == path for a in plan.axes):
            others = {a.path: _nominal_of(problem, a.path) for a in plan.axes if a.path != path}
            if all(v is not None for v in others.values()):
                entry["finite_difference_sweep"] = _sweep_fd(plan, rows, path,
                                                             getattr(nominal, var), others)
        else:
            entry["finite_difference_sweep"] = {"value": None, "note": f"{path} is not swept"}
        res[f"d_distance_d_{var}"] = entry
    step = SEED_SENSITIVITY["delta_vy_mps"]
    big = distance_at(nominal.vx, nominal.vy + step)
    res["vy_plus_1_1"] = {
        "linear_m": res["d_distance_d_vy"]["parametric_ift"] * step,
        "resolved_m": (big - nums["distance_m"]) if big is not None else None,
        "seed_m": SEED_SENSITIVITY["delta_distance_m"], "seed_source": SEED_SENSITIVITY["source"]}
    res["method"] = (
        "parametric_ift: implicit-function theorem on the KKT system of the converged NLP "
        "(active set from the multipliers, exact Hessian and Jacobian), d(distance)/dp = "
        "-d(Mayer term)/dp; chosen because the distance is not the optimal value (the objective "
        "adds the torque regulariser), so the envelope theorem alone gives d(objective)/dp, not "
        "d(distance)/dp. envelope: dL/dp at the solution = d(objective*)/dp, an independent "
        "check of the IFT's d(objective)/dp; its distance estimate adds the IFT's "
        "d(regulariser)/dp (distance = -(objective - regulariser)). finite_difference_resolves: "
        f"central (and one-sided) differences of warm-started re-solves at ±{h} m/s. "
        "finite_difference_sweep: "
        "the sweep's own points (coarse: the step of the sweep).")
    res["active_set"] = {"active_inequalities": ps["active_inequalities"],
                         "active_bounds": ps["active_bounds"], "tol": ps["active_tol"]}
    res["time_s"] = time.perf_counter() - t0
    res["seed_reference"] = SEED_SENSITIVITY
    res["mesh"] = {"intervals": problem.transcription.intervals,
                   "transcription": sol.transcription.describe()}
    return res


def _nominal_of(problem, path):
    node = problem
    for part in path.split("."):
        node = getattr(node, part, None)
        if node is None:
            if path in ("takeoff.vx", "takeoff.vy"):
                from . import build
                return getattr(build.takeoff(problem), path.split(".")[1])
            return None
    return node if isinstance(node, (int, float)) else None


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
    from .results import write_atomic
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
             f"sum of the points' solve times {sum(r.get('solve_time_s') or 0 for r in rows):.1f} s.",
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
        raise KeyboardInterrupt
    try:
        signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not the main thread
        previous = None
    try:
        result = run_sweep(plan, workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, figures=not args.no_figures,
                           show_progress=show)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    failed = result.failed
    if getattr(args, "json", False):
        from .results import _jsonable
        print(json.dumps(_jsonable({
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
        for r in result.rows:
            print(f"  {r['key']:<28} {str(r.get('status')):<22} {r.get('start') or '':<24} "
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
    import platform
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
        f"`python -m ski_ocp.sweep bench` — {problem} over {vary} ({len(ser.rows)} points"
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
    from .results import dumps, write_atomic
    write_atomic(Path(report), "\n".join(lines))
    write_atomic(Path(report).with_suffix(".json"), dumps(nums) + "\n")
    return nums


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(prog="python -m ski_ocp.sweep",
                                 description="sweep benchmark (see bench_sweep)")
    ap.add_argument("command", choices=["bench"])
    ap.add_argument("--problem", default="hubbard1989-optimal")
    ap.add_argument("--vary", default="takeoff.vx=22:26:0.25")
    ap.add_argument("--set", action="append", default=None)
    ap.add_argument("--out", default="results/sweeps/bench")
    ap.add_argument("--report", default="results/sweeps/BENCH_SWEEP.md")
    a = ap.parse_args(argv)
    nums = bench_sweep(a.problem, a.vary, a.set, a.out, a.report)
    print(Path(a.report).read_text())
    return 0 if not any(nums["failed"].values()) else 1


if __name__ == "__main__":
    from ski_ocp.sweep import main as _main  # the importable module, so workers can unpickle
    sys.exit(_main())
