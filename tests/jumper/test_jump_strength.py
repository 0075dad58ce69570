"""Torque generators in the whole jump and the five-link flights (docs/MODELLING.md, "Torque
generators"): which problems default to them, the envelope and the activations' rates at every
node, the skis leaving the table unloaded from a held crouch, the take-off block's activations
carried into a flight, the box limit, and bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ski_ocp.app.cli import main
from ski_ocp.app.figures import save_result
from ski_ocp.app.run import check, run
from ski_ocp.jumper import build
from ski_ocp.jumper.activation import strength_of
from ski_ocp.jumper.schema import CALIBRATED_SCALE, ENERGY_GUARD_J, FLIGHT_RATE_WEIGHT
from ski_ocp.jumper.squat import ACTIVATION_RATE
from ski_ocp.jumper.statements import aero_loads
from ski_ocp.jumper.strength import JOINTS, extensor_signs
from ski_ocp.jumper.table import contact_accelerations, table_of
from ski_ocp.problems.loading import load

RESULTS = Path(__file__).resolve().parents[2] / "results"
#: The table phase alone with generators on a coarse mesh (one solve, about 15 s).
TABLE = ["task=table", "objective.kind=max-normal-velocity", "table.intervals=8"]


def _write(path, text):
    path.write_text(text)
    return path


def test_five_link_problems_default_to_generators_and_four_link_ones_keep_the_box():
    jump = load("jump-hubbard1989")[0]
    assert jump.strength_model() == "generators"
    assert jump.strength_scale() == CALIBRATED_SCALE
    assert strength_of(jump).scale == CALIBRATED_SCALE
    assert load("jump-hubbard1989-box")[0].strength_model() == "box"
    assert load("hubbard1989-optimal", ["jumper.knee=true"])[0].strength_model() == \
        "generators"
    for name in ("hubbard1989-optimal", "hubbard1989-rigid", "calibrate-hubbard1989",
                 "track-synthetic", "nykanen1988-optimal"):
        assert load(name)[0].strength_model() == "box", name
    # the lab jump's file names the calibrated scale itself
    assert load("squat-jump")[0].strength_scale() == CALIBRATED_SCALE


def _node_values(sol, strength, phase_generators):
    """At every node of a phase (t0 and the collocation points): the chain torques the
    generators make, T_max of each generator and the activations."""
    names = [f"a_{j}_{d}" for j in phase_generators for d in ("ext", "flex")]
    nt = sol.t.size
    q = np.vstack([np.ravel(sol.states[n]) for n in ("x", "y", "th1", "th2", "th3", "th4",
                                                        "th5")])
    qd = np.vstack([np.ravel(sol.states[n]) for n in ("xd", "yd", "th1d", "th2d", "th3d",
                                                         "th4d", "th5d")])
    a = {n: np.ravel(sol.states[n]) for n in names}
    zero = np.zeros(nt)
    a_e = np.vstack([a.get(f"a_{j}_ext", zero) for j in JOINTS])
    a_f = np.vstack([a.get(f"a_{j}_flex", zero) for j in JOINTS])
    return strength.evaluate(q[2:], qd[2:], a_e, a_f, 5), a_e, a_f, a


def _check_envelope(sol, strength, phase_generators):
    out, a_e, a_f, a = _node_values(sol, strength, phase_generators)
    signs = np.asarray(extensor_signs(5))[:, None]
    T = out["torques"] * signs                     # positive: the extensor's direction
    for k, j in enumerate(JOINTS):
        if j not in phase_generators:
            continue
        made = a_e[k] * out["Tmax_ext"][k] - a_f[k] * out["Tmax_flex"][k]
        np.testing.assert_allclose(T[k], made, atol=1e-9, rtol=0)
        assert np.all(T[k] <= out["Tmax_ext"][k] + 1e-6), j
        assert np.all(-T[k] <= out["Tmax_flex"][k] + 1e-6), j
    for name, values in a.items():
        assert values.min() >= -1e-9 and values.max() <= 1 + 1e-9, name
        rate = np.ravel(sol.controls[f"d{name}"])
        assert np.abs(rate).max() <= ACTIVATION_RATE + 1e-6, name


@pytest.fixture(scope="module")
def table_alone():
    return run(load("jump-hubbard1989", TABLE)[0])


@pytest.mark.slow
def test_table_phase_with_generators_keeps_every_node_inside_the_envelope(table_alone):
    res = table_alone
    assert res.success, res.summary["status"]
    problem = load("jump-hubbard1989", TABLE)[0]
    _check_envelope(res.solution, strength_of(problem), JOINTS)


@pytest.mark.slow
def test_generators_leave_the_table_unloaded_from_a_held_crouch(table_alone):
    """Torques made by activations cannot jump: N = 0 at the edge, and at t = 0 the crouch
    is held (zero joint accelerations), both from the table's equations at the states."""
    res = table_alone
    problem = load("jump-hubbard1989", TABLE)[0]
    jumper = build.jumper(problem)
    strength = strength_of(problem)
    q, qd = ca.SX.sym("q", 7), ca.SX.sym("qd", 7)
    a_e, a_f = ca.SX.sym("a_e", 4), ca.SX.sym("a_f", 4)
    T = strength.function(5)(q[2:], qd[2:], a_e, a_f)[0]
    F, MB = aero_loads(jumper, q, qd)
    qdd, lam = contact_accelerations(table_of(problem), jumper, q, qd, T, F, MB)
    f = ca.Function("f", [q, qd, a_e, a_f], [qdd, lam])
    sol = res.solution

    def at(k):
        x = [np.array([np.ravel(sol.states[n])[k] for n in names]) for names in (
            ("x", "y", "th1", "th2", "th3", "th4", "th5"),
            ("xd", "yd", "th1d", "th2d", "th3d", "th4d", "th5d"),
            [f"a_{j}_ext" for j in JOINTS], [f"a_{j}_flex" for j in JOINTS])]
        return [np.ravel(v.full()) for v in f(*x)]
    weight = jumper.total_mass * 9.81 * np.cos(np.radians(10.0))
    qdd0, lam0 = at(0)
    assert np.abs(qdd0[2:]).max() < 1e-6            # the crouch held at t0 [rad/s^2]
    assert -lam0[0] > 0.5 * weight                   # on the snow there
    _, lam_f = at(-1)
    assert abs(lam_f[0]) < 1e-6 * weight             # unloaded at the edge
    assert abs(res.columns["N"][-1]) < 1e-5 * weight
    block = res.summary["takeoff_state"]["activations"]
    assert sorted(block) == sorted(f"{j}_{d}" for j in JOINTS for d in ("ext", "flex"))
    assert all(0.0 <= v <= 1.0 for v in block.values())


@pytest.mark.slow
def test_generator_columns_and_numbers_of_a_table_phase(table_alone):
    tr, summary = table_alone.columns, table_alone.summary
    for j in JOINTS:
        for d in ("ext", "flex"):
            assert np.all(np.isfinite(tr[f"a_{j}_{d}"])) and np.all(tr[f"Tmax_{j}_{d}"] > 0)
    for name in ("delta", "kappa", "eta", "phi"):
        assert f"{name}_rate" in tr
    # delta = 90 deg - (th2 - th1)
    np.testing.assert_allclose(tr["delta"], np.pi / 2 - (tr["th2"] - tr["th1"]), atol=1e-12)
    st = summary["strength"]["table"]
    assert set(st["largest_share"]) == {f"{j}_{d}" for j in JOINTS for d in ("ext", "flex")}
    assert all(0.0 <= s <= 1.0 + 1e-6 for s in st["largest_share"].values())
    assert summary["strength"]["limits_takeoff"]["generator"] in st["largest_share"]
    # the summed peak power is at most the sum of the joints' peaks
    peaks = sum(p["peak_W"] for p in st["joint_power"].values())
    assert st["summed_peak_power_W"] <= peaks + 1e-6


@pytest.mark.slow
def test_table_result_with_generators_draws_the_envelopes_and_exports_a_flight(table_alone,
                                                                            tmp_path):
    where = save_result(table_alone, tmp_path / "table")
    assert (where / "generators.png").stat().st_size > 10_000
    summary = json.loads((where / "solution.json").read_text())
    state = summary["takeoff_state"]
    sets = ["jumper.knee=true", "takeoff.preset=null"]
    sets += [f"takeoff.{k}={json.dumps(v)}" for k, v in state.items()]
    flight = load("hubbard1989-optimal", sets)[0]
    check(flight)
    assert flight.strength_model() == "generators"
    assert flight.takeoff.activations == pytest.approx(state["activations"])


@pytest.mark.parametrize("strength, field", [
    ("generators: {knee_ext: {T0: -5}}", "strength.generators.knee_ext.T0"),
    ("generators: {hip_ext: {sigma_deg: 0}}", "strength.generators.hip_ext.sigma_deg"),
    ("generators: {elbow_ext: {T0: 10}}", "strength.generators.elbow_ext"),
    ("scale: 0", "strength.scale"),
    ("energy_guard_J: 0", "strength.energy_guard_J"),
    ("energy_guard_J: .nan", "strength.energy_guard_J"),
    ("energy_guard_J: often", "strength.energy_guard_J"),
    ("unloaded_edge: 3", "strength.unloaded_edge"),
    ("flight_rate_weight: -1e-3", "strength.flight_rate_weight"),
    ("flight_rate_weight: .inf", "strength.flight_rate_weight"),
    ("flight_rate_weight: smooth", "strength.flight_rate_weight"),
])
def test_bad_strength_of_a_whole_jump_is_one_line_and_exit_2(tmp_path, capsys, strength,
                                                             field):
    path = _write(tmp_path / "jump.yaml", "extends: jump-hubbard1989\nname: jump\n"
                  f"strength: {{{strength}}}\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "jump.yaml:" in err and field in err, err


def test_the_energy_guard_is_on_with_generators_and_off_with_the_box_unless_given():
    assert load("jump-hubbard1989")[0].energy_guard() == ENERGY_GUARD_J
    assert load("jump-hubbard1989-box")[0].energy_guard() is None
    assert load("jump-hubbard1989-box", ["strength.energy_guard_J=5"])[0].energy_guard() == 5
    assert load("jump-hubbard1989", ["strength.energy_guard_J=null"])[0].energy_guard() is None
    assert load("hubbard1989-optimal")[0].energy_guard() is None
    assert load("jump-hubbard1989")[0].unloaded_edge()
    assert not load("jump-hubbard1989", ["strength.unloaded_edge=false"])[0].unloaded_edge()
    assert not load("jump-hubbard1989-box")[0].unloaded_edge()


def test_the_flights_activation_rates_weigh_1e_3_unless_given():
    assert load("jump-hubbard1989")[0].flight_rate_weight() == FLIGHT_RATE_WEIGHT == 1e-3
    assert load("jump-hubbard1989", ["strength.flight_rate_weight=1e-5"])[0] \
        .flight_rate_weight() == 1e-5


def _reversals(a) -> int:
    """How many times a sampled activation reverses its direction (steps above 1e-4)."""
    d = np.diff(np.asarray(a, dtype=float))
    s = np.sign(d[np.abs(d) > 1e-4])
    return int(np.sum(s[1:] != s[:-1]))


def test_the_committed_whole_jumps_activations_do_not_alternate_with_the_mesh():
    """results/jump-hubbard1989: in the air no generator's activation reverses its direction
    at more than a quarter of the flight's mesh intervals (with the table's 1e-5 on the rates
    the knee's, hip's and shoulder's reversed 25-43 times over the 60 intervals,
    docs/MODELLING.md)."""
    with open(RESULTS / "jump-hubbard1989" / "trajectory.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    intervals = load("jump-hubbard1989")[0].transcription.intervals
    air = [r for r in rows if float(r["on_table"]) < 0.5]
    for j in ("knee", "hip", "shoulder"):
        for d in ("ext", "flex"):
            n = _reversals([float(r[f"a_{j}_{d}"]) for r in air])
            assert n <= intervals / 4, (j, d, n)


def test_generators_on_a_four_link_flight_are_refused(tmp_path, capsys):
    path = _write(tmp_path / "flight.yaml", "extends: hubbard1989-optimal\nname: flight\n"
                  "strength:\n  model: generators\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "flight.yaml:" in err and "strength.model" in err


# -- the whole jump with generators (slow) ------------------------------------------------------
@pytest.fixture(scope="module")
def whole_jump():
    res = run(load("jump-hubbard1989", ["guess.multistart=1"])[0])
    assert res.success, res.summary["status"]
    return res


@pytest.mark.slow
def test_whole_jump_with_generators_stays_inside_the_envelope_in_both_phases(whole_jump):
    problem = load("jump-hubbard1989")[0]
    strength = strength_of(problem)
    _check_envelope(whole_jump.solution.phase("table"), strength, JOINTS)
    # in the air the ankle is the binding's: a plain control within its box bound
    flight = whole_jump.solution.phase("flight")
    _check_envelope(flight, strength, ("knee", "hip", "shoulder"))
    Ta = np.ravel(flight.controls["Ta"])
    assert np.abs(Ta).max() <= 300.0 + 1e-6
    assert "a_ankle_ext" not in flight.states


@pytest.mark.slow
def test_the_generators_flight_keeps_its_energy_balance_within_the_guard(whole_jump):
    """The guard's accumulator starts at the energy of the edge and follows the joints' and
    the air's power; the flight's energy balance (the results' own quadrature) closes within
    the guard, and the accumulator is the flight's work at every node."""
    flight = whole_jump.solution.phase("flight")
    work = np.ravel(flight.states["flight_work"])
    summary = whole_jump.summary
    assert abs(summary["energy_balance_residual_J"]["flight"]) <= ENERGY_GUARD_J + 1e-6
    assert work[-1] - work[0] == pytest.approx(
        sum(summary["joint_work_flight_J"].values()) + summary["air_work_flight_J"], abs=1e-3)


@pytest.mark.slow
def test_the_whole_jumps_flight_activations_are_smooth(whole_jump):
    """With the flight's rates weighed 1e-3 no activation in the air reverses its direction
    at more than a quarter of the flight's mesh intervals (the chattering the table's 1e-5
    leaves)."""
    flight = whole_jump.solution.phase("flight")
    intervals = load("jump-hubbard1989")[0].transcription.intervals
    for name, a in flight.states.items():
        if name.startswith("a_"):
            assert _reversals(np.ravel(a)) <= intervals / 4, name


@pytest.mark.slow
def test_the_whole_jump_reports_what_10_percent_more_strength_is_worth_in_metres(whole_jump):
    """``strength.sensitivity_m_per_10pct``: every generator, the joints ranked (their two
    generators together); none is negative: a stronger generator only widens what the
    jumper can do (every torque reachable with less activation), so the optimum's objective
    cannot rise along its factor."""
    sens = whole_jump.summary["strength"]["sensitivity_m_per_10pct"]
    assert sens["quantity"] == "distance_m"
    assert len(sens["generators"]) == 8
    assert sorted(sens["joints_ranked"]) == sorted(JOINTS)
    ranked = [sens["joints"][j] for j in sens["joints_ranked"]]
    assert ranked == sorted(ranked, reverse=True)
    assert min(sens["generators"].values()) >= -1e-6


@pytest.mark.slow
def test_a_flight_from_the_exported_takeoff_starts_with_its_activations(whole_jump):
    """The exported block's activations start the flight-only problem's generators. (Whether
    that flight reaches the whole jump's distance, the principle of optimality, is
    test_principle_of_optimality's: measured, it lands a few millimetres to 0.2 m off, either
    way, as the starts find other local optima.)"""
    state = whole_jump.summary["takeoff_state"]
    sets = ["jumper.knee=true", "takeoff.preset=null"]
    sets += [f"takeoff.{k}={json.dumps(v)}" for k, v in state.items()]
    flight = run(load("hubbard1989-optimal", sets)[0])
    assert flight.success
    for name in ("knee_ext", "knee_flex", "hip_ext", "hip_flex", "shoulder_ext",
                 "shoulder_flex"):
        assert np.ravel(flight.solution.states[f"a_{name}"])[0] == pytest.approx(
            state["activations"][name], abs=1e-8)


#: Generators as strong and as fast as the box: T0 the box's bounds, sigma, omega_max and
#: omega_c huge, the activation rate 1e4 /s and its weight in the air the table's 1e-5 (the
#: limit's ramps are fast: the default 1e-3 would price them 100 times as high).
STRONG = ["guess.multistart=1", "strength.scale=1", "strength.activation_rate=1e4",
          "strength.flight_rate_weight=1e-5"] + [
    f"strength.generators.{j}_{d}.{k}={v}"
    for j, t0 in (("ankle", 300), ("knee", 600), ("hip", 400), ("shoulder", 150))
    for d in ("ext", "flex")
    for k, v in (("T0", t0), ("omega_max", "1e4"), ("omega_c_ratio", 100),
                 *((("sigma_deg", "1e4"),) if j != "shoulder" else ()))]


@pytest.fixture(scope="module")
def strong_and_box():
    box = run(load("jump-hubbard1989-box", ["guess.multistart=1"])[0])
    strong = run(load("jump-hubbard1989", STRONG)[0])
    assert box.success and strong.success
    return strong, box


@pytest.mark.slow
def test_generators_as_strong_as_the_box_never_fly_farther_than_the_box(strong_and_box):
    """A model that only adds constraints to the box cannot fly farther: without the flight's
    energy guard the strong generators' activations chattered with the mesh and flew 120.55 m
    on 4118 J of collocation error against the box's 87.75 m (docs/MODELLING.md)."""
    strong, box = strong_and_box
    assert strong.summary["distance_m"] <= box.summary["distance_m"] + 0.05
    assert abs(strong.summary["energy_balance_residual_J"]["flight"]) <= ENERGY_GUARD_J + 1e-6


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "measured with the flight's energy guard: generators as strong and as fast as the box fly "
    "83.19 m against the box's 87.75 m from the same first start, and 83.55 m when started "
    "from the box's optimum; the control parametrisation (continuous, piecewise linear "
    "torques) or the guard costs the 4.2 m, which is not yet measured (docs/MODELLING.md)"))
def test_generators_as_strong_as_the_box_and_as_fast_reproduce_the_box_whole_jump(
        strong_and_box):
    """The limit: generators whose T0 are the box bounds, with sigma, omega_max and omega_c
    huge and the activation rate unbounded, are the box."""
    strong, box = strong_and_box
    assert strong.summary["distance_m"] == pytest.approx(box.summary["distance_m"], abs=0.05)
