"""The result contract (ocp/trajectory.py): a single-phase Solution and a MultiPhaseSolution
answer the same calls with the same errors, and the contract's module loads without casadi."""

import subprocess
import sys

import numpy as np
import pytest

from ski_ocp.ocp import LGR, CollocationNLP, examples
from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseOCP
from ski_ocp.ocp.trajectory import PhaseInfo, Trajectory

G = 9.81


def brachistochrone():
    return examples.brachistochrone(2.0, 1.0, G, name="slide")


@pytest.fixture(scope="module")
def solutions():
    """The same problem solved as one phase and as a multi-phase problem of that one phase."""
    single = CollocationNLP(brachistochrone(), LGR(3), 12).solve(solver_options={"tol": 1e-10})
    mp = MultiPhaseOCP()
    mp.add_phase("slide", brachistochrone(), LGR(3), 12)
    multi = MultiPhaseNLP(mp).solve(solver_options={"tol": 1e-10})
    assert single.success and multi.success
    return {"single": single, "multi": multi}


KINDS = ["single", "multi"]


@pytest.mark.parametrize("kind", KINDS)
def test_every_solution_is_a_trajectory_with_status_and_phases(solutions, kind):
    sol = solutions[kind]
    assert isinstance(sol, Trajectory)
    assert isinstance(sol.status, str) and sol.success is True
    assert isinstance(sol.iterations, int) and sol.iterations > 0
    assert np.isfinite(sol.objective)
    assert all(isinstance(p, PhaseInfo) for p in sol.phases)
    assert [p.name for p in sol.phases] == ["slide"]
    assert sol.phases[0].start == 0.0
    assert sol.phases[-1].end == pytest.approx(sol.final_time, abs=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_every_known_name_samples_over_the_whole_horizon(solutions, kind):
    sol = solutions[kind]
    t = np.linspace(0.0, sol.final_time, 9)
    for name in sol.names:
        assert np.asarray(sol.sample(name, t)).shape[0] == t.size


def test_one_phase_and_many_phases_know_the_same_names_and_sample_alike(solutions):
    single, multi = solutions["single"], solutions["multi"]
    assert single.names == multi.names
    assert multi.final_time == pytest.approx(single.final_time, abs=1e-9)
    t = np.linspace(0.0, single.final_time, 7)
    for name in single.names:
        assert np.allclose(single.sample(name, t), multi.sample(name, t), atol=1e-8)


@pytest.mark.parametrize("kind", KINDS)
def test_an_unknown_name_raises_key_error_listing_the_known_names(solutions, kind):
    sol = solutions[kind]
    with pytest.raises(KeyError) as err:
        sol.sample("altitude", 0.1)
    message = str(err.value)
    assert "altitude" in message
    assert all(name in message for name in sol.names)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("where", ["before", "after", "nan"])
def test_a_time_outside_the_horizon_raises_value_error(solutions, kind, where):
    sol = solutions[kind]
    t = {"before": -0.1, "after": sol.final_time + 0.1, "nan": np.nan}[where]
    with pytest.raises(ValueError, match="outside the horizon"):
        sol.sample("x", [0.0, t])


@pytest.mark.parametrize("kind", KINDS)
def test_an_unknown_name_raises_key_error_at_any_time(solutions, kind):
    """The name is checked first: a caller catching bad times (ValueError) never swallows a
    bad name, whatever the times."""
    sol = solutions[kind]
    with pytest.raises(KeyError):
        sol.sample("altitude", [sol.final_time + 1.0])


def test_the_contract_module_loads_without_casadi():
    code = ("import sys, importlib.util, pathlib; import ski_ocp; "
            "p = pathlib.Path(ski_ocp.__file__).parent / 'ocp' / 'trajectory.py'; "
            "spec = importlib.util.spec_from_file_location('trajectory', p); "
            "m = importlib.util.module_from_spec(spec); sys.modules['trajectory'] = m; "
            "spec.loader.exec_module(m); "
            "assert m.Trajectory and 'casadi' not in sys.modules, sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)
