"""Planar n-link chain: the CasADi Lagrangian derivation against independent evaluations and
the conservation laws of a free chain (no aerodynamics)."""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ski_ocp.mechanics.planar_chain import Link, PlanarChain

G = 9.81

# the jumper of Hubbard et al. 1989 (Table 3), plus a fifth "hands" link (their suggested extension)
JUMPER_LINKS = [Link("skis", 1.105, 1.200, 14.24, 3.97), Link("legs", 0.869, 0.543, 17.58, 1.05),
                Link("torso", 0.510, 0.336, 34.68, 2.28), Link("arms", 0.588, 0.311, 6.00, 0.281)]
HANDS = Link("hands", 0.19, 0.09, 0.8, 0.003)


def chain_of(n):
    return PlanarChain((JUMPER_LINKS + [HANDS])[:n], g=G)


# -- independent kinematics, written out by hand in numpy ---------------------------------------
def link_jacobians(links, q):
    """Per link: CM position r_i, its Jacobian J_i = dr_i/dq (2 x nq) and the velocity-product
    acceleration Jdot_i qd (centripetal terms), from P_i = P_{i-1} + l_i e(th_i)."""
    n = len(links)
    th = q[2:]
    out = []
    for i, link in enumerate(links):
        J = np.zeros((2, n + 2))
        J[0, 0] = J[1, 1] = 1.0
        r = q[:2].copy()
        for j in range(i):
            r += links[j].length * np.array([np.cos(th[j]), np.sin(th[j])])
            J[:, 2 + j] = links[j].length * np.array([-np.sin(th[j]), np.cos(th[j])])
        r += link.com_distance * np.array([np.cos(th[i]), np.sin(th[i])])
        J[:, 2 + i] = link.com_distance * np.array([-np.sin(th[i]), np.cos(th[i])])
        out.append((r, J))
    return out


def centripetal(links, q, qd, i):
    th, w = q[2:], qd[2:]
    a = np.zeros(2)
    for j in range(i):
        a -= links[j].length * w[j] ** 2 * np.array([np.cos(th[j]), np.sin(th[j])])
    a -= links[i].com_distance * w[i] ** 2 * np.array([np.cos(th[i]), np.sin(th[i])])
    return a


def independent_mass_matrix(links, q):
    n = len(links)
    M = np.zeros((n + 2, n + 2))
    for i, (link, (_, J)) in enumerate(zip(links, link_jacobians(links, q))):
        M += link.mass * J.T @ J
        M[2 + i, 2 + i] += link.inertia
    return M


def independent_bias(links, q, qd):
    """Newton-Euler/d'Alembert: sum_i J_i^T m_i (Jdot_i qd + g e_y) projects the link inertial
    and weight forces on the coordinates (Kane's form of M q'' + bias)."""
    b = np.zeros(len(links) + 2)
    for i, (link, (_, J)) in enumerate(zip(links, link_jacobians(links, q))):
        b += J.T @ (link.mass * (centripetal(links, q, qd, i) + np.array([0.0, G])))
    return b


@pytest.mark.parametrize("n", [4, 5])
def test_mass_matrix_matches_link_jacobians_at_random_states(n):
    chain = chain_of(n)
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = rng.uniform(-3, 3, n + 2)
        M = chain.mass_matrix(q)
        np.testing.assert_allclose(M, independent_mass_matrix(chain.links, q), rtol=0,
                                   atol=1e-12)
        assert np.all(np.linalg.eigvalsh(M) > 0)


@pytest.mark.parametrize("n", [4, 5])
def test_bias_matches_newton_euler_at_random_states(n):
    chain = chain_of(n)
    rng = np.random.default_rng(2)
    for _ in range(10):
        q, qd = rng.uniform(-3, 3, n + 2), rng.uniform(-5, 5, n + 2)
        np.testing.assert_allclose(chain.bias(q, qd), independent_bias(chain.links, q, qd),
                                   rtol=1e-12, atol=1e-10)


def test_bias_matches_finite_differences_of_the_lagrangian():
    """bias = Mdot qd - dT/dq + dV/dq with the derivatives taken by central differences of
    the independent mass matrix and of the CM heights."""
    chain = chain_of(4)
    links = chain.links
    rng = np.random.default_rng(3)
    q, qd = rng.uniform(-2, 2, 6), rng.uniform(-3, 3, 6)
    h = 1e-6
    dM = []                                   # dM/dq_k
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        dM.append((independent_mass_matrix(links, q + e)
                   - independent_mass_matrix(links, q - e)) / (2 * h))
    Mdot = sum(dM[k] * qd[k] for k in range(6))
    dT_dq = np.array([0.5 * qd @ dM[k] @ qd for k in range(6)])

    def V(qq):
        return sum(link.mass * G * r[1] for link, (r, _) in zip(links, link_jacobians(links, qq)))
    dV_dq = np.array([(V(q + h * np.eye(6)[k]) - V(q - h * np.eye(6)[k])) / (2 * h)
                      for k in range(6)])
    np.testing.assert_allclose(chain.bias(q, qd), Mdot @ qd - dT_dq + dV_dq, rtol=1e-6,
                               atol=1e-6)


def test_joint_points_follow_the_chain_geometry():
    chain = chain_of(4)
    q = np.array([0.3, -0.2, 0.5, 0.9, 0.4, -2.3])
    P = chain.joint_points(q)
    assert len(P) == 5
    np.testing.assert_allclose(P[0], q[:2])
    for i, link in enumerate(chain.links):
        np.testing.assert_allclose(np.linalg.norm(P[i + 1] - P[i]), link.length)
        np.testing.assert_allclose(np.arctan2(*(P[i + 1] - P[i])[::-1]), q[2 + i])
        r = chain.link_com(q, i + 1)
        np.testing.assert_allclose(r, P[i] + link.com_distance / link.length * (P[i + 1] - P[i]))
    com = sum(lk.mass * chain.link_com(q, i + 1) for i, lk in enumerate(chain.links)) / 72.5
    np.testing.assert_allclose(chain.com(q), com)


def test_generalized_forces_equal_virtual_power_of_the_loads():
    """Q . qd = F . v_P0 + MB th1' + sum_k T_k (th_{k+2}' - th_{k+1}'): a torque of link k+1
    on link k+2 does work on their relative rotation."""
    chain = chain_of(4)
    rng = np.random.default_rng(4)
    q, qd = rng.normal(size=6), rng.normal(size=6)
    F, MB, T = rng.normal(size=2), rng.normal(), rng.normal(size=3)
    Q = chain.generalized_forces(q, F, MB, T)
    w = qd[2:]
    power = F @ qd[:2] + MB * w[0] + sum(T[k] * (w[k + 1] - w[k]) for k in range(3))
    np.testing.assert_allclose(Q @ qd, power, rtol=1e-12)
    # same result from symbolic inputs
    Fs, Ms, Ts = ca.SX.sym("F", 2), ca.SX.sym("M"), ca.SX.sym("T", 3)
    f = ca.Function("Q", [Fs, Ms, Ts], [chain.generalized_forces(ca.SX.sym("q", 6), Fs, Ms, Ts)])
    np.testing.assert_allclose(np.array(f(F, MB, T).full()).ravel(), Q, rtol=1e-14)


def test_symbolic_and_numeric_calls_agree():
    chain = chain_of(4)
    q, qd = ca.MX.sym("q", 6), ca.MX.sym("qd", 6)
    f = ca.Function("f", [q, qd], [chain.angular_momentum_about_com(q, qd),
                                   chain.kinetic_energy(q, qd), chain.com_velocity(q, qd)])
    rng = np.random.default_rng(5)
    qv, qdv = rng.normal(size=6), rng.normal(size=6)
    H, T, v = f(qv, qdv)
    assert float(H) == pytest.approx(chain.angular_momentum_about_com(qv, qdv), rel=1e-13)
    assert float(T) == pytest.approx(chain.kinetic_energy(qv, qdv), rel=1e-13)
    np.testing.assert_allclose(np.array(v.full()).ravel(), chain.com_velocity(qv, qdv))


# -- free flight without aerodynamics ---------------------------------------------------------
def free_flight(chain, torques, t_end=1.0):
    n = chain.n
    q, qd, T = ca.SX.sym("q", n + 2), ca.SX.sym("qd", n + 2), ca.SX.sym("T", n - 1)
    Q = chain.generalized_forces(q, ca.DM.zeros(2), 0, T)
    qdd = ca.solve(chain.mass_matrix(q), Q - chain.bias(q, qd))
    f = ca.Function("f", [ca.vertcat(q, qd), T], [ca.vertcat(qd, qdd)])
    rng = np.random.default_rng(6)
    q0 = np.concatenate([[0.0, 0.0], rng.uniform(-2, 2, n)])
    qd0 = np.concatenate([[20.0, 3.0], rng.uniform(-2, 2, n)])
    sol = solve_ivp(lambda t, x: f(x, torques(t)).full().ravel(), (0, t_end),
                    np.concatenate([q0, qd0]), method="DOP853", rtol=1e-12, atol=1e-12,
                    dense_output=True, t_eval=np.linspace(0, t_end, 41))
    assert sol.success
    return sol, sol.y[: n + 2], sol.y[n + 2:]


def random_torques(n, amplitude=40.0):
    rng = np.random.default_rng(7)
    A, w, p = amplitude * rng.uniform(0.5, 1, n - 1), rng.uniform(3, 12, n - 1), \
        rng.uniform(0, 6, n - 1)
    return lambda t: A * np.sin(w * t + p)


@pytest.mark.parametrize("n", [4, 5])
def test_angular_momentum_about_cm_is_constant_for_arbitrary_joint_torques(n):
    chain = chain_of(n)
    _, Q, QD = free_flight(chain, random_torques(n))
    H = np.array([chain.angular_momentum_about_com(Q[:, k], QD[:, k]) for k in range(Q.shape[1])])
    # joint angles must really move, or the test would prove nothing
    assert np.ptp(Q[3] - Q[2]) > 0.1
    assert np.max(np.abs(H - H[0])) <= 1e-9 * max(1.0, abs(H[0]))


@pytest.mark.parametrize("n", [4, 5])
def test_cm_follows_a_parabola_for_arbitrary_joint_torques(n):
    chain = chain_of(n)
    sol, Q, QD = free_flight(chain, random_torques(n))
    r0, v0 = chain.com(Q[:, 0]), chain.com_velocity(Q[:, 0], QD[:, 0])
    for k, t in enumerate(sol.t):
        expected = r0 + v0 * t + np.array([0.0, -0.5 * G * t ** 2])
        np.testing.assert_allclose(chain.com(Q[:, k]), expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize("n", [4, 5])
def test_energy_is_conserved_with_zero_torques(n):
    chain = chain_of(n)
    _, Q, QD = free_flight(chain, lambda t: np.zeros(n - 1))
    E = np.array([chain.kinetic_energy(Q[:, k], QD[:, k]) + chain.potential_energy(Q[:, k])
                  for k in range(Q.shape[1])])
    assert np.max(np.abs(E - E[0])) <= 1e-9 * abs(E[0])
    # with torques the energy changes (the torques do work), so the check above is not vacuous
    _, Q2, QD2 = free_flight(chain, random_torques(n))
    E2 = chain.kinetic_energy(Q2[:, -1], QD2[:, -1]) + chain.potential_energy(Q2[:, -1])
    assert abs(E2 - E[0]) > 1e-3


def test_five_link_chain_builds_with_the_hands_link():
    chain = chain_of(5)
    assert chain.nq == 7 and len(chain.joint_points(np.zeros(7))) == 6
    assert chain.total_mass == pytest.approx(72.5 + HANDS.mass)
    Q = chain.generalized_forces(np.zeros(7), [0, 0], 1.0, [2.0, 3.0, 4.0, 5.0])
    np.testing.assert_allclose(Q, [0, 0, -1, -1, -1, -1, 5])
