"""V2 skating (skier/v2.py): the steady cycle whose stroke is a poling phase and a leg-only
phase, on coarse meshes: the poles switched off give the cycle without poles, the planted tip
and the force's line, the reach, the energy balance with the poles' work, the budget's effect
on the speed, and bad pole settings refused at their field."""

from dataclasses import replace

import numpy as np
import pytest

from ski_ocp.app.cli import main
from ski_ocp.problems import load
from ski_ocp.skier import cycle as C
from ski_ocp.skier import v2
from ski_ocp.skier.build import build_setup

LEG_INTERVALS, POLE_INTERVALS = 8, 2          # a 0.8 s stroke: 0.08 s intervals
BASE_INTERVALS = LEG_INTERVALS + POLE_INTERVALS


def _settings(name, *sets):
    return C.settings(build_setup(load(name, list(sets))[0]))


def _v2_settings(*sets, name="skate-cycle-v2"):
    return _settings(name, f"transcription.intervals={LEG_INTERVALS}",
                     f"poles.intervals={POLE_INTERVALS}", *sets)


def _solved(st, **kw):
    vs = v2.solve_v2(st, **kw)
    assert vs.solution.success, vs.solution.status
    return vs, v2.evaluate(vs)[0]


@pytest.fixture(scope="module")
def flat():
    """The V2 cycle on the flat (free yaw, free poling time) and its numbers and columns."""
    vs = v2.solve_v2(_v2_settings())
    assert vs.solution.success, vs.solution.status
    n, cols = v2.evaluate(vs)
    return vs, n, cols


@pytest.fixture(scope="module")
def no_poles_flat():
    cs = C.solve_cycle(_settings("skate-cycle-max-speed",
                                 f"transcription.intervals={BASE_INTERVALS}"))
    assert cs.solution.success, cs.solution.status
    return cs, C.evaluate(cs)[0]


# --------------------------------------------------------------------------------------------
# the poles switched off

@pytest.mark.parametrize("name", ["skate-cycle-fixed", "skate-cycle-max-speed"])
def test_v2_cycle_with_the_pole_force_bounded_to_zero_is_the_cycle_without_poles(name,
                                                                                   no_poles_flat):
    if name == "skate-cycle-max-speed":
        cs, base = no_poles_flat
    else:
        cs = C.solve_cycle(_settings(name, f"transcription.intervals={BASE_INTERVALS}"))
        assert cs.solution.success, cs.solution.status
        base = C.evaluate(cs)[0]
    # the poling phase held at two of the base's intervals, so that both meshes are one
    T_pole = POLE_INTERVALS * 0.8 / BASE_INTERVALS
    st = _settings(name, f"transcription.intervals={LEG_INTERVALS}",
                   f"poles.intervals={POLE_INTERVALS}", "poles.max_force_body_weights=0",
                   f"poles.min_duration={T_pole}", f"poles.max_duration={T_pole}")
    assert st.poles is not None
    # started from the cycle without poles, split at the release
    _, n = _solved(st, guess=cs)
    assert n["steady_speed_mps"] == pytest.approx(base["steady_speed_mps"], abs=1e-6)
    assert n["ski_yaw_deg"] == pytest.approx(base["ski_yaw_deg"], abs=1e-5)
    assert abs(n["pole_work_J"]) < 1e-8 and n["poles"]["peak_force_N"] < 1e-6
    # the posture reset is never charged without poles
    assert n["posture_reset_work_J"] < 1e-6
    assert n["push_work_J"] == pytest.approx(base["push_work_J"], abs=1e-4)


# --------------------------------------------------------------------------------------------
# the poles pushing

def test_pole_tip_stays_planted_and_the_force_line_passes_through_it_at_every_node(flat):
    vs, n, cols = flat
    p = n["poles"]
    # the tip is the plant of the poling phase's first posture, a parameter of the phase
    assert p["tip_plant_residual_m"] < 1e-9
    poling = vs.solution.phase(v2.POLING)
    q0 = np.atleast_2d(poling.states["q"])[0]
    tip, _, _ = (np.array(x).ravel() for x in vs.vo.forces.poles.plant_function()(
        q0, np.radians(n["ski_yaw_deg"]), np.radians(n["track_slope_deg"])))
    assert np.allclose(p["tip"], tip, atol=1e-9)
    on = np.asarray(cols["t"]) <= p["poling_time_s"] + 1e-12
    assert np.all(np.asarray(cols["pole_tip_x"])[on] == p["tip"][0])
    # the force at every point lies on the line through the shoulder and the fixed tip and
    # points from the tip to the shoulder, of size F_p
    R_S = np.vstack([np.asarray(cols[f"shoulder_{a}"])[on] for a in "xyz"])
    f = np.vstack([np.asarray(cols[f"pole_force_{a}"])[on] for a in "xyz"])
    arm = R_S - np.asarray(p["tip"])[:, None]
    F = np.asarray(cols["F_pole"])[on]
    pushing = F > 1e-6
    assert pushing.any()
    unit = arm / np.linalg.norm(arm, axis=0)
    assert np.allclose(f[:, pushing], F[pushing] * unit[:, pushing], rtol=1e-10, atol=1e-9)
    assert p["force_line_off_tip"] < 1e-12


def test_pole_force_is_zero_after_release_and_within_its_bounds(flat):
    vs, n, cols = flat
    st = vs.vo.settings
    bw = st.params.body_weight
    t = np.asarray(cols["t"])
    after = t > n["poles"]["poling_time_s"] + 1e-12
    assert after.any()
    assert np.all(np.asarray(cols["F_pole"])[after] == 0.0)
    assert np.all(np.asarray(cols["power_pole"])[after] == 0.0)
    # the leg phase has no pole force at all: no such control in its statement
    assert "F_pole" not in vs.solution.phase(v2.LEG).controls
    F = np.asarray(vs.solution.phase(v2.POLING).controls["F_pole"])
    assert np.all(F >= -1e-7 * bw) and np.all(F <= st.poles.max_force(bw) * (1 + 1e-7))
    assert n["poles"]["peak_force_body_weights"] > 0.1          # the poles push


def test_arms_stay_within_their_reach_and_the_poling_time_within_its_bounds(flat):
    vs, n, cols = flat
    p = n["poles"]
    on = np.asarray(cols["t"]) <= p["poling_time_s"] + 1e-12
    ell = np.asarray(cols["pole_length"])[on]
    assert np.all(ell >= p["plant_length_m"] - 1e-7)
    assert np.all(ell <= p["plant_length_m"] + p["reach_m"] + 1e-7)
    assert ell[0] == pytest.approx(p["plant_length_m"], abs=1e-9)
    # the plant: l(0) = h_S / sin(beta)
    assert p["plant_length_m"] == pytest.approx(p["plant_height_m"] / np.sin(np.radians(75.0)),
                                                rel=1e-9)
    lo, hi = p["poling_time_bounds_s"]
    assert lo - 1e-9 <= p["poling_time_s"] <= hi + 1e-9
    assert p["pushing_time_s"] <= p["poling_time_s"] + 1e-12
    assert n["stroke_time_s"] == pytest.approx(0.8, abs=1e-9)


def test_v2_cycle_budget_holds_with_the_pole_work_and_the_arms_share(flat):
    vs, n, _ = flat
    budget = n["work_budget_J"]
    spent = (n["push_work_J"] + n["driver_work_J"]["net"] + n["pole_work_J"]
             + n["posture_reset_work_J"])
    assert spent == pytest.approx(n["budget_spent_J"], abs=1e-9)
    assert spent <= budget * (1 + 1e-6)
    assert n["pole_work_J"] <= vs.vo.settings.poles.max_work(budget) + 1e-5
    assert n["pole_work_J"] > 1.0
    assert 0.0 < n["poles"]["pole_share"] < 1.0


def test_v2_cycle_energy_balance_closes_with_the_pole_work(flat):
    _, coarse, _ = flat
    total_in = coarse["push_work_J"] + coarse["driver_work_J"]["positive"] + coarse["pole_work_J"]
    assert abs(coarse["energy_balance_residual_J"]) < 1e-4 * total_in
    # without the poles' work the balance would not close
    assert abs(coarse["energy_balance_residual_J"] - coarse["pole_work_J"]) > 0.1 * total_in
    per = coarse["periodicity_residual"]
    assert per["speed_mps"] < 1e-8 and per["posture"] < 1e-10
    assert coarse["max_constraint_drift"] < 1e-9


@pytest.mark.slow
def test_v2_cycle_energy_residual_falls_with_the_mesh_at_the_collocation_order(flat):
    vs, coarse, _ = flat
    st = _v2_settings(f"transcription.intervals={2 * LEG_INTERVALS}",
                      f"poles.intervals={2 * POLE_INTERVALS}")
    _, fine = _solved(st, guess=vs.solution)
    # LGR(3): the quadrature of the powers against the energy change errs as h^5
    assert abs(fine["energy_balance_residual_J"]) < abs(coarse["energy_balance_residual_J"]) / 8
    assert fine["steady_speed_mps"] == pytest.approx(coarse["steady_speed_mps"], rel=1e-2)


# --------------------------------------------------------------------------------------------
# the budget

def test_more_budget_never_gives_less_speed_on_one_nlp(flat):
    vs, n, _ = flat
    speeds = {250.0: n["steady_speed_mps"]}
    guess = vs.solution
    for power in (300.0, 350.0):
        c = {"power_w": power}
        sol = vs.nlp.solve(guess=guess, solver_options=vs.vo.settings.ipopt, constants=c)
        assert sol.success, sol.status
        out = v2.V2Solve(vs.vo, vs.nlp, sol, dict(sol.parameters))
        m = v2.evaluate(out, c)[0]
        assert m["pole_work_J"] <= 0.5 * power * 0.8 + 1e-5
        speeds[power] = m["steady_speed_mps"]
        guess = sol
    v = [speeds[p] for p in sorted(speeds)]
    assert all(b > a for a, b in zip(v, v[1:])), speeds


def test_poles_never_make_the_best_cycle_slower_at_the_same_budget(flat, no_poles_flat):
    _, n, _ = flat
    _, no_poles_flat = no_poles_flat
    assert n["work_budget_J"] == pytest.approx(no_poles_flat["work_budget_J"])
    assert n["steady_speed_mps"] >= no_poles_flat["steady_speed_mps"] - 1e-6


@pytest.mark.slow
def test_poles_never_make_the_best_cycle_slower_uphill():
    st = _v2_settings(name="skate-cycle-v2-uphill")
    _, n = _solved(st)
    base = C.evaluate(C.solve_cycle(replace(st, poles=None, intervals=BASE_INTERVALS)))[0]
    assert n["track_slope_deg"] == pytest.approx(3.0)
    assert n["steady_speed_mps"] >= base["steady_speed_mps"] - 1e-6


# --------------------------------------------------------------------------------------------
# bad input

@pytest.mark.parametrize("field, value", [
    ("length", "0"), ("length", "-1.5"), ("reach", "-0.1"), ("plant_angle_deg", "0"),
    ("plant_angle_deg", "90"), ("plant_angle_deg", "-5"), ("max_force_body_weights", "-0.2"),
    ("min_duration", "0.8"),      # no time left for the leg phase of a 0.8 s stroke
])
def test_bad_pole_settings_in_a_file_are_one_line_naming_file_and_field_exit_2(
        tmp_path, capsys, field, value):
    path = tmp_path / "bad-poles.yaml"
    path.write_text(f"name: bad-poles\nextends: skate-cycle-v2\npoles:\n  {field}: {value}\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and f"poles.{field}" in err


def test_poles_on_a_single_stroke_problem_are_refused(tmp_path, capsys):
    path = tmp_path / "push-poles.yaml"
    path.write_text("name: push-poles\nextends: skate-push-max-distance\npoles:\n  reach: 0.5\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "poles" in err and str(path) in err


def test_poles_null_is_the_cycle_without_poles():
    st = _settings("skate-cycle-v2", "poles=null")
    assert st.poles is None
    base = _settings("skate-cycle-max-speed")
    assert replace(st, transcription=None) == replace(base, transcription=None)
    assert st.transcription.describe() == base.transcription.describe()


# --------------------------------------------------------------------------------------------
# the task's result folder and its figures

def _check_figures(summary, tr, tables):
    from ski_ocp.skier.animation import pole_line
    from ski_ocp.skier.cycle_plots import cycle_figures

    figures = dict(cycle_figures(summary, tr, tables))
    assert "cycle_poles.png" in figures
    ax = figures["cycle_push.png"]().axes[0]
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert any(lbl.startswith("F_p") for lbl in labels)
    levels = [float(ln.get_ydata()[0]) for ln in ax.get_lines()
              if ln.get_linestyle() == "--" and np.ptp(ln.get_ydata()) == 0]
    assert summary["poles"]["max_force_body_weights"] in levels
    fig = figures["cycle_poles.png"]()
    p = summary["poles"]
    reach = [float(ln.get_ydata()[0]) for ln in fig.axes[0].get_lines()
             if ln.get_linestyle() == "--"]
    assert reach == pytest.approx([p["plant_length_m"], p["plant_length_m"] + p["reach_m"]])
    lines = [ln for ln in fig.axes[1].get_lines() if ln.get_color() == "tab:orange"
             and ln.get_linestyle() == "-"]
    assert lines and all(ln.get_xdata()[0] == pytest.approx(p["tip"][0]) for ln in lines)
    # the animation draws the line while the poles are planted, from the fixed tip
    times = np.linspace(0.0, 0.8, 9)
    tip, shoulder, planted = pole_line(summary, tr, times)
    assert np.allclose(tip, p["tip"]) and planted[0] and not planted[-1]
    assert np.allclose(shoulder[0], [tr[f"shoulder_{a}"][0] for a in "xyz"])


def test_v2_figures_draw_the_pole_force_beside_the_leg_force_and_the_pole_line(flat):
    _, n, cols = flat
    summary = {**n, "problem": "skate-cycle-v2", "resolved_problem": {}}
    _check_figures(summary, cols, {})


@pytest.mark.slow
def test_v2_result_folder_has_both_phases_and_figures_draw_the_pole_force_and_line(
        result_folder):
    import json

    from ski_ocp.results.tables import read_csv

    d = result_folder("skate-cycle-v2")
    summary = json.loads((d / "solution.json").read_text())
    tr = read_csv(d / "trajectory.csv")
    phases = summary["phases"]
    assert [p["name"] for p in phases] == [v2.POLING, v2.LEG]
    assert phases[0]["duration"] == pytest.approx(summary["poles"]["poling_time_s"])
    assert phases[0]["free_duration"] and phases[1]["end"] == pytest.approx(0.8)
    assert np.all(np.diff(np.asarray(tr["t"])) > 0)
    # the running works end at the stroke's works
    wb = read_csv(d / "work_budget.csv")
    assert wb["work_pole"][-1] == pytest.approx(summary["pole_work_J"], rel=1e-9)
    assert wb["work_push"][-1] == pytest.approx(summary["push_work_J"], rel=1e-9)
    _check_figures(summary, tr, {"two_strokes.csv": read_csv(d / "two_strokes.csv")})


def test_v2_report_section_reads_its_numbers_from_the_result_folders(tmp_path):
    import json
    import shutil
    from pathlib import Path

    from ski_ocp.skier.v2_report import v2_section

    results = Path(__file__).resolve().parents[2] / "results"
    assert "not run" in "\n".join(v2_section(tmp_path))
    name = "skate-cycle-v2"
    shutil.copytree(results / name, tmp_path / name)
    s = json.loads((tmp_path / name / "solution.json").read_text())
    text = "\n".join(v2_section(tmp_path))
    assert f"| {s['steady_speed_mps']:.3f} |" in text
    assert f"{100 * s['poles']['pole_share']:.1f} %" in text
    assert "6.3 m/s" in text and ", ".join(s["active_bounds"]) in text


def test_every_solve_of_the_v2_cycle_takes_the_problems_solver_jit(stop_at_solve):
    """solver.jit reaches the solve of the cycle without poles the V2 cycle starts from and
    the V2 cycle's own solve (the skier's reading of auto is the push's, tested there)."""
    from ski_ocp.ocp.nlp import CollocationNLP
    from ski_ocp.ocp.phases import MultiPhaseNLP

    st = _v2_settings("solver.jit=true")
    assert st.jit is True
    vo = v2.build_v2_ocp(st)
    nlp = v2.make_nlp(vo)
    seen, StopAtSolve = stop_at_solve(MultiPhaseNLP, CollocationNLP)
    with pytest.raises(StopAtSolve):
        v2.solve_v2(st, vo=vo, nlp=nlp)              # the cycle without poles comes first
    with pytest.raises(StopAtSolve):
        v2.solve_v2(st, vo=vo, nlp=nlp, guess={})    # a guess given: straight to the V2 solve
    assert seen == [True, True]
