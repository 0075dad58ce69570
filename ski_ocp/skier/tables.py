"""The skier\x27s trajectory columns and their units."""

from __future__ import annotations

import numpy as np

# what each task optimises, as a result names it (``optimised``; the command line prints it):
# the quantity, the summary field holding its value, its unit and the sense; None: nothing
# is optimised, and why
OBJECTIVES = {
    "replay": (None, "a forward simulation of the replayed push"),
    "max-distance": ("distance with glide", "distance_with_glide_m", "m", "maximised"),
    "min-effort": ("push effort ∫F_leg² dt", "effort_N2s", "N² s", "minimised"),
    "cycle-max-speed": ("steady speed", "steady_speed_mps", "m/s", "maximised"),
}


def optimised(task: str) -> dict:
    """What a task optimises: ``quantity``, ``field`` (of the summary), ``unit``, ``sense``;
    or ``quantity`` None and ``why``."""
    entry = OBJECTIVES[task]
    if entry[0] is None:
        return {"quantity": None, "why": entry[1]}
    return dict(zip(("quantity", "field", "unit", "sense"), entry))

SKIER_UNITS = {"t": "s", "R*x, R*y, R*z": "m", "phi*, theta*, psi*": "rad",
               "*_d": "time derivative (m/s, rad/s)", "x_cm, y_cm, z_cm": "m",
               "vx_cm, vy_cm, vz_cm, speed_cm": "m/s", "s": "m (glide along the ski heading)",
               "sd": "m/s", "N": "N (snow normal reaction)", "friction_*, drag_*, push_*": "N",
               "drift_position": "max |C| over the 17 constraints (m or rad)",
               "drift_velocity": "max |Cq q' + Ct|"}


def coordinate_columns(t, names, q, v) -> dict[str, np.ndarray]:
    """The first trajectory columns of every skier result: the time ``t`` [s], each coordinate
    of ``names`` (``q``: one row per time), then each one's rate ``NAME_d`` (``v``)."""
    cols = {"t": t}
    for i, name in enumerate(names):
        cols[name] = q[:, i]
    for i, name in enumerate(names):
        cols[name + "_d"] = v[:, i]
    return cols


def simulation_columns(sim) -> dict[str, np.ndarray]:
    cols = coordinate_columns(sim.t, sim.coordinate_names, sim.q.T, sim.qd.T)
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
