"""``ski-ocp report``: regenerate ``results/`` for every named problem and write REPORT.md.

Every number in the report is read from the result folders that this command has just
written (or, with ``--no-solve``, that are there already); the seeds' numbers come from
``run.SEED_REFERENCE`` and are shown beside ours, never used as results.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from . import problems, results
from .results import write_atomic
from .run import SEED_REFERENCE, run

# Order of the report; sweeps are run by `ski-ocp sweep` and linked when present.
JUMPER_PROBLEMS = ["hubbard1989-rigid", "hubbard1989-rigid-omega", "calibrate-hubbard1989",
                   "hubbard1989-optimal", "nykanen1988-optimal", "ulaga1988-optimal",
                   "edwards1988-optimal"]
SKIER_PROBLEMS = ["skate-stroke-replay", "skate-push-max-distance", "skate-push-min-effort"]


def _solve_all(results_dir: Path, names, quiet):
    named = problems.named_problems()
    for name in names:
        if name not in named:
            continue
        problem, _ = problems.load(name)
        if getattr(problem, "sweep", None) is not None:
            continue
        t0 = time.perf_counter()
        if not quiet:
            print(f"[report] {name} …", file=sys.stderr, flush=True)
        try:
            result = run(problem)
        except NotImplementedError as err:
            if not quiet:
                print(f"[report] {name}: not available: {err}", file=sys.stderr)
            continue
        where = results.save(result, results_dir / name)
        if not quiet:
            print(f"[report] {name}: {result.summary.get('status')} "
                  f"({time.perf_counter() - t0:.1f} s) → {where}", file=sys.stderr)


def _fmt(v, unit="", digits=2):
    if v is None:
        return "—"
    if isinstance(v, (int, float)):
        return f"{v:.{digits}f}{(' ' + unit) if unit else ''}"
    return str(v)


def _summary(results_dir: Path, name: str):
    p = results_dir / name / "solution.json"
    if p.exists():
        return json.loads(p.read_text())
    f = results_dir / (name + ".failed") / "solution.json"
    if f.exists():
        return json.loads(f.read_text())
    return None


def _jumper_section(results_dir: Path, names) -> list[str]:
    out = ["## Ski jumper (seed 000: Hubbard, Hibbard, Yeadon & Komor 1989)", "",
           "| problem | ours: distance | ours: flight time | seed: distance | seed: flight time "
           "| status | iterations | largest interval defect | touched by |",
           "|---|---|---|---|---|---|---|---|---|"]
    figs = []
    for name in names:
        s = _summary(results_dir, name)
        ref = SEED_REFERENCE.get(name, {})
        if s is None:
            out.append(f"| {name} | not run | | {_fmt(ref.get('distance_m'), 'm')} | "
                       f"{_fmt(ref.get('flight_time_s'), 's')} | | | | |")
            continue
        defect = s.get("max_interval_defect")
        if isinstance(defect, dict):
            defect = ", ".join(f"{k} {v:.1e}" for k, v in defect.items())
        out.append(
            f"| [{name}]({name}/) | {_fmt(s.get('distance_m'), 'm')} | "
            f"{_fmt(s.get('flight_time_s'), 's')} | {_fmt(ref.get('distance_m'), 'm')} | "
            f"{_fmt(ref.get('flight_time_s'), 's')} | {s.get('status')} | "
            f"{s.get('iterations', '—')} | {defect or '—'} | {s.get('touch_point') or '—'} |")
        for png in ("trajectory.png", "angles.png", "torques.png", "aerodynamics.png"):
            if (results_dir / name / png).exists():
                figs.append((name, png))
    out.append("")
    extras = []
    for name in names:
        s = _summary(results_dir, name)
        if s and s.get("parameters"):
            extras.append(f"- `{name}` parameters: " + ", ".join(
                f"{k} = {v:.4g}" for k, v in s["parameters"].items()))
        if s and s.get("objective_terms"):
            extras.append(f"- `{name}` objective terms: " + ", ".join(
                f"{k} = {v:.6g}" for k, v in s["objective_terms"].items()))
    out += extras + ([""] if extras else [])
    for name, png in figs:
        out.append(f"![{name} {png}]({name}/{png})")
    out.append("")
    return out


def _skier_section(results_dir: Path, names) -> list[str]:
    out = ["## Skate skier (seed 001: three-body DAE)", "",
           "| problem | status | CoM X distance | final CoM speed | max constraint drift | "
           "objective | iterations |", "|---|---|---|---|---|---|---|"]
    figs = []
    for name in names:
        s = _summary(results_dir, name)
        if s is None:
            out.append(f"| {name} | not run | | | | | |")
            continue
        out.append(f"| [{name}]({name}/) | {s.get('status')} | {_fmt(s.get('distance_m'), 'm', 3)} | "
                   f"{_fmt(s.get('final_speed_mps'), 'm/s', 3)} | "
                   f"{_fmt(s.get('max_constraint_drift'), '', 1) if s.get('max_constraint_drift') is None else format(s['max_constraint_drift'], '.1e')} | "
                   f"{_fmt(s.get('objective'), '', 4)} | {s.get('iterations', '—')} |")
        for png in sorted((results_dir / name).glob("*.png")):
            figs.append((name, png.name))
    out.append("")
    for name, png in figs:
        out.append(f"![{name} {png}]({name}/{png})")
    out.append("")
    return out


DISCUSSION = """## Discussion

- **Aerodynamics are a surrogate.** Tani & Iuchi's (1971) wind-tunnel tables, which the seed
  interpolated, are not public. The default `hubbard1989` surrogate (SPEC 1.4: Chikazumi's fit,
  the seed's ×1.2 lift / ×0.85 drag corrections, smooth posture factors, a pitching moment that
  trims near 35°) has the right magnitudes but not the seed's data, so our distances differ from
  the seed's; `calibrate-hubbard1989` shows how far the lift and drag scales must move for the
  rigid flight to reproduce 91.86 m in 3.62 s.
- **Hill.** The 1988 Calgary normal hill's surveyed profile is not public; `k89` is an
  ICR-1992-style stand-in (K = 89 m). Jump distance is the arc length from the knoll base F to
  the ankle's x at touchdown.
- **Landing.** The optimal flights end with the skis flat on the slope, in a landing posture
  (SPEC 1.5). A flight model without ground contact lets the optimum approach tail-low and pivot
  onto the slope at the very end with the tail riding the clearance; this is a limitation of the
  model, reported rather than hidden.
- **Measured 1988 jumps** (89.5, 72.0, 55.0 m) were flown with the jumpers' own, non-optimal
  technique; our `*-optimal` problems start from their measured take-offs and fly optimally, so
  they bound what each take-off allowed under this model.
"""


def make_report(results_dir: Path, names=None, resolve=True, quiet=False) -> Path:
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    jumper = [n for n in JUMPER_PROBLEMS if names is None or n in names]
    skier = [n for n in SKIER_PROBLEMS if names is None or n in names]
    if resolve:
        _solve_all(results_dir, jumper + skier, quiet)
    lines = ["# ski_ocp — results and reproduction report", "",
             "Regenerate everything here with `ski-ocp report` (each problem alone with "
             "`ski-ocp solve NAME --out results/NAME`). Seed numbers are quoted from the source "
             "papers for comparison; ours come from the result folders beside this file.", ""]
    lines += _jumper_section(results_dir, JUMPER_PROBLEMS)
    lines += _skier_section(results_dir, SKIER_PROBLEMS)
    sweeps = sorted(p for p in (results_dir / "sweeps").glob("*/summary.csv")) \
        if (results_dir / "sweeps").exists() else []
    if sweeps:
        lines += ["## Sweeps", ""]
        for p in sweeps:
            rel = p.parent.relative_to(results_dir)
            lines.append(f"- [{rel}]({rel}/): `summary.csv`")
            for png in sorted(p.parent.glob("*.png")):
                lines.append(f"  ![{png.name}]({rel}/{png.name})")
        lines.append("")
    if (results_dir / "BENCH.md").exists():
        lines += ["## Benchmarks", "", "See [BENCH.md](BENCH.md).", ""]
    lines.append(DISCUSSION)
    path = results_dir / "REPORT.md"
    write_atomic(path, "\n".join(lines))
    return path
