"""The sports: one registration each, naming where everything a sport owns lives — its
problem class (the schema of its problem files) and data-file check, tasks, input checks,
``show`` extras, figures, animation, sweep chains with their figures, README tables and
post-sweep studies, report sections and benchmark cases (docs/ARCHITECTURE.md, "Adding a
sport"). Outside this module and the sports' own packages, nothing in the package names a
sport (``tests/app/test_sports.py`` parses the source to hold that).

Every entry is a ``"module:attribute"`` reference, imported on first use only (and the
records are named tuples, which load less than dataclasses): registering a sport imports
none of its modules, so that ``ski-ocp --help``, ``list`` and ``import ski_ocp`` load neither
the sports' models nor matplotlib, and a solve loads only its own sport's task. A sport
package never imports the app: the app holds this table. A sport from outside the package is
added with :func:`register` (``ski_ocp.app.sports.register(Sport(...))``), which also gives
its problem class to the problem-file layer (``ski_ocp.problems.register_schema``).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any, NamedTuple

from ski_ocp.errors import InputError
from ski_ocp.problems import registered as problem_schemas


def resolve(ref: str) -> Any:
    """The object a ``"package.module:attribute"`` reference names (the module imported now)."""
    module, _, attribute = ref.partition(":")
    return getattr(importlib.import_module(module), attribute)


class Animation(NamedTuple):
    """A sport's animation of a result folder.

    ``function(summary, trajectory, extra, path, frames=, dpi=, mp4=)`` writes ``file`` (and an
    MP4 beside it) and returns the files written; ``extra`` is the table ``extra_table`` of the
    folder (None when absent, read checked for ``extra_columns``); ``columns`` are the
    trajectory columns it needs; ``description`` says what it shows (``ski-ocp animate
    --help``)."""

    function: str
    file: str
    columns: tuple[str, ...]
    extra_table: str | None = None
    extra_columns: tuple[str, ...] = ()
    description: str = ""


class SweepStudy(NamedTuple):
    """What a sweep's folder gets after its points are solved (e.g. a sensitivity study).

    ``function(plan, rows, points, out, figures=) -> dict | None`` (``points``: one dict per
    point with ``key``, ``data`` (the point's problem), ``record`` and ``trajectory`` (its
    file)) returns the study's numbers (None: it does not apply to this sweep) and writes
    its files into ``out``; the numbers are the sweep result's attribute ``name``.
    ``readme`` refers to ``(numbers) -> [lines]`` added to the README, ``lines`` to the same
    for the command line's summary; ``files`` is named in the README's list of files.
    ``before_figures``: run before the figures are drawn (they are given its numbers as
    ``sensitivity``). ``optional``: skipped when the sweep is run with ``sensitivity=False``
    (benchmarks)."""

    name: str
    function: str
    readme: str | None = None
    lines: str | None = None
    files: str | None = None
    before_figures: bool = False
    optional: bool = False


class SweepChain(NamedTuple):
    """How a sweep continues a sport's problems from point to point.

    ``cls`` is a chain class (``attempt``, ``finish``, ``guess_from_csv``; see
    ``ski_ocp.jumper.sweep.JumperChain``) built with the sweep options named in ``options``
    (e.g. ``predictor``) for the problems whose task is one of ``tasks``; ``kind`` names the
    sweep in its files; ``point_fields`` refers to the extra columns of its ``summary.csv``.
    Problems of other tasks are solved cold at every point.

    What the sweep's folder shows: ``figures`` refers to ``(plan, rows, trajectories,
    formats=) -> [Path]`` drawing the chain's own figures first (``trajectories``: key →
    the point's trajectory file); ``quantities`` the ``(summary column, file stem, axis
    label)`` drawn against the varied fields (None: distance and flight time, ``()``: none);
    ``readme_table`` refers to ``(rows) -> [lines]``, the README's table of the points (None:
    distance, flight time, iterations); ``studies`` run after the points are solved."""

    kind: str
    tasks: tuple[str, ...]
    cls: str
    options: tuple[str, ...] = ()
    point_fields: str | None = None
    figures: str | None = None
    quantities: tuple[tuple[str, str, str], ...] | None = None
    readme_table: str | None = None
    studies: tuple[SweepStudy, ...] = ()

    def fields(self) -> tuple[str, ...]:
        """The extra ``summary.csv`` columns of this chain's points."""
        return tuple(resolve(self.point_fields)) if self.point_fields else ()

    def build(self, **options):
        """A chain object, given the sweep's options (those in ``options`` are passed on)."""
        return resolve(self.cls)(**{k: v for k, v in options.items() if k in self.options})


class Sport(NamedTuple):
    """One sport's registration.

    Attributes
    ----------
    model : str
        The problem files' ``model:``.
    schema : str
        The problem class: a pydantic model (``problems.schema_common._Strict``) whose
        ``model`` field is the literal ``model`` and whose ``task`` field lists ``tasks``;
        its module imports only pydantic and ``ski_ocp.problems.schema_common``.
    tasks : mapping
        ``task:`` → ``"module:function"``, a function ``(problem, progress) -> RunResult``.
    check_inputs : str
        ``(problem) -> None``: what validation of the file alone cannot check (data files,
        completed geometry); raises :class:`ski_ocp.InputError`.
    figures : str
        ``(summary, trajectory, tables) -> [(file name, draw), ...]``: the figures of a result
        of this sport, drawn from its numbers, trajectory columns and tables (file name →
        columns) — a result in memory or a folder read back (``app/figures.py``); ``draw()``
        returns a matplotlib figure, or None where the result has nothing to draw.
    task_figures : mapping
        ``task:`` → further figure functions (same signature) for results of that task.
    animation : Animation, optional
        The animation of a result folder (``ski-ocp animate``).
    resolved : str, optional
        ``(problem, data) -> data``: what ``ski-ocp show`` writes out besides the defaults.
    chains : tuple of SweepChain
        The sweep chains of this sport's tasks.
    data_files : str, optional
        ``(problem) -> [(field path, file)]``: the data files a problem refers to, checked
        to exist when its file is loaded.
    report : str, optional
        The module of its part of ``ski-ocp report`` (``ski_ocp.app.report``): ``PROBLEMS``
        (the named problems it solves, in order), ``ANIMATED`` (those it animates),
        ``COMMANDS`` (``(order, command)``: the sweeps it reads, regenerated by hand),
        ``SECTIONS`` and ``DISCUSSION`` (``(order, function)`` with ``function(results_dir)
        -> [lines]``: its sections and the bullets of the discussion). Orders interleave the
        sports' parts and the app's (``ski_ocp.app.report.build.APP_ORDERS``).
    bench : str, optional
        The module of its benchmark cases (``ski_ocp.app.bench``): ``measure(problem, spec,
        out) -> bool`` (fills ``out`` with build, solve, iterations and a warm-started point
        for the problems it measures its own way; False: timed whole),
        ``forward_simulations(repeat) -> dict`` and ``simulations_markdown(sims) -> [table
        rows]``; optionally ``CONTINUATION_SWEEPS``, ``QUICK_CONTINUATION_SWEEPS``,
        ``SOLVER_PROBLEMS`` and ``solvers(names, overrides, repeat)`` for
        ``python -m ski_ocp.app.bench.continuation``.
    labels : str, optional
        A mapping field path → axis label of its sweep figures.
    simulations : tuple of str
        Its tasks that simulate (``ski-ocp simulate``; no solver iterations nor objective).
    summary_lines : str, optional
        ``(summary) -> [lines]``: what ``ski-ocp solve`` prints about a result besides the
        common numbers.
    studies : mapping of str to str
        ``ski-ocp study NAME SUBJECT``: study name → ``(subject) -> problem data`` (a sweep
        problem, with its ``sweep:`` block, made for a subject such as a hill file; its
        errors name the subject's file and field).
    """

    model: str
    tasks: Mapping[str, str]
    check_inputs: str
    figures: str
    schema: str = ""
    task_figures: Mapping[str, tuple[str, ...]] = {}   # never changed: a shared default is safe
    animation: Animation | None = None
    resolved: str | None = None
    chains: tuple[SweepChain, ...] = ()
    data_files: str | None = None
    report: str | None = None
    bench: str | None = None
    labels: str | None = None
    simulations: tuple[str, ...] = ()
    summary_lines: str | None = None
    studies: Mapping[str, str] = {}    # never changed: a shared default is safe

    def task(self, name: str):
        """The task function of ``task: name``."""
        return resolve(self.tasks[name])

    def figure_functions(self, task: str | None) -> list:
        """The figure functions of a result of ``task``."""
        return [resolve(self.figures)] + [resolve(r) for r in self.task_figures.get(task, ())]

    def chain_of(self, task: str | None) -> SweepChain | None:
        """The sweep chain of ``task`` (None: each point solved cold)."""
        return next((c for c in self.chains if task in c.tasks), None)


#: the certified hill's figure of a flight or whole jump on an ICR 2008 hill (none on others)
_HILL_FIGURES = "ski_ocp.jumper.hills:certified_hill_figures"

JUMPER = Sport(
    model="jumper",
    schema="ski_ocp.jumper.schema:JumperProblem",
    data_files="ski_ocp.jumper.data_files:data_files",
    tasks={"simulate": "ski_ocp.jumper.tasks:simulate",
           "optimal": "ski_ocp.jumper.tasks:optimise",
           "rigid-omega": "ski_ocp.jumper.tasks:optimise",
           "calibrate": "ski_ocp.jumper.tasks:optimise",
           "inverse-dynamics": "ski_ocp.jumper.measured.tasks:inverse_dynamics_task",
           "track": "ski_ocp.jumper.measured.tasks:track_task",
           "jump": "ski_ocp.jumper.jump:jump_task",
           "table": "ski_ocp.jumper.jump:table_task",
           "squat-jump": "ski_ocp.jumper.strength_tasks:squat_jump_task",
           "calibrate-strength": "ski_ocp.jumper.strength_tasks:calibrate_strength_task"},
    check_inputs="ski_ocp.jumper.build:check_inputs",
    figures="ski_ocp.jumper.plots:jumper_figures",
    task_figures={"inverse-dynamics": ("ski_ocp.jumper.measured.plots:measured_figures",),
                  "track": ("ski_ocp.jumper.measured.plots:measured_figures",),
                  "jump": ("ski_ocp.jumper.jump_plots:jump_figures",
                           "ski_ocp.jumper.strength_plots:jump_strength_figures", _HILL_FIGURES,
                           "ski_ocp.jumper.landing_plots:landing_figures"),
                  "table": ("ski_ocp.jumper.jump_plots:jump_figures",
                            "ski_ocp.jumper.strength_plots:jump_strength_figures"),
                  "squat-jump": ("ski_ocp.jumper.strength_plots:squat_figures",),
                  "calibrate-strength": ("ski_ocp.jumper.strength_plots:squat_figures",),
                  **{task: (_HILL_FIGURES,) for task in ("simulate", "optimal",
                                                         "rigid-omega", "calibrate")}},
    animation=Animation("ski_ocp.jumper.animation:animate_flight", "flight.gif",
                        ("t", "x_cm", "x_ankle"), "hill.csv", ("x", "y"),
                        "the jumper's stick figure flying over the hill at true scale, with a "
                        "time readout"),
    resolved="ski_ocp.jumper.show:resolved",
    labels="ski_ocp.jumper.sweep_outputs:LABELS",
    simulations=("simulate",),
    summary_lines="ski_ocp.jumper.summary_lines:result_lines",
    studies={"hill-safety": "ski_ocp.jumper.hill_safety:hill_safety_problem"},
    report="ski_ocp.jumper.report",
    bench="ski_ocp.jumper.bench",
    chains=(SweepChain("jumper-optimal", ("optimal",), "ski_ocp.jumper.sweep:JumperChain",
                       options=("predictor", "corrector"),
                       point_fields="ski_ocp.jumper.sweep:POINT_FIELDS",
                       studies=(SweepStudy("wind_study", "ski_ocp.jumper.sweep_outputs:wind",
                                           readme="ski_ocp.jumper.sweep_outputs:wind_readme"),
                                SweepStudy("sensitivity",
                                           "ski_ocp.jumper.sweep_outputs:sensitivity",
                                           readme="ski_ocp.jumper.sweep_outputs:"
                                                  "sensitivity_readme",
                                           lines="ski_ocp.jumper.sweep_outputs:"
                                                 "sensitivity_lines",
                                           files="`sensitivity.json`", before_figures=True,
                                           optional=True))),
            SweepChain("jumper-jump", ("jump",), "ski_ocp.jumper.jump:JumpChain",
                       options=("predictor", "corrector"),
                       point_fields="ski_ocp.jumper.sweep:POINT_FIELDS",
                       studies=(SweepStudy("hill_safety", "ski_ocp.jumper.hill_safety:study",
                                           readme="ski_ocp.jumper.hill_safety:readme_lines",
                                           lines="ski_ocp.jumper.hill_safety:summary_lines",
                                           files="`hill_safety.csv`, `hill_safety.json`, "
                                                 "`hill_safety.png`"),))),
)

SKIER = Sport(
    model="skier",
    schema="ski_ocp.skier.schema:SkierProblem",
    data_files="ski_ocp.skier.data_files:data_files",
    tasks={"replay": "ski_ocp.skier.tasks:replay",
           "max-distance": "ski_ocp.skier.tasks:optimise",
           "min-effort": "ski_ocp.skier.tasks:optimise",
           "cycle-max-speed": "ski_ocp.skier.tasks:cycle"},
    check_inputs="ski_ocp.skier.build:check_inputs",
    figures="ski_ocp.skier.plots:skier_figures",
    animation=Animation("ski_ocp.skier.animation:animate_stroke", "stroke.gif",
                        ("t", "Rx1", "Rx3"), "reference_no_push.csv",
                        ("t", "Rx1", "Rx3"), "the skier's stroke in top and side view"),
    labels="ski_ocp.skier.sweep_outputs:LABELS",
    simulations=("replay",),
    report="ski_ocp.skier.report",
    bench="ski_ocp.skier.bench",
    chains=(SweepChain("skier-push", ("max-distance", "min-effort"),
                       "ski_ocp.skier.sweep:SkierChain",
                       point_fields="ski_ocp.skier.sweep:SKIER_POINT_FIELDS",
                       figures="ski_ocp.skier.sweep_outputs:plot_push_sweep",
                       quantities=(("distance_m", "distance",
                                    "CoM X distance over the stroke [m]"),),
                       readme_table="ski_ocp.skier.sweep_outputs:push_readme_table"),
            SweepChain("skier-cycle", ("cycle-max-speed",), "ski_ocp.skier.sweep:CycleChain",
                       point_fields="ski_ocp.skier.sweep:CYCLE_POINT_FIELDS",
                       figures="ski_ocp.skier.sweep_outputs:plot_cycle_sweep", quantities=(),
                       readme_table="ski_ocp.skier.sweep_outputs:cycle_readme_table")),
)

SPORTS: dict[str, Sport] = {}


def register(entry: Sport) -> Sport:
    """Register a sport (replacing one of the same ``model``) and give its problem class to
    the problem-file layer; returns the entry."""
    if not entry.schema:
        raise TypeError(f"sport {entry.model!r} names no problem class (schema=)")
    SPORTS[entry.model] = entry
    problem_schemas.register_schema(entry.model, problem_schemas.SportSchema(
        entry.schema, entry.data_files))
    return entry


def unregister(model: str) -> None:
    """Forget a registered sport (for tests registering one of their own)."""
    SPORTS.pop(model, None)
    problem_schemas.SCHEMAS.pop(model, None)


for _entry in (JUMPER, SKIER):
    register(_entry)


def sport(model: str | None) -> Sport:
    """The registration of ``model:``."""
    try:
        return SPORTS[model]
    except KeyError:
        raise TypeError(f"no sport is registered for model {model!r} (known: "
                        f"{', '.join(SPORTS)})") from None


def sport_of(problem) -> Sport:
    """The registration of a validated problem's sport (by its ``model``)."""
    return sport(getattr(problem, "model", None))


def kind_of(summary: dict) -> str:
    """The sport of a saved result (its ``kind``; a folder written before results named
    their sport: the first registered)."""
    return summary.get("kind") or next(iter(SPORTS))


def is_problem(value) -> bool:
    """Is ``value`` a validated problem of a registered sport?"""
    model = getattr(value, "model", None)
    cls = problem_schemas.problem_class(model) if model in SPORTS else None
    return cls is not None and isinstance(value, cls)


def problem_classes() -> list:
    """The registered sports' problem classes (imported now), in registration order."""
    return [resolve(s.schema) for s in SPORTS.values()]


def study_of(name: str):
    """The function ``(subject) -> problem data`` of ``ski-ocp study NAME`` (whichever sport
    registers it)."""
    for entry in SPORTS.values():
        if name in entry.studies:
            return resolve(entry.studies[name])
    known = sorted(n for e in SPORTS.values() for n in e.studies)
    raise InputError(f"unknown study {name!r}; studies: {', '.join(known) or '(none)'}",
                     field="study")


def study_names() -> list[str]:
    """Every registered study's name."""
    return sorted(n for e in SPORTS.values() for n in e.studies)


def animations_text() -> str:
    """What ``ski-ocp animate`` draws, sport by sport (for its help)."""
    return ", or ".join(f"{s.animation.description} ({s.animation.file})"
                        for s in SPORTS.values() if s.animation is not None)


def chain_named(kind: str | None) -> SweepChain | None:
    """The sweep chain of this ``kind`` (None: ``generic``, each point solved cold)."""
    return next((c for s in SPORTS.values() for c in s.chains if c.kind == kind), None)


def axis_labels() -> dict[str, str]:
    """Field path → axis label of the sweep figures, from every registered sport."""
    out: dict[str, str] = {}
    for s in SPORTS.values():
        if s.labels:
            out.update(resolve(s.labels))
    return out
