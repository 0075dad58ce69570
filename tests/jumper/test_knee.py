"""The five-link jumper with knees: with the knee straight it is the four-link jumper."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from ski_ocp.app.cli import main
from ski_ocp.app.run import run
from ski_ocp.environment.aero import Hubbard1989Aero
from ski_ocp.jumper import build, takeoffs
from ski_ocp.jumper import model as jm
from ski_ocp.problems.loading import load

# q4 -> q5 with the knee straight: th2 (legs) becomes th2 (shanks) = th3 (thighs)
G = np.zeros((7, 6))
for i5, i4 in enumerate((0, 1, 2, 3, 3, 4, 5)):
    G[i5, i4] = 1.0


def _locked_knee_qdd(jumper, q, qd, Ta, Th, Ts):
    """The five-link accelerations with the knee held (kappa'' = 0) by its reaction torque."""
    ch = jumper.chain
    aero = jumper.aero_state(q, qd)
    F = np.array([aero["Fx"], aero["Fy"]])
    B = ch.torque_map
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    Q0 = ch.generalized_forces(q, F, aero["MB"], [Ta, 0.0, Th, Ts])
    row = np.zeros(7)
    row[4], row[3] = 1.0, -1.0
    A = np.block([[M, -B[:, [1]]], [row[None, :], np.zeros((1, 1))]])
    return np.linalg.solve(A, np.r_[Q0 - b, 0.0])[:7]


def test_straight_knee_equations_of_motion_equal_the_four_link_ones_at_random_states():
    five = jm.Jumper(jm.DEFAULT_KNEE_LINKS)
    four = jm.Jumper(jm.straight_legs(jm.DEFAULT_KNEE_LINKS))
    rng = np.random.default_rng(20)
    for _ in range(20):
        q4 = rng.uniform(-3, 3, 6)
        qd4 = rng.uniform(-3, 3, 6) + np.r_[23.0, -2.0, 0, 0, 0, 0]
        q5, qd5 = G @ q4, G @ qd4
        M4, M5 = four.chain.mass_matrix(q4), five.chain.mass_matrix(q5)
        assert np.abs(G.T @ M5 @ G - M4).max() < 1e-12 * np.abs(M4).max()
        b4, b5 = four.chain.bias(q4, qd4), five.chain.bias(q5, qd5)
        assert np.abs(G.T @ b5 - b4).max() < 1e-12 * np.abs(b4).max()
        assert five.chain.kinetic_energy(q5, qd5) == pytest.approx(
            four.chain.kinetic_energy(q4, qd4), rel=1e-12)
        assert five.chain.angular_momentum_about_com(q5, qd5) == pytest.approx(
            four.chain.angular_momentum_about_com(q4, qd4), rel=1e-12, abs=1e-12)
        a4, a5 = four.aero_state(q4, qd4), five.aero_state(q5, qd5)
        for name in ("alpha", "theta", "sigma", "phi", "L", "D", "PM", "Fx", "Fy", "MB"):
            assert a5[name] == pytest.approx(a4[name], rel=1e-12, abs=1e-12), name
        assert a5["kappa"] == 0.0
        T = rng.uniform(-200, 200, 3)
        qdd4 = four.qdd(q4, qd4, T)
        qdd5 = _locked_knee_qdd(five, q5, qd5, *T)
        assert np.abs(qdd5 - G @ qdd4).max() < 1e-12 * max(1.0, np.abs(qdd4).max())
        rigid5 = five.rigid_torques(q5, qd5)
        assert np.abs(rigid5[[0, 2, 3]] - four.rigid_torques(q4, qd4)).max() < 1e-10


def test_winter_fractions_give_the_default_shanks_and_thighs_and_their_sum_is_the_legs_link():
    k = jm.DEFAULT_KNEE_LINKS
    assert (k["m2"], k["l2"], k["b2"], k["I2"]) == pytest.approx((5.58, 0.4354, 0.2469, 0.0965),
                                                                 abs=1e-4)
    assert (k["m3"], k["l3"], k["b3"], k["I3"]) == pytest.approx((12.0, 0.4337, 0.2459, 0.2354),
                                                                 abs=1e-4)
    legs = jm.straight_legs(k)
    table = jm.DEFAULT_LINKS
    # the legs link of Hubbard et al.'s table is these to its rounding (l 0.869, b 0.543,
    # I 1.05): 0.07 mm, 0.4 mm and 0.0007 kg m² apart
    assert legs["m2"] == pytest.approx(table["m2"], abs=1e-9)
    assert legs["l2"] == pytest.approx(table["l2"], abs=5e-4)
    assert legs["b2"] == pytest.approx(table["b2"], abs=5e-4)
    assert legs["I2"] == pytest.approx(table["I2"], abs=5e-3)
    # and the rest of the jumper is the four-link one
    for key in ("l1", "b1", "m1", "I1"):
        assert k[key] == table[key]
    for p in "lbmI":
        assert (k[f"{p}4"], k[f"{p}5"]) == (table[f"{p}3"], table[f"{p}4"])


def test_posture_angles_of_the_five_link_jumper_use_the_ankle_to_hip_line():
    jumper = jm.Jumper(jm.DEFAULT_KNEE_LINKS)
    th = np.radians(takeoffs.normalised_angles_deg((-10, 55, 165, 15, 190)))
    q = np.r_[0.3, -0.2, th]
    P = jumper.points(q)
    line = P["hip"] - P["ankle"]
    leg = math.atan2(line[1], line[0])
    theta, sigma, phi, kappa = jm.posture_angles(q, jumper.links)
    assert theta == pytest.approx(leg - th[0], abs=1e-12)
    assert sigma == pytest.approx(leg - th[3], abs=1e-12)
    assert math.degrees(phi) == pytest.approx(185.0)     # th5 = 190 deg is phi = 185 deg
    assert math.degrees(kappa) == pytest.approx(110.0)
    assert np.linalg.norm(P["knee"] - P["ankle"]) == pytest.approx(jumper.links["l2"])


def test_a_bent_knee_loses_lift_and_adds_drag_by_the_posture_terms():
    aero = Hubbard1989Aero()
    a, t, s, p = np.radians([30.0, 25.0, 15.0, 170.0])
    L0, D0, PM0 = aero.areas(a, t, s, p)
    kappa = math.radians(40.0)
    L, D, PM = aero.areas(a, t, s, p, kappa=kappa)
    sT2, sS2 = math.sin(t - math.radians(20)) ** 2, math.sin(s - math.radians(20)) ** 2
    fL = 1 - 0.7 * sT2 - 0.3 * sS2
    fD = 1 + 2.0 * sT2 + 0.8 * sS2 + 0.3 * math.sin(p - math.radians(165)) ** 2
    k2 = math.sin(kappa) ** 2
    assert L == pytest.approx(L0 * (fL - 0.3 * k2) / fL, rel=1e-12)
    assert D == pytest.approx(D0 * (fD + 0.5 * k2) / fD, rel=1e-12)
    assert PM == PM0
    assert aero.areas(a, t, s, p, kappa=0.0) == pytest.approx((L0, D0, PM0), rel=1e-15)


def _legs_overrides():
    legs = jm.straight_legs(jm.DEFAULT_KNEE_LINKS)
    return [f"jumper.links.{k}={legs[k]!r}" for k in ("l2", "b2", "m2", "I2")]


def test_straight_five_link_jumper_flies_the_rigid_flight_of_the_four_link_one():
    four = run(load("hubbard1989-rigid")[0]).summary
    same_legs = run(load("hubbard1989-rigid", _legs_overrides())[0]).summary
    five = run(load("hubbard1989-rigid", ["jumper.knee=true"])[0]).summary
    assert five["distance_m"] == pytest.approx(same_legs["distance_m"], abs=1e-6)
    assert five["flight_time_s"] == pytest.approx(same_legs["flight_time_s"], abs=1e-6)
    assert five["touch_point"] == same_legs["touch_point"] == four["touch_point"]
    # against the named problem's four-link table (its legs link rounded): within 1e-3 m
    assert five["distance_m"] == pytest.approx(four["distance_m"], abs=1e-3)
    assert four["distance_m"] == pytest.approx(94.71, abs=5e-3)


def test_five_link_jumper_with_the_knee_held_straight_flies_the_four_link_optimal_flight():
    # the four-link jumper's box torque bounds (the five-link flights default to generators)
    locked = ["jumper.knee=true", "joint_limits.kappa_deg=[0, 0]", "strength.model=box"]
    four = run(load("hubbard1989-optimal")[0]).summary
    same_legs = run(load("hubbard1989-optimal", _legs_overrides())[0]).summary
    five = run(load("hubbard1989-optimal", locked)[0]).summary
    assert five["success"] and same_legs["success"] and four["success"]
    assert five["distance_m"] == pytest.approx(same_legs["distance_m"], abs=1e-4)
    assert five["distance_m"] == pytest.approx(four["distance_m"], abs=1e-3)
    assert four["distance_m"] == pytest.approx(103.19, abs=5e-3)
    # the knee torque is the reaction of the straight knee, not a muscle: not regularised
    assert five["objective_terms"]["regulariser"] == pytest.approx(
        same_legs["objective_terms"]["regulariser"], rel=1e-3)


def test_five_link_optimal_flight_bends_no_knee_it_would_pay_for(tmp_path):
    """With the knee free the flight is at least as long as with it locked (a superset of
    controls) and it lands within the knee's touchdown bounds."""
    coarse = ["transcription.intervals=20", "strength.model=box"]
    locked = run(load("hubbard1989-optimal", coarse + ["jumper.knee=true",
                                                       "joint_limits.kappa_deg=[0, 0]"])[0])
    free = run(load("hubbard1989-optimal", coarse + ["jumper.knee=true"])[0])
    assert free.summary["success"]
    assert -free.summary["objective"] >= -locked.summary["objective"] - 1e-6
    sol = free.solution        # the bounds hold at the collocation points
    kappa = np.ravel(sol.states["th3"]) - np.ravel(sol.states["th2"])
    assert kappa.min() >= -1e-7 and kappa.max() <= math.radians(130) + 1e-7
    assert 0.0 - 1e-7 <= kappa[-1] <= math.radians(60) + 1e-7


@pytest.mark.parametrize("overrides, field", [
    (["jumper.knee=true", "takeoff.preset=null", "takeoff.vx=23.7", "takeoff.vy=0",
      "takeoff.angles_deg=[30, 50, 30, 225]"], "takeoff.angles_deg"),
    (["jumper.knee=true", "task=table", "objective.kind=max-normal-velocity",
      "inrun.crouch_deg=[-10, 55, 200, 15, 190]"],
     "inrun.crouch_deg"),
    (["jumper.knee=true", "task=table", "objective.kind=hold-crouch", "table.length=14"],
     "table.length"),
    (["jumper.knee=true", "takeoff.omega=[-0.34, -0.34, -0.34, -0.34]"], "takeoff.omega"),
    # a locked knee (equal kappa bounds) keeps kappa'' = 0 from the take-off: the take-off
    # must hold the knee at the locked angle and not turn it
    (["jumper.knee=true", "joint_limits.kappa_deg=[10, 10]"], "joint_limits.kappa_deg"),
    (["jumper.knee=true", "joint_limits.kappa_deg=[0, 0]",
      "takeoff.omega=[-0.34, -0.34, 0.5, -0.34, -0.34]"], "takeoff.omega"),
])
def test_bad_five_link_input_is_one_line_naming_the_field_and_exit_2(tmp_path, capsys,
                                                                      overrides, field):
    args = ["solve", "hubbard1989-optimal", "--out", str(tmp_path / "out")]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err, err
    assert not (tmp_path / "out").exists()


def test_five_link_takeoff_from_a_four_angle_preset_has_a_straight_knee():
    problem = load("hubbard1989-rigid", ["jumper.knee=true"])[0]
    to = build.takeoff(problem)
    assert to.th_deg == (30.0, 50.0, 50.0, 30.0, 225.0)
    q0, qd0 = takeoffs.initial_state(build.jumper(problem), to)
    assert q0[4] == q0[3] and qd0[4] == qd0[3]
    v_cm = build.jumper(problem).chain.com_velocity(q0, qd0)
    assert v_cm == pytest.approx([23.7, 0.0], abs=1e-12)
    assert ca.DM(qd0[2:]).full().ravel() == pytest.approx([-0.34] * 5)


def test_straight_five_link_jumper_chooses_the_four_link_take_off_omega():
    five = run(load("hubbard1989-rigid-omega", ["jumper.knee=true"])[0]).summary
    same_legs = run(load("hubbard1989-rigid-omega", _legs_overrides())[0]).summary
    assert five["success"] and same_legs["success"]
    assert five["parameters"]["omega"] == pytest.approx(same_legs["parameters"]["omega"],
                                                        abs=1e-6)
    assert five["distance_m"] == pytest.approx(same_legs["distance_m"], abs=1e-6)
