"""``ski-ocp``: solve named optimal-control problems of ski sports from the shell.

Exit codes: 0 solved, 1 the solver did not converge (the failed result is kept apart, in
``<out>.failed/``), 2 bad input (nothing written).
"""

from __future__ import annotations

import argparse
import atexit
import json
import os
import re
import sys

from ski_ocp.app.cli_help import (
    EXIT_BROKEN_PIPE,
    EXIT_FAILED,
    EXIT_INPUT,
    EXIT_INTERRUPT,
    EXIT_OK,
    describe,
    error,
)
from ski_ocp.app.sports import animations_text, resolve, study_names
from ski_ocp.errors import InputError, SolverError, interrupts_caught
from ski_ocp.results import FORMATS

__all__ = ["main", "entry", "parser", "COMMANDS", "EXIT_OK", "EXIT_FAILED", "EXIT_INPUT"]

# each command's function, ``(args) -> exit code``, imported when the command runs: the parser
# and ``--help`` load none of them (nor numpy, CasADi, pydantic, matplotlib)
COMMANDS = {
    "list": "ski_ocp.app.cli_problems:cmd_list",
    "show": "ski_ocp.app.cli_problems:cmd_show",
    "validate": "ski_ocp.app.cli_problems:cmd_validate",
    "schema": "ski_ocp.app.cli_problems:cmd_schema",
    "simulate": "ski_ocp.app.cli_results:cmd_run",
    "solve": "ski_ocp.app.cli_results:cmd_run",
    "plot": "ski_ocp.app.sweep.replot:run_plot_cli",
    "animate": "ski_ocp.app.cli_results:cmd_animate",
    "report": "ski_ocp.app.report.build:run_report_cli",
    "sweep": "ski_ocp.app.sweep.run:run_sweep_cli",
    "study": "ski_ocp.app.cli_study:cmd_study",
    "bench": "ski_ocp.app.bench.command:run_bench_cli",
}
# the module whose background JIT compilers ``main`` waits for (only if a command loaded it)
JIT_MODULE = "ski_ocp.ocp.jit"
# the environment the console script starts its numerical libraries in, unless the user set it:
# one BLAS thread. numpy's bundled OpenBLAS otherwise starts a thread pool as it is imported
# (65-80 ms of every command that loads numpy on the 2-core benchmark machine,
# docs/BENCH.md), and the linear algebra of a command is small dense blocks (MUMPS's fronts
# inside Ipopt, numpy on a few states), the same numbers with one thread or more
PROCESS_ENVIRONMENT = {"OPENBLAS_NUM_THREADS": "1"}


class _Parser(argparse.ArgumentParser):
    def format_help(self):
        # texts shared with docstrings are reStructuredText: ``x`` reads as x in a terminal
        return re.sub(r"``([^`]*)``", r"\1", super().format_help())

    def error(self, message):  # argparse's own usage errors are input errors: exit 2
        self.print_usage(sys.stderr)
        print(f"ski-ocp: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_INPUT)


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
    sp.set_defaults(func=COMMANDS["list"])

    sp = sub.add_parser("show", help="print a problem with every default filled in (YAML)")
    sp.add_argument("problem", help="problem name or YAML file")
    sp.add_argument("--set", action="append", metavar="PATH=VALUE",
                    help="override a field, e.g. --set takeoff.vx=24 (repeatable)")
    sp.set_defaults(func=COMMANDS["show"])

    sp = common(sub.add_parser("validate", help="check problem files"), json_flag=False)
    sp.add_argument("files", nargs="+", metavar="FILE", help="problem files (YAML) or names")
    sp.set_defaults(func=COMMANDS["validate"])

    sp = sub.add_parser("schema", help="print the JSON Schema of problem files (for editors)",
                        description="Print the JSON Schema of what a problem file may contain "
                        "('extends:' included, fields optional where a parent supplies them).",
                        epilog="example: ski-ocp schema > ski_ocp_problem.schema.json")
    sp.add_argument("--resolved", action="store_true",
                    help="the schema of the fully resolved problem ('ski-ocp show' output)")
    sp.set_defaults(func=COMMANDS["schema"])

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
        sp.set_defaults(func=COMMANDS[name])

    sp = common(sub.add_parser("plot", help="draw the figures of a saved result folder"),
                json_flag=False)
    sp.add_argument("result_dir", metavar="RESULT_DIR",
                    help="a result folder, or a sweep folder (summary.csv and points/)")
    sp.add_argument("--format", type=_formats, metavar="FMT", help=FORMAT_HELP)
    sp.add_argument("--problem", metavar="NAME",
                    help="a sweep folder's problem (default: the folder's name)")
    sp.set_defaults(func=COMMANDS["plot"])

    text = (f"write an animation of a saved result: {animations_text()}; an MP4 too when "
            "ffmpeg is installed")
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
    sp.set_defaults(func=COMMANDS["animate"])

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
    sp.set_defaults(func=COMMANDS["report"])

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
                    default="auto", help="chains that predict (optimal flights, whole "
                    "jumps): from the neighbour along the path of the NLP constants, then "
                    "correct (default "
                    "auto: secant on a line, else tangent; none: Ipopt from the neighbour; "
                    "docs/CONTINUATION.md)")
    sp.add_argument("--corrector", choices=["newton", "ipopt"], default=None,
                    help="how a predicted point is corrected: newton (Newton's method on the "
                    "KKT equations of the neighbour's active set, Ipopt where not accepted) or "
                    "ipopt (default: the problem's sweep.corrector, newton)")
    sp.set_defaults(func=COMMANDS["sweep"])

    sp = common(sub.add_parser("study", help="a study over a generated sweep: "
                               + ", ".join(study_names())))
    sp.add_argument("study", choices=study_names(), help="the study")
    sp.add_argument("subject", help="what it studies: hill-safety, a shipped hill's name "
                    "(innsbruck-hs130) or a hill file (YAML)")
    sp.add_argument("--set", action="append", metavar="PATH=VALUE",
                    help="override a field at every point, e.g. --set transcription.intervals=30")
    sp.add_argument("--out", metavar="DIR",
                    help="sweep folder (default runs/sweeps/NAME, the study's problem's name)")
    sp.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    sp.add_argument("--resume", action="store_true", help="skip points already finished")
    sp.add_argument("--no-figures", action="store_true", help="skip the sweep's figures")
    sp.add_argument("--format", type=_formats, metavar="FMT", help=FORMAT_HELP)
    sp.set_defaults(func=COMMANDS["study"])

    sp = common(sub.add_parser("bench", help="benchmark build/solve time, iterations, memory"),
                json_flag=False)
    sp.add_argument("problems", nargs="*", default=None,
                    help="named problems or files (default hubbard1989-optimal; with "
                    "--memory every named problem)")
    sp.add_argument("--repeat", type=int, default=5,
                    help="timed repetitions per problem, each a fresh process (default 5)")
    sp.add_argument("--json", dest="json_out", metavar="OUT", help="also write JSON here")
    sp.add_argument("--scaling", action="store_true", help="also run the mesh scaling study")
    sp.add_argument("--startup-only", action="store_true",
                    help="only the start-up section: --help, list, import ski_ocp and the "
                    "stages of a --no-figures solve of the first problem")
    sp.add_argument("--memory", action="store_true",
                    help="only the memory section: the peak resident memory of each problem "
                    "(every named problem by default) solved once with --no-figures, each in "
                    "a fresh process; flags those above 500 MiB (whole jumps take minutes)")
    sp.set_defaults(func=COMMANDS["bench"])
    for name, command in sub.choices.items():
        describe(name, command)
    return p


def _json_error(args, message, code):
    """With --json, stdout carries a JSON object even when the command fails."""
    if getattr(args, "json", False) is True:
        print(json.dumps({"error": message, "exit_code": code}))


def _jit_builds() -> tuple:
    """The background JIT builds already running when a command starts (a process that runs
    several commands, e.g. through the API or tests: each waits only for its own)."""
    jit = sys.modules.get(JIT_MODULE)
    return () if jit is None else jit.background_builds()


def _finish_jit(args, wait: bool, earlier: tuple = ()) -> None:
    """Wait for (``wait``) or stop the JIT compilers a command started in the background; a
    command that never loaded the JIT module started none, and builds of earlier commands
    (``earlier``) are not this command's."""
    jit = sys.modules.get(JIT_MODULE)
    if jit is None:
        return

    def note():
        if not getattr(args, "quiet", False):
            print("ski-ocp: JIT: finishing the compiled NLP library for later runs (first run "
                  "only; Ctrl-C skips it)", file=sys.stderr)
    if wait:
        jit.finish_background(wait=True, on_wait=note, skip=earlier)
    else:
        jit.finish_background(wait=False, skip=earlier)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    earlier = _jit_builds()
    try:
        with interrupts_caught():
            try:
                code = resolve(args.func)(args)
                _finish_jit(args, wait=True, earlier=earlier)
                return code
            finally:
                # after an error or Ctrl-C: none of its own left
                _finish_jit(args, wait=False, earlier=earlier)
    except InputError as err:
        error(str(err))
        _json_error(args, str(err), EXIT_INPUT)
        return EXIT_INPUT
    except SolverError as err:
        error(str(err))
        _json_error(args, str(err), EXIT_FAILED)
        return EXIT_FAILED
    except KeyboardInterrupt as exc:
        code = getattr(exc, "exit_code", EXIT_INTERRUPT)
        error("interrupted" + (f" ({exc})" if str(exc) else ""))
        return code
    except BrokenPipeError:
        # the reader went away (`ski-ocp list --json | head`): stop quietly, as `cat` does
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return EXIT_BROKEN_PIPE


def entry() -> None:
    """The ``ski-ocp`` console script and ``python -m ski_ocp``: :func:`main`, then the exit
    handlers, the streams flushed, and an exit that skips tearing the interpreter down (the
    destructors of CasADi's graphs take longer than many a command; every file is closed and
    every child process waited for by then). The numerical libraries start in
    :data:`PROCESS_ENVIRONMENT` where the user's environment does not say otherwise."""
    for key, value in PROCESS_ENVIRONMENT.items():
        os.environ.setdefault(key, value)
    fast_exit(main())


def fast_exit(code: int) -> None:
    """Run the exit handlers, flush stdout and stderr, and end the process with ``code``
    without the interpreter's teardown."""
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):   # a closed pipe or stream: nothing more to say
            pass
    os._exit(code)


if __name__ == "__main__":
    entry()
