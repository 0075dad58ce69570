"""Figures of a steady skating cycle (docs/MODELLING.md, "Steady skating"; conventions:
docs/FIGURES.md):

``cycle_push.png`` the push profile F_leg(t) with its bound and the leg extension l(t) with
its range; ``cycle_energy.png`` the energy flow of one stroke as bars (push and the drivers'
positive work in, the drivers' negative work, friction, drag, potential change and the
transfer's loss out); ``cycle_top_view.png`` two consecutive strokes from above at equal scale
(ski A, ski B, body 3 and the CoM); with poles (V2), F_p(t) beside F_leg(t) in
``cycle_push.png``, the poles' work among the sources and ``cycle_poles.png``: the arms'
extension l(t) within its reach and side-view stick figures with the pole line. Sweeps over
slope or power: :func:`speed_curve`.
"""

from __future__ import annotations

import numpy as np

from ski_ocp.results.figures import bound_lines, label_axes, subplots
from ski_ocp.skier.animation import body_points

CYCLE_FIGURES = ("cycle_push.png", "cycle_energy.png", "cycle_top_view.png")


def _weight(summary) -> float:
    rp = summary.get("resolved_problem", {}).get("skier", {})
    m = rp.get("ski_mass", 1.5) + rp.get("leg_mass", 3.5) + rp.get("body_mass", 70.0)
    return m * rp.get("g", 9.81)


def _poles(summary) -> dict | None:
    """The pole numbers of a V2 cycle's summary (None without poles)."""
    return summary.get("poles") if isinstance(summary.get("poles"), dict) else None


def push_profile(summary, tr):
    bw = _weight(summary)
    ctrl = summary.get("resolved_problem", {}).get("control", {})
    fig, (a1, a2) = subplots(1, 2, figsize=(12, 4.4))
    a1.step(tr["t"], tr["F_leg"] / bw, where="pre", color="tab:blue",
            label="F_leg (control, per interval)")
    a1.axhline(1.0, color="k", lw=0.8, ls=":", label="body weight")
    bound = ctrl.get("max_force_body_weights", 1.5)
    bound_lines(a1, [bound], label=f"bound {bound:g} m g")
    title = (f"Push profile: v0 = {summary['steady_speed_mps']:.3f} m/s, "
             f"psi = {summary['ski_yaw_deg']:.1f}°")
    poles = _poles(summary)
    if poles is not None and "F_pole" in tr:
        a1.step(tr["t"], tr["F_pole"] / bw, where="pre", color="tab:orange",
                label="F_p, both poles (control, per interval)")
        a1.axhline(poles["max_force_body_weights"], color="tab:orange", lw=0.9, ls="--",
                   label=f"pole bound {poles['max_force_body_weights']:g} m g")
        a1.axvspan(0.0, poles["poling_time_s"], color="tab:orange", alpha=0.08,
                   label=f"poling phase, T_pole = {poles['poling_time_s']:.3f} s")
        title += f"; pole share {100 * poles['pole_share']:.0f} %"
    label_axes(a1, "t [s]", "force [body weights]" if poles else "leg force [body weights]",
               title, fontsize=7 if poles else 8, **({"loc": "center right"} if poles else {}))
    a2.plot(tr["t"], tr["l"], color="tab:green", label="extension l = |R3 - R1|")
    bound_lines(a2, ctrl.get("extension", (0.5, 0.95)), label="range of l")
    a2b = a2.twinx()
    a2b.plot(tr["t"], tr["d_d"], color="tab:purple", lw=0.9, label="slider rate d'")
    a2b.set_ylabel("d' [m/s]")
    label_axes(a2, "t [s]", "l [m]", "Leg extension", fontsize=8)
    a2b.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"{summary.get('problem', '')}: one stroke of the steady cycle "
                 f"({summary['power_w']:.0f} W, T = {summary['stroke_time_s']:.2f} s)")
    return fig


def energy_bars(summary):
    d = summary["driver_work_J"]
    terms = [("push", summary["push_work_J"]), ("drivers +", d["positive"]),
             ("drivers −", d["negative"]), ("friction", summary["friction_work_J"]),
             ("drag", summary["drag_work_J"]),
             ("potential", -summary["potential_change_J"]),
             ("transfer", -summary["transfer_loss_J"])]
    if "pole_work_J" in summary:
        terms.insert(1, ("poles", summary["pole_work_J"]))
    fig, ax = subplots(figsize=(9, 4.6))
    names = [n for n, _ in terms]
    vals = np.array([v for _, v in terms])
    colors = ["tab:green" if v > 0 else "tab:red" for v in vals]
    ax.bar(names, vals, color=colors)
    for k, v in enumerate(vals):
        ax.annotate(f"{v:+.1f}", (k, v), ha="center", va="bottom" if v > 0 else "top",
                    fontsize=8)
    ax.axhline(0, color="k", lw=0.8)
    split = summary.get("potential_change_split_J", {})
    note = (f"in: {vals[vals > 0].sum():.1f} J, out: {-vals[vals < 0].sum():.1f} J, "
            f"residual {summary['energy_balance_residual_J']:.1e} J; budget "
            f"{summary['work_budget_J']:.0f} J net (push + drivers"
            + (" + poles + posture reset" if "pole_work_J" in summary else "") + ")")
    if "posture_reset_work_J" in summary:
        note += f"; posture reset charged {max(0.0, summary['posture_reset_work_J']):.1f} J"
    if split:
        note += (f"\npotential: track climb {split['track_climb']:.1f} J, body raised on the "
                 f"leg {split['posture_reset']:.1f} J (dropped by the reset to the start posture)")
    ax.set_title("Energy flow of one stroke [J]: sources (green) and sinks (red)\n" + note,
                 fontsize=8)
    ax.set_ylabel("work over the stroke [J]")
    ax.grid(axis="y", alpha=0.3)
    return fig


def top_view(summary, view):
    fig, ax = subplots(figsize=(12, 4.2))
    for k, (color, ski) in ((1, ("tab:blue", "ski A (left, yaw +psi)")),
                            (2, ("tab:orange", "ski B (right, yaw −psi)"))):
        sel = view["stroke"] == k
        ax.plot(view["ski_x"][sel], view["ski_y"][sel], color=color, lw=3, alpha=0.6,
                label=ski)
        ax.plot(view["body_x"][sel], view["body_y"][sel], color=color, lw=1, ls="--",
                label=f"body 3, stroke {k}")
        ax.plot(view["com_x"][sel], view["com_y"][sel], color="k", lw=1.2,
                label="CoM" if k == 1 else None)
    ax.set_aspect("equal", adjustable="datalim")
    label_axes(ax, "X, forward [m]", "Y, left [m]",
               f"Two consecutive strokes from above (equal scale): v0 = "
               f"{summary['steady_speed_mps']:.2f} m/s, mean speed "
               f"{summary['mean_speed_mps']:.2f} m/s", fontsize=8, loc="upper left", ncol=3)
    return fig


def poling(summary, tr):
    """The poling phase of a V2 cycle: the shoulder-to-tip distance l(t) within its reach
    bounds, and side-view stick figures of the stroke with the pole line (tip -> shoulder)
    while the poles are planted."""
    poles = _poles(summary)
    sk = (summary.get("resolved_problem") or {}).get("skier") or {}
    t = np.asarray(tr["t"], dtype=float)
    T_pole = poles["poling_time_s"]
    on = t <= T_pole + 1e-6
    fig, (a1, a2) = subplots(1, 2, figsize=(13, 4.6), gridspec_kw={"width_ratios": [1, 1.6]})
    a1.plot(t[on], tr["pole_length"][on], color="tab:orange", label="l = |shoulder − tip|")
    l0 = poles["plant_length_m"]
    bound_lines(a1, [l0, l0 + poles["reach_m"]], label="l(0) and l(0) + reach")
    a1b = a1.twinx()
    bw = _weight(summary)
    a1b.step(t[on], tr["F_pole"][on] / bw, where="pre", color="tab:red", lw=0.9,
             label="F_p [m g]")
    a1b.set_ylabel("F_p [body weights]", color="tab:red")
    a1b.legend(fontsize=8, loc="lower right")
    label_axes(a1, "t [s]", "l [m]",
               f"T_pole = {T_pole:.3f} s (F_p > 0 for {poles['pushing_time_s']:.3f} s), "
               f"l at release {poles['length_at_release_m']:.3f} m", fontsize=8,
               loc="upper left")
    # the poling phase in five frames, then the leg phase in five
    times = np.concatenate([np.linspace(t[0], T_pole, 5), np.linspace(T_pole, t[-1], 6)[1:]])
    pts = body_points(tr, times, ski_length=sk.get("ski_length", 1.9),
                      leg_length=sk.get("leg_length", 0.43))
    tip = np.array(poles["tip"])
    shoulder = {a: np.interp(times, t[on], np.asarray(tr[f"shoulder_{a}"])[on]) for a in "xz"}
    for i, ti in enumerate(times):
        shade = 0.25 + 0.6 * i / (len(times) - 1)
        color = (shade * 0.2, shade * 0.4, shade)
        seg = [pts[n][i] for n in ("ski_tail", "ski_tip")]
        a2.plot([p[0] for p in seg], [p[2] for p in seg], color="k", lw=2, alpha=0.5)
        chain = [pts[n][i] for n in ("ankle", "leg_top", "body")]
        a2.plot([p[0] for p in chain], [p[2] for p in chain], color=color, lw=1.6)
        a2.plot(pts["body"][i][0], pts["body"][i][2], "o", color=color, ms=6)
        if ti <= T_pole + 1e-6:
            a2.plot([pts["body"][i][0], shoulder["x"][i]], [pts["body"][i][2], shoulder["z"][i]],
                    color=color, lw=1.0, ls=":")
            a2.plot([tip[0], shoulder["x"][i]], [tip[2], shoulder["z"][i]], color="tab:orange",
                    lw=1.4, label="pole line tip → shoulder" if i == 0 else None)
            a2.plot(shoulder["x"][i], shoulder["z"][i], "s", color="tab:orange", ms=4)
    a2.plot(tip[0], tip[2], "v", color="tab:red", ms=8, label="pole tips (fixed)")
    a2.set_aspect("equal", adjustable="datalim")
    label_axes(a2, "X, forward [m]", "Z, up [m]",
               f"Side view: five frames while poling, five after (later: lighter); "
               f"plant angle {_plant_angle(summary):g}°", fontsize=8, loc="upper left")
    fig.suptitle(f"{summary.get('problem', '')}: the poles (peak F_p "
                 f"{poles['peak_force_body_weights']:.2f} m g, W_p {poles['work_J']:.1f} J, "
                 f"pole share {100 * poles['pole_share']:.0f} %)")
    return fig


def _plant_angle(summary) -> float:
    return ((summary.get("resolved_problem") or {}).get("poles") or {}).get("plant_angle_deg",
                                                                           75.0)


def cycle_figures(summary, tr, tables) -> list:
    """The cycle's figures of a result, (file name, draw) pairs."""
    view = tables.get("two_strokes.csv")
    figures = [("cycle_push.png", lambda: push_profile(summary, tr)),
               ("cycle_energy.png", lambda: energy_bars(summary))]
    if view is not None:
        figures.append(("cycle_top_view.png", lambda: top_view(summary, view)))
    if _poles(summary) is not None and "pole_length" in tr:
        figures.append(("cycle_poles.png", lambda: poling(summary, tr)))
    return figures


def speed_curve(rows: list[dict], axis: str, xlabel: str, title: str):
    """Steady speed v0 and mean speed against one swept field (``axis``: the summary key of
    the point's value, e.g. 'track_slope_deg', 'power_w', 'stroke_time_s'); the chosen yaw on
    a second axis when it was free."""
    rows = sorted((r for r in rows if r.get("success")), key=lambda r: r[axis])
    x = np.array([r[axis] for r in rows], dtype=float)
    fig, ax = subplots(figsize=(7.5, 4.4))
    ax.plot(x, [r["steady_speed_mps"] for r in rows], "o-", label="steady glide speed v0")
    ax.plot(x, [r["mean_speed_mps"] for r in rows], "s--", label="mean forward speed v̄")
    yaw = np.array([r.get("ski_yaw_deg", np.nan) for r in rows], dtype=float)
    finite = yaw[np.isfinite(yaw)]
    handles, labels = [], []
    if finite.size and np.ptp(finite) > 1e-3:
        ax2 = ax.twinx()
        ax2.plot(x, yaw, "^:", color="tab:red", label="ski yaw psi")
        ax2.set_ylabel("ski yaw psi [deg]", color="tab:red")
        handles, labels = ax2.get_legend_handles_labels()
    label_axes(ax, xlabel, "speed [m/s]", title, fontsize=8)
    # one legend below the axes, so that it hides none of the curves
    h, lab = ax.get_legend_handles_labels()
    if ax.get_legend() is not None:
        ax.get_legend().remove()
    ax.legend(h + handles, lab + labels, fontsize=8, loc="upper center", ncol=3,
              bbox_to_anchor=(0.5, -0.14), frameon=False)
    return fig
