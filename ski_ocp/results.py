"""Result folders: ``solution.json``, ``trajectory.csv``, extra tables and figures.

A run is first written into a temporary sibling folder and moved into place only when it is
complete, so a crash never leaves a half-written result. A run that did not succeed is kept
apart, in ``<out>.failed/``, and never replaces a good result in ``<out>/``.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__


@dataclass
class RunResult:
    """What a run produced, independent of how it is stored."""
    kind: str                      # 'jumper' or 'skier'
    task: str
    success: bool
    summary: dict                  # goes to solution.json (numbers, status, timings)
    columns: dict[str, np.ndarray]  # trajectory.csv, in order
    units: dict[str, str] = field(default_factory=dict)
    tables: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # extra CSVs

    def brief(self) -> dict:
        """The one JSON object ``--json`` prints."""
        keys = ("problem", "status", "success", "objective", "iterations", "solve_time_s",
                "distance_m", "flight_time_s", "max_constraint_drift", "final_speed_mps",
                "max_interval_defect", "touch_point")
        out = {k: self.summary[k] for k in keys if k in self.summary}
        out["output"] = self.summary.get("output")
        return out


def versions() -> dict:
    import casadi
    return {"ski_ocp": __version__, "casadi": casadi.__version__, "ipopt": ipopt_version(),
            "python": platform.python_version(), "numpy": np.__version__}


def ipopt_version() -> str:
    """Ipopt's version as bundled in CasADi, read off the shared library's file name."""
    import casadi as ca
    for cand in sorted(Path(ca.__file__).parent.glob("libipopt.so.*")):
        parts = cand.name.split(".so.")[-1]
        if parts.count(".") == 2:
            return parts
    return "unknown (bundled with casadi " + ca.__version__ + ")"


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def dumps(obj) -> str:
    return json.dumps(_jsonable(obj), indent=2)


def csv_text(columns: dict[str, np.ndarray]) -> str:
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float).ravel() for n in names])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in data:
        w.writerow([f"{v:.10g}" for v in row])
    return buf.getvalue()


def read_csv(path) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    names, body = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    return {n: body[:, i] for i, n in enumerate(names)}


def write_atomic(path: Path, text: str):
    """Write a file by temporary file + rename (never a half-written file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def failed_dir(out: Path) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".failed")


def save(result: RunResult, out: Path, *, figures: bool = True) -> Path:
    """Write a complete result folder atomically; return where it went.

    Successful runs replace ``out``; failed runs go to ``out.failed`` and leave ``out`` as is.
    """
    out = Path(out)
    target = out if result.success else failed_dir(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix="." + target.name + ".tmp-", dir=target.parent))
    try:
        summary = dict(result.summary)
        summary["output"] = str(target)
        summary.setdefault("kind", result.kind)
        summary.setdefault("task", result.task)
        summary["success"] = bool(result.success)
        summary.setdefault("versions", versions())
        summary["units"] = result.units
        result.summary["output"] = str(target)
        (staging / "solution.json").write_text(dumps(summary) + "\n")
        (staging / "trajectory.csv").write_text(csv_text(result.columns))
        for name, table in result.tables.items():
            (staging / name).write_text(csv_text(table))
        if figures:
            from .plots import plot_result_dir
            plot_result_dir(staging)
        old = None
        if target.exists():
            old = target.with_name("." + target.name + ".old-" + next(tempfile._get_candidate_names()))
            os.replace(target, old)
        os.replace(staging, target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return target


def load(result_dir: Path) -> tuple[dict, dict[str, np.ndarray]]:
    result_dir = Path(result_dir)
    summary = json.loads((result_dir / "solution.json").read_text())
    return summary, read_csv(result_dir / "trajectory.csv")
