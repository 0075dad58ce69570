"""Run a validated problem: the task its sport registers for it (``app/sports.py``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ski_ocp.app.sports import resolve, sport_of
from ski_ocp.errors import InputError
from ski_ocp.problems.files import located

if TYPE_CHECKING:
    from ski_ocp.results.record import RunResult


def run(problem, progress=None) -> RunResult:
    """Simulate or solve a validated problem with the task it names; ``progress`` receives
    the solver's iterations (see ``ski_ocp.app.progress``)."""
    entry = sport_of(problem)
    task = getattr(problem, "task", None)
    if task not in entry.tasks:
        raise TypeError(f"no task {task!r} is registered for the {entry.model}")
    try:
        return entry.task(task)(problem, progress)
    except InputError as err:   # found by the sport's build code: name the file and line
        raise located(err, problem) from None


def check(problem) -> None:
    """Check what validation of the file alone cannot: the data files a problem names and the
    geometry its defaults complete; raises :class:`~ski_ocp.errors.InputError`."""
    try:
        resolve(sport_of(problem).check_inputs)(problem)
    except InputError as err:
        raise located(err, problem) from None
