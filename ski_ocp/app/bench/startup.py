"""Start-up time: what ``ski-ocp --help``, ``ski-ocp list`` and ``import ski_ocp`` cost in a
fresh interpreter, and where the time of an end-to-end ``ski-ocp solve NAME --no-figures``
goes (``ski-ocp bench``, section ``startup`` of ``results/BENCH.md``).

Every measurement is a fresh process, timed by the parent from just before it is started to
its exit (wall clock). The solve's parts are read in the child, which runs what
``ski-ocp solve`` runs (``python -m ski_ocp.app.bench.startup --worker JSON``), with time
stamps (``time.time()``, shared with the parent) between the stages:

- interpreter and imports: process start to the end of this module's imports, which are those
  of the ``solve`` command (the command line, problem validation, result folders);
- problem loading: YAML, ``extends:``, the schema (pydantic, imported here), validation;
- the sport's task modules: importing the task the sport registers (the model, the OCP, the
  engine, CasADi);
- build: the NLP (canonical form, interval functions, derivatives, the solver object), the JIT
  library load excluded;
- JIT load: loading the compiled interval functions (``casadi.external``), warm cache;
- Ipopt: the solve itself (``solve_time_s``);
- the rest of the task: initial guess, result tables, accuracy checks;
- writing: the result folder;
- exit: the end of the child to its exit (background JIT compilers of a first run, the exit
  handlers; the teardown of the interpreter is skipped, as by the console script).
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi

from ski_ocp import problems
from ski_ocp.app.bench.memory import run_worker
from ski_ocp.app.cli import PROCESS_ENVIRONMENT, fast_exit
from ski_ocp.app.figures import save_result
from ski_ocp.app.sports import sport_of
from ski_ocp.ocp import jit

# (key, label) of the stages of an end-to-end solve, in order
STAGES = (("imports_s", "interpreter and imports"), ("loading_s", "problem loading"),
          ("task_import_s", "the sport's task modules"), ("build_s", "build (NLP, solver)"),
          ("jit_load_s", "JIT load"), ("ipopt_s", "Ipopt"),
          ("task_rest_s", "rest of the task (guess, tables, checks)"),
          ("writing_s", "writing the folder"), ("exit_s", "exit"))


def _timed_casadi_external():
    """Wrap ``casadi.external`` so that the time spent loading compiled libraries is counted
    (measurement only: the functions returned are casadi's own)."""
    spent = [0.0]
    original = casadi.external

    def external(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t0
    casadi.external = external
    return spent


def _worker(spec: dict) -> dict:
    """The stages of ``ski-ocp solve NAME --no-figures --out OUT`` in this fresh process."""
    marks = {"imported": time.time()}
    cpu = {"imported": time.process_time()}      # CPU time of this process at the same marks
    problem, _ = problems.load(spec["problem"], list(spec.get("set", [])))
    marks["loaded"] = time.time()
    cpu["loaded"] = time.process_time()
    task = sport_of(problem).task(problem.task)
    marks["task_imported"] = time.time()
    cpu["task_imported"] = time.process_time()
    jit_spent = _timed_casadi_external()
    result = task(problem, None)
    marks["solved"] = time.time()
    cpu["solved"] = time.process_time()
    save_result(result, spec["out"], figures=False)
    marks["written"] = time.time()
    cpu["written"] = time.process_time()
    jit.finish_background(wait=True)   # as the command does: a first run's compilers finish
    s = result.summary
    build = float(s.get("build_time_s") or 0.0)
    ipopt = float(s.get("solve_time_s") or 0.0)
    jit_load = min(jit_spent[0], build)
    return {"marks": marks, "success": bool(result.success), "build_s": build - jit_load,
            "jit_load_s": jit_load, "ipopt_s": ipopt,
            "task_rest_s": marks["solved"] - marks["task_imported"] - build - ipopt,
            "solver_peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            # CPU seconds by stage: what a shared machine's waiting does not inflate
            "cpu_s": {"imports": cpu["imported"], "loading": cpu["loaded"] - cpu["imported"],
                      "task": cpu["solved"] - cpu["loaded"],
                      "writing": cpu["written"] - cpu["solved"]}}


def _env(bytecode: str | None = None) -> dict:
    """This environment with this copy of ski_ocp first on the path and the console script's
    defaults (``cli.PROCESS_ENVIRONMENT``, the children being timed as ``ski-ocp`` runs); with
    ``bytecode`` (a folder), compiled modules are cached there, as after an installation, even
    where ``PYTHONDONTWRITEBYTECODE`` is set (which would make every run compile ski_ocp
    again)."""
    env = {**PROCESS_ENVIRONMENT, **os.environ}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2]) + os.pathsep + env.get(
        "PYTHONPATH", "")
    if bytecode is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = bytecode
    return env


def _wall(argv, cwd, bytecode=None) -> float:
    """Wall time [s] of a fresh process, start to exit; raises if it fails."""
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=cwd,
                   env=_env(bytecode), check=True)
    return time.perf_counter() - t0


def solve_stages(name: str, sets=(), cwd=None, bytecode=None) -> dict:
    """One end-to-end solve in a fresh process, split into :data:`STAGES` [s] (``bytecode``:
    a folder for compiled modules, see :func:`_env`)."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = {"problem": name, "set": list(sets), "out": str(Path(tmp) / "out")}
        launched = time.time()
        status, usage, lines, _ = run_worker("ski_ocp.app.bench.startup", spec,
                                             _env(bytecode), cwd or tmp)
        ended = time.time()
        if os.waitstatus_to_exitcode(status) != 0:
            raise subprocess.CalledProcessError(
                os.waitstatus_to_exitcode(status),
                [sys.executable, "-m", "ski_ocp.app.bench.startup", "--worker"])
    out = json.loads(lines[-1])
    out["peak_rss_mib"] = usage.ru_maxrss / 1024.0
    out["cpu_total_s"] = usage.ru_utime + usage.ru_stime
    m = out.pop("marks")
    out.update(imports_s=m["imported"] - launched, loading_s=m["loaded"] - m["imported"],
               task_import_s=m["task_imported"] - m["loaded"],
               writing_s=m["written"] - m["solved"], exit_s=ended - m["written"],
               total_s=ended - launched)
    return out


# the split of an end-to-end solve that ``ski-ocp bench`` prints per problem: (column, label,
# the stages of STAGES it adds up)
SPLIT = (("import", "the interpreter and the imports, the sport's task modules included",
          ("imports_s", "task_import_s")),
         ("load", "the problem file read and validated", ("loading_s",)),
         ("build", "the NLP and its solver (the JIT library loaded)", ("build_s", "jit_load_s")),
         ("solve", "Ipopt", ("ipopt_s",)),
         ("check", "the rest of the task: guess, accuracy checks, tables", ("task_rest_s",)),
         ("write", "the result folder written, and the exit", ("writing_s", "exit_s")))


def split(run: dict) -> dict:
    """One :func:`solve_stages` run as the :data:`SPLIT` columns [s]."""
    return {key: sum(float(run.get(k) or 0.0) for k in keys) for key, _, keys in SPLIT}


def _median(values) -> float:
    return float(statistics.median(values))


def startup_report(name: str = "hubbard1989-optimal", repeat: int = 5, sets=(),
                   quiet: bool = True) -> dict:
    """Medians over ``repeat`` fresh processes: bare ``python``, ``import ski_ocp``,
    ``ski-ocp --help``, ``ski-ocp list``, and the stages of a ``--no-figures`` solve of
    ``name`` (the JIT cache warmed by one solve first)."""
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, file=sys.stderr, flush=True))
    py = sys.executable
    commands = {"python": [py, "-c", "pass"], "import ski_ocp": [py, "-c", "import ski_ocp"],
                "ski-ocp --help": [py, "-m", "ski_ocp", "--help"],
                "ski-ocp list": [py, "-m", "ski_ocp", "list"]}
    with tempfile.TemporaryDirectory() as tmp:
        bytecode = str(Path(tmp) / "bytecode")
        times = {k: [] for k in commands}
        for label, argv in commands.items():   # compiles the modules (and fills OS caches)
            _wall(argv, tmp, bytecode)
        for _ in range(repeat):
            for label, argv in commands.items():
                times[label].append(_wall(argv, tmp, bytecode))
        say("start-up: " + ", ".join(f"{k} {_median(v):.3f} s" for k, v in times.items()))
        solve_stages(name, sets, tmp, bytecode)     # warms the JIT cache and the bytecode
        runs = [solve_stages(name, sets, tmp, bytecode) for _ in range(repeat)]
    say(f"start-up: {name} end to end {_median([r['total_s'] for r in runs]):.3f} s")
    stages = {k: _median([r[k] for r in runs]) for k, _ in STAGES}
    return {"problem": name, "set": list(sets), "repeat": repeat,
            "commands_s": {k: {"median": _median(v), "min": min(v), "max": max(v)}
                           for k, v in times.items()},
            "solve_stages_s": stages, "solve_total_s": {
                "median": _median([r["total_s"] for r in runs]),
                "min": min(r["total_s"] for r in runs), "max": max(r["total_s"] for r in runs)},
            "all_succeeded": all(r["success"] for r in runs)}


# the start-up targets (medians on the 2-core machine), printed beside the numbers
TARGETS = {"ski-ocp --help": 0.15, "ski-ocp list": 0.4, "import ski_ocp": 0.1}
SOLVE_TARGET_S = 0.9


def markdown(report: dict, load_text: str) -> str:
    """The ``startup`` section of ``BENCH.md``."""
    c = report["commands_s"]
    lines = ["## Start-up", "",
             f"Fresh interpreters, wall time from start to exit, medians of {report['repeat']} "
             f"(min–max), modules compiled once before (as after an installation); load "
             f"average at start {load_text} — other processes share the cores, so these are "
             "upper bounds of an idle machine's.", "",
             "| command | median [s] | min–max [s] | above bare `python` [s] | target [s] |",
             "|---|---|---|---|---|"]
    bare = c["python"]["median"]
    for label, s in c.items():
        target = TARGETS.get(label)
        above = "" if label == "python" else f"{s['median'] - bare:+.3f}"
        lines.append(f"| `{label}` | {s['median']:.3f} | {s['min']:.3f}–{s['max']:.3f} | "
                     f"{above} | {'' if target is None else f'≤ {target:.2f}'} |")
    total = report["solve_total_s"]
    lines += ["", f"`ski-ocp solve {report['problem']} --no-figures` (warm JIT cache): "
              f"{total['median']:.3f} s median ({total['min']:.3f}–{total['max']:.3f}; target "
              f"≤ {SOLVE_TARGET_S:.1f} s), by stage (medians; they need not add up exactly):", "",
              "| stage | [s] | share |", "|---|---|---|"]
    whole = sum(report["solve_stages_s"].values()) or 1.0
    for key, label in STAGES:
        v = report["solve_stages_s"][key]
        lines.append(f"| {label} | {v:.3f} | {100 * v / whole:.0f} % |")
    lines.append("")
    return "\n".join(lines)


def _main(argv) -> int:
    if len(argv) >= 2 and argv[0] == "--worker":
        print(json.dumps(_worker(json.loads(argv[1]))))
        fast_exit(0)   # as the console script ends (``cli.entry``)
    print("usage: python -m ski_ocp.app.bench.startup --worker JSON (run by ski-ocp bench)",
          file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
