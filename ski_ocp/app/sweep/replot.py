"""Redraw a sweep's figures from its saved point files (no solving): ``ski-ocp plot SWEEP_DIR``.

The points are taken as they are in the folder, whichever problem file version wrote them
(the sweep command itself re-solves points whose problem changed); the axes and the
nominal problem come from the sweep's problem: the named problem and the ``--vary``/``--set``
flags its ``sweep.json`` records, else the one named like the folder.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from ski_ocp.app.cli_help import EXIT_OK, say
from ski_ocp.app.figures import plot_result_dir
from ski_ocp.app.sweep.folder import SWEEP_MARK, collect
from ski_ocp.app.sweep.plan import plan_sweep
from ski_ocp.app.sweep.plots import plot_sweep
from ski_ocp.errors import InputError
from ski_ocp.problems.files import named_problems
from ski_ocp.results.store import read_summary


def is_sweep_dir(folder) -> bool:
    """A sweep folder: a ``summary.csv`` and a ``points/`` folder."""
    folder = Path(folder)
    return (folder / "summary.csv").is_file() and (folder / "points").is_dir()


def _recorded(folder: Path):
    """(named problem, --vary specs, --set overrides) that the folder's ``sweep.json`` records;
    a problem that is not a named one (a path, or something else) is not taken from the file."""
    try:
        mark = read_summary(folder / SWEEP_MARK, what="sweep mark")
    except InputError:
        return None, [], []
    name = mark.get("sweep")
    vary, overrides = mark.get("vary") or [], mark.get("overrides") or []
    if not (isinstance(vary, list) and all(isinstance(v, str) for v in vary)
            and isinstance(overrides, list) and all(isinstance(o, str) for o in overrides)):
        return None, [], []
    if not isinstance(name, str) or name not in named_problems():
        name = None
    return name, vary, overrides


def replot_sweep(folder, problem_ref=None, formats=None) -> list[Path]:
    """Draw the figures of the sweep in ``folder`` from its point files; returns the files.

    Parameters
    ----------
    folder : path-like
        The sweep folder (``summary.csv``, ``points/``).
    problem_ref : str, optional
        The sweep's problem (name or YAML file); default: the folder's name.
    formats : sequence of str, optional
        Figure formats (``"png"``, ``"svg"``), as in ``results.figures.save_figure``.
    """
    folder = Path(folder)
    if not is_sweep_dir(folder):
        raise InputError("not a sweep folder (no summary.csv and points/)", file=folder)
    ref, vary, overrides = _recorded(folder)
    if problem_ref is not None or ref is None:
        ref = problem_ref or folder.name
    plan = plan_sweep(ref, vary=vary or None, overrides=overrides or None, out=folder)
    # any finished record of a point counts: its problem hash is not checked here
    plan = dataclasses.replace(plan, point_hash={k: None for k in plan.point_hash})
    rows = collect(plan)
    if not any(r.get("success") for r in rows):
        raise InputError("no solved point in the folder's points/ for this sweep's axes",
                         file=folder)
    sens = None
    if (folder / "sensitivity.json").is_file():
        try:
            sens = json.loads((folder / "sensitivity.json").read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):   # damaged: the figures go without it
            sens = None
        if not isinstance(sens, dict):
            sens = None
    return plot_sweep(plan, rows, sens, formats=formats)


def run_plot_cli(args) -> int:
    """``ski-ocp plot FOLDER``: the figures of a result folder, or of a sweep folder."""
    d = Path(args.result_dir)
    if not (d / "solution.json").exists() and is_sweep_dir(d):
        for p in replot_sweep(d, args.problem, formats=args.format):
            say(args, p)
        return EXIT_OK
    if not (d / "solution.json").exists():
        raise InputError("not a result folder (no solution.json)", file=d)
    for p in plot_result_dir(d, formats=args.format):
        say(args, p)
    return EXIT_OK
