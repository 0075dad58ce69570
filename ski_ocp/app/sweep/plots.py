"""Figures of a sweep: distance and flight time against the varied field (a heat map for a
2-D grid); failed points marked, the nominal point's parametric tangent drawn. Skier push
sweeps add the optimal push profiles of every point overlaid (F_leg, extension, push power,
coloured by the varied field) and the gain over the no-push stroke, the peak force and its
timing against the varied field."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ski_ocp.app.sweep.points import points_dir
from ski_ocp.results.figures import flat_if_constant, save_figure, subplots
from ski_ocp.results.tables import read_csv
from ski_ocp.skier.cycle_plots import speed_curve

LABELS = {"takeoff.vx": "take-off CM velocity vx [m/s]",
          "takeoff.vy": "take-off CM velocity vy [m/s]",
          "takeoff.omega": "take-off angular velocity omega [rad/s]",
          "stroke.v0": "initial glide speed v0 [m/s]",
          "stroke.ski_yaw_deg": "ski yaw [deg]", "snow.mu": "snow friction coefficient mu",
          "air.cda": "drag area CdA [m²]", "control.max_work": "push work budget [J]",
          "wind.x": "horizontal wind wx [m/s] (+ tailwind)", "wind.y": "vertical wind wy [m/s]",
          "stroke.track_slope_deg": "track slope, uphill [deg]",
          "stroke.duration": "stroke time T [s]", "cycle.power_w": "mean power P [W]"}
# a series whose range is below this fraction of its mean is drawn flat, labelled
# "constant (±x)" (docs/FIGURES.md): a sweep's point is the trend, not the last digits
CONSTANT_REL_TOL = 1e-3
QUANTITIES = (("distance_m", "distance", "jump distance [m]"),
              ("flight_time_s", "flight-time", "flight time [s]"))


def _label(path):
    return LABELS.get(path, path)


def _num(v):
    try:
        v = float(v)
    except (TypeError, ValueError):
        return np.nan
    return v if np.isfinite(v) else np.nan


def plot_sweep(plan, rows, sensitivity=None, formats=None) -> list[Path]:
    """Draw the sweep's figures into ``plan.out``; ``formats`` as in ``save_figure``."""
    out, paths = Path(plan.out), []
    axes = plan.axes
    if getattr(plan, "kind", None) == "skier-push":
        paths += plot_push_sweep(plan, rows, formats)
    if getattr(plan, "kind", None) == "skier-cycle":
        return paths + plot_cycle_sweep(plan, rows, formats)
    if len(axes) == 1:
        path = axes[0].path
        x = np.array([_num(r[path]) for r in rows])
        ok = np.array([bool(r.get("success")) for r in rows])
        short = path.split(".")[-1]
        quantities = QUANTITIES if getattr(plan, "kind", None) != "skier-push" else (
            ("distance_m", "distance", "CoM X distance over the stroke [m]"),)
        for key, stem, ylabel in quantities:
            y = np.array([_num(r.get(key)) for r in rows])
            if not np.isfinite(y[ok]).any():
                continue
            fig, ax = subplots(figsize=(6.4, 4.2))
            ax.plot(x[ok], y[ok], "o-", color="tab:blue", label="solved")
            if (~ok).any():
                ybase = np.nanmin(y[ok]) if ok.any() else 0.0
                ax.plot(x[~ok], np.full((~ok).sum(), ybase), "x", color="tab:red", ms=9,
                        mew=2, label="failed")
            sens = (sensitivity or {}).get(f"d_distance_d_{short}")
            nominal = (sensitivity or {}).get("nominal", {})
            if key == "distance_m" and sens and nominal.get("distance_m") is not None:
                x0, d0, s = nominal[short], nominal["distance_m"], sens["parametric_ift"]
                span = 0.15 * (np.nanmax(x) - np.nanmin(x) or 1.0)
                xt = np.array([x0 - span, x0 + span])
                ax.plot(xt, d0 + s * (xt - x0), "-", color="tab:orange", lw=2,
                        label=f"nominal: d(distance)/d{short} = {s:.2f} m per m/s (IFT)")
                ax.plot([x0], [d0], "s", color="tab:orange")
            flat = flat_if_constant(ax, y[ok], rel_tol=CONSTANT_REL_TOL,
                                    unit=ylabel.rsplit("[", 1)[-1].rstrip("]"))
            ax.set_xlabel(_label(path))
            ax.set_ylabel(ylabel + (f"\n{flat}" if flat else ""))
            ax.set_title(f"{plan.name}: {ylabel.split(' [')[0]} vs {short}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            paths += save_figure(fig, out / f"{stem}-vs-{short}.png", dpi=120, formats=formats)
        return paths
    if len(axes) == 2:
        a, b = axes
        xa, xb = sorted(a.values), sorted(b.values)
        for key, stem, label in QUANTITIES:
            Z = np.full((len(xb), len(xa)), np.nan)
            for r in rows:
                if r.get("success"):
                    Z[xb.index(float(r[b.path])), xa.index(float(r[a.path]))] = _num(r.get(key))
            if not np.isfinite(Z).any():
                continue
            fig, ax = subplots(figsize=(6.4, 4.8))
            mesh = ax.pcolormesh(_edges(xa), _edges(xb), np.ma.masked_invalid(Z),
                                 shading="flat", cmap="viridis")
            fig.colorbar(mesh, ax=ax, label=label)
            for r in rows:
                if not r.get("success"):
                    ax.plot(float(r[a.path]), float(r[b.path]), "x", color="tab:red", ms=9, mew=2)
            ax.set_xlabel(_label(a.path))
            ax.set_ylabel(_label(b.path))
            ax.set_title(f"{plan.name}: {label.split(' [')[0]} (failed points: x)")
            p = out / f"{stem}-map-{a.path.split('.')[-1]}-{b.path.split('.')[-1]}.png"
            paths += save_figure(fig, p, dpi=120, formats=formats)
    return paths


def _edges(v):
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


# --------------------------------------------------------------------------- skier push sweeps
def _point_trajectories(plan, rows):
    """(row, columns) of every solved point whose trajectory file is readable."""
    out = []
    for r in rows:
        if not r.get("success"):
            continue
        try:
            out.append((r, read_csv(points_dir(plan.out) / f"{r['key']}.csv")))
        except (OSError, ValueError, IndexError):
            continue
    return out


def plot_push_sweep(plan, rows, formats=None) -> list[Path]:
    """``push-profiles-vs-X.png`` (F_leg(t), l(t) and the push power F_leg d' of every point,
    coloured by the first varied field) and, for a 1-D sweep, ``gain-vs-X.png`` (distance gain
    over the no-push stroke, with and without the glide term) and ``peak-force-vs-X.png``
    (peak F_leg, its time and the centroid of the push work)."""
    import matplotlib
    from matplotlib import cm, colors
    out, paths = Path(plan.out), []
    axis = plan.axes[0]
    short = axis.path.split(".")[-1]
    traj = _point_trajectories(plan, rows)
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
    x = np.array([_num(r[axis.path]) for r in ok])
    failed = [float(r[axis.path]) for r in rows if not r.get("success")]

    def col(name):
        return np.array([_num(r.get(name)) for r in ok])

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


def plot_cycle_sweep(plan, rows, formats=None) -> list[Path]:
    """Steady speed v0 and mean speed against the varied field of a steady skating sweep
    (``skier/cycle_plots.speed_curve``)."""
    if len(plan.axes) != 1:
        return []
    path = plan.axes[0].path
    recs = [dict(r, _x=_num(r[path])) for r in rows
            if r.get("success") and np.isfinite(_num(r.get("steady_speed_mps")))]
    if not recs:
        return []
    fig = speed_curve(recs, "_x", _label(path), f"{plan.name}: steady skating against "
                      f"{_label(path).split(' [')[0]}")
    return save_figure(fig, Path(plan.out) / "cycle_speed.png", formats=formats)
