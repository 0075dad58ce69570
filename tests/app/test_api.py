"""The public Python API (``ski_ocp``): load with overrides, solver options as keywords, a
result read back from its folder that samples like the solve, sampling that refuses what it
cannot answer, short reprs without array comparisons, figures in memory, one folder writer for
the API and the CLI, a sweep of an in-memory problem that records that problem."""

from __future__ import annotations

import copy
import json
import warnings

import numpy as np
import pytest

import ski_ocp
from ski_ocp.app.cli import main


@pytest.fixture(scope="module")
def solved(coarse):
    """The optimal flight on the coarse mesh, solved through the API."""
    return ski_ocp.solve("hubbard1989-optimal", coarse("jumper"))


@pytest.fixture(scope="module")
def saved(solved, tmp_path_factory):
    folder = tmp_path_factory.mktemp("api") / "run"
    output = solved.summary.get("output")
    where = solved.save(folder, figures=False)
    solved.summary["output"] = output
    return where


def test_the_package_exports_the_public_names():
    from ski_ocp.app import api, api_sweep
    from ski_ocp.errors import InputError, SolverError
    exported = {"Result": api.Result, "SweepResult": api_sweep.SweepResult,
                "InputError": InputError, "SolverError": SolverError, "load": api.load,
                "solve": api.solve, "open_result": api.open_result, "sweep": api_sweep.sweep}
    for name, obj in exported.items():
        assert name in ski_ocp.__all__ and getattr(ski_ocp, name) is obj, name
    assert {"Problem", "Solution"} <= set(ski_ocp.__all__) <= set(dir(ski_ocp))
    assert issubclass(ski_ocp.InputError, ValueError)
    assert isinstance(ski_ocp.load("hubbard1989-optimal"), ski_ocp.Problem)
    with pytest.raises(AttributeError):
        ski_ocp.no_such_name  # noqa: B018


def test_overrides_reach_the_problem_and_set_is_a_deprecated_alias():
    new = ski_ocp.load("hubbard1989-optimal", overrides={"takeoff.vy": -0.5})
    with pytest.warns(DeprecationWarning, match="overrides="):
        old = ski_ocp.load("hubbard1989-optimal", set={"takeoff.vy": -0.5})
    assert new.takeoff.vy == old.takeoff.vy == -0.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ski_ocp.load(new, overrides={"takeoff.vx": 23.0})   # no warning without set=


def test_solver_keywords_limit_the_solve_and_check_raises_solver_error(coarse):
    failed = ski_ocp.solve("hubbard1989-optimal", coarse("jumper"), max_iter=2)
    assert not failed.success and failed.summary["iterations"] <= 2
    with pytest.raises(ski_ocp.SolverError) as err:
        ski_ocp.solve("hubbard1989-optimal", coarse("jumper"), max_iter=2, check=True)
    assert "did not converge" in str(err.value) and "\n" not in str(err.value)


def test_a_bad_solver_keyword_is_one_input_error_line(coarse):
    with pytest.raises(ski_ocp.InputError) as err:
        ski_ocp.solve("hubbard1989-optimal", coarse("jumper"), ipopt_options={"bogus_tol": 1})
    assert "solver.options" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ski_ocp.InputError, match="solver.max_iter"):
        ski_ocp.solve("hubbard1989-optimal", max_iter=0)


def test_an_opened_result_samples_like_the_solve_without_re_solving(solved, saved):
    again = ski_ocp.open_result(saved)
    assert again.success and again.summary["distance_m"] == pytest.approx(
        solved.summary["distance_m"], abs=1e-9)
    tf = solved.solution.final_time
    t = np.linspace(0.0, tf, 37)
    for name in ("th1", "th4", "x", "Ta"):
        live, back = solved.solution.sample(name, t), again.solution.sample(name, t)
        scale = max(float(np.ptp(live)), 1e-3)
        # linear between 401 saved samples: close to the collocation polynomials
        assert np.max(np.abs(live - back)) < 1e-3 * scale, name
    assert "hill.csv" in again.tables and again.units["x"] == "m"


@pytest.mark.parametrize("which", ["live", "saved"])
def test_sampling_refuses_times_outside_the_horizon_and_unknown_names(which, solved, saved):
    sol = solved.solution if which == "live" else ski_ocp.open_result(saved).solution
    tf = float(sol.t[-1])
    sol.sample("th1", [0.0, tf * (1 + 1e-12)])          # rounding at the end is accepted
    for t in (-0.01, tf * 1.01, np.nan):
        with pytest.raises(ValueError, match="outside"):
            sol.sample("th1", t)
    with pytest.raises(KeyError) as err:
        sol.sample("th9", 0.0)
    assert "th9" in str(err.value) and "th1" in str(err.value)


def test_solutions_and_results_have_short_reprs_and_compare_by_identity(solved):
    for obj in (solved, solved.solution):
        text = repr(obj)
        assert "\n" not in text and len(text) < 400 and "array(" not in text
        twin = copy.copy(obj)            # the same content, another object: not equal
        assert twin is not obj and twin != obj and not twin == obj
    other = ski_ocp.solve("hubbard1989-rigid")
    assert (solved == other) is False and (solved.solution == other.solution) is False


def test_damaged_result_folders_are_one_input_error_line(saved, tmp_path):
    import shutil
    cases = {}
    cases["missing"] = tmp_path / "nowhere"
    (tmp_path / "a-file").write_text("x")
    cases["a file"] = tmp_path / "a-file"
    for name, damage in (("json", ("solution.json", "{not json")),
                         ("csv", ("trajectory.csv", "t,x\n0,1\nbad")),
                         ("no t", ("trajectory.csv", "x,y\n0,1\n1,2\n"))):
        folder = tmp_path / name
        shutil.copytree(saved, folder)
        (folder / damage[0]).write_text(damage[1])
        cases[name] = folder
    for name, folder in cases.items():
        with pytest.raises(ski_ocp.InputError) as err:
            ski_ocp.open_result(folder)
        assert "\n" not in str(err.value) and folder.name in str(err.value), name


def test_figures_are_matplotlib_figures_in_memory_without_pyplot(solved, tmp_path,
                                                                 monkeypatch):
    from matplotlib.figure import Figure
    monkeypatch.chdir(tmp_path)
    output = solved.summary.get("output")
    figures = solved.figures()
    assert {"trajectory", "angles", "torques"} <= set(figures)
    assert all(isinstance(f, Figure) and f.axes for f in figures.values())
    assert solved.summary.get("output") == output and list(tmp_path.iterdir()) == []
    pyplot = __import__("sys").modules.get("matplotlib.pyplot")
    assert pyplot is None or not any(f is pyplot.figure(n) for n in pyplot.get_fignums()
                                     for f in figures.values())


def test_the_api_and_the_cli_write_the_same_folder(solved, saved, tmp_path, coarse):
    out = tmp_path / "cli"
    argv = ["solve", "hubbard1989-optimal", "--no-figures", "--quiet", "--out", str(out)]
    assert main(argv + [a for o in coarse("jumper") for a in ("--set", o)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in saved.iterdir())
    assert (out / "trajectory.csv").read_text() == (saved / "trajectory.csv").read_text()
    a, b = (json.loads((d / "solution.json").read_text()) for d in (out, saved))
    assert a["distance_m"] == b["distance_m"]


def test_a_sweep_of_an_in_memory_problem_records_that_problem(tmp_path, coarse):
    problem = ski_ocp.load("hubbard1989-optimal", coarse("jumper") + ["takeoff.vy=-0.4"])
    result = ski_ocp.sweep(problem, vary={"takeoff.vx": [23.0, 23.5]}, out=tmp_path / "sw",
                           figures=False, sensitivity=False)
    assert not result.failed
    recorded = tmp_path / "sw" / "problem.yaml"
    assert ski_ocp.load(recorded).model_dump() == problem.model_dump()
    assert "problem.yaml" in (tmp_path / "sw" / "README.md").read_text()
    assert "ski_ocp-sweep-" not in (tmp_path / "sw" / "README.md").read_text()


# -- one result contract: every solution a result carries answers the same calls ------------
@pytest.fixture(scope="module")
def jumped(coarse):
    """The whole jump (two phases) on a coarse mesh, solved through the API."""
    return ski_ocp.solve("jump-hubbard1989-box", coarse("jumper") + ["table.intervals=8",
                                                                  "guess.multistart=1"])


@pytest.fixture(scope="module")
def jump_saved(jumped, tmp_path_factory):
    return jumped.save(tmp_path_factory.mktemp("api") / "jump", figures=False)


CONTRACT_CASES = ["single-phase", "saved", "saved multi-phase", "multi-phase"]


@pytest.mark.parametrize("which", CONTRACT_CASES)
def test_every_solution_answers_the_same_calls_with_the_same_errors(which, solved, saved,
                                                                    jumped, jump_saved):
    from ski_ocp.results.contract import SolutionLike
    sol = {"single-phase": lambda: solved.solution, "multi-phase": lambda: jumped.solution,
           "saved": lambda: ski_ocp.open_result(saved).solution,
           "saved multi-phase": lambda: ski_ocp.open_result(jump_saved).solution}[which]()
    assert isinstance(sol, SolutionLike)
    assert "th1" in sol.names and sol.success is True and isinstance(sol.status, str)
    phases = sol.phases
    expected = ["table", "flight"] if "multi" in which else ["flight"]
    assert [p.name for p in phases] == expected
    for a, b in zip(phases, phases[1:]):
        assert b.start == pytest.approx(a.end, abs=1e-9)
    start, end = phases[0].start, phases[-1].end
    assert end - start == pytest.approx(sol.final_time, abs=1e-9)
    inside = np.linspace(start, end, 7)
    assert np.all(np.isfinite(np.ravel(sol.sample("th1", inside))))
    with pytest.raises(KeyError):
        sol.sample("no_such_variable", start)
    for t in (start - 0.01 * sol.final_time, end + 0.01 * sol.final_time, np.nan):
        with pytest.raises(ValueError):
            sol.sample("th1", t)
    assert all(isinstance(p.to_dict(), dict) and p.end == pytest.approx(p.start + p.duration)
               for p in phases)


def test_a_result_and_its_saved_folder_list_the_same_phases(jumped, jump_saved):
    again = ski_ocp.open_result(jump_saved)
    assert again.summary["phases"] == jumped.summary["phases"]     # JSON keeps every digit
    for live, back in zip(jumped.summary["phases"], again.solution.phases):
        assert back.name == live["name"]
        assert back.duration == pytest.approx(live["duration"], abs=1e-12)
        assert back.duration_active == live["duration_active"]


def test_one_save_writes_a_result_folder(solved):
    from ski_ocp.results.record import RunResult
    # the record has no writer of its own: Result.save and the command line share one
    assert "save" not in vars(RunResult)
    assert ski_ocp.Result.save.__doc__ and "figures" in ski_ocp.Result.save.__doc__


def test_figures_drawn_in_memory_name_the_result_when_one_cannot_be_drawn(solved,
                                                                          monkeypatch,
                                                                          tmp_path):
    from dataclasses import replace
    monkeypatch.chdir(tmp_path)
    broken = replace(solved, columns={k: (v if k == "t" else v * np.nan)
                                      for k, v in solved.columns.items()},
                     summary=dict(solved.summary))
    broken.summary.pop("output", None)
    with pytest.raises(ski_ocp.InputError) as err:
        broken.figures()
    text = str(err.value)
    assert "\n" not in text and "trajectory.png" in text
    assert "hubbard1989-optimal" in text and "ski_ocp-figures" not in text
    assert list(tmp_path.iterdir()) == []


def test_a_folder_read_back_draws_the_figures_the_result_drew_in_memory(solved, saved,
                                                                        tmp_path):
    import shutil

    from ski_ocp.app.figures import plot_result_dir
    folder = tmp_path / "copy"
    shutil.copytree(saved, folder)
    written = {p.stem for p in plot_result_dir(folder)}
    assert written == set(solved.figures())


def _rewrite(folder, name, change):
    path = folder / name
    path.write_text(change(path.read_text()))


def test_reversed_time_and_bad_units_are_one_input_error_naming_file_and_field(saved,
                                                                              tmp_path):
    import shutil
    reversed_time = tmp_path / "reversed"
    shutil.copytree(saved, reversed_time)

    def flip(text):
        head, *rows = text.splitlines()
        return "\n".join([head] + rows[::-1]) + "\n"
    _rewrite(reversed_time, "trajectory.csv", flip)
    with pytest.raises(ski_ocp.InputError) as err:
        ski_ocp.open_result(reversed_time)
    text = str(err.value)
    assert "\n" not in text and "trajectory.csv" in text and " t: " in text
    assert "increase" in text
    for bad in ('"units": ["m", "s"]', '"units": "SI"', '"units": {"x": 1}'):
        folder = tmp_path / f"units-{len(bad)}"
        shutil.copytree(saved, folder)
        summary = json.loads((folder / "solution.json").read_text())
        summary["units"] = json.loads("{" + bad + "}")["units"]
        (folder / "solution.json").write_text(json.dumps(summary))
        with pytest.raises(ski_ocp.InputError) as err:
            ski_ocp.open_result(folder)
        text = str(err.value)
        assert "\n" not in text and "solution.json" in text and "units" in text, bad


def test_phases_that_do_not_tile_the_trajectory_are_one_input_error(saved, tmp_path):
    import shutil
    folder = tmp_path / "gap"
    shutil.copytree(saved, folder)
    summary = json.loads((folder / "solution.json").read_text())
    summary["phases"][0]["end"] += 0.5
    summary["phases"][0]["duration"] += 0.5
    (folder / "solution.json").write_text(json.dumps(summary))
    with pytest.raises(ski_ocp.InputError) as err:
        ski_ocp.open_result(folder)
    assert "solution.json" in str(err.value) and "phases[0]" in str(err.value)
