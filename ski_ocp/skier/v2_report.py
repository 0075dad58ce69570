"""The report's section on V2 skating with poles (docs/MODELLING.md, "Skating with poles"): the
V2 cycles' numbers, the same budget with and without poles on the flat and uphill, the
speed-power curve beside race speed, the arms' share study, and where the model stands against
a race's 6.3 m/s on the flat and the 85 % pole share of G3 uphill, with what binds. Every number
is read from the result folders."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ski_ocp.skier.cycle_report import _f, _json, _rows, problem_rows, sweep_points
from ski_ocp.skier.sweep_outputs import NO_POLES_POWER_SWEEP, RACE_SPEED_FLAT

V2_PROBLEMS = ["skate-cycle-v2", "skate-cycle-v2-uphill"]
#: the problems without poles at the same budget: (V2 problem, its comparison, how to read it)
NO_POLES = {"skate-cycle-v2": ("skate-cycle-max-speed", None),
            "skate-cycle-v2-uphill": ("sweep-skate-cycle-slope", 3.0)}
V2_POWER_SWEEP = "sweep-skate-v2-power"
#: (folder under results/sweeps, the command that writes it, its varied field)
V2_SWEEPS = [
    (NO_POLES_POWER_SWEEP,
     f"ski-ocp sweep skate-cycle-max-speed --vary cycle.power_w=150:450:50 "
     f"--out results/sweeps/{NO_POLES_POWER_SWEEP}", "cycle.power_w"),
    ("skate-v2-uphill-arms-share",
     "ski-ocp sweep skate-cycle-v2-uphill --vary poles.max_work_share=0.5:1.0:0.25 "
     "--out results/sweeps/skate-v2-uphill-arms-share", "poles.max_work_share"),
]
#: G3 uphill: share of the propulsion from the poles (Zhao et al. 2023, 2.78 m/s on 3-5°)
RACE_POLE_SHARE_UPHILL = 0.85


def _no_poles(results_dir: Path, name: str) -> dict | None:
    """The steady speed and yaw of the comparison without poles (a result folder, or a
    slope sweep's point)."""
    other, slope = NO_POLES[name]
    if slope is None:
        s = _json(results_dir / other / "solution.json")
        return None if s is None else {"v0": s["steady_speed_mps"], "vbar": s["mean_speed_mps"],
                                       "yaw": s["ski_yaw_deg"], "source": f"[{other}]({other}/)"}
    rows = _rows(results_dir / "sweeps" / other / "summary.csv")
    for r in rows:
        if abs(r.get("stroke.track_slope_deg", np.nan) - slope) < 1e-9:
            return {"v0": r["steady_speed_mps"], "vbar": r["mean_speed_mps"],
                    "yaw": r["ski_yaw_deg"],
                    "source": f"{other} at {slope:g}° ([sweep](sweeps/{other}/))"}
    return None


def _row(name, s) -> str:
    p, d = s["poles"], s["driver_work_J"]
    return (f"| [{name}]({name}/) | {s['status']} | {_f(s['track_slope_deg'], '.0f')} | "
            f"{_f(s['steady_speed_mps'])} | {_f(s['mean_speed_mps'])} | "
            f"{_f(s['ski_yaw_deg'], '.2f')} | {_f(p['poling_time_s'])} "
            f"({_f(p['pushing_time_s'])}) | {_f(p['peak_force_body_weights'], '.2f')} | "
            f"{_f(s['push_work_J'], '.1f')} | {_f(d['positive'], '.1f')} / "
            f"{_f(d['negative'], '.1f')} | {_f(s['pole_work_J'], '.1f')} | "
            f"{_f(s['posture_reset_work_J'], '.1f')} | {_f(100 * p['pole_share'], '.1f')} % | "
            f"{_f(p['length_at_release_m'])} / {_f(p['plant_length_m'] + p['reach_m'])} | "
            f"{_f(s['energy_balance_residual_J'], '.1e')} | {s['iterations']} | "
            f"{', '.join(s['active_bounds'])} |")


def _crossing(xs, ys, level):
    """The first x at which the piecewise-linear curve (xs, ys) reaches ``level``, or None."""
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if y0 < level <= y1:
            return x0 + (level - y0) * (x1 - x0) / (y1 - y0)
    return None


def v2_section(results_dir) -> list[str]:
    """Markdown lines of the V2 section, from the result folders present."""
    results_dir = Path(results_dir)
    out = ["## Skating with poles: the V2 (G3) cycle", "",
           "Both poles push together with one force F_p ≥ 0 along the line from the tips, "
           "planted on the track plane at 75° behind the shoulder point at the start of every "
           "stroke, to the shoulder point on the upper body; the stroke is two phases of the "
           "multi-phase engine, poling (free duration T_pole ≥ 0.1 s, F_p ≤ 0.6 m g, the arms' "
           "reach l(0) ≤ l ≤ l(0) + 0.65 m) then the leg alone, joined to the next, mirrored "
           "stroke by the transfer of the cycle without poles. One budget: push + drivers + "
           "poles W_p + posture reset W_reset ≤ P̄ T, with W_p ≤ 0.5 P̄ T (the arms' share; "
           "ski_ocp's default, as is the force bound: docs/MODELLING.md, \"Skating with "
           "poles\"). Works over one stroke [J]; T_pole with the time the poles push in "
           "brackets; l = |shoulder − tip| at release against its bound.", "",
           "| problem | status | slope [deg] | v0 [m/s] | v̄ [m/s] | ψ [deg] | T_pole (F_p > 0) "
           "[s] | peak F_p [m g] | push | drivers +/− | W_p | W_reset | pole share | "
           "l at release / bound [m] | balance residual [J] | iterations | active bounds |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows, v2s = problem_rows(results_dir, V2_PROBLEMS, _row, 17, needs="poles")
    out += rows
    out.append("")
    comp, wider = [], []
    for name, s in v2s.items():
        base = _no_poles(results_dir, name)
        if base is None:
            continue
        wider.append(base["yaw"] > s["ski_yaw_deg"])
        gain = s["steady_speed_mps"] - base["v0"]
        comp.append(f"| {s['track_slope_deg']:g}° | {s['work_budget_J']:.0f} J | "
                    f"{base['v0']:.3f} ({base['source']}, ψ {base['yaw']:.1f}°) | "
                    f"{s['steady_speed_mps']:.3f} (ψ {s['ski_yaw_deg']:.1f}°) | {gain:+.3f} "
                    f"({100 * gain / base['v0']:+.1f} %) | {base['vbar']:.3f} → "
                    f"{s['mean_speed_mps']:.3f} |")
    if comp:
        out += ["**The same budget with and without poles** (250 W, T = 0.8 s, ψ free in "
                "5°-35°):", "",
                "| slope | budget | v0 without poles [m/s] | v0 with poles [m/s] | gain | "
                "v̄ without → with [m/s] |", "|---|---|---|---|---|---|", *comp, ""]
    if len(v2s) == 2:
        a, b = (v2s[n]["ski_yaw_deg"] for n in V2_PROBLEMS)
        out += [(f"With poles the optimum widens the V uphill too: ψ {a:.1f}° on the flat, "
                 f"{b:.1f}° on 3°." if b > a else
                 f"With poles the optimum does not widen the V uphill: ψ {a:.1f}° on the flat, "
                 f"{b:.1f}° on 3°.")
                + (" Without poles the V is wider at the same budget, on the flat and uphill "
                   "(the leg's sideways push is then the only propulsion)."
                   if len(wider) == 2 and all(wider) else ""), ""]
    power = sweep_points(results_dir, V2_POWER_SWEEP, "cycle.power_w")
    base_power = {r["cycle.power_w"]: r for r in
                  _rows(results_dir / "sweeps" / NO_POLES_POWER_SWEEP / "summary.csv")}
    cross = None
    if power:
        out += [f"**Speed against power** ([{V2_POWER_SWEEP}](sweeps/{V2_POWER_SWEEP}/), "
                "flat; without poles: "
                f"[{NO_POLES_POWER_SWEEP}](sweeps/{NO_POLES_POWER_SWEEP}/), ψ free too):", "",
                "| P̄ [W] | v0 with poles [m/s] | v0 without [m/s] | ψ with [deg] | T_pole [s] "
                "| W_p [J] | W_reset [J] | pole share |", "|---|---|---|---|---|---|---|---|"]
        for r in power:
            b = base_power.get(r["cycle.power_w"])
            out.append(f"| {r['cycle.power_w']:.0f} | {r['steady_speed_mps']:.3f} | "
                       f"{_f(b['steady_speed_mps'] if b else None)} | "
                       f"{r['ski_yaw_deg']:.2f} | {_f(r.get('poling_time_s'))} | "
                       f"{_f(r.get('pole_work_J'), '.1f')} | "
                       f"{_f(r.get('posture_reset_work_J'), '.1f')} | "
                       f"{_f(100 * r['pole_share'], '.1f')} % |")
        xs = [r["cycle.power_w"] for r in power]
        cross = _crossing(xs, [r["steady_speed_mps"] for r in power], RACE_SPEED_FLAT)
        monotone = all(b["steady_speed_mps"] >= a["steady_speed_mps"]
                       for a, b in zip(power, power[1:]))
        out += ["", ("More budget never gives less speed along the sweep. " if monotone else
                     "The speed does not rise with the budget at every point of the sweep. ")
                + (f"The model reaches race speed on the flat ({RACE_SPEED_FLAT} m/s) at "
                   f"P̄ ≈ {cross:.0f} W." if cross is not None else
                   f"The model does not reach {RACE_SPEED_FLAT} m/s within the sweep."), ""]
    arms = sweep_points(results_dir, "skate-v2-uphill-arms-share", "poles.max_work_share")
    if arms:
        out += ["**The arms' share** (skate-cycle-v2-uphill with W_p ≤ share · P̄ T): "
                + ", ".join(f"share {r['poles.max_work_share']:.2f} → v0 "
                            f"{r['steady_speed_mps']:.3f} m/s, W_p {r['pole_work_J']:.0f} J, "
                            f"pole share {100 * r['pole_share']:.0f} %" for r in arms) + ".", ""]
    out += _standing(v2s, cross, arms, power)
    for name in v2s:
        for png in ("cycle_push.png", "cycle_poles.png", "cycle_energy.png", "stroke.gif"):
            if (results_dir / name / png).exists():
                out.append(f"![{name} {png}]({name}/{png})")
    if (results_dir / "sweeps" / V2_POWER_SWEEP / "v2_poles.png").exists():
        out.append(f"![{V2_POWER_SWEEP}](sweeps/{V2_POWER_SWEEP}/v2_poles.png)")
    out.append("")
    return out


def _standing(v2s: dict, cross, arms, power) -> list[str]:
    """Where the model stands against race skating, and why."""
    flat, up = v2s.get("skate-cycle-v2"), v2s.get("skate-cycle-v2-uphill")
    if flat is None and up is None:
        return []
    lines = ["**Against race skating.**"]
    if flat is not None:
        p = flat["poles"]
        lines.append(
            f"On the flat the V2 cycle glides at v0 = {flat['steady_speed_mps']:.2f} m/s at "
            f"{flat['power_w']:.0f} W ({100 * flat['steady_speed_mps'] / RACE_SPEED_FLAT:.0f} % "
            f"of the {RACE_SPEED_FLAT} m/s of open-field race skating, Smith & Heagy 1994)"
            + (f"; it needs P̄ ≈ {cross:.0f} W to reach it" if cross is not None else "")
            + f". What binds: {', '.join(flat['active_bounds'])}. The poles spend their "
            f"whole share of the budget (W_p = {flat['pole_work_J']:.0f} J of "
            f"{flat['pole_work_bound_J']:.0f} J) at the force bound "
            f"({p['peak_force_body_weights']:.2f} m g) in a short push (F_p > 0 for "
            f"{p['pushing_time_s']:.3f} s of T_pole = {p['poling_time_s']:.3f} s), and the "
            f"pole share is {100 * p['pole_share']:.0f} %.")
    if up is not None:
        p = up["poles"]
        lines.append(
            f"On the 3° uphill the pole share is {100 * p['pole_share']:.0f} % against about "
            f"{100 * RACE_POLE_SHARE_UPHILL:.0f} % measured in G3 (Zhao et al. 2023, 2.78 m/s "
            f"on 3-5°; the model: v0 = {up['steady_speed_mps']:.2f} m/s, v̄ = "
            f"{up['mean_speed_mps']:.2f} m/s). What binds: {', '.join(up['active_bounds'])}: "
            f"the arms' share of the budget caps W_p at {up['pole_work_bound_J']:.0f} J, the "
            f"force at {p['max_force_body_weights']:g} m g, and the reach "
            f"(l = {p['length_at_release_m']:.3f} m at release, bound "
            f"{p['plant_length_m'] + p['reach_m']:.3f} m) ends the poling phase.")
    if arms:
        top = max(arms, key=lambda r: r["poles.max_work_share"])
        lines.append(
            f"With the arms allowed {100 * top['poles.max_work_share']:.0f} % of the budget the "
            f"uphill pole share is {100 * top['pole_share']:.0f} % (v0 "
            f"{top['steady_speed_mps']:.3f} m/s): the measured share is a matter of how much "
            "work the arms may deliver, which no public data fix for this model (0.5 is "
            "ski_ocp's default).")
    lines.append(
        "Two simplifications push the other way: friction is computed with N = body weight "
        "although the poles, pushing up along a line 75° steep, unload the ski by up to "
        f"{0.6 * np.sin(np.radians(75)):.2f} body weights while they push (the model's friction "
        "is too high then), and the stroke time is a fixed 0.8 s (a parameter of the model, as "
        "without poles); the force bound 0.6 m g and the arms' share are ski_ocp's defaults, "
        "not measurements.")
    same = [r for r in power if flat is not None and abs(r["cycle.power_w"] - flat["power_w"])
            < 1e-9]
    if same and abs(same[0]["steady_speed_mps"] - flat["steady_speed_mps"]) > 1e-6:
        d = same[0]["steady_speed_mps"] - flat["steady_speed_mps"]
        lines.append(
            f"The optimum is local: the sweep's {flat['power_w']:.0f} W point, warm from its "
            f"neighbour, settles {d:+.4f} m/s from skate-cycle-v2's cold solve (T_pole "
            f"{same[0]['poling_time_s']:.3f} against {flat['poles']['poling_time_s']:.3f} s): "
            "while F_p = 0 inside the poling phase, where the phase ends is nearly free.")
    return [" ".join(lines), ""]
