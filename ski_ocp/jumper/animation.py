"""The jumper's flight as an animation (``ski-ocp animate``): the stick figure over the hill
at true scale, with a time readout.

Both views are at true scale (equal axes, no magnification): a camera that follows the CM
in a window a few metres wide, where the 2.6 m skis and the body are large enough to read,
and, inset, the whole hill with the path so far. See docs/FIGURES.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ski_ocp.jumper.plots import SEGMENT_COLOURS, stick_points
from ski_ocp.results.animation import playback_fps, write_animation
from ski_ocp.results.figures import subplots

POINTS = ("ski_tail", "ski_tip", "ankle", "hip", "shoulder", "wrist", "cm")


def resample(tr, times):
    """The trajectory columns the animation needs, linearly interpolated at ``times`` [s]."""
    out = {"t": np.asarray(times, dtype=float)}
    for p in POINTS + (("knee",) if "x_knee" in tr else ()):
        for c in ("x", "y"):
            out[f"{c}_{p}"] = np.interp(out["t"], tr["t"], tr[f"{c}_{p}"])
    for c in ("vx_cm", "vy_cm"):
        out[c] = np.interp(out["t"], tr["t"], tr[c])
    return out


def animate_flight(summary, tr, hill, path, *, frames: int = 80, dpi: int = 80,
                   window: float = 14.0, mp4: bool = True) -> list[Path]:
    """Write the flight animation (GIF, and MP4 if ffmpeg is present); returns the files.

    Parameters
    ----------
    summary : dict
        The result's ``solution.json``.
    tr : dict of numpy arrays
        ``trajectory.csv`` columns (x_<point>, y_<point> [m], t [s]).
    hill : dict of numpy arrays or None
        ``hill.csv`` (x, y [m]).
    path : path-like
        The GIF file.
    frames : int
        Frames, evenly spaced in time from take-off to touchdown.
    dpi : int
        Resolution [dots per inch] of the 8 x 5 inch figure.
    window : float
        Width of the following camera's view [m].
    """
    t = tr["t"]
    duration = float(t[-1] - t[0])
    times = np.linspace(t[0], t[-1], frames)
    table = None
    if "on_table" in tr and np.any(tr["on_table"] > 0.5):
        # the take-off on the table (a quarter of a second) gets frames of its own
        edge = float(t[tr["on_table"] > 0.5][-1])
        times = np.concatenate([np.linspace(t[0], edge, 20),
                                np.linspace(edge, t[-1], frames)[1:]])
        spec = (summary.get("resolved_problem") or {}).get("table") or {}
        g, length = np.radians(spec.get("angle_deg", 10.0)), spec.get("length", 6.0)
        table = (np.array([-length * np.cos(g), 0.0]), np.array([length * np.sin(g), 0.0]))
    frames = times.size
    fps, slow = playback_fps(duration, frames)
    s = resample(tr, times)
    fig, ac = subplots(figsize=(8, 5))
    # the whole hill as an inset: at true scale a 100 m hill leaves the jumper a few pixels
    ax = ac.inset_axes([0.6, 0.5, 0.39, 0.44])
    xmax = float(max(np.max(tr["x_ski_tip"]), np.max(tr["x_cm"]))) + 8
    for a in (ax, ac):
        if hill is not None:
            a.fill_between(hill["x"], hill["y"], float(np.min(hill["y"])) - 20, color="0.9")
            a.plot(hill["x"], hill["y"], color="0.35", lw=1.0)
        a.set_aspect("equal")
        a.grid(alpha=0.3)
    if table is not None:
        for a in (ax, ac):
            a.plot(*table, color="0.35", lw=2.0)
    ax.plot(tr["x_cm"], tr["y_cm"], color="tab:blue", lw=0.6, ls=":", alpha=0.6)
    ax.set_xlim(min(-5.0, float(np.min(tr["x_ski_tail"])) - 2), xmax)
    if hill is not None:
        sel = hill["x"] <= xmax
        ax.set_ylim(float(np.min(hill["y"][sel])) - 3, float(np.max(tr["y_ski_tip"])) + 4)
    ax.tick_params(labelsize=6)
    ax.set_facecolor((1, 1, 1, 0.85))
    ax.set_title("whole hill [m]", fontsize=7, pad=2)
    ac.set_xlabel("x, forward from the take-off edge [m]")
    ac.set_ylabel("y, up [m]")
    ac.set_title(f"{summary.get('problem', '')}: camera following the jumper, "
                 f"{window:g} m wide, true scale", fontsize=9)
    trail_all, = ax.plot([], [], color="tab:blue", lw=1.2)
    trail_cam, = ac.plot([], [], color="tab:blue", lw=0.8, ls="--", label="centre of mass")
    segments = {}
    for a, lw in ((ax, 1.2), (ac, 2.4)):
        for seg, colour in SEGMENT_COLOURS.items():
            segments[(a, seg)], = a.plot([], [], color=colour, lw=lw, solid_capstyle="round",
                                         label=seg if a is ac else None)
    ac.legend(loc="lower right", fontsize=7)
    readout = ac.text(0.01, 0.98, "", transform=ac.transAxes, ha="left", va="top",
                      fontsize=9, family="monospace",
                      bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"})
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.11, top=0.93)
    # the camera's height in metres that keeps the axes at equal scale
    height = window * (0.82 * 5.0) / (0.89 * 8.0)

    def update(i):
        pts = stick_points(s, i)
        for a in (ax, ac):
            for seg, (x, y) in pts.items():
                segments[(a, seg)].set_data(x, y)
        trail_all.set_data(s["x_cm"][:i + 1], s["y_cm"][:i + 1])
        trail_cam.set_data(s["x_cm"][:i + 1], s["y_cm"][:i + 1])
        cx, cy = s["x_cm"][i], s["y_cm"][i]
        ac.set_xlim(cx - 0.5 * window, cx + 0.5 * window)
        ac.set_ylim(cy - 0.55 * height, cy + 0.45 * height)
        speed = float(np.hypot(s["vx_cm"][i], s["vy_cm"][i]))
        slow_txt = f"  (slow motion ×{slow:.1f})" if slow > 1.05 else ""
        readout.set_text(f"t = {s['t'][i]:5.2f} s{slow_txt}\nx = {cx:5.1f} m  "
                         f"speed {speed:4.1f} m/s")
    return write_animation(fig, update, frames, path, fps=fps, dpi=dpi, mp4=mp4)
