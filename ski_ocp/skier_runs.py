"""Skier problems: validated problem → simulation or optimisation → RunResult."""

from __future__ import annotations

import time

import numpy as np

from .problems import SkierProblem
from .results import RunResult

SKIER_UNITS = {"t": "s", "R*x, R*y, R*z": "m", "phi*, theta*, psi*": "rad",
               "*_d": "time derivative (m/s, rad/s)", "x_cm, y_cm, z_cm": "m",
               "vx_cm, vy_cm, vz_cm, speed_cm": "m/s", "s": "m (glide along the ski heading)",
               "sd": "m/s", "N": "N (snow normal reaction)", "friction_*, drag_*, push_*": "N",
               "drift_position": "max |C| over the 17 constraints (m or rad)",
               "drift_velocity": "max |Cq q' + Ct|"}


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


def simulation_columns(sim) -> dict[str, np.ndarray]:
    cols = {"t": sim.t}
    for i, name in enumerate(sim.coordinate_names):
        cols[name] = sim.q[i]
    for i, name in enumerate(sim.coordinate_names):
        cols[name + "_d"] = sim.qd[i]
    for i, a in enumerate("xyz"):
        cols[f"{a}_cm"] = sim.com[i]
    for i, a in enumerate("xyz"):
        cols[f"v{a}_cm"] = sim.com_velocity[i]
    cols["speed_cm"] = np.linalg.norm(sim.com_velocity, axis=0)
    cols["s"], cols["sd"], cols["N"] = sim.glide, sim.glide_speed, sim.normal_force
    for kind in ("friction", "drag", "push"):
        for i, a in enumerate("xyz"):
            cols[f"{kind}_{a}"] = sim.forces[kind][i]
    for group, R in sim.reactions.items():
        # net reaction force of this joint on the upper body (body 3), world frame
        for i, a in enumerate("xyz"):
            cols[f"reaction_{group}_{a}"] = R[-1, i] if R.shape[0] == 3 else R[0, i]
    cols["drift_position"] = np.max(np.abs(sim.drift_position), axis=0)
    cols["drift_velocity"] = np.max(np.abs(sim.drift_velocity), axis=0)
    cols["kinetic_energy"], cols["potential_energy"] = sim.energy["kinetic"], sim.energy["potential"]
    for name, p in sim.power.items():
        cols[f"power_{name}".replace(" ", "_")] = p
    return cols


def replay(problem: SkierProblem, progress=None) -> RunResult:
    from .models.skier import ReplayConfig, replay_stroke
    t0 = time.perf_counter()
    opts = skier_options(problem)
    mu = problem.snow.mu
    cfg = ReplayConfig(v0=problem.stroke.v0, force_file=problem.push.data,
                       stroke=problem.push.stroke, n_harmonics=problem.push.harmonics,
                       duration=problem.stroke.duration, mu=mu,
                       friction=problem.snow.friction, drag=problem.air.drag,
                       skier={k: v for k, v in opts.items() if k != "duration"})
    rep = replay_stroke(cfg)
    sim, ref = rep.simulation, rep.reference
    summary = {"problem": problem.name, "description": problem.description, "model": "skier",
               "task": problem.task, "resolved_problem": problem.model_dump(mode="json"),
               "status": "simulated", "objective": None, "iterations": 0,
               "solve_time_s": time.perf_counter() - t0}
    summary.update(rep.summary())
    summary["work_J"] = sim.work()
    summary["no_push_work_J"] = ref.work()
    cols = simulation_columns(sim)
    ref_cols = simulation_columns(ref)
    seg = rep.segment
    tau = seg.t - seg.t[0]
    fit_table = {"t": tau, "Fx_data": seg.Fx, "Fy_data": seg.Fy, "Fz_data": seg.Fz}
    for k in ("Fx", "Fy", "Fz"):
        fit_table[f"{k}_fit"] = np.array([float(rep.fits[k](ti)) for ti in tau])
    return RunResult("skier", problem.task, True, summary, cols, SKIER_UNITS,
                     tables={"reference_no_push.csv": ref_cols, "force_fit.csv": fit_table})


def run(problem: SkierProblem, progress=None) -> RunResult:
    if problem.task == "replay":
        return replay(problem, progress)
    from . import skier_ocp
    return skier_ocp.run(problem, progress)
