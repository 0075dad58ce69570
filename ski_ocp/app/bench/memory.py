"""Peak memory of every named problem: ``ski-ocp bench --memory`` (section ``memory`` of
``results/BENCH.md``).

Each problem runs once, in a fresh process, as ``ski-ocp solve NAME --no-figures`` runs it
(``python -m ski_ocp.app.bench.memory --worker JSON``: the command line's ``main`` in that
process, its result folder in a temporary folder). The peak resident memory is that process's
own (``getrusage(RUSAGE_SELF)`` at its end: the interpreter, the libraries and everything the
solve held at once); the C compilers a first solve may start for its JIT library
(``solver.jit``, ``ocp/jit.py``) are processes of their own, not counted (they end with the
command and run once per problem structure). A problem above the limit (``ski-ocp bench``'s
``RSS_LIMIT_MIB``) is flagged.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ski_ocp import problems
from ski_ocp.app.cli import PROCESS_ENVIRONMENT, fast_exit, main

__all__ = ["measure", "memory_report", "markdown", "named"]


def named() -> list[str]:
    """Every named problem, as ``ski-ocp list`` lists them."""
    return list(problems.named_problems())


def _child_env() -> dict:
    """This environment with this copy of ski_ocp first on the path and the console script's
    defaults (``cli.PROCESS_ENVIRONMENT``): the child runs as ``ski-ocp`` would."""
    env = {**PROCESS_ENVIRONMENT, **os.environ}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[3]) + os.pathsep + env.get(
        "PYTHONPATH", "")
    return env


def _worker(spec: dict) -> dict:
    """``ski-ocp solve NAME --no-figures`` in this process, then its peak memory [MiB]."""
    argv = ["solve", spec["problem"], "--no-figures", "--quiet", "--out", spec["out"]]
    for assignment in spec.get("set", []):
        argv += ["--set", assignment]
    code = main(argv)
    return {"exit_code": code, "pid": os.getpid(),
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def run_worker(module: str, spec: dict, env: dict, cwd) -> tuple:
    """Run ``python -m module --worker SPEC`` in a fresh process and reap it with its
    resource usage: (wait status, rusage, its stdout's lines, pid)."""
    with tempfile.TemporaryFile("w+") as stdout:
        # (a file, not a pipe: a child blocked on a full pipe would never be reaped)
        proc = subprocess.Popen([sys.executable, "-m", module, "--worker", json.dumps(spec)],
                                stdout=stdout, stderr=subprocess.DEVNULL, text=True, cwd=cwd,
                                env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        stdout.seek(0)
        return status, usage, stdout.read().strip().splitlines(), proc.pid


def measure(name: str, sets=(), cwd=None) -> dict:
    """One ``--no-figures`` solve of ``name`` in a fresh process: its exit code (0 solved,
    1 not converged, 2 bad input), wall time [s] and peak resident memory [MiB]."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = {"problem": name, "set": list(sets), "out": str(Path(tmp) / "out")}
        t0 = time.perf_counter()
        status, usage, lines, pid = run_worker("ski_ocp.app.bench.memory", spec,
                                               _child_env(), cwd or tmp)
        wall = time.perf_counter() - t0
    code = os.waitstatus_to_exitcode(status)
    try:
        out = json.loads(lines[-1])
    except (IndexError, ValueError):   # the worker died before it could report
        out = {"exit_code": code, "pid": pid, "peak_rss_mib": usage.ru_maxrss / 1024.0}
    return {"problem": name, "set": list(sets), "wall_s": wall, **out}


def memory_report(names, sets=(), quiet: bool = True, limit_mib: float = 500.0) -> dict:
    """:func:`measure` of each of ``names``, one after another, and those above
    ``limit_mib``."""
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, file=sys.stderr, flush=True))
    rows = []
    for i, name in enumerate(names):
        say(f"memory: {name} ({i + 1}/{len(names)})")
        row = measure(name, sets)
        rows.append(row)
        say(f"memory: {name}: peak RSS {row['peak_rss_mib']:.0f} MiB, exit "
            f"{row['exit_code']}, {row['wall_s']:.1f} s")
    return {"set": list(sets), "limit_mib": limit_mib, "rows": rows,
            "above_limit": [r["problem"] for r in rows if r["peak_rss_mib"] > limit_mib]}


_STATUS = {0: "solved", 1: "not converged", 2: "bad input"}


def markdown(report: dict, when: str) -> str:
    """The ``memory`` section of ``BENCH.md``."""
    limit = report["limit_mib"]
    lines = ["## Peak memory of the named problems", "",
             f"Written by `ski-ocp bench --memory` on {when}: each problem once, in a fresh "
             "process, as `ski-ocp solve NAME --no-figures` runs it (JIT cache as it was). "
             "Peak RSS: the largest resident memory of that process (the C compilers of a "
             f"first run's JIT library are processes of their own). Limit {limit:.0f} MiB "
             "per problem.", "",
             "| problem | result | wall [s] | peak RSS [MiB] |", "|---|---|---|---|"]
    for r in report["rows"]:
        peak = r["peak_rss_mib"]
        flag = f" (above {limit:.0f})" if peak > limit else ""
        status = _STATUS.get(r["exit_code"], f"exit {r['exit_code']}")
        lines.append(f"| {r['problem']} | {status} | {r['wall_s']:.1f} | {peak:.0f}{flag} |")
    above = report["above_limit"]
    lines += ["", ("Above the limit: " + ", ".join(f"`{n}`" for n in above) + ".") if above
              else f"No problem above {limit:.0f} MiB.", ""]
    return "\n".join(lines)


def _main(argv) -> int:
    if len(argv) >= 2 and argv[0] == "--worker":
        out = _worker(json.loads(argv[1]))
        print(json.dumps(out), flush=True)
        fast_exit(0)   # as the console script ends (``cli.entry``)
    print("usage: python -m ski_ocp.app.bench.memory --worker JSON (run by ski-ocp bench "
          "--memory)", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
