"""Figures of a whole jump's landing, drawn from its result's tables only (``landing.csv``,
``hill.csv``): ``landing_sticks`` (the jumper's stick figures on the slope through the
landing phase, at true scale) and ``landing_forces`` (the snow's normal force N in body
weights and the knee's flexion against the time after touchdown). Conventions:
``docs/FIGURES.md``."""

from __future__ import annotations

import numpy as np

from ski_ocp.jumper.jump_plots import SEGMENTS
from ski_ocp.results.figures import subplots

G = 9.81


def _title(summary):
    return f"{summary.get('problem', '')}: the landing"


def landing_sticks(summary, landing, hill, n_sticks: int = 8, spacing: float = 2.2):
    """Stick figures of the landing phase in the slope's frame at the ankle (the slope
    horizontal, the snow's line drawn; one figure every ``spacing`` m along it, the
    touchdown first), true scale, with the time after touchdown above each."""
    del hill
    fig, ax = subplots(figsize=(11, 3.8))
    t = np.asarray(landing["t_landing"])
    picks = np.unique(np.linspace(0, t.size - 1, n_sticks).round().astype(int))
    for j, k in enumerate(picks):
        th1 = float(landing["th1"][k])
        tan = np.array([np.cos(th1), np.sin(th1)])        # the skis lie along the slope
        nor = np.array([-tan[1], tan[0]])
        ankle = np.array([landing["x_ankle"][k], landing["y_ankle"][k]])
        offset = j * spacing
        for name, pts, colour, lw in SEGMENTS:
            rel = [np.array([landing[f"x_{p}"][k], landing[f"y_{p}"][k]]) - ankle
                   for p in pts]
            ax.plot([offset + r @ tan for r in rel], [r @ nor for r in rel], color=colour,
                    lw=lw, label=name if j == 0 else None)
        ax.text(offset, 2.0, f"{t[k]:.2f} s", fontsize=8, ha="center")
    ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)
    ax.axhspan(-0.4, 0.0, color="0.92", zorder=0)
    ax.set_aspect("equal")
    ax.set_ylim(-0.4, 2.3)
    ax.set_xlabel(f"along the slope [m] (the figures {spacing:g} m apart; the ankle at each "
                  "figure's origin)")
    ax.set_ylabel("normal to the slope [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title(f"{_title(summary)}: the jumper in the slope's frame after touchdown")
    return fig


def landing_forces(summary, landing):
    """N [body weights] and the knee's flexion [deg] against the time after touchdown; the
    peak N marked, with the measured range of peak landing forces (1.1-5.3 BW per foot,
    Bessone et al. 2019) shaded."""
    fig, (ax1, ax2) = subplots(2, 1, figsize=(8, 6), sharex=True)
    t = np.asarray(landing["t_landing"])
    lm = summary.get("landing") or {}
    weight = float(lm.get("weight_N") or 0.0) or None
    N = np.asarray(landing["N"])
    bw = N / weight if weight else N / (G * _mass(summary))
    ax1.axhspan(1.1, 5.3, color="tab:green", alpha=0.08,
                label="measured peaks, 1.1-5.3 BW per foot (Bessone et al. 2019)")
    ax1.plot(t, bw, color="tab:blue", label="normal force N")
    if lm.get("peak_normal_force_bw") is not None:
        ax1.plot(lm["peak_normal_force_time_s"], lm["peak_normal_force_bw"], "o",
                 color="tab:red", label=f"peak {lm['peak_normal_force_bw']:.2f} BW at "
                 f"{lm['peak_normal_force_time_s']:.3f} s")
    ax1.set_ylabel("N [body weights m g]")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    ax1.set_title(f"{_title(summary)}: EFH {lm.get('efh_touchdown_m', float('nan')):.2f} m "
                  "at touchdown")
    ax2.plot(t, np.asarray(landing["kappa"]) * 180.0 / np.pi, color="tab:purple",
             label="knee flexion kappa")
    ax2.axhline(120.0, color="0.5", ls=":", lw=0.8, label="120 deg (bound at the end)")
    ax2.set_xlabel("time after touchdown [s]")
    ax2.set_ylabel("knee flexion [deg]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    return fig


def _mass(summary):
    links = ((summary.get("resolved_problem") or {}).get("jumper") or {}).get("links") or {}
    masses = [v for k, v in links.items() if k.startswith("m") and v]
    return sum(masses) if len(masses) >= 5 else 72.5


def landing_figures(summary, tr, tables) -> list:
    """The landing's figures of a whole jump with the landing phase (none without)."""
    del tr
    landing = tables.get("landing.csv")
    if not landing:
        return []
    hill = tables.get("hill.csv")
    return [("landing_sticks.png", lambda: landing_sticks(summary, landing, hill)),
            ("landing_forces.png", lambda: landing_forces(summary, landing))]
