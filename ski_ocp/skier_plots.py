"""Skier figures from a saved result folder: CoM path and speed, forces, push fit, energy."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .plots import label_axes  # noqa: E402
from .results import read_csv  # noqa: E402


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _ref(result_dir):
    p = Path(result_dir) / "reference_no_push.csv"
    return read_csv(p) if p.exists() else None


def com_path_and_speed(result_dir, summary, tr, ref):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.4))
    a1.plot(tr["x_cm"], tr["y_cm"], label="with push")
    if ref is not None:
        a1.plot(ref["x_cm"], ref["y_cm"], ls="--", label="no-push reference")
    label_axes(a1, "X [m] (forward)", "Y [m] (left)", "CoM path (top view)")
    a2.plot(tr["t"], tr["vx_cm"], label="CoM X speed (push)")
    a2.plot(tr["t"], tr["speed_cm"], label="CoM speed (push)")
    if ref is not None:
        a2.plot(ref["t"], ref["vx_cm"], ls="--", label="CoM X speed (no push)")
    label_axes(a2, "t [s]", "[m/s]", "CoM speed")
    fig.suptitle(summary.get("problem", ""))
    _save(fig, Path(result_dir) / "com.png")


def forces(result_dir, summary, tr):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.4))
    for name in [c for c in tr if c.startswith("reaction_") and c.endswith("_z")]:
        a1.plot(tr["t"], tr[name], label=name[9:-2] + " (z)")
    a1.plot(tr["t"], tr["N"], ls="--", color="k", label="snow normal reaction N")
    label_axes(a1, "t [s]", "[N]", "Reaction forces on the upper body / snow", fontsize=8)
    fr = np.sqrt(tr["friction_x"] ** 2 + tr["friction_y"] ** 2 + tr["friction_z"] ** 2)
    dr = np.sqrt(tr["drag_x"] ** 2 + tr["drag_y"] ** 2 + tr["drag_z"] ** 2)
    a2.plot(tr["t"], fr, label="|snow friction|")
    a2.plot(tr["t"], dr, label="|air drag|")
    label_axes(a2, "t [s]", "[N]", "Resistive forces")
    fig.suptitle(summary.get("problem", ""))
    _save(fig, Path(result_dir) / "forces.png")


def push_fit(result_dir, summary):
    p = Path(result_dir) / "force_fit.csv"
    if not p.exists():
        return
    ft = read_csv(p)
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    for k, c in (("Fx", "tab:blue"), ("Fy", "tab:orange"), ("Fz", "tab:green")):
        ax.plot(ft["t"], ft[f"{k}_data"], ".", ms=3, color=c, alpha=0.5, label=f"{k} data")
        ax.plot(ft["t"], ft[f"{k}_fit"], color=c, label=f"{k} Fourier fit")
    label_axes(ax, "t from stroke start [s]", "force in the ski frame [N]",
               "Force-binding data (SYNTHETIC) and Fourier fit (seed Fig. 2.16)",
               fontsize=8, ncol=2)
    _save(fig, Path(result_dir) / "push_fit.png")


def skier_figures(result_dir, summary, tr):
    ref = _ref(result_dir)
    com_path_and_speed(result_dir, summary, tr, ref)
    forces(result_dir, summary, tr)
    push_fit(result_dir, summary)
    extra = Path(result_dir) / "optimal_push.csv"
    if extra.exists():
        from .skier_ocp_plots import optimal_figures
        optimal_figures(result_dir, summary, tr, ref)
