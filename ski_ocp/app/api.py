"""The public Python API: load a problem, solve or simulate it, save the result, run a sweep.

    import ski_ocp
    problem = ski_ocp.load("hubbard1989-optimal", set={"takeoff.vy": -0.5})
    result = ski_ocp.solve(problem)
    result.status, result.summary["distance_m"]
    result.solution.sample("th1", t)
    result.save("my-run")
    sweep = ski_ocp.sweep(problem, vary={"takeoff.vx": "22:24:0.5"}, workers=2)

Bad input raises :class:`ski_ocp.InputError`, whose message is the one line the command line
prints. The problem-file fields are described in ``docs/PROBLEMS.md`` and by
``ski-ocp show NAME``; the models in ``docs/MODELLING.md``.
"""

from __future__ import annotations

import copy
import json
import tempfile
from dataclasses import dataclass, fields
from pathlib import Path

import yaml

from ski_ocp import problems
from ski_ocp.app.figures import draw_figures
from ski_ocp.app.run import run
from ski_ocp.app.sweep import SweepResult, plan_sweep, run_sweep
from ski_ocp.errors import InputError
from ski_ocp.problems.schema import JumperProblem, SkierProblem
from ski_ocp.results.record import RunResult

Problem = JumperProblem | SkierProblem


@dataclass
class Result(RunResult):
    """A solved or simulated problem.

    Attributes: ``success`` (bool), ``status`` (the solver's or simulator's status string),
    ``summary`` (every number of ``solution.json``: SI units, e.g. ``distance_m``,
    ``flight_time_s``), ``columns`` (the trajectory, name → array, as in ``trajectory.csv``),
    ``units`` (column → unit), ``tables`` (extra CSV tables) and ``solution`` (the engine's
    :class:`ski_ocp.ocp.Solution` for optimisation tasks, None for simulations), whose
    ``sample(name, t)`` evaluates any state, control or algebraic variable at times ``t`` [s].
    """

    @property
    def status(self) -> str:
        return self.summary.get("status")

    def save(self, out, *, figures: bool = True) -> Path:
        """Write the result folder the command line writes (``solution.json``,
        ``trajectory.csv``, tables and, unless ``figures=False``, the figures) to ``out``; a
        failed run goes to ``<out>.failed/``. Returns the folder written."""
        where = RunResult.save(self, out)
        if figures:
            draw_figures(where)
        return where


def _assignments(set) -> list[str]:
    """``--set`` strings from a mapping {field path: value} (or a list of 'path=value')."""
    if set is None:
        return []
    if isinstance(set, dict):
        out = []
        for path, value in set.items():
            text = value if isinstance(value, str) else json.dumps(value)
            out.append(f"{path}={text}")
        return out
    if isinstance(set, str):
        return [set]
    return list(set)


def load(problem, set=None) -> Problem:
    """A validated problem.

    Parameters
    ----------
    problem : str, path or problem
        A named problem (``ski-ocp list``), a YAML file, or an already loaded problem.
    set : dict, optional
        Field overrides, ``{"takeoff.vy": -0.5}`` (field paths as in the YAML file, SI units,
        degrees only in fields ending in ``_deg``), applied before validation.

    Raises
    ------
    InputError
        For any bad file, field or value; ``str(err)`` is one line naming file, field and why.
    """
    if isinstance(problem, (JumperProblem, SkierProblem)):
        if not set:
            return problem
        data = problem.model_dump(mode="json")
        problems.apply_overrides(data, _assignments(set))
        return problems.validate(data)
    loaded, _ = problems.load(problem, _assignments(set))
    return loaded


def solve(problem, set=None, progress=None) -> Result:
    """Solve (or, for ``task: simulate`` / ``replay``, simulate) a problem.

    Parameters
    ----------
    problem : str, path or problem
        As for :func:`load`.
    set : dict, optional
        Field overrides, as for :func:`load`.
    progress : callable, optional
        Called with (iteration, objective, primal infeasibility, dual infeasibility) at every
        solver iteration; the objective in the problem's own units (the jumper's: minus the
        distance [m] plus the torque regulariser).

    Returns
    -------
    Result
        Check ``result.success``: a solver that did not converge returns a result too, with
        its status and worst constraint violation in ``result.summary``.
    """
    loaded = load(problem, set)
    rr = run(loaded, progress=progress)
    return Result(**{f.name: getattr(rr, f.name) for f in fields(RunResult)})


def sweep(problem, vary: dict, set=None, out=None, workers: int = 1, resume: bool = False,
          figures: bool = True, scheduler: str | None = None,
          sensitivity: bool = True) -> SweepResult:
    """Solve a problem at every point of a grid of field values, each point warm-started from
    its neighbour.

    Parameters
    ----------
    problem : str, path or problem
        As for :func:`load`.
    vary : dict
        Field path → ``"start:stop:step"`` (inclusive) or a list of values, e.g.
        ``{"takeoff.vx": "22:24:0.5"}``; several fields make a grid.
    set : dict, optional
        Field overrides applied to every point.
    out : path, optional
        The sweep folder (default ``runs/sweeps/NAME``).
    workers : int
        Processes (1: in this process).
    resume : bool
        Keep points already solved in ``out`` for the same problem.
    figures : bool
        Draw the sweep's figures.
    scheduler : str, optional
        Address of a Dask distributed scheduler to run the chains on.
    sensitivity : bool
        For the jumper's optimal flight: d(distance)/d(take-off velocity) [m per m/s] at the
        nominal take-off, into ``sensitivity.json`` (a few extra solves).

    Returns
    -------
    SweepResult
        ``rows`` (one dict per point, as in ``summary.csv``), ``failed``, ``wall_time_s``.
    """
    axes = [f"{p}={v if isinstance(v, str) else ','.join(str(x) for x in v)}"
            for p, v in vary.items()]
    if isinstance(problem, (JumperProblem, SkierProblem)):
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{problem.name}.yaml"
            data = copy.deepcopy(problem.model_dump(mode="json"))
            path.write_text(yaml.safe_dump(data, sort_keys=False))
            plan = plan_sweep(path, vary=axes, overrides=_assignments(set), out=out)
    else:
        plan = plan_sweep(problem, vary=axes, overrides=_assignments(set), out=out)
    return run_sweep(plan, workers=workers, scheduler=scheduler, resume=resume,
                     figures=figures, sensitivity=sensitivity)


__all__ = ["load", "solve", "sweep", "Result", "InputError"]
