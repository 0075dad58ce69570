"""Figures of a saved result folder, drawn by the sport that wrote it."""

from __future__ import annotations

import json
from pathlib import Path

from ski_ocp.jumper.measured_plots import measured_figures
from ski_ocp.jumper.plots import jumper_figures
from ski_ocp.results.tables import read_csv
from ski_ocp.skier.plots import skier_figures


def plot_result_dir(result_dir) -> list[Path]:
    """Draw every figure of a result folder; returns the PNG paths."""
    result_dir = Path(result_dir)
    summary = json.loads((result_dir / "solution.json").read_text())
    tr = read_csv(result_dir / "trajectory.csv")
    if summary.get("kind") == "skier":
        skier_figures(result_dir, summary, tr)
    else:
        jumper_figures(result_dir, summary, tr)
        if summary.get("task") in ("inverse-dynamics", "track"):
            measured_figures(result_dir, summary, tr)
    return sorted(result_dir.glob("*.png"))


def save_result(result, out, *, figures: bool = True) -> Path:
    """Write a result folder (``RunResult.save``), then draw its figures into it."""
    where = result.save(out)
    if figures:
        plot_result_dir(where)
    return where
