"""The hill's safety (docs/MODELLING.md, "Landing"): whole jumps with the landing over in-run
speeds and uniform winds, each the optimal jump for that condition, and how hard each lands —
the equivalent fall height ``EFH = v_perp^2 / 2 g`` at touchdown (skijumpdesign's measure:
0.5 m benign, 1.0 m a compromise, 1.5 m its sensible absolute maximum) and the peak normal
force of the snow in body weights — against the landing distance, K and HS. This is what
skijumpdesign does for terrain-park jumps with a point mass, here with the jumper's own
optimal flights and landings.

``ski-ocp study hill-safety HILL`` (:func:`study_problem` writes the sweep's problem) or a
shipped sweep (``sweep-hill-safety``); the study runs after the sweep's points
(:func:`study`): ``hill_safety.csv``, ``hill_safety.json`` and the figure
``hill_safety.png``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ski_ocp.jumper import build
from ski_ocp.jumper.hills import load_profile
from ski_ocp.jumper.schema import JumperProblem
from ski_ocp.problems.hills import read_hill_file
from ski_ocp.results.figures import save_figure, subplots
from ski_ocp.results.tables import dumps, rows_text, write_atomic

#: skijumpdesign's EFH lines [m]: benign, a compromise, the sensible absolute maximum
EFH_LINES = (0.5, 1.0, 1.5)
EFH_LIMIT = 1.5
#: The default speeds: the hill's v0 - 1.5 ... v0 + 1.5 m/s by 0.5; the winds [m/s]
SPEED_OFFSETS = tuple(np.round(np.arange(-1.5, 1.51, 0.5), 10))
WINDS = (-2.0, 0.0, 2.0)
COLUMNS = ("key", "inrun_speed_mps", "wind_x_mps", "success", "distance_m", "efh_m",
           "peak_normal_force_bw", "peak_normal_force_time_s", "deepest_knee_flexion_deg",
           "impact_energy_loss_J", "beyond_hs", "above_efh_limit")


def varies_hill_safety(points) -> bool:
    """A sweep of whole jumps with the landing (its points' records carry ``landing``)."""
    return any(isinstance((p.get("record") or {}).get("landing"), dict) for p in points)


def study(plan, rows, points, out, figures=True) -> dict | None:
    """The hill-safety study of a sweep of whole jumps with the landing (None for others);
    writes its table, numbers and figure into ``out``."""
    del plan, rows
    if not points or not varies_hill_safety(points):
        return None
    setup = build.build_setup(JumperProblem.model_validate(points[0]["data"]))
    summary = setup.hill.profile.summary() if hasattr(setup.hill, "profile") else {}
    k_arc = summary.get("k_arc_from_F_m")
    hs = setup.hill_size
    res = {"hill": setup.hill.name, "k_arc_from_F_m": k_arc, "hs_m": hs,
           "efh_lines_m": list(EFH_LINES), "points": [],
           "method": __doc__.split("\n\n", 1)[0]}
    for p in points:
        rec, data = p.get("record") or {}, p["data"]
        land = rec.get("landing") or {}
        row = {"key": p["key"], "inrun_speed_mps": data["inrun"]["speed"],
               "wind_x_mps": (data.get("wind") or {}).get("x", 0.0),
               "success": bool(rec.get("success"))}
        if rec.get("success") and land:
            d, efh = rec.get("distance_m"), land.get("efh_touchdown_m")
            row.update(distance_m=d, efh_m=efh,
                       peak_normal_force_bw=land.get("peak_normal_force_bw"),
                       peak_normal_force_time_s=land.get("peak_normal_force_time_s"),
                       deepest_knee_flexion_deg=land.get("deepest_knee_flexion_deg"),
                       impact_energy_loss_J=land.get("impact_energy_loss_J"),
                       beyond_hs=bool(hs is not None and d > hs),
                       above_efh_limit=bool(efh is not None and efh > EFH_LIMIT))
        res["points"].append(row)
    ok = [r for r in res["points"] if "distance_m" in r]
    res["beyond_hs"] = [r["key"] for r in ok if r["beyond_hs"]]
    res["above_efh_limit"] = [r["key"] for r in ok if r["above_efh_limit"]]
    out = Path(out)
    write_atomic(out / "hill_safety.json", dumps(res) + "\n")
    write_atomic(out / "hill_safety.csv", rows_text(res["points"], list(COLUMNS)))
    if figures and ok:
        res["figures"] = [str(f) for f in save_figure(plot_hill_safety(res),
                                                      out / "hill_safety.png")]
    return res


def plot_hill_safety(res: dict):
    """Landing distance against the EFH at touchdown and against the peak landing N, one
    marker per wind (its in-run speed written beside it), K and HS drawn across, the EFH
    lines 0.5, 1.0, 1.5 m drawn up; points beyond HS or above 1.5 m circled in red."""
    fig, (ax1, ax2) = subplots(1, 2, figsize=(11, 4.6), sharey=True)
    ok = [r for r in res["points"] if "distance_m" in r]
    winds = sorted({r["wind_x_mps"] for r in ok})
    markers = dict(zip(winds, ("v", "o", "^", "s", "D", "P")))
    for ax, key, label in ((ax1, "efh_m", "equivalent fall height at touchdown [m]"),
                           (ax2, "peak_normal_force_bw", "peak normal force N [body weights]")):
        for w in winds:
            rs = [r for r in ok if r["wind_x_mps"] == w]
            ax.plot([r[key] for r in rs], [r["distance_m"] for r in rs], markers[w], ls="-",
                    lw=0.8, label=f"wind {w:+g} m/s")
            for r in rs:
                ax.annotate(f"{r['inrun_speed_mps']:g}", (r[key], r["distance_m"]),
                            textcoords="offset points", xytext=(4, 2), fontsize=7)
                if r["beyond_hs"] or r["above_efh_limit"]:
                    ax.plot(r[key], r["distance_m"], "o", ms=11, mfc="none", mec="tab:red")
        for value, name in ((res.get("k_arc_from_F_m"), "K"), (res.get("hs_m"), "HS")):
            if value is not None:
                ax.axhline(value, color="0.4", ls="--", lw=0.8)
                ax.text(ax.get_xlim()[0], value, f" {name} {value:.1f} m", va="bottom",
                        fontsize=8, color="0.3")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    ax1.set_ylabel("landing distance [m] (arc from F)")
    for h in EFH_LINES:
        ax1.axvline(h, color="tab:red" if h == EFH_LIMIT else "0.6", ls=":", lw=1.0)
        ax1.text(h, ax1.get_ylim()[0], f" {h:g} m", rotation=90, va="bottom", fontsize=8)
    ax1.legend(fontsize=8, loc="lower right")
    named = res.get("beyond_hs", []) + res.get("above_efh_limit", [])
    fig.suptitle(f"{res.get('hill')}: the hill's safety over in-run speed [m/s] and wind"
                 + (f" (red: beyond HS or above EFH {EFH_LIMIT:g} m: {len(set(named))})"
                    if named else ""), fontsize=10)
    return fig


def readme_lines(res: dict | None) -> list[str]:
    """The README's section of the hill-safety study: its table and the named conditions."""
    if not res:
        return []
    lines = ["", "## The hill's safety", "",
             f"K at {res['k_arc_from_F_m']:.2f} m, HS {res['hs_m']:.2f} m of arc from F; "
             f"EFH lines {', '.join(f'{h:g}' for h in EFH_LINES)} m.", "",
             "| in-run [m/s] | wind [m/s] | distance [m] | EFH [m] | peak N [BW] | "
             "at [s] | knee max [deg] | |", "|---|---|---|---|---|---|---|---|"]
    for r in res["points"]:
        if "distance_m" not in r:
            lines.append(f"| {r['inrun_speed_mps']:g} | {r['wind_x_mps']:+g} | not solved "
                         "| | | | | |")
            continue
        flags = ", ".join(f for f, on in (("beyond HS", r["beyond_hs"]),
                                         (f"EFH > {EFH_LIMIT:g} m", r["above_efh_limit"]))
                          if on)
        lines.append(f"| {r['inrun_speed_mps']:g} | {r['wind_x_mps']:+g} | "
                     f"{r['distance_m']:.2f} | {r['efh_m']:.2f} | "
                     f"{r['peak_normal_force_bw']:.2f} | {r['peak_normal_force_time_s']:.3f} "
                     f"| {r['deepest_knee_flexion_deg']:.0f} | {flags} |")
    lines += ["", f"Beyond HS: {', '.join(res['beyond_hs']) or 'none'}. Above EFH "
              f"{EFH_LIMIT:g} m: {', '.join(res['above_efh_limit']) or 'none'}."]
    return lines


def summary_lines(res: dict | None) -> list[str]:
    """The command line's lines of the study: the named conditions."""
    if not res:
        return []
    return [f"hill safety on {res['hill']}: beyond HS ({res['hs_m']:.1f} m): "
            f"{', '.join(res['beyond_hs']) or 'none'}; above EFH {EFH_LIMIT:g} m: "
            f"{', '.join(res['above_efh_limit']) or 'none'}"]


def hill_safety_problem(hill: str) -> dict:
    """The sweep problem of ``ski-ocp study hill-safety HILL`` (:func:`study_problem`) for a
    shipped hill's name or a hill file, its v0 the hill's (else 23.5 m/s).

    Raises
    ------
    InputError
        One line naming the hill file and the field: unreadable, malformed, or a certificate
        the profile refuses (a missing field, βK outside [βL, βP], rL <= 0, h/n outside (0, 1)).
    """
    hill_file = read_hill_file(hill)
    load_profile(hill)
    v0 = hill_file.fields.get("v0")
    return study_problem(hill, v0 if isinstance(v0, (int, float)) else None)


def study_problem(hill: str, v0: float | None, speed: float = 23.5) -> dict:
    """The sweep problem of ``ski-ocp study hill-safety HILL`` as data: the whole jump with
    the landing on the hill (a shipped hill's name or a hill file), over the in-run speeds
    v0 - 1.5 ... v0 + 1.5 m/s by 0.5 (v0 the hill's, else ``speed``) and the winds -2, 0,
    +2 m/s (uniform, horizontal)."""
    base = speed if v0 is None else v0
    path = Path(hill)
    spec = ({"kind": "icr2008", "file": str(path.resolve())}
            if hill.endswith((".yaml", ".yml")) or path.exists() else hill)
    name = path.stem if isinstance(spec, dict) else hill
    return {"name": f"hill-safety-{name}",
            "description": f"The hill's safety on {name}: whole jumps with the landing over "
                           "in-run speeds x uniform winds, each the optimal jump",
            "model": "jumper", "task": "jump", "jumper": {"knee": True}, "hill": spec,
            "landing": {"phase": True},
            # box torque bounds, as jump-innsbruck: the landing with the torque generators
            # does not converge yet (docs/MODELLING.md, "The landing")
            "strength": {"model": "box"},
            "sweep": {"vary": {"inrun.speed": [float(round(base + o, 6))
                                               for o in SPEED_OFFSETS],
                               "wind.x": list(WINDS)}}}
