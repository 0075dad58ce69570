"""NodeLeastSquares: fitting a parameter of an ODE to samples at mesh breakpoints."""

import numpy as np
import pytest

from ski_ocp.errors import InputError
from ski_ocp.ocp import LGR
from ski_ocp.ocp.least_squares import NodeLeastSquares
from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.ocp.statement import OCP


def _decay_nlp(times):
    """x' = -k x, x(0) free, k a parameter; mesh breakpoints at the sample times."""
    ocp = OCP()
    x = ocp.state("x", init=1.0)
    k = ocp.parameter("k", lb=0.0, ub=10.0, init=0.5)
    ocp.set_der(x, -k * x)
    ocp.fixed_time(float(times[-1]))
    return CollocationNLP(ocp, LGR(5), intervals=times / times[-1])


def test_noise_free_samples_give_the_true_parameter_and_initial_state():
    t = np.linspace(0.0, 2.0, 21)
    fit = NodeLeastSquares(_decay_nlp(t), ["x"], t, 2.0 * np.exp(-1.3 * t), [0.01])
    sol = fit.solve(solver_options={"tol": 1e-12})
    assert sol.success
    assert abs(sol.parameters["k"] - 1.3) < 1e-7
    assert abs(sol.states["x"][0] - 2.0) < 1e-7
    assert np.max(np.abs(fit.residuals(sol))) < 1e-5


def test_standard_error_matches_the_spread_over_noise_seeds():
    t = np.linspace(0.0, 2.0, 21)
    nlp = _decay_nlp(t)
    sigma = 0.05
    estimates, errors = [], []
    for seed in range(40):
        y = 2.0 * np.exp(-1.3 * t) + sigma * np.random.default_rng(seed).standard_normal(t.size)
        fit = NodeLeastSquares(nlp, ["x"], t, y, [sigma])
        sol = fit.solve(solver_options={"tol": 1e-10})
        estimates.append(sol.parameters["k"])
        errors.append(fit.parameter_std_errors(sol)["k"])
    spread = np.std(estimates, ddof=1)
    # 40 seeds: the sample standard deviation is within ~±25 % of the true one (2 sigma)
    assert 0.7 < spread / np.mean(errors) < 1.4


def test_a_sample_time_off_the_mesh_is_rejected():
    t = np.linspace(0.0, 2.0, 21)
    with pytest.raises(InputError, match="not a mesh breakpoint"):
        NodeLeastSquares(_decay_nlp(t), ["x"], t + 0.01, np.ones(t.size), [0.1])


def test_an_unknown_state_is_rejected():
    t = np.linspace(0.0, 2.0, 21)
    with pytest.raises(InputError, match="not a scalar state"):
        NodeLeastSquares(_decay_nlp(t), ["v"], t, np.ones(t.size), [0.1])
