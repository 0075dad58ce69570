"""Inverse dynamics of a measured flight: joint torques and aerodynamic loads from the filmed
segment angles (see ``docs/MEASURED_FLIGHTS.md``).

Each column is smoothed and differentiated (``measurement.smooth_column``); the six equations of
motion ``M(q) q'' + bias = Q``, ``Q = [Fx, Fy, MB - Ta, Ta - Th, Th - Ts, Ts]``, are then six
linear equations in ``Fx, Fy, MB, Ta, Th, Ts`` at every sample. The five-link jumper (with
knees) has seven: ``Q = [Fx, Fy, MB - Ta, Ta - Tk, Tk - Th, Th - Ts, Ts]`` in ``Fx, Fy, MB,
Ta, Tk, Th, Ts``. Lift is the component of F = (Fx, Fy) perpendicular to the air velocity u
of the CM (u rotated +90 deg), drag the component along -u, and
``PM = MB - ((r_cm - P0) x F)_z``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.jumper.measured.measurement import MeasuredFlight, angle_columns, smooth_column
from ski_ocp.jumper.model import Jumper, posture_angles
from ski_ocp.jumper.statements import state_names
from ski_ocp.jumper.takeoffs import Takeoff

LOAD_KEYS = ("Fx", "Fy", "L", "D")


@dataclass
class InverseDynamics:
    """Smoothed states and estimated loads at the sample times.

    ``q``, ``qd``, ``qdd`` are (nq, n) [m, rad, /s, /s²] (nq 6, or 7 with knees); ``values``
    holds ``MB`` and the joint torques ``Ta, Th, Ts`` (``Ta, Tk, Th, Ts``) [N m], ``PM``
    [N m], ``alpha, theta, sigma, phi`` (and ``kappa``) [rad], ``speed`` [m/s], ``qdyn`` [Pa]
    and, when the file has positions, ``Fx, Fy, L, D`` [N]. Without positions the aerodynamic force
    is not estimated (``forces_estimated`` False): the torques then use the model's force with
    the CM velocity integrated from the take-off, and ``note`` says so.
    """
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    values: dict = field(default_factory=dict)
    forces_estimated: bool = True
    note: str = ""
    smoothing: dict = field(default_factory=dict)

    def force(self, name: str) -> np.ndarray:
        """An estimated load by name; Fx, Fy, L and D need positions in the measured file."""
        if name in LOAD_KEYS and not self.forces_estimated:
            raise InputError("cannot estimate the aerodynamic force without positions: the "
                             "file has angles only (add x, y or x_cm, y_cm)", field=name)
        return self.values[name]


def _smooth(t, y, sigma):
    s = smooth_column(t, y, sigma)
    return s, s(t), s(t, 1), s(t, 2)


def _solve_loads(jumper: Jumper, q, qd, qdd):
    """z = [Fx, Fy, MB, torques] (nq, n) from M q'' + bias = A z at every sample."""
    f = jumper.chain.functions
    n, nq = q.shape[1], jumper.nq
    M = np.asarray(f["M"].map(n)(q).full()).reshape(nq, n, nq)
    b = np.asarray(f["bias"].map(n)(q, qd).full())
    A = _load_map(jumper)
    rhs = np.einsum("inj,jn->in", M, qdd) + b
    return np.linalg.solve(A, rhs)


def _load_map(jumper):
    A = np.zeros((jumper.nq, jumper.nq))
    A[0, 0] = A[1, 1] = A[2, 2] = 1.0
    A[:, 3:] = jumper.chain.torque_map
    return A


def _loads(jumper, z) -> dict:
    """The rows of z by name: Fx, Fy, MB and the joint torques."""
    return dict(zip(("Fx", "Fy", "MB") + state_names(jumper)[2], z))


def _aero_split(jumper, q, qd, Fx, Fy, MB):
    f = jumper.chain.functions
    n = q.shape[1]
    rcm = np.asarray(f["com"].map(n)(q).full())
    vcm = np.asarray(f["com_velocity"].map(n)(q, qd).full())
    u = vcm - jumper.wind.at(rcm[0])   # the air moves with the wind at the CM
    speed = np.hypot(u[0], u[1])
    e = u / speed
    d = rcm - q[:2]
    theta, sigma, phi, kappa = posture_angles(q, jumper.links)
    out = dict(speed=speed, qdyn=0.5 * jumper.aero.rho * speed ** 2,
               alpha=q[2] - np.arctan2(u[1], u[0]), theta=theta, sigma=sigma,
               phi=phi, PM=MB - (d[0] * Fy - d[1] * Fx))
    if kappa is not None:
        out["kappa"] = kappa
    out["L"] = -Fx * e[1] + Fy * e[0]
    out["D"] = -(Fx * e[0] + Fy * e[1])
    return out


def inverse_dynamics(jumper: Jumper, flight: MeasuredFlight, sigma_angle: float,
                     sigma_position: float, takeoff: Takeoff | None = None) -> InverseDynamics:
    """Joint torques and aerodynamic loads of a measured flight.

    Parameters
    ----------
    jumper : Jumper
        Links and wind (the aerodynamic model is only used when the file has no positions);
        four links, or five (with knees) for a film with ``th1..th5``.
    flight : MeasuredFlight
    sigma_angle, sigma_position : float
        Measurement standard deviations [rad], [m] (the smoothing's residual targets).
    takeoff : Takeoff, optional
        Angles-only files: the take-off whose CM velocity starts the integration of the CM.

    Returns
    -------
    InverseDynamics
    """
    angles = flight.require_links(jumper.n_links)
    t = flight.t
    n, nq = t.size, jumper.nq
    q, qd, qdd = np.zeros((nq, n)), np.zeros((nq, n)), np.zeros((nq, n))
    smoothing, splines = {}, {}
    for i, name in enumerate(angles):
        s, q[2 + i], qd[2 + i], qdd[2 + i] = _smooth(t, flight.columns[name], sigma_angle)
        smoothing[name], splines[name] = s.lam, s
    cols = flight.columns
    if flight.has_tail_position:
        px, py = cols["x"], cols["y"]
    elif flight.has_com_position:
        # P0 = r_cm - (r_cm - P0)(angles): the offset from the smoothed angles
        off = np.asarray(jumper.chain.functions["com"].map(n)(
            np.vstack([np.zeros((2, n)), q[2:]])).full())
        px, py = cols["x_cm"] - off[0], cols["y_cm"] - off[1]
    else:
        return _angles_only(jumper, flight, q, qd, qdd, smoothing, splines, takeoff)
    for i, y in enumerate((px, py)):
        s, q[i], qd[i], qdd[i] = _smooth(t, y, sigma_position)
        smoothing["xy"[i]] = s.lam
    z = _solve_loads(jumper, q, qd, qdd)
    values = _loads(jumper, z)
    values.update(_aero_split(jumper, q, qd, z[0], z[1], z[2]))
    return InverseDynamics(t, q, qd, qdd, values, True, "", smoothing)


def _angles_only(jumper, flight, q, qd, qdd, smoothing, splines, takeoff):
    """Torques from angles only: the CM's motion from the model's aerodynamic force, with the
    CM velocity integrated from the take-off's (vx, vy); Fx, Fy, L, D are not estimates."""
    from scipy.integrate import solve_ivp

    if takeoff is None:
        raise InputError("an angles-only file needs a take-off velocity to integrate the CM",
                         field="takeoff")
    f, m = jumper.chain.functions, jumper.total_mass
    t = flight.t
    angles = angle_columns(jumper.n_links)

    def state(ti, v_cm):
        qa = np.concatenate([[0.0, 0.0], [splines[a](ti) for a in angles]])
        qda = np.concatenate([[0.0, 0.0], [splines[a](ti, 1) for a in angles]])
        qda[:2] = v_cm - np.asarray(f["com_velocity"](qa, qda).full()).ravel()
        return qa, qda

    def rhs(ti, v_cm):
        qa, qda = state(ti, v_cm)
        a = np.asarray(jumper.functions["aero"](qa, qda).full()).ravel()
        return np.array([a[11], a[12] - m * jumper.links["g"]]) / m

    v0 = np.array([takeoff.vx, takeoff.vy], dtype=float)   # the take-off's CM velocity
    sol = solve_ivp(rhs, (t[0], t[-1]), v0, t_eval=t, rtol=1e-9, atol=1e-9)
    n = t.size
    for k in range(n):
        _, qda = state(t[k], sol.y[:, k])
        qd[:2, k] = qda[:2]
    aero = np.asarray(jumper.functions["aero"].map(n)(q, qd).full())
    Fx, Fy = aero[11], aero[12]
    # unknowns [xdd, ydd, MB, torques]: the P0 accelerations replace the unknown force
    nq = jumper.nq
    M = np.asarray(f["M"].map(n)(q).full()).reshape(nq, n, nq)
    b = np.asarray(f["bias"].map(n)(q, qd).full())
    A = _load_map(jumper)
    z = np.zeros((nq, n))
    for k in range(n):
        K = np.column_stack([M[:, k, :2], -A[:, 2:]])
        r = A[:, :2] @ np.array([Fx[k], Fy[k]]) - M[:, k, 2:] @ qdd[2:, k] - b[:, k]
        z[:, k] = np.linalg.solve(K, r)
    qdd[:2] = z[:2]
    values = {k: v for k, v in _loads(jumper, z).items() if k not in ("Fx", "Fy")}
    split = _aero_split(jumper, q, qd, Fx, Fy, z[2])
    values.update({k: v for k, v in split.items() if k not in LOAD_KEYS})
    note = ("Fx, Fy not estimated: the file has angles only; the torques use the model's "
            "aerodynamic force with the CM velocity integrated from the take-off")
    return InverseDynamics(t, q, qd, qdd, values, False, note, smoothing)


def scale_factors(result: InverseDynamics, aero, edge_time: float = 0.1) -> dict:
    """Least-squares factors k by which the model's areas would have to be scaled to match
    the estimated ones, ``min sum (X/q - k X_model/q)^2`` over the samples more than
    ``edge_time`` [s] from either end (where the smoothed accelerations are least accurate).

    Returns ``{lift, drag, pm: (factor, naive standard error)}``, the standard error from the
    scatter of the fit assuming independent samples; lift and drag only with positions.
    """
    v, t = result.values, result.t
    mask = (t >= t[0] + edge_time) & (t <= t[-1] - edge_time)
    if mask.sum() < 3:
        raise InputError(f"fewer than 3 samples more than {edge_time} s from the ends",
                         field="measurement.edge_time")
    Lq, Dq, PMq = aero.areas(v["alpha"], v["theta"], v["sigma"], v["phi"], v.get("kappa"))
    pairs = [("pm", v["PM"], PMq)]
    if result.forces_estimated:
        pairs = [("lift", v["L"], Lq), ("drag", v["D"], Dq)] + pairs
    out = {}
    for name, meas, model in pairs:
        y, mdl = meas[mask] / v["qdyn"][mask], np.asarray(model)[mask]
        k = float(np.dot(y, mdl) / np.dot(mdl, mdl))
        r = y - k * mdl
        out[name] = (k, float(np.sqrt(np.sum(r ** 2) / (r.size - 1) / np.dot(mdl, mdl))))
    return out
