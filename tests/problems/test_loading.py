"""Problem files: every named problem validates; each kind of mistake is named in one line."""

from __future__ import annotations

import json
import textwrap

import pytest
import yaml

from ski_ocp import problems
from ski_ocp.app.cli import main
from ski_ocp.errors import InputError


@pytest.mark.parametrize("name", sorted(problems.named_problems()))
def test_every_named_problem_validates(name):
    problem, _ = problems.load(name)
    assert problem.name == name
    assert problem.description, "every named problem has a one-line description"


def test_named_problems_cover_the_spec():
    spec = {"hubbard1989-rigid", "hubbard1989-rigid-omega", "hubbard1989-optimal",
            "nykanen1988-optimal", "ulaga1988-optimal", "edwards1988-optimal",
            "calibrate-hubbard1989", "skate-stroke-replay", "skate-push-max-distance",
            "skate-push-min-effort", "sweep-takeoff-vx"}
    assert spec <= set(problems.named_problems())


def test_defaults_follow_the_spec():
    p, _ = problems.load("hubbard1989-optimal")
    assert p.transcription.method == "lgr" and p.transcription.degree == 3
    assert p.transcription.intervals == 60 and p.transcription.controls == "constant"
    assert p.joint_limits.theta_deg == (5, 100) and p.joint_limits.sigma_deg == (-15, 120)
    assert p.joint_limits.phi_deg == (30, 240)
    assert (p.controls.ankle_torque.ub, p.controls.hip_torque.ub,
            p.controls.shoulder_torque.ub) == (300, 400, 150)
    assert p.objective.torque_regularisation == 1e-6
    assert p.aerodynamics.rho == 1.1 and p.landing.posture is True


def test_extends_inherits_and_overrides():
    p, _ = problems.load("nykanen1988-optimal")
    assert p.takeoff.preset == "nykanen1988" and p.task == "optimal"
    assert p.name == "nykanen1988-optimal"


def test_set_overrides_reach_the_problem():
    p, applied = problems.load("hubbard1989-optimal",
                               ["takeoff.vx=24.5", "transcription.intervals=30",
                                "landing.posture=false"])
    assert p.takeoff.vx == 24.5 and p.transcription.intervals == 30
    assert p.landing.posture is False
    assert applied == [("takeoff.vx", 24.5), ("transcription.intervals", 30),
                       ("landing.posture", False)]


GOOD = """\
    model: jumper
    task: optimal
    takeoff: {preset: hubbard1989}
"""

# (label, YAML text, field that must be named, line that must be named or None)
BAD = [
    ("unknown top-level key", GOOD + "    colour: red\n", "colour", 4),
    ("unknown nested key", GOOD + "    hill: {kind: icr1992, radius: 3}\n", "hill.radius", 4),
    ("wrong type", GOOD + "    transcription: {intervals: many}\n", "transcription.intervals", 4),
    ("negative mass", GOOD + "    jumper: {links: {m2: -3}}\n", "jumper.links.m2", 4),
    ("vx not positive",
     "    model: jumper\n    takeoff: {vx: 0, vy: 0, angles_deg: [1, 2, 3, 4]}\n",
     "takeoff.vx", 2),
    ("lower bound above upper", GOOD + "    controls: {hip_torque: {lb: 10, ub: -10}}\n",
     "controls.hip_torque", 4),
    ("interval reversed", GOOD + "    joint_limits: {theta_deg: [100, 5]}\n",
     "joint_limits.theta_deg", 4),
    ("bad enum", GOOD + "    transcription: {method: euler}\n", "transcription.method", 4),
    ("degree out of range", GOOD + "    transcription: {degree: 12}\n", "transcription.degree", 4),
    ("missing model", "    task: optimal\n", "model", None),
    ("unknown model", "    model: bobsleigh\n", "model", 1),
    ("bad preset", "    model: jumper\n    takeoff: {preset: nobody1988}\n", "takeoff.preset", 2),
    ("incomplete take-off", "    model: jumper\n    takeoff: {vx: 23}\n", "takeoff", 2),
    ("wrong list length", "    model: jumper\n    takeoff: {vx: 23, vy: 0, angles_deg: [1, 2]}\n",
     "takeoff.angles_deg", 2),
    ("table without file", GOOD + "    aerodynamics: {kind: table}\n", "aerodynamics", 4),
    ("missing data file", GOOD + "    hill: {kind: profile, profile: nowhere.csv}\n",
     "hill.profile", 4),
    ("init outside bounds", GOOD + "    free_parameters: {omega: {lb: -1, ub: 0, init: 3}}\n",
     "free_parameters.omega", 4),
    ("skier negative inertia", "    model: skier\n    skier: {body_inertia: [8, -8, 2]}\n",
     "skier.body_inertia.1", 2),
    ("skier friction too high", "    model: skier\n    snow: {mu: 1.5}\n", "snow.mu", 2),
    ("extends unknown", "    extends: no-such-problem\n    model: jumper\n", "extends", 1),
    ("malformed YAML", "    model: jumper\n    takeoff: {preset: [\n", None, None),
    ("not a mapping", "    - just\n    - a list\n", None, None),
]


@pytest.mark.parametrize("label,text,field,line", BAD, ids=[b[0] for b in BAD])
def test_bad_problem_files_fail_naming_the_field(tmp_path, capsys, label, text, field, line):
    path = tmp_path / "bad.yaml"
    path.write_text(textwrap.dedent(text))
    with pytest.raises(InputError) as info:
        problems.load(path)
    err = info.value
    assert err.file == str(path)
    if field is not None:
        assert err.field == field, str(err)
    if line is not None:
        assert err.line == line, str(err)
    message = str(err)
    assert "\n" not in message and str(path) in message
    # the CLI: one line on stderr, exit code 2, nothing written
    out = tmp_path / "out"
    code = main(["solve", str(path), "--out", str(out), "--no-figures"])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.err.strip().count("\n") == 0 and str(path) in captured.err
    assert not out.exists() and not (tmp_path / "out.failed").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


def test_missing_file_is_an_input_error(tmp_path, capsys):
    code = main(["validate", str(tmp_path / "absent.yaml")])
    assert code == 2
    assert "file not found" in capsys.readouterr().err


def test_bad_set_value_is_rejected(capsys):
    assert main(["show", "hubbard1989-optimal", "--set", "takeoff.vx=-3"]) == 2
    err = capsys.readouterr().err
    assert "takeoff.vx" in err and "greater than 0" in err
    assert "from --set takeoff.vx" in err
    assert main(["show", "hubbard1989-optimal", "--set", "noequals"]) == 2


def test_unknown_problem_name_lists_the_named_ones(capsys):
    assert main(["show", "hubbard2099"]) == 2
    assert "hubbard1989-optimal" in capsys.readouterr().err


def test_schema_is_json_schema(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert "JumperProblem" in schema["$defs"] and "SkierProblem" in schema["$defs"]


def test_list_names_every_problem(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in problems.named_problems():
        assert name in out


def test_validate_accepts_every_shipped_file(capsys):
    files = [str(p) for p in problems.named_problems().values()]
    assert main(["validate", *files]) == 0


@pytest.mark.parametrize("name", ["hubbard1989-optimal", "nykanen1988-optimal",
                                  "skate-push-max-distance"])
def test_show_prints_a_problem_that_round_trips(tmp_path, capsys, name):
    assert main(["show", name]) == 0
    text = capsys.readouterr().out
    data = yaml.safe_load(text)
    if data["model"] == "jumper":   # what the defaults and the preset stand for is written out
        assert all(isinstance(v, float) for v in data["jumper"]["links"].values())
        assert None not in (data["takeoff"]["vx"], data["takeoff"]["vy"],
                            data["aerodynamics"]["lift_scale"])
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    assert main(["show", str(path)]) == 0
    again = capsys.readouterr().out
    assert again.replace(f"name: {name}", "") == text.replace(f"name: {name}", "")
