"""Each transcription solves textbook optimal-control problems with known optima."""

import numpy as np
import pytest
from scipy.optimize import brentq

from ski_ocp.ocp import LGR, OCP, HermiteSimpson, Trapezoidal, solve
from ski_ocp.ocp.examples import brachistochrone

G = 9.81
TRANSCRIPTIONS = [LGR(3), LGR(3, controls="linear"), HermiteSimpson(), HermiteSimpson("linear"),
                  Trapezoidal(), Trapezoidal("linear")]


def cycloid_time(x_end, y_end):
    """Minimum time along the cycloid x = R(phi - sin phi), y = R(1 - cos phi)."""
    phi = brentq(lambda p: (p - np.sin(p)) / (1 - np.cos(p)) - x_end / y_end, 1e-6,
                 2 * np.pi - 1e-6)
    R = y_end / (1 - np.cos(phi))
    return phi * np.sqrt(R / G)


def double_integrator(T=1.0):
    ocp = OCP()
    x = ocp.state("x", kind="position")
    v = ocp.state("v", kind="velocity")
    u = ocp.control("u")
    ocp.set_der(x, v)
    ocp.set_der(v, u)
    ocp.fixed_time(T)
    ocp.initial_state(x, 0.0)
    ocp.initial_state(v, 0.0)
    return ocp, x, v, u


@pytest.mark.parametrize("tr", TRANSCRIPTIONS, ids=repr)
def test_brachistochrone_reaches_the_cycloid_minimum_time(tr):
    T_exact = cycloid_time(2.0, 1.0)
    sol = solve(brachistochrone(2.0, 1.0, G), tr, intervals=40)
    assert sol.success, sol.status
    assert sol.final_time == pytest.approx(T_exact, rel=2e-4)
    # energy conservation along the optimal path (a check independent of the objective)
    v, y = sol.states["v"], sol.states["y"]
    # (the trapezoidal rule is second order: its energy error is larger)
    assert np.max(np.abs(0.5 * v ** 2 - G * y)) < (1e-2 if tr.name == "trapezoidal" else 1e-3)


def test_lq_double_integrator_matches_analytic_control_6_minus_12t():
    # min int u^2, (0,0) -> (1,0) in T = 1: u* = 6 - 12 t, J* = 12
    for tr in (LGR(3, controls="linear"), HermiteSimpson("linear")):
        ocp, x, v, u = double_integrator()
        ocp.subject_to_final(x, 1.0, 1.0)
        ocp.subject_to_final(v, 0.0, 0.0)
        ocp.minimize_lagrange(u ** 2, name="effort")
        sol = solve(ocp, tr, intervals=10)
        assert sol.success
        # linear control and cubic state are represented exactly by these transcriptions
        assert sol.objective == pytest.approx(12.0, rel=1e-9)
        t = np.linspace(0, 1, 37)
        assert np.allclose(sol.sample("u", t), 6 - 12 * t, atol=1e-7)
        assert np.allclose(sol.sample("x", t), 3 * t ** 2 - 2 * t ** 3, atol=1e-8)


def test_lq_piecewise_constant_control_converges_to_the_continuous_optimum():
    # a piecewise-constant control cannot follow 6 - 12 t: J_N = 12 N^2/(N^2 - 1) exactly
    for tr in (LGR(3), Trapezoidal(), HermiteSimpson()):
        for N in (5, 20):
            ocp, x, v, u = double_integrator()
            ocp.subject_to_final(x, 1.0, 1.0)
            ocp.subject_to_final(v, 0.0, 0.0)
            ocp.minimize_lagrange(u ** 2, name="effort")
            sol = solve(ocp, tr, intervals=N)
            assert sol.objective == pytest.approx(12.0 * N ** 2 / (N ** 2 - 1), rel=1e-8)


@pytest.mark.parametrize("tr", [LGR(3, controls="linear"), HermiteSimpson("linear"),
                                Trapezoidal("linear")], ids=repr)
def test_static_parameter_found_at_its_analytic_optimum(tr):
    # reach (p, 0) at T = 1: min int u^2 = 12 p^2; add 12 (p - 2)^2 -> p* = 1, J* = 24
    ocp, x, v, u = double_integrator()
    p = ocp.parameter("target", lb=-10, ub=10, init=0.3)
    ocp.subject_to_final(x - p, 0.0, 0.0)
    ocp.subject_to_final(v, 0.0, 0.0)
    ocp.minimize_lagrange(u ** 2, name="effort")
    ocp.minimize_mayer(12 * (p - 2) ** 2, name="miss")
    sol = solve(ocp, tr, intervals=20)
    tol = 1e-9 if tr.name != "trapezoidal" else 1e-2
    assert sol.parameters["target"] == pytest.approx(1.0, rel=tol)
    assert sol.objective == pytest.approx(24.0, rel=tol)
    assert sol.objective_terms["effort"] == pytest.approx(12.0, rel=tol)
    assert sol.objective_terms["miss"] == pytest.approx(12.0, rel=tol)


@pytest.mark.parametrize("tr", [LGR(3, controls="linear"), HermiteSimpson("linear"),
                                Trapezoidal("linear"), LGR(3)], ids=repr)
def test_bryson_denham_path_constraint_is_active_and_optimum_is_4_over_9l(tr):
    # x(0)=0, v(0)=1 -> x(1)=0, v(1)=-1, x <= l: J* = 4/(9 l) for l <= 1/6 (Bryson & Ho)
    wall = 1.0 / 9.0
    ocp = OCP()
    x = ocp.state("x")
    v = ocp.state("v")
    u = ocp.control("u")
    ocp.set_der(x, v)
    ocp.set_der(v, u)
    ocp.fixed_time(1.0)
    ocp.initial_state(x, 0.0)
    ocp.initial_state(v, 1.0)
    ocp.subject_to_final(x, 0.0, 0.0)
    ocp.subject_to_final(v, -1.0, -1.0)
    ocp.subject_to_path(x, ub=wall, name="wall")
    ocp.minimize_lagrange(0.5 * u ** 2, name="effort")
    sol = solve(ocp, tr, intervals=60)
    assert sol.success
    assert sol.objective == pytest.approx(4.0 / (9.0 * wall), rel=5e-3)
    # active: the state rides the wall over the middle third (1/3 <= t <= 2/3 for wall = 1/9)
    mid = (sol.t > 0.4) & (sol.t < 0.6)
    # (the constraint holds at the collocation points only; between them the discrete optimum
    # stays a little inside the wall)
    assert np.all(np.abs(sol.states["x"][mid] - wall) < 3e-4)
    assert np.max(sol.states["x"]) <= wall + 1e-7


def test_infeasible_problem_returns_unsuccessful_solution_with_status():
    ocp, x, v, u = double_integrator()
    ocp.variables["u"].lb[:] = -1.0
    ocp.variables["u"].ub[:] = 1.0
    ocp.subject_to_final(x, 10.0, 10.0)   # at most 0.25 m reachable in 1 s with |u| <= 1
    ocp.minimize_lagrange(u ** 2)
    sol = solve(ocp, LGR(2), intervals=10, solver_options={"max_iter": 200})
    assert sol.success is False
    assert isinstance(sol.status, str) and sol.status
    assert sol.constraint_violation > 1.0
