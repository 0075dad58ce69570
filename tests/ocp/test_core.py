"""The engine's common core (ocp/core.py): the one-phase and the multi-phase NLP answer the same
calls — constants, same-structure test, solver cache, the envelope sensitivity — through one
implementation."""

import casadi as ca
import numpy as np
import pytest

from ski_ocp.errors import InputError
from ski_ocp.ocp import LGR, OCP, CollocationNLP
from ski_ocp.ocp.core import TranscribedNLP
from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseOCP
from ski_ocp.ocp.sensitivity import envelope_sensitivity


def ballistic(name="flight", gravity_factor=False):
    """A point launched at speed v0 (a constant) and angle theta (a parameter), maximising
    range over level ground; drag-free, so the optimum is 45 degrees. ``gravity_factor``: g
    times a constant ``g_factor`` of value 1."""
    ocp = OCP(name=name)
    x, y = ocp.state("x"), ocp.state("y")
    vx, vy = ocp.state("vx"), ocp.state("vy")
    th = ocp.parameter("theta", lb=0.1, ub=1.5, init=0.6)
    v0 = ocp.constant("v0", value=10.0)
    g = ocp.constant("g", value=9.81)
    if gravity_factor:
        g = g * ocp.constant("g_factor", value=1.0)
    ocp.set_der(x, vx)
    ocp.set_der(y, vy)
    ocp.set_der(vx, 0.0 * vx)
    ocp.set_der(vy, -g + 0.0 * vy)
    ocp.free_time(0.1, 20.0, init=1.0)
    ocp.initial_state(x, 0.0)
    ocp.initial_state(y, 0.0)
    ocp.subject_to_initial(vx - v0 * ca.cos(th), 0.0, 0.0)
    ocp.subject_to_initial(vy - v0 * ca.sin(th), 0.0, 0.0)
    ocp.subject_to_final(y, 0.0, 0.0)
    ocp.minimize_mayer(-x, name="range")
    return ocp


def single(intervals=6):
    return CollocationNLP(ballistic(), LGR(3), intervals)


def multi(intervals=6):
    mp = MultiPhaseOCP()
    mp.add_phase("flight", ballistic(), LGR(3), intervals)
    return MultiPhaseNLP(mp)


MAKERS = {"single": single, "multi": multi}


@pytest.mark.parametrize("kind", MAKERS)
def test_both_nlps_are_the_one_core(kind):
    assert isinstance(MAKERS[kind](), TranscribedNLP)


@pytest.mark.parametrize("kind", MAKERS)
def test_the_constant_vector_puts_named_values_in_place_and_refuses_unknown_names(kind):
    nlp = MAKERS[kind]()
    assert nlp.n_constants == 2
    c = nlp.constant_vector({"g": 1.62})
    assert c[nlp.constant_slices["g"]] == pytest.approx(1.62)
    assert c[nlp.constant_slices["v0"]] == pytest.approx(10.0)
    assert nlp.constant_vector()[nlp.constant_slices["g"]] == pytest.approx(9.81)
    back = nlp.constants_by_name(c)
    assert set(back) == {"v0", "g"} and back["g"] == pytest.approx(1.62)
    with pytest.raises(InputError, match="not a declared constant"):
        nlp.constant_vector({"rho": 1.2})


@pytest.mark.parametrize("kind", MAKERS)
def test_same_structure_holds_for_the_same_meshes_and_fails_for_another_mesh(kind):
    a, b, c = MAKERS[kind](6), MAKERS[kind](6), MAKERS[kind](7)
    assert a.same_structure(a) and a.same_structure(b)
    assert not a.same_structure(c)
    other = MAKERS["multi" if kind == "single" else "single"](6)
    assert not a.same_structure(other)


@pytest.mark.parametrize("kind", MAKERS)
def test_a_solve_at_other_constants_moves_the_optimum_as_the_physics_says(kind):
    """Range v0^2 / g at 45 degrees, on the Moon's gravity as on the Earth's."""
    nlp = MAKERS[kind]()
    for g in (9.81, 1.62):
        sol = nlp.solve(constants={"g": g}, solver_options={"tol": 1e-10})
        assert sol.success
        assert -sol.objective == pytest.approx(100.0 / g, rel=1e-6)
        assert sol.parameters["theta"] == pytest.approx(np.pi / 4, abs=1e-6)


@pytest.mark.parametrize("kind", MAKERS)
def test_the_solver_is_built_once_per_options_and_a_progress_solver_never_cached(kind):
    nlp = MAKERS[kind]()
    opts = {"print_level": 0, "sb": "yes"}
    assert nlp.solver(opts) is nlp.solver(dict(opts))
    assert nlp.solver(opts) is not nlp.solver({**opts, "tol": 1e-6})
    seen = []
    shown = nlp.solver(opts, callback=lambda *a: seen.append(a))
    assert shown is not nlp.solver(opts)


@pytest.mark.parametrize("kind", MAKERS)
def test_the_progress_callback_reports_against_the_solve_constants(kind):
    """inf_pr at the last iteration is the converged violation at the constants solved with
    (the callback is given them, not the declared ones)."""
    nlp = MAKERS[kind]()
    seen = []
    sol = nlp.solve(constants={"g": 1.62}, solver_options={"tol": 1e-10},
                    callback=lambda *a: seen.append(a))
    assert sol.success and seen
    it, f, inf_pr, inf_du = seen[-1]
    assert f == pytest.approx(sol.objective, rel=1e-9)
    assert inf_pr < 1e-8 and inf_du < 1e-6


@pytest.mark.parametrize("kind", MAKERS)
def test_the_envelope_sensitivity_is_the_optimal_ranges_derivative_along_each_constant(kind):
    """J* = -v0^2 / g at 45 degrees: dJ*/dv0 = -2 v0 / g (v0 enters through a constraint row,
    the multiplier's share) and dJ*/dg = v0^2 / g^2 (g through the dynamics)."""
    nlp = MAKERS[kind]()
    sol = nlp.solve(solver_options={"tol": 1e-10})
    sens = envelope_sensitivity(sol)
    assert set(sens) == {"v0", "g"}
    assert sens["v0"][0] == pytest.approx(-2.0 * 10.0 / 9.81, rel=1e-6)
    assert sens["g"][0] == pytest.approx(100.0 / 9.81 ** 2, rel=1e-6)


def test_casadis_own_lam_p_is_the_negative_of_the_envelope_sensitivity():
    """The sign convention: nlpsol's ``lam_p`` (computed here on the same NLP) is -dJ*/dc."""
    nlp = single()
    sol = nlp.solve(solver_options={"tol": 1e-10})
    solver = ca.nlpsol("lam_p", "ipopt", nlp.symbolic,
                       {"calc_lam_p": True, "print_time": False,
                        "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-10}})
    res = solver(x0=sol.scaled_unknowns, lbx=nlp.lbw, ubx=nlp.ubw, lbg=nlp.lbg, ubg=nlp.ubg,
                 p=sol.constant_values)
    lam_p = np.array(res["lam_p"]).ravel()
    grad = nlp.lagrangian_constant_gradient(sol.scaled_unknowns, sol.multipliers["lam_g"],
                                            sol.constant_values)
    assert np.allclose(lam_p, -grad, rtol=1e-5, atol=1e-8)
    assert grad[nlp.constant_slices["v0"]][0] < 0      # a faster launch: a lower objective


def test_the_envelope_sensitivity_refuses_a_failed_solve():
    sol = single().solve(solver_options={"max_iter": 1})
    assert not sol.success
    with pytest.raises(ValueError, match="converged"):
        envelope_sensitivity(sol)


def test_the_envelope_sensitivity_on_a_twin_nlp_differentiates_along_its_extra_constant():
    """Solved without ``g_factor``, evaluated on the twin with it: dJ*/d(g_factor) = g dJ*/dg
    = v0^2 / g; a twin of other unknowns is refused."""
    nlp = single()
    sol = nlp.solve(solver_options={"tol": 1e-10})
    twin = CollocationNLP(ballistic(gravity_factor=True), LGR(3), 6)
    sens = envelope_sensitivity(sol, twin)
    assert sens["g_factor"][0] == pytest.approx(100.0 / 9.81, rel=1e-6)
    assert sens["g"][0] == pytest.approx(envelope_sensitivity(sol)["g"][0], rel=1e-12)
    with pytest.raises(ValueError, match="unknowns and rows"):
        envelope_sensitivity(sol, single(7))
