"""The whole jump on a certified hill: the hill's table and in-run speed, the landing phase
after the flight (the plastic impact as the phases' map linkage), the hill-safety study
(docs/MODELLING.md, "Landing"; docs/HILLS.md)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import yaml

from ski_ocp import problems
from ski_ocp.app.cli import main
from ski_ocp.jumper.hill_safety import EFH_LIMIT, study, study_problem
from ski_ocp.jumper.hills import load_hill
from ski_ocp.jumper.landing import SnowContact, impact_map, landing_phase, touchdown_state
from ski_ocp.jumper.model import DEFAULT_KNEE_LINKS, Jumper, posture_angles
from ski_ocp.jumper.schema import landing_phase_on
from ski_ocp.jumper.statements import state_names
from ski_ocp.jumper.strength import Strength
from ski_ocp.problems.hills import HILLS_DIR


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


JUMP = "model: jumper\ntask: jump\njumper: {knee: true}\n"


# -- the hill's table and in-run speed ------------------------------------------------------------
def test_the_whole_jump_takes_the_hills_table_and_speed(tmp_path):
    problem = problems.load("jump-innsbruck")[0]
    assert (problem.table.angle_deg, problem.table.length) == (10.75, 6.5)
    assert problem.inrun.speed == 25.8
    # the crouch turned with the table: skis flat on it, the same posture relative to them
    k89 = problems.load("jump-hubbard1989")[0]
    assert problem.inrun.crouch_deg[0] == pytest.approx(-10.75)
    relative = np.diff(problem.inrun.crouch_deg)
    assert relative == pytest.approx(np.diff(k89.inrun.crouch_deg), abs=1e-12)
    q = np.r_[0.0, 0.0, np.radians(problem.inrun.crouch_deg)]
    q0 = np.r_[0.0, 0.0, np.radians(k89.inrun.crouch_deg)]
    links = dict(DEFAULT_KNEE_LINKS)
    assert [float(a) for a in posture_angles(q, links)] == pytest.approx(
        [float(a) for a in posture_angles(q0, links)], abs=1e-12)


def test_the_problems_own_table_and_speed_win_and_show_says_which(tmp_path, capsys):
    file = _write(tmp_path / "p.yaml", "name: p\n" + JUMP + "hill: innsbruck-hs130\n"
                  "inrun: {speed: 24.0}\ntable: {length: 6.0}\n")
    problem = problems.load(file)[0]
    assert problem.inrun.speed == 24.0 and problem.table.length == 6.0
    assert problem.table.angle_deg == 10.75
    assert main(["show", str(file)]) == 0
    shown = yaml.safe_load(capsys.readouterr().out)
    origin = shown["hill"]["derived"]["takeoff"]
    assert origin["from_the_hill"] == {"table.angle_deg": 10.75}
    assert origin["given_by_the_problem"] == {"inrun.speed": 24.0, "table.length": 6.0}
    assert shown["landing"]["phase"] is True


def test_k89_jumps_keep_their_table_speed_and_no_landing():
    for name in ("jump-hubbard1989", "jump-hubbard1989-headwind", "jump-hubbard1989-held"):
        problem = problems.load(name)[0]
        assert (problem.table.angle_deg, problem.table.length) == (10.0, 6.0)
        assert problem.inrun.speed == 23.5
        assert not landing_phase_on(problem)
    assert landing_phase_on(problems.load("jump-innsbruck")[0])
    assert not landing_phase_on(problems.load("jump-innsbruck", ["landing.phase=false"])[0])


def test_a_hill_without_v0_leaves_the_speed_to_the_problem(tmp_path):
    problem = problems.load(_write(tmp_path / "p.yaml", "name: p\n" + JUMP
                                   + "hill: planica-hs138\n"))[0]
    assert problem.inrun.speed == 23.5
    assert (problem.table.angle_deg, problem.table.length) == (11.0, 6.7)


def test_the_landing_fields_are_refused_where_nothing_lands(tmp_path, capsys):
    file = _write(tmp_path / "p.yaml", "name: p\nextends: hubbard1989-optimal\n"
                  "landing: {max_force_bw: 4}\n")
    assert main(["validate", str(file)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "landing.max_force_bw" in err and "p.yaml:3" in err


# -- the impact as the phases' map linkage --------------------------------------------------------
def test_the_impact_map_linkage_is_the_plastic_impact():
    hill = load_hill("innsbruck-hs130")
    jumper = Jumper(DEFAULT_KNEE_LINKS)
    contact = SnowContact(jumper, hill, mu=0.03, air=True)
    phase = landing_phase(contact)
    assert phase.impact is None and phase.q0 is None
    names = state_names(jumper)
    previous = [(n, 1) for n in (*names[0], *names[1])] + [("a_ext", 4), ("W_joint", 1)]
    phi = impact_map(phase, names[:2], previous)
    xa = {n: ca.SX.sym(n) for n in (*names[0], *names[1])}
    xa["a_ext"], xa["W_joint"] = ca.SX.sym("a", 4), ca.SX.sym("w")
    out = phi(xa, {})
    # the work states restart at zero (the landing's own initial conditions), and the box
    # landing has no activations to carry on
    assert set(out) == {*names[0], *names[1]}
    f = ca.Function("phi", [ca.vertcat(*[xa[n] for n in (*names[0], *names[1])])],
                    [ca.vertcat(*[out[n] for n in (*names[0], *names[1])])])
    rng = np.random.default_rng(3)
    x_a = 105.0
    th1 = math.atan(float(hill.slope(x_a)))
    q = touchdown_state(contact, x_a, th1 + np.radians([60, 100, 70, -80]))
    n, t = contact.frame(q)
    qd = np.concatenate([25.0 * t - 2.0 * n, rng.uniform(-2, 2, 5)])
    value = np.array(f(np.r_[q, qd]).full()).ravel()
    assert value[:7] == pytest.approx(q, abs=0)
    assert value[7:] == pytest.approx(contact.impact(q, qd).qd_plus, rel=1e-10, abs=1e-10)


# -- the hill-safety study -------------------------------------------------------------------------
def _point(key, speed, wind, distance, efh, peak):
    return {"key": key, "data": problems.load("jump-innsbruck", [f"inrun.speed={speed}",
                                                                  f"wind.x={wind}"])[0]
            .model_dump(mode="json"),
            "record": {"success": True, "distance_m": distance,
                       "landing": {"efh_touchdown_m": efh, "peak_normal_force_bw": peak,
                                   "peak_normal_force_time_s": 0.1,
                                   "deepest_knee_flexion_deg": 90.0,
                                   "impact_energy_loss_J": 300.0}}}


def test_the_hill_safety_study_names_the_jumps_beyond_hs_and_above_the_efh_limit(tmp_path):
    hs = load_hill("innsbruck-hs130").hill_size
    points = [_point("a", 25.3, 0.0, hs - 5.0, 0.8, 3.0),
              _point("b", 25.8, 2.0, hs + 0.5, 1.2, 3.5),
              _point("c", 26.3, -2.0, hs - 1.0, EFH_LIMIT + 0.1, 4.0)]
    res = study(None, [], points, tmp_path)
    assert res["beyond_hs"] == ["b"] and res["above_efh_limit"] == ["c"]
    assert res["hs_m"] == pytest.approx(hs)
    assert (tmp_path / "hill_safety.csv").read_text().splitlines()[0].startswith("key,")
    assert (tmp_path / "hill_safety.png").stat().st_size > 10_000
    # a sweep of flights (no landing) has no hill-safety study
    del points[0]["record"]["landing"], points[1]["record"]["landing"]
    del points[2]["record"]["landing"]
    assert study(None, [], points, tmp_path / "none") is None


def test_the_study_sweeps_the_hills_v0_by_half_metres_per_second_and_three_winds():
    data = study_problem("innsbruck-hs130", 25.8)
    vary = data["sweep"]["vary"]
    assert vary["inrun.speed"] == pytest.approx([24.3, 24.8, 25.3, 25.8, 26.3, 26.8, 27.3])
    assert vary["wind.x"] == [-2.0, 0.0, 2.0]
    shipped = yaml.safe_load(open(problems.locate("sweep-hill-safety"), encoding="utf-8"))
    assert shipped["sweep"]["vary"]["inrun.speed"] == pytest.approx(vary["inrun.speed"])
    assert shipped["sweep"]["vary"]["wind.x"] == vary["wind.x"]


@pytest.mark.parametrize("field, value, expected", [
    ("beta_k_deg", "38.0", "beta_k_deg: 38 must lie within"),
    ("r_l", "0", "r_l: 0 must be positive"),
    ("h_over_n", "1.2", "h_over_n:"),
    ("r2", None, "r2: missing"),
])
def test_the_study_refuses_a_bad_hill_file_in_one_line_naming_file_and_field(
        tmp_path, capsys, field, value, expected):
    text = (HILLS_DIR / "innsbruck-hs130.yaml").read_text(encoding="utf-8")
    lines = [ln for ln in text.splitlines()
             if not ln.startswith(f"{field}:") and not (field == "h_over_n"
                                                       and ln.startswith(("h:", "n:")))]
    if value is not None:
        lines.append(f"{field}: {value}")
    hill = _write(tmp_path / "my-hill.yaml", "\n".join(lines) + "\n")
    assert main(["study", "hill-safety", str(hill), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(hill) in err and expected in err
    assert not (tmp_path / "out").exists()


# -- the whole jump with the landing (slow: one solve shared) --------------------------------------
@pytest.fixture(scope="module")
def landed_jump():
    from ski_ocp.jumper import build
    from ski_ocp.jumper.jump import solve_jump

    return solve_jump(build.build_setup(problems.load("jump-innsbruck")[0]))


@pytest.mark.slow
def test_the_whole_jump_lands_and_its_landing_energy_balance_closes(landed_jump):
    wj, sol, n = landed_jump.whole_jump, landed_jump.solution, landed_jump.numbers
    assert sol.success, sol.status
    assert sol.phase_names == ["table", "flight", "landing"]
    land = n["landing"]
    terms = (abs(land["joint_work_landing_J"]) + abs(land["friction_work_landing_J"])
             + abs(land["air_work_landing_J"]) + land["impact_energy_loss_J"])
    assert land["friction_work_landing_J"] < 0 and land["air_work_landing_J"] < 0
    assert land["impact_energy_loss_J"] > 0
    # joint work + friction + air - impact loss = the change of T + V, to the collocation's
    # error of T + V on 15 intervals
    assert abs(land["energy_balance_residual_landing_J"]) <= 1e-3 * terms
    assert 0.15 - 1e-6 <= land["landing_time_s"] <= 1.0 + 1e-6
    assert land["efh_touchdown_m"] == pytest.approx(
        land["touchdown_normal_speed_mps"] ** 2 / (2 * 9.81), rel=1e-12)
    assert wj.landing is not None


@pytest.mark.slow
def test_the_landing_starts_from_the_plastic_impact_of_the_flights_end(landed_jump):
    wj, sol = landed_jump.whole_jump, landed_jump.solution
    jumper = wj.jumper
    q_names, qd_names, _ = state_names(jumper)
    f, g = sol.phase("flight"), sol.phase("landing")
    q = np.array([f.states[k][-1] for k in q_names])
    qd = np.array([f.states[k][-1] for k in qd_names])
    contact = wj.landing.contact
    imp = contact.impact(q, qd)
    assert np.array([g.states[k][0] for k in q_names]) == pytest.approx(q, abs=1e-9)
    assert np.array([g.states[k][0] for k in qd_names]) == pytest.approx(imp.qd_plus, abs=1e-6)
    # the skis stop moving into the snow and turn with it
    nvec, _ = contact.frame(q)
    qd0 = np.array([g.states[k][0] for k in qd_names])
    v_ankle = qd0[:2] + jumper.links["l1"] * qd0[2] * np.array([-np.sin(q[2]), np.cos(q[2])])
    assert nvec @ v_ankle == pytest.approx(0.0, abs=1e-6)


@pytest.mark.slow
def test_the_snow_carries_the_jumper_under_the_ski_until_it_stops_sinking(landed_jump,
                                                                           tmp_path):
    from ski_ocp.jumper.jump_landing import landing_columns
    from ski_ocp.jumper.landing_plots import landing_figures

    wj, sol, n = landed_jump.whole_jump, landed_jump.solution, landed_jump.numbers
    cols = landing_columns(wj, sol)
    weight = wj.jumper.total_mass * wj.jumper.links["g"]
    assert np.all(cols["N"][1:] >= -1e-3 * weight)
    c = cols["c"][np.isfinite(cols["c"])]
    assert np.all((c >= -1e-3) & (c <= wj.jumper.ski_length + 1e-3))
    kappa = np.degrees(cols["kappa"])
    assert kappa.max() <= 130 + 1e-3 and kappa[-1] <= 120 + 1e-3
    assert n["landing"]["deepest_knee_flexion_deg"] == pytest.approx(kappa.max(), abs=1.0)
    assert n["landing"]["peak_normal_force_bw"] * weight >= cols["N"][1:].max() * 0.95
    figures = landing_figures({"problem": "jump-innsbruck", "landing": n["landing"]}, {},
                              {"landing.csv": cols, "hill.csv": {"x": np.linspace(0, 200, 801),
                               "y": [float(wj.hill.height(x)) for x in
                                     np.linspace(0, 200, 801)]}})
    assert [name for name, _ in figures] == ["landing_sticks.png", "landing_forces.png"]
    for _, draw in figures:
        assert draw().axes


@pytest.mark.slow
def test_the_hill_safety_sweep_writes_its_table_and_names_its_conditions(tmp_path, capsys):
    out = tmp_path / "sweep"
    code = main(["sweep", "sweep-hill-safety", "--vary", "inrun.speed=25.3,25.8",
                 "--vary", "wind.x=0", "--out", str(out)])
    assert code == 0
    import json
    res = json.loads((out / "hill_safety.json").read_text())
    assert len(res["points"]) == 2 and all(p["success"] for p in res["points"])
    for p in res["points"]:
        assert p["beyond_hs"] == (p["distance_m"] > res["hs_m"])
        assert p["above_efh_limit"] == (p["efh_m"] > EFH_LIMIT)
    assert (out / "hill_safety.png").exists() and (out / "hill_safety.csv").exists()
    assert "hill safety on innsbruck-hs130" in capsys.readouterr().out


def test_the_report_section_reads_the_landing_from_the_result_folders(tmp_path):
    import json

    from ski_ocp.jumper.landing_report import landing_section, pivot_gone

    hill = problems.load("jump-innsbruck")[0].model_dump(mode="json")
    landing = {"efh_touchdown_m": 0.9, "peak_normal_force_bw": 3.2,
               "peak_normal_force_time_s": 0.08, "deepest_knee_flexion_deg": 95.0,
               "impact_energy_loss_J": 400.0, "energy_balance_residual_landing_J": 0.01,
               "point_mass": {"distance_m": 64.0, "efh_m": 1.5}}
    for name, distance, angle, extra in (
            ("jump-innsbruck", 117.0, 4.0, {"landing": landing}),
            ("jump-innsbruck-touchdown", 120.3, 21.0, {})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "solution.json").write_text(json.dumps({
            "success": True, "distance_m": distance, "hill_size_m": 128.86,
            "resolved_problem": hill,
            "touchdown_approach": {"ski_to_slope_max_deg": angle, "tail_on_clearance_s": 0.0},
            **extra}))
        # the posture at touchdown is the trajectory's last row (the flight's end)
        kappa = 0.05 if name == "jump-innsbruck" else 1.0
        (tmp_path / name / "trajectory.csv").write_text(
            "t,theta,sigma,kappa,vx_cm,vy_cm\n0,0.1,0.2,0.3,25,-1\n"
            f"4.5,{math.pi / 2},0.2,{kappa},24,-10\n")
    sweep = tmp_path / "sweeps" / "sweep-hill-safety"
    sweep.mkdir(parents=True)
    (sweep / "hill_safety.json").write_text(json.dumps({
        "hill": "innsbruck-hs130", "beyond_hs": ["b"], "above_efh_limit": [],
        "points": [{"key": "a", "inrun_speed_mps": 25.3, "wind_x_mps": 0.0,
                    "distance_m": 110.0, "efh_m": 1.1, "peak_normal_force_bw": 2.5},
                   {"key": "b", "inrun_speed_mps": 25.8, "wind_x_mps": 2.0,
                    "distance_m": 131.0, "efh_m": 1.4, "peak_normal_force_bw": 3.0},
                   {"key": "c", "inrun_speed_mps": 25.8, "wind_x_mps": 0.0,
                    "success": False}]}))
    text = "\n".join(landing_section(tmp_path))
    assert "| [jump-innsbruck](jump-innsbruck/) | 25.8 | 117.00 | 119.2 / 128.9 | 0.90 |" in text
    # EFH and peak N along the landing hill: one row per in-run speed, one column per wind
    assert "| v_in [m/s] | wind +0 m/s | wind +2 m/s |" in text
    assert "| 25.3 | 110.0 / 1.10 / 2.5 | not solved |" in text
    assert "| 25.8 | not solved | 131.0 / 1.40 / 3.0 |" in text
    assert "Beyond HS: b; above EFH 1.5 m: none." in text
    assert "jump-innsbruck lands 117.0 m, -2.2 m from K and -11.9 m from HS" in text
    assert ("knee κ): 90°, 11°, 3° against 90°, 11°, 57°: with the landing the jumper touches "
            "down with the knees straighter.") in text
    assert "(-3.30 m)" in text and "pivot of a flight that ends at the touchdown is gone" in text
    assert pivot_gone({"ski_to_slope_max_deg": 21.0, "tail_on_clearance_s": 0.0}) is False
    assert landing_section(tmp_path / "nothing") == []


def test_the_impact_carries_the_flights_activations_on_and_leaves_the_ankles_free():
    from ski_ocp.jumper.activation import activation_names
    from ski_ocp.jumper.statements import build_optimal
    from ski_ocp.jumper.strength import joints_of

    problem = problems.load("jump-innsbruck", ["strength.model=generators"])[0]
    jumper = Jumper(DEFAULT_KNEE_LINKS)
    hill = load_hill("innsbruck-hs130")
    flight = build_optimal(problem, jumper, hill, None, 3.0, table=problem.table)
    phase = landing_phase(SnowContact(jumper, hill, mu=0.03, air=True),
                          strength=Strength.default())
    landing_states = {v.name for v in phase.ocp.states}
    flight_states = [(v.name, v.size) for v in flight.ocp.states]
    # the landing's generators are named as the flight's, one state per generator
    assert set(activation_names(joints_of(5))) <= landing_states
    assert {n for n, _ in flight_states if n.startswith("a_")} == set(
        activation_names(("knee", "hip", "shoulder")))
    names = state_names(jumper)
    phi = impact_map(phase, names[:2], flight_states)
    xa = {n: ca.SX.sym(n, size) for n, size in flight_states}
    out = phi(xa, {})
    # activations cannot jump: the impact is on the velocities only
    for name in activation_names(("knee", "hip", "shoulder")):
        assert name in out and ca.is_equal(out[name], xa[name])
    # in the air the ankle is the binding's box control: its generators start free
    assert not {"a_ankle_ext", "a_ankle_flex"} & set(out)
    assert not {n for n in out if n.startswith("W_")}


@pytest.fixture(scope="module")
def bounded_impact_jump():
    from ski_ocp.jumper import build
    from ski_ocp.jumper.jump import solve_jump

    problem = problems.load("jump-innsbruck", ["landing.max_impact_impulse_Ns=150"])[0]
    return solve_jump(build.build_setup(problem))


@pytest.mark.slow
def test_a_bounded_impact_impulse_makes_the_legs_absorb_the_landing(landed_jump,
                                                                   bounded_impact_jump):
    free, bounded = landed_jump.numbers["landing"], bounded_impact_jump.numbers["landing"]
    assert bounded_impact_jump.solution.success, bounded_impact_jump.solution.status
    # the linkage row holds the impact's normal impulse on the skis within its bound
    assert bounded["impact_normal_impulse_Ns"] <= 150.0 * (1 + 1e-6)
    assert free["impact_normal_impulse_Ns"] > 150.0
    # what the impact no longer takes the legs do: they bend deeper and do negative work
    assert bounded["impact_energy_loss_J"] < free["impact_energy_loss_J"]
    assert bounded["deepest_knee_flexion_deg"] > free["deepest_knee_flexion_deg"] + 30.0
    assert bounded["joint_work_landing_J"] < free["joint_work_landing_J"]


def test_skijumpdesigns_point_mass_at_a_landing_point_is_launched_fast_enough_to_land_there():
    from ski_ocp.jumper.jump_landing import point_mass_landing, point_mass_landing_at

    hill = load_hill("innsbruck-hs130")
    velocity = (25.8, -1.1)
    free = point_mass_landing(hill, velocity)
    # landing where the take-off velocity's point mass lands: that velocity's own speed
    same = point_mass_landing_at(hill, velocity, free["x_m"])
    assert same["speed_mps"] == pytest.approx(math.hypot(*velocity), rel=1e-6)
    assert same["efh_m"] == pytest.approx(free["efh_m"], rel=1e-5)
    # further down the hill: faster, at the same angle, and it lands there
    far = point_mass_landing_at(hill, velocity, 100.0)
    assert far["x_m"] == pytest.approx(100.0, abs=1e-6)
    assert far["speed_mps"] > same["speed_mps"]
    assert far["efh_m"] == pytest.approx(far["normal_speed_mps"] ** 2 / (2 * 9.81), rel=1e-12)
