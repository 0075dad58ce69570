"""Sweep throughput with and without path-following (the ``continuation`` section of
results/BENCH.md; see docs/CONTINUATION.md).

    python -m ski_ocp.app.bench.continuation            # sweep-takeoff-vx, vx 22-26 by 0.1
                                                        # and the box whole jump by 0.25
    python -m ski_ocp.app.bench.continuation --quick    # coarse mesh, two small sweeps

The sweeps and the solver comparison are the sports' (their bench modules'
``CONTINUATION_SWEEPS``, ``QUICK_CONTINUATION_SWEEPS``, ``SOLVER_PROBLEMS`` and ``solvers``).

For each sweep and each way of starting a point (``none``: Ipopt from the neighbour's primal
point; ``tangent``: the KKT-tangent prediction; ``auto``: the secant on a line of points, else
the tangent, the default; both corrected by Newton's method on the neighbour's active set,
Ipopt where that is not accepted, or with ``/ipopt`` by Ipopt alone; ``cold``: every point
from its problem's cold start, the rigid flight or a whole jump's multi-start)
it runs the sweep serially and, for the chained ways, with 2
workers, and reports points per second, the iterations of the warm points (median, max), the
share of points solved without a cold fallback and the mean solve time of cold and warm points.
The section is written between ``<!-- bench:continuation -->`` and
``<!-- /bench:continuation -->`` in the report (replaced if there, appended if not).
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

from ski_ocp.app.sports import SPORTS
from ski_ocp.app.sweep.plan import plan_sweep, split_chains
from ski_ocp.app.sweep.run import run_sweep
from ski_ocp.results.tables import dumps, write_atomic

START, END = "<!-- bench:continuation -->", "<!-- /bench:continuation -->"


def _median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def _stats(rows, wall, first_keys) -> dict:
    ok = [r for r in rows if r.get("success")]
    warm = [r for r in ok if r["key"] not in first_keys and r.get("start") != "cold"]
    chained = [r for r in rows if r["key"] not in first_keys]
    its = [int(r["iterations"]) for r in warm if r.get("iterations") is not None]
    cold = [r for r in ok if r.get("start") == "cold"]
    newton = [r for r in warm if r.get("method") == "newton"]
    return {"points": len(rows), "solved": len(ok), "wall_s": wall,
            "points_per_s": len(rows) / wall if wall > 0 else None,
            "warm_points": len(warm),
            "median_iterations_warm": statistics.median(its) if its else None,
            "max_iterations_warm": max(its) if its else None,
            "share_without_cold_fallback": (len(warm) / len(chained)) if chained else None,
            "intermediate_steps_points": sum(1 for r in warm if r.get("took_intermediate_steps")),
            "mean_solve_s_warm": statistics.mean([r["solve_time_s"] for r in warm])
            if warm else None,
            "median_solve_s_warm": statistics.median([r["solve_time_s"] for r in warm])
            if warm else None,
            "mean_solve_s_cold": statistics.mean([r["solve_time_s"] for r in cold])
            if cold else None,
            "median_solve_s_cold": statistics.median([r["solve_time_s"] for r in cold])
            if cold else None,
            "median_cpu_s_warm": _median([r.get("solve_cpu_s") for r in warm]),
            "median_cpu_s_cold": _median([r.get("solve_cpu_s") for r in cold]),
            "newton_points": len(newton),
            "warm_iterations": its,
            "warm_methods": [r.get("method") for r in warm]}


METHODS = ("none", "auto", "auto/ipopt", "tangent", "cold")


def bench_sweep_methods(problem, vary, overrides=(), workers=(1, 2),
                        methods=METHODS, out=None, tag="") -> list[dict]:
    """One sweep run per (method, workers); returns a row of numbers per run. A method is a
    predictor (``auto``, ``tangent``, ``none``: no path-following), ``cold``, or
    ``PREDICTOR/CORRECTOR`` (e.g. ``auto/ipopt``; the corrector of a predictor alone is the
    sweep's default, Newton)."""
    rows = []
    base = Path(out or tempfile.mkdtemp(prefix="bench-continuation-"))
    for method in methods:
        predictor, _, corrector = method.partition("/")
        for n in (workers if method != "cold" else (1,)):
            plan = plan_sweep(problem, vary=[vary] if vary else None,
                              overrides=list(overrides),
                              out=base / f"{tag}{method.replace('/', '-')}-{n}")
            t0 = time.perf_counter()
            res = run_sweep(plan, workers=n, figures=False, sensitivity=False,
                            continuation=method != "cold",
                            predictor=predictor if method != "cold" else "none",
                            corrector=corrector or None)
            wall = time.perf_counter() - t0
            firsts = set() if method == "cold" else {
                ch[0].key for ch in split_chains(plan.points, n)}
            st = _stats(res.rows, wall, firsts)
            st.update(method=method, workers=n, problem=problem,
                      vary=vary or "(the problem's sweep block)", overrides=list(overrides))
            rows.append(st)
    return rows


def _cases() -> list:
    """The registered sports' bench modules that declare continuation sweeps."""
    out = []
    for entry in SPORTS.values():
        if entry.bench:
            module = importlib.import_module(entry.bench)
            if hasattr(module, "CONTINUATION_SWEEPS"):
                out.append(module)
    return out


def _f(v, spec):
    return "—" if v is None else format(v, spec)


def markdown(rows: list[dict], note: str, solvers: list[dict] | None = None) -> str:
    lines = [START, "## Sweeps as path-following (continuation)", "",
             f"`python -m ski_ocp.app.bench.continuation` — {os.cpu_count()} CPU(s), Python "
             f"{platform.python_version()}. {note} Methods: `auto` (the default) the secant "
             "where the last two points lie on the line, else the KKT tangent, corrected by "
             "Newton's method on the KKT equations of the neighbour's active set (Ipopt where "
             "that is not accepted), `auto/ipopt` the same prediction corrected by Ipopt "
             "(`--corrector ipopt`), `tangent` always the tangent, `none` Ipopt from the "
             "neighbour's primal point (`--predictor none`), `cold` every point from its "
             "problem's cold start (the rigid flight; a whole jump's multi-start). Warm "
             "points: every point but each chain's first; their iterations "
             "count Newton's (one linear solve each) and Ipopt's alike.",
             "",
             "| sweep | method | workers | points | wall [s] | points/s | warm it. median | "
             "warm it. max | Newton points | without cold fallback | with intermediate steps "
             "| warm solve median [s] | cold solve mean [s] | warm CPU median [s] | cold CPU "
             "median [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        sweep = r["problem"] + ("" if r["vary"].startswith("(") else f" {r['vary']}") \
            + (f" {' '.join(r['overrides'])}" if r["overrides"] else "")
        share = r["share_without_cold_fallback"]
        lines.append(
            f"| {sweep} | {r['method']} | {r['workers']} | {r['points']} | "
            f"{r['wall_s']:.1f} | {_f(r['points_per_s'], '.2f')} | "
            f"{_f(r['median_iterations_warm'], 'g')} | {_f(r['max_iterations_warm'], 'd')} | "
            f"{r.get('newton_points', 0)} | "
            f"{'—' if share is None else f'{100 * share:.0f} %'} | "
            f"{r['intermediate_steps_points']} | {_f(r['median_solve_s_warm'], '.3f')} | "
            f"{_f(r['mean_solve_s_cold'], '.3f')} | {_f(r.get('median_cpu_s_warm'), '.3f')} | "
            f"{_f(r.get('median_cpu_s_cold'), '.3f')} |")
    if solvers:
        lines += ["", "Fatrop against Ipopt on the same NLP (`solver.name: fatrop`), from the "
                  "rigid-flight guess, median of the timed solves after one that compiles:", "",
                  "| problem | solver | status | iterations | solve [s] | per iteration [ms] "
                  "| distance [m] |", "|---|---|---|---|---|---|---|"]
        for r in solvers:
            lines.append(f"| {r['problem']} | {r['solver']} | {r['status']} | "
                         f"{r['iterations']} | {r['solve_s_median']:.3f} | "
                         f"{1e3 * r['s_per_iteration']:.1f} | {_f(r['distance_m'], '.6f')} |")
    lines += ["", END]
    return "\n".join(lines)


def write_section(report: Path, section: str) -> None:
    """Replace the delimited section in ``report`` (or append it), atomically."""
    text = report.read_text() if report.exists() else ""
    if START in text and END in text:
        a, b = text.index(START), text.index(END) + len(END)
        text = text[:a] + section + text[b:]
    else:
        text = text.rstrip("\n") + ("\n\n" if text else "") + section + "\n"
    write_atomic(report, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ski_ocp.app.bench.continuation",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse mesh (20 intervals), small "
                    "sweeps: a check that the benchmark runs, not its numbers")
    ap.add_argument("--report", default="results/BENCH.md")
    ap.add_argument("--out", default=None, help="folder for the sweeps (default a temp dir)")
    ap.add_argument("--sweep", metavar="PROBLEM[:PATH=START:STOP:STEP]", action="append",
                    help="only this sweep (repeatable; default the sports' benchmark sweeps)")
    ap.add_argument("--methods", default=",".join(METHODS),
                    help=f"comma-separated methods (default {','.join(METHODS)})")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    ap.add_argument("--repeat", type=int, default=1, help="runs of every configuration, "
                    "interleaved (the table gives each run)")
    ap.add_argument("--no-solvers", action="store_true", help="skip Fatrop against Ipopt")
    a = ap.parse_args(argv)
    cases = _cases()
    if a.sweep:
        sweeps = [(sw.split(":", 1)[0], sw.split(":", 1)[1] if ":" in sw else None)
                  for sw in a.sweep]
    else:
        sweeps = [sw for m in cases
                  for sw in (m.QUICK_CONTINUATION_SWEEPS if a.quick else m.CONTINUATION_SWEEPS)]
    overrides = ["transcription.intervals=20"] if a.quick else []
    methods = tuple(m for m in a.methods.split(",") if m)
    workers = tuple(int(n) for n in a.workers.split(",") if n)
    rows = []
    for k in range(a.repeat):
        for i, (problem, vary) in enumerate(sweeps):
            rows += bench_sweep_methods(problem, vary, overrides, workers=workers,
                                        methods=methods, out=a.out, tag=f"{k}-{i}-")
    load = os.getloadavg()[0]
    note = ("Quick run (coarse mesh): not the benchmark's numbers." if a.quick else
            "Default mesh (LGR 3, 60 intervals); one run per configuration.") + \
        f" Load average {load:.1f} when it started (other jobs share the CPUs)."
    solvers = [] if a.no_solvers else [
        row for m in cases if hasattr(m, "solvers")
        for row in m.solvers(m.SOLVER_PROBLEMS[:1] if a.quick else m.SOLVER_PROBLEMS,
                             overrides, repeat=1 if a.quick else 3)]
    section = markdown(rows, note, solvers)
    report = Path(a.report)
    write_section(report, section)
    write_atomic(report.with_name("BENCH_CONTINUATION.json"),
                 dumps({"sweeps": rows, "solvers": solvers}) + "\n")
    print(section)
    return 0 if all(r["solved"] == r["points"] for r in rows) and all(
        r["status"] == "Solve_Succeeded" for r in solvers) else 1


if __name__ == "__main__":
    sys.exit(main())
