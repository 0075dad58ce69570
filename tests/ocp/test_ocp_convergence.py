"""Empirical order of accuracy of each transcription as the mesh is refined.

Problem (smooth, nonlinear): pendulum th'' = -sin th from th(0) = 0 with the initial rate a
static parameter w0 chosen so that th(T) = 1 (T = 1.5), objective int_0^T th^2 dt. The
reference comes from shooting with scipy's DOP853 at rtol 1e-13, independently of ski_ocp.
"""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ski_ocp.ocp import LGR, OCP, HermiteSimpson, Trapezoidal, solve

T, TH_END = 1.5, 1.0


def _shoot(w0):
    rhs = lambda t, y: [y[1], -np.sin(y[0]), y[0] ** 2]  # noqa: E731
    return solve_ivp(rhs, (0, T), [0.0, w0, 0.0], method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]


W0_REF = brentq(lambda w: _shoot(w)[0] - TH_END, 0.1, 3.0, xtol=1e-15)
J_REF = _shoot(W0_REF)[2]


def pendulum():
    ocp = OCP()
    th = ocp.state("th", kind="angle")
    om = ocp.state("om", kind="velocity")
    w0 = ocp.parameter("w0", lb=0, ub=5, init=1.0)
    ocp.set_der(th, om)
    ocp.set_der(om, -ca.sin(th))
    ocp.fixed_time(T)
    ocp.initial_state(th, 0.0)
    ocp.initial_state(om, w0)
    ocp.subject_to_final(th, TH_END, TH_END)
    ocp.minimize_lagrange(th ** 2, name="th2")
    return ocp


def orders(tr, meshes):
    err_w, err_J = [], []
    for N in meshes:
        sol = solve(pendulum(), tr, intervals=N, solver_options={"tol": 1e-14})
        assert sol.success, sol.status
        err_w.append(abs(sol.parameters["w0"] - W0_REF))
        err_J.append(abs(sol.objective - J_REF))
    ratio = meshes[1] / meshes[0]
    return (np.log(np.array(err_w[:-1]) / err_w[1:]) / np.log(ratio),
            np.log(np.array(err_J[:-1]) / err_J[1:]) / np.log(ratio), err_w, err_J)


@pytest.mark.parametrize("tr, meshes, expected", [
    (Trapezoidal(), (8, 16, 32, 64), 2),
    (HermiteSimpson(), (4, 8, 16, 32), 4),
    (LGR(1), (8, 16, 32, 64), 1),
    (LGR(2), (4, 8, 16, 32), 3),
    (LGR(3), (2, 4, 8, 16), 5),
    (LGR(4), (2, 4, 8), 7),
], ids=lambda x: repr(x) if not isinstance(x, (tuple, int)) else str(x))
def test_error_decays_at_the_theoretical_order(tr, meshes, expected):
    ow, oJ, ew, eJ = orders(tr, meshes)
    # the parameter is fixed by the final state: its error shows the mesh-point order cleanly
    assert np.all(np.diff(ew) < 0), ew
    assert expected - 0.6 < ow[-1] < expected + 1.0, (ow, ew)
    # the objective error mixes state and quadrature errors of either sign (pairwise orders
    # wander), so check its order over the whole range of meshes, loosely
    overall = np.log(eJ[0] / eJ[-1]) / np.log(meshes[-1] / meshes[0])
    assert overall > expected - 0.6, (oJ, eJ)


def test_high_degree_lgr_is_accurate_on_one_coarse_mesh():
    sol = solve(pendulum(), LGR(9), intervals=2, solver_options={"tol": 1e-14})
    assert abs(sol.parameters["w0"] - W0_REF) < 1e-10
