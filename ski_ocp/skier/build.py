"""Validated skier problem → the setup its task uses (model parameters, force data, the
settings validation of the file alone cannot check)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.ocp.collocation import Transcription
from ski_ocp.ocp.dae import check_transcription
from ski_ocp.ocp.options import transcription_of
from ski_ocp.skier import forcedata
from ski_ocp.skier.forcedata import ForceBindingData, ForceStrokes
from ski_ocp.skier.schema import SkierProblem

# the tasks solved by the push-profile OCP (``skier/push.py``)
PUSH_TASKS = ("max-distance", "min-effort")
#: the task of the steady skating cycle (``skier/cycle.py``)
CYCLE_TASK = "cycle-max-speed"
#: with poles, the leg phase lasts at least this share of the stroke (``skier/v2.py``: an
#: engine phase needs a positive duration)
LEG_MIN_SHARE = 0.01


@dataclass(frozen=True, eq=False)
class SkierSetup:
    """A skier problem's inputs, read and checked once (:func:`build_setup`) at the task's
    start and passed down to the replay, the push or the cycle.

    Attributes
    ----------
    problem : SkierProblem
        The validated problem (its settings: bounds, mesh, solver).
    parameters : dict
        ``SkaterParameters`` fields from the file (:func:`skier_options`; the stroke's
        duration and the friction coefficient are the task's).
    force_strokes : ForceStrokes or None
        ``task: replay``: the force-binding file's path, data and segmented strokes.
    force_data : ForceBindingData or None
        The optimisations: the force-binding file ``push.data`` names, read (None if none).
    extension0 : float or None
        The push and the cycle: the start extension l(0) [m], inside ``extension_bounds``.
    extension_bounds : tuple or None
        The push and the cycle: ``control.extension`` (lower, upper) [m].
    transcription : Transcription or None
        The push and the cycle: the collocation of ``transcription:``, checked against
        ``control.dae``.
    """
    problem: SkierProblem
    parameters: dict
    force_strokes: ForceStrokes | None = None
    force_data: ForceBindingData | None = None
    extension0: float | None = None
    extension_bounds: tuple | None = None
    transcription: Transcription | None = None


def skier_options(problem: SkierProblem) -> dict:
    """SkaterParameters fields from the problem file."""
    b, st, sn, air = problem.skier, problem.stroke, problem.snow, problem.air
    return dict(ski_mass=b.ski_mass, ski_length=b.ski_length, leg_mass=b.leg_mass,
                leg_length=b.leg_length, body_mass=b.body_mass,
                body_inertia=tuple(b.body_inertia), g=b.g, edge_angle_deg=st.edge_deg,
                ski_yaw_deg=st.ski_yaw_deg, track=st.track, track_height=(0.0, st.track_rise),
                track_slope_deg=st.track_slope_deg, leg_roll_deg=tuple(st.leg_roll_deg),
                leg_pitch_deg=tuple(st.leg_pitch_deg), leg_extension=tuple(st.extension),
                law=st.laws, normal_force=sn.normal_force.replace("-", "_"),
                friction_eps=sn.epsilon, rho=air.rho, CdA=air.cda)


def build_setup(problem: SkierProblem) -> SkierSetup:
    """The problem's :class:`SkierSetup`: a broken force-binding file, a replayed stroke the
    file does not have, a missing friction coefficient, a start extension outside its bounds,
    a transcription the DAE form cannot use or a cycle on the time-law track is an
    :class:`InputError` here, before anything is solved; what is checked is what is used."""
    task = problem.task
    if task == "replay":
        strokes = forcedata.force_strokes(problem.push.data)
        forcedata.check_stroke(strokes.strokes, problem.push.stroke, strokes.path)
        return SkierSetup(problem, skier_options(problem), force_strokes=strokes)
    data = forcedata.read_force_binding(problem.push.data) if problem.push.data else None
    if task not in PUSH_TASKS + (CYCLE_TASK,):
        return SkierSetup(problem, skier_options(problem), force_data=data)
    if task == CYCLE_TASK:
        _check_cycle(problem)
    l0, bounds = push_extension(problem)
    if task == CYCLE_TASK:
        _check_cycle_yaw(problem)
    tr = transcription_of(problem.transcription)
    check_transcription(problem.control.dae, tr)
    return SkierSetup(problem, skier_options(problem), force_data=data, extension0=l0,
                      extension_bounds=bounds, transcription=tr)


def check_inputs(problem: SkierProblem) -> SkierSetup:
    """Build the problem's setup as its task does (:func:`build_setup`), so that bad data is
    an :class:`InputError` without a replay or a solve (``ski-ocp validate``); returns the
    setup."""
    return build_setup(problem)


def _check_cycle(problem: SkierProblem) -> None:
    """The cycle glides on the inclined track and needs a friction coefficient; with poles
    the poling phase leaves the leg phase its share of the stroke."""
    if problem.stroke.track != "incline":
        raise InputError("the cycle glides on the inclined track (track: incline); the time "
                         "law of the dissertation's replay has no steady state",
                         field="stroke.track")
    if problem.snow.mu is None:
        raise InputError("the cycle needs a friction coefficient (mu: null reads it from force "
                         "data, which only the replay does)", field="snow.mu")
    poles, T = problem.poles, problem.stroke.duration
    if poles is not None and poles.min_duration > (1.0 - LEG_MIN_SHARE) * T:
        raise InputError(f"the poling phase needs at least {poles.min_duration} s, the stroke "
                         f"lasts {T} s (the leg phase at least {LEG_MIN_SHARE:.0%} of it)",
                         field="poles.min_duration")


def _check_cycle_yaw(problem: SkierProblem) -> None:
    """A fixed yaw of ski A must be positive: ski B is its mirror image."""
    if not problem.cycle.free_yaw and np.radians(problem.stroke.ski_yaw_deg) <= 0:
        raise InputError("ski A's yaw must be positive (ski B is its mirror image)",
                         field="stroke.ski_yaw_deg")


def push_extension(problem: SkierProblem) -> tuple[float, tuple[float, float]]:
    """The push problems' settings that validation of the file alone cannot check: a friction
    coefficient (``snow.mu: null`` reads it from force data, which only the replay does) and
    the start extension inside the control bounds. Returns (l(0), (lower, upper)) [m]."""
    if problem.snow.mu is None:
        raise InputError("the push problems need a friction coefficient (mu: null reads it from "
                         "force data, which only the replay does)", field="snow.mu")
    l0 = float(problem.stroke.extension[0])
    lo, hi = (float(x) for x in problem.control.extension)
    if not lo - 1e-12 <= l0 <= hi + 1e-12:
        raise InputError(f"l(0) = {l0} (stroke.extension[0]) is outside control.extension "
                         f"[{lo}, {hi}]", field="stroke.extension")
    return l0, (lo, hi)
