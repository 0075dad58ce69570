"""Skier figures from a saved result folder: CoM path and speed, forces, push fit; and the
optimal push stroke:

Each figure sets the optimum beside the no-push reference stroke (leg held at l(0)):
``push_profile.png`` (F_leg(t) beside the synthetic measured force shape; extension),
``push_com.png`` (CoM path, X speed, distance gained), ``push_resistance.png`` (snow friction,
normal force and air drag) and ``push_energy.png`` (energy budget and running works).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ski_ocp.results.figures import label_axes, save_figure, subplots
from ski_ocp.results.tables import read_csv


def _ref(result_dir):
    p = Path(result_dir) / "reference_no_push.csv"
    return read_csv(p) if p.exists() else None


def com_path_and_speed(result_dir, summary, tr, ref):
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.4))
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
    save_figure(fig, Path(result_dir) / "com.png")


def forces(result_dir, summary, tr):
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.4))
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
    save_figure(fig, Path(result_dir) / "forces.png")


def push_fit(result_dir, summary):
    p = Path(result_dir) / "force_fit.csv"
    if not p.exists():
        return
    ft = read_csv(p)
    fig, ax = subplots(figsize=(7.5, 4.4))
    for k, c in (("Fx", "tab:blue"), ("Fy", "tab:orange"), ("Fz", "tab:green")):
        ax.plot(ft["t"], ft[f"{k}_data"], ".", ms=3, color=c, alpha=0.5, label=f"{k} data")
        ax.plot(ft["t"], ft[f"{k}_fit"], color=c, label=f"{k} Fourier fit")
    label_axes(ax, "t from stroke start [s]", "force in the ski frame [N]",
               "Force-binding data (SYNTHETIC) and Fourier fit (seed Fig. 2.16)",
               fontsize=8, ncol=2)
    save_figure(fig, Path(result_dir) / "push_fit.png")


def skier_figures(result_dir, summary, tr):
    ref = _ref(result_dir)
    com_path_and_speed(result_dir, summary, tr, ref)
    forces(result_dir, summary, tr)
    push_fit(result_dir, summary)
    extra = Path(result_dir) / "optimal_push.csv"
    if extra.exists():
        optimal_figures(result_dir, summary, tr, ref)


OPT, REF = "tab:blue", "tab:gray"


def _weight(summary) -> float:
    rp = summary.get("resolved_problem", {}).get("skier", {})
    m = rp.get("ski_mass", 1.5) + rp.get("leg_mass", 3.5) + rp.get("body_mass", 70.0)
    return m * rp.get("g", 9.81)


def _norm(tr, kind):
    return np.sqrt(tr[f"{kind}_x"] ** 2 + tr[f"{kind}_y"] ** 2 + tr[f"{kind}_z"] ** 2)


def push_profile(result_dir, summary, tr, ref, opt):
    bw = _weight(summary)
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.4))
    a1.step(opt["t"], opt["F_leg"] / bw, where="pre", color=OPT, label="optimal F_leg (control)")
    a1.plot(opt["t"], opt["measured_Fz_synthetic"] / bw, color="tab:orange", ls=":",
            label="measured Fz shape (SYNTHETIC data)")
    a1.plot(opt["t"], opt["measured_shape_scaled"] / bw, color="tab:orange",
            label="same shape, scaled to the optimum's mean")
    a1.axhline(1.0, color="k", lw=0.8, ls="--", label="body weight")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("force / body weight")
    a1.set_title("Push profile")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot(tr["t"], tr["l"], color=OPT, label="extension l = |R3 - R1| (optimal)")
    a2.plot(tr["t"], tr["d"], color=OPT, ls="--", label="slider d = |R3 - R2| (optimal)")
    if ref is not None and "l" in ref:
        a2.plot(ref["t"], ref["l"], color=REF, label="l, no-push reference (held)")
    lo, hi = summary.get("resolved_problem", {}).get("control", {}).get("extension", (None, None))
    for b in (lo, hi):
        if b is not None:
            a2.axhline(b, color="k", lw=0.8, ls=":")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("[m]")
    a2.set_title("Leg extension (bounds dotted)")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    fig.suptitle(f"{summary.get('problem', '')}: peak {summary.get('peak_F_leg_N', float('nan')):.0f} N, "
                 f"push work {summary.get('energy_budget_J', {}).get('push_work_J', float('nan')):.1f} J")
    save_figure(fig, Path(result_dir) / "push_profile.png")


def push_com(result_dir, summary, tr, ref):
    fig, (a1, a2, a3) = subplots(1, 3, figsize=(15, 4.4))
    a1.plot(tr["x_cm"], tr["y_cm"], color=OPT, label="optimal push")
    a2.plot(tr["t"], tr["vx_cm"], color=OPT, label="CoM X speed, optimal")
    a2.plot(tr["t"], tr["speed_cm"], color=OPT, ls="--", label="CoM speed, optimal")
    if ref is not None:
        a1.plot(ref["x_cm"], ref["y_cm"], color=REF, ls="--", label="no-push reference")
        a2.plot(ref["t"], ref["vx_cm"], color=REF, label="CoM X speed, reference")
        a2.plot(ref["t"], ref["speed_cm"], color=REF, ls="--", label="CoM speed, reference")
        gain = (tr["x_cm"] - tr["x_cm"][0]) - np.interp(tr["t"], ref["t"], ref["x_cm"] - ref["x_cm"][0])
        a3.plot(tr["t"], 100 * gain, color=OPT)
    a1.set_xlabel("X [m] (forward)")
    a1.set_ylabel("Y [m] (left)")
    a1.set_title("CoM path (top view)")
    a1.legend(fontsize=8)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("[m/s]")
    a2.set_title("CoM speed")
    a2.legend(fontsize=8)
    a3.set_xlabel("t [s]")
    a3.set_ylabel("[cm]")
    a3.set_title("CoM X travel gained over the reference")
    for a in (a1, a2, a3):
        a.grid(alpha=0.3)
    fig.suptitle(f"{summary.get('problem', '')}: distance {summary.get('distance_m', float('nan')):.4f} m "
                 f"(reference {summary.get('no_push_distance_m', float('nan')):.4f} m), with glide "
                 f"+{summary.get('distance_with_glide_gain_percent', float('nan')):.2f} %")
    save_figure(fig, Path(result_dir) / "push_com.png")


def push_resistance(result_dir, summary, tr, ref):
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.4))
    a1.plot(tr["t"], _norm(tr, "friction"), color=OPT, label="|snow friction|, optimal")
    a1.plot(tr["t"], _norm(tr, "drag"), color=OPT, ls="--", label="|air drag|, optimal")
    a2.plot(tr["t"], tr["N"], color=OPT, label="snow normal reaction N, optimal")
    a2.step(tr["t"], tr["F_leg"], where="pre", color="tab:green", label="F_leg, optimal")
    if ref is not None:
        a1.plot(ref["t"], _norm(ref, "friction"), color=REF, label="|snow friction|, reference")
        a1.plot(ref["t"], _norm(ref, "drag"), color=REF, ls="--", label="|air drag|, reference")
        a2.plot(ref["t"], ref["N"], color=REF, label="N, reference")
    a2.axhline(_weight(summary), color="k", lw=0.8, ls=":", label="body weight")
    a1.set_title("Resistive forces")
    a2.set_title("Normal force (friction's N) and leg force")
    for a in (a1, a2):
        a.set_xlabel("t [s]")
        a.set_ylabel("[N]")
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    save_figure(fig, Path(result_dir) / "push_resistance.png")


def push_energy(result_dir, summary):
    e = summary.get("energy_budget_J", {})
    r = summary.get("no_push_energy_budget_J", {})
    labels = ["push work", "driver work", "-friction loss", "-drag loss", "-potential change",
              "kinetic change"]
    opt = [e.get("push_work_J", 0.0), e.get("driver_work_J", 0.0), -e.get("friction_loss_J", 0.0),
           -e.get("drag_loss_J", 0.0), -e.get("potential_change_J", 0.0), e.get("kinetic_change_J", 0.0)]
    ref = [0.0, r.get("driver_work_J", 0.0), -r.get("friction_loss_J", 0.0), -r.get("drag_loss_J", 0.0),
           -r.get("potential_change_J", 0.0), r.get("kinetic_change_J", 0.0)]
    fig, (a1, a2) = subplots(1, 2, figsize=(13, 4.6))
    x = np.arange(len(labels))
    a1.bar(x - 0.2, opt, 0.4, color=OPT, label="optimal push")
    a1.bar(x + 0.2, ref, 0.4, color=REF, label="no-push reference")
    a1.set_xticks(x, labels, rotation=20, fontsize=8)
    a1.axhline(0, color="k", lw=0.8)
    a1.set_ylabel("[J]")
    a1.set_title(f"Energy budget: first five sum to the last (residual "
                 f"{e.get('balance_residual_J', float('nan')):.1e} J)", fontsize=9)
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3, axis="y")
    p = Path(result_dir) / "work_budget.csv"
    if p.exists():
        wb = read_csv(p)
        for name in [k for k in wb if k.startswith("work_")]:
            a2.plot(wb["t"], wb[name], label=name[5:])
        a2.set_xlabel("t [s]")
        a2.set_ylabel("[J]")
        a2.set_title("Running work of each force (optimal stroke)")
        a2.legend(fontsize=8)
        a2.grid(alpha=0.3)
    save_figure(fig, Path(result_dir) / "push_energy.png")


def optimal_figures(result_dir, summary, tr, ref):
    opt = read_csv(Path(result_dir) / "optimal_push.csv")
    push_profile(result_dir, summary, tr, ref, opt)
    push_com(result_dir, summary, tr, ref)
    push_resistance(result_dir, summary, tr, ref)
    push_energy(result_dir, summary)
