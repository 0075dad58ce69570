"""3-D multibody layer: kinematics, Lagrange terms, constraint derivatives, forward solution.

Each check compares against an independent route: finite differences of rotation matrices
and constraint values, conservation laws of free motion, or a textbook closed form.
"""

import casadi as ca
import numpy as np
import pytest

from ski_ocp.mechanics.multibody3d import (
    ConstantLaw,
    CosineLaw,
    FourierLaw,
    LinearLaw,
    NumericSystem,
    RigidBody,
    System,
    body_angular_velocity,
    rotation_zxy,
    simulate,
)

G = 9.81


def _np_rot(phi, theta, psi):
    cz, sz = np.cos(psi), np.sin(psi)
    cx, sx = np.cos(phi), np.sin(phi)
    cy, sy = np.cos(theta), np.sin(theta)
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    return Rz @ Rx @ Ry


def _angles_path(t):
    """A smooth, generic path of Euler angles and its derivative."""
    ang = np.array([0.3 + 0.4 * np.sin(1.3 * t), -0.2 + 0.5 * np.cos(0.7 * t), 0.1 + 0.9 * t])
    rate = np.array([0.4 * 1.3 * np.cos(1.3 * t), -0.5 * 0.7 * np.sin(0.7 * t), 0.9])
    return ang, rate


def test_rotation_is_yaw_roll_pitch_sequence():
    phi, theta, psi = 0.3, -0.4, 1.1
    A = np.array(ca.DM(rotation_zxy(phi, theta, psi)))
    np.testing.assert_allclose(A, _np_rot(phi, theta, psi), atol=1e-15)
    np.testing.assert_allclose(A.T @ A, np.eye(3), atol=1e-15)
    # pure yaw turns the body x axis in the horizontal plane
    Ayaw = np.array(ca.DM(rotation_zxy(0, 0, psi)))
    np.testing.assert_allclose(Ayaw[:, 0], [np.cos(psi), np.sin(psi), 0], atol=1e-15)


def test_body_angular_velocity_matches_finite_difference_of_rotation():
    phi, theta, phid, thetad, psid = (ca.SX.sym(n)
                                      for n in ("phi", "theta", "phid", "thetad", "psid"))
    f = ca.Function("w", [phi, theta, phid, thetad, psid],
                    [body_angular_velocity(phi, theta, phid, thetad, psid)])
    for t in (0.0, 0.7, 1.9):
        ang, rate = _angles_path(t)
        h = 1e-6
        Ad = (_np_rot(*_angles_path(t + h)[0]) - _np_rot(*_angles_path(t - h)[0])) / (2 * h)
        W = _np_rot(*ang).T @ Ad  # skew(w_body) = A^T A'
        w_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
        w = np.array(f(ang[0], ang[1], rate[0], rate[1], rate[2])).ravel()
        np.testing.assert_allclose(w, w_fd, atol=1e-8)


def _free_body():
    body = RigidBody("b", 2.5, np.array([[1.0, 0.1, 0.0], [0.1, 2.0, 0.2], [0.0, 0.2, 3.0]]))
    return body, System([body])


def test_kinetic_energy_quadratic_form_equals_translational_plus_rotational():
    body, s = _free_body()
    f = ca.Function("T", [s.q, s.qd], [0.5 * ca.mtimes([s.qd.T, s.mass_matrix(), s.qd])])
    t = 0.4
    ang, rate = _angles_path(t)
    v = np.array([1.0, -2.0, 0.5])
    h = 1e-6
    Ad = (_np_rot(*_angles_path(t + h)[0]) - _np_rot(*_angles_path(t - h)[0])) / (2 * h)
    W = _np_rot(*ang).T @ Ad
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    T_direct = 0.5 * body.mass * v @ v + 0.5 * w @ body.inertia @ w
    T = float(f(np.r_[0, 0, 0, ang], np.r_[v, rate]))
    assert T == pytest.approx(T_direct, rel=1e-9)


def test_torque_free_body_conserves_angular_momentum_and_energy():
    """Qv is right if a tumbling asymmetric body keeps its world angular momentum A I w."""
    body, s = _free_body()
    num = NumericSystem(s, ca.SX.zeros(6))
    H = ca.mtimes([s.body(body).A, ca.DM(body.inertia), s.body(body).omega_body])
    T = 0.5 * ca.mtimes([s.qd.T, s.mass_matrix(), s.qd])
    fHT = ca.Function("HT", [s.q, s.qd], [H, T])
    q0 = np.array([0, 0, 0, 0.2, 0.1, 0.0])
    qd0 = np.array([1.0, 0, 0, 0.8, -1.5, 2.0])
    t_eval = np.linspace(0, 1.5, 31)
    traj = simulate(num, q0, qd0, t_eval, projection=False, rtol=1e-11, atol=1e-12)
    H0, T0 = (np.array(x).ravel() for x in fHT(q0, qd0))
    for j in range(len(t_eval)):
        Hj, Tj = (np.array(x).ravel() for x in fHT(traj.q[:, j], traj.qd[:, j]))
        np.testing.assert_allclose(Hj, H0, atol=1e-8)
        assert Tj == pytest.approx(T0, rel=1e-9)
    # the centre of mass drifts uniformly
    np.testing.assert_allclose(traj.q[0, -1], 1.5, rtol=1e-10)


def test_point_force_does_the_virtual_work_of_the_force():
    body, s = _free_body()
    point, F = (0.3, -0.2, 0.5), np.array([2.0, -1.0, 4.0])
    fQ = ca.Function("Q", [s.q], [s.point_force(body, ca.DM(F), point)])
    fr = ca.Function("r", [s.q], [s.point_position(body, point)])
    q = np.array([0.1, 0.2, 0.3, 0.4, -0.3, 0.9])
    dq = np.array([0.3, -0.1, 0.2, 0.5, 0.7, -0.4]) * 1e-6
    dr = np.array(fr(q + dq) - fr(q - dq)).ravel() / 2
    assert float(np.array(fQ(q)).ravel() @ dq) == pytest.approx(F @ dr, rel=1e-7)


def _ground_and_pendulum(arm):
    """A fixed ground body and a rod hanging from a spherical joint ``arm`` above its CoM."""
    ground = RigidBody("ground", 1.0, (1.0, 1.0, 1.0))
    rod = RigidBody("rod", 2.0, (0.3, 0.3, 0.05))
    s = System([ground, rod])
    for c in ("Rx", "Ry", "Rz", "phi", "theta", "psi"):
        s.fix_coordinate(ground, c, 0.0, group="ground")
    s.spherical(ground, (0, 0, 0), rod, (0, 0, arm), group="pivot")
    Qe = sum(s.point_force(b, ca.DM([0, 0, -b.mass * G])) for b in s.bodies)
    return s, rod, NumericSystem(s, Qe)


def test_compound_pendulum_small_oscillation_period():
    arm = 0.4
    s, rod, num = _ground_and_pendulum(arm)
    amp = 0.01
    q0 = np.zeros(12)
    q0[9] = amp  # roll phi
    q0[6:9] = -np.array(ca.DM(ca.mtimes(rotation_zxy(amp, 0, 0), ca.DM([0, 0, arm])))).ravel()
    q0, qd0 = num.project(q0, np.zeros(12), 0.0)
    omega = np.sqrt(rod.mass * G * arm / (rod.inertia[0, 0] + rod.mass * arm ** 2))
    period = 2 * np.pi / omega
    t_eval = np.linspace(0, period, 101)
    traj = simulate(num, q0, qd0, t_eval)
    phi = traj.q[9]
    # small-angle error only
    np.testing.assert_allclose(phi, amp * np.cos(omega * t_eval), atol=2e-3 * amp)
    assert np.max(np.abs(traj.drift_position)) < 1e-10
    # the pivot carries the weight of the rod (the multipliers' reaction on the rod)
    Cq = np.array(ca.Function("Cq", [s.q, s.t], [s.Cq()])(traj.q[:, 0], 0.0))
    reaction = -(Cq.T @ traj.lam[:, 0])[6:9]
    assert reaction[2] == pytest.approx(rod.mass * G, rel=1e-3)


def test_pendulum_conserves_energy_and_projection_keeps_drift_small():
    s, rod, num = _ground_and_pendulum(0.5)
    q0 = np.zeros(12)
    q0[9], q0[10] = 0.8, 0.3
    q0[6:9] = -np.array(ca.DM(ca.mtimes(rotation_zxy(0.8, 0.3, 0), ca.DM([0, 0, 0.5])))).ravel()
    qd0 = np.zeros(12)
    qd0[11] = 2.0  # spin about the vertical: a spherical (conical) pendulum
    q0, qd0 = num.project(q0, qd0, 0.0)
    E = ca.Function("E", [s.q, s.qd],
                    [0.5 * ca.mtimes([s.qd.T, s.mass_matrix(), s.qd]) + s.potential_energy(G)])
    t_eval = np.linspace(0, 2.0, 81)
    traj = simulate(num, q0, qd0, t_eval)
    energies = np.array([float(E(traj.q[:, j], traj.qd[:, j])) for j in range(len(t_eval))])
    assert np.ptp(energies) < 1e-7 * abs(energies[0]) + 1e-8
    assert np.max(np.abs(traj.drift_position)) < 1e-10
    assert np.max(np.abs(traj.drift_velocity)) < 1e-10


def test_baumgarte_alone_keeps_drift_bounded():
    s, rod, num = _ground_and_pendulum(0.5)
    q0 = np.zeros(12)
    q0[9] = 0.8
    q0[6:9] = -np.array(ca.DM(ca.mtimes(rotation_zxy(0.8, 0, 0), ca.DM([0, 0, 0.5])))).ravel()
    q0, qd0 = num.project(q0, np.zeros(12), 0.0)
    t_eval = np.linspace(0, 3.0, 61)
    traj = simulate(num, q0, qd0, t_eval, projection=False, baumgarte=(10.0, 10.0), rtol=1e-8,
                    atol=1e-9)
    assert np.max(np.abs(traj.drift_position)) < 1e-7


def test_prismatic_slider_on_tilted_axis_accelerates_at_g_cos():
    """A block sliding without friction in a fixed slider tilted by beta from vertical."""
    beta = 0.6
    ground = RigidBody("ground", 1.0, (1, 1, 1))
    block = RigidBody("block", 3.0, (0.1, 0.2, 0.3))
    s = System([ground, block])
    for c, v in zip(("Rx", "Ry", "Rz", "phi", "theta", "psi"), (0, 0, 0, 0, beta, 0)):
        s.fix_coordinate(ground, c, v, group="ground")
    s.prismatic(ground, block, (0, 0, 1), group="slider")
    assert s.m == 11
    Qe = sum(s.point_force(b, ca.DM([0, 0, -b.mass * G])) for b in s.bodies)
    num = NumericSystem(s, Qe)
    q0 = np.r_[0, 0, 0, 0, beta, 0, 0, 0, 0, 0, beta, 0]
    q0, qd0 = num.project(q0 + 1e-3, np.zeros(12), 0.0)
    t_eval = np.linspace(0, 0.5, 11)
    traj = simulate(num, q0, qd0, t_eval)
    axis = np.array([np.sin(beta), 0, np.cos(beta)])
    along = axis @ (traj.q[6:9] - traj.q[6:9, :1])
    np.testing.assert_allclose(along, -0.5 * G * np.cos(beta) * t_eval ** 2, atol=1e-9)


def _driven_system():
    """Every joint and driver type on generic bodies, for the Qd identity."""
    a = RigidBody("a", 1.0, (0.1, 0.2, 0.3))
    b = RigidBody("b", 2.0, (0.2, 0.2, 0.1))
    c = RigidBody("c", 5.0, (0.5, 0.4, 0.3))
    s = System([a, b, c])
    s.planar_contact(a, 0.1, 0.0, 0.3, group="contact")
    s.spherical(a, (-0.1, 0, 0.1), b, (0, 0, -0.2), group="ball")
    s.prismatic(b, c, (0, 0, 1), group="slider")
    s.drive_coordinate(b, "phi", CosineLaw(0.0, 0.7, 1.0), group="roll")
    s.drive_coordinate(b, "theta", FourierLaw(0.1, (0.2, -0.05), (0.1, 0.03), 0.8), group="pitch")
    s.drive_distance(a, (0, 0, 0), c, (0, 0, 0), LinearLaw(0.5, 0.9, 1.0), group="extension")
    s.drive_height_on_incline(a, 0.05, 0.3, group="track")
    return s


def test_Qd_equals_second_time_derivative_of_C_along_any_path():
    """C'' = Cq q'' - Qd for an arbitrary smooth q(t), by finite differences of C(q(t), t)."""
    s = _driven_system()
    # a line turning in time, so that Cq itself depends on t (the 2 Cqt q' term)
    Ra = s.body("a").R
    s.constraint(Ra[0] * ca.cos(2 * s.t) + Ra[1] * ca.sin(2 * s.t) - 0.2, "turning_line")
    fC = ca.Function("C", [s.q, s.t], [s.C()])
    fJ = ca.Function("J", [s.q, s.qd, s.t], [s.Cq(), s.Qd()])
    rng = np.random.default_rng(3)
    a0, a1, a2, w = (rng.normal(size=s.n) for _ in range(4))

    def path(t):
        return a0 + a1 * t + 0.3 * a2 * np.sin(w * t), a1 + 0.3 * a2 * w * np.cos(w * t), \
            -0.3 * a2 * w ** 2 * np.sin(w * t)

    for t in (0.1, 0.45, 0.8):
        h = 1e-4
        Cdd_fd = (np.array(fC(path(t + h)[0], t + h)) - 2 * np.array(fC(path(t)[0], t))
                  + np.array(fC(path(t - h)[0], t - h))).ravel() / h ** 2
        q, qd, qdd = path(t)
        Cq, Qd = (np.array(x) for x in fJ(q, qd, t))
        np.testing.assert_allclose(Cq @ qdd - Qd.ravel(), Cdd_fd,
                                   atol=2e-5 * (1 + np.abs(Cdd_fd).max()))


def test_drivers_are_rheonomic_and_joints_are_not():
    s = _driven_system()
    rheo = {c.group for c in s.constraints if c.rheonomic}
    assert rheo == {"roll", "pitch", "extension"}
    assert s.m == 4 + 3 + 5 + 1 + 1 + 1 + 1


def test_cosine_law_has_zero_rate_at_both_ends_and_fourier_form_agrees():
    t = ca.SX.sym("t")
    law = CosineLaw(0.5, 0.9, 0.8)
    rate = ca.Function("r", [t], [ca.jacobian(law(t), t)])
    assert abs(float(rate(0.0))) < 1e-14 and abs(float(rate(0.8))) < 1e-14
    assert law(0.0) == pytest.approx(0.5) and law(0.8) == pytest.approx(0.9)
    fourier = FourierLaw.half_cosine(0.5, 0.9, 0.8)
    for tv in np.linspace(0, 0.8, 9):
        assert fourier(tv) == pytest.approx(law(tv), abs=1e-14)
    lin = LinearLaw(-1.0, 1.0, 2.0)
    assert lin(1.0) == pytest.approx(0.0)
    assert ConstantLaw(0.3)(5.0) == pytest.approx(0.3)
