"""Solution object, fast vs plain assembly, accuracy checks, warm start, JIT, refinement."""

import importlib
import json

import casadi as ca
import numpy as np
import pytest

from ski_ocp.errors import InputError
from ski_ocp.ocp import (
    LGR,
    OCP,
    HermiteSimpson,
    Mesh,
    Trapezoidal,
    interval_defects,
    refine,
    resimulate,
    solve,
    transcribe,
)
from ski_ocp.ocp.examples import bead

jit_module = importlib.import_module("ski_ocp.ocp.jit")   # the module, not the function

G = 9.81


def brachistochrone(x_end=2.0, constant_end=False, dae=None):
    """dae: None (explicit ODE), 'algebraic' (speed rate as an algebraic unknown) or
    'implicit' (residual in der(v))."""
    ocp = OCP()
    x, y, v, th = bead(ocp)
    xe = ocp.constant("x_end", value=x_end) if constant_end else x_end
    if dae == "algebraic":
        a = ocp.algebraic("a", scale=5.0)
        ocp.set_der(v, a)
        ocp.set_implicit(a - G * ca.cos(th), scale=G)
    elif dae == "implicit":
        ocp.set_implicit(ocp.der(v) - G * ca.cos(th))
    else:
        ocp.set_der(v, G * ca.cos(th))
    ocp.free_time(0.1, 5.0, init=1.0)
    for s in (x, y, v):
        ocp.initial_state(s, 0.0)
    ocp.subject_to_final(x - xe, 0, 0)
    ocp.subject_to_final(y, 1.0, 1.0)
    ocp.minimize_mayer(ocp.final_time, name="time")
    ocp.minimize_lagrange(1e-3 * th ** 2, name="regulariser")
    return ocp


@pytest.mark.parametrize("tr", [LGR(3), HermiteSimpson("linear"), Trapezoidal()], ids=repr)
@pytest.mark.parametrize("dae", [None, "algebraic"])
def test_mapped_and_plain_assembly_give_the_same_optimum(tr, dae):
    fast = solve(brachistochrone(dae=dae), tr, intervals=25)
    plain = solve(brachistochrone(dae=dae), tr, intervals=25, assembly="plain")
    assert fast.success and plain.success
    assert fast.objective == pytest.approx(plain.objective, rel=1e-6)
    assert fast.final_time == pytest.approx(plain.final_time, rel=1e-6)


@pytest.mark.parametrize("dae", ["algebraic", "implicit"])
def test_dae_forms_reproduce_the_explicit_ode_optimum(dae):
    ode = solve(brachistochrone(), LGR(3), intervals=20)
    other = solve(brachistochrone(dae=dae), LGR(3), intervals=20)
    assert other.success
    assert other.final_time == pytest.approx(ode.final_time, rel=1e-8)
    name = "a" if dae == "algebraic" else "der(v)"
    # the algebraic unknown is the physical acceleration g cos(theta)
    assert np.allclose(other.algebraics[name][1:], G * np.cos(other.controls["theta"][1:]),
                       atol=1e-8)


def test_interval_defects_flag_a_coarse_solution_and_vanish_on_a_fine_one():
    # (with piecewise-constant theta the trapezoidal rule is exact here: v is linear in each
    # interval; a linear theta makes the integrand nonlinear)
    coarse = solve(brachistochrone(), Trapezoidal("linear"), intervals=4)
    fine = solve(brachistochrone(), LGR(4), intervals=30)
    dc, df = interval_defects(coarse), interval_defects(fine)
    assert dc.per_interval.shape == (4, 3)
    assert dc.max > 1e-3
    assert df.max < 1e-7
    assert set(df.max_by_kind) == {"position", "velocity"}
    assert set(df.max_by_state) == {"x", "y", "v"}
    # the whole-horizon re-simulation of a stable problem agrees too
    assert resimulate(fine).max_deviation < 1e-6


def test_interval_defects_of_a_dae_use_idas():
    sol = solve(brachistochrone(dae="algebraic"), LGR(3), intervals=30)
    d = interval_defects(sol)
    assert d.integrator == "idas" and d.max < 1e-6


def test_refine_splits_intervals_until_the_defect_tolerance_holds():
    start = solve(brachistochrone(), Trapezoidal("linear"), intervals=6)
    assert interval_defects(start).max > 1e-4
    result = refine(brachistochrone(), start, tol=1e-4, max_rounds=8)
    assert result.converged
    assert interval_defects(result.solution).max <= 1e-4
    assert result.solution.mesh.intervals > 6
    lengths = result.solution.mesh.lengths
    assert lengths.max() / lengths.min() > 1.5      # refined where needed, not uniformly


def test_warm_start_from_a_converged_neighbour_needs_fewer_iterations():
    nlp = transcribe(brachistochrone(constant_end=True), LGR(3), 40)
    base = nlp.solve(constants={"x_end": 2.0})
    cold = nlp.solve(constants={"x_end": 2.1})
    warm = nlp.solve(guess=base, constants={"x_end": 2.1})
    assert base.success and cold.success and warm.success
    assert warm.final_time == pytest.approx(cold.final_time, rel=1e-7)
    assert warm.iterations < cold.iterations


def test_guess_from_a_solution_on_another_mesh_is_interpolated():
    coarse = solve(brachistochrone(), LGR(3), intervals=10)
    fine_nlp = transcribe(brachistochrone(), LGR(3), Mesh.from_lengths(np.linspace(1, 2, 23)))
    w0, lam = fine_nlp.initial_guess(coarse)
    assert lam is None          # multipliers only carry over on the same mesh
    b = fine_nlp.unpack(w0)
    t_end = fine_nlp.state_times(b["tf"])[-1]
    assert t_end == pytest.approx(coarse.final_time)
    assert b["Xc"][-1, -1, 0] == pytest.approx(coarse.states["x"][-1], abs=1e-9)
    fine = fine_nlp.solve(guess=coarse)
    assert fine.success and fine.iterations < 15


def test_sampled_guess_and_dense_output_follow_the_polynomials():
    T = 1.0
    ts = np.linspace(0, T, 50)
    guess = {"t": ts, "x": 2 * ts / T, "y": ts / T, "v": 4 * ts, "theta": np.ones(50),
             "final_time": T}
    sol = solve(brachistochrone(), LGR(3), intervals=20, guess=guess)
    assert sol.success
    tt = np.linspace(0, sol.final_time, 301)
    # dense states respect energy conservation between the nodes as well
    v, y = sol.sample("v", tt), sol.sample("y", tt)
    assert np.max(np.abs(0.5 * v ** 2 - G * y)) < 1e-4
    assert np.allclose(sol.sample("x", sol.t), sol.states["x"], atol=1e-12)
    # piecewise-constant control: constant inside each interval
    k = sol.mesh.interval_of(tt / sol.final_time)
    th = sol.sample("theta", tt)
    for kk in range(sol.mesh.intervals):
        assert np.ptp(th[k == kk]) == 0.0


def test_solution_reports_by_name_and_serialises_to_json():
    sol = solve(brachistochrone(), LGR(3), intervals=15)
    assert set(sol.states) == {"x", "y", "v"} and set(sol.controls) == {"theta"}
    assert sol.states["x"].shape == sol.t.shape
    assert sol.objective == pytest.approx(sum(sol.objective_terms.values()))
    assert set(sol.objective_terms) == {"time", "regulariser"}
    assert sol.constraint_violation < 1e-8
    assert sol.timings["solve_s"] >= sol.timings["nlp_eval_s"] >= 0
    assert sol.timings["build_s"] > 0
    text = json.dumps(sol.to_dict(), allow_nan=False)
    back = json.loads(text)
    assert back["status"] == sol.status and back["iterations"] == sol.iterations
    assert np.allclose(back["states"]["v"], sol.states["v"])


def test_iteration_callback_sees_every_iteration():
    seen = []
    sol = solve(brachistochrone(), LGR(3), intervals=15,
                callback=lambda it, f, pr, du: seen.append((it, f, pr, du)))
    assert sol.success
    # (Ipopt may report its final point once more)
    assert sol.iterations + 1 <= len(seen) <= sol.iterations + 2
    assert [s[0] for s in seen] == list(range(len(seen)))
    assert seen[-1][2] < 1e-8 and seen[-1][3] < 1e-6     # converged: primal and dual small
    assert seen[-1][1] == pytest.approx(sol.objective, rel=1e-9)


def test_jit_falls_back_with_a_message_when_no_compiler(monkeypatch):
    monkeypatch.setattr(jit_module.shutil, "which", lambda name: None)
    monkeypatch.setenv("CC", "no-such-compiler")
    with pytest.warns(RuntimeWarning, match="JIT"):
        sol = solve(brachistochrone(), LGR(3), intervals=10, jit=True)
    assert sol.success
    assert any("no C compiler" in m for m in sol.messages)


@pytest.mark.skipif(not jit_module.jit_available()[0], reason="no C compiler")
def test_jit_compiled_nlp_gives_the_same_optimum_and_is_cached(tmp_path):
    ref = solve(brachistochrone(), LGR(3), intervals=10)
    nlp = transcribe(brachistochrone(), LGR(3), 10)
    first = nlp.solve(jit=True, jit_cache=tmp_path)
    assert first.objective == pytest.approx(ref.objective, rel=1e-9)
    assert len(list(tmp_path.glob("*.so"))) == 1
    again = transcribe(brachistochrone(), LGR(3), 10).solve(jit=True, jit_cache=tmp_path)
    assert again.objective == pytest.approx(ref.objective, rel=1e-9)
    assert len(list(tmp_path.glob("*.so"))) == 1      # same problem -> same cached library


def test_bad_statements_raise_input_errors():
    ocp = OCP()
    x = ocp.state("x")
    with pytest.raises(InputError):
        ocp.state("x")
    with pytest.raises(InputError):
        ocp.control("u", lb=1, ub=0)
    z = ocp.algebraic("z")
    ocp.set_der(x, z)
    with pytest.raises(InputError, match="square"):
        ocp.canonical()
    with pytest.raises(InputError):
        LGR(10)
    with pytest.raises(InputError):
        Mesh([0, 0.5, 0.4, 1])


def test_a_single_phase_solution_lists_its_one_phase_with_the_statement_name_and_bound():
    from ski_ocp.ocp import OCP, solve
    o = OCP(name="climb")
    x, v = o.state("x"), o.state("v")
    u = o.control("u", lb=-1, ub=1)
    o.set_der(x, v)
    o.set_der(v, u)
    o.free_time(0.5, 5.0)
    o.subject_to_initial(x)
    o.subject_to_initial(v)
    o.subject_to_final(x - 0.01)
    o.subject_to_final(v)
    o.minimize_mayer(o.final_time)
    sol = solve(o, intervals=10)
    (phase,) = sol.phases
    assert phase.name == "climb" and phase.start == 0.0
    assert phase.duration == sol.final_time and phase.free
    # 0.01 m at |u| <= 1 takes 0.2 s: the duration sits at its lower bound
    assert phase.duration_active == "lower"
    assert abs(phase.duration - 0.5) < 1e-6
