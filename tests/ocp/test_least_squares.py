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


def _two_rate_nlp(times):
    """x' = -(k1 + k2) x: the data determine the sum of the rates, not each."""
    ocp = OCP()
    x = ocp.state("x", init=1.0)
    k1 = ocp.parameter("k1", lb=0.0, ub=10.0, init=0.5)
    k2 = ocp.parameter("k2", lb=0.0, ub=10.0, init=0.7)
    c = ocp.parameter("c", lb=-10.0, ub=10.0, init=0.0)
    ocp.set_der(x, -(k1 + k2) * x + c)
    ocp.fixed_time(float(times[-1]))
    return CollocationNLP(ocp, LGR(5), intervals=times / times[-1])


def test_parameters_the_data_cannot_separate_get_no_standard_error_and_a_note():
    t = np.linspace(0.0, 2.0, 21)
    sigma = 0.05
    y = 2.0 * np.exp(-1.3 * t) + 0.2 + sigma * np.random.default_rng(3).standard_normal(t.size)
    fit = NodeLeastSquares(_two_rate_nlp(t), ["x"], t, y, [sigma])
    sol = fit.solve(solver_options={"tol": 1e-10})
    assert sol.success
    report = fit.parameter_std_error_report(sol)
    assert report.std_errors["k1"] is None and report.std_errors["k2"] is None
    assert sum("k1 cannot be estimated" in n for n in report.notes) == 1
    assert sum("k2 cannot be estimated" in n for n in report.notes) == 1
    # the offset is separable: its error is finite and equals the one of the model with the
    # single rate k = k1 + k2, whose Gauss-Newton matrix is regular
    ocp = OCP()
    x = ocp.state("x", init=1.0)
    k = ocp.parameter("k", lb=0.0, ub=20.0, init=1.2)
    c = ocp.parameter("c", lb=-10.0, ub=10.0, init=0.0)
    ocp.set_der(x, -k * x + c)
    ocp.fixed_time(2.0)
    single = NodeLeastSquares(CollocationNLP(ocp, LGR(5), intervals=t / 2.0), ["x"], t, y,
                              [sigma])
    sol1 = single.solve(solver_options={"tol": 1e-10})
    se1 = single.parameter_std_errors(sol1)
    assert abs(sol1.parameters["k"] - (sol.parameters["k1"] + sol.parameters["k2"])) < 1e-6
    assert abs(report.std_errors["c"] / se1["c"] - 1) < 1e-4


def test_a_parameter_at_its_bound_is_named_and_gets_no_standard_error():
    t = np.linspace(0.0, 2.0, 21)
    ocp = OCP()
    x = ocp.state("x", init=1.0)
    k = ocp.parameter("k", lb=0.0, ub=1.0, init=0.5)     # the data's rate, 1.3, is beyond it
    ocp.set_der(x, -k * x)
    ocp.fixed_time(2.0)
    fit = NodeLeastSquares(CollocationNLP(ocp, LGR(5), intervals=t / 2.0), ["x"], t,
                           2.0 * np.exp(-1.3 * t), [0.01])
    sol = fit.solve(solver_options={"tol": 1e-10})
    assert sol.success and abs(sol.parameters["k"] - 1.0) < 1e-6
    report = fit.parameter_std_error_report(sol)
    assert report.std_errors["k"] is None
    assert any(b["name"] == "k" and b["bound"] == "upper" and b["value"] == 1.0
               for b in report.active_bounds)
    assert any("k is at a bound" in n for n in report.notes)


def test_a_control_riding_its_bound_is_named_with_its_time_span():
    # x' = u with |u| <= 1 tracking a ramp of slope 2 over the first second, flat after:
    # u sits at its upper bound while the data climb, and the rate parameter of the decay
    # term keeps its standard error
    t = np.linspace(0.0, 2.0, 21)
    ocp = OCP()
    x = ocp.state("x")
    v = ocp.state("v")
    u = ocp.control("u", lb=-1.0, ub=1.0)
    k = ocp.parameter("k", lb=0.0, ub=10.0, init=0.5)
    ocp.set_der(x, u)
    ocp.set_der(v, -k * v)
    ocp.fixed_time(2.0)
    nlp = CollocationNLP(ocp, LGR(3), intervals=t / 2.0)
    data = np.column_stack([np.minimum(2.0 * t, 2.0), 3.0 * np.exp(-0.8 * t)])
    fit = NodeLeastSquares(nlp, ["x", "v"], t, data, [0.01, 0.01])
    sol = fit.solve(solver_options={"tol": 1e-10})
    assert sol.success
    report = fit.parameter_std_error_report(sol)
    (ride,) = [b for b in report.active_bounds if b["name"] == "u"]
    assert ride["bound"] == "upper" and ride["value"] == 1.0
    assert ride["t_first"] < 0.2 and ride["t_last"] > 0.8
    assert report.std_errors["k"] is not None and 0 < report.std_errors["k"] < 0.01


def _riding_fit(t, data):
    ocp = OCP()
    T = ocp.state("T", lb=-1.0, ub=1.0)
    r = ocp.control("r")
    v = ocp.state("v")
    k = ocp.parameter("k", lb=0.0, ub=10.0, init=0.5)
    ocp.set_der(T, r)
    ocp.set_der(v, -k * v + T)
    ocp.minimize_lagrange(1e-6 * r ** 2, name="rate")
    ocp.fixed_time(2.0)
    nlp = CollocationNLP(ocp, LGR(3), intervals=t / 2.0)
    fit = NodeLeastSquares(nlp, ["T", "v"], t, data, [0.05, 0.05], weight=1.0 / data.size)
    return fit, fit.solve(solver_options={"tol": 1e-10})


def test_a_state_riding_its_bound_over_whole_intervals_still_gives_standard_errors():
    # the smooth-torque tracking's structure: a bounded state T driven by its rate r, which is
    # penalised; T sits at its bound at every point of several intervals, which fixes r once
    # per point (dependent active rows: the plain KKT factorisation was exactly singular)
    t = np.linspace(0.0, 2.0, 21)
    truth_T = np.minimum(3.0 * t, 2.0)
    truth_v = 3.0 * np.exp(-0.8 * t) + (1.0 - np.exp(-0.8 * t)) / 0.8   # v' = -0.8 v + 1
    estimates, errors = [], []
    for seed in range(25):
        noise = 0.05 * np.random.default_rng(seed).standard_normal((t.size, 2))
        fit, sol = _riding_fit(t, np.column_stack([truth_T, truth_v]) + noise)
        assert sol.success
        report = fit.parameter_std_error_report(sol)
        assert report.dependent_rows > 0 and not report.regularised
        (ride,) = [b for b in report.active_bounds if b["name"] == "T"]
        assert ride["bound"] == "upper" and ride["value"] == 1.0 and ride["t_last"] == 2.0
        estimates.append(sol.parameters["k"])
        errors.append(report.std_errors["k"])
    # the Gauss-Newton error of the reduced problem matches the spread over noise seeds
    # (25 seeds: the sample standard deviation is within about +-30 % of the true one)
    assert 0.65 < np.std(estimates, ddof=1) / np.mean(errors) < 1.5
