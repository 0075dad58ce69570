"""A sweep's folder: the ``sweep.json`` mark, the summary rebuilt from the point files
(``summary.csv``), the result of a run and its ``README.md``."""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from ski_ocp.app.sports import chain_named, resolve
from ski_ocp.app.sweep.plan import SweepPlan, format_value
from ski_ocp.app.sweep.points import read_point
from ski_ocp.results.store import WRITTEN_BY
from ski_ocp.results.tables import rows_text, write_atomic

POINT_FIELDS = ("key", "status", "success", "distance_m", "flight_time_s", "iterations",
                "solve_time_s", "start", "attempts", "max_interval_defect", "reason",
                "method", "took_intermediate_steps", "prediction_distance")


def point_fields(kind: str) -> tuple[str, ...]:
    """The summary columns (after key and the varied fields) of a sweep of this kind (a sweep
    chain's ``kind`` in ``app/sports.py``, or ``generic``)."""
    chain = chain_named(kind)
    return POINT_FIELDS + (chain.fields() if chain is not None else ())


@dataclass
class SweepResult:
    plan: SweepPlan
    rows: list[dict]
    wall_time_s: float
    executor: str
    chains: int
    skipped: int
    sensitivity: dict | None = None
    figures: list = field(default_factory=list)
    wind_study: dict | None = None
    #: the numbers of the studies run after the points (their ``SweepStudy.name``; the
    #: sensitivity and the wind study are also the attributes of those names)
    studies: dict = field(default_factory=dict)

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if not r.get("success")]

    @property
    def missing(self) -> list[str]:
        return [r["key"] for r in self.rows if r.get("status") == "missing"]


SWEEP_MARK = "sweep.json"


def is_sweep_folder(path: Path) -> bool:
    """True if ``path`` holds a sweep that ski_ocp wrote: its ``sweep.json`` mark, or (sweeps
    written before the mark) a ``points/`` folder beside a ``summary.csv``."""
    path = Path(path)
    try:
        mark = json.loads((path / SWEEP_MARK).read_text(encoding="utf-8"))
        if isinstance(mark, dict) and mark.get("written_by") == WRITTEN_BY:
            return True
    except (OSError, ValueError):
        pass
    return (path / "points").is_dir() and (path / "summary.csv").is_file()


def _clean_point_staging(pdir: Path) -> None:
    """Temporary point files (``.KEY.json.XXXX``) of a killed sweep are never read; drop them."""
    for p in pdir.glob(".*"):
        if p.is_file() and (".json." in p.name or ".csv." in p.name):
            p.unlink(missing_ok=True)


def collect(plan: SweepPlan) -> list[dict]:
    """One row per point of the sweep, rebuilt from the point files (grid order)."""
    rows = []
    order = sorted(plan.points, key=lambda p: tuple(v for _, v in p.values))
    for p in order:
        rec = read_point(plan.out, p.key, plan.point_hash[p.key])
        row = {"key": p.key, **{path: v for path, v in p.values}}
        if rec is None:
            row.update(status="missing", success=False, reason="not computed")
        else:
            row.update({k: rec.get(k) for k in point_fields(plan.kind) if k != "key"})
            row["attempts"] = len(rec.get("attempts") or [])
            if rec.get("restarted"):
                row["restarted"] = rec["restarted"]
        rows.append(row)
    return rows


def write_summary(plan: SweepPlan, rows: list[dict]) -> Path:
    cols = ["key"] + [a.path for a in plan.axes] + [c for c in point_fields(plan.kind)
                                                      if c != "key"]
    path = plan.out / "summary.csv"
    write_atomic(path, rows_text(rows, cols))
    return path


def read_summary(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# --------------------------------------------------------------------------- reporting
def _fmt(v, spec=".3f"):
    return "—" if v is None else format(v, spec)


def write_readme(result: SweepResult) -> Path:
    plan, rows = result.plan, result.rows
    chain = chain_named(plan.kind)
    studies = chain.studies if chain is not None else ()
    ok = [r for r in rows if r.get("success")]
    axes = ", ".join(f"{a.path} ∈ {{{', '.join(format_value(v) for v in a.values)}}}"
                     for a in plan.axes)
    try:
        source = os.path.relpath(plan.source)
    except ValueError:
        source = plan.source
    lines = [f"# Sweep `{plan.name}`", "",
             f"Problem `{source}`" + (f" with {' '.join(plan.overrides)}"
                                           if plan.overrides else ""), "",
             f"Varied: {axes} — {len(rows)} points, {len(ok)} solved, "
             f"{len(rows) - len(ok)} failed.", "",
             f"Run: {result.executor}, {result.chains} chain(s), {result.skipped} point(s) "
             f"resumed from files, wall time of this invocation {result.wall_time_s:.1f} s; "
             f"sum of the points' solve times "
             f"{sum(r.get('solve_time_s') or 0 for r in rows):.1f} s.",
             "",
             "Files: `summary.csv` (one row per point), `points/<key>.json` and "
             "`points/<key>.csv` (each point's record and trajectory), figures `*.png`"
             # a study's files only where it ran (the hill's safety needs a landing)
             + "".join(f", {s.files}" for s in studies
                       if s.files and result.studies.get(s.name)) + ".", ""]
    if chain is not None and chain.readme_table:
        lines += resolve(chain.readme_table)(rows)
    else:
        lines += _readme_table(rows)
    failed = [r for r in rows if not r.get("success")]
    if failed:
        lines += ["", "Failed points:"] + [f"- {r['key']}: {r.get('reason')}" for r in failed]
    restarted = [r for r in rows if r.get("restarted")]
    if restarted:
        lines += ["", "Restarted on a better branch (a cold solve at the chain's end beat the "
                  "continued point):"] + [f"- {r['key']}: {r['restarted']}" for r in restarted]
    for study in studies:
        numbers = result.studies.get(study.name)
        if numbers and study.readme:
            lines += resolve(study.readme)(numbers)
    path = plan.out / "README.md"
    write_atomic(path, "\n".join(lines) + "\n")
    return path


def _readme_table(rows) -> list[str]:
    """The README's table of the points of a sweep whose chain has none of its own."""
    lines = ["| point | status | start | distance [m] | flight time [s] | iterations | "
             "solve [s] | max interval defect |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['key']} | {r.get('status')} | {r.get('start') or ''} | "
                     f"{_fmt(r.get('distance_m'))} | {_fmt(r.get('flight_time_s'))} | "
                     f"{r.get('iterations') if r.get('iterations') is not None else ''} | "
                     f"{_fmt(r.get('solve_time_s'), '.2f')} | "
                     f"{_fmt(r.get('max_interval_defect'), '.1e')} |")
    return lines


def study_lines(result: SweepResult) -> list[str]:
    """The command line's summary lines of the sweep's studies."""
    chain = chain_named(result.plan.kind)
    out = []
    for study in chain.studies if chain is not None else ():
        numbers = result.studies.get(study.name)
        if numbers and study.lines:
            out += resolve(study.lines)(numbers)
    return out
