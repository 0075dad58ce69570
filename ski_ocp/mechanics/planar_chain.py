"""Planar open chain of n rigid links, equations of motion by Lagrange (Hubbard et al. 1989).

Coordinates ``q = [x, y, th1, ..., thn]``: ``(x, y)`` is ``P0``, the free (rear) end of link 1,
and ``th_i`` the absolute angle of link i from +x, counter-clockwise positive. The joints are
``P_i = P_{i-1} + l_i (cos th_i, sin th_i)`` and the CM of link i lies at
``P_{i-1} + b_i (cos th_i, sin th_i)`` (Hubbard et al. 1989, eqs. 2-4). Gravity acts in -y.

The equations ``M(q) q'' + bias(q, q') = Q`` are derived symbolically with CasADi from the
Lagrangian ``T - V`` (Hubbard et al. 1989, eqs. 5-8):

    M    = d2T / dq' dq'
    bias = (d/dq (dT/dq')) q' - dT/dq + dV/dq

so Coriolis, centrifugal and gravity terms all sit in ``bias``. The derivation is done once per
chain (SX, cached); every method accepts CasADi SX/MX symbols or numpy arrays and returns
expressions of the same kind (numpy for numeric input).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Link:
    """One rigid link: length ``l`` (joint to joint), CM distance ``b`` from the proximal end,
    mass ``m`` and centroidal moment of inertia ``I`` (SI units)."""

    name: str
    length: float
    com_distance: float
    mass: float
    inertia: float


def is_symbolic(*args) -> bool:
    """Whether any argument is a CasADi SX or MX expression (else numbers are returned)."""
    return any(isinstance(a, (ca.SX, ca.MX)) for a in args)


def _call(fun: ca.Function, *args):
    """Call a cached Function: symbolic in, symbolic out; numeric in, numpy out."""
    if is_symbolic(*args):
        return fun(*args)
    res = fun(*[np.asarray(a, dtype=float) for a in args])
    if isinstance(res, tuple):
        return tuple(np.array(r.full()) for r in res)
    return np.array(res.full())


def _squeeze(value):
    """Numeric column vectors come back as flat arrays, scalars as floats."""
    if isinstance(value, np.ndarray):
        if value.size == 1:
            return float(value.reshape(()))
        if value.ndim == 2 and value.shape[1] == 1:
            return value[:, 0]
    return value


class PlanarChain:
    """n-link planar open chain (n >= 1) with gravity ``g`` in -y."""

    def __init__(self, links, g: float = 9.81):
        self.links = tuple(links)
        if not self.links:
            raise ValueError("a planar chain needs at least one link")
        self.g = float(g)
        self.n = len(self.links)
        self.nq = self.n + 2
        self.total_mass = float(sum(link.mass for link in self.links))
        self._fun = _derive(self.links, self.g)

    # -- kinematics -------------------------------------------------------------------------
    def joint_points(self, q):
        """``[P0, P1, ..., Pn]``, each a 2-vector (P0 = (x, y), Pn the free distal end)."""
        pts = _call(self._fun["points"], q)
        return [_squeeze(pts[:, i]) if not is_symbolic(q) else pts[:, i]
                for i in range(self.n + 1)]

    def link_com(self, q, i: int):
        """CM of link ``i`` (1-based, as in Hubbard et al. 1989)."""
        if not 1 <= i <= self.n:
            raise IndexError(f"link index {i} outside 1..{self.n}")
        coms = _call(self._fun["link_coms"], q)
        return coms[:, i - 1] if is_symbolic(q) else _squeeze(coms[:, i - 1])

    def com(self, q):
        """System CM ``r_cm``."""
        return _squeeze(_call(self._fun["com"], q))

    def com_velocity(self, q, qd):
        """System CM velocity ``v_cm``."""
        return _squeeze(_call(self._fun["com_velocity"], q, qd))

    # -- energies and momentum --------------------------------------------------------------
    def kinetic_energy(self, q, qd):
        return _squeeze(_call(self._fun["T"], q, qd))

    def potential_energy(self, q):
        return _squeeze(_call(self._fun["V"], q))

    def angular_momentum_about_com(self, q, qd):
        """z-component of ``sum m_i (r_i - r_cm) x (v_i - v_cm) + I_i th_i'``."""
        return _squeeze(_call(self._fun["H_cm"], q, qd))

    # -- equations of motion ----------------------------------------------------------------
    def mass_matrix(self, q):
        return _call(self._fun["M"], q)

    def bias(self, q, qd):
        """Coriolis, centrifugal and gravity terms: ``M q'' + bias = Q``."""
        return _squeeze(_call(self._fun["bias"], q, qd))

    def generalized_forces(self, q, force_P0, moment_P0, joint_torques):
        """Generalised forces of a force ``F`` and moment ``MB`` applied at P0 plus joint torques.

        ``joint_torques[k]`` is the torque that link k+1 exerts on link k+2 (counter-clockwise
        positive), so by virtual work (Hubbard et al. 1989, eq. 13)
        ``Q = [Fx, Fy, MB - T1, T1 - T2, ..., T_{n-2} - T_{n-1}, T_{n-1}]``.
        ``q`` is not needed (P0 is the coordinate point itself) but kept for a uniform API.
        """
        del q
        args = (force_P0, moment_P0, joint_torques)
        symbolic = is_symbolic(*args)
        if symbolic:
            F = ca.vec(ca.vertcat(force_P0))
            T = ca.vec(ca.vertcat(joint_torques)) if self.n > 1 else ca.SX(0, 1)
            MB = moment_P0
            rot = [MB - T[0] if self.n > 1 else MB]
            for k in range(1, self.n - 1):
                rot.append(T[k - 1] - T[k])
            if self.n > 1:
                rot.append(T[self.n - 2])
            return ca.vertcat(F[0], F[1], *rot)
        F = np.asarray(force_P0, dtype=float).reshape(2)
        T = np.asarray(joint_torques, dtype=float).reshape(self.n - 1)
        MB = float(np.asarray(moment_P0, dtype=float).reshape(()))
        Q = np.zeros(self.nq)
        Q[:2] = F
        Q[2] = MB
        Q[2:2 + self.n - 1] -= T
        Q[3:3 + self.n - 1] += T
        return Q

    @cached_property
    def torque_map(self) -> np.ndarray:
        """``B`` with ``Q = [Fx, Fy, MB, 0, ...] + B T`` (constant, nq x (n-1))."""
        B = np.zeros((self.nq, self.n - 1))
        for k in range(self.n - 1):
            B[2 + k, k] = -1.0
            B[3 + k, k] = 1.0
        return B

    @property
    def functions(self) -> dict:
        """The cached CasADi Functions of the derivation (points, M, bias, T, V, H_cm, ...)."""
        return self._fun


@lru_cache(maxsize=64)
def _derive(links: tuple, g: float) -> dict:
    """Lagrangian derivation for a chain; cached because optimisers rebuild models often."""
    n = len(links)
    q = ca.SX.sym("q", n + 2)
    qd = ca.SX.sym("qd", n + 2)
    P = ca.vertcat(q[0], q[1])
    V_P = ca.vertcat(qd[0], qd[1])
    points = [P]
    coms, com_vels = [], []
    T = 0
    V = 0
    for i, link in enumerate(links):
        th, thd = q[2 + i], qd[2 + i]
        e = ca.vertcat(ca.cos(th), ca.sin(th))
        e_dot = thd * ca.vertcat(-ca.sin(th), ca.cos(th))
        r_i = P + link.com_distance * e              # eq. 4
        v_i = V_P + link.com_distance * e_dot        # eq. 2
        coms.append(r_i)
        com_vels.append(v_i)
        T += 0.5 * link.mass * ca.dot(v_i, v_i) + 0.5 * link.inertia * thd ** 2   # eq. 5
        V += link.mass * g * r_i[1]                                               # eq. 6
        P = P + link.length * e
        V_P = V_P + link.length * e_dot             # eq. 3
        points.append(P)
    m_tot = sum(link.mass for link in links)
    r_cm = sum(link.mass * r for link, r in zip(links, coms)) / m_tot
    v_cm = sum(link.mass * v for link, v in zip(links, com_vels)) / m_tot
    H = 0
    for i, link in enumerate(links):
        d, w = coms[i] - r_cm, com_vels[i] - v_cm
        H += link.mass * (d[0] * w[1] - d[1] * w[0]) + link.inertia * qd[2 + i]
    # Lagrange (eq. 8): d/dt dL/dqd - dL/dq = Q, with L = T - V and T quadratic in qd.
    dT_dqd = ca.gradient(T, qd)
    M = ca.jacobian(dT_dqd, qd)
    bias = ca.jtimes(dT_dqd, q, qd) - ca.gradient(T, q) + ca.gradient(V, q)
    fun = {
        "points": ca.Function("joint_points", [q], [ca.horzcat(*points)], ["q"], ["P"]),
        "link_coms": ca.Function("link_coms", [q], [ca.horzcat(*coms)], ["q"], ["r"]),
        "com": ca.Function("com", [q], [r_cm], ["q"], ["r_cm"]),
        "com_velocity": ca.Function("com_velocity", [q, qd], [v_cm], ["q", "qd"], ["v_cm"]),
        "T": ca.Function("kinetic_energy", [q, qd], [T], ["q", "qd"], ["T"]),
        "V": ca.Function("potential_energy", [q], [V], ["q"], ["V"]),
        "H_cm": ca.Function("angular_momentum_about_com", [q, qd], [H], ["q", "qd"], ["H"]),
        "M": ca.Function("mass_matrix", [q], [M], ["q"], ["M"]),
        "bias": ca.Function("bias", [q, qd], [bias], ["q", "qd"], ["bias"]),
    }
    return fun
