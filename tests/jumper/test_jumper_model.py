"""Four-link jumper (Hubbard et al. 1989; docs/MODELLING.md): parameters, dynamics, rigid torques,
take-off and the forward simulation of a flight to touchdown."""

import math

import casadi as ca
import numpy as np
import pytest

from ski_ocp.environment.hill import Hill
from ski_ocp.jumper.model import (
    DEFAULT_LINKS,
    POINT_NAMES,
    Jumper,
    forward_dynamics,
    links_from_anthropometry,
    rigid_torques,
)
from ski_ocp.jumper.simulation import simulate_flight
from ski_ocp.jumper.takeoffs import TAKEOFFS, Takeoff, initial_state, normalised_angles_deg


@pytest.fixture(scope="module")
def jumper():
    return Jumper()


@pytest.fixture(scope="module")
def k89():
    return Hill.k89()


@pytest.fixture(scope="module")
def rigid_flight(jumper, k89):
    return simulate_flight(jumper, k89, TAKEOFFS["hubbard1989"])


def random_state(rng):
    q = np.concatenate([rng.normal(size=2), np.radians([30, 50, 30, -135]) + rng.normal(0, .3, 4)])
    qd = np.concatenate([[23.0, -2.0] + rng.normal(size=2), rng.normal(0, 1, 4)])
    return q, qd


# -- parameters ----------------------------------------------------------------------------------
def test_anthropometric_builder_reproduces_the_spec_table_for_the_defaults():
    built = links_from_anthropometry()
    assert sum(built[f"m{i}"] for i in range(1, 5)) == pytest.approx(72.5)
    # to the table's rounding
    for key in ("m1", "m2", "m3", "m4", "l1", "l2", "l3", "l4", "b2", "b3", "b4", "I1", "I2",
                "I3", "I4"):
        digits = len(f"{DEFAULT_LINKS[key]:.3f}".rstrip("0").split(".")[1])
        assert round(built[key], max(digits, 2)) == pytest.approx(DEFAULT_LINKS[key]), key
    # documented difference: the ski-link CM lies 6 mm behind the table's
    assert built["b1"] == pytest.approx(DEFAULT_LINKS["b1"], abs=0.01)


def test_anthropometric_builder_scales_with_height_and_mass():
    a = links_from_anthropometry()
    b = links_from_anthropometry(height=1.77 * 1.1, mass=66.0)
    for i in (2, 3, 4):
        assert b[f"m{i}"] == pytest.approx(1.1 * a[f"m{i}"])
        assert b[f"l{i}"] == pytest.approx(1.1 * a[f"l{i}"])
        assert b[f"b{i}"] == pytest.approx(1.1 * a[f"b{i}"])
        assert b[f"I{i}"] == pytest.approx(1.1 ** 3 * a[f"I{i}"])
    # the skis do not grow with the athlete
    assert b["l1"] == a["l1"]
    assert b["m1"] - a["m1"] == pytest.approx(0.029 * 6.0)


# -- dynamics ------------------------------------------------------------------------------------
def test_forward_dynamics_function_solves_the_residual(jumper):
    fd = forward_dynamics(DEFAULT_LINKS)
    assert fd.name() == "forward_dynamics"
    assert [fd.size1_in(i) for i in range(4)] == [6, 6, 3, 3] and fd.size1_out(0) == 6
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd = random_state(rng)
        T = rng.normal(0, 50, 3)
        s = jumper.aero_state(q, qd)
        qdd = np.array(fd(q, qd, [s["Fx"], s["Fy"], s["MB"]], T).full()).ravel()
        np.testing.assert_allclose(jumper.qdd(q, qd, T), qdd, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(jumper.dynamics_residual(q, qd, qdd, T), 0, atol=1e-9)
        # and directly: M qdd + bias = Q
        Q = jumper.chain.generalized_forces(q, [s["Fx"], s["Fy"]], s["MB"], T)
        M, b = jumper.chain.mass_matrix(q), jumper.chain.bias(q, qd)
        np.testing.assert_allclose(M @ qdd + b, Q, atol=1e-9)


def test_rigid_torques_give_equal_angular_accelerations(jumper):
    fd, rt = forward_dynamics(DEFAULT_LINKS), rigid_torques(DEFAULT_LINKS)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd = random_state(rng)
        aero = rng.normal(0, 100, 3)
        T = np.array(rt(q, qd, aero).full()).ravel()
        qdd = np.array(fd(q, qd, aero, T).full()).ravel()
        np.testing.assert_allclose(qdd[3:], qdd[2], rtol=1e-9, atol=1e-9)
        s = jumper.aero_state(q, qd)
        np.testing.assert_allclose(
            jumper.rigid_torques(q, qd),
            np.array(rt(q, qd, [s["Fx"], s["Fy"], s["MB"]]).full()).ravel(), rtol=1e-12)


def test_symbolic_api_builds_differentiable_expressions(jumper):
    q, qd, qdd, T = (ca.MX.sym(n, k) for n, k in (("q", 6), ("qd", 6), ("qdd", 6), ("T", 3)))
    r = jumper.dynamics_residual(q, qd, qdd, T)
    s = jumper.aero_state(q, qd)
    f = ca.Function("f", [q, qd, qdd, T], [r, ca.jacobian(r, ca.vertcat(q, qd)), s["alpha"],
                                           jumper.points(q)["ski_tip"]])
    rng = np.random.default_rng(2)
    qv, qdv = random_state(rng)
    res, jac, alpha, tip = f(qv, qdv, np.zeros(6), np.zeros(3))
    np.testing.assert_allclose(np.array(res.full()).ravel(),
                               jumper.dynamics_residual(qv, qdv, np.zeros(6), np.zeros(3)))
    assert np.all(np.isfinite(np.array(jac.full())))
    assert float(alpha) == pytest.approx(jumper.aero_state(qv, qdv)["alpha"])
    np.testing.assert_allclose(np.array(tip.full()).ravel(),
                               qv[:2] + 2.57 * np.array([np.cos(qv[2]), np.sin(qv[2])]))


def test_named_points_are_the_chain_joints(jumper):
    q = np.array([-0.9, -0.5, 0.5, 0.9, 0.5, -2.3])
    pts = jumper.points(q)
    assert tuple(pts) == POINT_NAMES
    P = jumper.chain.joint_points(q)
    for name, k in (("ski_tail", 0), ("ankle", 1), ("hip", 2), ("shoulder", 3), ("wrist", 4)):
        np.testing.assert_allclose(pts[name], P[k])


# -- take-off ------------------------------------------------------------------------------------
def test_takeoff_angles_are_normalised_as_spec():
    th = normalised_angles_deg(TAKEOFFS["hubbard1989"].th_deg)
    np.testing.assert_allclose(th, [30, 50, 30, -135])       # th4 = 225 deg -> phi = 165 deg
    for name, to in TAKEOFFS.items():
        a = normalised_angles_deg(to.th_deg)
        theta, sigma, phi = a[1] - a[0], a[1] - a[2], a[2] - a[3]
        assert -180 < theta <= 180 and -180 < sigma <= 180 and 0 <= phi < 360, name
        assert (a - np.asarray(to.th_deg)) % 360 == pytest.approx(np.zeros(4), abs=1e-9)
    # Table 2 take-offs start with the arms behind the back
    assert 219 <= normalised_angles_deg(TAKEOFFS["nykanen1988"].th_deg)[2] - \
        normalised_angles_deg(TAKEOFFS["nykanen1988"].th_deg)[3] <= 232


@pytest.mark.parametrize("name", sorted(TAKEOFFS))
def test_initial_state_puts_the_ankle_and_cm_velocity_where_asked(jumper, name):
    to = TAKEOFFS[name]
    q0, qd0 = initial_state(jumper, to)
    np.testing.assert_allclose(jumper.points(q0)["ankle"], [0, 0], atol=1e-14)
    np.testing.assert_allclose(jumper.chain.com_velocity(q0, qd0), [to.vx, to.vy], atol=1e-12)
    np.testing.assert_allclose(qd0[2:], -0.34)
    q1, qd1 = initial_state(jumper, Takeoff(to.vx, to.vy, to.th_deg, omega=(0.1, 0.2, 0.3, 0.4),
                                            ankle_position=(1.0, 2.0)))
    np.testing.assert_allclose(jumper.points(q1)["ankle"], [1, 2], atol=1e-14)
    np.testing.assert_allclose(qd1[2:], [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(jumper.chain.com_velocity(q1, qd1), [to.vx, to.vy], atol=1e-12)


# -- flight --------------------------------------------------------------------------------------
def test_rigid_torques_keep_all_relative_angles_constant_in_flight(rigid_flight):
    f = rigid_flight
    assert np.ptp(f.alpha) > 0.05 and np.ptp(f.q[2]) > 0.3     # aerodynamics at work
    for rel in (f.theta, f.sigma, f.phi):
        assert np.max(np.abs(rel - rel[0])) < 1e-8
    np.testing.assert_allclose(np.degrees([f.theta[0], f.sigma[0], f.phi[0]]), [20, 20, 165])
    assert np.ptp(f.torques[0]) > 1.0                         # the torques really vary


def test_angular_momentum_about_cm_changes_by_the_pitching_moment(jumper, k89):
    """dH_cm/dt = PM: the force F acts at P0 with MB = PM + (r_cm - P0) x F, so its moment about
    the CM is PM; joint torques are internal. Checked with perturbation torques on."""
    def pert(t):
        return np.array([30 * math.sin(3 * t), -20 * math.sin(5 * t),
                         10 * math.cos(4 * t)])

    f = simulate_flight(jumper, k89, TAKEOFFS["hubbard1989"], perturbation=pert,
                        t_eval=np.linspace(0, 6, 6001))
    assert np.ptp(f.theta) > 0.05
    integral = np.concatenate([[0], np.cumsum(0.5 * (f.PM[1:] + f.PM[:-1]) * np.diff(f.t))])
    err = f.angular_momentum - f.angular_momentum[0] - integral
    assert np.max(np.abs(err)) < 1e-5 * np.max(np.abs(f.angular_momentum))
    np.testing.assert_allclose(f.torques - np.array([jumper.rigid_torques(f.q[:, k], f.qd[:, k])
                                                     for k in range(f.t.size)]).T,
                               np.column_stack([pert(t) for t in f.t]), atol=1e-9)


def test_hubbard1989_rigid_flight_lands_on_the_slope_with_a_plausible_distance(rigid_flight,
                                                                                  jumper, k89):
    f = rigid_flight
    assert f.success and f.touch_point in POINT_NAMES
    ankle = f.points["ankle"][:, -1]
    assert f.touchdown_x == pytest.approx(ankle[0])
    assert f.distance == pytest.approx(k89.arc_length(ankle[0]), abs=1e-12)
    assert k89.P[0] - 20 < ankle[0] < k89.U[0]               # on the landing hill
    assert 60 < f.distance < 130 and 2.5 < f.flight_time < 5.5
    # energy: the jumper is faster at touchdown than at take-off, but slower than in a vacuum
    v0, v1 = f.speed[0], f.speed[-1]
    drop = f.com[1, 0] - f.com[1, -1]
    assert v0 < v1 < math.sqrt(v0 ** 2 + 2 * 9.81 * drop)
    assert f.ski_angle_to_slope == pytest.approx(f.q[2, -1] - math.atan(k89.slope(ankle[0])))
    # the touching point is on the snow, every other point above it
    c = np.array(jumper.clearance_function(k89)(f.q[:, -1]).full()).ravel()
    assert c[POINT_NAMES.index(f.touch_point)] == pytest.approx(0, abs=1e-9)
    assert np.all(c > -1e-9)


def test_touchdown_is_located_to_a_millimetre(rigid_flight, jumper, k89):
    f = rigid_flight
    k = POINT_NAMES.index(f.touch_point)
    clear = jumper.clearance_function(k89)

    def c(t):
        return float(clear(f.dense(t)[:6])[k])

    def point(t):
        return np.array(jumper.points(f.dense(t)[:6])[f.touch_point])

    # no point touched earlier: sample the whole trajectory densely
    ts = np.linspace(0, f.flight_time, 4001)[:-1]
    all_c = np.array(clear.map(ts.size)(f.dense(ts)[:6]).full())
    assert np.all(all_c > 0)
    # bisection on the same trajectory
    a, b = f.flight_time - 0.05, f.flight_time + 0.005
    assert c(a) > 0 > c(b)
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if c(m) > 0 else (a, m)
    assert np.linalg.norm(point(a) - f.points[f.touch_point][:, -1]) < 1e-3
    # and an independent integrator (scipy's Radau on a zero perturbation; the rigid flight
    # itself is cvodes) lands in the same place
    g = simulate_flight(jumper, k89, TAKEOFFS["hubbard1989"], method="Radau",
                        perturbation=lambda t: np.zeros(3))
    assert g.touch_point == f.touch_point
    assert abs(g.distance - f.distance) < 1e-3


def test_absolute_torques_and_zero_perturbation(jumper, k89, rigid_flight):
    to = TAKEOFFS["hubbard1989"]
    # a zero perturbation is the rigid flight, integrated by scipy's DOP853 instead of cvodes:
    # the two integrators agree to well below a micrometre (4e-9 m measured)
    same = simulate_flight(jumper, k89, to, perturbation=lambda t: np.zeros(3))
    assert same.distance == pytest.approx(rigid_flight.distance, abs=1e-7)
    assert same.flight_time == pytest.approx(rigid_flight.flight_time, abs=1e-9)
    relaxed = simulate_flight(jumper, k89, to, torques=lambda t: np.zeros(3), t_max=1.0)
    assert np.ptp(relaxed.theta) > 0.01                      # without torques the body folds
    assert relaxed.touch_point is None and math.isnan(relaxed.distance)
    assert "no touchdown" in relaxed.message
    with pytest.raises(ValueError):
        simulate_flight(jumper, k89, to, torques=lambda t: np.zeros(3),
                        perturbation=lambda t: np.zeros(3))


def test_dense_output_on_a_given_time_grid(jumper, k89, rigid_flight):
    f = simulate_flight(jumper, k89, TAKEOFFS["hubbard1989"], t_eval=np.arange(0, 10, 0.1))
    assert f.t[-1] == pytest.approx(rigid_flight.flight_time, abs=1e-9)
    assert np.all(np.diff(f.t) > 0) and f.t.size == int(f.flight_time / 0.1) + 2
    assert f.distance == pytest.approx(rigid_flight.distance, abs=1e-9)


def test_every_named_take_off_flies_until_one_point_touches_the_hill(jumper, k89):
    # (how long these take is measured by ``ski-ocp bench``, not asserted here)
    clear = jumper.clearance_function(k89)
    for name, to in TAKEOFFS.items():
        f = simulate_flight(jumper, k89, to)
        assert f.success and f.flight_time > 1.0, name
        c = np.array(clear(f.q[:, -1]).full()).ravel()
        assert c[POINT_NAMES.index(f.touch_point)] == pytest.approx(0, abs=1e-9), name
        assert np.all(c > -1e-9), name
