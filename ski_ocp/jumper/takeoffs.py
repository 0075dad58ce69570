"""Take-offs of the four-link jumper (Hubbard et al. 1989, Table 3; docs/MODELLING.md): the
take-off state, the named take-offs, angles made consistent, the initial state of a flight."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ski_ocp.jumper.model import Jumper


@dataclass(frozen=True)
class Takeoff:
    """Take-off state (docs/MODELLING.md): CM velocity ``(vx, vy)`` [m/s], absolute link angles
    ``th_deg`` [deg] (four, or five for the jumper with knees), link angular velocity ``omega``
    [rad/s] (one value for all links, or one per link), ankle position at t = 0."""

    vx: float
    vy: float
    th_deg: tuple
    omega: float | tuple = -0.34
    ankle_position: tuple = (0.0, 0.0)


TAKEOFFS = {
    "hubbard1989": Takeoff(23.7, 0.0, (30.0, 50.0, 30.0, 225.0)),
    "nykanen1988": Takeoff(23.8, -1.8, (-13.0, 72.0, 37.0, 174.0)),
    "ulaga1988": Takeoff(23.8, -2.6, (-12.0, 83.0, 37.0, 178.0)),
    "edwards1988": Takeoff(24.0, -2.9, (-13.0, 86.0, 46.0, 174.0)),
}


def _wrap_pm180(a):
    """Angle in degrees into (-180, 180]."""
    return 180.0 - (180.0 - a) % 360.0


def normalised_angles_deg(th_deg) -> np.ndarray:
    """Absolute angles made consistent with theta, sigma in (-180, 180], phi in [0, 360).

    th1 is kept; th2 = th1 + theta, th3 = th2 - sigma, th4 = th3 - phi with the wrapped
    relative angles (Table 3's th4 = 225 deg becomes -135 deg, phi = 165 deg). Five angles (the
    jumper with knees): th2 - th1, the knee th3 - th2 and the hip th3 - th4 wrapped into
    (-180, 180], phi = th4 - th5 into [0, 360) (the in-run crouch's th5 = 190 deg becomes
    -170 deg, phi = 185 deg).
    """
    if len(th_deg) == 5:
        th1, th2, th3, th4, th5 = (float(a) for a in th_deg)
        a2 = th1 + _wrap_pm180(th2 - th1)
        a3 = a2 + _wrap_pm180(th3 - th2)
        a4 = a3 - _wrap_pm180(th3 - th4)
        return np.array([th1, a2, a3, a4, a4 - (th4 - th5) % 360.0])
    th1, th2, th3, th4 = (float(a) for a in th_deg)
    theta = _wrap_pm180(th2 - th1)
    sigma = _wrap_pm180(th2 - th3)
    phi = (th3 - th4) % 360.0
    a2 = th1 + theta
    a3 = a2 - sigma
    return np.array([th1, a2, a3, a3 - phi])


def initial_state(jumper: Jumper, takeoff: Takeoff):
    """``(q0, qd0)``: ankle at ``takeoff.ankle_position``, all links at omega, CM at (vx, vy)."""
    th = np.radians(normalised_angles_deg(takeoff.th_deg))
    l1 = jumper.links["l1"]
    ankle = np.asarray(takeoff.ankle_position, dtype=float)
    P0 = ankle - l1 * np.array([math.cos(th[0]), math.sin(th[0])])
    if th.size != jumper.n_links:
        raise ValueError(f"{th.size} take-off angles for the {jumper.n_links}-link jumper")
    q0 = np.concatenate([P0, th])
    omega = np.broadcast_to(np.asarray(takeoff.omega, dtype=float), (jumper.n_links,))
    # CM velocity = v_P0 + (rotational part); the latter follows from v_P0 = 0.
    v_rot = jumper.chain.com_velocity(q0, np.concatenate([[0.0, 0.0], omega]))
    qd0 = np.concatenate([np.array([takeoff.vx, takeoff.vy]) - v_rot, omega])
    return q0, qd0
