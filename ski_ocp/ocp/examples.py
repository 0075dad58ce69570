"""Textbook problems on the OCP engine, shared by its tests and its benchmarks
(docs/PHASES.md): the bouncing ball, two flights of a point mass with quadratic drag joined by
a bounce (an impact map), its range at the second landing maximised over the launch angle; the
brachistochrone, a bead sliding without friction in least time."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ski_ocp.ocp.collocation import LGR
from ski_ocp.ocp.phases import MultiPhaseOCP
from ski_ocp.ocp.statement import OCP

G = 9.80665        # m/s²
V0 = 10.0          # launch speed [m/s]
RESTITUTION = 0.6  # v_y after the bounce / v_y before


def ball_flight(first: bool, drag: float, *, first_range: bool = False, start=None) -> OCP:
    """One flight of the ball from the ground to the ground, quadratic drag ``k |v| v`` per
    unit mass [1/m] (the constant ``k``; the restitution is the constant ``e``). The first
    flight starts at speed V0 at the angle ``theta`` (a parameter) and, with ``first_range``,
    maximises its own range too (for solving it alone); a second flight maximises its range,
    from ``start`` (x, y, vx, vy) when it is solved alone."""
    ocp = OCP()
    x, y = ocp.state("x", kind="position"), ocp.state("y", kind="position")
    vx, vy = ocp.state("vx", kind="velocity"), ocp.state("vy", kind="velocity")
    k = ocp.constant("k", value=drag)
    ocp.constant("e", value=RESTITUTION)
    speed = ca.sqrt(vx ** 2 + vy ** 2)
    ocp.set_der(x, vx)
    ocp.set_der(y, vy)
    ocp.set_der(vx, -k * speed * vx)
    ocp.set_der(vy, -G - k * speed * vy)
    ocp.free_time(0.2, 5.0, init=1.4 if first else 0.8)
    ocp.subject_to_final(y, 0.0, 0.0)                    # the flight ends on landing
    ocp.subject_to_path(y, 0.0, np.inf, at_final=False)
    if first:
        th = ocp.parameter("theta", lb=0.1, ub=1.5, init=0.7)
        for s, value in ((x, 0.0), (y, 0.0), (vx, V0 * ca.cos(th)), (vy, V0 * ca.sin(th))):
            ocp.initial_state(s, value)
        if first_range:
            ocp.minimize_mayer(-x, name="range")
    else:
        if start is not None:
            for s, value in zip((x, y, vx, vy), start):
                ocp.initial_state(s, float(value))
        ocp.minimize_mayer(-x, name="range")
    return ocp


def ball_impact(xa, p):
    """The bounce: position and vx continuous, v_y+ = -e v_y- (e a constant of the problem)."""
    return {"x": xa["x"], "y": xa["y"], "vx": xa["vx"], "vy": -p["e"] * xa["vy"]}


def ball_guess(theta=0.7, e=RESTITUTION) -> dict:
    """Drag-free parabolas at the launch angle ``theta`` (local times of each flight)."""
    vx, vy = V0 * np.cos(theta), V0 * np.sin(theta)
    t1 = 2 * vy / G

    def first(t):
        return {"x": vx * t, "y": vy * t - 0.5 * G * t ** 2, "vx": vx, "vy": vy - G * t,
                "final_time": t1}

    def second(t):
        return {"x": vx * (t1 + t), "y": e * vy * t - 0.5 * G * t ** 2, "vx": vx,
                "vy": e * vy - G * t, "final_time": 2 * e * vy / G}
    return {"flight1": first, "flight2": second}


def bouncing_ball(drag=0.0, intervals=10, degree=5, first_range=False) -> MultiPhaseOCP:
    """The two flights on LGR(``degree``) meshes of ``intervals`` each, joined by the bounce."""
    mp = MultiPhaseOCP()
    mp.add_phase("flight1", ball_flight(True, drag, first_range=first_range), LGR(degree),
                 intervals)
    mp.add_phase("flight2", ball_flight(False, drag), LGR(degree), intervals)
    mp.link("flight1", "flight2", map=ball_impact)
    return mp


def bead(ocp: OCP, downward: bool = True) -> tuple:
    """The brachistochrone's bead in ``ocp``: the position states ``x``, ``y`` [m], the speed
    ``v >= 0`` [m/s] and the path's angle ``theta`` from the vertical (a control in [0, pi]),
    with the path's kinematics ``x' = v sin(theta)``, ``y' = v cos(theta)`` (y positive
    downwards; ``-v cos(theta)`` with ``downward`` false, y up). The speed's dynamics are the
    caller's. Returns ``(x, y, v, theta)``."""
    x = ocp.state("x", kind="position")
    y = ocp.state("y", kind="position")
    v = ocp.state("v", lb=0, kind="velocity")
    th = ocp.control("theta", lb=0, ub=np.pi, init=1.0)
    ocp.set_der(x, v * ca.sin(th))
    ocp.set_der(y, v * ca.cos(th) if downward else -v * ca.cos(th))
    return x, y, v, th


def brachistochrone(x_end: float, y_end: float, g: float, name: str = "main") -> OCP:
    """The bead from rest at (0, 0) to (``x_end``, ``y_end``) [m] (y positive downwards) in
    least time under gravity ``g`` [m/s²], the time free in [0.1, 5] s; its optimum is the
    cycloid's time."""
    ocp = OCP(name=name)
    x, y, v, th = bead(ocp)
    ocp.set_der(v, g * ca.cos(th))
    ocp.free_time(0.1, 5.0, init=1.0)
    for s in (x, y, v):
        ocp.initial_state(s, 0.0)
    ocp.subject_to_final(x, x_end, x_end)
    ocp.subject_to_final(y, y_end, y_end)
    ocp.minimize_mayer(ocp.final_time, name="time")
    return ocp
