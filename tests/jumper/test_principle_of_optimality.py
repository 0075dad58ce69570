"""The principle of optimality of the whole jump, as a user meets it: the flight-only problem
written from the take-off block a whole jump exports (a file that extends a named flight,
the block pasted, nothing else) flies the whole jump's distance with its default starts
(docs/MODELLING.md, "Starts and local optima")."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from ski_ocp.app.run import run
from ski_ocp.problems.loading import load

RESULTS = Path(__file__).resolve().parents[2] / "results"

#: (committed whole-jump result, what the flight's file adds besides the knee and the block)
CASES = [("jump-hubbard1989-box", {"strength": {"model": "box"}}),
         pytest.param("jump-hubbard1989", {}, marks=pytest.mark.xfail(
             strict=True, reason="with torque generators the flight from the exported block "
             "finds another local optimum of the flight than the whole jump's (measured with "
             "the smooth activations: 51.8397 m against the whole jump's 51.8355 m, 4 mm "
             "farther; with the table's 1e-5 on the rates 52.06 and 52.13 m against 52.33 m)"))]


def _flight_file(tmp_path, whole: dict, extra: dict) -> Path:
    doc = {"extends": "hubbard1989-optimal", "jumper": {"knee": True}, **extra,
           "takeoff": whole["takeoff_state"]}
    path = tmp_path / "flight-from-the-edge.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("name, extra", CASES)
def test_the_flight_from_the_exported_takeoff_block_flies_the_whole_jumps_distance(
        tmp_path, name, extra):
    whole = json.loads((RESULTS / name / "solution.json").read_text())
    assert whole["success"] and whole["task"] == "jump"
    problem = load(str(_flight_file(tmp_path, whole, extra)))[0]
    # the file reads as the user wrote it: the five-link flight from the edge's state, above
    # the table it left, on the whole jump's flight mesh
    assert problem.task == "optimal" and problem.jumper.knee
    assert problem.takeoff.table is not None
    assert problem.transcription.intervals == whole["resolved_problem"]["transcription"][
        "intervals"]
    flight = run(problem).summary
    assert flight["success"], flight["status"]
    assert flight["distance_m"] == pytest.approx(whole["distance_m"], abs=1e-3)
    assert flight["flight_time_s"] == pytest.approx(whole["flight_time_s"], abs=1e-3)
    # the best start is kept: no start flies farther than the kept one
    assert all(s["distance_m"] is None or s["distance_m"] <= flight["distance_m"] + 1e-3
               for s in flight["starts"])
