"""The package as a user installs it: a wheel built from the sources carries every named problem
and data file, and installed (not editable) into a fresh virtual environment it lists and
solves the named problems from a folder outside the checkout, with the checkout's numbers."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

import ski_ocp
from ski_ocp.problems.loading import named_problems

pytestmark = pytest.mark.slow      # builds a wheel and a venv, solves in a subprocess: ~25 s

ROOT = Path(__file__).resolve().parents[1]
NAMED = ROOT / "ski_ocp" / "problems" / "named"


def _run(argv, **kw):
    return subprocess.run(argv, capture_output=True, text=True, timeout=300, **kw)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(wheel path, the fresh venv's bin folder, a working folder outside the checkout)."""
    pytest.importorskip("wheel")
    tmp = tmp_path_factory.mktemp("packaging")
    # build from a copy, so that the build leaves nothing in the checkout
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "ski_ocp", src / "ski_ocp",
                    ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyc"))
    dist = tmp / "dist"
    built = _run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps",
                  "--no-build-isolation", "-q", "-w", str(dist)])
    assert built.returncode == 0, built.stderr[-2000:]
    wheel, = dist.glob("ski_ocp-*.whl")
    venv = tmp / "venv"
    made = _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    assert made.returncode == 0, made.stderr
    bin_dir = venv / ("Scripts" if os.name == "nt" else "bin")
    inst = _run([sys.executable, "-m", "pip", "--python", str(bin_dir / "python"), "install",
                 "--no-deps", "-q", str(wheel)])
    assert inst.returncode == 0, inst.stderr[-2000:]
    # the dependencies (casadi, numpy, ...) from this environment, appended to the new one's
    # path as plain folders: their .pth files (this checkout's editable install) are not run
    site = _run([str(bin_dir / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()"
                 "['purelib'])"]).stdout.strip()
    ours = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    Path(site, "test-dependencies.pth").write_text("\n".join(sorted(ours)) + "\n")
    outside = tmp / "elsewhere"
    outside.mkdir()
    return wheel, bin_dir, outside


def _env():
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"
    return env


def test_the_wheel_carries_every_named_problem_and_data_file(installed):
    wheel, _, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = sorted(p.relative_to(ROOT).as_posix() for p in NAMED.rglob("*") if p.is_file())
    assert shipped and {p for p in shipped if p.endswith(".yaml")}
    assert [p for p in shipped if p not in names] == []


def test_the_wheel_carries_the_docs_the_docstrings_point_to(installed):
    wheel, _, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    docs = sorted(f"ski_ocp/docs/{p.name}" for p in (ROOT / "ski_ocp" / "docs").glob("*.md"))
    assert "ski_ocp/docs/MODELLING.md" in docs
    assert [p for p in docs if p not in names] == []


def test_the_wheel_marks_the_package_as_typed(installed):
    """PEP 561: the ``py.typed`` marker ships, so type checkers read the package's hints."""
    wheel, _, _ = installed
    assert "ski_ocp/py.typed" in set(zipfile.ZipFile(wheel).namelist())


def test_the_installed_package_is_the_wheel_not_the_checkout(installed):
    _, bin_dir, outside = installed
    where = _run([str(bin_dir / "python"), "-c", "import ski_ocp; print(ski_ocp.__file__)"],
                 cwd=outside, env=_env())
    assert where.returncode == 0, where.stderr
    assert Path(where.stdout.strip()).is_relative_to(bin_dir.parent)


def test_installed_cli_lists_every_named_problem_from_outside_the_checkout(installed):
    _, bin_dir, outside = installed
    listed = _run([str(bin_dir / "ski-ocp"), "list"], cwd=outside, env=_env())
    assert listed.returncode == 0, listed.stderr
    first_words = {line.split()[0] for line in listed.stdout.splitlines() if line.strip()}
    assert set(named_problems()) <= first_words


def test_installed_cli_solves_a_named_problem_with_the_checkouts_numbers(installed):
    _, bin_dir, outside = installed
    solved = _run([str(bin_dir / "ski-ocp"), "solve", "hubbard1989-rigid", "--out", "D",
                   "--json"], cwd=outside, env=_env())
    assert solved.returncode == 0, solved.stderr
    brief = json.loads(solved.stdout)
    assert (outside / "D" / "solution.json").is_file()
    assert (outside / "D" / "trajectory.png").is_file()
    here = ski_ocp.solve("hubbard1989-rigid").summary
    assert brief["distance_m"] == pytest.approx(here["distance_m"], abs=1e-9)
