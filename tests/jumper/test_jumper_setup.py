"""The jumper's setup (jumper/build.py): built once per task and once per sweep point, by the
same code that ``ski-ocp validate`` runs (``check_inputs``), so what is checked is what is
solved."""

from __future__ import annotations

import pytest

from ski_ocp import problems
from ski_ocp.errors import InputError
from ski_ocp.jumper import build, jump, tasks
from ski_ocp.jumper.measured import tasks as measured_tasks
from ski_ocp.jumper.sweep import JumperChain
from ski_ocp.jumper.tables import takeoff_dict

TASKS = {"simulate": tasks.simulate, "optimal": tasks.optimise, "rigid-omega": tasks.optimise,
         "calibrate": tasks.optimise, "jump": jump.jump_task,
         "track": measured_tasks.track_task,
         "inverse-dynamics": measured_tasks.inverse_dynamics_task}


@pytest.fixture
def built(builds_of):
    """Every JumperSetup built while the test runs, in order."""
    return builds_of(build)


@pytest.mark.parametrize("name", ["hubbard1989-rigid", "hubbard1989-optimal",
                                  "calibrate-hubbard1989", "track-synthetic",
                                  "inverse-dynamics-synthetic"])
def test_a_task_builds_its_setup_once(name, built, coarse):
    problem = problems.load(name, coarse("jumper"))[0]
    result = TASKS[problem.task](problem)
    assert result.success
    assert len(built) == 1
    assert built[0].problem is problem


@pytest.mark.slow
def test_the_whole_jumps_second_start_reuses_its_setup(built):
    # on its named mesh (the tests' coarse one is slow to converge for the whole jump): the
    # second start, the same jump on a coarser mesh, is built from the same setup
    problem = problems.load("jump-hubbard1989-box")[0]
    assert problem.guess.multistart > 1
    result = TASKS[problem.task](problem)
    assert result.success and len(result.summary["starts"]) == 2
    assert len(built) == 1


def test_check_inputs_builds_the_objects_the_task_solves_with(built, coarse):
    problem = problems.load("hubbard1989-optimal", coarse("jumper") + ["takeoff.vy=-1.2",
                                                                       "wind.x=-1.0"])[0]
    checked = build.check_inputs(problem)
    result = tasks.optimise(problem)
    assert len(built) == 2 and built[0] is checked
    used = built[1]
    assert used.links == checked.links and used.aero == checked.aero
    assert used.wind == checked.wind and used.hill is checked.hill
    assert used.takeoff == checked.takeoff
    # and the result reports the take-off and wind that validation saw
    assert result.summary["takeoff"] == takeoff_dict(checked.takeoff)
    assert checked.takeoff.vy == -1.2 and checked.jumper.wind.wx == (-1.0,)


def test_validation_refuses_a_measurement_file_the_task_could_not_read(tmp_path):
    film = tmp_path / "no_angles.csv"
    film.write_text("t,x_cm\n0.0,1.0\n0.1,2.0\n")
    problem = problems.load("track-synthetic", [f"measurement.file={film}"])[0]
    with pytest.raises(InputError) as err:
        build.check_inputs(problem)
    assert "no_angles.csv" in str(err.value) and err.value.field == "th1"


def test_a_sweep_point_builds_its_setup_once(built, coarse):
    problem = problems.load("hubbard1989-optimal", coarse("jumper"))[0]
    chain = JumperChain()
    sol, rec, nums = chain.attempt(problem, problem.model_dump(mode="json"), None, "cold")
    assert rec["success"]
    numbers, _ = chain.finish(problem, sol, nums)
    assert len(built) == 1
    assert numbers["distance_m"] == pytest.approx(nums["distance_m"])
