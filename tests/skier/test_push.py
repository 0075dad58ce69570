"""Optimal push profiles of the skate skier (docs/MODELLING.md) on a coarse mesh (15 LGR(3)
intervals).

Physics checked: the drift-free DAE keeps all 16 constraints at the nodes; the optimal
stroke's energy budget closes; the bounds on force, extension and push work hold; tighter
budgets or more resistance shorten the optimal distance; the push beats the no-push stroke by
a small margin; the forward re-simulation with the optimal F_leg(t) lands where the
collocation solution does.
"""

import numpy as np
import pytest

from ski_ocp import problems
from ski_ocp.ocp import CollocationNLP
from ski_ocp.skier import forcedata, push
from ski_ocp.skier.build import build_setup
from ski_ocp.skier.model import SkaterParameters, Skier

N = 15


def load(name, *sets):
    pr, _ = problems.load(name, [f"transcription.intervals={N}", *sets])
    return pr


def push_settings(problem):
    """The push's settings of a problem, through its setup as the task builds them."""
    return push.settings(build_setup(problem))


@pytest.fixture(scope="module")
def max_distance():
    st = push_settings(load("skate-push-max-distance"))
    ref = push.reference_stroke(st)
    po = push.build_push_ocp(st, ref)
    nlp = CollocationNLP(po.ocp, st.transcription, N)
    sol = push.solve_push(st, ref, po=po, nlp=nlp).solution
    assert sol.success, sol.status
    return st, ref, po, nlp, sol, push.evaluate(po, sol)


def resolve(case, **constants):
    """The same NLP with other constants, warm-started from the base optimum."""
    st, ref, po, nlp, sol, _ = case
    c = dict(po.constants)
    c.update(constants)
    new = nlp.solve(guess=sol, solver_options=st.ipopt, constants=c)
    assert new.success, new.status
    return new, push.evaluate(po, new, c)


def test_actuated_initial_state_is_consistent_with_two_free_coordinates():
    sk = Skier(SkaterParameters(drive_extension=False, law="cosine", track="incline", duration=0.8))
    q, qd = sk.consistent_actuated_state(5.0, 0.5, 0.0)
    num = sk.numeric(False, False)
    C, Cd = num.drift(q, qd, 0.0)
    assert num.m == 16 and np.max(np.abs(C)) < 1e-12 and np.max(np.abs(Cd)) < 1e-12
    import casadi as ca
    s = sk.system
    f = ca.Function("f", [s.q, s.qd], [sk.extension_length(), sk.slider_rate(),
                                       ca.mtimes(ca.jacobian(sk.glide_coordinate, s.q), s.qd)])
    ext, dd, sd = (float(x) for x in f(q, qd))
    assert ext == pytest.approx(0.5, abs=1e-12) and dd == pytest.approx(0.0, abs=1e-12)
    assert sd == pytest.approx(5.0, abs=1e-12)


def test_drift_free_optimum_keeps_every_constraint_at_the_nodes(max_distance):
    *_, ps = max_distance
    assert ps.drift.max_position_at_nodes <= 1e-8
    assert ps.drift.max_velocity_at_nodes <= 1e-8


def test_baumgarte_variant_reported_beside_the_drift_free_one(max_distance):
    st, ref, _, _, sol, ps = max_distance
    # started from the drift-free optimum (from the reference stroke Ipopt crawls through the
    # flat objective for hundreds of iterations in this index-1 form)
    baumgarte = push.solve_push(st, ref, dae="baumgarte", intervals=N, guess=sol)
    pb, solb = baumgarte.po, baumgarte.solution
    assert solb.success, solb.status
    pbs = push.evaluate(pb, solb)
    print(f"\nnode drift (position / velocity): drift-free {ps.drift.max_position_at_nodes:.1e} / "
          f"{ps.drift.max_velocity_at_nodes:.1e}; "
          f"Baumgarte {pbs.drift.max_position_at_nodes:.1e} / "
          f"{pbs.drift.max_velocity_at_nodes:.1e}; objectives {ps.objective_distance:.6f} / "
          f"{pbs.objective_distance:.6f} m; iterations {sol.iterations} / {solb.iterations}")
    assert pbs.drift.max_position_at_nodes > 100 * max(ps.drift.max_position_at_nodes, 1e-15)
    assert pbs.drift.max_position_at_nodes < 1e-4
    # both forms solve the same physics to within the collocation error
    assert pbs.objective_distance == pytest.approx(ps.objective_distance, abs=1e-4)


def test_energy_balance_of_the_optimal_stroke_closes(max_distance):
    *_, ps = max_distance
    e = ps.energy
    lhs = (e["push_work_J"] + e["driver_work_J"] - e["friction_loss_J"] - e["drag_loss_J"]
           - e["potential_change_J"])
    assert lhs == pytest.approx(e["kinetic_change_J"], abs=1e-3)
    # the prescribed roll/pitch drivers exchange tens of joules with the body (docs/MODELLING.md)
    assert abs(e["driver_work_J"]) > 20.0
    assert e["friction_loss_J"] > 0 and e["drag_loss_J"] > 0
    # the work state and the quadrature of F d' are two evaluations of the same integral
    assert e["push_work_state_J"] == pytest.approx(e["push_work_J"], abs=1e-3)


def test_bounds_on_force_extension_and_work_hold(max_distance):
    st, _, _, _, sol, ps = max_distance
    F, ext = ps.columns["F_leg"], ps.columns["l"]
    assert np.all(F >= -1e-6) and np.all(F <= st.max_force + 1e-6)
    lo, hi = st.extension_bounds
    assert np.all(ext[1:] >= lo - 1e-7) and np.all(ext[1:] <= hi + 1e-7)
    assert ext[0] == pytest.approx(st.extension0, abs=1e-12)
    assert ps.energy["push_work_J"] <= st.max_work + 1e-4
    # with this much budget the optimum uses it all (the budget is the binding resource)
    assert ps.energy["push_work_J"] == pytest.approx(st.max_work, abs=1e-3)


def test_push_beats_the_no_push_stroke_by_a_few_percent(max_distance):
    st, ref, _, _, _, ps = max_distance
    ref_objective = ref.distance + ref.com_velocity[0, -1] * st.glide_time
    gain = (ps.objective_distance - ref_objective) / ref_objective
    assert 0.0 < gain < 0.10
    assert ps.distance > ref.distance


def test_halving_the_work_budget_shortens_the_distance(max_distance):
    st, _, _, _, _, ps = max_distance
    _, half = resolve(max_distance, max_work=st.max_work / 2)
    assert half.energy["push_work_J"] <= st.max_work / 2 + 1e-4
    assert half.objective_distance < ps.objective_distance - 1e-3


@pytest.mark.parametrize("what", ["mu", "CdA"])
def test_doubling_friction_or_drag_shortens_the_distance(max_distance, what):
    st, _, po, _, _, ps = max_distance
    _, more = resolve(max_distance, **{what: 2 * po.constants[what]})
    assert more.objective_distance < ps.objective_distance - 1e-3
    loss = "friction_loss_J" if what == "mu" else "drag_loss_J"
    assert more.energy[loss] > ps.energy[loss]


def test_resimulation_with_the_optimal_push_lands_on_the_collocation_solution(max_distance):
    _, _, po, _, sol, ps = max_distance
    rs = push.resimulation(po, sol)
    assert rs["distance_m"] == pytest.approx(ps.distance, abs=1e-4)
    assert rs["max_position_drift"] < 1e-6


@pytest.fixture(scope="module")
def min_effort():
    st = push_settings(load("skate-push-min-effort"))
    ref = push.reference_stroke(st)
    solved = push.solve_push(st, ref)
    po, nlp, sol = solved.po, solved.nlp, solved.solution
    assert sol.success, sol.status
    return st, ref, po, nlp, sol, push.evaluate(po, sol)


def test_min_effort_meets_the_speed_target_with_the_least_squared_force(min_effort):
    st, ref, po, _, sol, ps = min_effort
    target = ref.distance / st.params.duration + st.speed_gain
    assert ps.mean_speed >= target - 1e-7
    # the target binds: a cheaper push would go slower
    assert ps.mean_speed == pytest.approx(target, abs=1e-6)
    bw = st.params.body_weight
    assert sol.objective == pytest.approx(ps.energy["effort_N2s"] / bw ** 2, rel=1e-8)
    assert ps.energy["push_work_J"] <= st.max_work + 1e-4
    # most of the leg force carries body weight: its mean is a large fraction of m g
    mean_F = np.mean(ps.columns["F_leg"][1:])
    assert 0.4 * bw < mean_F < 1.5 * bw
    e = ps.energy
    lhs = (e["push_work_J"] + e["driver_work_J"] - e["friction_loss_J"] - e["drag_loss_J"]
           - e["potential_change_J"])
    assert lhs == pytest.approx(e["kinetic_change_J"], abs=1e-3)


def test_a_higher_speed_target_costs_more_effort(min_effort):
    st, _, po, nlp, sol, ps = min_effort
    c = dict(po.constants)
    c["mean_speed_min"] = po.constants["mean_speed_min"] + 0.01
    more = nlp.solve(guess=sol, solver_options=st.ipopt, constants=c)
    assert more.success, more.status
    assert more.objective > sol.objective


@pytest.mark.slow   # 8-30 s: Ipopt needs ~80 iterations to certify infeasibility
def test_a_mean_speed_of_5_5_from_5_is_infeasible(min_effort):
    st, _, po, nlp, sol, _ = min_effort
    c = dict(po.constants)
    c["mean_speed_min"] = 5.5
    bad = nlp.solve(guess=sol, solver_options=dict(st.ipopt, max_iter=300), constants=c)
    print("\n5.5 m/s target:", bad.status, bad.iterations)
    assert not bad.success
    assert "Infeasible" in bad.status


def test_run_returns_a_complete_result_with_the_replay_column_names():
    from ski_ocp.app.run import run
    pr, _ = problems.load("skate-push-min-effort", ["transcription.intervals=12", "stroke.v0=4.8"])
    res = run(pr)
    assert res.success and res.kind == "skier" and res.task == "min-effort"
    s = res.summary
    for key in ("problem", "status", "success", "objective", "iterations", "solve_time_s",
                "distance_m", "final_speed_mps", "max_constraint_drift", "max_velocity_drift",
                "drift_at_nodes", "interval_check", "energy_budget_J", "no_push_distance_m",
                "v0_mps"):
        assert key in s, key
    assert s["v0_mps"] == 4.8
    # by default only the quick check: no 1e-10 re-simulation, no Baumgarte variant
    assert s["checks"] == "quick" and s["resimulation"] is None and s["dae_comparison"] is None
    assert s["interval_check"]["max_interval_defect"]["position"] < 1e-6
    ref = res.tables["reference_no_push.csv"]
    shared = [c for c in ref if "leg_extension" not in c]
    assert set(shared) - set(res.columns) == set()
    for c in ("F_leg", "d", "d_d", "l"):
        assert c in res.columns
    opt = res.tables["optimal_push.csv"]
    assert {"t", "F_leg", "measured_shape_scaled"} <= set(opt)
    # the scaled measured shape is the measured one times a constant, chosen so that its time
    # average over the stroke (closed form, averaged here on a fine grid of its own) equals the
    # optimum's mean leg force, impulse / T
    fz, scaled = opt["measured_Fz_synthetic"], opt["measured_shape_scaled"]
    k = int(np.argmax(fz))
    np.testing.assert_allclose(scaled, scaled[k] / fz[k] * fz, rtol=1e-12, atol=1e-9)
    tau = np.linspace(0.0, 1.0, 20001)
    bw = push_settings(pr).params.body_weight
    shape_mean = np.trapezoid(forcedata.synthetic_stroke_shape(tau)[1], tau) * bw
    assert scaled[k] / fz[k] * shape_mean == pytest.approx(
        s["push_impulse_Ns"] / s["duration_s"], rel=1e-3)
    # the reference starts from the same state as the optimum
    assert res.columns["x_cm"][0] == pytest.approx(ref["x_cm"][0], abs=1e-12)
    assert res.columns["vx_cm"][0] == pytest.approx(ref["vx_cm"][0], abs=1e-12)


@pytest.mark.slow   # ~15 s: the 1e-10 re-simulation and a second (Baumgarte) solve
def test_full_checks_add_the_resimulation_and_the_baumgarte_variant():
    from ski_ocp.app.run import run
    pr, _ = problems.load("skate-push-min-effort", ["transcription.intervals=12",
                                                    "control.checks=full"])
    s = run(pr).summary
    assert s["checks"] == "full"
    assert s["dae_comparison"]["drift"]["max_position_at_nodes"] > s["drift_at_nodes"]["position"]
    assert s["resimulation"]["distance_m"] == pytest.approx(s["distance_m"], abs=1e-4)


def test_quick_check_catches_a_push_that_is_not_the_solutions(max_distance):
    """The quick check re-integrates each interval with the solution's own F_leg: on the
    optimum its defects are of the collocation error's size; with the push raised by 5 % on
    the same states they are orders of magnitude larger."""
    import copy
    *_, sol, _ = max_distance
    good = push.interval_check(sol)["max_interval_defect"]
    wrong = copy.copy(sol)
    wrong._blocks = dict(sol.blocks, U=1.05 * np.asarray(sol.blocks["U"]))
    bad = push.interval_check(wrong)["max_interval_defect"]
    assert good["position"] < 1e-6 and good["velocity"] < 1e-5
    assert bad["position"] > 100 * good["position"] and bad["velocity"] > 100 * good["velocity"]


def test_drift_free_with_hermite_simpson_is_refused_and_baumgarte_accepted():
    from ski_ocp.errors import InputError
    with pytest.raises(InputError, match="LGR"):
        push_settings(load("skate-push-max-distance", "transcription.method=hermite-simpson"))
    st = push_settings(load("skate-push-max-distance", "transcription.method=hermite-simpson",
                          "control.dae=baumgarte"))
    assert st.dae == "baumgarte"


def test_one_built_nlp_serves_another_glide_speed(max_distance):
    """A slower start (constants only, no rebuild) gives a shorter optimal stroke whose
    initial state is the consistent one for that speed."""
    st, _, po, nlp, sol, ps = max_distance
    c, ref = push.constants_for(po, v0=4.5)
    new = nlp.solve(guess=sol, solver_options=st.ipopt, constants=c)
    assert new.success, new.status
    slow = push.evaluate(po, new, c)
    assert slow.columns["sd"][0] == pytest.approx(4.5, abs=1e-9)
    assert slow.objective_distance < ps.objective_distance
    assert slow.drift.max_position_at_nodes <= 1e-8
    assert slow.distance > ref.distance


@pytest.mark.parametrize("given, passed", [("true", True), ("false", False), ("auto", "cached")])
def test_the_push_solves_with_the_problems_solver_jit(stop_at_solve, given, passed):
    # solver.jit reaches every solve of the push (it was ignored: the skier always solved
    # interpreted); auto reads as 'cached', a library from an earlier true run or none
    st = push_settings(load("skate-push-min-effort", f"solver.jit={given}"))
    assert st.jit == passed
    seen, StopAtSolve = stop_at_solve(CollocationNLP)
    with pytest.raises(StopAtSolve):
        push.solve_push(st)
    assert seen == [passed]


@pytest.mark.slow
def test_the_push_solves_on_the_library_solver_jit_compiled(tmp_path, monkeypatch,
                                                             max_distance):
    """solver.jit true compiles the push's interval functions and Ipopt calls them (the
    solve says which library), auto then loads that library without compiling, and both
    reach the interpreted optimum in as many iterations (a cache of this test's own)."""
    monkeypatch.setenv("SKI_OCP_CACHE", str(tmp_path))
    interpreted = max_distance[4]
    st = push_settings(load("skate-push-max-distance", "solver.jit=true"))
    ref = max_distance[1]
    compiled = push.solve_push(st, ref).solution
    used = [m for m in compiled.messages if m.startswith("JIT: interval functions compiled in")]
    assert len(used) == 1 and str(tmp_path) in used[0]
    library = used[0].rsplit(" ", 1)[1]
    cached = push.solve_push(push_settings(load("skate-push-max-distance", "solver.jit=auto")),
                             ref).solution
    assert f"JIT: interval functions compiled in {library}" in cached.messages
    assert not any("compiling" in m for m in cached.messages)
    for sol in (compiled, cached):
        assert sol.success and sol.iterations == interpreted.iterations
        assert sol.objective == pytest.approx(interpreted.objective, rel=1e-9, abs=1e-12)
