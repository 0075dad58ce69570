"""The skier\x27s trajectory columns and their units."""

from __future__ import annotations

import numpy as np

SKIER_UNITS = {"t": "s", "R*x, R*y, R*z": "m", "phi*, theta*, psi*": "rad",
               "*_d": "time derivative (m/s, rad/s)", "x_cm, y_cm, z_cm": "m",
               "vx_cm, vy_cm, vz_cm, speed_cm": "m/s", "s": "m (glide along the ski heading)",
               "sd": "m/s", "N": "N (snow normal reaction)", "friction_*, drag_*, push_*": "N",
               "drift_position": "max |C| over the 17 constraints (m or rad)",
               "drift_velocity": "max |Cq q' + Ct|"}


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
    cols["kinetic_energy"], cols["potential_energy"] = (sim.energy["kinetic"],
                                                        sim.energy["potential"])
    for name, p in sim.power.items():
        cols[f"power_{name}".replace(" ", "_")] = p
    return cols
