"""Skating with poles (docs/MODELLING.md, "Poles"): the pole force on the three-body skier.

Both poles together push with one force ``F_p >= 0`` along the line from the pole tips to the
shoulders, on body 3 (the upper body) at the shoulder point ``r_S = (0.15, 0, 0.45)`` m in
body 3's frame. The arms are not modelled: the shoulder-to-tip distance
``l = |R_S - P_tip|`` is pole plus arm.

- **Track plane**: the plane that holds both ski lines, ski A's (yaw +psi) through the ski's
  origin and ski B's (yaw -psi, ``skier/transfer.py``): upward unit normal
  ``n = (-sin a, 0, cos a cos psi) / sqrt(sin^2 a + cos^2 a cos^2 psi)`` (``n`` is along
  ``e_B x e_A``), so that on a slope ``a`` (uphill along each ski line) the plane rises along
  X, at ``atan(tan a / cos psi)``; on the flat it is the horizontal plane of the ski.
- **Plant**: the tips stand on the track plane in the vertical plane of X through the shoulder
  point, behind it, where the line tip -> shoulder makes the plant angle ``beta`` with the
  track plane: ``u = cos(beta) t_X + sin(beta) n`` (``t_X`` the track plane's forward
  direction in that vertical plane), ``l(0) = h_S / sin(beta)`` with ``h_S`` the shoulder's
  height above the track plane, ``P_tip = R_S(0) - l(0) u``. The tips stay fixed while the
  poles push; a force along ``u`` drives the body forward and up.
- **Force**: ``F_p (R_S - P_tip) / l`` at the shoulder point, as generalised forces through
  the point's Jacobian (``System.point_force``, as the model applies drag and the push); its
  power on the skier is ``F_p l'``.
- **Pole share** of propulsion: the forward impulse of the pole force over that plus the leg's
  propulsive impulse (the forward component of the snow's reaction across the ski, its
  positive part), from sampled trajectories (:func:`pole_share`).

Everything symbolic is a casadi expression of the skier's coordinates ``q`` (and rates ``qd``),
the pole force ``F_p`` and the tip position, the symbols of :class:`Poles`; a phase of the OCP
engine maps them to its control and parameters: :func:`declare_poling` (before the phase's
dynamics) and :func:`constrain_poling` (after them) add the poling phase to a statement, and
:class:`PoleForces` puts both into a push or cycle statement as its further forces:
:func:`poled_push_ocp` is the push stroke of ``skier/push.py`` with the poles pushing through
the whole stroke, ``skier/v2.py`` the steady cycle whose stroke is a poling phase and a
leg-only phase.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.ocp import OCP
from ski_ocp.skier.model import Skier
from ski_ocp.skier.push import (
    ExtraForces,
    PushOCP,
    PushSettings,
    build_push_ocp,
    guess_from_reference,
)

SHOULDER = (0.15, 0.0, 0.45)       # the point between the shoulders in body 3's frame [m]
NO_LATERAL_SLIP = "ski_snow.no_lateral_slip"   # the ski's constraint across its line


@dataclass(frozen=True)
class PoleSettings:
    """The poles of a V2 (G3) stroke: both poles pushing together (docs/MODELLING.md, "Poles").

    Attributes
    ----------
    length : float
        The pole's length [m] (1.55 m, about 0.88 of a 1.77 m skier's height). The force's
        line does not depend on it: the plant angle fixes the tip and ``l(0)``, the reach
        bounds ``l`` (with the crouched skier's shoulders about 0.94 m above the track,
        ``l(0)`` is shorter than the pole, the hands above the shoulders at the plant).
    reach : float
        How far the arms extend the shoulder-to-tip distance beyond the plant:
        ``l(0) <= l <= l(0) + reach`` [m].
    plant_angle_deg : float
        Angle of the line tip -> shoulder with the track plane at the plant, in (0, 90) [deg].
    max_force_body_weights : float
        Upper bound of ``F_p`` (both poles) in body weights ``m g`` (ski_ocp's default 0.6:
        measured peak pole forces in V2 were not found in public data).
    max_work_share : float
        The poles' work at most this share of the stroke's work budget (ski_ocp's default 0.5:
        the arms deliver at most half of the skier's sustainable power).
    min_duration, max_duration : float, float or None
        Bounds of the poling phase's duration [s]; ``max_duration`` None is the stroke time.
    """
    length: float = 1.55
    reach: float = 0.65
    plant_angle_deg: float = 75.0
    max_force_body_weights: float = 0.6
    max_work_share: float = 0.5
    min_duration: float = 0.1
    max_duration: float | None = None

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None and f.name == "max_duration":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(f"must be a number, got {value!r}", field=f"poles.{f.name}")
            if not math.isfinite(value):
                raise InputError(f"must be finite, got {value!r}", field=f"poles.{f.name}")
        if self.length <= 0:
            raise InputError(f"must be positive, got {self.length}", field="poles.length")
        if self.reach < 0:
            raise InputError(f"must not be negative, got {self.reach}", field="poles.reach")
        if not 0 < self.plant_angle_deg < 90:
            raise InputError(f"must lie in (0, 90) degrees, got {self.plant_angle_deg}",
                             field="poles.plant_angle_deg")
        if self.max_force_body_weights < 0:
            raise InputError(f"must not be negative, got {self.max_force_body_weights}",
                             field="poles.max_force_body_weights")
        if not 0 <= self.max_work_share <= 1:
            raise InputError(f"must lie in [0, 1], got {self.max_work_share}",
                             field="poles.max_work_share")
        if self.min_duration <= 0:
            raise InputError(f"must be positive, got {self.min_duration}",
                             field="poles.min_duration")
        if self.max_duration is not None and self.max_duration < self.min_duration:
            raise InputError(f"must not be below poles.min_duration ({self.min_duration}), got "
                             f"{self.max_duration}", field="poles.max_duration")

    @property
    def plant_angle(self) -> float:
        """The plant angle [rad]."""
        return math.radians(self.plant_angle_deg)

    def max_force(self, body_weight: float) -> float:
        """The bound of ``F_p`` [N] for a skier of ``body_weight`` [N]."""
        return self.max_force_body_weights * body_weight

    def max_work(self, budget: float) -> float:
        """The bound of the poles' work [J] in a stroke whose work budget is ``budget`` [J]."""
        return self.max_work_share * budget

    def duration_bounds(self, stroke_time: float) -> tuple[float, float]:
        """``(min, max)`` of the poling phase's duration [s] in a stroke of ``stroke_time``."""
        hi = stroke_time if self.max_duration is None else min(self.max_duration, stroke_time)
        if self.min_duration > hi:
            raise InputError(f"the poling phase needs at least {self.min_duration} s, the "
                             f"stroke lasts {stroke_time} s", field="poles.min_duration")
        return self.min_duration, hi


# --------------------------------------------------------------------------------------------
# geometry

def track_normal(psi, slope):
    """Upward unit normal of the track plane, the plane that holds both ski lines.

    Parameters
    ----------
    psi : float or casadi.SX
        Ski yaw magnitude [rad] (ski A +psi, ski B -psi).
    slope : float or casadi.SX
        Track slope uphill along each ski line [rad].

    Returns
    -------
    casadi.DM or casadi.SX
        ``(-sin a, 0, cos a cos psi) / sqrt(sin^2 a + cos^2 a cos^2 psi)``: no Y component, so
        the plane rises along X (at ``atan(tan a / cos psi)``).
    """
    nx, nz = -ca.sin(slope), ca.cos(slope) * ca.cos(psi)
    norm = ca.sqrt(nx ** 2 + nz ** 2)
    return ca.vertcat(nx / norm, 0, nz / norm)


def track_forward(psi, slope):
    """Unit vector along the track plane in the vertical plane of X, pointing forward
    (``t_X = (n_z, 0, -n_x)`` for the normal ``n`` of :func:`track_normal`)."""
    n = track_normal(psi, slope)
    return ca.vertcat(n[2], 0, -n[0])


class Poles:
    """The pole force on a :class:`~ski_ocp.skier.model.Skier` as casadi expressions.

    Symbols: ``F`` (the pole force magnitude ``F_p`` [N]) and ``tip`` (3, the fixed tip
    position [m], world frame) besides the skier's ``system.q, system.qd``. Expressions:
    ``shoulder`` (``R_S``), ``height`` (``h_S`` above the track plane), ``plant_length``
    (``l(0) = h_S / sin beta``) and ``plant_tip`` (the tip planted from the current state),
    ``length`` (``l = |R_S - tip|``), ``rate`` (``l'``), ``direction`` (tip -> shoulder),
    ``force`` (world force on body 3), ``generalised_force`` (18), ``power`` (``F_p l'``).

    Parameters
    ----------
    skier : Skier
        The skier model (its ``ski_yaw`` and ``track_slope`` may be casadi symbols).
    settings : PoleSettings, optional
        The poles (defaults of docs/MODELLING.md).
    psi, slope : float or casadi.SX, optional
        Ski yaw and track slope of the track plane [rad]; default the skier's (slope 0 on the
        dissertation's time-law track, which is not a plane).
    shoulder : tuple
        The shoulder point in body 3's frame [m].
    """

    def __init__(self, skier: Skier, settings: PoleSettings | None = None, psi=None, slope=None,
                 shoulder=SHOULDER):
        self.skier = skier
        self.settings = st = settings or PoleSettings()
        s = skier.system
        self.psi = skier.ski_yaw if psi is None else psi
        if slope is None:
            slope = skier.track_slope if skier.params.track == "incline" else 0.0
        self.slope = slope
        self.F = ca.SX.sym("F_pole")
        self.tip = ca.SX.sym("pole_tip", 3)
        self.shoulder_local = tuple(float(x) for x in shoulder)
        self.shoulder = s.point_position(skier.upper, self.shoulder_local)
        self.normal = track_normal(self.psi, self.slope)
        self.forward = track_forward(self.psi, self.slope)
        ski_origin = s.body(skier.ski).R          # on ski A's line, hence on the track plane
        self.height = ca.dot(self.normal, self.shoulder - ski_origin)
        beta = st.plant_angle
        self.plant_length = self.height / np.sin(beta)
        plant_direction = np.cos(beta) * self.forward + np.sin(beta) * self.normal
        self.plant_tip = self.shoulder - self.plant_length * plant_direction
        d = self.shoulder - self.tip
        self.length = ca.sqrt(ca.dot(d, d))
        self.direction = d / self.length
        self.rate = ca.mtimes(ca.jacobian(self.length, s.q), s.qd)
        self.force = self.F * self.direction
        self.generalised_force = s.point_force(skier.upper, self.force, self.shoulder_local)
        self.power = self.F * self.rate

    def function(self, name: str = "poles") -> ca.Function:
        """casadi Function ``(q, qd, F, tip) -> (shoulder, length, rate, direction, force,
        generalised_force, power)`` of the current tip; the plant from ``q`` alone:
        :meth:`plant_function`."""
        s = self.skier.system
        names = ["shoulder", "length", "rate", "direction", "force", "generalised_force",
                 "power"]
        return ca.Function(name, [s.q, s.qd, self.F, self.tip],
                           [getattr(self, n) for n in names], ["q", "qd", "F", "tip"], names)

    def plant_function(self, name: str = "pole_plant") -> ca.Function:
        """casadi Function ``q -> (tip, length, height)``: the tip planted from the posture
        ``q``, ``l(0)`` and ``h_S`` [m] (with the symbols of a symbolic yaw or slope among
        its inputs after ``q`` if the skier has them, in the order psi, slope)."""
        s = self.skier.system
        extra = [x for x in (self.psi, self.slope) if isinstance(x, ca.SX) and x.is_symbolic()]
        return ca.Function(name, [s.q] + extra,
                           [self.plant_tip, self.plant_length, self.height],
                           ["q"] + [str(x) for x in extra], ["tip", "length", "height"])


def snow_reaction_across(skier: Skier, lam):
    """World-frame force of the snow across the ski on the ski [N]: the reaction of the
    no-lateral-slip constraint, ``-lam_k dC_k/dR1`` (the model's ``M q'' + Cq^T lam = Q``
    puts the constraint forces at ``-Cq^T lam``). Horizontal and perpendicular to the ski's
    heading; the normal force (the track height) is not part of it."""
    s = skier.system
    k = s.constraint_names.index(NO_LATERAL_SLIP)
    return -lam[k] * ca.jacobian(s.constraints[k].expr, s.body(skier.ski).R).T


# --------------------------------------------------------------------------------------------
# the pole share of propulsion (sampled trajectories)

@dataclass(frozen=True)
class PoleShare:
    """Forward impulses of one stroke [N s] and the poles' share of their sum."""
    pole_impulse: float        # int F_p e_X . (R_S - P_tip) / l dt
    leg_impulse: float         # int max(0, e_X . snow reaction across the ski) dt
    share: float               # pole / (pole + leg); nan when both are zero


def _integral(t, values, weights):
    if weights is not None:
        w = np.asarray(weights, dtype=float)
        if w.shape != values.shape:
            raise ValueError(f"{w.size} quadrature weights for {values.size} samples")
        return float(np.dot(w, values))
    return float(np.trapezoid(values, t))


def pole_share(t, pole_force, snow_reaction, weights=None) -> PoleShare:
    """The pole share of propulsion from sampled trajectories.

    Parameters
    ----------
    t : array (nt,)
        Sample times [s] (increasing).
    pole_force : array (nt, 3) or (3, nt)
        World-frame pole force on body 3, ``F_p (R_S - P_tip) / l`` [N] (zero after release).
    snow_reaction : array (nt, 3) or (3, nt)
        World-frame force of the snow across the ski on the ski [N]
        (:func:`snow_reaction_across`), the leg's propulsion: only its forward (X) component's
        positive part counts (the normal force's backward component on a slope is gravity's,
        not the leg's).
    weights : array (nt,), optional
        Quadrature weights of the samples (e.g. a collocation rule's); default the trapezoidal
        rule on ``t``.

    Returns
    -------
    PoleShare
    """
    t = np.asarray(t, dtype=float).ravel()
    fx = _forward(pole_force, t.size, "pole_force")
    rx = _forward(snow_reaction, t.size, "snow_reaction")
    pole = _integral(t, fx, weights)
    leg = _integral(t, np.maximum(rx, 0.0), weights)
    total = pole + leg
    return PoleShare(pole, leg, pole / total if total != 0 else float("nan"))


def _forward(force, nt: int, what: str) -> np.ndarray:
    f = np.asarray(force, dtype=float)
    if f.shape == (nt, 3):
        return f[:, 0]
    if f.shape == (3, nt):
        return f[0]
    raise ValueError(f"{what} must be ({nt}, 3) or (3, {nt}), got {f.shape}")


# --------------------------------------------------------------------------------------------
# the poling phase in an OCP statement

@dataclass
class PolingVariables:
    """The poling phase's OCP symbols: the control ``F_pole`` [N], the parameters
    ``pole_tip`` (3) [m] and ``pole_plant_length`` ``l(0)`` [m], and (after
    :func:`constrain_poling`) the state ``W_pole``, the poles' work ``int F_p l' dt`` [J]."""
    poles: Poles
    F: ca.SX
    tip: ca.SX
    plant_length: ca.SX
    W: ca.SX | None = None

    @property
    def extra(self) -> dict:
        """Model symbols -> OCP symbols, for ``add_multibody_dynamics(..., extra=...)``."""
        out = {self.poles.F: self.F}
        out.update({self.poles.tip[i]: self.tip[i] for i in range(3)})   # keys are scalars
        return out

    def expr(self, mv, e):
        """A model expression of the skier and the poles in the phase's OCP symbols."""
        e = mv.expr(e)
        return ca.substitute([e], [ca.vertcat(self.poles.F, self.poles.tip)],
                             [ca.vertcat(self.F, self.tip)])[0]


def declare_poling(ocp: OCP, poles: Poles, max_force: float | None = None,
                   force_scale: float | None = None, tip_init=None,
                   plant_length_init: float = 1.0) -> PolingVariables:
    """Declare the poling phase's control and parameters in ``ocp``, before its dynamics.

    Parameters
    ----------
    ocp : OCP
        The phase's statement.
    poles : Poles
        The pole model on the phase's skier.
    max_force : float, optional
        Upper bound of ``F_p`` [N]; default the settings' bound for the skier's body weight.
    force_scale : float, optional
        Scale of ``F_p`` in the NLP [N]; default the body weight.
    tip_init, plant_length_init : optional
        Initial guesses of the tip position [m] (3) and of ``l(0)`` [m].

    Returns
    -------
    PolingVariables
        Its ``extra`` goes into the dynamics (with ``poles.generalised_force`` added to the
        model's forces); then :func:`constrain_poling`.
    """
    bw = poles.skier.params.body_weight
    ub = poles.settings.max_force(bw) if max_force is None else float(max_force)
    F = ocp.control("F_pole", lb=0.0, ub=ub, scale=force_scale or bw, init=0.0)
    tip = ocp.parameter("pole_tip", 3, init=np.zeros(3) if tip_init is None else tip_init)
    l0 = ocp.parameter("pole_plant_length", lb=0.0, init=plant_length_init)
    return PolingVariables(poles, F, tip, l0)


def constrain_poling(ocp: OCP, mv, pv: PolingVariables, work_scale: float = 100.0) -> ca.SX:
    """The poling phase's constraints and work, after its dynamics (``mv`` the phase's
    multibody variables, built with ``pv.extra``).

    - the tips planted from the phase's initial posture: ``pole_tip = P_tip(q(t0))`` and
      ``pole_plant_length = h_S(q(t0)) / sin(beta)``, fixed through the phase;
    - the arms' reach, ``l(0) <= l <= l(0) + reach`` at every collocation point;
    - the state ``W_pole``, ``W_pole' = F_p l'`` from 0.

    Returns the state ``W_pole`` (the caller puts it into its work budget and bounds it by the
    settings' ``max_work`` of the budget).
    """
    poles = pv.poles
    ocp.subject_to_initial(pv.tip - pv.expr(mv, poles.plant_tip), 0.0, 0.0, name="pole plant")
    ocp.subject_to_initial(pv.plant_length - pv.expr(mv, poles.plant_length), 0.0, 0.0,
                           name="pole plant length")
    ocp.subject_to_path(pv.expr(mv, poles.length) - pv.plant_length, 0.0,
                        poles.settings.reach, name="pole reach")
    W = ocp.state("W_pole", scale=work_scale, kind="energy")
    ocp.set_der(W, pv.F * pv.expr(mv, poles.rate))
    ocp.initial_state(W, 0.0)
    pv.W = W
    return W


class PoleForces(ExtraForces):
    """The poles as further forces of a push or cycle statement (``push.ExtraForces``): the
    poling phase's control and parameters (:func:`declare_poling`), the pole force's
    generalised force in the dynamics, then the plant, the reach and the poles' work
    (:func:`constrain_poling`) with the arms' share of the budget,
    ``W_pole <= max_work_share work_bound``.

    Parameters
    ----------
    settings : PoleSettings, optional
    psi, slope : optional
        The track plane's yaw and slope as model symbols of the statement's skier (the cycle's
        symbolic yaw and slope); default the skier's own.
    """

    def __init__(self, settings: PoleSettings | None = None, psi=None, slope=None):
        self.settings = settings or PoleSettings()
        self.psi, self.slope = psi, slope
        self.poles: Poles | None = None
        self.poling: PolingVariables | None = None

    def declare(self, ocp: OCP, skier: Skier, q0) -> tuple:
        self.poles = pm = Poles(skier, self.settings, psi=self.psi, slope=self.slope)
        tip0, l0 = None, 1.0
        if q0 is not None and not _symbolic_plant(pm):
            tip0, l0, _ = (np.array(x).ravel() for x in pm.plant_function()(q0))
            l0 = float(l0[0])
        self.poling = declare_poling(ocp, pm, tip_init=tip0, plant_length_init=l0)
        return pm.generalised_force, self.poling.extra

    def constrain(self, ocp: OCP, mv, work_bound) -> ca.SX:
        W_pole = constrain_poling(ocp, mv, self.poling)
        ocp.subject_to_final(W_pole - self.settings.max_work_share * work_bound, -np.inf, 0.0,
                             scale=100.0, name="pole work share")
        return W_pole

    def power(self, mv) -> ca.SX:
        return self.poling.F * self.poling.expr(mv, self.poles.rate)


def _symbolic_plant(pm: Poles) -> bool:
    return any(isinstance(x, ca.SX) and not x.is_constant() for x in (pm.psi, pm.slope))


def poled_push_ocp(st: PushSettings, poles: PoleSettings | None = None) -> PushOCP:
    """The push problem of ``skier/push.py`` (task max-distance) with the poles pushing from
    its start: ``push.build_push_ocp`` with the pole force (:class:`PoleForces`), the budget
    ``W_push + W_pole <= max_work`` and ``W_pole <= max_work_share max_work``; with ``F_p``
    bounded to zero its optimum is the push's. The returned statement's ``forces`` holds the
    poles (``forces.poles``, ``forces.poling``)."""
    if st.task != "max-distance":
        raise InputError(f"the poled push solves max-distance, not {st.task!r}", field="task")
    forces = PoleForces(poles)
    po = build_push_ocp(st, forces=forces)
    po.forces = forces
    return po


def poled_push_guess(pp: PushOCP, reference) -> dict:
    """The push's guess from its no-push stroke (``push.guess_from_reference``), the poles
    idle and planted from the start posture."""
    g = guess_from_reference(pp, reference)
    tip, l0, _ = (np.array(x).ravel() for x in pp.forces.poles.plant_function()(g["q"][0]))
    g.update({"F_pole": np.zeros(reference.t.size), "W_pole": np.zeros(reference.t.size),
              "pole_tip": tip, "pole_plant_length": float(l0[0])})
    return g
