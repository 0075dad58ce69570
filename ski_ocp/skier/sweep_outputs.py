"""The skier's sweep folders: the figures and README tables of push sweeps (the optimal push
profiles of every point overlaid, coloured by the varied field; the gain over the no-push
stroke, the peak force and its timing against the varied field) and of steady skating
sweeps (steady and mean speed, the stroke's energy flow; with poles the pole share and the
speed beside the same sweep without poles). Named by the sport's sweep chains
in the registry; the points' rows and trajectory files are given by the sweep."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ski_ocp.results.figures import flat_if_constant, save_figure, subplots
from ski_ocp.results.tables import number_or_nan, read_csv
from ski_ocp.skier.cycle_plots import speed_curve

#: axis labels of the skier's fields varied by sweeps
LABELS = {"stroke.v0": "initial glide speed v0 [m/s]",
          "stroke.ski_yaw_deg": "ski yaw [deg]", "snow.mu": "snow friction coefficient mu",
          "air.cda": "drag area CdA [m²]", "control.max_work": "push work budget [J]",
          "stroke.track_slope_deg": "track slope, uphill [deg]",
          "stroke.duration": "stroke time T [s]", "cycle.power_w": "mean power P [W]"}
# a series whose range is below this fraction of its mean is drawn flat (docs/FIGURES.md)
CONSTANT_REL_TOL = 1e-3
#: what the sweep draws against the varied field for a push sweep
PUSH_QUANTITIES = (("distance_m", "distance", "CoM X distance over the stroke [m]"),)


def _label(path):
    return LABELS.get(path, path)


def _fmt(v, spec=".3f"):
    return "—" if v is None else format(v, spec)


def _point_trajectories(rows, trajectories):
    """(row, columns) of every solved point whose trajectory file is readable."""
    out = []
    for r in rows:
        if not r.get("success"):
            continue
        try:
            out.append((r, read_csv(trajectories(r["key"]))))
        except (OSError, ValueError, IndexError):
            continue
    return out


def plot_push_sweep(plan, rows, trajectories, formats=None) -> list[Path]:
    """``push-profiles-vs-X.png`` (F_leg(t), l(t) and the push power F_leg d' of every point,
    coloured by the first varied field) and, for a 1-D sweep, ``gain-vs-X.png`` (distance gain
    over the no-push stroke, with and without the glide term) and ``peak-force-vs-X.png``
    (peak F_leg, its time and the centroid of the push work)."""
    import matplotlib
    from matplotlib import cm, colors
    out, paths = Path(plan.out), []
    axis = plan.axes[0]
    short = axis.path.split(".")[-1]
    traj = _point_trajectories(rows, trajectories)
    if traj:
        vals = np.array([float(r[axis.path]) for r, _ in traj])
        lo, hi = float(vals.min()), float(vals.max())
        norm = colors.Normalize(lo - 0.5, hi + 0.5) if hi == lo else colors.Normalize(lo, hi)
        cmap = matplotlib.colormaps["viridis"]
        fig, axs = subplots(4, 1, figsize=(7.0, 10.4), sharex=True)
        bw = None
        # the profiles can nearly coincide (without air drag the push problem does not depend
        # on v0 at all: Galilean invariance along the ski), so their differences from the
        # first point's profile get a panel of their own
        (_, c_base), v_base = traj[int(np.argmin(vals))], float(vals.min())
        for (r, c), v in zip(traj, vals):
            col = cmap(norm(v))
            axs[0].plot(c["t"], c["F_leg"], color=col, lw=1.4)
            if c["t"].shape == c_base["t"].shape and np.allclose(c["t"], c_base["t"]):
                axs[1].plot(c["t"], c["F_leg"] - c_base["F_leg"], color=col, lw=1.4)
            axs[2].plot(c["t"], c["l"], color=col, lw=1.4)
            if "power_push" in c:
                axs[3].plot(c["t"], c["power_push"], color=col, lw=1.4)
            if r.get("peak_F_leg_body_weights"):
                bw = float(r["peak_F_leg_N"]) / float(r["peak_F_leg_body_weights"])
        if bw:
            axs[0].axhline(bw, color="0.5", ls=":", lw=1)
            axs[0].text(axs[0].get_xlim()[0], bw, " body weight", va="bottom", fontsize=8,
                        color="0.4")
        fbound = _force_bound(plan)
        if fbound is not None:
            axs[0].axhline(fbound, color="0.3", ls="--", lw=1)
            axs[0].text(axs[0].get_xlim()[1], fbound, "F_leg bound ", ha="right",
                        va="bottom", fontsize=8, color="0.3")
        axs[0].set_ylabel("leg force F_leg [N]")
        axs[1].set_ylabel(f"F_leg − F_leg at {short} = {v_base:g} [N]")
        axs[2].set_ylabel("leg extension l [m]")
        axs[3].set_ylabel("push power F_leg d' [W]")
        axs[3].set_xlabel("time in the stroke t [s]")
        for a in axs:
            a.grid(alpha=0.3)
        axs[0].set_title(f"{plan.name}: optimal push of every point")
        sm = cm.ScalarMappable(norm=norm, cmap=cmap)
        fig.colorbar(sm, ax=list(axs), label=_label(axis.path), shrink=0.9)
        paths += save_figure(fig, out / f"push-profiles-vs-{short}.png", dpi=120,
                             formats=formats, tight=False)
    if len(plan.axes) != 1:
        return paths
    ok = [r for r in rows if r.get("success")]
    if not ok:
        return paths
    x = np.array([number_or_nan(r[axis.path]) for r in ok])
    failed = [float(r[axis.path]) for r in rows if not r.get("success")]

    def col(name):
        return np.array([number_or_nan(r.get(name)) for r in ok])

    # two panels, each on its own scale: the gains can change by far less than their size
    fig, (ax, a_s) = subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    gain_glide, gain_stroke = 1e3 * col("distance_with_glide_gain_m"), 1e3 * col("distance_gain_m")
    ax.plot(x, gain_glide, "o-", color="tab:blue", label="stroke + glide (the objective) [mm]")
    a_s.plot(x, gain_stroke, "s-", color="tab:green", label="stroke only [mm]")
    for a in (ax, a_s):
        for xf in failed:
            a.axvline(xf, color="tab:red", ls=":", lw=1)
        a.grid(alpha=0.3)
    flat_glide = flat_if_constant(ax, gain_glide, rel_tol=CONSTANT_REL_TOL, unit="mm")
    flat_stroke = flat_if_constant(a_s, gain_stroke, rel_tol=CONSTANT_REL_TOL, unit="mm")
    ax.set_ylabel("gain, stroke + glide [mm]" + (f"\n{flat_glide}" if flat_glide else ""))
    a_s.set_ylabel("gain over the stroke [mm]" + (f"\n{flat_stroke}" if flat_stroke else ""))
    a_s.set_xlabel(_label(axis.path))
    ax2 = ax.twinx()
    ax2.plot(x, col("distance_with_glide_gain_percent"), "^:", color="tab:orange",
             label="stroke + glide gain [%]")
    ax2.set_ylabel("gain [% of the no-push stroke + glide]", color="tab:orange")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="best")
    a_s.legend(fontsize=8, loc="best")
    ax.set_title(f"{plan.name}: gain over the no-push stroke")
    paths += save_figure(fig, out / f"gain-vs-{short}.png", dpi=120, formats=formats)

    fig, (a1, a2) = subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
    a1.plot(x, col("peak_F_leg_N"), "o-", color="tab:purple", label="peak F_leg")
    # a force or work bound active at every point: equal values up to solver tolerance
    flat_force = flat_if_constant(a1, col("peak_F_leg_N"), rel_tol=CONSTANT_REL_TOL, unit="N")
    bound = _force_bound(plan)
    if bound is not None:
        a1.axhline(bound, color="tab:purple", ls="--", lw=1, label="force bound")
    a1.set_ylabel("peak leg force [N]" + (f"\n{flat_force}" if flat_force else ""))
    a1.grid(alpha=0.3)
    a1b = a1.twinx()
    a1b.plot(x, col("push_work_J"), "s--", color="tab:gray", label="push work")
    flat_work = flat_if_constant(a1b, col("push_work_J"), rel_tol=CONSTANT_REL_TOL, unit="J")
    a1b.set_ylabel("net push work [J]" + (f"\n{flat_work}" if flat_work else ""),
                   color="tab:gray")
    h1, l1 = a1.get_legend_handles_labels()
    h2, l2 = a1b.get_legend_handles_labels()
    a1.legend(h1 + h2, l1 + l2, fontsize=8, loc="best")
    onset, dur = col("t_F_leg_at_bound_s"), col("F_leg_at_bound_duration_s")
    if np.isfinite(onset).any():
        a2.plot(x, onset, "o-", color="tab:purple",
                label=f"F_leg first on its bound (on it for {np.nanmean(dur):.3f} s in all)")
    a2.plot(x, col("push_work_centroid_s"), "s--", color="tab:brown",
            label="centroid of the push work")
    # on a saturated bound the largest value is chosen among equal ones by solver noise
    a2.plot(x, col("t_peak_F_leg_s"), "x", color="0.5", ms=7,
            label="time of the largest F_leg (any time on the bound)")
    a2.set_ylabel("time in the stroke [s]")
    a2.set_xlabel(_label(axis.path))
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    a1.set_title(f"{plan.name}: peak force and its timing vs {short}")
    paths += save_figure(fig, out / f"peak-force-vs-{short}.png", dpi=120, formats=formats,
                         bbox_inches="tight")
    return paths


def _force_bound(plan):
    """max_force_body_weights * m g of the nominal problem (None if not at hand)."""
    try:
        p = plan.problem
        b = p.skier
        mass = b.ski_mass + b.leg_mass + b.body_mass
        return float(p.control.max_force_body_weights * mass * b.g)
    except AttributeError:
        return None


def plot_cycle_sweep(plan, rows, trajectories=None, formats=None) -> list[Path]:
    """Steady speed v0 and mean speed against the varied field of a steady skating sweep
    (``skier/cycle_plots.speed_curve``)."""
    if len(plan.axes) != 1:
        return []
    path = plan.axes[0].path
    recs = [dict(r, _x=number_or_nan(r[path])) for r in rows
            if r.get("success") and np.isfinite(number_or_nan(r.get("steady_speed_mps")))]
    if not recs:
        return []
    fig = speed_curve(recs, "_x", _label(path), f"{plan.name}: steady skating against "
                      f"{_label(path).split(' [')[0]}")
    paths = save_figure(fig, Path(plan.out) / "cycle_speed.png", formats=formats)
    if any(np.isfinite(number_or_nan(r.get("pole_share"))) for r in recs):
        paths += save_figure(poles_curve(plan, recs, path), Path(plan.out) / "v2_poles.png",
                             formats=formats)
    return paths


#: the folder (beside a V2 power sweep's, under results/sweeps) of the same power sweep
#: without poles, whose curve the V2 sweep's figure draws when it is there
NO_POLES_POWER_SWEEP = "skate-cycle-max-speed-power"
#: race skating on the flat (Smith & Heagy 1994, open-field skate) [m/s]
RACE_SPEED_FLAT = 6.3


def _no_poles_rows(plan, path) -> list[dict]:
    folder = Path(plan.out).parent / NO_POLES_POWER_SWEEP
    try:
        with open(folder / "summary.csv", newline="") as f:
            rows = [r for r in csv.DictReader(f) if r.get("success") in ("True", "true", "1")]
    except OSError:
        return []
    out = []
    for r in rows:
        x, v = number_or_nan(r.get(path)), number_or_nan(r.get("steady_speed_mps"))
        if np.isfinite(x) and np.isfinite(v):
            out.append((x, v))
    return sorted(out)


def poles_curve(plan, recs, path):
    """A V2 sweep: the steady speed v0 with poles against the varied field beside the same
    sweep without poles (a power sweep, when ``NO_POLES_POWER_SWEEP`` was run beside it) and
    race speed on the flat; the pole share of propulsion on a second axis."""
    recs = sorted(recs, key=lambda r: r["_x"])
    x = np.array([r["_x"] for r in recs], dtype=float)
    fig, ax = subplots(figsize=(7.5, 4.6))
    ax.plot(x, [number_or_nan(r["steady_speed_mps"]) for r in recs], "o-", color="tab:blue",
            label="v0 with poles (V2)")
    base = _no_poles_rows(plan, path) if path == "cycle.power_w" else []
    if base:
        ax.plot([b[0] for b in base], [b[1] for b in base], "s--", color="tab:gray",
                label="v0 without poles (same budget, yaw free)")
    slopes = {number_or_nan(r.get("track_slope_deg")) for r in recs}
    if slopes == {0.0}:
        ax.axhline(RACE_SPEED_FLAT, color="k", lw=0.9, ls=":",
                   label=f"race skating on the flat, {RACE_SPEED_FLAT} m/s")
    ax2 = ax.twinx()
    ax2.plot(x, [100 * number_or_nan(r.get("pole_share")) for r in recs], "^:",
             color="tab:red", label="pole share of propulsion")
    ax2.set_ylabel("pole share [%]", color="tab:red")
    ax2.set_ylim(0, 100)
    ax.set_xlabel(_label(path))
    ax.set_ylabel("steady glide speed v0 [m/s]")
    ax.grid(alpha=0.3)
    ax.set_title(f"{plan.name}: skating with and without poles", fontsize=9)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper center", ncol=2,
              bbox_to_anchor=(0.5, -0.14), frameon=False)
    return fig


def push_readme_table(rows) -> list[str]:
    """The skier push sweep's table: the stroke's gain over the no-push stroke and the push."""
    lines = ["Distances are of the CoM in X: over the stroke, and with the glide term "
             "`v_X,cm(T) T_glide` (the objective); gains are over the no-push stroke at the same "
             "point. Iterations: every Ipopt iteration of the point (a cold start's coarse "
             "stage too); warm points start from their neighbour's optimum on the same NLP "
             "when only OCP constants vary.", "",
             "| point | status | start | distance + glide [m] | gain [m] | gain [%] | "
             "final speed [m/s] | peak F_leg [N] | at t [s] | push work [J] | work centroid "
             "[s] | iterations | solve [s] | max drift at nodes |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['key']} | {r.get('status')} | {r.get('start') or ''} | "
            f"{_fmt(r.get('distance_with_glide_m'), '.4f')} | "
            f"{_fmt(r.get('distance_with_glide_gain_m'), '.5f')} | "
            f"{_fmt(r.get('distance_with_glide_gain_percent'), '.3f')} | "
            f"{_fmt(r.get('final_speed_mps'), '.4f')} | {_fmt(r.get('peak_F_leg_N'), '.1f')} | "
            f"{_fmt(r.get('t_peak_F_leg_s'), '.3f')} | {_fmt(r.get('push_work_J'), '.2f')} | "
            f"{_fmt(r.get('push_work_centroid_s'), '.3f')} | "
            f"{r.get('iterations') if r.get('iterations') is not None else ''} | "
            f"{_fmt(r.get('solve_time_s'), '.2f')} | {_fmt(r.get('max_drift_at_nodes'), '.1e')} |")
    return lines


def cycle_readme_table(rows) -> list[str]:
    """The steady skating sweep's table: speeds, yaw and the stroke's energy flow."""
    lines = ["Steady skating (docs/MODELLING.md): v0 the glide speed that repeats stroke after "
             "stroke, v̄ the mean forward speed of the CoM; works over one stroke [J].", "",
             "| point | status | start | v0 [m/s] | v̄ [m/s] | yaw [deg] | push [J] | "
             "drivers +/− [J] | friction [J] | drag [J] | potential [J] | transfer [J] | "
             "balance residual [J] | iterations | solve [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['key']} | {r.get('status')} | {r.get('start') or ''} | "
            f"{_fmt(r.get('steady_speed_mps'), '.4f')} | {_fmt(r.get('mean_speed_mps'), '.4f')} "
            f"| {_fmt(r.get('ski_yaw_deg'), '.2f')} | {_fmt(r.get('push_work_J'), '.1f')} | "
            f"{_fmt(r.get('driver_work_positive_J'), '.1f')} / "
            f"{_fmt(r.get('driver_work_negative_J'), '.1f')} | "
            f"{_fmt(r.get('friction_work_J'), '.1f')} | {_fmt(r.get('drag_work_J'), '.1f')} | "
            f"{_fmt(r.get('potential_change_J'), '.1f')} | "
            f"{_fmt(r.get('transfer_loss_J'), '.1f')} | "
            f"{_fmt(r.get('energy_balance_residual_J'), '.1e')} | "
            f"{r.get('iterations') if r.get('iterations') is not None else ''} | "
            f"{_fmt(r.get('solve_time_s'), '.2f')} |")
    poled = [r for r in rows if np.isfinite(number_or_nan(r.get("pole_share")))]
    if poled:
        lines += ["", "With poles (V2, docs/MODELLING.md \"Skating with poles\"): the poles' "
                  "work W_p, the posture reset charged W_reset, the poling time T_pole and the "
                  "time the poles push, the peak pole force, the shoulder-to-tip distance at "
                  "release and the pole share of propulsion.", "",
                  "| point | W_p [J] | W_reset [J] | T_pole [s] | F_p > 0 [s] | peak F_p [m g] | "
                  "l at release [m] | pole share |", "|---|---|---|---|---|---|---|---|"]
        for r in poled:
            lines.append(
                f"| {r['key']} | {_fmt(r.get('pole_work_J'), '.1f')} | "
                f"{_fmt(r.get('posture_reset_work_J'), '.1f')} | "
                f"{_fmt(r.get('poling_time_s'), '.3f')} | "
                f"{_fmt(r.get('pole_pushing_time_s'), '.3f')} | "
                f"{_fmt(r.get('pole_peak_force_body_weights'), '.2f')} | "
                f"{_fmt(r.get('pole_length_at_release_m'), '.3f')} | "
                f"{_fmt(100 * number_or_nan(r.get('pole_share')), '.1f')} % |")
    return lines
