"""The skier's part of ``ski-ocp report`` (``results/REPORT.md``; named by its registration in
``app/sports.py``): the stroke problems' table, the push problems' distances and energy
budgets, the key figures, the steady-skating section (``cycle_report.py``) and the
discussion's bullet on the push. Every number is read from the result folders.

The report reads ``PROBLEMS`` (solved, in order), ``ANIMATED``, ``COMMANDS``, ``SECTIONS``
and ``DISCUSSION`` (``(order, ...)``: the sports' parts interleaved by order,
``ski_ocp.app.report``)."""

from __future__ import annotations

from pathlib import Path

from ski_ocp.results.report_parts import figure_lines, fmt, get, sci, summary_of
from ski_ocp.skier.cycle_report import CYCLE_PROBLEMS, CYCLE_SWEEPS, cycle_section
from ski_ocp.skier.v2_report import V2_POWER_SWEEP, V2_PROBLEMS, V2_SWEEPS, v2_section

STROKE_PROBLEMS = ["skate-stroke-replay", "skate-push-max-distance", "skate-push-min-effort"]
#: the named problems the report solves, in order
PROBLEMS = STROKE_PROBLEMS + CYCLE_PROBLEMS + V2_PROBLEMS
#: the headline problem whose animation the report draws
ANIMATED = ("skate-push-max-distance",)
#: the named sweeps the report reads (``ski-ocp sweep NAME``), by their place in its list
NAMED_SWEEPS = ((2, "sweep-skate-v0"), (5, "sweep-skate-cycle-slope"), (9, V2_POWER_SWEEP))
# the power sweep without poles (order 8) before the V2 power sweep (9), whose figure draws it
COMMANDS = [(order, f"ski-ocp sweep {name} --out results/sweeps/{name}")
            for order, name in NAMED_SWEEPS] + [
    (8, command) for folder, command, _ in CYCLE_SWEEPS
    if folder not in {name for _, name in NAMED_SWEEPS}] + [
    (8 if k == 0 else 9, command) for k, (_, command, _) in enumerate(V2_SWEEPS)]
KEY_FIGURES = {
    "skate-stroke-replay": ("com.png", "forces.png", "push_fit.png"),
    "skate-push-max-distance": ("push_profile.png", "push_energy.png", "push_com.png"),
    "skate-push-min-effort": ("push_profile.png", "push_energy.png"),
}


def skier_section(results_dir: Path, names=STROKE_PROBLEMS) -> list[str]:
    out = ["## Skate skier (three-body DAE of the skate-skiing dissertation)", "",
           "| problem | status | CoM X distance | final CoM speed | max constraint drift | "
           "objective | iterations |", "|---|---|---|---|---|---|---|"]
    for name in names:
        s = summary_of(results_dir, name)
        if s is None:
            out.append(f"| {name} | not run | | | | | |")
            continue
        drift = s.get("max_constraint_drift")
        drift = fmt(drift, "", 1) if drift is None else format(drift, ".1e")
        out.append(f"| [{name}]({name}/) | {s.get('status')} | "
                   f"{fmt(s.get('distance_m'), 'm', 3)} | "
                   f"{fmt(s.get('final_speed_mps'), 'm/s', 3)} | {drift} | "
                   f"{fmt(s.get('objective'), '', 4)} | {s.get('iterations', '—')} |")
    out.append("")
    out += push_table(results_dir, [n for n in names if n != "skate-stroke-replay"])
    for name in names:
        out += figure_lines(results_dir, name, KEY_FIGURES.get(name, ()),
                            ("stroke.gif",) if name in ANIMATED else ())
    return out


def push_table(results_dir: Path, names) -> list[str]:
    rows = []
    for name in names:
        s = summary_of(results_dir, name)
        if not s or "energy_budget_J" not in s:
            continue
        e = s["energy_budget_J"]
        drift_b = ((s.get("dae_comparison") or {}).get("drift") or {}).get("max_position_at_nodes")

        def j(k):
            v = e.get(k)
            return "—" if v is None else f"{v:.1f}"
        nodes = s.get("drift_at_nodes")
        node_drift = (nodes or {}).get("position") if isinstance(nodes, dict) \
            else s.get("max_constraint_drift")
        rows.append(
            f"| {name} | {fmt(s.get('distance_with_glide_m'), 'm', 3)} "
            f"({fmt(s.get('no_push_distance_with_glide_m'), 'm', 3)}) | "
            f"{fmt(s.get('distance_with_glide_gain_percent'), '%', 2)} | "
            f"{fmt(s.get('mean_vx_cm_mps'), 'm/s', 3)} "
            f"({fmt(s.get('no_push_mean_vx_cm_mps'), 'm/s', 3)}) | "
            f"{fmt(s.get('peak_F_leg_N'), 'N', 0)} | {j('push_work_J')} | {j('driver_work_J')} | "
            f"{j('friction_loss_J')} | {j('drag_loss_J')} | {j('potential_change_J')} | "
            f"{j('kinetic_change_J')} | {sci(e.get('balance_residual_J'))} | "
            f"{sci(node_drift)}"
            f" / {sci(drift_b)} |")
    if not rows:
        return []
    return ["Push problems (docs/MODELLING.md): CoM X distance over the stroke plus the "
            "following glide, with the no-push reference (leg held at l = 0.5 m) in brackets; "
            "energy budget in J (push + drivers − friction − drag − potential change = kinetic "
            "change); position drift at the nodes, drift-free method / Baumgarte variant (solved "
            "beside it with `--set control.checks=full`; — where it was not).", "",
            "| problem | distance + glide | gain | mean CoM X speed | peak F_leg | push | "
            "drivers | friction loss | drag loss | potential change | kinetic change | "
            "balance residual | node drift: drift-free / Baumgarte |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|", *rows, ""]


def discussion(results_dir: Path) -> list[str]:
    """The report discussion's bullet on the optimal push, its numbers read from the result
    folders."""
    g = lambda *k: get(results_dir, *k)  # noqa: E731
    out = []
    push = g("skate-push-max-distance", "distance_with_glide_gain_percent")
    if push is not None:
        e = g("skate-push-max-distance", "energy_budget_J") or {}
        out.append(
            f"- **Skate push.** The optimal push gains {push:.2f} % of stroke-plus-glide "
            f"distance over the no-push stroke, with the whole {e.get('push_work_J', 0):.0f} J "
            f"budget used; the prescribed roll/pitch drivers exchange "
            f"{e.get('driver_work_J', 0):.0f} J with the body (docs/MODELLING.md expects gains of "
            "a few per cent, ~90 J of driver work). Only the push's component that shifts the body "
            "sideways, times sin(ski yaw), moves the CoM forward in this model, and most of "
            "F_leg carries body weight. The energy budget closes to the residual in the table.")
    return out


SECTIONS = [(20, skier_section), (30, cycle_section), (31, v2_section)]
DISCUSSION = [(20, discussion)]
