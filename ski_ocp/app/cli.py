"""``ski-ocp``: solve named optimal-control problems of ski sports from the shell.

Exit codes: 0 solved, 1 the solver did not converge (the failed result is kept apart, in
``<out>.failed/``), 2 bad input (nothing written).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ski_ocp import problems
from ski_ocp.app.animate import animate_result_dir
from ski_ocp.app.bench import run_bench_cli
from ski_ocp.app.cli_help import describe
from ski_ocp.app.figures import plot_result_dir, save_result
from ski_ocp.app.progress import IterationDisplay
from ski_ocp.app.report import make_report
from ski_ocp.app.run import check, run
from ski_ocp.app.show import resolved_yaml
from ski_ocp.app.sweep import run_sweep_cli
from ski_ocp.app.sweep_replot import is_sweep_dir, replot_sweep
from ski_ocp.errors import InputError, SolverError, check_interrupt, interrupts_caught
from ski_ocp.ocp import jit
from ski_ocp.problems.schema import problem_file_schema, problem_schema
from ski_ocp.results.figures import FORMATS
from ski_ocp.results.store import check_output
from ski_ocp.results.tables import jsonable

EXIT_OK, EXIT_FAILED, EXIT_INPUT = 0, 1, 2
EXIT_INTERRUPT, EXIT_BROKEN_PIPE = 130, 141   # 128 + SIGINT, 128 + SIGPIPE


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors are input errors: exit 2
        self.print_usage(sys.stderr)
        print(f"ski-ocp: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_INPUT)


def _say(args, *parts):
    if not getattr(args, "quiet", False) and not getattr(args, "json", False):
        print(*parts)


def _err(message):
    print(f"ski-ocp: error: {message}", file=sys.stderr)


# --------------------------------------------------------------------------- commands
def cmd_list(args):
    rows = []
    for name, path in problems.named_problems().items():
        try:
            data, _, _ = problems.load_raw(path)
            desc = data.get("description", "")
        except InputError as err:
            desc = f"(invalid: {err})"
        rows.append((name, desc))
    if args.json:
        print(json.dumps([{"name": n, "description": d} for n, d in rows]))
        return EXIT_OK
    width = max(len(n) for n, _ in rows)
    for n, d in rows:
        print(f"{n:<{width}}  {d}")
    return EXIT_OK


def cmd_show(args):
    problem, _ = problems.load(args.problem, args.set)
    print(resolved_yaml(problem), end="")
    return EXIT_OK


def cmd_validate(args):
    bad = 0
    for f in args.files:
        try:
            problem, _ = problems.load(f)
            try:
                check(problem)
            except InputError as err:
                if err.file is not None:
                    raise
                raise InputError(err.message, file=f, field=err.field) from None
            _say(args, f"{f}: ok")
        except InputError as err:
            bad += 1
            print(str(err), file=sys.stderr)
    return EXIT_INPUT if bad else EXIT_OK


def cmd_schema(args):
    schema = problem_schema() if args.resolved else problem_file_schema()
    print(json.dumps(schema, indent=2))
    return EXIT_OK


# day-to-day runs go where git ignores them; the committed results/ is written on purpose only
# (`ski-ocp report`, or an explicit --out results/NAME)
RUNS = Path("runs")


def _default_out(problem) -> Path:
    return RUNS / problem.name


def _report_solution(args, result):
    s = result.summary
    if args.json:
        print(json.dumps(_clean(result.brief())))
        return
    if args.quiet:
        return
    lines = [f"problem      {s.get('problem')}", f"status       {s.get('status')}"]
    ref = s.get("seed_reference") or {}
    for key, label, unit in (("distance_m", "distance", "m"), ("flight_time_s", "flight time", "s"),
                             ("final_speed_mps", "final speed", "m/s")):
        if s.get(key) is not None:
            extra = f"   (seed: {ref[key]} {unit})" if key in ref else ""
            lines.append(f"{label:<12} {s[key]:.3f} {unit}{extra}")
    simulation = result.task in ("simulate", "replay")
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
    lines += _wind_lines(s)
    if ref.get("source"):
        lines.append(f"seed source  {ref['source']}")
    lines.append(f"written to   {s.get('output')}")
    print("\n".join(lines))


def _wind_lines(s) -> list[str]:
    """The FIS view of a jumper result's wind: TWG, hill size, compensation."""
    if "wind_measurements" not in s:
        return []
    twg, hs, dw = (s.get(k) for k in ("wind_tangential_mean_mps", "hill_size_m",
                                      "fis_wind_compensation_m"))
    passed = sum(1 for m in s["wind_measurements"] if m.get("passed"))
    return ["wind TWG     " + ("—" if twg is None else f"{twg:+.3f} m/s")
            + f" (tangential, mean of {passed}/{len(s['wind_measurements'])} positions passed)",
            "hill size    " + ("— (none for this profile)" if hs is None else f"{hs:.2f} m"),
            "FIS wind     " + ("—" if dw is None else f"{dw:+.3f} m (compensation added "
                                                       "to the distance)")]


def _clean(obj):
    return jsonable(obj)


def _progress(args):
    """Per-iteration progress on stderr for interactive use; None in scripts."""
    if args.quiet or args.json or not sys.stderr.isatty():
        return None
    return IterationDisplay()


def cmd_run(args):
    """simulate / solve: same path, the task named in the problem decides."""
    problem, applied = problems.load(args.problem, args.set)
    if args.command == "simulate" and problem.task not in ("simulate", "replay"):
        raise InputError(f"task '{problem.task}' is an optimisation: use 'ski-ocp solve "
                         f"{args.problem}'")
    # a file with a sweep: block solved alone is its nominal point (`ski-ocp sweep` runs it all)
    out = Path(args.out) if args.out else _default_out(problem)
    check_output(out)   # a folder we may not write is bad input, found before the solve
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
        _err(f"{problem.name}: {result.summary.get('status')} — result kept apart in {where}")
        return EXIT_FAILED
    return EXIT_OK


def cmd_plot(args):
    d = Path(args.result_dir)
    if not (d / "solution.json").exists() and is_sweep_dir(d):
        for p in replot_sweep(d, args.problem, formats=args.format):
            _say(args, p)
        return EXIT_OK
    if not (d / "solution.json").exists():
        raise InputError("not a result folder (no solution.json)", file=d)
    for p in plot_result_dir(d, formats=args.format):
        _say(args, p)
    return EXIT_OK


def cmd_animate(args):
    for p in animate_result_dir(args.result_dir, frames=args.frames, dpi=args.dpi,
                                mp4=not args.no_mp4):
        _say(args, p)
    return EXIT_OK


def cmd_report(args):
    if Path(args.results).exists() and not Path(args.results).is_dir():
        raise InputError("is not a folder", file=args.results, field="--results")
    path = make_report(Path(args.results), names=args.problems or None,
                       resolve=not args.no_solve, quiet=args.quiet, formats=args.format,
                       animate=not args.no_animations)
    _say(args, f"report written to {path}")
    return EXIT_OK


def cmd_sweep(args):
    return run_sweep_cli(args)


def cmd_bench(args):
    return run_bench_cli(args)


# --------------------------------------------------------------------------- parser
def _formats(text):
    """``--format svg`` or ``png,svg``: the figure formats, each one of FORMATS."""
    out = [f.strip().lower().lstrip(".") for f in text.split(",") if f.strip()]
    bad = [f for f in out if f not in FORMATS]
    if not out or bad:
        raise argparse.ArgumentTypeError(f"must be one or more of {', '.join(FORMATS)} "
                                         f"separated by commas, got {text!r}")
    return tuple(dict.fromkeys(out))


FORMAT_HELP = ("figure file format(s): png (default), svg, pdf, or several separated by "
               "commas, e.g. png,svg (each figure is written once per format)")


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ski-ocp", description=__doc__.splitlines()[0],
                epilog="Exit codes: 0 solved, 1 solver did not converge, 2 bad input.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    def common(sp, json_flag=True):
        sp.add_argument("--quiet", "-q", action="store_true", help="print nothing but errors")
        if json_flag:
            sp.add_argument("--json", action="store_true",
                            help="print one JSON object on stdout")
        return sp

    sp = common(sub.add_parser("list", help="named problems with one-line descriptions"))
    sp.set_defaults(func=cmd_list)

    sp = sub.add_parser("show", help="print a problem with every default filled in (YAML)")
    sp.add_argument("problem", help="problem name or YAML file")
    sp.add_argument("--set", action="append", metavar="PATH=VALUE",
                    help="override a field, e.g. --set takeoff.vx=24 (repeatable)")
    sp.set_defaults(func=cmd_show)

    sp = common(sub.add_parser("validate", help="check problem files"), json_flag=False)
    sp.add_argument("files", nargs="+", metavar="FILE", help="problem files (YAML) or names")
    sp.set_defaults(func=cmd_validate)

    sp = sub.add_parser("schema", help="print the JSON Schema of problem files (for editors)",
                        description="Print the JSON Schema of what a problem file may contain "
                        "('extends:' included, fields optional where a parent supplies them).",
                        epilog="example: ski-ocp schema > ski_ocp_problem.schema.json")
    sp.add_argument("--resolved", action="store_true",
                    help="the schema of the fully resolved problem ('ski-ocp show' output)")
    sp.set_defaults(func=cmd_schema)

    for name, text in (("simulate", "forward-simulate a problem (e.g. hubbard1989-rigid)"),
                       ("solve", "solve a named optimal-control problem or a YAML file")):
        sp = common(sub.add_parser(name, help=text, description=text))
        sp.add_argument("problem", help="problem name (see 'ski-ocp list') or YAML file")
        sp.add_argument("--set", action="append", metavar="PATH=VALUE",
                        help="override a field, e.g. --set takeoff.vx=24 (repeatable)")
        sp.add_argument("--out", metavar="DIR", help="result folder (default runs/NAME)")
        sp.add_argument("--no-figures", action="store_true",
                        help="write the result folder without drawing its figures")
        sp.add_argument("--format", type=_formats, metavar="FMT", help=FORMAT_HELP)
        sp.set_defaults(func=cmd_run)

    sp = common(sub.add_parser("plot", help="draw the figures of a saved result folder"),
                json_flag=False)
    sp.add_argument("result_dir", metavar="RESULT_DIR",
                    help="a result folder, or a sweep folder (summary.csv and points/)")
    sp.add_argument("--format", type=_formats, metavar="FMT", help=FORMAT_HELP)
    sp.add_argument("--problem", metavar="NAME",
                    help="a sweep folder's problem (default: the folder's name)")
    sp.set_defaults(func=cmd_plot)

    text = ("write an animation of a saved result: the jumper's stick figure flying over the "
            "hill at true scale (flight.gif), or the skier's stroke in top and side view "
            "(stroke.gif); an MP4 too when ffmpeg is installed")
    sp = common(sub.add_parser("animate", help="animate a saved result folder (GIF, MP4)",
                               description=text,
                               epilog="example: ski-ocp animate results/hubbard1989-optimal"),
                json_flag=False)
    sp.add_argument("result_dir", metavar="RESULT_DIR", help="a folder written by solve")
    sp.add_argument("--frames", type=int, default=80,
                    help="frames, evenly spaced in time (default 80; 2-400)")
    sp.add_argument("--dpi", type=int, default=80,
                    help="resolution in dots per inch (default 80: 640 pixels wide)")
    sp.add_argument("--no-mp4", action="store_true", help="GIF only, even with ffmpeg")
    sp.set_defaults(func=cmd_animate)

    sp = common(sub.add_parser("report", help="regenerate results/ and results/REPORT.md"),
                json_flag=False)
    sp.add_argument("problems", nargs="*", help="only these named problems")
    sp.add_argument("--results", default="results", metavar="DIR",
                    help="the folder of result folders and REPORT.md (default results)")
    sp.add_argument("--no-solve", action="store_true",
                    help="rebuild REPORT.md from the result folders already there")
    sp.add_argument("--format", type=_formats, metavar="FMT", help=FORMAT_HELP)
    sp.add_argument("--no-animations", action="store_true",
                    help="do not (re)write the headline problems' animations")
    sp.set_defaults(func=cmd_report)

    sp = common(sub.add_parser("sweep", help="batch sweep over take-off conditions"))
    sp.add_argument("problem", help="problem name or YAML file (with or without a sweep: block)")
    sp.add_argument("--vary", action="append", metavar="PATH=START:STOP:STEP|V1,V2,...",
                    help="a varied field (repeatable: several give a grid)")
    sp.add_argument("--set", action="append", metavar="PATH=VALUE",
                    help="override a field at every point, e.g. --set transcription.intervals=30")
    sp.add_argument("--out", metavar="DIR", help="sweep folder (default runs/sweeps/NAME)")
    sp.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    sp.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster")
    sp.add_argument("--resume", action="store_true", help="skip points already finished")
    sp.add_argument("--no-figures", action="store_true", help="skip the sweep's figures")
    sp.add_argument("--format", type=_formats, metavar="FMT", help=FORMAT_HELP)
    sp.add_argument("--predictor", choices=["none", "auto", "tangent", "secant", "zeroth-order"],
                    default="auto", help="jumper points: predict from the neighbour along the "
                    "path of the NLP constants, then correct (default auto: secant on a line, "
                    "else tangent; none: Ipopt from the neighbour; docs/CONTINUATION.md)")
    sp.set_defaults(func=cmd_sweep)

    sp = common(sub.add_parser("bench", help="benchmark build/solve time, iterations, memory"),
                json_flag=False)
    sp.add_argument("problems", nargs="*", default=["hubbard1989-optimal"],
                    help="named problems or files (default hubbard1989-optimal)")
    sp.add_argument("--repeat", type=int, default=5,
                    help="timed repetitions per problem, each a fresh process (default 5)")
    sp.add_argument("--json", dest="json_out", metavar="OUT", help="also write JSON here")
    sp.add_argument("--scaling", action="store_true", help="also run the mesh scaling study")
    sp.set_defaults(func=cmd_bench)
    for name, command in sub.choices.items():
        describe(name, command)
    return p


def _json_error(args, message, code):
    """With --json, stdout carries a JSON object even when the command fails."""
    if getattr(args, "json", False) is True:
        print(json.dumps({"error": message, "exit_code": code}))


def _finish_jit(args):
    def note():
        if not getattr(args, "quiet", False):
            print("ski-ocp: JIT: finishing the compiled NLP library for later runs (first run "
                  "only; Ctrl-C skips it)", file=sys.stderr)
    jit.finish_background(wait=True, on_wait=note)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        with interrupts_caught():
            try:
                code = args.func(args)
                _finish_jit(args)
                return code
            finally:
                jit.finish_background(wait=False)   # after an error or Ctrl-C: none left
    except InputError as err:
        _err(str(err))
        _json_error(args, str(err), EXIT_INPUT)
        return EXIT_INPUT
    except SolverError as err:
        _err(str(err))
        _json_error(args, str(err), EXIT_FAILED)
        return EXIT_FAILED
    except KeyboardInterrupt as exc:
        code = getattr(exc, "exit_code", EXIT_INTERRUPT)
        _err("interrupted" + (f" ({exc})" if str(exc) else ""))
        return code
    except BrokenPipeError:
        # the reader went away (`ski-ocp list --json | head`): stop quietly, as `cat` does
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
