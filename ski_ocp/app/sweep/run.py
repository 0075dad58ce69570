"""Running a sweep (``ski-ocp sweep``): the chains of a plan on an executor, then the summary,
figures, the chain's studies (``SweepStudy`` in ``app/sports.py``) and README of the folder;
the command line. See the package docstring."""

from __future__ import annotations

import json
import signal
import sys
import time
from pathlib import Path

from ski_ocp.app.sports import SPORTS, chain_named, resolve
from ski_ocp.app.sweep.executors import _DaskExecutor, _PoolExecutor, _Progress, _SerialExecutor
from ski_ocp.app.sweep.folder import (
    SWEEP_MARK,
    SweepResult,
    _clean_point_staging,
    _fmt,
    collect,
    is_sweep_folder,
    study_lines,
    write_readme,
    write_summary,
)
from ski_ocp.app.sweep.plan import Point, SweepPlan, plan_sweep, split_chains
from ski_ocp.app.sweep.plots import plot_sweep
from ski_ocp.app.sweep.points import points_dir, read_point, write_point
from ski_ocp.errors import InputError, Interrupted
from ski_ocp.problems.schema_common import SweepSpec
from ski_ocp.results.store import WRITTEN_BY, check_target
from ski_ocp.results.tables import dumps, jsonable, write_atomic


def _tasks(plan: SweepPlan, chains: list[list[Point]], skip: set) -> list[dict]:
    # the registrations go with the task: a worker process registers a sport from outside
    # the package as the parent did (its modules must be importable there)
    return [{"out": str(plan.out), "skip": sorted(skip & {p.key for p in ch}),
             "sports": list(SPORTS.values()),
             "points": [{"key": p.key, "values": list(p.values), "data": plan.point_data[p.key],
                         "hash": plan.point_hash[p.key]} for p in ch]}
            for ch in chains]


def sweep_corrector(problem) -> str:
    """The corrector of a problem's continued sweep points: its ``sweep.corrector``."""
    spec = getattr(problem, "sweep", None)
    return getattr(spec, "corrector", None) or SweepSpec.model_fields["corrector"].default


def run_sweep(plan: SweepPlan, workers: int = 1, scheduler: str | None = None,
              resume: bool = False, figures: bool = True, sensitivity: bool = True,
              show_progress: bool = False, continuation: bool = True,
              connect_timeout: float = 20.0, formats=None,
              predictor: str = "auto", branch_check: bool = True,
              corrector: str | None = None) -> SweepResult:
    """Solve every point of the plan (skipping finished ones with ``resume``), then write
    summary.csv, figures, the chain's studies (e.g. sensitivity.json) and README.md into
    ``plan.out``. ``continuation=False`` solves every point cold and ``sensitivity=False``
    skips the optional studies (for benchmarks); ``predictor``: how a point of a chain that
    predicts (optimal flights) is predicted from its neighbour: 'auto' (the default: the
    secant on a line of points, else the KKT tangent), 'tangent', 'secant', 'zeroth-order',
    or 'none' (Ipopt from the neighbour's primal point); see ``ocp/continuation.py``.
    ``corrector``: how a predicted point is corrected, 'newton' (Newton's method on the KKT
    equations of the neighbour's active set, Ipopt where that is not accepted) or 'ipopt';
    None: the problem's ``sweep.corrector``.
    ``branch_check`` (default True): each continued end of a chain is compared with a cold
    solve there and the chain restarted where it followed a worse branch (docs/CONTINUATION.md,
    "The best branch")."""
    if workers < 1:
        raise InputError("must be at least 1", field="--workers")
    out = plan.out = check_target(plan.out, owned=is_sweep_folder)
    pdir = points_dir(out)
    try:
        pdir.mkdir(parents=True, exist_ok=True)
        # the axes and overrides, so that `ski-ocp plot` can redraw a --vary sweep
        write_atomic(out / SWEEP_MARK, dumps({"written_by": WRITTEN_BY, "sweep": plan.name,
                                              "vary": plan.vary, "overrides": plan.overrides})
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
    seen = {}    # key -> success (a point restarted on a better branch is written twice)

    def on_point(rec):
        seen[rec["key"]] = bool(rec.get("success"))
        progress.update(len(skip) + len(seen), sum(1 for ok in seen.values() if not ok))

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
                t["corrector"] = corrector or sweep_corrector(plan.problem)
                t["branch_check"] = branch_check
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
    chain = chain_named(plan.kind)
    studies = [s for s in (chain.studies if chain is not None else ())
               if sensitivity or not s.optional]
    for study in (s for s in studies if s.before_figures):
        _run_study(study, result, figures)
    if figures:
        result.figures = plot_sweep(plan, rows, result.sensitivity, formats=formats)
    for study in (s for s in studies if not s.before_figures):
        _run_study(study, result, figures)
    write_readme(result)
    return result


def _run_study(study, result: SweepResult, figures: bool) -> None:
    """Run a study of the sweep's chain on its finished points; its numbers go into
    ``result.studies`` (and the attribute of its name, when the result has one)."""
    plan, out = result.plan, Path(result.plan.out)
    points = [{"key": p.key, "data": plan.point_data[p.key],
               "record": read_point(out, p.key, plan.point_hash[p.key]),
               "trajectory": points_dir(out) / f"{p.key}.csv"} for p in plan.points]
    numbers = resolve(study.function)(plan, result.rows, points, out, figures=figures)
    result.studies[study.name] = numbers
    if hasattr(result, study.name):
        setattr(result, study.name, numbers)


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
                           predictor=getattr(args, "predictor", None) or "auto",
                           corrector=getattr(args, "corrector", None))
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
        # a distance where the task has one (not a tracking fit's points)
        has_distance = any(r.get("distance_m") is not None for r in result.rows)
        for r in result.rows:
            distance = f"distance {_fmt(r.get('distance_m'))} m  " if has_distance else ""
            print(f"  {r['key']:<{wk}}  {str(r.get('status')):<{ws}}  "
                  f"{r.get('start') or '':<{wst}}  {distance}iterations {r.get('iterations')}")
        for line in study_lines(result):
            print(line)
        print(f"written to {plan.out}")
    for r in failed:
        print(f"ski-ocp: point {r['key']} failed: {r.get('reason')}", file=sys.stderr)
    return 1 if failed else 0
