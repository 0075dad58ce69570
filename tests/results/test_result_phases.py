"""Every task's result lists its phases: ``solution.json`` a ``phases`` list (name, start,
duration, end, duration bounds and which one a free duration ended at) tiling the trajectory's
time, ``trajectory.csv`` a ``phase`` column naming each row's phase (a boundary row belongs to
the phase it ends); a sweep's point files the same; read back by ``open_result``."""

from __future__ import annotations

import json

import numpy as np
import pytest

import ski_ocp
from ski_ocp.results.phases import PHASE_FIELDS
from ski_ocp.results.tables import read_csv

# (named problem, overrides beyond the coarse mesh): one per task, and the phases it names
TASKS = {
    "simulate": ("hubbard1989-rigid", [], ["flight"]),
    "optimal": ("hubbard1989-optimal", [], ["flight"]),
    "rigid-omega": ("hubbard1989-rigid-omega", [], ["flight"]),
    "calibrate": ("calibrate-hubbard1989", [], ["flight"]),
    "inverse-dynamics": ("inverse-dynamics-synthetic", [], ["flight"]),
    "track": ("track-synthetic", [], ["flight"]),
    "jump": ("jump-hubbard1989-box", ["table.intervals=8", "guess.multistart=1"],
             ["table", "flight"]),
    "table": ("jump-hubbard1989-box", ["task=table", "objective.kind=max-normal-velocity",
                                       "table.intervals=10"], ["table"]),
    "replay": ("skate-stroke-replay", [], ["stroke"]),
    "max-distance": ("skate-push-max-distance", [], ["stroke"]),
    "min-effort": ("skate-push-min-effort", [], ["stroke"]),
    "cycle-max-speed": ("skate-cycle-fixed", [], ["stroke"]),
}


@pytest.fixture(scope="module")
def folders(tmp_path_factory, coarse):
    """``folders(task)``: the saved result folder of the task's problem on the coarse mesh."""
    made = {}

    def folder(task):
        if task not in made:
            name, extra, _ = TASKS[task]
            problem = ski_ocp.load(name, extra)
            mesh = [] if problem.task in ("simulate", "replay") else coarse(problem.model)
            result = ski_ocp.solve(problem, mesh + extra, check=True)
            made[task] = result.save(tmp_path_factory.mktemp("phases") / task, figures=False)
        return made[task]
    return folder


def assert_tiles(phases, t):
    """The phases' records are complete and tile the times ``t`` [s]."""
    assert isinstance(phases, list) and phases
    for p in phases:
        assert set(PHASE_FIELDS) <= set(p), p
        assert p["end"] == pytest.approx(p["start"] + p["duration"], abs=1e-9)
        lo, hi = p["duration_bounds"]
        assert lo - 1e-9 <= p["duration"] <= hi + 1e-9 * (1 + abs(hi))
        assert p["duration_active"] in (None, "lower", "upper")
        assert p["free_duration"] or p["duration_active"] is None
    assert phases[0]["start"] == pytest.approx(t[0], abs=1e-9)
    for a, b in zip(phases, phases[1:]):
        assert b["start"] == pytest.approx(a["end"], abs=1e-9)
    assert phases[-1]["end"] == pytest.approx(t[-1], abs=1e-6)


def assert_rows_named(phases, t, labels):
    """Each row names the phase whose (start, end] holds its time, the first row the first."""
    names = [p["name"] for p in phases]
    index = np.array([names.index(label) for label in labels])
    assert np.all(np.diff(index) >= 0), "phases out of order"
    for k, p in enumerate(phases):
        rows = index == k
        assert rows.any(), p["name"]
        assert np.all(t[rows] >= p["start"] - 1e-9) and np.all(t[rows] <= p["end"] + 1e-9)
        if k:
            assert np.all(t[rows] > p["start"] + 1e-12)   # its start row is the one before's


@pytest.mark.parametrize("task", list(TASKS))
def test_every_task_lists_its_phases_and_names_the_phase_of_every_row(task, folders):
    folder = folders(task)
    summary = json.loads((folder / "solution.json").read_text())
    assert summary["task"] == task
    tr = read_csv(folder / "trajectory.csv", with_phase=True)
    t, labels = tr["t"], tr["phase"]
    assert (folder / "trajectory.csv").read_text().splitlines()[0].endswith(",phase")
    phases = summary["phases"]
    assert [p["name"] for p in phases] == TASKS[task][2]
    assert_tiles(phases, t)
    assert_rows_named(phases, t, labels)
    # read back: the same phases through the saved solution
    again = ski_ocp.open_result(folder)
    assert [p.name for p in again.solution.phases] == TASKS[task][2]
    assert again.solution.phases[-1].end == pytest.approx(float(t[-1]), abs=1e-6)
    assert "phase" not in again.columns and "phase" not in again.solution.names


def test_the_whole_jump_names_the_edge_row_the_tables_and_its_rows_on_the_table(folders):
    folder = folders("jump")
    tr = read_csv(folder / "trajectory.csv", with_phase=True)
    on_table = tr["on_table"] > 0.5
    assert np.array_equal(tr["phase"] == "table", on_table)
    summary = json.loads((folder / "solution.json").read_text())
    table, flight = summary["phases"]
    edge = int(np.flatnonzero(on_table)[-1])
    assert tr["t"][edge] == pytest.approx(table["end"], abs=1e-9)
    assert summary["table_time_s"] == pytest.approx(table["duration"], abs=1e-9)
    assert flight["free_duration"]


def test_a_free_flight_time_is_listed_with_its_bounds(folders):
    summary = json.loads((folders("optimal") / "solution.json").read_text())
    (flight,) = summary["phases"]
    assert flight["free_duration"] and flight["duration"] == pytest.approx(
        summary["flight_time_s"], abs=1e-9)
    lo, hi = flight["duration_bounds"]
    assert lo < flight["duration"] < hi and flight["duration_active"] is None


def test_a_tracking_fit_lists_its_phase_on_the_films_clock(folders):
    folder = folders("track")
    tr = read_csv(folder / "trajectory.csv", with_phase=True)
    (flight,) = json.loads((folder / "solution.json").read_text())["phases"]
    assert flight["start"] == pytest.approx(tr["t"][0]) and flight["end"] == pytest.approx(
        tr["t"][-1])


@pytest.mark.parametrize("name, vary", [("hubbard1989-rigid", [22.0, 22.5]),
                                        ("hubbard1989-optimal", [23.0, 23.2])])
def test_sweep_point_files_list_their_phases_and_name_each_rows_phase(name, vary, tmp_path,
                                                                      coarse):
    problem = ski_ocp.load(name)
    mesh = [] if problem.task == "simulate" else coarse("jumper")
    ski_ocp.sweep(name, {"takeoff.vx": vary}, mesh, out=tmp_path / "s", figures=False,
                  sensitivity=False)
    records = sorted((tmp_path / "s" / "points").glob("*.json"))
    assert len(records) == 2
    for path in records:
        rec = json.loads(path.read_text())
        assert rec["success"]
        tr = read_csv(path.with_suffix(".csv"), with_phase=True)
        assert [p["name"] for p in rec["phases"]] == ["flight"]
        assert_tiles(rec["phases"], tr["t"])
        assert_rows_named(rec["phases"], tr["t"], tr["phase"])


def test_a_boundary_row_belongs_to_the_phase_it_ends_and_the_first_row_to_the_first():
    from ski_ocp.results.phases import phase_labels, phase_records
    phases = phase_records([{"name": "a", "start": 0.0, "duration": 1.0, "end": 1.0,
                             "duration_bounds": [0.5, 2.0], "free_duration": True,
                             "duration_active": None},
                            {"name": "b", "start": 1.0, "duration": 2.0, "end": 3.0,
                             "duration_bounds": [2.0, 2.0], "free_duration": False,
                             "duration_active": None}], [0.0, 3.0])
    t = np.array([0.0, 0.5, 1.0, 1.0, 1.0 + 1e-6, 3.0])
    assert list(phase_labels(phases, t)) == ["a", "a", "a", "a", "b", "b"]


def test_phase_records_move_onto_the_trajectorys_clock():
    from ski_ocp.results.phases import phase_records
    (p,) = phase_records([{"name": "flight", "start": 0.0, "duration": 2.0, "end": 2.0,
                           "duration_bounds": [1.0, 3.0], "free_duration": True,
                           "duration_active": None}], [10.0, 12.0])
    assert (p["start"], p["end"], p["duration"]) == (10.0, 12.0, 2.0)


@pytest.mark.parametrize("damage, field", [
    (lambda ps: ps[1].update(start=1.5, duration=1.5), "phases[1].start"),   # a gap
    (lambda ps: ps[0].update(name=""), "phases[0].name"),
    (lambda ps: ps[1].pop("duration"), "phases[1]"),
    (lambda ps: ps[1].update(end=3.5, duration=2.5), "phases[1].end"),   # past the trajectory
    (lambda ps: ps[0].update(duration="1"), "phases[0].duration"),
])
def test_saved_phases_that_do_not_tile_the_trajectory_are_refused_naming_the_field(damage,
                                                                                   field):
    from ski_ocp.errors import InputError
    from ski_ocp.results.phases import checked_phases, span_phase
    phases = [span_phase("a", [0.0, 1.0]), span_phase("b", [1.0, 3.0])]
    damage(phases)
    with pytest.raises(InputError) as err:
        checked_phases({"phases": phases}, [0.0, 1.0, 3.0], "solution.json")
    assert err.value.field == field and "\n" not in str(err.value)
