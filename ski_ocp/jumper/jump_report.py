"""The report's whole-jump section, from saved result folders only (docs/MODELLING.md).

Reads ``jump-hubbard1989`` (the whole jump), ``jump-hubbard1989-held`` (the same in-run with
the posture held on the table), ``jump-hubbard1989-headwind``, ``hubbard1989-optimal`` (the
flight-only optimum from Table 3's take-off of Hubbard et al. 1989) and the sweep
``sweeps/sweep-inrun-speed/summary.csv``; every number below comes from there.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ski_ocp.results.report_parts import converged_summary as _load
from ski_ocp.results.report_parts import formatted as _f

JUMP_PROBLEMS = ["jump-hubbard1989", "jump-hubbard1989-held", "jump-hubbard1989-headwind",
                 "jump-hubbard1989-box"]
INRUN_SWEEP = "sweep-inrun-speed"
#: Table 2 of Hubbard et al. (1989), measured take-offs read on a 10 deg table,
#: v_perp = vy cos(gamma) + vx sin(gamma) [m/s]
TABLE2_NORMAL = {"M.N. (nykanen1988)": (23.8, -1.8), "P.U. (ulaga1988)": (23.8, -2.6),
                 "M.E. (edwards1988)": (24.0, -2.9)}


def inrun_rows(results_dir: Path) -> list[tuple[float, float]]:
    """(v_in [m/s], distance [m]) of the converged points of the in-run speed sweep."""
    p = results_dir / "sweeps" / INRUN_SWEEP / "summary.csv"
    if not p.exists():
        return []
    rows = []
    with p.open(newline="") as fh:
        for r in csv.DictReader(fh):
            if str(r.get("success")).lower() in ("true", "1") and r.get("distance_m"):
                rows.append((float(r["inrun.speed"]), float(r["distance_m"])))
    return sorted(rows)


def made_with_generators(summary: dict | None) -> bool:
    """Whether a whole jump's numbers (a result's solution.json or a sweep point's) were
    made with torque generators: its exported take-off carries their activations."""
    return bool(((summary or {}).get("takeoff_state") or {}).get("activations"))


def _sweep_made_with_generators(results_dir: Path) -> bool | None:
    """The in-run sweep's torque model from its first point's record (None without one)."""
    points = sorted((results_dir / "sweeps" / INRUN_SWEEP / "points").glob("*.json"))
    for path in points:
        try:
            return made_with_generators(json.loads(path.read_text()))
        except (OSError, ValueError):
            continue
    return None


def _torque_model(generators: bool) -> str:
    return "torque generators" if generators else "box torque bounds"


def distance_per_inrun_speed(rows) -> float | None:
    """Least-squares slope d(distance)/d(v_in) [m per m/s] over the sweep's points."""
    if len(rows) < 2:
        return None
    v, d = np.array(rows).T
    return float(np.polyfit(v, d, 1)[0])


def jump_section(results_dir: Path) -> list[str]:
    """Markdown lines of the whole-jump section (empty when its results are missing)."""
    results_dir = Path(results_dir)
    jump = _load(results_dir, "jump-hubbard1989")
    if jump is None:
        return []
    gamma = math.radians(((jump.get("resolved_problem") or {}).get("table") or {})
                         .get("angle_deg", 10.0))
    v = jump["takeoff_velocity_mps"]
    out = ["## The whole jump: take-off on the table, then the flight", "",
           "The five-link jumper (knees) extends from the in-run crouch on the 10° table and "
           "flies, both optimised together (docs/MODELLING.md). [jump-hubbard1989]"
           "(jump-hubbard1989/):", "",
           "| quantity | value |", "|---|---|",
           f"| jump distance | {_f(jump['distance_m'])} m |",
           f"| flight time | {_f(jump['flight_time_s'])} s |",
           f"| time on the table | {_f(jump['table_time_s'], '.3f')} s |",
           f"| CM velocity at the edge vx, vy | {_f(v['vx'])}, {_f(v['vy'], '+.2f')} m/s |",
           f"| normal to the table v⊥ | {_f(v['v_normal'])} m/s |",
           f"| angular momentum about the CM at the edge | "
           f"{_f(jump['takeoff_angular_momentum_kgm2ps'], '+.2f')} kg m²/s |",
           f"| peak normal force | {_f(jump['peak_normal_force_bw'])} body weights |",
           f"| centre of pressure range | {_f(jump['cop_range_m'][0])} … "
           f"{_f(jump['cop_range_m'][1])} m from the ski tail |",
           "| joint work on the table (ankle, knee, hip, shoulder) | " + ", ".join(
               _f(w, ".0f") for w in jump["joint_work_table_J"].values()) + " J |",
           "| energy balance residual (table, flight) | " + ", ".join(
               _f(r, ".2g") for r in jump["energy_balance_residual_J"].values()) + " J |",
           f"| lowest height above the table's line in the air (fine grid) | "
           f"{_f(jump.get('table_clearance_min_m'), '.1e')} m |",
           "| bounds that bind on the table | "
           f"{', '.join(jump['active_bounds']['table']) or 'none'} |",
           "| bounds that bind in the air | "
           f"{', '.join(jump['active_bounds']['flight']) or 'none'} |", ""]
    out += ["Take-off velocity normal to the table against the measured take-offs of Table 2 "
            "(Hubbard et al. 1989), read on a 10° table (v⊥ = vy cos γ + vx sin γ):", "",
            "| take-off | vx [m/s] | vy [m/s] | v⊥ [m/s] |", "|---|---|---|---|",
            f"| whole jump (ours) | {_f(v['vx'])} | {_f(v['vy'], '+.2f')} | "
            f"{_f(v['v_normal'])} |"]
    for label, (vx, vy) in TABLE2_NORMAL.items():
        out.append(f"| {label} | {vx:.1f} | {vy:+.1f} | "
                   f"{vy * math.cos(gamma) + vx * math.sin(gamma):.2f} |")
    out.append("")
    flight = _load(results_dir, "hubbard1989-optimal")
    held = _load(results_dir, "jump-hubbard1989-held")
    out += ["| comparison | distance [m] | note |", "|---|---|---|",
            f"| whole jump | {_f(jump['distance_m'])} | take-off made on the table |"]
    if flight is not None:
        to = flight.get("takeoff") or {}
        vx3, vy3 = to.get("vx"), to.get("vy")
        v3 = None if vx3 is None else vy3 * math.cos(gamma) + vx3 * math.sin(gamma)
        th1 = (to.get("th_deg") or [None])[0]
        out.append(f"| flight-only optimum from Table 3's take-off | "
                   f"{_f(flight['distance_m'])} | four-link, vx {_f(vx3, '.1f')}, vy "
                   f"{_f(vy3, '.1f')} m/s given (v⊥ on a 10° table {_f(v3)} m/s), skis "
                   f"{_f(th1, '.0f')}° from the horizontal at the edge (on the table −10°) |")
    box = _load(results_dir, "jump-hubbard1989-box")
    if box is not None:
        bv = box["takeoff_velocity_mps"]["v_normal"]
        out.append(f"| the same with box torque bounds | {_f(box['distance_m'])} | "
                   f"knee ±600 N m at any speed: v⊥ {bv:.2f} m/s, {_f(box['table_time_s'], '.3f')}"
                   f" s on the table, peak N {_f(box['peak_normal_force_bw'])} body weights |")
    if held is not None:
        hv = held["takeoff_velocity_mps"]["v_normal"]
        out.append(f"| the same in-run, posture held on the table | {_f(held['distance_m'])} | "
                   f"no extension (v⊥ {hv:.2f} m/s); the flight optimised |")
        out.append(f"| the extension's worth | {_f(jump['distance_m'] - held['distance_m'])} "
                   "| whole jump minus posture held |")
    wind = _load(results_dir, "jump-hubbard1989-headwind")
    calm_model = made_with_generators(jump)
    if wind is not None and made_with_generators(wind) != calm_model:
        out.append(f"| 2 m/s headwind, take-off re-optimised | {_f(wind['distance_m'])} | "
                   f"its folder was made with the {_torque_model(not calm_model)}, the calm "
                   f"jump with the {_torque_model(calm_model)}: not compared (ski-ocp solve "
                   "jump-hubbard1989-headwind remakes it) |")
    elif wind is not None:
        fis = wind.get("fis_wind_compensation_m")
        error = None if fis is None else wind["distance_m"] + fis - jump["distance_m"]
        out.append(f"| 2 m/s headwind, take-off re-optimised | {_f(wind['distance_m'])} | "
                   f"FIS compensation {_f(fis, '+.2f')} m; (distance + compensation) − calm = "
                   f"{_f(error, '+.2f')} m |")
    out.append("")
    strength = jump.get("strength") or {}
    if strength.get("table"):
        lim = strength.get("limits_takeoff") or {}
        table = strength["table"]
        out += [f"Torque generators at strength scale {strength.get('scale', 1):.4g} "
                "(docs/MODELLING.md, \"Torque generators\"): the take-off is limited by "
                f"{lim.get('generator', '—')} (at 95 % of its available torque or more for "
                f"{_f(lim.get('saturated_for_s'), '.3f')} s on the table); summed peak joint "
                f"power on the table {_f(table['summed_peak_power_W'], '.0f')} W; largest share "
                "of the available torque on the table: " + ", ".join(
                    f"{n} {v:.2f}" for n, v in table["largest_share"].items()) + ".", ""]
        sens = strength.get("sensitivity_m_per_10pct")
        if sens:
            out += ["Strength sensitivities (the envelope theorem at this optimum, first order; "
                    "docs/MODELLING.md, \"Strength sensitivities\"): metres of distance per "
                    "+10 % of T0 — " + ", ".join(
                        f"{j} {sens['joints'][j]:+.2f}" for j in sens["joints_ranked"])
                    + f"; the largest single generator {sens['largest_generator']} "
                    f"({sens['generators'][sens['largest_generator']]:+.2f} m).", ""]
    rows = inrun_rows(results_dir)
    slope = distance_per_inrun_speed(rows)
    sweep_model = _sweep_made_with_generators(results_dir)
    stale = sweep_model is not None and sweep_model != calm_model
    if rows:
        made = (f" (made with the {_torque_model(sweep_model)}, the whole jump above with the "
                f"{_torque_model(calm_model)}: ski-ocp sweep {INRUN_SWEEP} remakes it)"
                if stale else "")
        out += [f"In-run speed ([sweeps/{INRUN_SWEEP}](sweeps/{INRUN_SWEEP}/)){made}: "
                + ", ".join(f"{s:g} m/s → {d:.2f} m" for s, d in rows)
                + f"; least-squares slope {_f(slope)} m per m/s of in-run speed.", ""]
    speed = ((jump.get("resolved_problem") or {}).get("inrun") or {}).get("speed")
    same = [d for s, d in rows if speed is not None and abs(s - speed) < 1e-9]
    note = ""
    if same and not stale and abs(same[0] - jump["distance_m"]) > 1e-3:
        note = (f" The sweep's point at {speed:g} m/s ({same[0]:.2f} m) lies on another branch "
                f"than jump-hubbard1989 ({jump['distance_m']:.2f} m): the sweep follows the one "
                "its first point starts on.")
    out += ["Every whole jump here is a local optimum (the starts tried and the guess used are "
            "in each `solution.json`): other meshes and guesses find others." + note, ""]
    return out
