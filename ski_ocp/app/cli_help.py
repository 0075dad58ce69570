"""What ``ski-ocp COMMAND --help`` says about each command: a description and examples."""

from __future__ import annotations

import argparse
import sys

from ski_ocp.app.sports import animations_text

EXIT_OK, EXIT_FAILED, EXIT_INPUT = 0, 1, 2
EXIT_INTERRUPT, EXIT_BROKEN_PIPE = 130, 141   # 128 + SIGINT, 128 + SIGPIPE


def say(args, *parts) -> None:
    """Print on stdout unless ``--quiet`` or ``--json``."""
    if not getattr(args, "quiet", False) and not getattr(args, "json", False):
        print(*parts)


def error(message: str) -> None:
    """The command line's one-line error on stderr."""
    print(f"ski-ocp: error: {message}", file=sys.stderr)

_SOLVER_NOTE = """\
The solver is Ipopt with the MUMPS linear solver (solver.linear_solver; others such as ma57
need an HSL library that this CasADi build can load). To see Ipopt's own iteration log:
--set solver.print_level=5. Output goes to runs/NAME unless --out says otherwise (runs/ is
ignored by git; the committed results/ is rewritten only by 'ski-ocp report' or an explicit
--out results/NAME). An --out folder is replaced only if it holds a previous ski_ocp result;
any other non-empty folder or a file is refused (exit 2), never overwritten."""

COMMANDS = {
    "list": ("The named problems shipped with ski_ocp, one line each (name, description).",
             ["ski-ocp list", "ski-ocp list --json"]),
    "show": ("Print a problem as YAML with every default filled in: what will be solved.",
             ["ski-ocp show hubbard1989-optimal",
              "ski-ocp show my-problem.yaml --set takeoff.vx=24"]),
    "validate": ("Check problem files without solving: exit 0 if every file is valid, 2 "
                 "otherwise (one line per bad file on stderr).",
                 ["ski-ocp validate my-problem.yaml", "ski-ocp validate problems/*.yaml"]),
    "schema": ("Print the JSON Schema of problem files, for editors and validators.",
               ["ski-ocp schema > ski_ocp.schema.json"]),
    "simulate": ("Forward-simulate a problem whose task is a simulation (a rigid flight, a "
                 "stroke replay) and write its result folder to runs/NAME "
                 "(or --out). Optimisation problems are 'ski-ocp solve'.",
                 ["ski-ocp simulate hubbard1989-rigid",
                  "ski-ocp simulate skate-stroke-replay --out runs/replay --json"]),
    "solve": ("Solve a named optimal-control problem or a YAML problem file and write its "
              "result folder (solution.json, trajectory.csv, tables, figures). Exit 0 solved, "
              "1 the solver did not converge (the result goes to <out>.failed/), 2 bad input."
              "\n\n" + _SOLVER_NOTE,
              ["ski-ocp solve hubbard1989-optimal",
               "ski-ocp solve nykanen1988-optimal --set takeoff.vy=-1.5 --out runs/my-run",
               "ski-ocp solve my-problem.yaml --json --no-figures",
               "ski-ocp solve hubbard1989-optimal --set solver.print_level=5"]),
    "plot": ("Draw (again) the figures of a saved result folder, or of a sweep folder from its "
             "point files (no solving).",
             ["ski-ocp plot runs/hubbard1989-optimal",
              "ski-ocp plot results/skate-push-max-distance --format png,svg",
              "ski-ocp plot results/sweeps/sweep-skate-v0"]),
    "animate": ("Animate a saved result folder, as its sport draws it: {animations}; an MP4 "
                "beside it when ffmpeg is installed.",
                ["ski-ocp animate runs/hubbard1989-optimal",
                 "ski-ocp animate results/skate-push-max-distance --frames 60 --no-mp4"]),
    "report": ("Solve every named problem into the results folder and write REPORT.md there "
               "(this is what rewrites the committed results/).",
               ["ski-ocp report", "ski-ocp report --no-solve",
                "ski-ocp report hubbard1989-optimal --results /tmp/results"]),
    "sweep": ("Solve a problem over a grid of field values, each point warm-started from its "
              "neighbour; finished points are kept as they complete, so a sweep stopped by "
              "Ctrl-C or a crash continues with --resume. Exit 0 all points solved, 1 some "
              "failed, 2 bad input.\n\n" + _SOLVER_NOTE.replace("runs/NAME", "runs/sweeps/NAME"),
              ["ski-ocp sweep sweep-takeoff-vx",
               "ski-ocp sweep hubbard1989-optimal --vary takeoff.vx=22:26:0.5 "
               "--vary takeoff.vy=-2:0:0.5 --workers 2",
               "ski-ocp sweep sweep-takeoff-vx --resume",
               "ski-ocp sweep sweep-takeoff-vx --scheduler tcp://host:8786"]),
    "study": ("A study made of a sweep of a generated problem. hill-safety HILL: the whole "
              "jump with the landing on a shipped hill or a hill file over in-run speeds (the "
              "hill's v0 - 1.5 ... + 1.5 m/s by 0.5) and uniform winds (-2, 0, +2 m/s), each "
              "the optimal jump; a table and a figure of the landing distance against the "
              "equivalent fall height and the peak landing force, with K, HS and the EFH "
              "lines, naming the conditions that land beyond HS or above an EFH of 1.5 m.",
              ["ski-ocp study hill-safety innsbruck-hs130",
               "ski-ocp study hill-safety my-hill.yaml --out runs/my-hill-safety"]),
    "bench": ("Time building and solving named problems, each repetition in a fresh process, "
              "and the start-up (--help, list, import ski_ocp, the stages of an end-to-end "
              "solve), and update their sections of results/BENCH.md and results/bench.json "
              "(other sections of BENCH.md are kept); --memory: the peak memory of every "
              "named problem, each solved once in a fresh process.",
              ["ski-ocp bench", "ski-ocp bench --repeat 5 --scaling",
               "ski-ocp bench --startup-only --repeat 7",
               "ski-ocp bench --memory", "ski-ocp bench --memory hubbard1989-optimal squat-jump",
               "ski-ocp bench hubbard1989-optimal skate-push-max-distance --repeat 3"]),
}


def describe(name: str, parser: argparse.ArgumentParser) -> None:
    """Give a subcommand's parser its description and an ``examples:`` epilog."""
    if name not in COMMANDS:
        return
    text, examples = COMMANDS[name]
    parser.description = text.replace("{animations}", animations_text())
    parser.epilog = "examples:\n" + "\n".join(f"  {e}" for e in examples)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
