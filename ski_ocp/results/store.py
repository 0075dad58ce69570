"""Result folders: ``solution.json``, ``trajectory.csv`` and extra tables.

A run is first written into a temporary sibling folder and moved into place only when it is
complete, so a crash never leaves a half-written result. A run that did not succeed is kept
apart, in ``<out>.failed/``, and never replaces a good result in ``<out>/``. Figures are not
drawn here (they are derived data, drawn afterwards from the saved folder).
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from ski_ocp.results.tables import csv_text, dumps, read_csv
from ski_ocp.version import __version__


def versions() -> dict:
    return {"ski_ocp": __version__, "casadi": ca.__version__, "ipopt": ipopt_version(),
            "python": platform.python_version(), "numpy": np.__version__}


def ipopt_version() -> str:
    """Ipopt's version as bundled in CasADi, read off the shared library's file name."""
    for cand in sorted(Path(ca.__file__).parent.glob("libipopt.so.*")):
        parts = cand.name.split(".so.")[-1]
        if parts.count(".") == 2:
            return parts
    return "unknown (bundled with casadi " + ca.__version__ + ")"


def failed_dir(out: Path) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".failed")


def save(result, out: Path) -> Path:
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
        old = None
        if target.exists():
            old = target.with_name("." + target.name + ".old-" + os.urandom(4).hex())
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
