"""``solver.starts``: a multi-start over first guesses for the optimal flight and the whole
jump, the best start kept and every start reported (docs/MODELLING.md, "Starts and local
optima")."""

from __future__ import annotations

import pytest

from ski_ocp.app import cli
from ski_ocp.app.run import run
from ski_ocp.jumper.summary_lines import starts_line
from ski_ocp.problems.loading import load


@pytest.fixture(scope="module")
def flights(coarse):
    """The optimal flight of Table 3's take-off on the coarse mesh, with one start and with
    three."""
    one = run(load("hubbard1989-optimal", coarse("jumper"))[0]).summary
    three = run(load("hubbard1989-optimal", coarse("jumper") + ["solver.starts=3"])[0]).summary
    return one, three


def test_three_starts_are_reported_with_their_distance_and_status(flights):
    _, three = flights
    assert len(three["starts"]) == 3
    assert len({s["guess"] for s in three["starts"]}) == 3       # three different guesses
    for s in three["starts"]:
        assert s["status"]
        assert (s["distance_m"] is not None) == (s["status"] == "Solve_Succeeded")
    line = starts_line(three)
    assert line and line[0].startswith("starts       3:") and line[0].count(" m") >= 1


def test_the_kept_flight_is_the_best_of_its_starts(flights):
    _, three = flights
    converged = [s["distance_m"] for s in three["starts"] if s["distance_m"] is not None]
    assert converged
    # the objective is the distance less a regulariser of 1e-6 per N^2 s: the best
    # objective is the longest flight to within its size (a few centimetres at most)
    assert three["distance_m"] >= max(converged) - 0.05
    kept = [s for s in three["starts"] if s["guess"] == three["guess_used"]]
    assert len(kept) == 1 and kept[0]["distance_m"] == pytest.approx(three["distance_m"])


def test_more_starts_never_fly_shorter_than_one(flights):
    one, three = flights
    assert one["success"] and three["success"]
    assert len(one["starts"]) == 1
    # the first of the three is the single start
    assert three["starts"][0]["guess"] == one["starts"][0]["guess"]
    assert three["starts"][0]["distance_m"] == pytest.approx(one["distance_m"], abs=1e-9)
    assert three["objective"] <= one["objective"] + 1e-9


@pytest.mark.parametrize("value", ["0", "-1", "1.5", "two", "true"])
def test_a_bad_number_of_starts_is_refused_with_exit_2_and_one_line(value, tmp_path, capsys):
    out = tmp_path / "run"
    code = cli.main(["solve", "hubbard1989-optimal", "--set", f"solver.starts={value}",
                     "--out", str(out), "-q", "--no-figures"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("ski-ocp: error:")
    assert "solver.starts" in err and "hubbard1989-optimal" in err
    assert not out.exists()


def test_starts_on_a_task_with_one_start_is_refused(tmp_path, capsys):
    code = cli.main(["solve", "hubbard1989-rigid", "--set", "solver.starts=2",
                     "--out", str(tmp_path / "run"), "-q", "--no-figures"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "solver.starts" in err


@pytest.mark.slow
def test_the_kept_whole_jump_is_the_best_of_its_three_starts(coarse):
    """Three starts of the whole jump on a coarse mesh: each reported with its distance and
    status, the kept one the best objective, none better than it."""
    sets = coarse("jumper") + ["table.intervals=8", "guess.multistart=1"]
    one = run(load("jump-hubbard1989-box", sets)[0]).summary
    three = run(load("jump-hubbard1989-box", sets + ["solver.starts=3"])[0]).summary
    assert len(three["starts"]) == 3
    assert three["starts"][0]["guess"] == one["starts"][0]["guess"]
    for s in three["starts"]:
        assert (s["distance_m"] is not None) == (s["status"] == "Solve_Succeeded")
    objectives = [s["objective"] for s in three["starts"] if s["objective"] is not None]
    assert three["objective"] == pytest.approx(min(objectives))
    assert three["objective"] <= one["objective"] + 1e-9
    kept = [s for s in three["starts"] if s["guess"] == three["guess_used"]]
    assert kept[0]["distance_m"] == pytest.approx(three["distance_m"])
