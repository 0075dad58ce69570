"""Bad input found after loading (by a sport's build code, by the sweep planner) still names
the problem file and the line the bad field is on, like the loader's own errors; degenerate hill
profiles are refused by their spacing before anything large is allocated; and the output
folder's last holes (a loop of symbolic links) are refused before the solve."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from ski_ocp.app import cli, cli_results
from ski_ocp.environment.hill import MIN_SPACING, Hill
from ski_ocp.errors import InputError


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def _refused(capsys, argv, *named):
    code = cli.main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for n in named:
        assert n in err, err
    return err


# the error, the problem text, the file:line and field the message must name
LATE_ERRORS = {
    "unknown aerodynamic coefficient": ("""\
        extends: hubbard1989-optimal
        aerodynamics:
          coefficients:
            drag_c0: 0.1
            drag_cX: 0.1
        """, 5, "aerodynamics.coefficients.drag_cX", "unknown coefficient 'drag_cX'"),
    "push.stroke beyond the force data": ("""\
        extends: skate-stroke-replay
        push:
          stroke: 50
        """, 3, "push.stroke", "stroke 50 requested, 4 found"),
    "snow.mu null in a push problem": ("""\
        extends: skate-push-max-distance
        snow:
          mu: null
        """, 3, "snow.mu", "need a friction coefficient"),
    "stroke extension outside the control bounds": ("""\
        extends: skate-push-max-distance
        control:
          extension: [0.1, 0.2]
        """, 3, "stroke.extension", "outside control.extension"),
}


@pytest.mark.parametrize("case", list(LATE_ERRORS))
def test_an_error_of_the_sports_build_code_names_the_problem_file_and_line(tmp_path, capsys,
                                                                          case):
    text, line, field, what = LATE_ERRORS[case]
    path = _write(tmp_path, "p.yaml", text)
    out = tmp_path / "out"
    _refused(capsys, ["solve", str(path), "--out", str(out), "--no-figures"],
             f"{path}:{line}: {field}: ", what)
    assert not out.exists() and not (tmp_path / "out.failed").exists()


def test_a_field_set_on_the_command_line_is_named_as_such(tmp_path, capsys):
    path = _write(tmp_path, "p.yaml", "extends: skate-push-max-distance\n")
    err = _refused(capsys, ["solve", str(path), "--set", "control.extension=[0.1, 0.2]",
                            "--out", str(tmp_path / "out"), "--no-figures"],
                   f"{path}: stroke.extension", "(from --set control.extension)")
    assert f"{path}:" not in err.replace(f"{path}: ", "")


def test_a_field_given_by_the_parent_names_the_parents_line(tmp_path, capsys):
    parent = _write(tmp_path, "parent.yaml", """\
        extends: hubbard1989-optimal
        description: a parent with a typo
        aerodynamics:
          coefficients: {lift_cX: 0.2}
        """)
    child = _write(tmp_path, "child.yaml", "extends: parent.yaml\ntakeoff: {vx: 24}\n")
    _refused(capsys, ["solve", str(child), "--out", str(tmp_path / "out"), "--no-figures"],
             f"{parent}:4: aerodynamics.coefficients.lift_cX: unknown coefficient")


@pytest.mark.parametrize("case", ["unknown aerodynamic coefficient",
                                  "push.stroke beyond the force data",
                                  "snow.mu null in a push problem",
                                  "stroke extension outside the control bounds"])
def test_validate_finds_them_and_names_the_line_too(tmp_path, capsys, case):
    text, line, field, what = LATE_ERRORS[case]
    path = _write(tmp_path, "p.yaml", text)
    _refused(capsys, ["validate", str(path)], f"{path}:{line}: {field}: ", what)


def test_a_5000_digit_integer_names_its_line_and_field(tmp_path, capsys):
    path = _write(tmp_path, "p.yaml", "extends: hubbard1989-rigid\ntakeoff:\n  vx: "
                  + "9" * 5000 + "\n")
    _refused(capsys, ["validate", str(path)], f"{path}:3: takeoff.vx: ", "integer too long")


def test_a_5000_digit_integer_in_a_list_item_names_the_item(tmp_path, capsys):
    path = _write(tmp_path, "p.yaml", "extends: hubbard1989-optimal\nwind:\n  stations:\n"
                  "  - {x: 0, wx: 1, wy: 0}\n  - {x: 5, wx: " + "9" * 5000 + ", wy: 0}\n")
    _refused(capsys, ["validate", str(path)], f"{path}:5: wind.stations.1.wx: ",
             "integer too long")


# ----------------------------------------------------------------------- sweep blocks
@pytest.mark.parametrize("spec,what", [
    ("hello", "not a number: 'hello'"), ('"22:26:0"', "step 0 does not lead from 22 to 26"),
    ('"22:26:-1"', "step -1 does not lead"), ('"nan:1:0.1"', "must be finite"),
    ('"0:1:0.000001"', "more than 100000 points"), ('"22,22.0000000000001"', "repeated"),
    ('"-5,2"', "greater than 0"), ("[22, .nan]", "not a finite number: 'nan'"),
    ("[22, 1.0e+400]", "not a finite number: 'inf'"), ("{a: 1}", "cannot read values"),
])
def test_a_bad_sweep_block_names_the_file_and_the_line_of_the_varied_field(tmp_path, capsys,
                                                                          spec, what):
    path = _write(tmp_path, "s.yaml", f"""\
        extends: hubbard1989-optimal
        sweep:
          vary:
            takeoff.vy: "0,0.1"
            takeoff.vx: {spec}
        """)
    out = tmp_path / "sweep"
    _refused(capsys, ["sweep", str(path), "--out", str(out), "--no-figures"],
             f"{path}:5: sweep.vary.takeoff.vx: ", what)
    assert not out.exists()


@pytest.mark.parametrize("spec,what", [
    ('"22:.inf:1"', "range bounds must be numbers"), ('"nan:1:0.1"', "must be finite"),
    ("[22, .nan]", "not a finite number: 'nan'"), ('"22:26:0"', "step 0"),
])
def test_validate_reads_a_sweep_blocks_values_as_the_sweep_does(tmp_path, capsys, spec, what):
    # a range string passed validate and failed only when swept; a NaN in a list got the
    # union type's "Input should be a valid string"
    path = _write(tmp_path, "s.yaml", f"""\
        extends: hubbard1989-optimal
        sweep:
          vary:
            takeoff.vx: {spec}
        """)
    _refused(capsys, ["validate", str(path)], f"{path}:4: sweep.vary.takeoff.vx: ", what)


@pytest.mark.parametrize("together", ["true", "1", "yes"])
def test_fields_varied_together_may_repeat_values_however_together_is_spelled(tmp_path,
                                                                           capsys, together):
    # 'together' is read as the schema reads a bool; the values' check must read it alike
    path = _write(tmp_path, "s.yaml", f"""\
        extends: hubbard1989-optimal
        sweep:
          together: {together}
          vary:
            takeoff.vx: [22, 22]
            takeoff.vy: [0, 1]
        """)
    assert cli.main(["validate", str(path)]) == 0, capsys.readouterr().err


def test_a_sweep_block_with_too_many_points_names_the_block(tmp_path, capsys):
    path = _write(tmp_path, "s.yaml", """\
        extends: hubbard1989-optimal
        sweep:
          vary: {takeoff.vx: "22:26:0.001", takeoff.vy: "0:1:0.1"}
        """)
    _refused(capsys, ["sweep", str(path), "--out", str(tmp_path / "sw"), "--no-figures"],
             f"{path}:3: sweep.vary: ", "more than 20000")


@pytest.mark.parametrize("spec,what", [
    ("22:26:0", "step 0"), ("22:26:-1", "step -1"), ("nan:1:0.1", "must be finite"),
    ("0:1:0.000001", "more than 100000 points"), ("1e999", "not a finite number"),
    ("22,,23", "not a number: ''"), ("", "no values given"),
])
def test_a_bad_vary_flag_is_named_as_the_flag(tmp_path, capsys, spec, what):
    _refused(capsys, ["sweep", "hubbard1989-optimal", "--vary", f"takeoff.vx={spec}", "--out",
                      str(tmp_path / "sw"), "--no-figures"], "--vary takeoff.vx: ", what)
    assert not (tmp_path / "sw").exists()


# ----------------------------------------------------------------------- hill spacing
def _profile(tmp_path, first_gap):
    # the first points that close: the median spacing sets the length of the continuation
    x = np.concatenate([first_gap * np.arange(12), np.linspace(1.0, 100.0, 100)])
    path = tmp_path / "hill.csv"
    path.write_text("x,y\n" + "".join(f"{float(a)!r},{-0.5 * float(a)!r}\n" for a in x))
    return path


def test_hill_points_1e_12_m_apart_are_refused_naming_line_and_minimum_spacing(tmp_path,
                                                                             capsys):
    """36 TiB were asked of numpy for the tangent continuation behind the edge; the check
    comes first, so the refusal fits in a 3 GB address space (casadi and numpy included)."""
    csv = _profile(tmp_path, 1e-12)
    path = _write(tmp_path, "p.yaml", f"extends: hubbard1989-rigid\n"
                                      f"hill: {{kind: profile, profile: {csv}}}\n")
    code = ("import resource, sys\n"
            "resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))\n"
            "from ski_ocp.app.cli import main\n"
            "sys.exit(main(sys.argv[1:]))\n")
    done = subprocess.run([sys.executable, "-c", code, "simulate", str(path), "--out",
                           str(tmp_path / "out"), "--no-figures"], capture_output=True,
                          text=True, timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"))
    err = done.stderr.strip()
    assert done.returncode == 2, err
    assert len(err.splitlines()) == 1 and f"{csv}:3: x: " in err, err
    assert "1e-12 m apart" in err and f"at least {MIN_SPACING:g} m apart" in err, err
    assert not (tmp_path / "out").exists()
    assert resource.getrlimit(resource.RLIMIT_AS)[0] != 3 << 30   # the limit was the child's


def test_hill_points_closer_than_the_minimum_spacing_are_refused_from_arrays_too():
    x = np.array([0.0, 1e-12, 1.0, 2.0, 3.0])
    with pytest.raises(InputError, match=r"points 1 and 2|points 0 and 1"):
        Hill(x, -0.5 * x)
    # at the minimum spacing a profile is accepted (and is the straight line it samples)
    x = np.concatenate([[0.0, MIN_SPACING], np.linspace(0.01, 50.0, 200)])
    hill = Hill(x, -0.5 * x)
    assert hill.height(20.0) == pytest.approx(-10.0, abs=1e-9)
    assert hill.arc_length(20.0) == pytest.approx(20.0 * np.hypot(1.0, 0.5), rel=1e-9)


# ----------------------------------------------------------------------- output folders
def test_a_loop_of_symbolic_links_as_out_is_refused_before_the_solve(tmp_path, capsys,
                                                                     monkeypatch):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    monkeypatch.setattr(cli_results, "run",
                        lambda *a, **k: pytest.fail("solved before refusing"))
    _refused(capsys, ["simulate", "hubbard1989-rigid", "--out", str(tmp_path / "a")],
             "--out", "leads nowhere")


def test_a_sweep_of_a_problem_the_build_code_refuses_is_exit_2_before_any_point(tmp_path,
                                                                              capsys):
    text, line, field, what = LATE_ERRORS["snow.mu null in a push problem"]
    path = _write(tmp_path, "p.yaml", text)
    out = tmp_path / "sweep"
    _refused(capsys, ["sweep", str(path), "--vary", "stroke.v0=5,6", "--out", str(out),
                      "--no-figures"], f"{path}:{line}: {field}: ", what)
    assert not out.exists()   # no point was solved (each would have failed alike)


# ----------------------------------------------------------------------- a change over a parent
def test_an_error_about_a_section_names_the_users_changed_field_not_the_parents(tmp_path,
                                                                                capsys):
    """The hill check names the section ``hill``; the parent gives the section, the child
    only its ``l1``: the child's line of ``l1`` is named."""
    _write(tmp_path, "parent.yaml", "extends: hubbard1989-optimal\nhill:\n  w: 80\n")
    child = _write(tmp_path, "child.yaml", "extends: parent.yaml\ndescription: mine\n"
                   "hill:\n  l1: 90\n")
    err = _refused(capsys, ["validate", str(child)], f"{child}:4: hill: ", "out of order")
    assert "parent.yaml" not in err


def test_an_error_about_a_section_names_the_set_that_changed_it(tmp_path, capsys):
    parent = _write(tmp_path, "parent.yaml", "extends: hubbard1989-optimal\nhill:\n  w: 80\n")
    err = _refused(capsys, ["solve", str(parent), "--set", "hill.l1=90", "--no-figures",
                            "--out", str(tmp_path / "out")],
                   "hill: ", "(from --set hill.l1)")
    assert f"{parent}: hill: " in err      # the file, but none of its lines
    assert not (tmp_path / "out").exists()


def test_a_bad_field_of_the_parent_is_still_named_in_the_parent(tmp_path, capsys):
    parent = _write(tmp_path, "parent.yaml", "extends: hubbard1989-optimal\naerodynamics:\n"
                    "  coefficients: {drag_c0: -5}\n")
    child = _write(tmp_path, "child.yaml", "extends: parent.yaml\naerodynamics:\n  rho: 1.2\n")
    _refused(capsys, ["validate", str(child)], f"{parent}:3: aerodynamics.coefficients: ",
             "negative drag area")


@pytest.mark.parametrize("value, says", [
    ("-1", "greater than or equal to 0 (got -1)"),
    (".nan", "finite number"),
    ("often", "'auto' or a valid number (got 'often')"),
])
def test_a_field_of_auto_or_a_number_names_itself_and_what_the_value_lacks(tmp_path, capsys,
                                                                          value, says):
    """``auto`` or a number: the error names the field (not pydantic's tag of the union's
    alternative) and, for a number, what the number lacks rather than "should be 'auto'"."""
    out = tmp_path / "out"
    assert cli.main(["solve", "jump-hubbard1989", "--no-figures", "--out", str(out),
                     "--set", f"strength.flight_rate_weight={value}"]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "strength.flight_rate_weight:" in err and "literal" not in err, err
    assert says in err, err
