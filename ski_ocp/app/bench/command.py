"""``ski-ocp bench``: how long a named problem takes to build and solve, and where the time goes.

Every repetition runs in a fresh Python process (``python -m ski_ocp.app.bench --worker
SPEC``), so the numbers include nothing cached in memory and the peak resident memory is that
one run's (``os.wait4`` gives each child's own rusage). Per problem:

- ``build_s``: wall time of the NLP build (``CollocationNLP``: canonical form, interval SX
  functions, their derivatives, the mapped graph);
- ``solve_s``: wall time inside Ipopt for the solve from the rigid-flight guess, split into
  function evaluations (casadi's ``t_wall_nlp_*`` statistics) and the rest (Ipopt's own linear
  algebra and bookkeeping);
- Ipopt iterations, the optimum (distance) to show that every run found the same point;
- ``warm_s``: one sweep point warm-started from the solution (for the problems whose sport
  measures one: its bench module's ``measure``, e.g. take-off vx + 0.5 m/s);
- ``end_to_end_s``: what ``ski-ocp solve NAME --no-figures`` runs, in a fresh process from its
  start to its exit (the start-up worker, ``app/bench/startup.py``), split into import, load,
  build, solve, check and write (``end_to_end_split_s``), with its CPU seconds
  (``end_to_end_cpu_s``) and peak resident memory.

The JIT library (``solver.jit``, default ``auto``) is compiled once before the timed runs: the
timed runs are those of a user whose cache is warm, which is every run after the first on a
machine; the first run with an empty cache is timed on its own (``cold_cache_run_s``).
``--scaling`` adds the mesh study (intervals 30-240, LGR degrees 2-5, explicit vs implicit
dynamics, with and without JIT), one run per configuration.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi

from ski_ocp import problems
from ski_ocp.app.bench import memory as bench_memory
from ski_ocp.app.bench import startup as bench_startup
from ski_ocp.app.cli import PROCESS_ENVIRONMENT
from ski_ocp.app.run import run
from ski_ocp.app.sports import SPORTS, resolve, sport_of
from ski_ocp.errors import InputError
from ski_ocp.results.sections import update_sections
from ski_ocp.results.store import portable
from ski_ocp.results.tables import write_atomic

SCALING_INTERVALS = (30, 60, 120, 240)
SCALING_DEGREES = (2, 3, 4, 5)


# --------------------------------------------------------------------------- one run (child)
def _worker(spec: dict) -> dict:
    """Build and solve one problem in this (fresh) process; return the measurements."""
    t_start = time.perf_counter()

    sets = list(spec.get("set", []))
    problem, _ = problems.load(spec["problem"], sets)
    out = {"problem": spec["problem"], "set": sets}
    cases = sport_of(problem).bench
    if cases is None or not resolve(cases + ":measure")(problem, spec, out):
        t0 = time.perf_counter()
        res = run(problem)
        out.update(total_s=time.perf_counter() - t0, success=bool(res.success),
                   iterations=res.summary.get("iterations"),
                   solve_s=res.summary.get("solve_time_s"),
                   build_s=res.summary.get("build_time_s"))
    out["process_s"] = time.perf_counter() - t_start
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def _child_env() -> dict:
    """This process's environment, with this copy of ski_ocp first on the path and the console
    script's defaults (``cli.PROCESS_ENVIRONMENT``)."""
    env = {**PROCESS_ENVIRONMENT, **os.environ}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2]) + os.pathsep + env.get(
        "PYTHONPATH", "")
    return env


def _end_to_end(name: str, sets=(), bytecode=None) -> dict:
    """What ``ski-ocp solve NAME --no-figures`` runs, in a fresh process timed from its start
    to its exit (``app/bench/startup.py``), split into import, load, build, solve, check and
    write (``startup.SPLIT``), with the peak resident memory of that process [MiB]."""
    try:
        run = bench_startup.solve_stages(name, sets, bytecode=bytecode)
    except subprocess.CalledProcessError as err:
        return {"wall_s": float("nan"), "peak_rss_mb": float("nan"), "exit_code": err.returncode,
                "split_s": {key: float("nan") for key, _, _ in bench_startup.SPLIT}}
    return {"wall_s": run["total_s"], "cpu_s": run.get("cpu_total_s"),
            "peak_rss_mb": run["peak_rss_mib"],
            "solver_peak_rss_mb": run.get("solver_peak_rss_mib"),
            "exit_code": 0 if run.get("success") else 1, "split_s": bench_startup.split(run)}


def _worker_rss(spec: dict, cache: str | None = None) -> dict:
    """A worker run with its own rusage (peak memory of that child only); ``cache``: another
    JIT cache directory (SKI_OCP_CACHE) for that run."""
    env = _child_env()
    if cache:
        env["SKI_OCP_CACHE"] = cache
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "ski_ocp.app.bench", "--worker",
                             json.dumps(spec)], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, env=env, text=True)
    stdout = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.stdout.close()
    try:
        out = json.loads(stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        out = {"error": stdout[-300:]}
    out["wall_s"] = time.perf_counter() - t0
    out["child_peak_rss_mb"] = usage.ru_maxrss / 1024.0
    out["exit_code"] = os.waitstatus_to_exitcode(status)
    return out


def forward_simulations(repeat: int = 1) -> dict:
    """Wall time [s] of the sports' forward simulations, in this process (each sport's bench
    module's ``forward_simulations``, e.g. the rigid flight from every named take-off and the
    skater's stroke). Medians over ``repeat``."""
    out = {}
    for cases in _bench_modules():
        out.update(resolve(cases + ":forward_simulations")(repeat))
    return out


def _bench_modules() -> list[str]:
    """The registered sports' bench modules."""
    return [s.bench for s in SPORTS.values() if s.bench]


# --------------------------------------------------------------------------- statistics
def _seconds(value) -> str:
    """A time for the progress lines; a task that does not report it is '—', not a crash."""
    return f"{value:.3f} s" if isinstance(value, (int, float)) else "—"


def _summary(values) -> dict | None:
    vals = [float(v) for v in values if isinstance(v, (int, float))]
    if not vals:
        return None
    return {"median": statistics.median(vals), "min": min(vals), "max": max(vals),
            "n": len(vals)}


def _compile_jit(name: str, sets=(), cold: bool = False) -> dict:
    """Compile (or find) the problem's JIT library in a child, before any timed run; ``cold``:
    in an empty cache of its own, to time what the first run on a new machine pays."""
    spec = {"problem": name, "set": list(sets) + ["solver.jit=true"], "warm": False}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        out = _worker_rss(spec, cache=tmp if cold else None)
        wall = time.perf_counter() - t0
    return {"wall_s": wall, "jit": out.get("jit"), "messages": out.get("messages", []),
            "solve_s": out.get("solve_s"), "build_s": out.get("build_s")}


def machine() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = [round(x, 2) for x in os.getloadavg()]   # 1, 5 and 15 minutes
    except OSError:
        load = None
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "casadi": casadi.__version__, "platform": platform.platform(),
            "load_average_at_start": load}


def bench_problem(name: str, repeat: int, quiet: bool = False, sets=()) -> dict:
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, file=sys.stderr, flush=True))
    say(f"{name}: first run with an empty JIT cache (compiles the library)")
    cold = _compile_jit(name, sets, cold=True)
    say(f"{name}: preparing (JIT library in the user's cache)")
    prep = _compile_jit(name, sets)
    runs = []
    for i in range(repeat):
        r = _worker_rss({"problem": name, "set": list(sets)})
        runs.append(r)
        say(f"{name}: run {i + 1}/{repeat}: build {_seconds(r.get('build_s'))}, "
            f"solve {_seconds(r.get('solve_s'))}, {r.get('iterations')} iterations")
    e2e = []
    with tempfile.TemporaryDirectory() as bytecode:
        # modules compiled once (as after an installation), then the timed runs
        bench_startup.solve_stages(name, sets, bytecode=bytecode)
        for i in range(repeat):
            e = _end_to_end(name, sets, bytecode)
            e2e.append(e)
            say(f"{name}: end to end {i + 1}/{repeat}: {e['wall_s']:.2f} s ("
                + ", ".join(f"{k} {v:.2f}" for k, v in e["split_s"].items())
                + f"; peak RSS {e['peak_rss_mb']:.0f} MiB)")
    keys = ("build_s", "solve_s", "nlp_eval_s", "ipopt_rest_s", "eval_share", "iterations",
            "warm_s", "warm_solve_s", "warm_iterations", "child_peak_rss_mb", "setup_s",
            "process_s", "distance_m")
    out = {"problem": name, "set": list(sets), "repeat": repeat,
           "cold_cache_run_s": cold["wall_s"], "jit_messages": prep["messages"],
           "jit_compile_s": (cold["wall_s"] - prep["wall_s"]) if prep.get("jit") else None,
           "runs": runs, "end_to_end": e2e,
           "end_to_end_s": _summary([e["wall_s"] for e in e2e]),
           "end_to_end_cpu_s": _summary([e.get("cpu_s") for e in e2e]),
           "end_to_end_peak_rss_mb": _summary([e["peak_rss_mb"] for e in e2e]),
           "end_to_end_split_s": {key: _summary([e["split_s"][key] for e in e2e])
                                  for key, _, _ in bench_startup.SPLIT}}
    for k in keys:
        out[k] = _summary([r.get(k) for r in runs])
    out["all_succeeded"] = all(r.get("success") for r in runs) and all(
        e["exit_code"] == 0 for e in e2e)
    return out


def scaling_study(name: str, quiet: bool = False) -> list[dict]:
    """One run per configuration: mesh size, LGR degree, dynamics form, JIT on/off."""
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, file=sys.stderr, flush=True))
    configs = []
    for n in SCALING_INTERVALS:
        configs.append({"intervals": n, "degree": 3, "dynamics": "implicit"})
    for d in SCALING_DEGREES:
        if d != 3:
            configs.append({"intervals": 60, "degree": d, "dynamics": "implicit"})
    configs.append({"intervals": 60, "degree": 3, "dynamics": "explicit"})
    rows = []
    for cfg in configs:
        sets = [f"transcription.intervals={cfg['intervals']}",
                f"transcription.degree={cfg['degree']}",
                f"transcription.dynamics={cfg['dynamics']}"]
        for jit in (True, False):
            spec = {"problem": name, "set": sets + [f"solver.jit={'true' if jit else 'false'}"],
                    "warm": False}
            t0 = time.perf_counter()
            if jit:
                _compile_jit(name, sets)     # compile first: time the warm-cache run
            compile_s = time.perf_counter() - t0 if jit else None
            r = _worker_rss(spec)
            row = dict(cfg, jit=jit, jit_compile_s=compile_s,
                       **{k: r.get(k) for k in ("build_s", "solve_s", "iterations", "nlp_eval_s",
                                                "eval_share", "distance_m", "success",
                                                "child_peak_rss_mb", "n_variables",
                                                "n_constraints")})
            row["ms_per_iteration"] = (1e3 * r["solve_s"] / r["iterations"]
                                       if r.get("iterations") else None)
            rows.append(row)
            say(f"scaling {cfg} jit={jit}: build {r.get('build_s')}, solve {r.get('solve_s')}, "
                f"{r.get('iterations')} iterations")
    return rows


# --------------------------------------------------------------------------- report
def _fmt(s, key="median", f="{:.3f}"):
    if s is None:
        return "–"
    return f.format(s[key])


def _spread(s, f="{:.3f}"):
    if s is None:
        return "–"
    return f"{f.format(s['median'])} ({f.format(s['min'])}–{f.format(s['max'])})"


TITLE = "# ski_ocp benchmark\n"


def markdown(report: dict) -> str:
    """The whole report as Markdown (what ``ski-ocp bench`` prints)."""
    return "\n".join([TITLE] + list(markdown_sections(report).values()))


def markdown_sections(report: dict) -> dict[str, str]:
    """The BENCH.md sections this report rewrites: ``problems`` (unless ``--startup-only``),
    ``startup`` (start-up and the stages of an end-to-end solve, ``app/bench/startup.py``),
    ``simulations`` (the forward simulations) when measured, ``scaling`` when the report has a
    scaling study (see :mod:`ski_ocp.results.sections`)."""
    out = {"problems": _problems_markdown(report)} if report.get("problems") else {}
    if report.get("startup"):
        out["startup"] = bench_startup.markdown(
            report["startup"], _load_text(report["machine"].get("load_average_at_start")))
    if report.get("simulations"):
        out["simulations"] = _simulations_markdown(report)
    if report.get("scaling"):
        out["scaling"] = _scaling_markdown(report)
    return out


def _load_text(load) -> str:
    """'1.23 / 0.98 / 0.75 (1, 5, 15 min)' for a load-average triple; 'unknown' otherwise."""
    if not load:
        return "unknown"
    return " / ".join(f"{float(x):.2f}" for x in load) + " (1, 5, 15 min)"


def _problems_markdown(report: dict) -> str:
    m = report["machine"]
    lines = [f"Written by `ski-ocp bench` on {report['date']}. Machine: {m['cpu']}, "
             f"{m['cores']} cores, Python {m['python']}, casadi {m['casadi']}; load average at "
             f"start {_load_text(m.get('load_average_at_start'))} (other processes share the "
             "cores: spreads "
             "are wide when they run).", "",
             "Medians over the repetitions (min–max in brackets); every repetition is a fresh "
             "process. Solve = Ipopt from the rigid-flight guess; eval = casadi's function "
             "evaluations (`t_wall_nlp_*`), the rest is Ipopt's own (linear algebra with "
             "MUMPS). Warm point = one sweep point (vx + 0.5 m/s) warm-started from the "
             "solution, `OptimalFlight.solve` wall time. End to end = what `ski-ocp solve NAME "
             "--no-figures` runs, process start to exit, JIT cache warm. The first run with an "
             "empty cache (one run, JIT forced on) compiles the interval functions with the "
             "system C compiler: paid once per problem structure (take-off conditions are "
             "NLP constants and share the library); with `solver.jit: auto`, the default, a "
             "first run solves interpreted while the library compiles beside it (at the speed "
             "of the scaling study's rows without JIT) and waits for the compilers at the "
             "end, so that none outlives the command.", "",
             "| problem | build [s] | solve [s] | iterations | eval share | warm point [s] | "
             "end to end [s] | end to end: " + " / ".join(k for k, _, _ in bench_startup.SPLIT)
             + " [s] | end to end, CPU [s] | peak RSS [MiB] | first run, empty JIT cache [s] | "
             "distance [m] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in report["problems"]:
        lines.append(
            f"| {p['problem']} | {_spread(p['build_s'])} | {_spread(p['solve_s'])} | "
            f"{_spread(p['iterations'], '{:.0f}')} | {_spread(p['eval_share'], '{:.2f}')} | "
            f"{_spread(p['warm_s'])} | {_spread(p['end_to_end_s'], '{:.2f}')} | "
            f"{_split_cell(p.get('end_to_end_split_s'))} | "
            f"{_spread(p.get('end_to_end_cpu_s'), '{:.2f}')} | {_rss_cell(p)} | "
            f"{p['cold_cache_run_s']:.1f} | {_fmt(p['distance_m'], 'median', '{:.6f}')} |")
    lines += ["", "End to end split (medians): " + "; ".join(
                  f"{k}: {label}" for k, label, _ in bench_startup.SPLIT)
              + ". End to end, CPU: user + system seconds of that process (what other "
              "processes on the cores do not inflate, unlike the wall times). Peak RSS: the "
              "largest resident "
              "memory of the process that solves, over the timed runs (bench and end to end), "
              f"flagged above {RSS_LIMIT_MIB:.0f} MiB.", "",
              "Targets (medians): end to end ≤ 2.5 s (hubbard1989-optimal ≤ "
              f"{bench_startup.SOLVE_TARGET_S:.1f} s), build ≤ 0.5 s, solve ≤ 1.5 s, "
              f"≤ 40 iterations, eval share ≤ 0.25, peak memory ≤ {RSS_LIMIT_MIB:.0f} MiB, "
              "warm point ≤ 0.5 s.", ""]
    return "\n".join(lines)


# no named problem may need more resident memory than this [MiB]
RSS_LIMIT_MIB = 500.0


def _split_cell(split) -> str:
    """'0.19 / 0.17 / …' of the SPLIT medians; '–' where a report has none."""
    if not split:
        return "–"
    return " / ".join(_fmt(split.get(k), "median", "{:.2f}") for k, _, _ in bench_startup.SPLIT)


def _rss_cell(p) -> str:
    """The peak RSS [MiB] of a problem's solving processes, flagged above RSS_LIMIT_MIB."""
    peaks = [s["max"] for s in (p.get("child_peak_rss_mb"), p.get("end_to_end_peak_rss_mb"))
             if s]
    if not peaks:
        return "–"
    peak = max(peaks)
    return f"{peak:.0f}" + (f" (above {RSS_LIMIT_MIB:.0f})" if peak > RSS_LIMIT_MIB else "")


def _scaling_markdown(report: dict) -> str:
    lines = []
    if report.get("scaling"):
        lines += ["## Scaling study", "", f"Problem {report['scaling_problem']}, one run per "
                  "row (fresh process), JIT library compiled before the timed run.", "",
                  "| intervals | degree | dynamics | JIT | variables | build [s] | solve [s] | "
                  "iterations | ms / iteration | eval share | peak RSS [MB] | distance [m] |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]

        def n(v, f):
            return f.format(v) if isinstance(v, (int, float)) else "–"
        for r in report["scaling"]:
            lines.append(
                f"| {r['intervals']} | {r['degree']} | {r['dynamics']} | "
                f"{'yes' if r['jit'] else 'no'} | {n(r.get('n_variables'), '{:d}')} | "
                f"{n(r.get('build_s'), '{:.3f}')} | {n(r.get('solve_s'), '{:.3f}')} | "
                f"{n(r.get('iterations'), '{:d}')} | {n(r.get('ms_per_iteration'), '{:.1f}')} | "
                f"{n(r.get('eval_share'), '{:.2f}')} | {n(r.get('child_peak_rss_mb'), '{:.0f}')} "
                f"| {n(r.get('distance_m'), '{:.4f}')} |")
        lines.append("")
    return "\n".join(lines)


def _simulations_markdown(report: dict) -> str:
    lines = []
    sims = report.get("simulations")
    if sims:
        lines += ["## Forward simulations", "", "Wall time in one process, the model's "
                  "functions built before (median over the repetitions).", "",
                  "| simulation | simulated [s] | wall [s] |", "|---|---|---|"]
        for cases in _bench_modules():
            lines += resolve(cases + ":simulations_markdown")(sims)
        lines.append("")
    return "\n".join(lines)


def run_bench_cli(args) -> int:
    memory = bool(getattr(args, "memory", False))
    names = list(args.problems or (bench_memory.named() if memory else ["hubbard1989-optimal"]))
    if int(args.repeat) < 1:
        raise InputError(f"must be at least 1, got {args.repeat}", field="--repeat")
    for name in names:   # every problem checked before anything runs
        problems.load(name)
    repeat = int(args.repeat)
    quiet = bool(getattr(args, "quiet", False))
    report = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "machine": machine()}
    if memory:   # the memory section alone: each problem once, in a fresh process
        report["memory"] = bench_memory.memory_report(names, quiet=quiet, limit_mib=RSS_LIMIT_MIB)
        if args.json_out:
            write_atomic(Path(args.json_out), json.dumps(report, indent=1, default=str))
        Path("results").mkdir(exist_ok=True)
        text = bench_memory.markdown(report["memory"], report["date"])
        update_sections(Path("results") / "BENCH.md", {"memory": text}, TITLE)
        if not quiet:
            print(text)
        return 0 if all(r["exit_code"] == 0 for r in report["memory"]["rows"]) else 1
    if getattr(args, "startup_only", False):   # the start-up section alone
        report["startup"] = bench_startup.startup_report(names[0], repeat, quiet=quiet)
        if args.json_out:
            write_atomic(Path(args.json_out), json.dumps(report, indent=1, default=str))
        Path("results").mkdir(exist_ok=True)
        update_sections(Path("results") / "BENCH.md", markdown_sections(report), TITLE)
        if not quiet:
            print(markdown(report))
        return 0 if report["startup"]["all_succeeded"] else 1
    report.update(problems=[bench_problem(n, repeat, quiet) for n in names],
                  startup=bench_startup.startup_report(names[0], repeat, quiet=quiet),
                  simulations=forward_simulations(repeat))
    if getattr(args, "scaling", False):
        report["scaling_problem"] = names[0]
        report["scaling"] = scaling_study(names[0], quiet)
    out_dir = Path("results")
    out_dir.mkdir(exist_ok=True)
    if not report.get("scaling"):   # a run without --scaling keeps the last scaling study
        try:
            old = json.loads((out_dir / "bench.json").read_text())
        except (OSError, ValueError):
            old = {}
        if isinstance(old, dict) and old.get("scaling"):
            report["scaling_problem"], report["scaling"] = old.get("scaling_problem"), \
                old["scaling"]
    targets = [out_dir / "bench.json"] + ([Path(args.json_out)] if args.json_out else [])
    text = json.dumps(portable(report), indent=1, default=str)
    for t in targets:
        write_atomic(t, text)
    update_sections(out_dir / "BENCH.md", markdown_sections(report), TITLE)
    if not quiet:
        print(markdown(report))
    return 0 if (all(p["all_succeeded"] for p in report["problems"])
                 and report["startup"]["all_succeeded"]) else 1


def _main(argv):
    if len(argv) >= 2 and argv[0] == "--worker":
        print(json.dumps(_worker(json.loads(argv[1])), default=str))
        return 0
    print("usage: ski-ocp bench [PROBLEM ...] (this module runs the timed children: "
          "python -m ski_ocp.app.bench --worker SPEC)", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
