"""Figures of the table phase and the whole jump, drawn from a result's numbers only (in
memory or read back from its folder).

``table_sticks`` (the jumper on the table at true scale, the table's line and edge),
``table_forces`` (the snow's normal force N in body weights and its centre of pressure c along
the ski, between the ski's tail and the nearer of its tip and the edge), ``jump_joints`` (the
relative joint angles and the joint torques across both phases, the edge marked). Conventions:
``docs/FIGURES.md``.
"""

from __future__ import annotations

import math

import numpy as np

from ski_ocp.results.figures import bound_lines, label_axes, subplots

DEG = 180.0 / np.pi
KNEE_JOINTS = (("Ta", "ankle Ta", "ankle_torque", "theta", "theta (ankle)", "theta_deg"),
               ("Tk", "knee Tk", "knee_torque", "kappa", "kappa (knee)", "kappa_deg"),
               ("Th", "hip Th", "hip_torque", "sigma", "sigma (hip)", "sigma_deg"),
               ("Ts", "shoulder Ts", "shoulder_torque", "phi", "phi (shoulder)", "phi_deg"))
COLOURS = ("tab:blue", "tab:purple", "tab:orange", "tab:green")
SEGMENTS = (("skis", ("ski_tail", "ski_tip"), "k", 1.6),
            ("shanks + thighs", ("ankle", "knee", "hip"), "tab:red", 1.8),
            ("torso", ("hip", "shoulder"), "tab:brown", 1.8),
            ("arms", ("shoulder", "wrist"), "tab:orange", 1.4))


def _title(summary):
    description = summary.get("description", "").split(" - ")[0]
    return f"{summary.get('problem', '')}: {description}"


def _table_rows(tr):
    on = np.asarray(tr.get("on_table", np.ones_like(tr["t"]))) > 0.5
    return np.flatnonzero(on)


def _table(summary):
    rp = summary.get("resolved_problem") or {}
    spec = rp.get("table") or {}
    return math.radians(spec.get("angle_deg", 10.0)), spec.get("length", 6.0)


def table_sticks(summary, tr, n_figures: int = 9):
    """The jumper on the table at true scale, from the in-run crouch to the edge."""
    rows = _table_rows(tr)
    gamma, length = _table(summary)
    fig, ax = subplots(1, 1, figsize=(12, 4.2))
    xs = np.array([-length * math.cos(gamma), 0.0])
    ax.plot(xs, -xs * math.tan(gamma), color="0.4", lw=3,
            label=f"table ({math.degrees(gamma):g}°, {length:g} m)")
    inrun = np.array([xs[0] - 1.5, xs[0]])
    ax.plot(inrun, -inrun * math.tan(gamma), color="0.4", lw=1.5, ls="--", label="in-run")
    ax.plot([0, 3], [0, -3 * math.tan(gamma)], color="0.4", lw=1, ls=":",
            label="table's line beyond the edge")
    ax.plot([0], [0], "v", color="k", ms=7, label="edge T = (0, 0)")
    frames = rows[np.linspace(0, rows.size - 1, n_figures).round().astype(int)]
    for j, k in enumerate(frames):
        alpha = 0.35 + 0.65 * j / max(1, len(frames) - 1)
        for seg, names, colour, lw in SEGMENTS:
            ax.plot([tr[f"x_{n}"][k] for n in names], [tr[f"y_{n}"][k] for n in names],
                    color=colour, lw=lw, alpha=alpha, label=seg if j == len(frames) - 1 else None)
        ax.text(tr["x_ankle"][k], tr["y_ankle"][k] - 0.25, f"{tr['t'][k]:.2f} s", fontsize=7,
                ha="center")
    ax.plot(tr["x_cm"][rows], tr["y_cm"][rows], color="tab:gray", lw=0.8, ls="--",
            label="centre of mass")
    ax.set_aspect("equal")
    label_axes(ax, "x [m]", "y [m]", "On the table: from the in-run crouch to the edge "
               "(true scale, later figures darker)", fontsize=8)
    fig.suptitle(_title(summary))
    return fig


def table_forces(summary, tr):
    """N(t) in body weights (m g cos γ) and c(t) with the ski's extent and the edge."""
    rows = _table_rows(tr)
    gamma, _ = _table(summary)
    rp = summary.get("resolved_problem") or {}
    ski = (rp.get("jumper") or {}).get("ski_length", 2.57)
    t = tr["t"][rows]
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.4))
    mass = summary.get("jumper_mass_kg") or 72.5
    weight = mass * 9.81 * math.cos(gamma)
    a1.plot(t, tr["N"][rows] / weight, color="tab:blue", label="N / (m g cos γ)")
    a1.axhline(1.0, color="k", lw=0.6, ls=":", label="body weight normal to the table")
    a1.axhline(0.0, color="k", lw=0.6)
    label_axes(a1, "t [s]", "normal force [body weights]", "Snow's normal force on the skis",
               fontsize=8)
    tail_to_edge = np.hypot(tr["x_ski_tail"][rows], tr["y_ski_tail"][rows])
    a2.fill_between(t, 0.0, np.minimum(ski, tail_to_edge), color="tab:green", alpha=0.15,
                    label="ski on the table (tail to the nearer of tip and edge)")
    a2.plot(t, np.full(t.size, ski), color="k", lw=0.8, ls="--", label=f"ski tip ({ski:g} m)")
    a2.plot(t, tail_to_edge, color="tab:red", lw=0.8, ls="--", label="the edge")
    a2.plot(t, tr["c"][rows], color="tab:blue", lw=1.6, label="centre of pressure c")
    a2.set_ylim(-0.1, max(ski, 1.0) + 0.3)
    label_axes(a2, "t [s]", "distance along the ski from the tail [m]",
               "Centre of pressure", fontsize=8)
    fig.suptitle(_title(summary))
    return fig


def jump_joints(summary, tr):
    """Joint torques (top) and relative joint angles (bottom), on the table (left, to the edge)
    and in the air (right, from the edge), bounds dashed."""
    t = tr["t"]
    rp = summary.get("resolved_problem") or {}
    torques = {k: (v.get("lb"), v.get("ub")) for k, v in (rp.get("controls") or {}).items()}
    limits = {k: tuple(v) for k, v in (rp.get("joint_limits") or {}).items()
              if isinstance(v, (list, tuple)) and k.endswith("_deg")}
    on = np.asarray(tr["on_table"]) > 0.5
    edge = summary.get("table_time_s", float(t[on][-1]) if on.any() else 0.0)
    fig, axes = subplots(2, 2, figsize=(13, 8), gridspec_kw={"width_ratios": [1, 2]},
                         sharey="row")
    for col_index, (rows, where) in enumerate(((on, "on the table"), (~on, "in the air"))):
        a1, a2 = axes[0][col_index], axes[1][col_index]
        rows = np.flatnonzero(rows)
        if col_index == 1 and on.any():          # the air starts at the edge's state
            rows = np.concatenate([[np.flatnonzero(on)[-1]], rows])
        for (col, label, ctrl, ang, alabel, lim), c in zip(KNEE_JOINTS, COLOURS):
            if col in tr:
                a1.step(t[rows], tr[col][rows], where="post", color=c, label=label)
                # with torque generators the box bounds hold only at the ankle in the air
                # (the envelopes: generators.png)
                boxed = "a_knee_ext" not in tr or (col == "Ta" and col_index == 1)
                if ctrl in torques and boxed:
                    bound_lines(a1, torques[ctrl], color=c, lw=0.7)
            if ang in tr:
                a2.plot(t[rows], tr[ang][rows] * DEG, color=c, label=alabel)
                bounds = limits.get(lim)
                if bounds and ang == "theta" and col_index == 0:
                    bounds = (bounds[0], rp.get("joint_limits", {}).get("table_theta_max_deg",
                                                                        bounds[1]))
                if bounds:
                    bound_lines(a2, bounds, color=c, lw=0.7)
        for ax in (a1, a2):
            ax.axvline(edge, color="k", lw=1.0, ls="-.", label=f"edge ({edge:.3f} s)")
        label_axes(a1, "t [s]", "joint torque [N m]", f"Joint torques {where} (bounds dashed)",
                   fontsize=7)
        label_axes(a2, "t [s]", "relative joint angle [deg]",
                   f"Joint angles {where} (limits dashed)", fontsize=7)
    fig.suptitle(_title(summary))
    return fig


def jump_figures(summary, tr, tables) -> list:
    """The table and whole-jump figures of a result, (file name, draw) pairs."""
    del tables
    figures = [("table_sticks.png", lambda: table_sticks(summary, tr)),
               ("table_forces.png", lambda: table_forces(summary, tr))]
    if summary.get("task") == "jump":
        figures.append(("jump_joints.png", lambda: jump_joints(summary, tr)))
    return figures
