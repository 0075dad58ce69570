"""Figures of a saved result folder, drawn by the sport that wrote it."""

from __future__ import annotations

import json
from pathlib import Path

from ski_ocp.jumper.plots import jumper_figures
from ski_ocp.results.tables import read_csv
from ski_ocp.skier.plots import skier_figures


def plot_result_dir(result_dir, formats=None) -> list[Path]:
    """Draw every figure of a result folder; returns the files written.

    ``formats`` (e.g. ``("svg",)`` or ``("png", "svg")``) chooses the file formats; the
    default is PNG only (see docs/FIGURES.md)."""
    result_dir = Path(result_dir)
    summary = json.loads((result_dir / "solution.json").read_text())
    tr = read_csv(result_dir / "trajectory.csv")
    if summary.get("kind") == "skier":
        paths = skier_figures(result_dir, summary, tr, formats=formats)
    else:
        paths = jumper_figures(result_dir, summary, tr, formats=formats)
    return sorted(paths)


def save_result(result, out, *, figures: bool = True, formats=None) -> Path:
    """Write a result folder (``RunResult.save``), then draw its figures into it."""
    where = result.save(out)
    if figures:
        plot_result_dir(where, formats=formats)
    return where
