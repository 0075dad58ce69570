"""The report's section on steady skating (docs/MODELLING.md, "Steady skating"): the cycle's
numbers beside the single-stroke problems', what the transfer is worth, whether the V widens
uphill, the mean speed beside v0, the stroke-time and power studies, and the model's limits."""

from __future__ import annotations

import csv
import json
from pathlib import Path

CYCLE_PROBLEMS = ["skate-cycle-fixed", "skate-cycle-max-speed"]
# (folder under results/sweeps, the command that writes it, its varied field)
CYCLE_SWEEPS = [
    ("sweep-skate-cycle-slope",
     "ski-ocp sweep sweep-skate-cycle-slope --out results/sweeps/sweep-skate-cycle-slope",
     "stroke.track_slope_deg"),
    ("skate-cycle-power",
     "ski-ocp sweep skate-cycle-fixed --vary cycle.power_w=150:400:50 "
     "--out results/sweeps/skate-cycle-power", "cycle.power_w"),
    ("skate-cycle-stroke-time",
     "ski-ocp sweep skate-cycle-fixed --vary stroke.duration=0.5:1.2:0.1 "
     "--out results/sweeps/skate-cycle-stroke-time", "stroke.duration"),
]


def _json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _rows(path: Path) -> list[dict]:
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError:
        return []
    out = []
    for r in rows:
        if r.get("success") not in ("True", "true", "1"):
            continue
        conv = {}
        for k, v in r.items():
            try:
                conv[k] = float(v)
            except (TypeError, ValueError):
                conv[k] = v
        out.append(conv)
    return out


def _f(v, spec=".3f"):
    return "—" if v is None else format(v, spec)


def problem_rows(results_dir: Path, names, row, columns: int, needs: str | None = None):
    """A table's rows of the named problems' result folders: ``row(name, summary)`` for each
    ``solution.json`` present (and holding the key ``needs``, if given), else the name and
    "not run" across the table's ``columns``. Returns (lines, {name: summary} of the rows
    drawn from a folder)."""
    lines, found = [], {}
    for name in names:
        s = _json(results_dir / name / "solution.json")
        if s is None or (needs is not None and needs not in s):
            lines.append(f"| {name} | not run |" + " |" * (columns - 2))
            continue
        found[name] = s
        lines.append(row(name, s))
    return lines, found


def sweep_points(results_dir: Path, folder: str, field: str) -> list[dict]:
    """The converged points of the sweep ``results_dir/sweeps/folder`` (its ``summary.csv``)
    in the order of the varied ``field``; none where the sweep has not run."""
    points = _rows(results_dir / "sweeps" / folder / "summary.csv")
    points.sort(key=lambda r: r[field])
    return points


def _cycle_row(name, s) -> str:
    d = s["driver_work_J"]
    return (f"| [{name}]({name}/) | {s['status']} | {_f(s['steady_speed_mps'])} | "
            f"{_f(s['mean_speed_mps'])} | {_f(s['ski_yaw_deg'], '.1f')} | "
            f"{_f(s['push_work_J'], '.1f')} | {_f(d['positive'], '.1f')} / "
            f"{_f(d['negative'], '.1f')} | {_f(s['friction_work_J'], '.1f')} | "
            f"{_f(s['drag_work_J'], '.1f')} | {_f(s['potential_change_J'], '.1f')} | "
            f"{_f(s['transfer_loss_J'], '.1f')} | {_f(s['energy_balance_residual_J'], '.1e')} | "
            f"{_f(s['periodicity_residual']['speed_mps'], '.1e')} | "
            f"{_f(s['peak_force_body_weights'], '.2f')} | {', '.join(s['active_bounds'])} |")


def cycle_section(results_dir) -> list[str]:
    """Markdown lines of the steady skating section, from the result folders present."""
    results_dir = Path(results_dir)
    out = ["## Steady skating: the stroke as a cycle", "",
           "One stroke on ski A linked to itself through the step onto the mirrored ski B "
           "(body 3 keeps its velocity, the next stroke glides along ski B's line at "
           "v0⁺ = v3(T)·e_B); steady state v0⁺ = v0; work budget push + drivers ≤ P̄ T "
           "(docs/MODELLING.md, after Allinger & van den Bogert 1997 and the three-body model "
           "of the skate-skiing dissertation). Works over one stroke [J]; drivers' positive / "
           "negative work apart.", "",
           "| problem | status | v0 [m/s] | v̄ [m/s] | ψ [deg] | push | drivers +/− | "
           "friction | drag | potential | transfer loss | balance residual | "
           "periodicity [m/s] | peak F_leg [m g] | active bounds |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows, cycles = problem_rows(results_dir, CYCLE_PROBLEMS, _cycle_row, 15)
    out += rows
    out.append("")
    push = _json(results_dir / "skate-push-max-distance" / "solution.json")
    fixed = cycles.get("skate-cycle-fixed")
    if push is not None and fixed is not None:
        out += ["**Beside the single stroke.** skate-push-max-distance pushes one 0.8 s stroke "
                f"from a 5 m/s glide on a 2° incline and ends at {push['final_speed_mps']:.3f} "
                f"m/s (the push gains {push['distance_with_glide_gain_percent']:.2f} % of the "
                "distance over the no-push stroke: one stroke cannot propel). As a cycle, the "
                f"same stroke on the flat at ψ = 15° holds v0 = {fixed['steady_speed_mps']:.3f} "
                f"m/s stroke after stroke with {fixed['work_budget_J']:.0f} J a stroke "
                f"({fixed['power_w']:.0f} W).", ""]
    if fixed is not None:
        gain = fixed.get("transfer_gain_mps")
        out += ["**What the transfer is worth.** Of v0⁺ = v3(T)·e_B, "
                f"{gain:.3f} m/s ({100 * gain / fixed['steady_speed_mps']:.1f} %) comes from "
                "the redirection: v3(T)·e_B − v3(T)·e_A, the sideways velocity the push gives "
                "the body, read along the new ski (sin 2ψ of it; nothing at ψ = 0, where the "
                "CoM's momentum along the ski only decays). The step itself costs "
                f"{fixed['transfer_loss_J']:.1f} J of kinetic "
                "energy (the velocity across the new ski, the ski's and leg's motion) and the "
                f"reset to the start posture drops "
                f"{fixed['potential_change_split_J']['posture_reset']:.1f} J of potential "
                "energy of the raised body.", ""]
    slope = sweep_points(results_dir, "sweep-skate-cycle-slope", "stroke.track_slope_deg")
    if slope:
        widen = all(b["ski_yaw_deg"] > a["ski_yaw_deg"] for a, b in zip(slope, slope[1:]))
        out += ["**Uphill** (skate-cycle-max-speed, ψ free in 5°-35°):", "",
                "| slope [deg] | v0 [m/s] | v̄ [m/s] | ψ [deg] | transfer gain [m/s] |",
                "|---|---|---|---|---|"]
        for r in slope:
            out.append(f"| {r['stroke.track_slope_deg']:g} | {r['steady_speed_mps']:.3f} | "
                       f"{r['mean_speed_mps']:.3f} | {r['ski_yaw_deg']:.1f} | "
                       f"{r['transfer_gain_mps']:.3f} |")
        out += ["", ("The optimum widens the V uphill, as skiers do: ψ rises from "
                     f"{slope[0]['ski_yaw_deg']:.1f}° to {slope[-1]['ski_yaw_deg']:.1f}°."
                     if widen else "The optimum does not widen the V monotonically uphill."),
                "On the steeper slopes the mean forward speed v̄ falls further below v0 "
                f"(at {slope[-1]['stroke.track_slope_deg']:g}°: v̄ = "
                f"{slope[-1]['mean_speed_mps']:.3f} against v0 = "
                f"{slope[-1]['steady_speed_mps']:.3f} m/s): the wide V spends the speed "
                "sideways, and maximising v0 is not maximising v̄.", ""]
    power = sweep_points(results_dir, "skate-cycle-power", "cycle.power_w")
    if power:
        out += ["**Speed against power** (ψ = 15°, flat, T = 0.8 s): "
                + ", ".join(f"{r['cycle.power_w']:.0f} W → {r['steady_speed_mps']:.2f} m/s"
                            for r in power) + ".", ""]
    stroke = sweep_points(results_dir, "skate-cycle-stroke-time", "stroke.duration")
    if stroke:
        best = max(stroke, key=lambda r: r["steady_speed_mps"])
        best_mean = max(stroke, key=lambda r: r["mean_speed_mps"])
        means = [r["mean_speed_mps"] for r in stroke]
        spread = max(means) - min(means)
        out += ["**Stroke time** (ψ = 15°, P̄ = 250 W, so a longer stroke has a larger budget "
                "P̄ T; flat): "
                + ", ".join(f"T = {r['stroke.duration']:.1f} s → v0 {r['steady_speed_mps']:.2f}"
                            f" / v̄ {r['mean_speed_mps']:.2f} m/s" for r in stroke)
                + f". v0 is highest at T = {best['stroke.duration']:.1f} s, v̄ at T = "
                f"{best_mean['stroke.duration']:.1f} s (v̄ varies by "
                f"{spread:.2f}"
                " m/s over the range). The model does not pick T by itself (left free it runs "
                "to a bound), so T is a parameter of the problem.", ""]
    out += ["**Limits of the model, in plain words.** No poles here: V2 skating takes much "
            "of its propulsion from the poles, so these steady speeds are far below a race's "
            "(roughly 6-7 m/s on flat sections; the next section adds the poles). One leg is "
            "modelled; the other is the next stroke's by "
            "symmetry, and the swing leg's return, the step's timing and its cost are not "
            "modelled: the step is instantaneous and puts the body back in the start posture "
            "for nothing. Every rotation is prescribed by the driver laws; only the glide and "
            "the leg's extension are free.", ""]
    for name in cycles:
        for png in ("cycle_push.png", "cycle_energy.png", "cycle_top_view.png"):
            if (results_dir / name / png).exists():
                out.append(f"![{name} {png}]({name}/{png})")
    for folder, _, _ in CYCLE_SWEEPS:
        if (results_dir / "sweeps" / folder / "cycle_speed.png").exists():
            out.append(f"![{folder}](sweeps/{folder}/cycle_speed.png)")
    out.append("")
    return out
