"""``ski-ocp simulate``, ``solve`` and ``animate``: a problem solved (or simulated) into its
result folder, and the animation of a saved folder. ``--no-figures`` loads no matplotlib."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ski_ocp import problems
from ski_ocp.app.animate import animate_result_dir
from ski_ocp.app.cli_help import EXIT_FAILED, EXIT_OK, error, say
from ski_ocp.app.figures import save_result
from ski_ocp.app.progress import IterationDisplay
from ski_ocp.app.run import run
from ski_ocp.app.sports import resolve, sport, sport_of
from ski_ocp.errors import InputError, check_interrupt
from ski_ocp.results.store import check_output, git_revision_in_background
from ski_ocp.results.tables import jsonable

# day-to-day runs go where git ignores them; the committed results/ is written on purpose only
# (`ski-ocp report`, or an explicit --out results/NAME)
RUNS = Path("runs")


def _default_out(problem) -> Path:
    return RUNS / problem.name


def _report_solution(args, result):
    s = result.summary
    if args.json:
        print(json.dumps(jsonable(result.brief())))
        return
    if args.quiet:
        return
    lines = [f"problem      {s.get('problem')}", f"status       {s.get('status')}"]
    line = optimised_line(s)
    if line:
        lines.append(line)
    ref = s.get("published_reference") or {}
    for key, label, unit in (("distance_m", "distance", "m"), ("flight_time_s", "flight time", "s"),
                             ("final_speed_mps", "final speed", "m/s")):
        if s.get(key) is not None:
            extra = f"   (paper: {ref[key]} {unit})" if key in ref else ""
            lines.append(f"{label:<12} {s[key]:.3f} {unit}{extra}")
    entry = sport(result.kind)
    simulation = result.task in entry.simulations
    for key, label in (("touch_point", "touched by"), ("objective", "objective"),
                       ("iterations", "iterations"), ("max_interval_defect", "interval defect"),
                       ("max_constraint_drift", "max drift"), ("solve_time_s", "solve time")):
        v = s.get(key)
        if simulation and key in ("objective", "iterations"):
            continue   # a simulation has no solver iterations nor objective
        if simulation and key == "solve_time_s":
            label = "sim. time"
        if v is None:
            continue
        if isinstance(v, dict):
            v = ", ".join(f"{k} {x:.2e}" for k, x in v.items())
        elif isinstance(v, float):
            v = f"{v:.6g}" + (" s" if key.endswith("_s") else "")
        lines.append(f"{label:<12} {v}")
    lines += resolve(entry.summary_lines)(s) if entry.summary_lines else []
    if ref.get("source"):
        lines.append(f"paper        {ref['source']}")
    lines.append(f"written to   {s.get('output')}")
    print("\n".join(lines))


def optimised_line(s) -> str | None:
    """``optimised  QUANTITY VALUE UNIT (sense)``: what the task optimised (its sport names it
    in the summary's ``optimised``), or that it optimised nothing and why."""
    spec = s.get("optimised")
    if not spec:
        return None
    if spec.get("quantity") is None:
        return f"optimised    nothing: {spec.get('why')}"
    value = s
    for part in spec["field"].split("."):
        value = value.get(part) if isinstance(value, dict) else None
    shown = "—" if not isinstance(value, (int, float)) else f"{value:.6g}"
    unit = f" {spec['unit']}" if spec.get("unit") else ""
    return f"optimised    {spec['quantity']}: {shown}{unit} ({spec['sense']})"


def _progress(args):
    """Per-iteration progress on stderr for interactive use; None in scripts."""
    if args.quiet or args.json or not sys.stderr.isatty():
        return None
    return IterationDisplay()


def cmd_run(args) -> int:
    """simulate / solve: same path, the task named in the problem decides."""
    problem, applied = problems.load(args.problem, args.set)
    if args.command == "simulate" and problem.task not in sport_of(problem).simulations:
        raise InputError(f"task '{problem.task}' is an optimisation: use 'ski-ocp solve "
                         f"{args.problem}'")
    # a file with a sweep: block solved alone is its nominal point (`ski-ocp sweep` runs it all)
    out = Path(args.out) if args.out else _default_out(problem)
    check_output(out)   # a folder we may not write is bad input, found before the solve
    git_revision_in_background()   # the result's provenance, found beside the solve
    progress = _progress(args)
    try:
        result = run(problem, progress=progress)
    finally:
        if progress is not None:
            progress.close()
    result.summary["overrides"] = {p: v for p, v in applied}
    check_interrupt()   # an interrupted run writes nothing
    where = save_result(result, out, figures=not args.no_figures,
                        formats=getattr(args, "format", None))
    _report_solution(args, result)
    if not result.success:
        error(f"{problem.name}: {result.summary.get('status')} — result kept apart in {where}")
        return EXIT_FAILED
    return EXIT_OK



def cmd_animate(args) -> int:
    for p in animate_result_dir(args.result_dir, frames=args.frames, dpi=args.dpi,
                                mp4=not args.no_mp4):
        say(args, p)
    return EXIT_OK
