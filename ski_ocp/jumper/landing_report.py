"""The report's section on real hills and the landing (docs/MODELLING.md, "Landing";
docs/HILLS.md), from saved result folders only: the whole jumps with the landing on two
shipped hills (``jump-innsbruck``, ``jump-planica``) against their K and HS, the equivalent
fall height and the peak landing force, what the landing changes (``jump-innsbruck`` against
``jump-innsbruck-touchdown``, the same jump ending at the touchdown), skijumpdesign's
point-mass EFH for the same hill and take-off, and the hill-safety sweep
(``sweeps/sweep-hill-safety``)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from ski_ocp.errors import InputError
from ski_ocp.jumper.build import certified_hill
from ski_ocp.results.report_parts import converged_summary as _load
from ski_ocp.results.report_parts import figure_lines
from ski_ocp.results.report_parts import formatted as _f

LANDING_PROBLEMS = ["jump-innsbruck", "jump-innsbruck-touchdown", "jump-planica"]
HILL_SAFETY_SWEEP = "sweep-hill-safety"
#: the tail-low pivot counts as gone when the skis come within this angle of the slope over
#: the flight's last 0.2 s [deg] and the tail rides the clearance for less than this [s]
PIVOT_ANGLE_DEG = 10.0
PIVOT_RIDE_S = 0.05



def _hill_points(s: dict) -> tuple:
    """(K's arc from F, HS) [m] of a result's certified hill, rebuilt from its resolved
    problem (None where it cannot be)."""
    spec = (s.get("resolved_problem") or {}).get("hill") or {}
    try:
        k = certified_hill(spec).profile.summary()["k_arc_from_F_m"]
    except (InputError, KeyError, TypeError, AttributeError):
        k = None
    return k, s.get("hill_size_m")


def pivot_gone(approach: dict | None) -> bool | None:
    """Whether a whole jump's approach to the touchdown is free of the tail-low pivot."""
    if not approach:
        return None
    return (approach["ski_to_slope_max_deg"] < PIVOT_ANGLE_DEG
            and approach["tail_on_clearance_s"] < PIVOT_RIDE_S)


def touchdown_posture(results_dir: Path, name: str) -> dict | None:
    """The posture at touchdown of a whole jump's result (the last row of its
    ``trajectory.csv``, the flight's end): theta (legs to skis), sigma (legs to torso), kappa
    (knee flexion) [deg] and the CM's velocity (vx, vy) [m/s]; None without the table."""
    p = Path(results_dir) / name / "trajectory.csv"
    if not p.exists():
        return None
    with p.open(newline="") as fh:
        last = None
        for last in csv.DictReader(fh):
            pass
    if not last:
        return None
    try:
        out = {k: math.degrees(float(last[k])) for k in ("theta", "sigma", "kappa")}
        out.update(vx=float(last["vx_cm"]), vy=float(last["vy_cm"]))
    except (KeyError, ValueError):
        return None
    return out


def along_the_landing_hill(res: dict) -> list[str]:
    """Markdown table of a hill-safety study (``hill_safety.json``): per in-run speed and
    wind, the landing distance, the EFH at touchdown and the peak N, ordered along the
    landing hill (by in-run speed, one column per wind)."""
    ok = [r for r in res.get("points") or [] if r.get("distance_m") is not None]
    if not ok:
        return []
    winds = sorted({r["wind_x_mps"] for r in ok})
    speeds = sorted({r["inrun_speed_mps"] for r in ok})
    cell = {(r["inrun_speed_mps"], r["wind_x_mps"]): r for r in ok}
    out = ["EFH and peak landing N along the landing hill (distance [m] / EFH [m] / peak N "
           "[BW] of each optimal jump):", "",
           "| v_in [m/s] | " + " | ".join(f"wind {w:+g} m/s" for w in winds) + " |",
           "|---|" + "---|" * len(winds)]
    for v in speeds:
        row = []
        for w in winds:
            r = cell.get((v, w))
            row.append("not solved" if r is None else
                       f"{r['distance_m']:.1f} / {_f(r.get('efh_m'))} / "
                       f"{_f(r.get('peak_normal_force_bw'), '.1f')}")
        out.append(f"| {v:g} | " + " | ".join(row) + " |")
    efh = [r["efh_m"] for r in ok if r.get("efh_m") is not None]
    peak = [r["peak_normal_force_bw"] for r in ok if r.get("peak_normal_force_bw") is not None]
    if efh and peak:
        out += ["", f"Over these jumps the EFH spans {min(efh):.2f}–{max(efh):.2f} m and the "
                f"peak N only {min(peak):.1f}–{max(peak):.1f} body weights: the plastic impact's "
                "impulse, not N, stops the body's motion into the slope (docs/MODELLING.md, "
                "\"Landing\"), so here the EFH and the impact's loss measure how hard a jump "
                "lands, and N does not."]
    return out


def landing_section(results_dir: Path) -> list[str]:
    """Markdown lines of the section (empty when none of its results is there)."""
    results_dir = Path(results_dir)
    runs = {n: _load(results_dir, n) for n in LANDING_PROBLEMS}
    if not any(runs.values()):
        return []
    out = ["## Real hills and the landing", "",
           "Whole jumps (take-off on the hill's table, flight, landing) on certified ICR 2008 "
           "hills (docs/HILLS.md); the skis land with a plastic impact and carry the jumper "
           "on the profile while the legs absorb (docs/MODELLING.md, \"Landing\"). Distances "
           "are arcs from F; K is K's arc from F. EFH is the equivalent fall height v⊥²/2g of "
           "the CM at touchdown (skijumpdesign's measure: 0.5 m benign, 1.0 m a compromise, "
           "1.5 m its sensible absolute maximum); the point mass is skijumpdesign's measure "
           "for the same hill and take-off, flown with no air (no drag, no lift): a point "
           "launched from the edge with the CM's velocity there, and the same point at the "
           "take-off's angle with the speed that lands it where the jumper touched down "
           "(skijumpdesign's EFH of a landing point). Peak landing forces measured on "
           "jumpers: 1.1–5.3 body weights per foot (Bessone et al. 2019).", "",
           "| problem | v_in [m/s] | distance [m] | K / HS [m] | EFH [m] | peak N [BW] "
           "(after) | deepest knee | impact: impulse [N s], loss [J] | energy residual "
           "landing [J] | point mass, take-off velocity: distance, EFH | point mass landing "
           "there: speed, EFH |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in runs.items():
        if s is None:
            continue
        k, hs = _hill_points(s)
        land = s.get("landing") or {}
        pm = land.get("point_mass") or {}
        there = land.get("point_mass_same_landing") or {}
        speed = ((s.get("resolved_problem") or {}).get("inrun") or {}).get("speed")
        out.append(
            f"| [{name}]({name}/) | {_f(speed, '.1f')} | {_f(s.get('distance_m'))} | "
            f"{_f(k, '.1f')} / {_f(hs, '.1f')} | {_f(land.get('efh_touchdown_m'))} | "
            f"{_f(land.get('peak_normal_force_bw'))} "
            f"({_f(land.get('peak_normal_force_time_s'), '.3f')} s) | "
            f"{_f(land.get('deepest_knee_flexion_deg'), '.0f', '°')} | "
            f"{_f(land.get('impact_normal_impulse_Ns'), '.0f')}, "
            f"{_f(land.get('impact_energy_loss_J'), '.0f')} | "
            f"{_f(land.get('energy_balance_residual_landing_J'), '.2g')} | "
            f"{_f(pm.get('distance_m'), '.1f')} m, {_f(pm.get('efh_m'))} m | "
            f"{_f(there.get('speed_mps'), '.1f')} m/s, {_f(there.get('efh_m'))} m |")
    against = []
    for name in ("jump-innsbruck", "jump-planica"):
        s = runs.get(name)
        k, hs = _hill_points(s) if s else (None, None)
        if s and k is not None and hs is not None:
            against.append(f"{name} lands {s['distance_m']:.1f} m, {s['distance_m'] - k:+.1f} m "
                           f"from K and {s['distance_m'] - hs:+.1f} m from HS")
    if against:
        out += ["", "Against the hills' points: " + "; ".join(against) + "."]
    with_, without = runs.get("jump-innsbruck"), runs.get("jump-innsbruck-touchdown")
    if with_ and without:
        a, b = with_.get("touchdown_approach") or {}, without.get("touchdown_approach") or {}
        gone = pivot_gone(a)
        out += ["", "What the landing changes on Innsbruck (the same jump ending at the "
                "touchdown, without the landing phase, beside it): "
                f"distance {_f(with_['distance_m'])} m against {_f(without['distance_m'])} m "
                f"({_f(with_['distance_m'] - without['distance_m'], '+.2f')} m); the skis' "
                "largest angle to the slope over the flight's last 0.2 s "
                f"{_f(a.get('ski_to_slope_max_deg'), '+.1f')}° against "
                f"{_f(b.get('ski_to_slope_max_deg'), '+.1f')}°, the ski tail on the clearance "
                f"for {_f(a.get('tail_on_clearance_s'), '.3f')} s against "
                f"{_f(b.get('tail_on_clearance_s'), '.3f')} s; the EFH at touchdown "
                f"{_f((with_.get('landing') or {}).get('efh_touchdown_m'))} m."]
        pa, pb = (touchdown_posture(results_dir, n)
                  for n in ("jump-innsbruck", "jump-innsbruck-touchdown"))
        if pa and pb:
            straighter = ("straighter" if pa["kappa"] < pb["kappa"] - 5.0 else
                          "more bent" if pa["kappa"] > pb["kappa"] + 5.0 else "as bent")
            out[-1] += (" The posture at touchdown (legs to skis θ, legs to torso σ, knee "
                        f"κ): {pa['theta']:.0f}°, {pa['sigma']:.0f}°, {pa['kappa']:.0f}° "
                        f"against {pb['theta']:.0f}°, {pb['sigma']:.0f}°, {pb['kappa']:.0f}°:"
                        f" with the landing the jumper touches down with the knees {straighter}"
                        ".")
        out[-1] += (" The tail-low "
                "pivot of a flight that ends at the touchdown is "
                + ("gone." if gone else "not gone." if gone is not None else "not measured."))
    sweep = results_dir / "sweeps" / HILL_SAFETY_SWEEP / "hill_safety.json"
    if sweep.exists():
        res = json.loads(sweep.read_text())
        out += ["", f"The hill's safety on {res.get('hill')} ([{HILL_SAFETY_SWEEP}]"
                f"(sweeps/{HILL_SAFETY_SWEEP}/)): in-run speeds × uniform winds, each the "
                "optimal jump. Beyond HS: "
                f"{', '.join(res.get('beyond_hs') or []) or 'none'}; above EFH 1.5 m: "
                f"{', '.join(res.get('above_efh_limit') or []) or 'none'}.", ""]
        out += along_the_landing_hill(res)
        out += ["", f"![hill safety](sweeps/{HILL_SAFETY_SWEEP}/hill_safety.png)"]
    out.append("")
    for name in ("jump-innsbruck", "jump-planica"):
        if runs.get(name):
            out += figure_lines(results_dir, name,
                                ("landing_sticks.png", "landing_forces.png", "hill.png"))
    return out
