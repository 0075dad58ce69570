"""The jumper's part of ``ski-ocp report`` (``results/REPORT.md``; named by its registration
in ``app/sports.py``): the flights' table beside Hubbard et al.'s (1989) numbers, how the
optimal flights land, the key figures, the sensitivity to the take-off velocity, the
discussion's bullets on the flights, and the sections of the measured flights
(``measured/report.py``), the wind sweeps (``wind_report.py``) and the whole jump
(``jump_report.py``). Every number is read from the result folders; the papers' come from
``jumper.tables.PUBLISHED_REFERENCE``, shown beside ours, never used as results.

The report reads ``PROBLEMS`` (solved, in order), ``ANIMATED`` (animated), ``COMMANDS``,
``SECTIONS`` and ``DISCUSSION`` (``(order, ...)``: the sports' parts interleaved by order,
``ski_ocp.app.report``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ski_ocp.jumper.jump_report import INRUN_SWEEP, JUMP_PROBLEMS, jump_section
from ski_ocp.jumper.landing_report import HILL_SAFETY_SWEEP, LANDING_PROBLEMS, landing_section
from ski_ocp.jumper.measured.report import MEASURED_PROBLEMS, measured_section
from ski_ocp.jumper.measured.report import SWEEPS as MEASURED_SWEEPS
from ski_ocp.jumper.tables import PUBLISHED_REFERENCE
from ski_ocp.jumper.wind_report import wind_section
from ski_ocp.results.report_parts import figure_lines, fmt, get, summary_of
from ski_ocp.results.store import read_summary
from ski_ocp.results.tables import read_csv

FLIGHT_PROBLEMS = ["hubbard1989-rigid", "hubbard1989-rigid-omega", "calibrate-hubbard1989",
                   "hubbard1989-optimal", "nykanen1988-optimal", "ulaga1988-optimal",
                   "edwards1988-optimal"]
#: the named problems the report solves, in order
PROBLEMS = FLIGHT_PROBLEMS + MEASURED_PROBLEMS + JUMP_PROBLEMS + LANDING_PROBLEMS
#: the headline problem whose animation the report draws
ANIMATED = ("hubbard1989-optimal",)
#: the named sweeps the report reads (``ski-ocp sweep NAME``), by their place in its list
NAMED_SWEEPS = ((1, "sweep-takeoff-vx"), (3, "sweep-wind-uniform"), (4, "sweep-wind-phase"),
                (6, INRUN_SWEEP), (8, HILL_SAFETY_SWEEP))
COMMANDS = [(order, f"ski-ocp sweep {name} --out results/sweeps/{name}")
            for order, name in NAMED_SWEEPS] + [(7, command) for _, command, _ in MEASURED_SWEEPS]
KEY_FIGURES = {
    "hubbard1989-rigid": ("trajectory.png", "angles.png", "aerodynamics.png"),
    "hubbard1989-optimal": ("trajectory.png", "angles.png", "torques.png", "aerodynamics.png"),
    "nykanen1988-optimal": ("trajectory.png", "angles.png"),
    "ulaga1988-optimal": ("trajectory.png",),
    "edwards1988-optimal": ("trajectory.png",),
}


def _landing_numbers(folder: Path):
    """(skis' angle to the slope 0.3 s before touchdown [deg], lowest tail clearance in the
    last 0.3 s [m]) from a saved optimal flight, or None."""
    if not (folder / "trajectory.csv").exists() or not (folder / "hill.csv").exists():
        return None
    tr, hill = read_csv(folder / "trajectory.csv"), read_csv(folder / "hill.csv")
    slope = np.gradient(hill["y"], hill["x"])
    t = tr["t"]
    k = int(np.searchsorted(t, t[-1] - 0.3))
    rel = np.degrees(tr["th1"][k] - np.arctan(np.interp(tr["x_ankle"][k], hill["x"], slope)))
    tail = tr["y_ski_tail"] - np.interp(tr["x_ski_tail"], hill["x"], hill["y"])
    return float(rel), float(tail[t >= t[-1] - 0.3][:-1].min())


def _landing_table(results_dir: Path, names) -> list[str]:
    """How each optimal flight lands, read from its trajectory and hill tables."""
    rows = []
    for name in names:
        nums = _landing_numbers(results_dir / name)
        if nums is None:
            continue
        s = summary_of(results_dir, name) or {}
        rows.append(f"| {name} | {nums[0]:+.1f}° | {1000 * nums[1]:.0f} mm | "
                    f"{fmt(s.get('landing_normal_speed_mps'), 'm/s')} | "
                    f"{fmt(s.get('landing_equivalent_fall_height_m'), 'm')} | "
                    f"{s.get('guess_used', '—')} |")
    if not rows:
        return []
    return ["How the optimal flights land (the flight model's landing: docs/MODELLING.md): the "
            "skis' angle to the local slope 0.3 s before touchdown (+ = nose up), the ski "
            "tail's smallest height above the snow in the last 0.3 s, the CM's slope-normal "
            "speed at touchdown and the fall height it is worth.", "",
            "| problem | skis to slope at t_f − 0.3 s | lowest tail clearance, last 0.3 s | "
            "normal speed | equivalent fall | initial guess used |", "|---|---|---|---|---|---|",
            *rows, ""]


def jumper_section(results_dir: Path, names=FLIGHT_PROBLEMS) -> list[str]:
    out = ["## Ski jumper (Hubbard, Hibbard, Yeadon & Komor 1989)", "",
           "| problem | ours: distance | ours: flight time | paper: distance | paper: flight time "
           "| status | iterations | largest interval defect | touched by |",
           "|---|---|---|---|---|---|---|---|---|"]
    figs = []
    for name in names:
        s = summary_of(results_dir, name)
        ref = PUBLISHED_REFERENCE.get(name, {})
        if s is None:
            out.append(f"| {name} | not run | | {fmt(ref.get('distance_m'), 'm')} | "
                       f"{fmt(ref.get('flight_time_s'), 's')} | | | | |")
            continue
        defect = s.get("max_interval_defect")
        if isinstance(defect, dict):
            defect = ", ".join(f"{k} {v:.1e}" for k, v in defect.items())
        out.append(
            f"| [{name}]({name}/) | {fmt(s.get('distance_m'), 'm')} | "
            f"{fmt(s.get('flight_time_s'), 's')} | {fmt(ref.get('distance_m'), 'm')} | "
            f"{fmt(ref.get('flight_time_s'), 's')} | {s.get('status')} | "
            f"{s.get('iterations', '—')} | {defect or '—'} | {s.get('touch_point') or '—'} |")
        figs.append(name)
    out.append("")
    extras = []
    for name in names:
        s = summary_of(results_dir, name)
        if s and s.get("parameters"):
            extras.append(f"- `{name}` parameters: " + ", ".join(
                f"{k} = {v:.4g}" for k, v in s["parameters"].items()))
        if s and s.get("objective_terms"):
            extras.append(f"- `{name}` objective terms: " + ", ".join(
                f"{k} = {v:.6g}" for k, v in s["objective_terms"].items()))
    out += extras + ([""] if extras else [])
    out += _landing_table(results_dir, [n for n in names if n.endswith("-optimal")])
    for name in figs:
        out += figure_lines(results_dir, name, KEY_FIGURES.get(name, ("trajectory.png",)),
                            ("flight.gif",) if name in ANIMATED else ())
    return out


def sensitivity_section(results_dir: Path) -> list[str]:
    p = results_dir / "sweeps" / "sweep-takeoff-vx" / "sensitivity.json"
    if not p.exists():
        return []
    sens = read_summary(p, "sweep sensitivity")
    out = ["### Sensitivity of the optimal distance to the take-off velocity", "",
           "At the nominal take-off (hubbard1989-optimal), in m per m/s: the NLP's parametric "
           "sensitivity (implicit-function theorem on the KKT system), finite differences of "
           "re-solves, and differences over the sweep points.", "",
           "| derivative | parametric (IFT) | FD of re-solves | FD over the sweep |",
           "|---|---|---|---|"]
    for key in ("d_distance_d_vx", "d_distance_d_vy"):
        d = sens.get(key) or {}
        fd = (d.get("finite_difference_resolves") or {}).get("value")
        sw = (d.get("finite_difference_sweep") or {}).get("value") \
            if isinstance(d.get("finite_difference_sweep"), dict) else None
        out.append(f"| {key} | {fmt(d.get('parametric_ift'))} | {fmt(fd)} | {fmt(sw)} |")
    dvy = (sens.get("d_distance_d_vy") or {}).get("parametric_ift")
    if dvy is not None:
        out += ["", f"Linearised, 1.1 m/s more vertical take-off velocity is worth "
                f"{1.1 * dvy:+.1f} m here; Hubbard et al.'s sensitivity studies: ≈ +7 m."]
    return out + [""]


def _alpha_sentence(result_dir: Path) -> str:
    """Angle of attack through the optimal flight, read from its trajectory."""
    p = result_dir / "trajectory.csv"
    if not p.exists():
        return ""
    tr = read_csv(p)
    t, a = tr["t"], np.degrees(tr["alpha"])
    at = [float(np.interp(f * t[-1], t, a)) for f in (0.1, 0.5, 0.8)]
    theta = np.degrees(tr["theta"])
    opened = (t[np.argmax(theta > theta[len(t) // 2] + 10)]
              if np.any(theta > theta[len(t) // 2] + 10) else t[-1])
    return (f"Our angle of attack is {at[0]:.0f}° at 10 % of the flight, {at[1]:.0f}° at half "
            f"and {at[2]:.0f}° at 80 % (Hubbard et al.'s best jumper: ≈30° through mid-flight "
            f"rising to ≈40° near landing; Remizov: the optimum rises through the flight). The "
            f"jumper opens up for the landing (theta 10° above its mid-flight value) "
            f"{t[-1] - opened:.2f} s before touchdown (Hubbard et al.: a very rapid transition of "
            f"≈0.3 s).")


def discussion(results_dir: Path) -> list[str]:
    """The report discussion's bullets on the flights, every number read from the result
    folders."""
    g = lambda *k: get(results_dir, *k)  # noqa: E731
    out = []
    rd, rt = g("hubbard1989-rigid", "distance_m"), g("hubbard1989-rigid", "flight_time_s")
    if rd is not None:
        out.append(
            f"- **Rigid flight (Table 3).** Ours: {rd:.2f} m in {rt:.2f} s; Hubbard et al. "
            "(1989): 91.86 m in 3.62 s. Tani & Iuchi's (1971) wind-tunnel tables, which the "
            "paper interpolated, are not public: the default `hubbard1989` surrogate "
            "(docs/MODELLING.md: Chikazumi's fit, the paper's ×1.2 lift and ×0.85 drag "
            "corrections, smooth posture factors, a pitching moment trimming near 35°) has the "
            "right magnitudes but is not their data, and `k89` is an ICR-1992-style stand-in for "
            "the 1988 normal hill, whose survey is not public either.")
    om = g("hubbard1989-rigid-omega", "parameters", "omega")
    if om is not None:
        out.append(
            f"- **Take-off rotation.** Hubbard et al. chose omega to maximise the rigid range and "
            f"used −0.34 rad/s; our rigid optimum is omega = {om:.3f} rad/s "
            f"({g('hubbard1989-rigid-omega', 'distance_m'):.2f} m), a flat maximum.")
    cal = g("calibrate-hubbard1989", "calibrated")
    if cal:
        out.append(
            f"- **Calibration.** Reproducing 91.86 m and 3.62 s needs lift scale "
            f"{cal['lift_scale']:.3f} and drag scale {cal['drag_scale']:.3f} (paper: 1.2 and "
            "0.85): the surrogate is within a few per cent of the paper's corrected data in the "
            "ratio that decides the range.")
    od, ot = g("hubbard1989-optimal", "distance_m"), g("hubbard1989-optimal", "flight_time_s")
    if od is not None and rd is not None:
        h = g("hubbard1989-optimal", "landing_equivalent_fall_height_m")
        out.append(
            f"- **Optimal flight (Table 3).** {od:.2f} m in {ot:.2f} s, "
            f"{100 * (od / rd - 1):+.1f} % distance over our rigid flight; the paper's "
            "preliminary optimisation gave 95.3 m in 4.4 s (+6 % distance, +38 % time vs the "
            "actual jump). " + _alpha_sentence(results_dir / "hubbard1989-optimal")
            + (f" The touchdown is hard: the slope-normal speed is worth a {h:.2f} m fall." if h
               else ""))
    rows, ours = [], []
    for name, who, measured in (("nykanen1988-optimal", "M.N.", 89.5),
                                ("ulaga1988-optimal", "P.U.", 72.0),
                                ("edwards1988-optimal", "M.E.", 55.0)):
        d = g(name, "distance_m")
        if d is not None:
            rows.append(f"{who} {d:.1f} m (measured {measured} m)")
            ours.append(d)
    order = ("the order of the three jumpers is the measured one"
             if ours == sorted(ours, reverse=True)
             else "the order of the three jumpers differs from the measured one")
    if rows:
        out.append(
            "- **The 1988 take-offs.** Optimal flights from the measured take-offs: "
            + "; ".join(rows) + ". These take-offs leave the table crouched (theta ≈ 85–99°) "
            "with the skis nose-down and 1.8–2.9 m/s downward, far from Table 3's flight "
            "position at vy = 0, so they fly much shorter under this model; " + order
            + ". The measured jumps were flown on the real hill "
            "in real air with the jumpers' own technique, which the stand-in hill and the "
            "aerodynamic surrogate do not reproduce, so the absolute gap is not a verdict on "
            "the jumpers.")
    angles = [n[0] for n in (_landing_numbers(results_dir / m) for m in FLIGHT_PROBLEMS
                             if m.endswith("-optimal")) if n is not None]
    if angles:
        out.append(
            "- **Landing, a known limitation** (docs/MODELLING.md). Every optimum approaches "
            f"tail-low, the skis {min(angles):.0f}–{max(angles):.0f}° nose-up to the slope 0.3 s "
            "before touchdown, and pivots onto the slope at the end with the ski tail riding the "
            "clearance (table above): a flight model without ground contact rewards it. "
            "Reported, not hidden.")
    return out


def accuracy(results_dir: Path) -> list[str]:
    """The discussion's bullet on how the optimal solutions' accuracy is checked."""
    out = []
    out += ["- **Accuracy.** Every optimal solution is checked by re-integrating each mesh "
            "interval from its own start with its own controls (cvodes, rtol 1e-10); the "
            "largest defects are in the table. The whole-flight open-loop re-simulation is "
            "stored in each `solution.json` but not used as the accuracy measure: the flight "
            "is open-loop unstable.", ""]
    return out




SECTIONS = [(10, jumper_section), (40, measured_section), (60, sensitivity_section),
            (70, wind_section), (80, jump_section), (85, landing_section)]
DISCUSSION = [(10, discussion), (90, accuracy)]
