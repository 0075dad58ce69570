"""Every task's result carries a solution (``Result.solution``, never None) that answers the
calls of ``results.contract.SolutionLike``: its names, a variable sampled by name at times on
its horizon, ``KeyError`` for an unknown name, ``ValueError`` for a time past the horizon, and
phases that tile the horizon. A task that solves no optimal control problem (a forward
simulation, inverse dynamics, a replay) answers from its own trajectory, as ``open_result``
answers from the folder it is saved to."""

from __future__ import annotations

import numpy as np
import pytest

import ski_ocp
from ski_ocp import problems
from ski_ocp.app.sports import SPORTS
from ski_ocp.results.contract import SolutionLike

#: overrides beyond the coarse mesh that keep a task's solve short
EXTRA = {"jump": ["table.intervals=8", "guess.multistart=1"]}
#: a task no named problem declares, or one run from another named problem than the first
#: that declares it: run from that problem, so overridden
DERIVED = {"table": ("jump-hubbard1989-box", ["task=table",
                                              "objective.kind=max-normal-velocity",
                                              "table.intervals=10"]),
           # the box whole jump: the generators' take some 900 iterations
           # (tests/jumper/test_jump_strength.py)
           "jump": ("jump-hubbard1989-box", ["table.intervals=8", "guess.multistart=1"])}
#: the tasks of the registry, every one
TASKS = sorted((model, task) for model, sport in SPORTS.items() for task in sport.tasks)


def _named_problem_of(task: str) -> tuple[str, list[str]]:
    """The first named problem (by name) whose task is ``task``, with its extra overrides."""
    if task in DERIVED:
        return DERIVED[task]
    for name in sorted(problems.named_problems()):
        if ski_ocp.load(name).task == task:
            return name, EXTRA.get(task, [])
    raise AssertionError(f"no named problem declares the task {task!r}; name one in DERIVED")


@pytest.fixture(scope="module")
def results(coarse):
    """``results(task)``: the task's named problem solved (or simulated) once, on the coarse
    mesh."""
    made = {}

    def result(task: str):
        if task not in made:
            name, extra = _named_problem_of(task)
            problem = ski_ocp.load(name, extra)
            assert problem.task == task
            mesh = [] if task in ("simulate", "replay") else coarse(problem.model)
            made[task] = ski_ocp.solve(problem, mesh)
        return made[task]
    return result


@pytest.mark.parametrize("model, task", TASKS, ids=[t for _, t in TASKS])
def test_every_tasks_solution_answers_the_contract(model, task, results):
    result = results(task)
    assert result.kind == model and result.task == task
    sol = result.solution
    assert sol is not None and isinstance(sol, SolutionLike)
    assert isinstance(sol.status, str) and sol.status == result.status
    assert sol.success is result.success is True

    names = sol.names
    assert names and all(isinstance(n, str) for n in names)
    T = sol.final_time
    assert np.isfinite(T) and T > 0
    values = np.asarray(sol.sample(names[0], [0.0, T]), dtype=float)
    assert values.size >= 2 and np.all(np.isfinite(values))

    with pytest.raises(KeyError) as err:
        sol.sample("no-such-variable", [0.0])
    assert names[0] in str(err.value)          # the message lists the known names
    with pytest.raises(ValueError):
        sol.sample(names[0], [T * 1.01 + 0.1])

    phases = list(sol.phases)
    assert phases and phases[0].start == pytest.approx(0.0, abs=1e-9)
    for a, b in zip(phases, phases[1:]):
        assert b.start == pytest.approx(a.end, abs=1e-9)
    assert phases[-1].end == pytest.approx(T, abs=1e-6)
    assert [p.name for p in phases] == [p["name"] for p in result.summary["phases"]]


def test_a_simulations_solution_samples_as_its_saved_folder_does(results, tmp_path):
    result = results("simulate")
    again = ski_ocp.open_result(result.save(tmp_path / "rigid", figures=False)).solution
    sol = result.solution
    assert sol.names == again.names and sol.final_time == pytest.approx(again.final_time)
    assert [p.name for p in sol.phases] == [p.name for p in again.phases]
    assert [x for p in sol.phases for x in (p.start, p.end)] == pytest.approx(
        [x for p in again.phases for x in (p.start, p.end)])
    t = np.linspace(0.0, sol.final_time, 37)
    for name in ("x", "th1", "Ta"):
        assert sol.sample(name, t) == pytest.approx(again.sample(name, t), rel=1e-6, abs=1e-9)
