"""Strength sensitivities (docs/MODELLING.md, "Strength sensitivities"): each generator's factor
on its T0 is an NLP constant, and the envelope theorem's derivative of the optimum along it
agrees with central finite differences of whole re-solves at T0 (1 +- 1 %), warm-started from
the optimum: the squat jump here, the whole jump with the torque generators under ``slow``."""

from __future__ import annotations

import dataclasses

import pytest

from ski_ocp.jumper import build
from ski_ocp.jumper.activation import SENSITIVITY_STEP, strength_sensitivity
from ski_ocp.jumper.jump import WholeJump, jump_numbers
from ski_ocp.jumper.squat import build_squat_jump, solve_squat_jump
from ski_ocp.jumper.strength import GENERATOR_NAMES, Strength
from ski_ocp.jumper.summary_lines import result_lines
from ski_ocp.ocp import LGR, solve
from ski_ocp.problems.loading import load

#: The named squat jump's strength scale (problems/squat-jump.yaml), on a coarser mesh here.
SCALE, INTERVALS = 1.7303, 10
#: The relative step of the finite differences: T0 (1 +- STEP).
STEP = 0.01
#: Agreement asked of the envelope sensitivity and the finite differences.
RTOL = 0.03
SQUAT_OPTIONS = {"print_level": 0, "sb": "yes", "tol": 1e-9, "max_iter": 1000,
                 "honor_original_bounds": "yes"}


def with_t0(strength: Strength, name: str, factor: float) -> Strength:
    """``strength`` with generator ``name``'s T0 times ``factor`` (the problem file's override,
    not the NLP constant: an independent way to the same jumper)."""
    table = dict(strength.generators)
    table[name] = dataclasses.replace(table[name], T0=table[name].T0 * factor)
    return Strength(table, strength.scale)


@pytest.fixture(scope="module")
def squat():
    """The squat jump's optimum, its sensitivities, and the heights re-solved at the knee's
    and the hip's extensor T0 (1 +- STEP) from it."""
    base = solve_squat_jump(SCALE, intervals=INTERVALS)
    sens = strength_sensitivity(base.solution, "jump_height_m")
    strength = Strength.default()
    resolved = {}
    for name in ("knee_ext", "hip_ext"):
        for sign in (+1, -1):
            resolved[name, sign] = solve_squat_jump(
                SCALE, with_t0(strength, name, 1.0 + sign * STEP), intervals=INTERVALS,
                guess=base.solution)
    return base, sens, resolved


@pytest.mark.parametrize("name", ["knee_ext", "hip_ext"])
def test_the_squat_jumps_height_sensitivity_agrees_with_central_differences_of_resolves(
        squat, name):
    _, sens, resolved = squat
    fd = (resolved[name, +1].height - resolved[name, -1].height) / (2.0 * STEP)
    assert sens["quantity"] == "jump_height_m"
    assert sens["generators"][name] == pytest.approx(SENSITIVITY_STEP * fd, rel=RTOL)
    # a stronger extensor jumps higher: a few millimetres per 10 %
    assert sens["generators"][name] > 1e-3


def test_a_strength_factor_on_the_nlp_is_the_generators_t0_times_it(squat):
    """The squat jump solved at the NLP constant ``strength_knee_ext`` = 1 + STEP reaches the
    optimum of the jumper whose knee extensor's T0 is 1 + STEP times larger."""
    base, _, resolved = squat
    sj = build_squat_jump(Strength.default().with_scale(SCALE))
    sol = solve(sj.ocp, LGR(3), intervals=INTERVALS, guess=base.solution,
                solver_options=SQUAT_OPTIONS, constants={"strength_knee_ext": 1.0 + STEP})
    assert sol.success
    assert sol.objective == pytest.approx(resolved["knee_ext", +1].solution.objective,
                                          rel=1e-7)


def test_each_joints_sensitivity_is_its_two_generators_together_and_the_joints_are_ranked(
        squat):
    _, sens, _ = squat
    assert set(sens["generators"]) == set(GENERATOR_NAMES)
    for joint, value in sens["joints"].items():
        assert value == pytest.approx(sens["generators"][f"{joint}_ext"]
                                      + sens["generators"][f"{joint}_flex"], rel=1e-12)
    ranked = [sens["joints"][j] for j in sens["joints_ranked"]]
    assert ranked == sorted(ranked, reverse=True)
    assert sens["largest_generator"] == max(sens["generators"], key=sens["generators"].get)


def test_no_generator_is_worth_a_negative_height(squat):
    """A stronger generator only widens what the jumper can do (every torque reachable with
    less activation, so at less cost): the optimum's objective cannot rise along its factor."""
    _, sens, _ = squat
    assert min(sens["generators"].values()) >= -1e-9


def test_the_solve_prints_the_joints_in_the_order_of_their_sensitivity(squat):
    _, sens, _ = squat
    lines = result_lines({"strength": {"sensitivity_m_per_10pct": sens}})
    assert "jump height per +10 %" in lines[0]
    printed = [line.split()[0] for line in lines[1:]]
    assert printed == sens["joints_ranked"]
    knee = next(line for line in lines if line.split()[0] == "knee")
    assert f"{sens['joints']['knee']:+.4f} m" in knee


@pytest.mark.slow
def test_the_whole_jumps_distance_sensitivity_agrees_with_central_differences_of_resolves():
    """The whole jump with the torque generators (jump-hubbard1989 on its coarse start's mesh,
    20 + 10 intervals, one start): the distance's envelope sensitivity to the knee's extensor
    (evaluated on the twin NLP with the strength factors) against re-solves of the jumper with
    that T0 times 1 +- STEP, each warm-started from the optimum with its multipliers."""
    mesh = ["transcription.intervals=20", "table.intervals=10", "guess.multistart=1"]
    problem = load("jump-hubbard1989", mesh)[0]
    wj = WholeJump(build.build_setup(problem))
    sol = wj.solve()
    assert sol.success
    twin = wj.strength_nlp()
    assert twin.same_structure(wj.nlp) and "strength_knee_ext" in twin.constant_slices
    assert not any(name.startswith("strength_") for name in wj.nlp.constant_slices)
    sens = strength_sensitivity(sol, "distance_m", twin)
    assert set(sens["generators"]) == set(GENERATOR_NAMES)
    name = "knee_ext"
    t0 = Strength.default().generators[name].T0
    distance = {}
    for sign in (+1, -1):
        other_problem = load("jump-hubbard1989", mesh + [
            f"strength.generators.{name}.T0={t0 * (1.0 + sign * STEP)!r}"])[0]
        other_wj = WholeJump(build.build_setup(other_problem))
        other = other_wj.solve(guess=sol)
        assert other.success
        # warm-started from the optimum: a few iterations, not the first solve's hundreds
        assert other.iterations < sol.iterations
        distance[sign] = jump_numbers(other_wj, other)["distance_m"]
    fd = (distance[+1] - distance[-1]) / (2.0 * STEP)
    assert sens["generators"][name] == pytest.approx(SENSITIVITY_STEP * fd, rel=RTOL)
