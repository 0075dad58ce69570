"""Measured flights from the command line and the Python API."""

from __future__ import annotations

import json

import pytest

import ski_ocp
from ski_ocp.app.cli import main
from ski_ocp.jumper.measured import measurement as me

TRUE = {"lift_scale": 1.2 * me.SYNTHETIC_LIFT_FACTOR, "drag_scale": 0.85 * me.SYNTHETIC_DRAG_FACTOR}


def test_inverse_dynamics_synthetic_writes_torques_areas_and_figures(tmp_path, capsys):
    out = tmp_path / "id"
    assert main(["solve", "inverse-dynamics-synthetic", "--out", str(out), "--json"]) == 0
    brief = json.loads(capsys.readouterr().out)
    # the inverse-dynamics factors carry a smoothing bias of a few per cent (errors in the
    # estimated angles enter the least-squares fit)
    for k, v in TRUE.items():
        assert abs(brief["parameters"][k] / v - 1) < 0.05, k
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert {"Ta", "Th", "Ts", "L", "D", "PM", "Lq", "Dq", "Lq_model", "Dq_model"} <= set(header)
    for png in ("measured_angles.png", "measured_torques.png", "aero_areas.png"):
        assert (out / png).stat().st_size > 10_000, png


def test_track_synthetic_from_python_gives_scales_with_standard_errors():
    result = ski_ocp.solve("track-synthetic")
    assert result.success
    p, se = result.summary["parameters"], result.summary["parameter_std_errors"]
    for k, v in TRUE.items():
        assert abs(p[k] - v) < 3 * se[k], k
    assert set(result.summary["residual_rms_sigma"]) == {"x", "y", "th1", "th2", "th3", "th4"}
    assert "Gauss-Newton" in result.summary["parameter_std_error_method"]


def test_bad_measurement_file_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "film.csv"
    bad.write_text("t,th1,th2,th3\n" + "".join(f"{k},0.5,0.8,0.5\n" for k in range(20)))
    out = tmp_path / "out"
    code = main(["solve", "inverse-dynamics-synthetic", "--set", f"measurement.file={bad}",
                 "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "film.csv" in err and "th4" in err
    assert not out.exists()


def test_binary_measurement_file_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "capture.csv"
    bad.write_bytes(bytes([2, 0x50, 0, 0, 0xff, 0xfe]) * 300)
    out = tmp_path / "out"
    code = main(["solve", "track-synthetic", "--set", f"measurement.file={bad}", "--out",
                 str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "capture.csv" in err and "not UTF-8 text" in err
    assert not out.exists()


def test_missing_measurement_file_is_rejected_at_loading(tmp_path):
    with pytest.raises(ski_ocp.InputError, match="measurement.file: file not found"):
        ski_ocp.load("track-synthetic", overrides={"measurement.file": str(tmp_path / "none.csv")})


def test_measured_task_without_a_measurement_section_is_rejected():
    with pytest.raises(ski_ocp.InputError, match="needs a 'measurement' section"):
        ski_ocp.load("hubbard1989-optimal", overrides={"task": "track"})
