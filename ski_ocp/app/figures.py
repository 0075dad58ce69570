"""Figures of a saved result folder, drawn by the sport that wrote it."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ski_ocp.jumper.jump_plots import jump_figures
from ski_ocp.jumper.measured_plots import measured_figures
from ski_ocp.jumper.plots import jumper_figures
from ski_ocp.results.tables import dumps, read_csv, write_atomic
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
        if summary.get("task") in ("inverse-dynamics", "track"):
            paths = list(paths) + measured_figures(result_dir, summary, tr, formats=formats)
        if summary.get("task") in ("jump", "table"):
            paths = list(paths) + jump_figures(result_dir, summary, tr, formats=formats)
    return sorted(paths)


def save_result(result, out, *, figures: bool = True, formats=None) -> Path:
    """Write a result folder (``RunResult.save``), then draw its figures into it
    (:func:`draw_figures`)."""
    where = result.save(out)
    if figures:
        draw_figures(where, formats=formats)
    return where


def draw_figures(where: Path, formats=None) -> str | None:
    """Draw the figures of a complete result folder. A figure that cannot be drawn (e.g. a
    failed iterate full of NaN) is skipped with a note on stderr and in ``solution.json``
    (``figures_note``), which is returned; the figures drawn before it stay."""
    try:
        plot_result_dir(where, formats=formats)
    except (ValueError, ArithmeticError, RuntimeError, OSError, KeyError, TypeError,
            IndexError) as exc:
        note = f"figures not drawn: {type(exc).__name__}: {exc}".splitlines()[0]
        print(f"ski-ocp: note: {where}: {note}", file=sys.stderr)
        summary = json.loads((Path(where) / "solution.json").read_text())
        summary["figures_note"] = note
        write_atomic(Path(where) / "solution.json", dumps(summary) + "\n")
        return note
    return None
