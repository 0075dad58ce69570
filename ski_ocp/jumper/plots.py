"""Figures drawn from a saved result folder only (no model needed), like the seeds' figures.

Jumper: trajectory with stick figures over the hill (seed Fig. 6), segment angles AS/AL/AT/AU
(Figs. 5, 8), ski angle, flight-path angle and angle of attack (Fig. 7a), joint torques,
aerodynamic forces and angular momentum with the pitching moment (Fig. 7b).
Skier: CoM path and speed, reaction forces, push force (fit over data, or optimal profile).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ski_ocp.results.figures import label_axes, save_figure, subplots
from ski_ocp.results.tables import read_csv

DEG = 180.0 / np.pi


def _title(summary):
    name = summary.get("problem", "")
    bits = []
    if summary.get("distance_m") is not None:
        bits.append(f"{summary['distance_m']:.2f} m")
    if summary.get("flight_time_s") is not None:
        bits.append(f"{summary['flight_time_s']:.2f} s")
    return name + (" — " + ", ".join(bits) if bits else "")


# --------------------------------------------------------------------------- jumper
def _stick(ax, tr, k, magnify=1.0, alpha=1.0):
    """One stick figure (skis, legs+torso, arms), optionally magnified about the CM."""
    cx, cy = tr["x_cm"][k], tr["y_cm"][k]

    def pt(name):
        return (cx + magnify * (tr[f"x_{name}"][k] - cx), cy + magnify * (tr[f"y_{name}"][k] - cy))
    tail, tip = pt("ski_tail"), pt("ski_tip")
    body = [pt(n) for n in ("ankle", "hip", "shoulder")]
    arm = [pt(n) for n in ("shoulder", "wrist")]
    ax.plot([tail[0], tip[0]], [tail[1], tip[1]], color="k", lw=1.6, alpha=alpha)
    ax.plot(*zip(*body), color="tab:red", lw=1.8, alpha=alpha)
    ax.plot(*zip(*arm), color="tab:orange", lw=1.4, alpha=alpha)


def jumper_trajectory(summary, tr, hill, path, n_figures=11, magnify=3.0):
    fig, (ax, az) = subplots(2, 1, figsize=(11, 10), gridspec_kw={"height_ratios": [1.5, 1]})
    t = tr["t"]
    xmax = max(np.max(tr["x_ski_tip"]), np.max(tr["x_cm"])) + 10
    for a in (ax, az):
        if hill is not None:
            a.fill_between(hill["x"], hill["y"], hill["y"].min() - 5, color="0.9")
            a.plot(hill["x"], hill["y"], color="0.35", lw=1.2, label="hill profile")
        a.plot(tr["x_cm"], tr["y_cm"], color="tab:blue", lw=1, ls="--", label="centre of mass")
        a.set_aspect("equal")
        a.set_xlabel("x [m]")
        a.set_ylabel("y [m]")
        a.grid(alpha=0.3)
    idx = np.unique(np.round(np.linspace(0, len(t) - 1, n_figures)).astype(int))
    for k in idx:
        _stick(ax, tr, k, magnify)
    wind_arrows(ax, summary, tr)
    ax.set_xlim(-5, xmax)
    if hill is not None:
        sel = hill["x"] <= xmax
        ax.set_ylim(hill["y"][sel].min() - 5, max(np.max(tr["y_ski_tip"]), 0) + 6)
    ax.set_title("Trajectory (seed Fig. 6); stick figures every %.2f s, magnified ×%g about the CM"
                 " (so they may seem to cross the hill)\n%s"
                 % (t[-1] / max(len(idx) - 1, 1), magnify, _title(summary)))
    ax.legend(loc="upper right")
    # the landing at true scale: the last 0.6 s
    last = np.flatnonzero(t >= t[-1] - 0.6)
    for j, k in enumerate(last[:: max(len(last) // 6, 1)].tolist() + [len(t) - 1]):
        _stick(az, tr, k, 1.0, alpha=0.35 + 0.65 * j / 7)
    x0, x1 = tr["x_ski_tail"][last[0]] - 2, tr["x_ski_tip"][-1] + 2
    az.set_xlim(x0, x1)
    if hill is not None:
        sel = (hill["x"] >= x0) & (hill["x"] <= x1)
        az.set_ylim(hill["y"][sel].min() - 1, tr["y_shoulder"][last].max() + 1.5)
    az.set_title("Landing, true scale: last 0.6 s (touchdown: %s)"
                 % (summary.get("touch_point") or "—"))
    save_figure(fig, path)


def wind_arrows(ax, summary, tr, metres_per_mps=3.0):
    """Arrows of the wind at its stations (a constant wind: at the FIS measuring positions),
    drawn on the CM's path at that x; none in calm air."""
    stations = summary.get("wind_field") or []
    if not any(s["wx"] or s["wy"] for s in stations):
        return
    if len(stations) == 1:
        where = [m["x_m"] for m in summary.get("wind_measurements") or []]
        stations = [dict(stations[0], x=x) for x in where]
    order = np.argsort(tr["x_cm"])
    for k, s in enumerate(stations):
        x = s["x"]
        if not tr["x_cm"].min() - 5 <= x <= tr["x_cm"].max() + 5:
            continue
        y = float(np.interp(x, tr["x_cm"][order], tr["y_cm"][order])) + 4.0
        ax.annotate("", xy=(x + metres_per_mps * s["wx"], y + metres_per_mps * s["wy"]),
                    xytext=(x, y), arrowprops=dict(arrowstyle="->", color="tab:green", lw=1.6))
        ax.plot([x], [y], "o", color="tab:green", ms=3,
                label=f"wind ({metres_per_mps:g} m per m/s)" if k == 0 else None)
        ax.text(x, y + 1.0, f"{s['wx']:+.1f}", color="tab:green", fontsize=7, ha="center")


def jumper_angles(summary, tr, path):
    t = tr["t"]
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.6))
    for name, label in (("th1", "AS (skis)"), ("th2", "AL (legs)"), ("th3", "AT (torso)"),
                        ("th4", "AU (arms)")):
        a1.plot(t, tr[name] * DEG, label=label)
    label_axes(a1, "t [s]", "segment angle from +x [deg]", "Segment angles (seed Figs. 5, 8)")
    a2.plot(t, tr["th1"] * DEG, label="ski angle th1")
    a2.plot(t, tr["th0"] * DEG, label="flight-path angle th0")
    a2.plot(t, tr["alpha"] * DEG, ls=":", lw=2, label="angle of attack alpha")
    label_axes(a2, "t [s]", "[deg]", "Ski, flight-path and attack angles (seed Fig. 7a)")
    fig.suptitle(_title(summary))
    save_figure(fig, path)


def jumper_torques(summary, tr, path):
    t = tr["t"]
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.4))
    for name, label in (("Ta", "ankle Ta"), ("Th", "hip Th"), ("Ts", "shoulder Ts")):
        a1.step(t, tr[name], where="post", label=label)
    label_axes(a1, "t [s]", "joint torque [N m]", "Joint torques")
    for name, label in (("theta", "theta (ankle)"), ("sigma", "sigma (hip)"),
                        ("phi", "phi (shoulder)")):
        a2.plot(t, tr[name] * DEG, label=label)
    label_axes(a2, "t [s]", "relative joint angle [deg]", "Joint angles (seed eq. 12)")
    fig.suptitle(_title(summary))
    save_figure(fig, path)


def jumper_aero(summary, tr, path):
    t = tr["t"]
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.4))
    a1.plot(t, tr["L"], label="lift L")
    a1.plot(t, tr["D"], label="drag D")
    label_axes(a1, "t [s]", "[N]", "Aerodynamic forces")
    a2.plot(t, tr["H"], label="angular momentum about CM [kg m²/s]")
    a2.plot(t, tr["PM"], ls="--", label="pitching moment PM [N m]")
    a2.set_xlabel("t [s]")
    a2.set_title("Angular momentum and pitching moment (seed Fig. 7b)")
    a2.legend()
    a2.grid(alpha=0.3)
    fig.suptitle(_title(summary))
    save_figure(fig, path)


def jumper_figures(result_dir: Path, summary, tr):
    hill = read_csv(result_dir / "hill.csv") if (result_dir / "hill.csv").exists() else None
    jumper_trajectory(summary, tr, hill, result_dir / "trajectory.png")
    jumper_angles(summary, tr, result_dir / "angles.png")
    jumper_torques(summary, tr, result_dir / "torques.png")
    jumper_aero(summary, tr, result_dir / "aerodynamics.png")


# --------------------------------------------------------------------------- skier


