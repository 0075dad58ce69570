"""DAE collocation (ski_ocp/ocp/dae.py) reproduces constrained motions with known answers.

Two rheonomic systems with closed-form solutions:

- a point mass on a wire through the origin turning at constant rate w in a horizontal
  plane, ``C = -x sin(wt) + y cos(wt)``: r(t) = r0 cosh(wt) + (r0'/w) sinh(wt), and the wire
  pushes with the Coriolis force 2 m w r', i.e. ``lam = -2 m w r'``;
- a pendulum without gravity whose length is pulled out at constant rate,
  ``C = x^2 + y^2 - L(t)^2``, L = L0 + c t: the angular momentum h = L^2 th' is conserved, so
  th(t) = th0 + (h/c)(1/L0 - 1/L(t)), and the tension m h^2 / L^3 gives lam = m h^2 / (2 L^4).
"""

import casadi as ca
import numpy as np
import pytest

from ski_ocp.errors import InputError
from ski_ocp.ocp import LGR, OCP, CollocationNLP, HermiteSimpson
from ski_ocp.ocp.dae import (
    MultibodyDAE,
    acceleration_terms,
    add_multibody_dynamics,
    check_transcription,
    constraint_drift,
    quadrature,
)

TIGHT = {"tol": 1e-12}


def rotating_wire(m=1.5, w=2.0):
    q, qd, t, lam = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("t"), ca.SX.sym("lam", 1)
    C = -q[0] * ca.sin(w * t) + q[1] * ca.cos(w * t)
    return MultibodyDAE(q, qd, t, lam, m * ca.SX.eye(2), ca.SX.zeros(2), C, ["wire"])


def wire_exact(t, r0, rd0, m=1.5, w=2.0):
    r = r0 * np.cosh(w * t) + rd0 / w * np.sinh(w * t)
    rd = r0 * w * np.sinh(w * t) + rd0 * np.cosh(w * t)
    return r * np.cos(w * t), r * np.sin(w * t), -2 * m * w * rd


def growing_pendulum(m=2.0, L0=1.0, c=0.5):
    q, qd, t, lam = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("t"), ca.SX.sym("lam", 1)
    C = q[0] ** 2 + q[1] ** 2 - (L0 + c * t) ** 2
    return MultibodyDAE(q, qd, t, lam, m * ca.SX.eye(2), ca.SX.zeros(2), C, ["length"])


def nodes_of(sol):
    s = len(sol.transcription.state_points)
    return np.arange(0, sol.t.size, s)


def solve_ivp_ocp(dae, q0, v0, T, method, intervals, **kw):
    """The DAE as a feasibility problem: no control, fixed initial state."""
    ocp = OCP()
    ocp.fixed_time(T)
    mv = add_multibody_dynamics(ocp, dae, method, **kw)
    ocp.initial_state(mv.q, q0)
    ocp.initial_state(mv.v, v0)
    ocp.minimize_mayer(0 * mv.q[0], name="none")
    sol = CollocationNLP(ocp, LGR(3), intervals).solve(solver_options=TIGHT)
    assert sol.success, sol.status
    return sol, mv


def pendulum_case(method, intervals=20, T=2.0, m=2.0, L0=1.0, c=0.5, th0=0.3, w0=1.5):
    r0 = L0 * np.array([np.cos(th0), np.sin(th0)])
    v0 = c * r0 / L0 + L0 * w0 * np.array([-np.sin(th0), np.cos(th0)])
    sol, mv = solve_ivp_ocp(growing_pendulum(m, L0, c), r0, v0, T, method, intervals)
    h = L0 ** 2 * w0
    t = sol.t
    L = L0 + c * t
    th = th0 + h / c * (1 / L0 - 1 / L)
    exact = np.column_stack([L * np.cos(th), L * np.sin(th)])
    return sol, mv, exact, m * h ** 2 / (2 * L ** 4)


@pytest.mark.parametrize("method", ["drift-free", "baumgarte"])
def test_growing_pendulum_follows_conserved_angular_momentum(method):
    sol, mv, exact, lam_exact = pendulum_case(method)
    q = sol.states["q"]
    nodes = nodes_of(sol)
    # mesh nodes carry the Radau superconvergence, interior points the stage order
    assert np.max(np.abs(q[nodes] - exact[nodes])) < 2e-7
    assert np.max(np.abs(q - exact)) < 5e-6
    # the multiplier is the tension (index-2/3 variable: lower order than the states)
    assert np.max(np.abs(sol.algebraics["lam"][1:] - lam_exact[1:])) < 1e-3 * np.max(lam_exact)


def test_drift_free_form_keeps_both_constraint_levels_at_every_node():
    sol, mv, _, _ = pendulum_case("drift-free")
    drift = constraint_drift(sol, mv)
    assert drift.max_position_at_nodes <= 1e-10
    assert drift.max_velocity_at_nodes <= 1e-10
    # and at every collocation point, where the rows are imposed
    assert drift.max_position <= 1e-10 and drift.max_velocity <= 1e-10
    # the velocity-correction slack measures the collocation error: small, not zero
    assert 0 < np.max(np.abs(sol.algebraics["gamma"])) < 1e-4


def test_baumgarte_form_drifts_at_collocation_error_size_reported_beside():
    free, mvf, _, _ = pendulum_case("drift-free")
    baum, mvb, _, _ = pendulum_case("baumgarte")
    d_free, d_baum = constraint_drift(free, mvf), constraint_drift(baum, mvb)
    print(f"node drift, position/velocity: drift-free {d_free.max_position_at_nodes:.1e}/"
          f"{d_free.max_velocity_at_nodes:.1e}, Baumgarte {d_baum.max_position_at_nodes:.1e}/"
          f"{d_baum.max_velocity_at_nodes:.1e}")
    assert d_baum.max_position_at_nodes > 100 * max(d_free.max_position_at_nodes, 1e-16)
    assert d_baum.max_position_at_nodes < 1e-5


def test_drift_free_converges_at_the_radau_order():
    errors = []
    for n in (8, 16):
        sol, _, exact, _ = pendulum_case("drift-free", intervals=n)
        errors.append(np.max(np.abs(sol.states["q"][-1] - exact[-1])))
    # LGR(3) mesh-point states: h^5 for ODEs; index-2 Radau IIA keeps at least h^3
    assert errors[0] / errors[1] > 2 ** 3


@pytest.mark.parametrize("method", ["drift-free", "baumgarte"])
def test_bead_on_rotating_wire_reproduces_cosh_motion_and_coriolis_reaction(method):
    m, w, r0, rd0, T = 1.5, 2.0, 0.4, 0.1, 1.2
    sol, mv = solve_ivp_ocp(rotating_wire(m, w), [r0, 0.0], [rd0, r0 * w], T, method, 20)
    x, y, lam = wire_exact(sol.t, r0, rd0, m, w)
    q = sol.states["q"]
    nodes = nodes_of(sol)
    assert (np.max(np.abs(q[nodes, 0] - x[nodes])) < 3e-7
            and np.max(np.abs(q[nodes, 1] - y[nodes])) < 3e-7)
    assert np.max(np.abs(q[:, 0] - x)) < 5e-6 and np.max(np.abs(q[:, 1] - y)) < 5e-6
    assert np.max(np.abs(sol.algebraics["lam"][1:] - lam[1:])) < 1e-4 * np.max(np.abs(lam))


def test_energy_input_of_the_wire_drive_equals_kinetic_energy_gain():
    """The turning wire does work lam Ct on the bead; by quadrature it equals Delta T."""
    m, w, r0, rd0, T = 1.5, 2.0, 0.4, 0.1, 1.2
    dae = rotating_wire(m, w)
    sol, mv = solve_ivp_ocp(dae, [r0, 0.0], [rd0, r0 * w], T, "drift-free", 20)
    power = ca.Function("P", [dae.q, dae.qd, dae.t, dae.lam], [dae.lam * dae.Ct])
    P = np.array(power.map(sol.t.size)(sol.states["q"].T, sol.states["v"].T, sol.t[None, :],
                                       sol.algebraics["lam"][None, :])).ravel()
    v = sol.states["v"]
    dT = 0.5 * m * (np.sum(v[-1] ** 2) - np.sum(v[0] ** 2))
    assert quadrature(sol, P) == pytest.approx(dT, rel=1e-6)


def test_acceleration_terms_match_the_second_time_derivative_of_the_constraint():
    dae = growing_pendulum()
    q, qd, t = dae.q, dae.qd, dae.t
    qdd = ca.SX.sym("qdd", 2)
    # C'' along a path, by the chain rule on the stacked state (q, qd, t)
    Cdot = dae.Cdot
    Cddot = (ca.mtimes(ca.jacobian(Cdot, q), qd) + ca.mtimes(ca.jacobian(Cdot, qd), qdd)
             + ca.jacobian(Cdot, t))
    f = ca.Function("f", [q, qd, qdd, t], [Cddot, ca.mtimes(dae.Cq, qdd) - dae.Qd])
    rng = np.random.default_rng(3)
    for _ in range(3):
        a, b = f(rng.normal(size=2), rng.normal(size=2), rng.normal(size=2), rng.uniform())
        assert float(a) == pytest.approx(float(b), abs=1e-12)
    # and agree with the multibody layer's own Qd (an independent derivation)
    from ski_ocp.mechanics.multibody3d import RigidBody, System
    sys3 = System([RigidBody("b", 1.0, (1.0, 1.0, 1.0))])
    sys3.drive_distance("b", (0.2, 0.0, 0.1), "b", (0.0, 0.0, 0.0), lambda tt: 0.3 + tt ** 2)
    sys3.constraint(sys3.q[0] * ca.sin(sys3.t) + sys3.q[4] ** 2, "mixed")
    _, _, _, Qd = acceleration_terms(sys3.C(), sys3.q, sys3.qd, sys3.t)
    g = ca.Function("g", [sys3.q, sys3.qd, sys3.t], [Qd - sys3.Qd()])
    assert np.max(np.abs(np.array(g(rng.normal(size=6), rng.normal(size=6), 0.7)))) < 1e-12


def test_drift_free_form_refuses_a_transcription_with_a_point_at_the_interval_start():
    with pytest.raises(InputError, match="LGR"):
        check_transcription("drift-free", HermiteSimpson())
    check_transcription("baumgarte", HermiteSimpson())
    check_transcription("drift-free", LGR(3))


def test_unknown_dae_method_is_an_input_error():
    with pytest.raises(InputError):
        add_multibody_dynamics(OCP(), growing_pendulum(), "index-3")
