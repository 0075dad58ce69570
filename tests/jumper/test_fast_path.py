"""The fast path of the OCP engine against independent evaluations of the same NLP.

- mapped interval derivatives (the default) vs the whole NLP inlined in SX (``assembly='plain'``)
  on the jumper's hubbard1989-optimal (the tests' coarse mesh: the plain path's symbolic
  Hessian of the whole NLP is slow at the default 60 intervals);
- implicit multibody dynamics (der(qd) as algebraics) vs explicit qd' = M^-1 (Q - b): the same
  collocation equations at the same points, so the same discrete optimum;
- compiled (JIT) interval functions vs interpreted ones, the on-disk cache, the background
  compile of ``jit='auto'``, and the fallback with a message when there is no C compiler.
"""

import importlib
import time

import casadi as ca
import numpy as np
import pytest

from ski_ocp import problems
from ski_ocp.jumper import build, guess, statements, tables
from ski_ocp.ocp import LGR, OCP, CollocationNLP, transcribe

jit_module = importlib.import_module("ski_ocp.ocp.jit")


def _jumper_nlp(coarse, sets=(), assembly="mapped"):
    problem, _ = problems.load("hubbard1989-optimal", list(coarse("jumper")) + list(sets))
    jumper, hill, takeoff = build.jumper(problem), build.hill(problem), build.takeoff(problem)
    rigid = guess.rigid_guess(jumper, hill, takeoff)
    jo = statements.build_optimal(problem, jumper, hill, takeoff, rigid.flight_time)
    nlp = CollocationNLP(jo.ocp, statements.transcription_of(problem),
                         intervals=problem.transcription.intervals, assembly=assembly)
    return problem, jumper, hill, nlp, guess.guess_from_flight(jumper, rigid)


def _distance(jumper, hill, sol):
    return tables.distance_of(jumper, hill, sol)


@pytest.fixture(scope="module")
def mapped_optimum(coarse):
    problem, jumper, hill, nlp, guess = _jumper_nlp(coarse)
    sol = nlp.solve(guess=guess, solver_options=statements.ipopt_options(problem), jit=False)
    assert sol.success
    return sol, _distance(jumper, hill, sol)


def test_mapped_and_plain_assembly_reach_the_same_jumper_optimum(mapped_optimum, coarse):
    sol, d_mapped = mapped_optimum
    problem, jumper, hill, nlp, guess = _jumper_nlp(coarse, assembly="plain")
    plain = nlp.solve(guess=guess, solver_options=statements.ipopt_options(problem))
    assert plain.success
    d_plain = _distance(jumper, hill, plain)
    assert abs(d_plain - d_mapped) <= 1e-6 * d_mapped
    assert plain.final_time == pytest.approx(sol.final_time, rel=1e-6)
    # the flights themselves, not only their end: the torque histories agree
    for name in statements.U_NAMES:
        assert np.max(np.abs(plain.controls[name] - sol.controls[name])) < 1e-3 * 300


def test_explicit_and_implicit_dynamics_collocate_the_same_flight(mapped_optimum, coarse):
    sol, d_implicit = mapped_optimum
    problem, jumper, hill, nlp, guess = _jumper_nlp(coarse, ["transcription.dynamics=explicit"])
    assert nlp.canon.nz == 0            # no der(qd) unknowns: qd' = M^-1 (Q - b)
    explicit = nlp.solve(guess=guess, solver_options=statements.ipopt_options(problem),
                         jit=False)
    assert explicit.success
    assert abs(_distance(jumper, hill, explicit) - d_implicit) <= 1e-6 * d_implicit


def _small_ocp(x_end=2.0):
    """Brachistochrone with a free final time (a constant end point, as sweeps use)."""
    ocp = OCP()
    x, y = ocp.state("x"), ocp.state("y")
    v = ocp.state("v", lb=0)
    th = ocp.control("theta", lb=0, ub=np.pi, init=1.0)
    xe = ocp.constant("x_end", value=x_end)
    ocp.set_der(x, v * ca.sin(th))
    ocp.set_der(y, v * ca.cos(th))
    ocp.set_der(v, 9.81 * ca.cos(th))
    ocp.free_time(0.1, 5.0, init=1.0)
    for s in (x, y, v):
        ocp.initial_state(s, 0.0)
    ocp.subject_to_final(x - xe, 0.0, 0.0)
    ocp.subject_to_final(y, 1.0, 1.0)
    ocp.minimize_mayer(ocp.final_time, name="time")
    return ocp


@pytest.mark.skipif(not jit_module.jit_available()[0], reason="no C compiler")
def test_compiled_interval_functions_give_the_interpreted_optimum_and_are_cached(tmp_path):
    ref = transcribe(_small_ocp(), LGR(3), 10).solve(jit=False)
    nlp = transcribe(_small_ocp(), LGR(3), 10)
    first = nlp.solve(jit=True, jit_cache=tmp_path)
    assert any("compiled in" in m for m in first.messages)
    assert first.objective == pytest.approx(ref.objective, rel=1e-9)
    assert first.iterations == ref.iterations          # same derivatives, same iterates
    libs = list(tmp_path.glob("*.so"))
    assert len(libs) == 1
    # another take-off constant: same functions, same library, no compile
    other = transcribe(_small_ocp(), LGR(3), 10).solve(jit="auto", jit_cache=tmp_path,
                                                       constants={"x_end": 2.5})
    assert any("compiled in" in m for m in other.messages)
    assert list(tmp_path.glob("*.so")) == libs
    assert other.objective > ref.objective              # farther: a longer descent


@pytest.mark.skipif(not jit_module.jit_available()[0], reason="no C compiler")
def test_auto_jit_solves_interpreted_while_the_library_compiles_in_the_background(tmp_path):
    ref = transcribe(_small_ocp(), LGR(3), 8).solve(jit=False)
    cold = transcribe(_small_ocp(), LGR(3), 8).solve(jit="auto", jit_cache=tmp_path)
    assert any("background" in m for m in cold.messages)
    assert cold.objective == pytest.approx(ref.objective, rel=1e-12)   # interpreted
    deadline = time.time() + 120
    while not list(tmp_path.glob("*.so")) and time.time() < deadline:
        time.sleep(0.2)
    assert len(list(tmp_path.glob("*.so"))) == 1
    assert not list(tmp_path.glob("*.building"))        # the lock went with the build
    warm = transcribe(_small_ocp(), LGR(3), 8).solve(jit="auto", jit_cache=tmp_path)
    assert any("compiled in" in m for m in warm.messages)
    assert warm.objective == pytest.approx(ref.objective, rel=1e-9)


@pytest.mark.skipif(not jit_module.jit_available()[0], reason="no C compiler")
def test_cached_jit_uses_a_compiled_library_and_never_starts_a_compile(tmp_path):
    # 'cached' (the skier's reading of solver.jit: auto): interpreted while the cache has no
    # library, and nothing is compiled, in the background or otherwise; compiled once there is
    ref = transcribe(_small_ocp(), LGR(3), 8).solve(jit=False)
    before = transcribe(_small_ocp(), LGR(3), 8).solve(jit="cached", jit_cache=tmp_path)
    assert any("no compiled library" in m for m in before.messages)
    assert before.objective == pytest.approx(ref.objective, rel=1e-12)
    assert not jit_module.background_running() and not list(tmp_path.glob("*"))
    transcribe(_small_ocp(), LGR(3), 8).solve(jit=True, jit_cache=tmp_path)
    after = transcribe(_small_ocp(), LGR(3), 8).solve(jit="cached", jit_cache=tmp_path)
    assert any("compiled in" in m for m in after.messages)
    assert after.objective == pytest.approx(ref.objective, rel=1e-9)


def test_jit_without_a_compiler_falls_back_with_a_message(monkeypatch, tmp_path):
    ref = transcribe(_small_ocp(), LGR(3), 8).solve(jit=False)
    monkeypatch.setattr(jit_module.shutil, "which", lambda name: None)
    monkeypatch.setenv("CC", "no-such-compiler")
    with pytest.warns(RuntimeWarning, match="JIT"):
        forced = transcribe(_small_ocp(), LGR(3), 8).solve(jit=True, jit_cache=tmp_path)
    assert forced.success and any("no C compiler" in m for m in forced.messages)
    assert forced.objective == pytest.approx(ref.objective, rel=1e-12)
    # 'auto' (the problems' default) says so in the messages, without a warning
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        auto = transcribe(_small_ocp(), LGR(3), 8).solve(jit="auto", jit_cache=tmp_path)
    assert auto.success and any("unavailable" in m for m in auto.messages)
    assert not list(tmp_path.glob("*"))                  # nothing half-built left behind
