"""The skier's setup (skier/build.py): built once per task and once per sweep point, by the
same code that ``ski-ocp validate`` runs (``check_inputs``), so what is checked is what is
solved."""

from __future__ import annotations

import pytest

from ski_ocp import problems
from ski_ocp.errors import InputError
from ski_ocp.skier import build, tasks
from ski_ocp.skier.sweep import SkierChain

INTERVALS = 10


@pytest.fixture
def built(builds_of):
    """Every SkierSetup built while the test runs, in order."""
    return builds_of(build)


@pytest.mark.parametrize("name, task", [("skate-stroke-replay", tasks.replay),
                                        ("skate-push-max-distance", tasks.optimise)])
def test_a_task_builds_its_setup_once(name, task, built):
    problem = problems.load(name, [f"transcription.intervals={INTERVALS}"])[0]
    result = task(problem)
    assert result.success
    assert len(built) == 1 and built[0].problem is problem


def test_the_replay_replays_the_strokes_validation_read(built):
    problem = problems.load("skate-stroke-replay")[0]
    checked = build.check_inputs(problem)
    result = tasks.replay(problem)
    assert len(built) == 2 and built[0] is checked
    stroke = checked.force_strokes.strokes[problem.push.stroke]
    assert result.summary["force_file"] == str(checked.force_strokes.data.source)
    assert result.tables["force_fit.csv"]["Fz_data"] == pytest.approx(stroke.Fz)


@pytest.mark.parametrize("sets, field", [(["stroke.track=time"], "stroke.track"),
                                         (["stroke.ski_yaw_deg=-10"], "stroke.ski_yaw_deg"),
                                         (["stroke.extension=[0.2, 0.6]"], "stroke.extension"),
                                         (["snow.mu=null"], "snow.mu")])
def test_validation_refuses_what_the_cycle_would_refuse(sets, field):
    problem = problems.load("skate-cycle-fixed", sets)[0]
    with pytest.raises(InputError) as err:
        build.check_inputs(problem)
    assert err.value.field == field


def test_a_sweep_point_builds_its_setup_once(built):
    problem = problems.load("skate-push-max-distance",
                            [f"transcription.intervals={INTERVALS}"])[0]
    chain = SkierChain()
    sol, rec, nums = chain.attempt(problem, problem.model_dump(mode="json"), None, "cold")
    assert rec["success"]
    numbers, _ = chain.finish(problem, sol, nums)
    assert len(built) == 1
    assert numbers["distance_m"] == pytest.approx(nums[0]["distance_m"])
