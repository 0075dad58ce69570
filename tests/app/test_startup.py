"""Start-up imports only what a command uses (a property of fresh interpreters, not a timing):
``import ski_ocp`` and the commands on problem files load neither matplotlib, scipy nor the
skier's 3-D model, and a solve without figures never loads matplotlib."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("matplotlib", "scipy", "ski_ocp.mechanics.multibody3d", "ski_ocp.skier.model")

# run the command line in a fresh interpreter, then print which of the modules asked about
# were loaded
PROBE = """
import json, sys
from ski_ocp.app.cli import main
argv, asked = json.loads(sys.argv[1]), json.loads(sys.argv[2])
try:
    code = main(argv) if argv else 0
except SystemExit as stop:
    code = stop.code
sys.stdout.flush()
print("\\nLOADED " + json.dumps({"code": code,
                                 "loaded": [m for m in asked if m in sys.modules]}))
"""


def loaded_after(argv, asked, cwd, setup=""):
    """The modules of ``asked`` that a fresh interpreter has loaded after ``setup`` and the
    command line ``argv`` (and the exit code)."""
    r = subprocess.run([sys.executable, "-c", setup + PROBE, json.dumps(argv),
                        json.dumps(list(asked))], capture_output=True, text=True, cwd=cwd,
                       timeout=600)
    line = next((x for x in r.stdout.splitlines() if x.startswith("LOADED ")), None)
    assert line is not None, r.stdout[-2000:] + r.stderr[-2000:]
    out = json.loads(line[len("LOADED "):])
    return out["code"], out["loaded"]


def test_import_ski_ocp_loads_no_numerical_library(tmp_path):
    asked = HEAVY + ("numpy", "casadi", "pydantic", "yaml", "ski_ocp.app.api",
                     "ski_ocp.jumper.model")
    code, loaded = loaded_after([], asked, tmp_path, setup="import ski_ocp\n")
    assert code == 0 and loaded == []


def test_the_public_names_load_on_first_use(tmp_path):
    """The lazy face really gives the API: after touching ``ski_ocp.Problem`` the API module
    is there, and ``dir(ski_ocp)`` lists every public name before any is loaded."""
    setup = ("import ski_ocp\nnames = set(dir(ski_ocp))\n"
             "assert {'load', 'solve', 'open_result', 'sweep', 'Result', 'Solution', "
             "'SweepResult', 'InputError', 'SolverError', 'Problem'} <= names, names\n"
             "ski_ocp.Problem\n")
    code, loaded = loaded_after([], ("ski_ocp.app.api", "matplotlib"), tmp_path, setup=setup)
    assert code == 0 and loaded == ["ski_ocp.app.api"]


@pytest.mark.parametrize("argv", [["--help"], ["solve", "--help"]])
def test_help_loads_no_numerical_library(argv, tmp_path):
    code, loaded = loaded_after(argv, HEAVY + ("numpy", "casadi", "pydantic", "yaml",
                                              "ski_ocp.jumper", "ski_ocp.skier"), tmp_path)
    assert code == 0 and loaded == []


def test_list_reads_yaml_only(tmp_path):
    code, loaded = loaded_after(["list"], HEAVY + ("numpy", "casadi", "pydantic",
                                                   "ski_ocp.jumper", "ski_ocp.skier"), tmp_path)
    assert code == 0 and loaded == []


@pytest.mark.parametrize("argv", [["show", "hubbard1989-optimal"],
                                  ["show", "skate-stroke-replay"],
                                  ["validate", "hubbard1989-optimal", "skate-push-max-distance"],
                                  ["schema"], ["schema", "--resolved"]])
def test_problem_file_commands_load_neither_matplotlib_scipy_nor_the_3d_model(argv, tmp_path):
    code, loaded = loaded_after(argv, HEAVY, tmp_path)
    assert code == 0 and loaded == []


def test_a_solve_without_figures_never_loads_matplotlib(tmp_path, coarse):
    argv = ["solve", "hubbard1989-optimal", "--no-figures", "--quiet", "--out",
            str(tmp_path / "run")] + [a for o in coarse("jumper") for a in ("--set", o)]
    code, loaded = loaded_after(argv, ("matplotlib", "scipy", "ski_ocp.skier.model",
                                       "ski_ocp.app.sweep"), tmp_path)
    assert code == 0 and loaded == []
    assert (tmp_path / "run" / "solution.json").is_file()
    assert not list((tmp_path / "run").glob("*.png"))


def test_the_probe_sees_a_module_that_was_loaded(tmp_path):
    """The check above can fail: drawing figures does load matplotlib."""
    code, loaded = loaded_after(["schema"], ("matplotlib", "json"), tmp_path,
                                setup="import matplotlib\n")
    assert code == 0 and loaded == ["matplotlib", "json"]


def test_the_console_entry_flushes_everything_and_keeps_the_exit_codes(tmp_path):
    """``python -m ski_ocp`` exits without tearing the interpreter down: what it printed is
    all there (a long JSON document through a pipe) and the exit codes are main's."""
    r = subprocess.run([sys.executable, "-m", "ski_ocp", "schema"], capture_output=True,
                       text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0 and len(r.stdout) > 10_000
    assert json.loads(r.stdout)["$schema"].startswith("https://json-schema.org/")
    bad = subprocess.run([sys.executable, "-m", "ski_ocp", "solve", "no-such-problem"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "no-such-problem" in bad.stderr
