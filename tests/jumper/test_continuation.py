"""Path-following along the take-off constants (ocp/continuation.py on the jumper NLP).

Coarse mesh (20 intervals). The properties: a first-order (tangent) prediction beats the
neighbour itself on a small step; every continued point is the optimum a cold solve finds
(distance, flight time, which constraints are active and on which side); a step too long for
the corrector is shortened and still lands on the cold optimum.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ski_ocp import problems
from ski_ocp.jumper.optimal_flight import OptimalFlight
from ski_ocp.jumper.statements import ipopt_options, takeoff_constants
from ski_ocp.jumper.tables import distance_of
from ski_ocp.ocp.continuation import (
    NEWTON_MAX_ITERATIONS,
    Continuation,
    PrimalDual,
    _tangent_system,
    active_set_of,
    kkt_tangent,
)


@pytest.fixture(scope="module")
def flight(coarse):
    fl = OptimalFlight(problems.load("hubbard1989-optimal", coarse("jumper"))[0])
    sol, _ = fl.solve()
    assert sol.success
    return fl, sol


def _continuation(fl, **kw):
    return Continuation(fl.nlp, ipopt_options(fl.problem), jit=fl.problem.solver.jit, **kw)


def _constants(fl, cont, vx):
    return cont.constants_vector(takeoff_constants(fl.jumper, replace(fl.takeoff, vx=vx)))


def _sign_pattern(sol, tol):
    """Signs of the inequality multipliers (casadi: + upper bound active, - lower) where they
    exceed ``tol``; equality rows and fixed variables are active by definition."""
    m, nlp = sol.multipliers, sol.nlp
    lam_g = m["lam_g"][nlp.lbg != nlp.ubg]
    lam_x = m["lam_x"][nlp.lbw != nlp.ubw]
    return np.sign(np.where(np.abs(lam_g) > tol, lam_g, 0.0)), \
        np.sign(np.where(np.abs(lam_x) > tol, lam_x, 0.0))


def test_tangent_prediction_is_five_times_closer_than_the_neighbour_on_a_small_step(flight):
    fl, sol0 = flight
    cont = _continuation(fl)
    vx = fl.takeoff.vx + 0.01
    c1 = _constants(fl, cont, vx)
    cold, _ = fl.solve(takeoff=replace(fl.takeoff, vx=vx))
    assert cold.success
    start, target = PrimalDual.of(sol0), PrimalDual.of(cold)
    pred, how = cont.predict(start, c1)
    assert how == "tangent"
    assert target.distance(pred) * 5 <= target.distance(start)


def test_the_refined_unpivoted_tangent_solves_the_kkt_system_as_the_pivoted_lu_does(flight):
    # the tangent's LU without pivoting (then refined) against MUMPS' pivoted LU of the same
    # matrix (what the solver falls back to when the refinement does not converge)
    fl, sol0 = flight
    cont = _continuation(fl)
    start = PrimalDual.of(sol0)
    dc = _constants(fl, cont, fl.takeoff.vx + 0.25) - start.c
    system = _tangent_system(fl.nlp, cont._funs())
    refined = kkt_tangent(fl.nlp, start, dc, cont._funs())
    assert system.fallbacks == 0
    system.max_refinements = 0     # the bare factorisation is ~1e-3 accurate: falls back
    try:
        pivoted = kkt_tangent(fl.nlp, start, dc, cont._funs())
    finally:
        system.max_refinements = type(system).max_refinements
    assert system.fallbacks == 1
    dw_r, dw_p = refined[0], pivoted[0]
    assert np.max(np.abs(dw_r)) > 1e-3        # a step that moves the optimum
    assert np.max(np.abs(dw_r - dw_p)) <= 1e-7 * np.max(np.abs(dw_p))
    # the bound multipliers' derivatives follow from stationarity, from either solve
    assert np.max(np.abs(refined[1] - pivoted[1])) <= 1e-6 * (1 + np.max(np.abs(pivoted[1])))


def test_every_continued_point_of_a_sweep_is_the_cold_optimum(flight):
    fl, sol0 = flight
    cont = _continuation(fl)
    prev = sol0
    vxs = [round(fl.takeoff.vx + 0.1 * k, 10) for k in range(1, 9)]      # 8 points
    for vx in vxs:
        sol, rec = cont.step(prev, _constants(fl, cont, vx))
        assert sol is not None and sol.success, rec.notes
        assert rec.method == "ipopt-warm" and rec.prediction_distance is not None
        cold, _ = fl.solve(takeoff=replace(fl.takeoff, vx=vx))
        assert cold.success
        assert distance_of(fl.jumper, fl.hill, sol) == pytest.approx(
            distance_of(fl.jumper, fl.hill, cold), abs=1e-6)
        assert sol.final_time == pytest.approx(cold.final_time, abs=1e-6)
        # the same constraints active, at the same side (multipliers clearly away from zero)
        for a, b in zip(_sign_pattern(sol, 1e-3), _sign_pattern(cold, 1e-3)):
            strong = (a != 0) | (b != 0)
            assert np.array_equal(a[strong], b[strong]), (vx, np.flatnonzero(a != b),
                                                           a[a != b], b[a != b])
        prev = sol


def test_a_step_too_long_for_the_corrector_is_halved_and_ends_at_the_cold_optimum(flight):
    fl, sol0 = flight
    # 2 m/s at once crosses changes of the active set (the landing posture, the clearance);
    # a corrector allowed 8 iterations cannot make it in one step
    cont = _continuation(fl, max_corrector_iterations=8, max_halvings=4)
    vx = fl.takeoff.vx + 2.0
    sol, rec = cont.step(sol0, _constants(fl, cont, vx))
    cold, _ = fl.solve(takeoff=replace(fl.takeoff, vx=vx))
    assert cold.success
    assert rec.halvings >= 1 and rec.intermediate_steps
    # the shortened steps must arrive: a continuation that gave up (and a comparison of the
    # cold solve with itself) would prove nothing
    assert sol is not None and rec.method != "failed", rec.notes
    assert sol.success
    assert distance_of(fl.jumper, fl.hill, sol) == pytest.approx(
        distance_of(fl.jumper, fl.hill, cold), abs=1e-6)
    assert sol.final_time == pytest.approx(cold.final_time, abs=1e-6)


@pytest.fixture(scope="module")
def vx23(flight):
    """The cold optimum at vx = 23 m/s, a point of sweep-takeoff-vx (22 ... 26 by 0.5)."""
    fl, _ = flight
    sol, _ = fl.solve(takeoff=replace(fl.takeoff, vx=23.0))
    assert sol.success
    return sol


def test_the_newton_corrector_lands_on_the_cold_optimum_at_sweep_points(flight, vx23):
    # the next points of sweep-takeoff-vx, each from the last: Newton's method on the KKT
    # equations of the neighbour's active set, accepted, is the cold Ipopt optimum there
    fl, _ = flight
    cont = _continuation(fl, predictor="auto", corrector="newton")
    system = _tangent_system(fl.nlp, cont._funs())
    fallbacks = system.fallbacks
    prev = vx23
    for vx in (23.5, 24.0, 24.5):
        sol, rec = cont.step(prev, _constants(fl, cont, vx))
        assert sol is not None and sol.success, rec.notes
        assert rec.method == "newton" and rec.corrector == "newton", rec.notes
        assert rec.iterations == rec.newton_iterations == sol.iterations
        assert 1 <= rec.newton_iterations <= NEWTON_MAX_ITERATIONS
        cold, _ = fl.solve(takeoff=replace(fl.takeoff, vx=vx))
        assert cold.success
        assert distance_of(fl.jumper, fl.hill, sol) == pytest.approx(
            distance_of(fl.jumper, fl.hill, cold), abs=1e-6)
        assert sol.final_time == pytest.approx(cold.final_time, abs=1e-6)
        assert sol.constraint_violation <= 1e-6
        for a, b in zip(_sign_pattern(sol, 1e-3), _sign_pattern(cold, 1e-3)):
            strong = (a != 0) | (b != 0)
            assert np.array_equal(a[strong], b[strong]), vx
        prev = sol
    # every Newton step was solved by the refined unpivoted LU, none by the pivoted fallback
    assert system.fallbacks == fallbacks


def test_the_newton_corrector_falls_back_to_ipopt_where_the_active_set_changes(flight, vx23):
    # 3 m/s at once: the optimum's active set at 26 m/s is not vx 23's, Newton's point on
    # vx 23's (or the few changes it may make) is refused and Ipopt corrects the prediction
    fl, _ = flight
    cont = _continuation(fl, predictor="tangent", corrector="newton")
    start = PrimalDual.of(vx23)
    sol, rec = cont.step(vx23, _constants(fl, cont, 26.0))
    assert rec.newton_iterations is not None and rec.newton_iterations >= 1
    assert rec.method == "ipopt-warm" and rec.corrector != "newton"
    assert any("Newton corrector not accepted" in n for n in rec.notes), rec.notes
    assert sol is not None and sol.success, rec.notes
    end = PrimalDual.of(sol)
    assert not active_set_of(fl.nlp, start.lam_x, start.lam_g).same_as(
        active_set_of(fl.nlp, end.lam_x, end.lam_g))
    assert rec.iterations > rec.newton_iterations          # Ipopt's iterations added
    cold, _ = fl.solve(takeoff=replace(fl.takeoff, vx=26.0))
    assert distance_of(fl.jumper, fl.hill, sol) == pytest.approx(
        distance_of(fl.jumper, fl.hill, cold), abs=1e-6)
