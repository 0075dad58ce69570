"""Run a validated problem: the dispatch table from (model, task) to the sport's task function."""

from __future__ import annotations

from ski_ocp.jumper import build as jumper_build
from ski_ocp.jumper import tasks as jumper_tasks
from ski_ocp.problems.schema import JumperProblem, SkierProblem
from ski_ocp.results.record import RunResult
from ski_ocp.skier import build as skier_build
from ski_ocp.skier import tasks as skier_tasks

TASKS = {
    ("jumper", "simulate"): jumper_tasks.simulate,
    ("jumper", "optimal"): jumper_tasks.optimise,
    ("jumper", "rigid-omega"): jumper_tasks.optimise,
    ("jumper", "calibrate"): jumper_tasks.optimise,
    ("jumper", "inverse-dynamics"): jumper_tasks.inverse_dynamics,
    ("jumper", "track"): jumper_tasks.track,
    ("jumper", "jump"): jumper_tasks.jump,
    ("jumper", "table"): jumper_tasks.table,
    ("skier", "replay"): skier_tasks.replay,
    ("skier", "max-distance"): skier_tasks.optimise,
    ("skier", "min-effort"): skier_tasks.optimise,
}


def run(problem: JumperProblem | SkierProblem, progress=None) -> RunResult:
    """Simulate or solve a validated problem with the task it names; ``progress`` receives
    the solver's iterations (see ``ski_ocp.app.progress``)."""
    task = TASKS.get((getattr(problem, "model", None), getattr(problem, "task", None)))
    if task is None:
        raise TypeError(f"not a problem: {type(problem).__name__}")
    return task(problem, progress)


def check(problem: JumperProblem | SkierProblem) -> None:
    """Check what validation of the file alone cannot: the data files a problem names and the
    geometry its defaults complete; raises :class:`~ski_ocp.errors.InputError`."""
    if isinstance(problem, JumperProblem):
        jumper_build.check_inputs(problem)
    else:
        skier_build.check_inputs(problem)
