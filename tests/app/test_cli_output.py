"""What the command line prints: help with a description and examples for every command,
published numbers only beside the published take-off, what a simulation has, aligned sweep tables,
JSON on stdout even for errors, quiet broken pipes, and the provenance in solution.json."""

from __future__ import annotations

import argparse
import json
import re
import shlex
import subprocess
import sys
import typing
from datetime import datetime
from pathlib import Path

import pytest

from ski_ocp import problems
from ski_ocp.app import cli
from ski_ocp.app.cli import main

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results"
RIGID = ["simulate", "hubbard1989-rigid", "--no-figures"]


def _subcommands():
    p = cli.parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


@pytest.mark.parametrize("name", sorted(_subcommands()))
def test_every_subcommand_has_a_description_and_an_example(name, capsys):
    with pytest.raises(SystemExit):
        cli.main([name, "--help"])
    text = capsys.readouterr().out
    command = _subcommands()[name]
    assert command.description and len(command.description) > 20
    examples = text.split("examples:", 1)[1].splitlines()
    assert any(line.strip().startswith(f"ski-ocp {name}") for line in examples)


@pytest.mark.parametrize("name", sorted(_subcommands()))
def test_every_option_and_argument_has_a_help_text(name):
    for action in _subcommands()[name]._actions:
        assert action.help, f"ski-ocp {name} {action.option_strings or action.dest}"


def test_solve_help_names_the_ipopt_log_and_the_linear_solver(capsys):
    with pytest.raises(SystemExit):
        cli.main(["solve", "--help"])
    text = capsys.readouterr().out
    assert "solver.print_level=5" in text and "linear_solver" in text


def test_published_numbers_are_shown_only_beside_the_published_take_off(tmp_path, capsys):
    assert cli.main([*RIGID, "--out", str(tmp_path / "a")]) == 0
    assert "(paper: 91.86 m)" in capsys.readouterr().out
    assert cli.main([*RIGID, "--set", "takeoff.vy=-1.5", "--out", str(tmp_path / "b")]) == 0
    assert "(paper:" not in capsys.readouterr().out
    summary = json.loads((tmp_path / "b" / "solution.json").read_text())
    assert "published_reference" not in summary


def test_a_simulation_prints_no_iterations_nor_a_solve_time(tmp_path, capsys):
    assert cli.main([*RIGID, "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert "iterations" not in out and "solve time" not in out
    assert re.search(r"sim\. time\s+\d", out)


def test_sweep_tables_stay_aligned_with_long_point_keys(tmp_path, capsys):
    code = cli.main(["sweep", "hubbard1989-rigid", "--vary", "takeoff.vx=23.5,24.25",
                     "--vary", "takeoff.omega=-0.34,-0.3", "--out", str(tmp_path / "s"),
                     "--no-figures"])
    assert code == 0
    rows = [ln for ln in capsys.readouterr().out.splitlines() if "distance" in ln]
    assert len(rows) == 4 and max(len(r.split()[0]) for r in rows) > 28
    assert len({r.index("distance") for r in rows}) == 1


def test_json_errors_go_to_stdout_as_json_too(tmp_path, capsys):
    assert cli.main(["solve", str(tmp_path / "missing.yaml"), "--json"]) == 2
    cap = capsys.readouterr()
    err = json.loads(cap.out)
    assert err["exit_code"] == 2 and "missing.yaml" in err["error"]
    assert len(cap.err.strip().splitlines()) == 1


def test_report_results_that_is_a_file_is_one_line_exit_2(tmp_path, capsys):
    f = tmp_path / "results.txt"
    f.write_text("x")
    assert cli.main(["report", "--results", str(f), "--no-solve"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a folder" in err[0]
    assert f.read_text() == "x"


def test_a_closed_pipe_ends_the_command_quietly():
    p = subprocess.Popen([sys.executable, "-m", "ski_ocp.app.cli", "list", "--json"],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()   # the reader is gone before anything is written (`| head -0`)
    err = p.stderr.read().decode()
    p.wait(timeout=60)
    assert err == ""
    assert p.returncode == 141


def test_solution_json_carries_the_provenance(tmp_path):
    assert cli.main([*RIGID, "--out", str(tmp_path / "a"), "-q"]) == 0
    v = json.loads((tmp_path / "a" / "solution.json").read_text())["versions"]
    for dist in ("ski_ocp", "casadi", "ipopt", "numpy", "scipy", "pydantic", "pyyaml",
                 "matplotlib", "python", "platform"):
        assert v.get(dist), dist
    assert datetime.fromisoformat(v["date_utc"]).utcoffset().total_seconds() == 0
    if (ROOT / ".git").exists() and subprocess.run(["git", "-C", str(ROOT), "rev-parse",
                                                    "HEAD"], capture_output=True).returncode == 0:
        assert re.fullmatch(r"[0-9a-f]{40}", v["git"]["revision"])
        assert isinstance(v["git"]["dirty"], bool)


def test_every_command_in_the_readme_parses():
    text = (ROOT / "README.md").read_text()
    lines = [ln.split("#", 1)[0].strip() for ln in text.splitlines()
             if ln.startswith("    ski-ocp ")]
    assert len(lines) >= 10
    for line in lines:
        argv = [a for a in shlex.split(line.split(">", 1)[0])[1:] if "*" not in a]
        if argv[-1:] == ["validate"]:
            argv.append("problems/x.yaml")
        try:
            cli.parser().parse_args(argv)
        except SystemExit as stop:   # --help exits 0; anything unknown would be 2
            assert stop.code == 0, line


# ----------------------------------------------------------------------- what a task optimised
def _tasks(cls):
    return typing.get_args(cls.model_fields["task"].annotation)


def test_every_task_of_every_sport_says_what_it_optimises():
    from ski_ocp.jumper import tables as jumper_tables
    from ski_ocp.jumper.schema import JumperProblem
    from ski_ocp.skier import tables as skier_tables
    from ski_ocp.skier.schema import SkierProblem
    assert set(_tasks(JumperProblem)) <= set(jumper_tables.OBJECTIVES)
    assert set(_tasks(SkierProblem)) == set(skier_tables.OBJECTIVES)
    for table in (jumper_tables.OBJECTIVES, skier_tables.OBJECTIVES):
        for entry in table.values():
            assert entry[0] is None and entry[1] or len(entry) == 4


@pytest.mark.parametrize("name", sorted(
    n for n in problems.named_problems() if (RESULTS / n / "solution.json").is_file()))
def test_the_printed_summary_names_the_quantity_optimised_and_its_value(name):
    """On the committed result of every named problem (what the sport names as optimised, read
    from the summary the task wrote)."""
    from ski_ocp.app.cli_results import optimised_line
    from ski_ocp.jumper.tables import optimised as jumper_optimised
    from ski_ocp.skier.tables import optimised as skier_optimised
    problem = problems.load(name)[0]
    summary = json.loads((RESULTS / name / "solution.json").read_text())
    summary["optimised"] = (jumper_optimised(problem) if problem.model == "jumper"
                            else skier_optimised(problem.task))
    line = optimised_line(summary)
    spec = summary["optimised"]
    assert line.startswith("optimised    ")
    if spec["quantity"] is None:
        assert problem.task in ("simulate", "replay", "inverse-dynamics")
        assert spec["why"] in line
        return
    value = summary
    for part in spec["field"].split("."):
        value = value[part]
    assert spec["quantity"] in line and f"{value:.6g}" in line and spec["sense"] in line


def test_a_solve_prints_the_distance_it_maximised(tmp_path, capsys, coarse):
    out = tmp_path / "run"
    assert main(["solve", "hubbard1989-optimal", *sum((["--set", s] for s in coarse("jumper")),
                                                      []), "--no-figures", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    written = json.loads((out / "solution.json").read_text())
    assert written["optimised"]["field"] == "distance_m"
    assert f"optimised    jump distance: {written['distance_m']:.6g} m (maximised)" in printed


@pytest.mark.parametrize("name", [None, *sorted(_subcommands())])
def test_help_shows_no_restructuredtext_markup(name, capsys):
    with pytest.raises(SystemExit):
        cli.main(([name] if name else []) + ["--help"])
    text = capsys.readouterr().out
    assert "usage: ski-ocp" in text
    assert "``" not in text and ":func:" not in text and ":class:" not in text, text


def test_versions_read_off_dist_info_folders_are_the_installed_metadata():
    from importlib import metadata

    from ski_ocp.results import store
    for dist in ("numpy", "scipy", "pydantic", "pyyaml", "matplotlib", "casadi"):
        assert store._dist_info_version(dist) == metadata.version(dist), dist
    assert store._dist_info_version("no-such-distribution") is None
