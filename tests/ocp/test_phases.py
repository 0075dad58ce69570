"""Multi-phase problems (ocp/phases.py) against analytic and independently simulated answers:
a brachistochrone split in two, a bouncing ball, the van der Pol limit cycle."""

import json

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from ski_ocp.errors import InputError
from ski_ocp.ocp import LGR, OCP, interval_defects, solve
from ski_ocp.ocp.continuation import Continuation
from ski_ocp.ocp.examples import V0, G, ball_flight, ball_guess, bead, bouncing_ball
from ski_ocp.ocp.examples import ball_impact as impact
from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseOCP
from ski_ocp.results.tables import rows_text

TIGHT = {"tol": 1e-12}


# ---- the brachistochrone from (0, 10) to (10, 5) ---------------------------------------------
def brachistochrone(start=True, end=None, x_event=None, lb=0.05):
    """Bead sliding from rest; y up, theta the path angle from the downward vertical."""
    ocp = OCP()
    x, y, v, th = bead(ocp, downward=False)
    ocp.set_der(v, G * ca.cos(th))
    ocp.free_time(lb, 5.0, init=max(lb, 0.8))
    if start:
        for s, value in ((x, 0.0), (y, 10.0), (v, 0.0)):
            ocp.initial_state(s, value)
    if x_event is not None:        # the phase ends where the bead passes x_event
        ocp.subject_to_final(x, x_event, x_event)
    if end is not None:
        ocp.subject_to_final(x, end[0], end[0])
        ocp.subject_to_final(y, end[1], end[1])
    ocp.minimize_mayer(ocp.final_time, name="time")
    return ocp


# linear controls represent the optimal theta(t) (linear in t on the cycloid) exactly, so the
# only discretisation error is LGR(5)'s, far below 1e-8 s here
BRACH_TR = LGR(5, controls="linear")


def split_brachistochrone(lb_first=0.05):
    mp = MultiPhaseOCP()
    mp.add_phase("upper", brachistochrone(x_event=5.0, lb=lb_first), BRACH_TR, 10)
    mp.add_phase("lower", brachistochrone(start=False, end=(10.0, 5.0)), BRACH_TR, 10)
    mp.link("upper", "lower")
    return mp


def cycloid_time():
    """The cycloid x = r (phi - sin phi), y = 10 - r (1 - cos phi) through (10, 5), solved for
    (r, phi_end) by scipy; the descent time is phi_end sqrt(r / g)."""
    def ends(z):
        r, phi = z
        return [r * (phi - np.sin(phi)) - 10.0, r * (1 - np.cos(phi)) - 5.0]
    r, phi = fsolve(ends, [3.0, 3.5], xtol=1e-14)
    assert np.max(np.abs(ends([r, phi]))) < 1e-10
    return phi * np.sqrt(r / G)


@pytest.fixture(scope="module")
def split_solution():
    sol = MultiPhaseNLP(split_brachistochrone()).solve(solver_options=TIGHT)
    assert sol.success, sol.status
    return sol


def test_two_phase_brachistochrone_equals_the_one_phase_solution_and_the_cycloid_time(
        split_solution):
    one = solve(brachistochrone(end=(10.0, 5.0)), BRACH_TR, intervals=20, solver_options=TIGHT)
    assert one.success
    T = split_solution.final_time
    assert abs(T - one.final_time) < 1e-8
    assert abs(T - cycloid_time()) < 1e-8
    assert split_solution.objective == pytest.approx(T, abs=1e-12)   # time = sum of terms
    upper = split_solution.phase("upper")
    assert upper.states["x"][-1] == pytest.approx(5.0, abs=1e-10)     # the event ends it
    # energy is conserved in each phase: v^2 / 2 = g (10 - y)
    for name in ("upper", "lower"):
        s = split_solution.phase(name)
        assert np.max(np.abs(0.5 * s.states["v"] ** 2 - G * (10 - s.states["y"]))) < 1e-7


def test_duration_at_its_bound_is_reported_active_and_costs_time(split_solution):
    free = {p.name: p for p in split_solution.phases}
    assert free["upper"].duration_active is None and free["lower"].duration_active is None
    # the upper part takes 1.29 s at the optimum: held to at least 1.4 s
    capped = MultiPhaseNLP(split_brachistochrone(lb_first=1.4)).solve(solver_options=TIGHT)
    assert capped.success, capped.status
    info = {p.name: p for p in capped.phases}
    assert info["upper"].duration_active == "lower"
    assert info["upper"].duration == pytest.approx(1.4, abs=1e-7)
    assert info["upper"].duration_bounds == (1.4, 5.0)
    assert info["lower"].duration_active is None
    assert info["lower"].start == pytest.approx(info["upper"].end, abs=1e-12)
    assert capped.final_time > split_solution.final_time + 1e-3


def test_sampling_over_the_horizon_is_continuous_at_a_continuity_link(split_solution):
    t_join = split_solution.phases[1].start
    before = split_solution.sample("v", t_join, phase="upper")
    after = split_solution.sample("v", t_join)
    assert abs(before[0] - after[0]) < 1e-10
    t = np.linspace(0.0, split_solution.final_time, 50)
    x = split_solution.sample("x", t)
    assert np.all(np.diff(x) > 0) and x[0] == pytest.approx(0.0, abs=1e-12)
    assert x[-1] == pytest.approx(10.0, abs=1e-10)
    with pytest.raises(ValueError, match="outside the horizon"):
        split_solution.sample("x", split_solution.final_time + 0.1)
    with pytest.raises(KeyError, match="no variable 'z'"):
        split_solution.sample("z", 0.1)
    with pytest.raises(ValueError, match="outside phase 'lower'"):
        split_solution.sample("x", 0.1, phase="lower")


def test_warm_start_from_the_previous_solution_converges_at_once(split_solution):
    again = split_solution.nlp.solve(guess=split_solution, solver_options=TIGHT)
    assert again.success and again.iterations <= 3
    assert abs(again.final_time - split_solution.final_time) < 1e-10


def test_jacobian_is_the_phases_blocks_plus_only_the_linkage_rows(split_solution):
    nlp = split_solution.nlp
    J = nlp.derivative_functions["jac_g"].sparsity_out(1)
    rows, cols = (np.array(x) for x in J.get_triplet())
    total = 0
    for name, pn in nlp.phase_nlps.items():
        sl = nlp.row_slices[name]
        r, c = (np.array(x) for x in pn.derivative_functions["jac_g"].sparsity_out(1)
                .get_triplet())
        mine = (rows >= sl.start) & (rows < sl.stop)
        expected = set(zip(sl.start + r, nlp.idx[name][c]))
        assert set(zip(rows[mine], cols[mine])) == expected     # the phase's own block only
        total += r.size
    link = rows >= nlp.n_phase_rows
    ends = np.concatenate([nlp.phase_state_indices("upper", "end"),
                           nlp.phase_state_indices("lower", "start")])
    assert set(cols[link]) <= set(ends)                         # the linked ends, nothing else
    assert link.sum() == 6 and rows.size == total + 6           # x, y, v continuous: 2 each


def test_a_control_listed_in_a_link_is_continuous_across_the_junction():
    """Piecewise-constant path angles on a coarse mesh jump where the phases meet, unless the
    link names the control too (its last value in one phase, its first in the next)."""
    def solved(names):
        mp = MultiPhaseOCP()
        mp.add_phase("upper", brachistochrone(x_event=5.0), LGR(3), 3)
        mp.add_phase("lower", brachistochrone(start=False, end=(10.0, 5.0)), LGR(3), 3)
        mp.link("upper", "lower", states=names)
        sol = MultiPhaseNLP(mp).solve(solver_options=TIGHT)
        assert sol.success, sol.status
        return sol, sol.phase("lower").controls["theta"][1] - \
            sol.phase("upper").controls["theta"][-1]
    free, jump_free = solved(None)
    held, jump_held = solved(["x", "y", "v", "theta"])
    assert abs(jump_free) > 0.05 and abs(jump_held) < 1e-10
    assert held.final_time > free.final_time    # one more constraint costs time
    assert held.final_time - free.final_time < 0.01


def test_one_phase_linked_to_itself_gives_the_van_der_pol_period():
    ocp = OCP()
    x1, x2 = ocp.state("x1", lb=-5, ub=5), ocp.state("x2", lb=-5, ub=5)
    ocp.set_der(x1, x2)
    ocp.set_der(x2, (1 - x1 ** 2) * x2 - x1)          # mu = 1
    ocp.free_time(5.0, 8.0, init=6.5)
    # phase condition: the cycle starts at its maximum of x1 (x2 = 0, x1 > 0), which fixes
    # the time shift and excludes the equilibrium
    ocp.subject_to_initial(x2, 0.0, 0.0)
    ocp.subject_to_initial(x1, 1.0, 3.0)
    mp = MultiPhaseOCP()
    mp.add_phase("cycle", ocp, LGR(5), 40)
    mp.cyclic()
    w = 2 * np.pi / 6.5
    sol = MultiPhaseNLP(mp).solve(
        guess={"cycle": lambda t: {"x1": 2 * np.cos(w * t), "x2": -2 * w * np.sin(w * t)}},
        solver_options=TIGHT)
    assert sol.success, sol.status
    assert abs(sol.final_time - 6.6632868593) < 1e-6
    cyc = sol.phase("cycle")
    assert interval_defects(cyc).max < 1e-7
    assert abs(cyc.states["x1"][-1] - cyc.states["x1"][0]) < 1e-10   # the orbit closes


def van_der_pol(lb, ub, init):
    ocp = OCP()
    x1, x2 = ocp.state("x1", lb=-5, ub=5), ocp.state("x2", lb=-5, ub=5)
    ocp.set_der(x1, x2)
    ocp.set_der(x2, (1 - x1 ** 2) * x2 - x1)
    ocp.free_time(lb, ub, init=init)
    return ocp, x1, x2


def half_cycle_guess(sign=1.0):
    w = np.pi / 3.3
    return lambda t: {"x1": sign * 2 * np.cos(w * t), "x2": -sign * 2 * w * np.sin(w * t)}


def test_half_cycle_mirrored_onto_itself_gives_half_the_van_der_pol_period():
    """The cycle is symmetric under x -> -x: half of it, mapped by the mirror onto its own
    start, is periodic with half the period."""
    ocp, x1, x2 = van_der_pol(2.0, 5.0, 3.3)
    ocp.subject_to_initial(x2, 0.0, 0.0)
    ocp.subject_to_initial(x1, 1.0, 3.0)
    mp = MultiPhaseOCP()
    mp.add_phase("half", ocp, LGR(5), 20)
    xs = ca.SX.sym("x", 2)
    mp.cyclic(map=ca.Function("mirror", [xs], [-xs]))
    sol = MultiPhaseNLP(mp).solve(guess={"half": half_cycle_guess()}, solver_options=TIGHT)
    assert sol.success, sol.status
    assert abs(2 * sol.final_time - 6.6632868593) < 1e-6
    half = sol.phase("half")
    assert half.states["x1"][-1] == pytest.approx(-half.states["x1"][0], abs=1e-10)


def test_two_phases_linked_both_ways_close_the_cycle_with_equal_halves():
    """Two phases each ending on the event x2 = 0, linked a -> b and cyclically b -> a: the
    durations are free and come out as the two (equal, by symmetry) halves of the period."""
    a, a1, a2 = van_der_pol(1.0, 6.0, 3.0)
    a.subject_to_initial(a2, 0.0, 0.0)
    a.subject_to_initial(a1, 1.0, 3.0)
    a.subject_to_final(a2, 0.0, 0.0)
    a.subject_to_final(a1, -3.0, -1.0)
    b, b1, b2 = van_der_pol(1.0, 6.0, 3.6)
    mp = MultiPhaseOCP()
    mp.add_phase("a", a, LGR(5), 20)
    mp.add_phase("b", b, LGR(5), 20)
    mp.link("a", "b")
    mp.cyclic()
    sol = MultiPhaseNLP(mp).solve(guess={"a": half_cycle_guess(), "b": half_cycle_guess(-1)},
                                  solver_options=TIGHT)
    assert sol.success, sol.status
    assert abs(sol.final_time - 6.6632868593) < 1e-6
    assert sol.phases[0].duration == pytest.approx(sol.phases[1].duration, abs=1e-6)
    assert len(sol.nlp.linkage_rows) == 2


# ---- the bouncing ball ------------------------------------------------------------------------
def flight(first: bool, drag: float):
    """A flight of the package's bouncing ball (``ski_ocp.ocp.examples``)."""
    return ball_flight(first, drag)


def simulated_range(theta, drag, e=0.6):
    """The range at the second landing by scipy (events at y = 0, the bounce in between)."""
    def rhs(t, s):
        sp = np.hypot(s[2], s[3])
        return [s[2], s[3], -drag * sp * s[2], -G - drag * sp * s[3]]

    def ground(t, s):
        return s[1]
    ground.terminal, ground.direction = True, -1
    s = [0.0, 0.0, V0 * np.cos(theta), V0 * np.sin(theta)]
    for _ in range(2):
        r = solve_ivp(rhs, (0, 10), s, events=ground, rtol=1e-12, atol=1e-12)
        s = r.y_events[0][0].copy()
        s[1], s[3] = 0.0, -e * s[3]
    return s[0]


def test_bouncing_ball_without_drag_launches_at_45_deg_to_range_1_plus_e_v0sq_over_g():
    sol = MultiPhaseNLP(bouncing_ball()).solve(guess=ball_guess(),
                                                solver_options=TIGHT)
    assert sol.success, sol.status
    assert sol.parameters["theta"] == pytest.approx(np.pi / 4, abs=1e-8)
    assert -sol.objective == pytest.approx((1 + 0.6) * V0 ** 2 / G, abs=1e-8)
    assert list(sol.parameters) == ["theta"]
    # the impact map: vy jumps from -v to +e v at the bounce, x and vx continuous
    t_b = sol.phases[1].start
    vy_before = sol.sample("vy", t_b, phase="flight1")[0]
    vy_after = sol.sample("vy", t_b)[0]
    assert vy_after == pytest.approx(-0.6 * vy_before, abs=1e-10) and vy_before < 0
    assert sol.sample("x", t_b, phase="flight1")[0] == pytest.approx(sol.sample("x", t_b)[0])


@pytest.fixture(scope="module")
def drag_solution():
    sol = MultiPhaseNLP(bouncing_ball(drag=0.02)).solve(guess=ball_guess(),
                                                          solver_options=TIGHT)
    assert sol.success, sol.status
    return sol


def test_bouncing_ball_with_drag_beats_the_best_angle_of_a_simulated_grid(drag_solution):
    grid = np.deg2rad(np.arange(20.0, 70.01, 1.0))
    best = max(simulated_range(th, 0.02) for th in grid)
    ocp_range = -drag_solution.objective
    # the optimum is real: scipy flying the optimal angle lands at the same place
    assert simulated_range(drag_solution.parameters["theta"], 0.02) == pytest.approx(
        ocp_range, abs=1e-6)
    assert ocp_range > best
    assert drag_solution.parameters["theta"] < np.pi / 4          # drag lowers the best angle


def test_each_phase_agrees_with_a_reintegration_of_its_own_intervals(drag_solution,
                                                                    split_solution):
    # the ball's flights (no control) and the bead's two parts (its own linear control on
    # every interval), each interval integrated by cvodes from the solution's state
    for sol in (drag_solution, split_solution):
        defects = sol.interval_defects()
        assert list(defects) == sol.phase_names
        for name, d in defects.items():
            assert d.max < 1e-7
            assert d.max == interval_defects(sol.phase(name)).max
            assert d.per_interval.shape[0] == sol.phase(name).mesh.intervals


def _assert_equals_cold_ball(sol, e, tol):
    """A continued point of the dragged ball equals the cold solve at restitution ``e``:
    objective, the launch angle and the second flight's duration within ``tol``."""
    cold = MultiPhaseNLP(bouncing_ball(drag=0.02)).solve(
        guess=ball_guess(e=e), constants={"e": e}, solver_options=TIGHT)
    assert cold.success
    assert abs(sol.objective - cold.objective) < tol
    assert abs(sol.parameters["theta"] - cold.parameters["theta"]) < tol
    assert abs(sol.phases[1].duration - cold.phases[1].duration) < tol


def test_two_phase_continuation_sweep_equals_cold_solves_point_by_point(drag_solution):
    nlp = drag_solution.nlp
    cont = Continuation(nlp, solver_options=TIGHT)
    sol = drag_solution
    for e in (0.65, 0.7, 0.75):
        sol, rec = cont.step(sol, cont.constants_vector({"e": e}))
        assert sol is not None and rec.method == "ipopt-warm", rec.notes
        _assert_equals_cold_ball(sol, e, 1e-6)


def test_two_phase_newton_corrector_is_accepted_and_equals_cold_solves(drag_solution):
    """The Newton corrector on a multi-phase NLP: each continued point is Newton's (no Ipopt)
    and a MultiPhaseSolution equal to a cold solve of the same point."""
    cont = Continuation(drag_solution.nlp, solver_options={"tol": 1e-8}, predictor="auto",
                        corrector="newton")
    sol = drag_solution
    for e in (0.65, 0.7):
        sol, rec = cont.step(sol, cont.constants_vector({"e": e}))
        assert rec.method == "newton" and rec.newton_iterations == rec.iterations, rec.notes
        assert sol.phase_names == drag_solution.phase_names
        _assert_equals_cold_ball(sol, e, 1e-8)


def test_solution_files_carry_a_phases_list_and_a_phase_column(drag_solution):
    d = json.loads(json.dumps(drag_solution.to_dict()))
    assert [p["name"] for p in d["phases"]] == ["flight1", "flight2"]
    second = d["phases"][1]
    assert second["t"][0] == pytest.approx(second["start"]) and second["start"] > 0
    assert second["end"] == pytest.approx(d["final_time"])
    rows = drag_solution.trajectory_rows()
    assert {r["phase"] for r in rows} == {"flight1", "flight2"}
    text = rows_text(rows, list(rows[0]))
    assert text.splitlines()[0].startswith("phase,t,x,y,vx,vy")
    n1 = drag_solution.phase("flight1").t.size
    assert len(text.splitlines()) == 1 + n1 + drag_solution.phase("flight2").t.size


def test_mapped_and_plain_assembly_give_the_same_derivatives_with_a_shared_parameter():
    def with_shared_mass(first):
        ocp = flight(first, 0.0)
        m = ocp.parameter("m", lb=1.0, ub=1.0, init=1.0)   # shared by name: one unknown
        vx = ocp.variables["vx"].symbol
        ocp.minimize_lagrange(m * vx ** 2, name="kinetic")
        return ocp
    mp = MultiPhaseOCP()
    mp.add_phase("flight1", with_shared_mass(True), LGR(3), 4)
    mp.add_phase("flight2", with_shared_mass(False), LGR(3), 3)
    mp.link("flight1", "flight2", map=impact)
    mapped, plain = MultiPhaseNLP(mp), MultiPhaseNLP(mp, assembly="plain")
    assert mapped.nw == plain.nw and mapped.parameter_names == ["theta", "m"]
    rng = np.random.default_rng(0)
    w, lam = rng.normal(size=mapped.nw), rng.normal(size=mapped.ng)
    c = mapped.constant_vector()
    d = mapped.derivative_functions
    W, C = plain.symbolic["x"], plain.symbolic["p"]
    L = ca.Function("L", [W, C], [ca.jacobian(plain.symbolic["g"], W),
                                  ca.hessian(plain.symbolic["f"] + ca.dot(ca.DM(lam),
                                                                          plain.symbolic["g"]),
                                             W)[0]])
    J_ref, H_ref = (np.array(ca.DM(x)) for x in L(w, c))
    assert np.allclose(np.array(ca.DM(d["jac_g"](w, c)[1])), J_ref, atol=1e-12)
    H = np.array(ca.DM(d["hess_lag"](w, c, 1.0, lam)))
    assert np.allclose(H + np.triu(H, 1).T, H_ref, atol=1e-10)


def test_bad_links_are_refused_with_the_field_named():
    mp = bouncing_ball()
    with pytest.raises(InputError, match="no phase named 'landing'"):
        mp.link("flight1", "landing")
    other = OCP()
    other.set_der(other.state("q"), 0.0)
    mp.add_phase("other", other, LGR(2), 2)
    mp.link("flight2", "other")
    with pytest.raises(InputError, match="no state name in common"):
        MultiPhaseNLP(mp)
    mp2 = bouncing_ball()
    xs = ca.SX.sym("x", 4)
    mp2.cyclic(map=ca.Function("bad", [xs], [xs[:2]]))
    with pytest.raises(InputError, match="the map gives 2 values"):
        MultiPhaseNLP(mp2)


def test_mesh_refinement_splits_each_phase_until_its_own_intervals_meet_the_tolerance():
    from ski_ocp.ocp.refine import refine_phases
    mp = MultiPhaseOCP()
    mp.add_phase("flight1", flight(True, 0.05), LGR(2), 3)
    mp.add_phase("flight2", flight(False, 0.05), LGR(2), 3)
    mp.link("flight1", "flight2", map=impact)
    coarse = MultiPhaseNLP(mp).solve(guess=ball_guess(), solver_options=TIGHT)
    assert coarse.success
    assert max(interval_defects(coarse.phase(n)).max for n in coarse.phase_names) > 1e-4
    res = refine_phases(mp, coarse, 1e-5, max_rounds=8, solver_options=TIGHT)
    assert res.converged and res.solution.success
    for name in res.solution.phase_names:
        assert interval_defects(res.solution.phase(name)).max <= 1e-5
        assert res.solution.phase(name).mesh.intervals > 3
    # the refined optimum is the simulated one: scipy flying its angle lands where it says
    theta = res.solution.parameters["theta"]
    assert simulated_range(theta, 0.05) == pytest.approx(-res.solution.objective, abs=1e-4)


def test_sensitivity_of_the_range_to_the_restitution_is_v0_squared_over_g():
    from ski_ocp.ocp.sensitivity import constant_offset, parametric_sensitivity
    sol = MultiPhaseNLP(bouncing_ball()).solve(guess=ball_guess(), solver_options=TIGHT)
    sens = parametric_sensitivity(sol)
    k = constant_offset(sol.nlp, "e")
    # range (1 + e) v0^2 / g: d(range)/de = v0^2 / g (the term is minus the range)
    assert sens["dJ_dc"][k] == pytest.approx(-V0 ** 2 / G, rel=1e-7)
    assert sens["envelope_dJ_dc"][k] == pytest.approx(-V0 ** 2 / G, rel=1e-7)


def test_jit_solve_reuses_the_phases_compiled_functions_and_finds_the_same_optimum(tmp_path):
    from ski_ocp.ocp import jit_available
    if not jit_available()[0]:
        pytest.skip("no C compiler")
    nlp = MultiPhaseNLP(bouncing_ball(drag=0.02))
    interpreted = nlp.solve(guess=ball_guess(), solver_options=TIGHT)
    compiled = nlp.solve(guess=ball_guess(), solver_options=TIGHT, jit=True, jit_cache=tmp_path)
    assert compiled.success
    assert sum("compiled" in m for m in compiled.messages) == 2       # one library per phase
    assert abs(compiled.objective - interpreted.objective) < 1e-10


def test_progress_callback_sees_every_iteration_of_the_whole_problem():
    seen = []
    sol = MultiPhaseNLP(bouncing_ball()).solve(guess=ball_guess(), solver_options=TIGHT,
                                              callback=lambda *a: seen.append(a))
    assert sol.success and len(seen) == sol.iterations + 1
    assert seen[-1][1] == pytest.approx(sol.objective) and seen[-1][2] < 1e-9


def test_a_general_linkage_on_the_durations_fixes_the_total_time_of_two_free_phases():
    mp = split_brachistochrone()
    # the descent made to last 2.0 s in all (the free optimum is 1.80 s): a linkage row on the
    # two durations, which the bead meets with a slower path
    mp.linkage("upper", "lower", lambda xa, xb, p: p["upper.duration"] + p["lower.duration"],
               lb=2.0, ub=2.0, name="total time")
    sol = MultiPhaseNLP(mp).solve(solver_options=TIGHT)
    assert sol.success, sol.status
    assert sol.final_time == pytest.approx(2.0, abs=1e-10)
    lower = sol.phase("lower")
    assert lower.states["x"][-1] == pytest.approx(10.0) and lower.states["y"][-1] == \
        pytest.approx(5.0)


# ---- a DAE phase handing over to an ODE phase with other states --------------------------------
def test_pendulum_released_into_flight_lands_at_the_analytic_farthest_point():
    """A bob on a rod of length L (index-3 DAE, drift-free form) swings from rest at the
    horizontal and is let go when it pays most; the flight (other states: x, y, vx, vy)
    ends on the ground H below the pivot. The farthest landing point, from energy and the
    projectile formula maximised over the release angle by scipy, is what the two phases give.
    """
    from scipy.optimize import minimize_scalar

    from ski_ocp.ocp.dae import MultibodyDAE, add_multibody_dynamics, constraint_drift
    L, H = 1.0, 2.0
    q, qd, t, lam = (ca.SX.sym(n, k) for n, k in (("q", 2), ("qd", 2), ("t", 1), ("lam", 1)))
    dae = MultibodyDAE(q, qd, t, lam, ca.SX.eye(2), ca.vertcat(0, -G),
                       q[0] ** 2 + q[1] ** 2 - L ** 2, ["rod"])
    swing = OCP()
    mv = add_multibody_dynamics(swing, dae, lam_scale=10.0)
    swing.free_time(0.2, 2.0, init=0.6)       # the release time is free
    swing.initial_state(mv.q, ca.DM([-L, 0.0]))
    swing.initial_state(mv.v, ca.DM([0.0, 0.0]))
    fly = OCP()
    x, y, vx, vy = (fly.state(n) for n in ("x", "y", "vx", "vy"))
    for s, rhs in ((x, vx), (y, vy), (vx, 0.0), (vy, -G)):
        fly.set_der(s, rhs)
    fly.free_time(0.05, 3.0, init=0.5)
    fly.subject_to_final(y, -H, -H)
    fly.minimize_mayer(-x, name="distance")
    mp = MultiPhaseOCP()
    mp.add_phase("swing", swing, LGR(5), 20)
    mp.add_phase("flight", fly, LGR(5), 6)
    mp.link("swing", "flight", map=lambda xa, p: {"x": xa["q"][0], "y": xa["q"][1],
                                                   "vx": xa["v"][0], "vy": xa["v"][1]})
    w = (np.pi / 2 + 0.6) / 0.6

    def swing_guess(tt):
        th = -np.pi / 2 + w * tt
        return {"q": [L * np.sin(th), -L * np.cos(th)], "v": [L * w * np.cos(th),
                                                            L * w * np.sin(th)], "lam": [G]}
    sol = MultiPhaseNLP(mp).solve(
        guess={"swing": swing_guess,
               "flight": lambda tt: {"x": 0.5 + 2 * tt, "y": -0.8 - 2 * tt, "vx": 2.0,
                                     "vy": 1.0 - G * tt}}, solver_options={"tol": 1e-10})
    assert sol.success, sol.status

    def landing(phi):
        speed = np.sqrt(2 * G * L * np.cos(phi))
        a, b, c = -G / 2, speed * np.sin(phi), H - L * np.cos(phi)
        return L * np.sin(phi) + speed * np.cos(phi) * (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    best = minimize_scalar(lambda p: -landing(p), bounds=(0.01, 1.5), method="bounded",
                           options={"xatol": 1e-12})
    assert -sol.objective == pytest.approx(-best.fun, abs=1e-6)
    sw = sol.phase("swing")
    q_end = sw.states["q"][-1]
    assert np.arctan2(q_end[0], -q_end[1]) == pytest.approx(best.x, abs=1e-4)
    assert constraint_drift(sw, mv).max_position < 1e-10
    # energy per unit mass is zero throughout, in the states of each phase
    v2 = np.sum(sw.states["v"] ** 2, axis=1)
    assert np.max(np.abs(0.5 * v2 + G * sw.states["q"][:, 1])) < 1e-6
    fl = sol.phase("flight")
    assert np.max(np.abs(0.5 * (fl.states["vx"] ** 2 + fl.states["vy"] ** 2)
                         + G * fl.states["y"])) < 1e-6
    # the rod's multiplier (tension / 2L) is 3 g cos(phi) / 2, sampled in the swing only
    ts = np.linspace(0.05, sol.phases[0].end, 7)
    qs = sol.sample("q", ts)
    assert np.allclose(sol.sample("lam", ts), 1.5 * G * (-qs[:, 1]) / L, atol=1e-4)
    with pytest.raises(ValueError, match="not a variable of phase 'flight'"):
        sol.sample("lam", sol.final_time)


def test_a_guess_from_another_nlp_of_the_same_mesh_is_taken_in_physical_units(split_solution):
    """Another NLP of the same structure whose durations are scaled otherwise (the free-time
    scale is its initial value): its unknowns are converted, its multipliers left out."""
    mp = MultiPhaseOCP()
    upper = brachistochrone(x_event=5.0)
    upper.free_time(0.05, 5.0, init=3.0)                 # another scale of the duration
    mp.add_phase("upper", upper, BRACH_TR, 10)
    mp.add_phase("lower", brachistochrone(start=False, end=(10.0, 5.0)), BRACH_TR, 10)
    mp.link("upper", "lower")
    nlp = MultiPhaseNLP(mp)
    assert not np.array_equal(nlp.w_scale, split_solution.nlp.w_scale)
    w, lam = nlp.initial_guess(split_solution)
    assert lam is None
    assert np.allclose(w * nlp.w_scale, split_solution.scaled_unknowns
                       * split_solution.nlp.w_scale)
    sol = nlp.solve(guess=split_solution, solver_options=TIGHT)
    assert sol.success
    assert abs(sol.final_time - split_solution.final_time) < 1e-10
    # phases solved apart give a primal start only
    assert nlp.initial_guess({"upper": split_solution.phase("upper")})[1] is None


def test_inconsistent_shared_symbols_and_bad_calls_are_refused_with_one_line():
    def phase(scale=1.0, e=0.6):
        ocp = OCP()
        ocp.set_der(ocp.state("x"), ocp.parameter("k", scale=scale))
        ocp.constant("e", value=e)
        return ocp
    mp = MultiPhaseOCP()
    mp.add_phase("a", phase())
    with pytest.raises(InputError, match="exists already"):
        mp.add_phase("a", phase())
    mp.add_phase("b", phase(scale=2.0))
    with pytest.raises(InputError, match="scale differs in phase 'b'"):
        MultiPhaseNLP(mp)
    mp2 = MultiPhaseOCP()
    mp2.add_phase("a", phase())
    mp2.add_phase("b", phase(e=0.7))
    with pytest.raises(InputError, match="another size or value in phase 'b'"):
        MultiPhaseNLP(mp2)
    nlp = MultiPhaseNLP(bouncing_ball())
    with pytest.raises(InputError, match="no such phase"):
        nlp.solve(guess={"flight3": None})
    with pytest.raises(InputError, match="not a declared constant"):
        nlp.solve(constants={"g": 9.81})
    with pytest.raises(InputError, match="solved by ipopt") as err:
        nlp.solve(solver="fatrop")
    assert "\n" not in str(err.value) and "solver.name" in str(err.value)
