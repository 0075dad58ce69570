"""Figures drawn from a saved result folder only (no model needed), like the seeds' figures.

Jumper: trajectory with stick figures over the hill (seed Fig. 6), segment angles AS/AL/AT/AU
(Figs. 5, 8), ski angle, flight-path angle and angle of attack (Fig. 7a), joint torques,
aerodynamic forces and angular momentum with the pitching moment (Fig. 7b).
Skier: CoM path and speed, reaction forces, push force (fit over data, or optimal profile).
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .results import read_csv  # noqa: E402

DEG = 180.0 / np.pi


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _title(summary):
    name = summary.get("problem", "")
    bits = []
    if summary.get("distance_m") is not None:
        bits.append(f"{summary['distance_m']:.2f} m")
    if summary.get("flight_time_s") is not None:
        bits.append(f"{summary['flight_time_s']:.2f} s")
    return name + (" — " + ", ".join(bits) if bits else "")


# --------------------------------------------------------------------------- jumper
def jumper_trajectory(summary, tr, hill, path, n_figures=12):
    fig, ax = plt.subplots(figsize=(11, 6.2))
    if hill is not None:
        ax.fill_between(hill["x"], hill["y"], hill["y"].min() - 5, color="0.9")
        ax.plot(hill["x"], hill["y"], color="0.35", lw=1.2, label="hill profile")
    ax.plot(tr["x_cm"], tr["y_cm"], color="tab:blue", lw=1, ls="--", label="centre of mass")
    t = tr["t"]
    idx = np.unique(np.round(np.linspace(0, len(t) - 1, n_figures)).astype(int))
    for k in idx:
        ax.plot([tr["x_ski_tail"][k], tr["x_ski_tip"][k]],
                [tr["y_ski_tail"][k], tr["y_ski_tip"][k]], color="k", lw=1.6)
        xs = [tr[f"x_{p}"][k] for p in ("ankle", "hip", "shoulder", "wrist")]
        ys = [tr[f"y_{p}"][k] for p in ("ankle", "hip", "shoulder", "wrist")]
        ax.plot(xs[:3], ys[:3], color="tab:red", lw=1.8)
        ax.plot(xs[2:], ys[2:], color="tab:orange", lw=1.4)
    xmax = max(np.max(tr["x_ski_tip"]), np.max(tr["x_cm"])) + 10
    ax.set_xlim(-5, xmax)
    if hill is not None:
        sel = hill["x"] <= xmax
        ax.set_ylim(hill["y"][sel].min() - 5, max(np.max(tr["y_ski_tip"]), 0) + 5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Trajectory and stick figures (seed Fig. 6): " + _title(summary))
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    _save(fig, path)


def jumper_angles(summary, tr, path):
    t = tr["t"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.6))
    for name, label in (("th1", "AS (skis)"), ("th2", "AL (legs)"), ("th3", "AT (torso)"),
                        ("th4", "AU (arms)")):
        a1.plot(t, tr[name] * DEG, label=label)
    a1.set_xlabel("t [s]")
    a1.set_ylabel("segment angle from +x [deg]")
    a1.set_title("Segment angles (seed Figs. 5, 8)")
    a1.legend()
    a1.grid(alpha=0.3)
    a2.plot(t, tr["th1"] * DEG, label="ski angle th1")
    a2.plot(t, tr["th0"] * DEG, label="flight-path angle th0")
    a2.plot(t, tr["alpha"] * DEG, ls=":", lw=2, label="angle of attack alpha")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("[deg]")
    a2.set_title("Ski, flight-path and attack angles (seed Fig. 7a)")
    a2.legend()
    a2.grid(alpha=0.3)
    fig.suptitle(_title(summary))
    _save(fig, path)


def jumper_torques(summary, tr, path):
    t = tr["t"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.4))
    for name, label in (("Ta", "ankle Ta"), ("Th", "hip Th"), ("Ts", "shoulder Ts")):
        a1.step(t, tr[name], where="post", label=label)
    a1.set_xlabel("t [s]")
    a1.set_ylabel("joint torque [N m]")
    a1.set_title("Joint torques")
    a1.legend()
    a1.grid(alpha=0.3)
    for name, label in (("theta", "theta (ankle)"), ("sigma", "sigma (hip)"),
                        ("phi", "phi (shoulder)")):
        a2.plot(t, tr[name] * DEG, label=label)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("relative joint angle [deg]")
    a2.set_title("Joint angles (seed eq. 12)")
    a2.legend()
    a2.grid(alpha=0.3)
    fig.suptitle(_title(summary))
    _save(fig, path)


def jumper_aero(summary, tr, path):
    t = tr["t"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.4))
    a1.plot(t, tr["L"], label="lift L")
    a1.plot(t, tr["D"], label="drag D")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("[N]")
    a1.set_title("Aerodynamic forces")
    a1.legend()
    a1.grid(alpha=0.3)
    a2.plot(t, tr["H"], label="angular momentum about CM [kg m²/s]")
    a2.plot(t, tr["PM"], ls="--", label="pitching moment PM [N m]")
    a2.set_xlabel("t [s]")
    a2.set_title("Angular momentum and pitching moment (seed Fig. 7b)")
    a2.legend()
    a2.grid(alpha=0.3)
    fig.suptitle(_title(summary))
    _save(fig, path)


def jumper_figures(result_dir: Path, summary, tr):
    hill = read_csv(result_dir / "hill.csv") if (result_dir / "hill.csv").exists() else None
    jumper_trajectory(summary, tr, hill, result_dir / "trajectory.png")
    jumper_angles(summary, tr, result_dir / "angles.png")
    jumper_torques(summary, tr, result_dir / "torques.png")
    jumper_aero(summary, tr, result_dir / "aerodynamics.png")


# --------------------------------------------------------------------------- skier
def skier_figures(result_dir: Path, summary, tr):
    from .skier_plots import skier_figures as draw
    draw(result_dir, summary, tr)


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
