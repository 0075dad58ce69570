"""The flight's energy balance (joint work + air work = change of kinetic plus potential
energy) of a collocation solution: its residual is the collocation error of the energy, and
falls with the mesh at the transcription's order (docs/MODELLING.md, "Energy balances")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ski_ocp.app.run import run
from ski_ocp.jumper import build
from ski_ocp.jumper.jump import (
    WholeJump,
    best_start,
    flight_energy_by_interval,
    jump_numbers,
    sampled_guess,
)
from ski_ocp.jumper.optimal_flight import solve_rigid
from ski_ocp.problems.loading import load

#: LGR of degree 3 (the default transcription) integrates to order 2 s - 1 = 5.
ORDER = 5
#: The named whole jump with the box torque bounds, whose flight's residual is measured here.
BOX_WHOLE_JUMP = "jump-hubbard1989-box"


@pytest.fixture(scope="module")
def rigid_flights():
    """The five-link jumper's rigid flight from Table 3's take-off (its best omega) on 10, 20
    and 40 intervals: a smooth motion."""
    out = {}
    for n in (10, 20, 40):
        problem = load("hubbard1989-rigid-omega", [f"transcription.intervals={n}",
                                                   "jumper.knee=true"])[0]
        setup = build.build_setup(problem)
        solved = solve_rigid(setup, ("omega",))
        assert solved.solution.success
        out[n] = (solved, setup.jumper)
    return out


def test_a_smooth_flights_energy_residual_falls_at_the_transcriptions_order(rigid_flights):
    balance = {n: flight_energy_by_interval(s.solution, s.statement, jumper)
               for n, (s, jumper) in rigid_flights.items()}
    residual = {n: abs(b.residual.sum()) for n, b in balance.items()}
    for coarse, fine in ((10, 20), (20, 40)):
        observed = math.log2(residual[coarse] / residual[fine])
        assert ORDER - 1 < observed < ORDER + 1, (residual, observed)
    # the air does the work (about -14.7 kJ over the flight), closed to a millijoule on 40
    # intervals; where the motion is resolved each interval's residual is of the size of the
    # collocation error of its energy
    assert abs(balance[40].energy_change.sum()) > 1e4
    assert residual[40] < 1e-3
    for b in balance.values():
        assert np.max(np.abs(b.residual)) < 10 * np.max(np.abs(b.collocation_error)) + 1e-9


def test_the_table_phases_energy_residual_falls_at_the_transcriptions_order():
    """The table phase alone (maximising the take-off's normal velocity) on 10, 20 and 40
    intervals: joint work + friction + air work = ΔE, closing at order 5 (its index-2 slack
    inside the collocation error)."""
    residual, work = {}, {}
    for n in (10, 20, 40):
        s = run(load("jump-hubbard1989-box", ["task=table", "objective.kind=max-normal-velocity",
                                          f"table.intervals={n}"])[0]).summary
        assert s["success"]
        residual[n] = abs(s["energy_balance_residual_J"]["table"])
        work[n] = sum(abs(w) for w in s["joint_work_table_J"].values())
    for coarse, fine in ((10, 20), (20, 40)):
        observed = math.log2(residual[coarse] / residual[fine])
        assert ORDER - 1 < observed < ORDER + 1, (residual, observed)
    assert residual[20] < 1e-5 * work[20]


@pytest.fixture(scope="module")
def whole_jumps():
    """The whole jump on its named mesh (60 flight intervals) and on twice as many, started
    from the named mesh's optimum."""
    out = {}
    for n in (60, 120):
        problem = load(BOX_WHOLE_JUMP, [f"transcription.intervals={n}"])[0]
        wj = WholeJump(build.build_setup(problem))
        if n == 60:
            sol = best_start(wj).solution
        else:
            coarse = out[60][1]
            sol = wj.solve(guess={name: sampled_guess(coarse.phase(name))
                                  for name in ("table", "flight")})
        assert sol.success
        out[n] = (wj, sol)
    return out


@pytest.mark.slow
def test_the_whole_jumps_flight_residual_is_its_collocation_error_and_falls_with_the_mesh(
        whole_jumps):
    """On 60 intervals the flight's residual (about 10 J against 17 kJ of air work) sits in
    the first intervals after the edge, where the jumper whips the knee to its bound and back
    within 0.3 s on 0.06 s intervals, and it is as large as the energy's collocation error
    there; on 120 intervals, which resolve that motion, it falls by more than the
    transcription's order promises a smooth motion."""
    numbers = {n: jump_numbers(wj, sol) for n, (wj, sol) in whole_jumps.items()}
    residual = {n: nums["energy_balance_residual_J"]["flight"] for n, nums in numbers.items()}
    wj, sol = whole_jumps[60]
    e = flight_energy_by_interval(sol.phase("flight"), wj.flight, wj.jumper)
    assert e.residual.sum() == pytest.approx(residual[60], abs=1e-6)
    early = e.t < 0.4
    assert np.sum(np.abs(e.residual[early])) > 0.9 * np.sum(np.abs(e.residual))
    ratio = np.sum(np.abs(e.residual)) / np.sum(np.abs(e.collocation_error))
    assert 1 / 3 < ratio < 3, ratio
    assert abs(residual[120]) < abs(residual[60]) / 2 ** (ORDER - 1), residual
    # the optimum itself barely moves: the named mesh's distance is within 1 cm of the finer
    assert numbers[60]["distance_m"] == pytest.approx(numbers[120]["distance_m"], abs=0.01)
