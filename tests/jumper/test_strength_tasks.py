"""The lab tasks of the jumper's strength from the command line: ``squat-jump`` writes a
result folder whose torques stay inside their generators' envelopes, ``calibrate-strength``
recovers the scale that made a height, and the ``strength:`` section is checked and refused
where no task reads it."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from ski_ocp.app.cli import main
from ski_ocp.jumper.squat import solve_squat_jump
from ski_ocp.jumper.strength import JOINTS

COARSE = 12          # collocation intervals: a coarse mesh solves in about a second
#: the calibration's mesh: on the coarsest meshes the squat jump has nearby local optima (at
#: 12 intervals and scale 1.4 a cold start and a warm start differ by 1 mm, 5e-3 in scale),
#: on 20 or more the cold and the warm-started solves agree to 5e-5 m
CALIBRATION_MESH = 20


def _write(path, text):
    path.write_text(text)
    return path


def _squat_file(tmp_path, task="squat-jump", strength="model: generators, scale: 1.5",
                knee=True, name="lab", intervals=COARSE):
    return _write(tmp_path / f"{name}.yaml",
                  f"name: {name}\nmodel: jumper\ntask: {task}\n"
                  f"jumper: {{knee: {str(knee).lower()}}}"
                  f"\nstrength: {{{strength}}}\ntranscription: {{intervals: {intervals}}}\n")


def _csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [r[k] for r in rows] for k in rows[0]}


def test_squat_jump_writes_its_folder_with_torques_inside_the_envelopes(tmp_path):
    out = tmp_path / "out"
    assert main(["solve", str(_squat_file(tmp_path)), "--out", str(out)]) == 0
    summary = json.loads((out / "solution.json").read_text())
    for key in ("jump_height_m", "push_duration_s", "peak_power_W", "peak_power_W_per_kg",
                "joint_work_J", "energy_balance_residual_J", "phases"):
        assert key in summary, key
    assert set(summary["joint_work_J"]) == set(JOINTS)
    assert summary["jump_height_m"] > 0.05
    # the reaction does no work: the joints' work is the energy gained, to the mesh's error
    assert abs(summary["energy_balance_residual_J"]) < 0.01 * summary["energy_change_J"]
    assert summary["optimised"]["field"] == "jump_height_m"
    tr = _csv(out / "trajectory.csv")
    for col in ("delta", "kappa", "eta", "phi", "delta_rate", "kappa_rate", "eta_rate",
                "phi_rate", "phase"):
        assert col in tr, col
    assert set(tr["phase"]) == {summary["phases"][0]["name"]}
    for j in JOINTS:
        T = np.array(tr[f"T_{j}"], dtype=float)
        a_e, a_f = (np.array(tr[f"a_{j}_{d}"], dtype=float) for d in ("ext", "flex"))
        t_e, t_f = (np.array(tr[f"Tmax_{j}_{d}"], dtype=float) for d in ("ext", "flex"))
        assert np.all(T <= t_e + 1e-6) and np.all(-T <= t_f + 1e-6), j
        np.testing.assert_allclose(T, a_e * t_e - a_f * t_f, atol=1e-6)
    assert (out / "generators.png").is_file()


def test_calibrate_strength_recovers_the_scale_that_made_a_height(tmp_path):
    made = solve_squat_jump(1.4, intervals=CALIBRATION_MESH).height
    path = _squat_file(tmp_path, task="calibrate-strength", intervals=CALIBRATION_MESH,
                       strength=f"model: generators, calibrate_to_jump_height_m: {made!r}, "
                                "calibrate_whole_jump: false")
    out = tmp_path / "cal"
    assert main(["solve", str(path), "--out", str(out), "--no-figures"]) == 0
    summary = json.loads((out / "solution.json").read_text())
    assert summary["calibrated_strength_scale"] == pytest.approx(1.4, abs=1e-3)
    assert summary["jump_height_m"] == pytest.approx(made, abs=1e-5)
    assert len(summary["heights_tried"]) >= 2
    assert "whole_jump" not in summary      # asked not to


@pytest.mark.parametrize("strength, field", [
    ("model: generators, generators: {knee_ext: {T0: -5}}", "strength.generators.knee_ext.T0"),
    ("model: generators, generators: {hip_ext: {sigma_deg: 0}}",
     "strength.generators.hip_ext.sigma_deg"),
    ("model: generators, generators: {elbow_ext: {T0: 10}}", "strength.generators.elbow_ext"),
    ("model: generators, scale: .inf", "strength.scale"),
    ("model: box", "strength.model"),      # the lab jump is the generators' own
])
def test_bad_strength_input_is_one_line_and_exit_2(tmp_path, capsys, strength, field):
    path = _squat_file(tmp_path, strength=strength)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"{path.name}:" in err and field in err


def test_a_knee_generator_on_the_four_link_jumper_is_refused(tmp_path, capsys):
    path = _write(tmp_path / "four.yaml", "name: four\nmodel: jumper\ntask: optimal\n"
                  "strength:\n  generators:\n    knee_ext: {T0: 500}\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "four.yaml:6" in err
    assert "strength.generators.knee_ext" in err and "no knee" in err


def test_strength_on_a_flight_problem_is_refused(tmp_path, capsys):
    path = _write(tmp_path / "flight.yaml", "extends: hubbard1989-optimal\nname: flight\n"
                  "strength:\n  model: generators\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    # the line of strength.model, and the field named
    assert len(err.splitlines()) == 1 and "flight.yaml:4" in err and "strength.model" in err
    assert "four-link jumper keeps the box" in err
    # the default section (what ``show`` prints) changes nothing and loads
    _write(path, "extends: hubbard1989-optimal\nname: flight\nstrength:\n  model: box\n")
    assert main(["validate", str(path)]) == 0


def test_the_committed_calibration_reports_its_athletes_whole_jump():
    """results/calibrate-strength: the calibrated athlete's whole jump is in solution.json
    (converged, at the scale found) and ``ski-ocp solve`` prints it on one line."""
    from pathlib import Path

    from ski_ocp.jumper.summary_lines import result_lines
    root = Path(__file__).resolve().parents[2] / "results" / "calibrate-strength"
    s = json.loads((root / "solution.json").read_text())
    wj = s["whole_jump"]
    assert wj["success"] and wj["strength_scale"] == pytest.approx(s["calibrated_strength_scale"])
    lines = [x for x in result_lines(s) if x.startswith("whole jump")]
    assert len(lines) == 1 and f"{wj['distance_m']:.3f} m" in lines[0]
