"""Independent check: a rigid-maintenance flight of the four-link chain is the flight of one rigid
body with the chain's composite inertia, driven by the same aerodynamics (Hubbard et al. 1989). The
rigid body below is written from docs/MODELLING.md with numpy only: CM equation, I_cm psi'' = PM."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ski_ocp.environment.hill import Hill
from ski_ocp.jumper.model import DEFAULT_LINKS, Jumper
from ski_ocp.jumper.simulation import simulate_flight
from ski_ocp.jumper.takeoffs import TAKEOFFS

DEG = np.pi / 180
NAMES = ["ski_tail", "ski_tip", "ankle", "hip", "shoulder", "wrist"]


def _surrogate(u, th):
    """The aerodynamic surrogate of docs/MODELLING.md written out again: lift, drag (as a force
    vector) and PM."""
    speed = np.hypot(*u)
    alpha = th[0] - np.arctan2(u[1], u[0])
    theta, sigma, phi = th[1] - th[0], th[1] - th[2], th[2] - th[3]
    a = alpha / DEG
    a_s = a - 3 * np.log1p(np.exp((a - 45) / 3))
    L0, D0 = 0.067 + 0.0123 * a_s, 0.133 + 0.00357 * a + 0.000175 * a * a
    fL = 1 - 0.7 * np.sin(theta - 20 * DEG) ** 2 - 0.3 * np.sin(sigma - 20 * DEG) ** 2
    fD = (1 + 2.0 * np.sin(theta - 20 * DEG) ** 2 + 0.8 * np.sin(sigma - 20 * DEG) ** 2
          + 0.3 * np.sin(phi - 165 * DEG) ** 2)
    q = 0.5 * 1.1 * speed ** 2
    L, D = q * 1.2 * L0 * fL, q * 0.85 * D0 * fD
    PM = q * (0.15 * np.sin(35 * DEG - alpha) + 0.05 * np.sin(165 * DEG - phi))
    e = u / speed
    return L * np.array([-e[1], e[0]]) - D * e, PM


@pytest.mark.parametrize("preset", ["hubbard1989", "nykanen1988"])
def test_rigid_flight_equals_one_rigid_body_with_the_composite_inertia(preset):
    L = DEFAULT_LINKS
    lengths = [L[f"l{i}"] for i in range(1, 5)]
    b = [L[f"b{i}"] for i in range(1, 5)]
    m = np.array([L[f"m{i}"] for i in range(1, 5)])
    inertia = [L[f"I{i}"] for i in range(1, 5)]
    takeoff = TAKEOFFS[preset]
    th1, th2, th3, th4 = np.asarray(takeoff.th_deg) * DEG
    th0 = np.array([th1, th2, th3, th4 - 2 * np.pi])     # phi into [0, 360): Table 2 and 3
    P0 = -lengths[0] * np.array([np.cos(th0[0]), np.sin(th0[0])])
    joints, cms = [P0], []
    for i in range(4):
        e = np.array([np.cos(th0[i]), np.sin(th0[i])])
        cms.append(joints[-1] + b[i] * e)
        joints.append(joints[-1] + lengths[i] * e)
    M = m.sum()
    r0 = (m[:, None] * np.array(cms)).sum(0) / M
    I_cm = sum(inertia) + sum(m[i] * np.sum((cms[i] - r0) ** 2) for i in range(4))
    tip = P0 + 2.57 * np.array([np.cos(th0[0]), np.sin(th0[0])])
    rel = np.vstack([P0, tip, *joints[1:]]) - r0
    hill = Hill.k89()

    def point(s, k):
        c, sn = np.cos(s[4]), np.sin(s[4])
        return s[:2] + np.array([[c, -sn], [sn, c]]) @ rel[k]

    def rhs(t, s):
        F, PM = _surrogate(s[2:4], th0 + s[4])
        return np.concatenate([s[2:4], F / M + [0.0, -9.81], [s[5], PM / I_cm]])

    events = []
    for k in range(6):
        def ev(t, s, k=k):
            return point(s, k)[1] - float(hill.height(point(s, k)[0]))
        ev.terminal, ev.direction = True, -1
        events.append(ev)
    s0 = np.concatenate([r0, [takeoff.vx, takeoff.vy, 0.0, takeoff.omega]])
    sol = solve_ivp(rhs, (0, 10), s0, events=events, rtol=1e-11, atol=1e-11, method="DOP853")
    t_td, k_td = min((te[0], k) for k, te in enumerate(sol.t_events) if len(te))
    distance = float(hill.jump_distance(point(sol.y_events[k_td][0], 2)[0]))

    flight = simulate_flight(Jumper(), hill, takeoff)
    assert flight.touch_point == NAMES[k_td]
    assert flight.flight_time == pytest.approx(t_td, abs=1e-6)
    assert flight.distance == pytest.approx(distance, abs=1e-5)
