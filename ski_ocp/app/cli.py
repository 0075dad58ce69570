"""``ski-ocp``: solve named optimal-control problems of ski sports from the shell.

Exit codes: 0 solved, 1 the solver did not converge (the failed result is kept apart, in
``<out>.failed/``), 2 bad input (nothing written).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ski_ocp import problems
from ski_ocp.app.bench import run_bench_cli
from ski_ocp.app.figures import plot_result_dir, save_result
from ski_ocp.app.progress import IterationDisplay
from ski_ocp.app.report import make_report
from ski_ocp.app.run import run
from ski_ocp.app.show import resolved_yaml
from ski_ocp.app.sweep import run_sweep_cli
from ski_ocp.errors import InputError, SolverError
from ski_ocp.problems.schema import problem_schema
from ski_ocp.results.tables import jsonable

EXIT_OK, EXIT_FAILED, EXIT_INPUT = 0, 1, 2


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
            problems.load(f)
            _say(args, f"{f}: ok")
        except InputError as err:
            bad += 1
            print(str(err), file=sys.stderr)
    return EXIT_INPUT if bad else EXIT_OK


def cmd_schema(args):
    print(json.dumps(problem_schema(), indent=2))
    return EXIT_OK


def _default_out(problem) -> Path:
    return Path("results") / problem.name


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
    for key, label in (("touch_point", "touched by"), ("objective", "objective"),
                       ("iterations", "iterations"), ("max_interval_defect", "interval defect"),
                       ("max_constraint_drift", "max drift"), ("solve_time_s", "solve time")):
        v = s.get(key)
        if v is None:
            continue
        if isinstance(v, dict):
            v = ", ".join(f"{k} {x:.2e}" for k, x in v.items())
        elif isinstance(v, float):
            v = f"{v:.6g}" + (" s" if key.endswith("_s") else "")
        lines.append(f"{label:<12} {v}")
    if ref.get("source"):
        lines.append(f"seed source  {ref['source']}")
    lines.append(f"written to   {s.get('output')}")
    print("\n".join(lines))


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
    progress = _progress(args)
    try:
        result = run(problem, progress=progress)
    finally:
        if progress is not None:
            progress.close()
    result.summary["overrides"] = {p: v for p, v in applied}
    where = save_result(result, out, figures=not args.no_figures)
    _report_solution(args, result)
    if not result.success:
        _err(f"{problem.name}: {result.summary.get('status')} — result kept apart in {where}")
        return EXIT_FAILED
    return EXIT_OK


def cmd_plot(args):
    d = Path(args.result_dir)
    if not (d / "solution.json").exists():
        raise InputError("not a result folder (no solution.json)", file=d)
    for p in plot_result_dir(d):
        _say(args, p)
    return EXIT_OK


def cmd_report(args):
    path = make_report(Path(args.results), names=args.problems or None,
                       resolve=not args.no_solve, quiet=args.quiet)
    _say(args, f"report written to {path}")
    return EXIT_OK


def cmd_sweep(args):
    return run_sweep_cli(args)


def cmd_bench(args):
    return run_bench_cli(args)


# --------------------------------------------------------------------------- parser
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
    sp.add_argument("--set", action="append", metavar="PATH=VALUE", help="override a field")
    sp.set_defaults(func=cmd_show)

    sp = common(sub.add_parser("validate", help="check problem files"), json_flag=False)
    sp.add_argument("files", nargs="+", metavar="FILE")
    sp.set_defaults(func=cmd_validate)

    sp = sub.add_parser("schema", help="print the JSON Schema of problem files (for editors)")
    sp.set_defaults(func=cmd_schema)

    for name, text in (("simulate", "forward-simulate a problem (e.g. hubbard1989-rigid)"),
                       ("solve", "solve a named optimal-control problem or a YAML file")):
        sp = common(sub.add_parser(name, help=text, description=text))
        sp.add_argument("problem", help="problem name (see 'ski-ocp list') or YAML file")
        sp.add_argument("--set", action="append", metavar="PATH=VALUE",
                        help="override a field, e.g. --set takeoff.vx=24 (repeatable)")
        sp.add_argument("--out", metavar="DIR", help="result folder (default results/NAME)")
        sp.add_argument("--no-figures", action="store_true", help="skip the figures")
        sp.set_defaults(func=cmd_run)

    sp = common(sub.add_parser("plot", help="draw the figures of a saved result folder"),
                json_flag=False)
    sp.add_argument("result_dir", metavar="RESULT_DIR")
    sp.set_defaults(func=cmd_plot)

    sp = common(sub.add_parser("report", help="regenerate results/ and results/REPORT.md"),
                json_flag=False)
    sp.add_argument("problems", nargs="*", help="only these named problems")
    sp.add_argument("--results", default="results", metavar="DIR")
    sp.add_argument("--no-solve", action="store_true",
                    help="rebuild REPORT.md from the result folders already there")
    sp.set_defaults(func=cmd_report)

    sp = common(sub.add_parser("sweep", help="batch sweep over take-off conditions"))
    sp.add_argument("problem", help="problem name or YAML file (with or without a sweep: block)")
    sp.add_argument("--vary", action="append", metavar="PATH=START:STOP:STEP|V1,V2,...",
                    help="a varied field (repeatable: several give a grid)")
    sp.add_argument("--set", action="append", metavar="PATH=VALUE")
    sp.add_argument("--out", metavar="DIR", help="sweep folder (default results/sweeps/NAME)")
    sp.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    sp.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster")
    sp.add_argument("--resume", action="store_true", help="skip points already finished")
    sp.add_argument("--no-figures", action="store_true")
    sp.add_argument("--predictor", choices=["none", "auto", "tangent", "secant", "zeroth-order"],
                    default="auto", help="jumper points: predict from the neighbour along the "
                    "path of the NLP constants, then correct (default auto: secant on a line, "
                    "else tangent; none: Ipopt from the neighbour; docs/CONTINUATION.md)")
    sp.set_defaults(func=cmd_sweep)

    sp = common(sub.add_parser("bench", help="benchmark build/solve time, iterations, memory"),
                json_flag=False)
    sp.add_argument("problems", nargs="*", default=["hubbard1989-optimal"])
    sp.add_argument("--repeat", type=int, default=5)
    sp.add_argument("--json", dest="json_out", metavar="OUT", help="also write JSON here")
    sp.add_argument("--scaling", action="store_true", help="also run the mesh scaling study")
    sp.set_defaults(func=cmd_bench)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as err:
        _err(str(err))
        return EXIT_INPUT
    except SolverError as err:
        _err(str(err))
        return EXIT_FAILED
    except KeyboardInterrupt:
        _err("interrupted")
        return 130


if __name__ == "__main__":
    sys.exit(main())
