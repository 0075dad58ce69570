"""The take-off table: skis flat on it, the snow's normal force and centre of pressure from the
constraint multipliers, the work of every force (five-link jumper, docs/MODELLING.md)."""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

from ski_ocp.app.figures import save_result
from ski_ocp.app.run import check, run
from ski_ocp.jumper import build
from ski_ocp.jumper import takeoffs as jm
from ski_ocp.jumper.jump import takeoff_of_block
from ski_ocp.jumper.statements import ipopt_options, transcription_of
from ski_ocp.jumper.table import (
    build_table_phase,
    point_values,
    table_guess,
    table_result,
)
from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.problems.loading import load

# the table's mechanics with box torque bounds (the generators' table: test_jump_strength.py)
TABLE = ["jumper.knee=true", "task=table", "strength.model=box"]


def _solve(kind, intervals=10, extra=()):
    problem = load("hubbard1989-optimal", TABLE + [f"objective.kind={kind}",
                                                   f"table.intervals={intervals}", *extra])[0]
    jumper = build.jumper(problem)
    tp = build_table_phase(problem, jumper, objective=kind)
    nlp = CollocationNLP(tp.ocp, transcription_of(problem), intervals=intervals)
    sol = nlp.solve(guess=table_guess(jumper, problem), solver_options=ipopt_options(problem))
    assert sol.success, sol.status
    return problem, jumper, tp, sol


@pytest.fixture(scope="module")
def pushed():
    return _solve("max-normal-velocity")


@pytest.fixture(scope="module")
def held():
    # held rigidly, the in-run crouch (its CM 3.7 cm ahead of the ankle) would tip over the
    # edge in the table's last centimetres: the nearest crouch that can be held is taken
    return _solve("hold-crouch", extra=["inrun.free_crouch=true"])


def test_skis_stay_flat_on_the_table_to_solver_tolerance(pushed):
    _, jumper, tp, sol = pushed
    res = table_result(sol, tp, jumper)
    assert res.drift_position[:, 1:].max() < 1e-8       # [m], [rad]
    assert res.drift_velocity[:, 1:].max() < 1e-8
    # and the jumper starts 6 m before the edge, leaving with the ankle at it
    v = point_values(sol, tp.ocp, {"P": jumper.functions["points"](tp.q)})["P"]
    ankle = jumper.point_names.index("ankle")
    assert v[2 * ankle, 0] == pytest.approx(-6.0 * math.cos(math.radians(10)), abs=1e-12)
    assert v[2 * ankle, -1] == pytest.approx(0.0, abs=1e-8)


def test_normal_force_and_centre_of_pressure_agree_with_newton_euler_of_the_whole_jumper(pushed):
    """N and c from the multipliers against m a_cm = N n + friction + air + m g and
    dH_cm/dt = PM + (P_c - r_cm) x (N n + friction), from the motion alone."""
    problem, jumper, tp, sol = pushed
    q, qd, qdd = tp.q, tp.qd, tp.qdd
    ch = jumper.chain
    v_cm = ch.com_velocity(q, qd)
    H = ch.angular_momentum_about_com(q, qd)
    a_cm = ca.mtimes(ca.jacobian(v_cm, q), qd) + ca.mtimes(ca.jacobian(v_cm, qd), qdd)
    dH = ca.mtimes(ca.jacobian(H, q), qd) + ca.mtimes(ca.jacobian(H, qd), qdd)
    aero = jumper.aero_expressions(q, qd)
    vals = point_values(sol, tp.ocp, {
        "a": a_cm, "dH": dH, "r_cm": ch.com(q), "P0": q[:2], "v_P0": qd[:2],
        "F": ca.vertcat(aero["Fx"], aero["Fy"]), "PM": aero["PM"],
        "N": tp.normal_force, "Nc": tp.cop_moment})
    g, m, mu = math.radians(10.0), jumper.total_mass, 0.03
    n, t = np.array([math.sin(g), math.cos(g)]), np.array([math.cos(g), -math.sin(g)])
    checked = 0
    for k in range(1, sol.t.size, 3):                    # collocation points
        a, F = vals["a"][:, k], vals["F"][:, k]
        N = m * a @ n - F @ n + m * 9.81 * math.cos(g)
        assert N == pytest.approx(vals["N"][k], rel=1e-6, abs=1e-3)
        slide = vals["v_P0"][:, k] @ t
        f = -mu * N * slide / math.hypot(slide, 0.05) * t
        # friction along the table's line: no share in the normal balance
        assert m * a @ t == pytest.approx(F @ t + f @ t + m * 9.81 * math.sin(g), abs=1e-3)
        Fc = N * n + f
        d = vals["P0"][:, k] - vals["r_cm"][:, k]
        c = (vals["dH"][k] - vals["PM"][k] - (d[0] * Fc[1] - d[1] * Fc[0])) / N
        assert c == pytest.approx(vals["Nc"][k] / vals["N"][k], abs=1e-6)
        checked += 1
    assert checked >= 10


def test_normal_force_pushes_and_its_centre_lies_on_the_ski_behind_the_edge(pushed):
    _, jumper, tp, sol = pushed
    res = table_result(sol, tp, jumper)
    N, c, tail = res.normal_force[1:], res.centre_of_pressure[1:], res.tail_before_edge[1:]
    assert N.min() >= -1e-6
    assert np.nanmin(c) >= -1e-6
    assert np.all(c <= np.minimum(jumper.ski_length, tail) + 1e-6)


def test_energy_balance_of_the_table_closes_and_converges_with_the_mesh(pushed):
    """Joint work + friction + air = change of kinetic and potential energy, to the Radau
    quadrature's accuracy: halving the intervals' length shrinks the residual by far more
    than half (high order), while the works themselves stay."""
    _, jumper, tp, sol = pushed
    coarse = table_result(sol, tp, jumper)
    problem, jumper, tp2, sol2 = _solve("max-normal-velocity", intervals=20)
    fine = table_result(sol2, tp2, jumper)
    gross = sum(abs(w) for w in fine.joint_work.values()) + abs(fine.friction_work) \
        + abs(fine.air_work)
    assert gross > 1000.0
    assert abs(coarse.energy_residual) < 1e-3 * gross
    assert abs(fine.energy_residual) < abs(coarse.energy_residual) / 4
    assert fine.friction_work < 0 and fine.air_work < 0       # both take energy away
    # a push of the legs: the knees and hips do positive work
    assert fine.joint_work["knee"] > 0 and fine.joint_work["hip"] > 0


def test_a_held_crouch_leaves_the_table_along_it_and_does_no_joint_work(held, pushed):
    _, jumper, tp, sol = held
    res = table_result(sol, tp, jumper)
    v = res.numbers["takeoff_velocity_mps"]
    assert abs(v["v_normal"]) < 1e-6                       # only the table's angle
    assert v["vy"] / v["vx"] == pytest.approx(-math.tan(math.radians(10)), abs=1e-6)
    assert sum(abs(w) for w in res.joint_work.values()) < 1e-6
    assert abs(res.energy_residual) < 1e-3 * (abs(res.friction_work) + abs(res.air_work))
    # sliding rigidly, the snow carries the weight's normal part plus the air's normal force
    # (in the crouch the surrogate's lift factor is below zero: a little downforce)
    weight = jumper.total_mass * 9.81 * math.cos(math.radians(10))
    assert np.abs(res.normal_force[1:] / weight - 1).max() < 0.05
    c = res.centre_of_pressure[1:]
    assert np.nanmax(c) <= jumper.links["l1"] + 1e-6      # behind the edge at the end
    # the extension's take-off leaves with a normal velocity the held crouch does not have
    pushed_res = table_result(pushed[3], pushed[2], pushed[1])
    assert pushed_res.numbers["takeoff_velocity_mps"]["v_normal"] > 1.5


def test_table_task_writes_its_figures_and_a_takeoff_block_a_flight_accepts(tmp_path):
    # the box table (its generators' take some 240 iterations: test_jump_strength.py)
    problem = load("jump-hubbard1989-box", ["task=table", "objective.kind=max-normal-velocity",
                                            "table.intervals=10"])[0]
    res = run(problem)
    assert res.success
    where = save_result(res, tmp_path / "table")
    for png in ("table_sticks.png", "table_forces.png"):
        assert (where / png).stat().st_size > 10_000
    summary = json.loads((where / "solution.json").read_text())
    state = summary["takeoff_state"]
    assert len(state["angles_deg"]) == len(state["omega"]) == 5
    sets = ["jumper.knee=true", "takeoff.preset=null"]
    sets += [f"takeoff.{k}={json.dumps(v)}" for k, v in state.items()]
    flight = load("hubbard1989-optimal", sets)[0]
    check(flight)
    assert flight.takeoff.table.angle_deg == 10.0
    # the take-off block reproduces the state at the edge
    q0, qd0 = jm.initial_state(build.jumper(flight), takeoff_of_block(state))
    assert q0[2:] == pytest.approx(np.radians(state["angles_deg"]), abs=1e-12)
    assert np.asarray(build.jumper(flight).chain.com_velocity(q0, qd0)).ravel() == \
        pytest.approx([state["vx"], state["vy"]], abs=1e-10)
