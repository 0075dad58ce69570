"""Forward simulation of one stroke of the skier DAE (the skate-skiing dissertation;
docs/MODELLING.md): the DAE of the 18 coordinates integrated (projected onto its 17 constraints),
with the constraint drift, multipliers, reactions, powers and energies; and the same stroke with
the glide as the only coordinate, which validates it."""

from __future__ import annotations

import time
from dataclasses import dataclass, fields, replace
from typing import Callable

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.mechanics.multibody3d import MinimalCoordinates
from ski_ocp.mechanics.multibody3d import simulate as simulate_dae
from ski_ocp.skier.model import SkaterParameters, Skier


@dataclass
class StrokeSimulation:
    """A simulated stroke. Arrays are (rows x len(t)); multipliers in constraint order."""
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    lam: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    glide: np.ndarray                 # s
    glide_speed: np.ndarray           # s'
    reactions: dict                   # group -> (3 bodies, 3, len(t)) net constraint force per body
    normal_force: np.ndarray          # snow normal reaction from lam[12]
    forces: dict                      # world-frame friction (ski), drag (body 3), push (body 3)
    power: dict                       # W: each driver, friction, drag, push
    energy: dict                      # J: kinetic, potential
    drift_position: np.ndarray        # C(q, t), per constraint
    drift_velocity: np.ndarray        # Cq q' + Ct
    max_drift: float
    max_velocity_drift: float
    max_projection_correction: float
    constraint_names: list
    coordinate_names: list
    params: SkaterParameters
    n_steps: int
    wall_time: float

    @property
    def final_speed(self) -> float:
        """Speed of the skier's CoM at the end of the stroke (3-D)."""
        return float(np.linalg.norm(self.com_velocity[:, -1]))

    @property
    def distance(self) -> float:
        """CoM travel in X over the stroke."""
        return float(self.com[0, -1] - self.com[0, 0])

    def work(self) -> dict:
        """Time integrals of ``power`` (trapezoidal on the output grid)."""
        return {k: float(np.trapezoid(v, self.t)) for k, v in self.power.items()}

    def summary(self) -> dict:
        return {"max_constraint_drift": self.max_drift,
                "max_velocity_drift": self.max_velocity_drift,
                "final_speed_mps": self.final_speed, "distance_m": self.distance,
                "final_glide_speed_mps": float(self.glide_speed[-1]),
                "duration_s": float(self.t[-1] - self.t[0])}


def _split_options(options: dict):
    names = {f.name for f in fields(SkaterParameters)}
    model = {k: v for k, v in options.items() if k in names}
    solver = {k: v for k, v in options.items() if k not in names}
    allowed = {"rtol", "atol", "projection", "baumgarte", "max_step", "params", "skier"}
    unknown = set(solver) - allowed
    if unknown:
        raise InputError(f"unknown option(s) {sorted(unknown)}", field="simulate")
    return model, solver


def _make_skier(duration, model_opts, solver_opts) -> Skier:
    if solver_opts.get("skier") is not None:
        return solver_opts["skier"]
    base = solver_opts.get("params") or SkaterParameters()
    return Skier(replace(base, duration=duration, **model_opts))


def simulate(v0: float, duration: float = 1.0, push: Callable | None = None, friction: bool = True,
             drag: bool = True, t_eval=None, **options) -> StrokeSimulation:
    """Forward simulation of one stroke of the skier DAE (the default skier).

    ``v0`` is the ski's initial glide speed ``s'(0)``; ``push(t) -> (Fx, Fy, Fz)`` in the ski
    frame on body 3, or None. ``options``: any :class:`SkaterParameters` field (``law``,
    ``track``, ``normal_force``, ``ski_yaw_deg``, ...), or integrator settings ``rtol``,
    ``atol``, ``projection`` (default True: project onto C = 0, C' = 0 after every step),
    ``baumgarte`` ((alpha, beta) or None), ``max_step``; ``params=SkaterParameters(...)``
    as a base, or ``skier=Skier(...)`` to reuse a built model.
    """
    t_start = time.perf_counter()
    model_opts, solver_opts = _split_options(options)
    skier = _make_skier(duration, model_opts, solver_opts)
    duration = skier.params.duration
    t_eval = np.linspace(0.0, duration, 201) if t_eval is None else np.asarray(t_eval, dtype=float)
    if t_eval[0] != 0.0 or np.any(np.diff(t_eval) <= 0) or t_eval[-1] > duration + 1e-12:
        raise InputError("must increase from 0 to at most the duration", field="t_eval")
    num = skier.numeric(friction, drag)
    q0, qd0 = skier.consistent_initial_state(v0)
    push_fun = ((lambda t: np.zeros(3)) if push is None
                else (lambda t: np.asarray(push(t), dtype=float)))
    traj = simulate_dae(num, q0, qd0, t_eval, push_fun, rtol=solver_opts.get("rtol", 1e-10),
                        atol=solver_opts.get("atol", 1e-11),
                        projection=solver_opts.get("projection", True),
                        baumgarte=solver_opts.get("baumgarte"),
                        max_step=solver_opts.get("max_step", np.inf))
    return _postprocess(skier, traj, push_fun, friction, drag, time.perf_counter() - t_start)


def _postprocess(skier: Skier, traj, push_fun, friction, drag, wall) -> StrokeSimulation:
    s, p = skier.system, skier.params
    lam_sym = ca.SX.sym("lam", s.m)
    Qc = -ca.mtimes(s.Cq().T, lam_sym)  # generalised constraint forces
    groups = s.groups()
    react_exprs = []
    for idx in groups.values():
        sel = ca.DM.zeros(s.m)
        sel[idx] = 1
        Qg = -ca.mtimes(s.Cq().T, lam_sym * sel)
        react_exprs.append(ca.vertcat(*[Qg[6 * i:6 * i + 3] for i in range(len(s.bodies))]))
    drivers = [k for k, c in enumerate(s.constraints) if c.rheonomic]
    Cq_qd = ca.mtimes(s.Cq(), s.qd)
    driver_power = [-lam_sym[k] * Cq_qd[k] for k in drivers]
    N_expr = skier.normal_force_from_multipliers(lam_sym)
    use_N = friction and p.normal_force == "constraint"
    f_fric = skier.friction_force(N_expr if use_N else None) if friction else ca.SX.zeros(3)
    f_drag = skier.drag_force() if drag else ca.SX.zeros(3)
    f_push = skier.push_force_world()
    v1, v3 = s.body(skier.ski).Rd, s.body(skier.upper).Rd
    outs = [s.centre_of_mass(), s.centre_of_mass_velocity(), skier.glide_coordinate,
            ca.mtimes(ca.jacobian(skier.glide_coordinate, s.q), s.qd), N_expr, f_fric, f_drag,
            f_push,
            ca.dot(f_fric, v1), ca.dot(f_drag, v3), ca.dot(f_push, v3),
            ca.vertcat(*driver_power) if driver_power else ca.SX.zeros(0),
            0.5 * ca.mtimes([s.qd.T, s.mass_matrix(), s.qd]), s.potential_energy(p.g),
            ca.vertcat(*react_exprs), Qc]
    f = ca.Function("post", [s.q, s.qd, s.t, lam_sym, skier.push], outs)
    nt = len(traj.t)
    # every sample in one call of the mapped function (the same operations per sample as
    # one call per sample, without a casadi call and conversions for each)
    pushes = np.column_stack([np.asarray(push_fun(tj), dtype=float).ravel() for tj in traj.t])
    cols = [np.asarray(c) for c in f.map(nt)(traj.q, traj.qd, np.asarray(traj.t)[None, :],
                                              traj.lam, pushes)]

    def stack(i):
        return cols[i]

    ng = len(groups)
    R = stack(14).reshape(ng, len(s.bodies), 3, nt)
    reactions = {g: R[k] for k, g in enumerate(groups)}
    power = {s.constraints[k].name: stack(11)[i] for i, k in enumerate(drivers)}
    power.update(friction=stack(8).ravel(), drag=stack(9).ravel(), push=stack(10).ravel())
    return StrokeSimulation(
        t=traj.t, q=traj.q, qd=traj.qd, qdd=traj.qdd, lam=traj.lam, com=stack(0),
        com_velocity=stack(1), glide=stack(2).ravel(), glide_speed=stack(3).ravel(),
        reactions=reactions, normal_force=stack(4).ravel(),
        forces={"friction": stack(5), "drag": stack(6), "push": stack(7)}, power=power,
        energy={"kinetic": stack(12).ravel(), "potential": stack(13).ravel()},
        drift_position=traj.drift_position, drift_velocity=traj.drift_velocity,
        max_drift=float(np.max(np.abs(traj.drift_position))),
        max_velocity_drift=float(np.max(np.abs(traj.drift_velocity))),
        max_projection_correction=traj.max_projection_correction,
        constraint_names=s.constraint_names, coordinate_names=s.coordinate_labels(), params=p,
        n_steps=traj.n_steps, wall_time=wall)


@dataclass
class MinimalSimulation:
    t: np.ndarray
    glide: np.ndarray
    glide_speed: np.ndarray
    q: np.ndarray
    qd: np.ndarray


def simulate_minimal(v0: float, duration: float = 1.0, push: Callable | None = None,
                     friction: bool = True, drag: bool = True, t_eval=None, rtol=1e-11,
                     atol=1e-12, **options) -> MinimalSimulation:
    """The same stroke with the glide ``s`` as the only coordinate (validation of the DAE).

    ``(J^T M J) s'' = J^T (Qe + Qv - M gamma)`` (see ``MinimalCoordinates``); the other 17
    coordinates come from the constraints at each ``(s, t)``. Needs N = body weight.
    """
    from scipy.integrate import solve_ivp

    model_opts, solver_opts = _split_options(options)
    skier = _make_skier(duration, model_opts, solver_opts)
    if friction and skier.params.normal_force == "constraint":
        raise InputError("the minimal-coordinate form has no multipliers: use N = body weight",
                         field="normal_force")
    duration = skier.params.duration
    t_eval = np.linspace(0.0, duration, 201) if t_eval is None else np.asarray(t_eval, dtype=float)
    minimal = MinimalCoordinates(skier.numeric(friction, drag), skier.glide_coordinate)
    q0, _ = skier.consistent_initial_state(v0)
    guess = {"q": q0}
    push_fun = ((lambda t: np.zeros(3)) if push is None
                else (lambda t: np.asarray(push(t), dtype=float)))

    def rhs(t, y):
        sdd, q, _ = minimal.acceleration(y[0], y[1], t, guess["q"], push_fun(t))
        guess["q"] = q
        return [y[1], float(sdd[0])]

    sol = solve_ivp(rhs, (0.0, duration), [0.0, v0], method="DOP853", t_eval=t_eval, rtol=rtol,
                    atol=atol)
    qs, qds = [], []
    g = q0
    for sv, sdv, tv in zip(sol.y[0], sol.y[1], sol.t):
        q, qd, _, _ = minimal.state(sv, sdv, tv, g)
        g = q
        qs.append(q)
        qds.append(qd)
    return MinimalSimulation(sol.t, sol.y[0], sol.y[1], np.array(qs).T, np.array(qds).T)
