"""Whole jumps continued along the in-run speed (``jumper/jump.py``, ``JumpChain``;
docs/CONTINUATION.md, "Whole jumps"): a prediction from the converged neighbour, the Newton
corrector tried on the two-phase NLP and Ipopt from the predicted primal point where Newton is
not accepted, and the sweep's branch check at the chain's end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ski_ocp.jumper.jump import WholeJump, jump_numbers
from ski_ocp.jumper.statements import ipopt_options, state_names
from ski_ocp.jumper.table import start_state
from ski_ocp.ocp.continuation import Continuation, PrimalDual
from ski_ocp.problems.loading import load

# the box whole jump on a coarse mesh, one start: a few seconds a solve
COARSE = ["strength.model=box", "transcription.intervals=20", "table.intervals=10",
          "guess.multistart=1"]


@pytest.fixture(scope="module")
def continued():
    """The coarse box whole jump solved cold at 23.5 m/s and continued to 23.6 m/s."""
    problem = load("jump-hubbard1989", COARSE + ["inrun.speed=23.5"])[0]
    wj = WholeJump(problem)
    cold = wj.solve(constants=wj.constants(speed=23.5))
    assert cold.success, cold.status
    cont = Continuation(wj.nlp, ipopt_options(problem), predictor="auto", corrector="newton",
                        ipopt_start="primal")
    warm, rec = cont.step(cold, cont.constants_vector(wj.constants(speed=23.6)))
    return wj, cont, warm, rec


def test_a_continued_whole_jump_starts_at_its_own_in_run_speed(continued):
    wj, _, warm, rec = continued
    assert warm is not None and warm.success, rec.notes
    q0, qd0 = start_state(wj.jumper, wj.table, 23.6, wj.problem.inrun.start_distance,
                          wj.problem.inrun.crouch_deg)
    table = warm.phase("table")
    q_names, qd_names, _ = state_names(wj.jumper)
    q = np.array([np.ravel(table.states[n])[0] for n in q_names])
    qd = np.array([np.ravel(table.states[n])[0] for n in qd_names])
    assert np.max(np.abs(q - np.ravel(q0))) < 1e-9
    assert np.max(np.abs(qd - np.ravel(qd0))) < 1e-9


def test_the_newton_corrector_is_tried_on_the_two_phase_whole_jump(continued):
    _, _, _, rec = continued
    # Newton's steps are counted in the point's iterations, whether its point was taken or
    # Ipopt's (the record says which and, where Ipopt's, why)
    assert rec.newton_iterations is not None and rec.newton_iterations >= 1
    assert rec.iterations >= rec.newton_iterations
    assert rec.method == "newton" or any("Newton corrector not accepted" in n
                                         for n in rec.notes), rec.notes


def test_a_continued_whole_jump_is_the_optimum_ipopt_reaches_from_it(continued):
    wj, cont, warm, _ = continued
    # tightened from its own primal-dual point, it moves by less than a micrometre
    tight = cont.correct(PrimalDual.of(warm), tol=1e-10)
    assert tight.success
    assert abs(jump_numbers(wj, tight)["distance_m"]
               - jump_numbers(wj, warm)["distance_m"]) < 1e-6


@pytest.mark.slow
def test_a_continued_whole_jump_chain_ends_no_worse_than_a_cold_solve_there(tmp_path):
    """The sweep's branch check on a whole-jump chain: its last point is solved cold too, and
    the point the sweep keeps there is the better of the two (a chain that followed a worse
    branch is restarted from the cold one)."""
    import ski_ocp
    out = tmp_path / "s"
    sweep = ski_ocp.sweep("jump-hubbard1989", vary={"inrun.speed": "23.5:24:0.25"},
                          overrides=COARSE, out=out, figures=False, sensitivity=False)
    points = {row["key"]: json.loads((out / "points" / f"{row['key']}.json").read_text())
              for row in sweep.rows}
    assert all(p["success"] for p in points.values())
    warm = [p for p in points.values() if p["start"] != "cold"]
    assert warm and all(p["predictor"] and p["newton_iterations"] for p in warm
                        if not p.get("restarted"))
    last = points["inrun.speed=24"]
    check = last["branch_check"]
    assert check["cold_objective"] is not None and check["continued_objective"] is not None
    assert last["objective"] <= check["cold_objective"] + 1e-7 * abs(check["cold_objective"])
