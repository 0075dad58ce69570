"""Figures of the squat jump (tasks squat-jump and calibrate-strength), drawn from a result's
numbers only: each joint's torque inside its available envelope ``[-T_max,flex, T_max,ext]``
with the generators' activations below (docs/MODELLING.md, "Torque generators")."""

from __future__ import annotations

import numpy as np

from ski_ocp.results.figures import label_axes, subplots

JOINTS = ("ankle", "knee", "hip", "shoulder")


def _torque_and_activations(top, bottom, t, tr, joint: str, col: int, lw: float):
    """Joint ``joint``'s torque ``T`` (width ``lw``) over its envelope drawn in ``top`` and its
    activations a_ext, a_flex in ``bottom``, the axes labelled (column ``col``)."""
    top.plot(t, tr[f"T_{joint}"], color="tab:red", lw=lw, label="torque T")
    top.axhline(0.0, color="0.3", lw=0.5)
    label_axes(top, "", "torque [N m]" if col == 0 else "", joint, fontsize=7)
    bottom.plot(t, tr[f"a_{joint}_ext"], color="tab:blue", label="a_ext")
    bottom.plot(t, tr[f"a_{joint}_flex"], color="tab:orange", label="a_flex")
    bottom.set_ylim(-0.05, 1.05)
    label_axes(bottom, "t [s]", "activation" if col == 0 else "", "", fontsize=7)


def squat_figures(summary, tr, tables) -> list:
    """(file name, draw) pairs of a squat jump's figures."""
    del tables
    return [("generators.png", lambda: generator_envelopes(summary, tr))]


def generator_envelopes(summary, tr):
    """Per joint: the torque (positive: the extensor's direction) inside its envelope (top)
    and the activations a_ext, a_flex (bottom)."""
    t = tr["t"]
    fig, axes = subplots(2, 4, figsize=(15, 6.5), sharex=True,
                         gridspec_kw={"height_ratios": [2, 1]})
    for col, j in enumerate(JOINTS):
        top, bottom = axes[0][col], axes[1][col]
        top.fill_between(t, -tr[f"Tmax_{j}_flex"], tr[f"Tmax_{j}_ext"], color="0.88",
                         label="available [-Tmax,flex, Tmax,ext]")
        top.plot(t, tr[f"Tmax_{j}_ext"], color="0.5", lw=0.8)
        top.plot(t, -tr[f"Tmax_{j}_flex"], color="0.5", lw=0.8)
        _torque_and_activations(top, bottom, t, tr, j, col, lw=1.6)
    h = summary.get("jump_height_m")
    title = f"{summary.get('problem', '')}: squat jump"
    if h is not None:
        title += f", height {h:.3f} m at strength scale {summary.get('strength_scale', 1):.4g}"
    fig.suptitle(title)
    return fig


def jump_strength_figures(summary, tr, tables) -> list:
    """(file name, draw) pairs of a whole jump's (or a table phase's) generators: none with
    box torque bounds."""
    del tables
    if "a_knee_ext" not in tr:
        return []
    return [("generators.png", lambda: jump_envelopes(summary, tr))]


def jump_envelopes(summary, tr):
    """Per joint, over the table and the flight: the torque (positive: the extensor's
    direction) inside its available envelope ``[-T_max,flex, T_max,ext]`` (top; the ankle in
    the air inside its box bound, the binding's) and the activations (bottom), the edge
    marked."""
    t = np.asarray(tr["t"])
    on = np.asarray(tr.get("on_table", np.ones_like(t))) > 0.5
    edge = summary.get("table_time_s", float(t[on][-1]) if on.any() else None)
    rp = summary.get("resolved_problem") or {}
    ankle_box = (rp.get("controls") or {}).get("ankle_torque") or {}
    fig, axes = subplots(2, 4, figsize=(16, 7), sharex=True,
                         gridspec_kw={"height_ratios": [2, 1]})
    for col, j in enumerate(JOINTS):
        top, bottom = axes[0][col], axes[1][col]
        hi, lo = np.asarray(tr[f"Tmax_{j}_ext"]), -np.asarray(tr[f"Tmax_{j}_flex"])
        top.fill_between(t, lo, hi, where=np.isfinite(hi), color="0.88",
                         label="available [-Tmax,flex, Tmax,ext]")
        top.plot(t, hi, color="0.5", lw=0.8)
        top.plot(t, lo, color="0.5", lw=0.8)
        if j == "ankle" and np.any(~np.isfinite(hi)) and ankle_box:
            air = ~np.isfinite(hi)
            sign = 1.0              # the ankle's extensor direction is the chain's (c = +1)
            top.fill_between(t, sign * ankle_box.get("lb", -300.0),
                             sign * ankle_box.get("ub", 300.0), where=air, color="tab:blue",
                             alpha=0.08, label="in the air: the binding's box bound")
        _torque_and_activations(top, bottom, t, tr, j, col, lw=1.5)
        if edge is not None:
            for ax in (top, bottom):
                ax.axvline(edge, color="k", lw=1.0, ls="-.",
                           label=f"edge ({edge:.3f} s)" if ax is top else None)
    title = f"{summary.get('problem', '')}: torque generators"
    scale = (summary.get("strength") or {}).get("scale")
    if scale is not None:
        title += f" (strength scale {scale:.4g})"
    if summary.get("distance_m") is not None:
        title += f", {summary['distance_m']:.2f} m"
    fig.suptitle(title)
    return fig
