"""The whole jump (table, then flight): the principle of optimality at the edge, and what the
take-off's extension is worth against a held crouch (five-link jumper, docs/MODELLING.md)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ski_ocp.app.run import run
from ski_ocp.jumper.optimal_flight import OptimalFlight
from ski_ocp.jumper.tables import distance_of
from ski_ocp.problems.loading import load

# The whole jump is solved on the named mesh (flight 60 intervals, table 20): on the tests'
# coarse mesh the skis dip 2.4 mm below the table's line between collocation points (0.18 s
# intervals), on the named mesh 0.07 mm. The held crouch's table phase alone takes the coarse.


def _flight_from(takeoff_state, *extra):
    return run(_flight_problem(takeoff_state, *extra)).summary


@pytest.fixture(scope="module")
def whole_jump_result():
    res = run(load("jump-hubbard1989-box")[0])
    assert res.success, res.summary["status"]
    return res


@pytest.fixture(scope="module")
def whole_jump(whole_jump_result):
    return whole_jump_result.summary


def _flight_problem(takeoff_state, *extra):
    sets = ["jumper.knee=true", "strength.model=box", "takeoff.preset=null", *extra]
    sets += [f"takeoff.{k}={json.dumps(v)}" for k, v in takeoff_state.items()]
    return load("hubbard1989-optimal", sets)[0]


@pytest.mark.slow
def test_flight_from_the_whole_jumps_takeoff_state_reaches_its_distance(whole_jump_result):
    """Principle of optimality: the flight part of the optimal whole jump is the optimal
    flight from the state it leaves the edge in (the flight keeps above the table it left).
    Started from the whole jump's flight, the flight-only problem stays at that distance; from
    its own first guess it finds no longer flight (local optima: docs/MODELLING.md)."""
    whole = whole_jump_result.summary
    state = whole["takeoff_state"]
    assert state["table"] == {"angle_deg": 10.0, "length": 6.0, "mu": 0.03}
    assert state["position"] == pytest.approx([0.0, 0.0], abs=1e-7)
    problem = _flight_problem(state)
    flight = OptimalFlight(problem)
    # the whole jump's flight, sampled (a Solution of another NLP would be taken as its raw
    # scaled unknowns when the meshes agree, and the two NLPs scale t_f differently)
    ph = whole_jump_result.solution.phase("flight")
    t = np.linspace(0.0, ph.final_time, 2001)
    names = [n for n in (*ph.states, *ph.controls) if not n.startswith("der(")]
    guess = {"t": t, "final_time": ph.final_time, **{n: np.ravel(ph.sample(n, t)) for n in names}}
    sol, _ = flight.solve(guess=guess)
    assert sol.success
    assert distance_of(flight.jumper, flight.hill, sol) == pytest.approx(whole["distance_m"],
                                                                          abs=1e-3)
    assert sol.final_time == pytest.approx(whole["flight_time_s"], abs=1e-3)
    cold = run(problem).summary
    assert cold["success"]
    assert cold["distance_m"] <= whole["distance_m"] + 1e-3


@pytest.mark.slow
def test_whole_jump_closes_its_energy_balances_and_keeps_above_the_table(whole_jump):
    res = whole_jump["energy_balance_residual_J"]
    work = whole_jump["joint_work_table_J"]
    assert abs(res["table"]) < 1e-3 * sum(abs(w) for w in work.values()) + 0.1
    assert whole_jump["min_normal_force_N"] >= -1e-6
    lo, hi = whole_jump["cop_range_m"]
    assert 0.0 - 1e-6 <= lo <= hi <= 2.57 + 1e-6
    # between the collocation points the skis dip below the table's line by less than 0.1 mm
    assert whole_jump["table_clearance_min_m"] > -1e-4
    assert 0.15 < whole_jump["table_time_s"] < 0.35
    v = whole_jump["takeoff_velocity_mps"]
    g = math.radians(10.0)
    assert v["v_normal"] == pytest.approx(v["vy"] * math.cos(g) + v["vx"] * math.sin(g))
    assert v["v_normal"] > 1.0


@pytest.mark.slow
def test_a_held_crouch_flies_shorter_than_the_whole_jumps_extension(whole_jump, coarse):
    held = run(load("jump-hubbard1989-box", coarse("jumper") + [
        "table.intervals=10", "task=table", "objective.kind=hold-crouch",
        "inrun.free_crouch=true"])[0]).summary
    assert held["success"]
    assert abs(held["takeoff_velocity_mps"]["v_normal"]) < 1e-6
    # leaving crouched (theta above the flight's bound), the flight takes the table's bound
    theta_max = held["resolved_problem"]["joint_limits"]["table_theta_max_deg"]
    flight = _flight_from(held["takeoff_state"], f"joint_limits.theta_deg=[5, {theta_max}]")
    assert flight["success"]
    assert flight["distance_m"] < whole_jump["distance_m"] - 1.0


@pytest.mark.slow
def test_a_warm_whole_jump_in_other_wind_is_evaluated_in_its_own_wind(tmp_path):
    """A sweep chain keeps one WholeJump while the wind's values change: the warm point's
    numbers are taken with its own wind, so its flight's energy balance (air work inside)
    closes as the cold point's does (evaluated in the cold point's wind it was off by the
    work of 2 m/s of wind on the flight's drag)."""
    import ski_ocp
    out = tmp_path / "s"
    sweep = ski_ocp.sweep("jump-hubbard1989-box", vary={"wind.x": "0,-2"}, out=out,
                          figures=False, sensitivity=False)
    points = [json.loads((out / "points" / f"{row['key']}.json").read_text())
              for row in sweep.rows]
    assert all(p["success"] for p in points)
    starts = sorted(p["start"] for p in points)
    assert starts[0] == "cold" and starts[1] != "cold", starts
    residuals = [abs(p["energy_balance_residual_J"]["flight"]) for p in points]
    cold, warm = (residuals[0], residuals[1]) if points[0]["start"] == "cold" else \
        (residuals[1], residuals[0])
    assert warm < 3 * cold + 5.0, (cold, warm)
