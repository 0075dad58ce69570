import os
import shutil
import subprocess
import sys
import tempfile

import matplotlib
import pytest

import ski_ocp.app  # noqa: F401  (registers the shipped sports' problem classes)

matplotlib.use("Agg")

#: The user a test marked ``unprivileged`` runs as when the suite runs as root (CI does):
#: root reads folders without read permission and writes into read-only ones, so such a test
#: re-runs itself as this user instead of being skipped.
UNPRIVILEGED_UID = 65534    # nobody


def pytest_configure(config):
    config.addinivalue_line("markers", "unprivileged: needs a user without root's powers "
                            "over file permissions; run as root, it re-runs itself as nobody")


def pytest_pyfunc_call(pyfuncitem):
    """A test marked ``unprivileged``, run as root: the same test in a child pytest as nobody
    (``setpriv``), which must pass."""
    if pyfuncitem.get_closest_marker("unprivileged") is None or os.geteuid() != 0:
        return None
    setpriv = shutil.which("setpriv")
    assert setpriv, "setpriv (util-linux) is needed to run this test as root"
    home = tempfile.mkdtemp(prefix="ski_ocp-unprivileged-")
    try:
        os.chown(home, UNPRIVILEGED_UID, UNPRIVILEGED_UID)
        env = {**os.environ, "HOME": home, "PYTHONDONTWRITEBYTECODE": "1",
               "SKI_OCP_CACHE": os.path.join(home, "cache")}
        run = subprocess.run(
            [setpriv, f"--reuid={UNPRIVILEGED_UID}", f"--regid={UNPRIVILEGED_UID}",
             "--clear-groups", sys.executable, "-m", "pytest", "-q", "-x", "-p",
             "no:cacheprovider", f"--basetemp={os.path.join(home, 'tmp')}", "-m", "",
             pyfuncitem.nodeid],
            cwd=str(pyfuncitem.config.rootpath), env=env, capture_output=True, text=True,
            timeout=600)
    finally:
        shutil.rmtree(home, ignore_errors=True)
    assert run.returncode == 0 and " passed" in run.stdout, run.stdout[-3000:] + run.stderr
    return True

#: Intervals of the coarse meshes the tests solve named problems on, one count per sport:
#: enough for the properties the tests check (monotone distances, one optimum reached two
#: ways, bounds that hold), not for the reference numbers in results/.
COARSE_INTERVALS = {"jumper": 20, "skier": 10}


@pytest.fixture(scope="session")
def coarse():
    """``coarse(model)``: the ``--set`` overrides that put a named problem of ``model``
    ("jumper" or "skier") on the tests' coarse mesh."""
    def overrides(model: str) -> list[str]:
        return [f"transcription.intervals={COARSE_INTERVALS[model]}"]
    return overrides


@pytest.fixture(scope="session")
def result_folder(tmp_path_factory, coarse):
    """``result_folder(name)``: a result folder written by the tests' own run of a named
    problem (optimisations on the coarse mesh, simulations as they are; no figures drawn),
    made once per session. Tests copy it before changing it."""
    made = {}

    def folder(name: str):
        if name not in made:
            import ski_ocp
            problem = ski_ocp.load(name)
            simulation = problem.task in ("simulate", "replay")
            result = ski_ocp.solve(problem, [] if simulation else coarse(problem.model),
                                   check=True)
            made[name] = result.save(tmp_path_factory.mktemp("results") / name, figures=False)
        return made[name]
    return folder


@pytest.fixture
def stop_at_solve(monkeypatch):
    """``stop_at_solve(*classes)``: their ``solve`` records its ``jit`` argument and stops the
    caller; returns (the list the arguments go to, the exception that stops it)."""
    seen = []

    def install(*classes):
        def spy(self, *args, **kwargs):
            seen.append(kwargs.get("jit"))
            raise StopAtSolve
        for cls in classes:
            monkeypatch.setattr(cls, "solve", spy)
        return seen, StopAtSolve
    return install


@pytest.fixture
def builds_of(monkeypatch):
    """``builds_of(module)``: every setup ``module.build_setup`` builds while the test runs,
    in order (a sport's ``build`` module; the list fills as the setups are built)."""
    def install(module):
        made = []
        original = module.build_setup

        def counting(problem):
            made.append(original(problem))
            return made[-1]
        monkeypatch.setattr(module, "build_setup", counting)
        return made
    return install


class StopAtSolve(Exception):
    """Raised by the ``stop_at_solve`` fixture's spies."""
