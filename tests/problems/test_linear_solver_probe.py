"""The linear-solver probe (``problems/ipopt.py``) starts child processes: never for the
default MUMPS (every dumped problem names it, and sweep workers re-validate dumped problems),
and at most once per process for any other name."""

from __future__ import annotations

import pytest

from ski_ocp import problems
from ski_ocp.errors import InputError
from ski_ocp.problems import ipopt


@pytest.fixture
def counted_probes(monkeypatch):
    calls = []

    def fake_probe(names):
        calls.append(tuple(names))
        return {name: name != "ma57" for name in names}
    monkeypatch.setattr(ipopt, "_probe", fake_probe)
    ipopt._loads.cache_clear()
    ipopt.available_linear_solvers.cache_clear()
    yield calls
    ipopt._loads.cache_clear()
    ipopt.available_linear_solvers.cache_clear()


def test_revalidating_a_dumped_problem_with_mumps_starts_no_probe(counted_probes):
    problem, _ = problems.load("hubbard1989-optimal")
    data = problem.model_dump(mode="json")
    assert data["solver"]["linear_solver"] == "mumps"
    data["solver"]["options"] = {"linear_solver": "mumps"}
    for _ in range(3):
        problems.validate(data)
    assert counted_probes == []


def test_another_linear_solver_is_probed_once_per_process(counted_probes):
    problem, _ = problems.load("hubbard1989-optimal")
    data = problem.model_dump(mode="json")
    data["solver"]["linear_solver"] = "ma27"
    for _ in range(3):
        problems.validate(data)
    assert counted_probes == [("ma27",)]


def test_a_linear_solver_that_does_not_load_is_one_line_naming_the_field(counted_probes):
    problem, _ = problems.load("hubbard1989-optimal")
    data = problem.model_dump(mode="json")
    data["solver"]["linear_solver"] = "ma57"
    with pytest.raises(InputError) as err:
        problems.validate(data)
    assert "solver.linear_solver" in str(err.value) and "ma57" in str(err.value)
    assert "\n" not in str(err.value)
