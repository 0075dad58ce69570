"""The report's whole-jump section reads its numbers from result folders."""

from __future__ import annotations

import json

import pytest

from ski_ocp.jumper.jump_report import distance_per_inrun_speed, inrun_rows, jump_section


def _write(folder, **summary):
    folder.mkdir(parents=True)
    (folder / "solution.json").write_text(json.dumps({"success": True, **summary}))


def test_jump_section_compares_with_table_2_on_a_10_degree_table_and_fits_the_speed(tmp_path):
    jump = {"distance_m": 90.0, "flight_time_s": 3.6, "table_time_s": 0.26,
            "takeoff_velocity_mps": {"vx": 23.6, "vy": -0.3, "v_normal": 3.8},
            "takeoff_angular_momentum_kgm2ps": -11.0, "peak_normal_force_bw": 4.5,
            "cop_range_m": [0.9, 2.57],
            "joint_work_table_J": {"ankle": 1, "knee": 2, "hip": 3, "shoulder": 4},
            "energy_balance_residual_J": {"table": 1e-3, "flight": 1.0},
            "active_bounds": {"table": [], "flight": ["theta limit"]},
            "resolved_problem": {"table": {"angle_deg": 10.0}}}
    _write(tmp_path / "jump-hubbard1989", **jump)
    _write(tmp_path / "jump-hubbard1989-held", distance_m=30.0,
           takeoff_velocity_mps={"v_normal": 0.0})
    sweep = tmp_path / "sweeps" / "sweep-inrun-speed"
    sweep.mkdir(parents=True)
    rows = ["key,inrun.speed,success,distance_m"]
    rows += [f"p{v},{v},True,{50 + 10 * (v - 22)}" for v in (22, 23, 24)]
    rows += ["p25,25,False,"]
    (sweep / "summary.csv").write_text("\n".join(rows) + "\n")
    text = "\n".join(jump_section(tmp_path))
    for measured in ("| 2.36 |", "| 1.57 |", "| 1.31 |"):        # Hubbard et al. Table 2
        assert measured in text
    assert "| the extension's worth | 60.00 |" in text
    assert inrun_rows(tmp_path) == [(22.0, 50.0), (23.0, 60.0), (24.0, 70.0)]
    assert distance_per_inrun_speed(inrun_rows(tmp_path)) == pytest.approx(10.0)
    assert "10.00 m per m/s" in text


def test_jump_section_is_empty_without_a_whole_jump(tmp_path):
    assert jump_section(tmp_path) == []


def test_jump_section_ranks_the_joints_by_their_strength_sensitivity(tmp_path):
    gens = {"ankle_ext": 0.1, "ankle_flex": 0.0, "knee_ext": 0.5, "knee_flex": 0.01,
            "hip_ext": 0.9, "hip_flex": 0.02, "shoulder_ext": 0.05, "shoulder_flex": 0.0}
    joints = {"ankle": 0.1, "knee": 0.51, "hip": 0.92, "shoulder": 0.05}
    sens = {"quantity": "distance_m", "generators": gens, "joints": joints,
            "joints_ranked": ["hip", "knee", "ankle", "shoulder"],
            "largest_generator": "hip_ext"}
    strength = {"scale": 1.7303, "limits_takeoff": {"generator": "hip_ext"},
                "table": {"summed_peak_power_W": 3000.0, "largest_share": {"hip_ext": 1.0}},
                "sensitivity_m_per_10pct": sens}
    _write(tmp_path / "jump-hubbard1989", distance_m=55.0, flight_time_s=3.0,
           table_time_s=0.26, takeoff_velocity_mps={"vx": 23.6, "vy": -0.3, "v_normal": 1.8},
           takeoff_angular_momentum_kgm2ps=-11.0, peak_normal_force_bw=3.2,
           cop_range_m=[0.9, 2.57], joint_work_table_J={"knee": 2},
           energy_balance_residual_J={"table": 1e-3, "flight": 1.0},
           active_bounds={"table": [], "flight": []},
           resolved_problem={"table": {"angle_deg": 10.0}}, strength=strength)
    text = "\n".join(jump_section(tmp_path))
    assert "hip +0.92, knee +0.51, ankle +0.10, shoulder +0.05" in text
    assert "largest single generator hip_ext (+0.90 m)" in text


def test_folders_made_with_another_torque_model_are_named_not_compared(tmp_path):
    """A headwind folder or an in-run sweep made with the box bounds beside a calm whole jump
    made with generators (whose exported take-off carries activations) are said to be so, and
    no difference is taken between them."""
    generators = {"activations": {"hip_ext": 0.9}}
    _write(tmp_path / "jump-hubbard1989", distance_m=52.0, flight_time_s=2.2,
           table_time_s=0.26, takeoff_velocity_mps={"vx": 23.3, "vy": -2.3, "v_normal": 1.8},
           takeoff_angular_momentum_kgm2ps=-10.0, peak_normal_force_bw=3.2,
           cop_range_m=[0.1, 1.2],
           joint_work_table_J={"ankle": 1, "knee": 2, "hip": 3, "shoulder": 4},
           energy_balance_residual_J={"table": 1e-3, "flight": 9.5},
           active_bounds={"table": [], "flight": []}, takeoff_state=generators)
    _write(tmp_path / "jump-hubbard1989-headwind", distance_m=90.0,
           fis_wind_compensation_m=-5.0, takeoff_state={"vx": 23.6})
    sweep = tmp_path / "sweeps" / "sweep-inrun-speed"
    (sweep / "points").mkdir(parents=True)
    (sweep / "summary.csv").write_text("key,inrun.speed,success,distance_m\n"
                                       "p,23,True,89.0\n")
    (sweep / "points" / "inrun.speed=23.json").write_text(json.dumps({"takeoff_state": {}}))
    text = "\n".join(jump_section(tmp_path))
    assert "its folder was made with the box torque bounds" in text
    assert "(distance + compensation)" not in text
    assert "(made with the box torque bounds, the whole jump above with the torque" in text
    assert "another branch" not in text
    # the same models are compared as before
    (tmp_path / "jump-hubbard1989-headwind" / "solution.json").write_text(json.dumps(
        {"success": True, "distance_m": 53.0, "fis_wind_compensation_m": -5.0,
         "takeoff_state": generators}))
    assert "(distance + compensation) − calm = -4.00 m" in "\n".join(jump_section(tmp_path))
