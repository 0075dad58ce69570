"""Figures of a saved result folder, drawn by the sport that wrote it."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ski_ocp.jumper.plots import jumper_figures
from ski_ocp.results.tables import dumps, read_csv, write_atomic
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
    return sorted(result_dir.glob("*.png"))


def save_result(result, out, *, figures: bool = True) -> Path:
    """Write a result folder (``RunResult.save``), then draw its figures into it
    (:func:`draw_figures`)."""
    where = result.save(out)
    if figures:
        draw_figures(where)
    return where


def draw_figures(where: Path) -> str | None:
    """Draw the figures of a complete result folder. A figure that cannot be drawn (e.g. a
    failed iterate full of NaN) is skipped with a note on stderr and in ``solution.json``
    (``figures_note``), which is returned; the figures drawn before it stay."""
    try:
        plot_result_dir(where)
    except (ValueError, ArithmeticError, RuntimeError, OSError, KeyError) as exc:
        note = f"figures not drawn: {type(exc).__name__}: {exc}".splitlines()[0]
        print(f"ski-ocp: note: {where}: {note}", file=sys.stderr)
        summary = json.loads((Path(where) / "solution.json").read_text())
        summary["figures_note"] = note
        write_atomic(Path(where) / "solution.json", dumps(summary) + "\n")
        return note
    return None
