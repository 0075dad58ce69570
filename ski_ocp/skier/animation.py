"""The skier's stroke as an animation (``ski-ocp animate``): the three bodies from
``trajectory.csv`` in a top view and a side view, at true scale, with a time readout.

Drawn: the ski (body 1, a rod along its local x), the lower leg (body 2, a rod along its
local z from the ankle), the prismatic knee's slider from the top of the lower leg to the
upper body's centre of mass (body 3 is a point mass with inertia in this model, so it is
drawn as a dot), the pole line from the planted tips to the shoulder point while the poles
push (a V2 cycle), and the no-push reference stroke in grey when the folder has one. The
camera follows the CoM in X. See docs/FIGURES.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ski_ocp.results.animation import playback_fps, write_animation
from ski_ocp.results.figures import subplots

# the model's attachment of the ankle on the lower leg (skier/model.py SkaterParameters)
ANKLE_ON_LEG = -0.215


def rotation_zxy(phi, theta, psi):
    """``A = Rz(psi) Rx(phi) Ry(theta)`` for arrays of angles [rad]: shape (..., 3, 3)."""
    phi, theta, psi = (np.asarray(a, dtype=float) for a in (phi, theta, psi))
    c, s = np.cos, np.sin
    z, o = np.zeros_like(phi), np.ones_like(phi)
    rz = np.stack([np.stack([c(psi), -s(psi), z], -1), np.stack([s(psi), c(psi), z], -1),
                   np.stack([z, z, o], -1)], -2)
    rx = np.stack([np.stack([o, z, z], -1), np.stack([z, c(phi), -s(phi)], -1),
                   np.stack([z, s(phi), c(phi)], -1)], -2)
    ry = np.stack([np.stack([c(theta), z, s(theta)], -1), np.stack([z, o, z], -1),
                   np.stack([-s(theta), z, c(theta)], -1)], -2)
    return rz @ rx @ ry


def body_points(tr, times, ski_length=1.9, leg_length=0.43):
    """World positions [m] at ``times`` of the points drawn: {name: (n, 3) array} for ski
    tail and tip, ankle, top of the lower leg, and the upper body's CoM."""
    t = np.asarray(times, dtype=float)

    def col(name):
        return np.interp(t, tr["t"], tr[name])

    def body(i):
        r = np.stack([col(f"R{c}{i}") for c in "xyz"], -1)
        a = rotation_zxy(col(f"phi{i}"), col(f"theta{i}"), col(f"psi{i}"))
        return r, a
    r1, a1 = body(1)
    r2, a2 = body(2)
    r3, _ = body(3)
    half_ski = a1 @ np.array([0.5 * ski_length, 0.0, 0.0])
    ankle = r2 + a2 @ np.array([0.0, 0.0, ANKLE_ON_LEG])
    top = ankle + a2 @ np.array([0.0, 0.0, leg_length])
    return {"ski_tail": r1 - half_ski, "ski_tip": r1 + half_ski, "ankle": ankle,
            "leg_top": top, "body": r3}


def pole_line(summary, tr, times):
    """The V2 cycle's pole line at ``times``: (tip (3,), shoulder (n, 3), planted (n,) bool)
    from ``trajectory.csv``'s shoulder columns and the summary's tip, or None without poles
    (the line is drawn while the poles are planted, until the release)."""
    poles = summary.get("poles")
    if not isinstance(poles, dict) or "shoulder_x" not in tr:
        return None
    t = np.asarray(tr["t"], dtype=float)
    T_pole = float(poles["poling_time_s"])
    on = t <= T_pole + 1e-6
    shoulder = np.stack([np.interp(times, t[on], np.asarray(tr[f"shoulder_{a}"])[on])
                         for a in "xyz"], -1)
    return np.asarray(poles["tip"], dtype=float), shoulder, np.asarray(times) <= T_pole + 1e-6


def animate_stroke(summary, tr, ref, path, *, frames: int = 80, dpi: int = 80,
                   window: float = 3.2, mp4: bool = True) -> list[Path]:
    """Write the stroke animation (GIF, and MP4 if ffmpeg is present); returns the files.

    Parameters
    ----------
    summary : dict
        The result's ``solution.json``.
    tr, ref : dict of numpy arrays
        ``trajectory.csv`` columns (t [s], R/phi/theta/psi of bodies 1-3 [m, rad]) of the
        stroke and of the no-push reference (``ref`` may be None).
    path : path-like
        The GIF file.
    frames : int
        Frames, evenly spaced in time over the stroke.
    dpi : int
        Resolution [dots per inch] of the 8 x 6.4 inch figure.
    window : float
        Width in X of the following camera's view [m].
    """
    sk = (summary.get("resolved_problem") or {}).get("skier") or {}
    dims = {"ski_length": sk.get("ski_length", 1.9), "leg_length": sk.get("leg_length", 0.43)}
    t = tr["t"]
    times = np.linspace(t[0], t[-1], frames)
    fps, slow = playback_fps(float(t[-1] - t[0]), frames)
    p = body_points(tr, times, **dims)
    q = body_points(ref, times, **dims) if ref is not None and "Rx1" in ref else None
    cm = np.stack([np.interp(times, t, tr[c]) for c in ("x_cm", "y_cm", "z_cm")], -1)
    pole = pole_line(summary, tr, times)
    if pole is not None:
        window = max(window, 4.4)        # wide enough a view for the shoulders above the ski
    fig, (top, side) = subplots(2, 1, figsize=(8, 6.4))
    views = ((top, 1, "Y, left [m]", "top view"), (side, 2, "Z, up [m]", "side view"))
    artists = []
    lo = {k: min(float(np.min(p["ski_tail"][:, k])), float(np.min(p["body"][:, k])))
          for k in (1, 2)}
    hi = {k: max(float(np.max(p["ski_tip"][:, k])), float(np.max(p["body"][:, k])))
          for k in (1, 2)}
    if pole is not None:
        hi[2] = max(hi[2], float(np.max(pole[1][:, 2])))
    for ax, k, ylabel, name in views:
        ax.plot(cm[:, 0], cm[:, k], color="tab:blue", lw=0.6, ls=":",
                label="CoM path" if k == 1 else None)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_ylabel(ylabel)
        ax.set_title(name, fontsize=8, loc="left", pad=2)
        a = {}
        if q is not None:
            a["ref_ski"], = ax.plot([], [], color="0.6", lw=2)
            a["ref_leg"], = ax.plot([], [], color="0.6", lw=1.5)
            a["ref_body"], = ax.plot([], [], "o", color="0.6", ms=8,
                                     label="no-push reference" if k == 1 else None)
        a["ski"], = ax.plot([], [], color="k", lw=2.5, label="ski" if k == 1 else None)
        a["leg"], = ax.plot([], [], color="tab:red", lw=2, label="lower leg" if k == 1 else None)
        a["slider"], = ax.plot([], [], color="tab:red", lw=1, ls="--",
                               label="knee slider" if k == 1 else None)
        a["body"], = ax.plot([], [], "o", color="tab:orange", ms=10,
                             label="upper body (CoM)" if k == 1 else None)
        if pole is not None:
            a["pole"], = ax.plot([], [], color="tab:purple", lw=1.5,
                                 label="pole line tip → shoulder" if k == 1 else None)
            a["trunk"], = ax.plot([], [], color="tab:orange", lw=1, ls=":")
        artists.append((ax, k, a))
    fig.legend(loc="upper center", fontsize=7, ncol=4, bbox_to_anchor=(0.5, 0.955),
               frameon=False)
    top.set_xlabel("X, forward along the track [m]", fontsize=8)
    side.set_xlabel("X, forward along the track [m]")
    readout = fig.text(0.99, 0.985, "", ha="right", va="top", fontsize=9, family="monospace")
    fig.text(0.01, 0.985, f"{summary.get('problem', '')}: one stroke, true scale", ha="left",
             va="top", fontsize=10)
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.08, top=0.87, hspace=0.3)
    # the height in metres of a window ``window`` wide, at equal scale in each panel's box
    w_in, h_in = fig.get_size_inches()
    box = {k: ax.get_position(original=True) for ax, k, _ in artists}
    heights = {k: window * (box[k].height * h_in) / (box[k].width * w_in)
               for ax, k, _ in artists}
    mid_z = 0.5 * (lo[2] + hi[2])

    def update(i):
        for ax, k, a in artists:
            def seg(pts, *names):
                return [pts[n][i, 0] for n in names], [pts[n][i, k] for n in names]
            a["ski"].set_data(*seg(p, "ski_tail", "ski_tip"))
            a["leg"].set_data(*seg(p, "ankle", "leg_top"))
            a["slider"].set_data(*seg(p, "leg_top", "body"))
            a["body"].set_data(*seg(p, "body"))
            if pole is not None:
                tip, shoulder, planted = pole
                a["pole"].set_data(([tip[0], shoulder[i, 0]], [tip[k], shoulder[i, k]])
                                   if planted[i] else ([], []))
                a["trunk"].set_data(([p["body"][i, 0], shoulder[i, 0]],
                                     [p["body"][i, k], shoulder[i, k]]) if planted[i]
                                    else ([], []))
            if q is not None:
                a["ref_ski"].set_data(*seg(q, "ski_tail", "ski_tip"))
                a["ref_leg"].set_data(*seg(q, "ankle", "leg_top", "body"))
                a["ref_body"].set_data(*seg(q, "body"))
            ax.set_xlim(cm[i, 0] - 0.5 * window, cm[i, 0] + 0.5 * window)
            # the top view follows the skier sideways too; the side view keeps the snow fixed
            mid = 0.5 * (p["ski_tail"][i, 1] + p["ski_tip"][i, 1]) if k == 1 else mid_z
            mid = 0.5 * (mid + p["body"][i, 1]) if k == 1 else mid
            ax.set_ylim(mid - 0.5 * heights[k], mid + 0.5 * heights[k])
        slow_txt = f" (slow motion ×{slow:.1f})" if slow > 1.05 else ""
        speed = float(np.interp(times[i], t, tr["speed_cm"]))
        readout.set_text(f"t = {times[i]:4.2f} s{slow_txt}\nCoM speed {speed:4.2f} m/s")
    return write_animation(fig, update, frames, path, fps=fps, dpi=dpi, mp4=mp4)
