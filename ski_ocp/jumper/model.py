"""Four-link planar ski jumper of Hubbard, Hibbard, Yeadon & Komor (1989) (docs/MODELLING.md).

Links (symbols of Hubbard et al. 1989): 1 skis (with boots, bindings and feet), 2 legs,
3 torso+head, 4 arms.
``q = [x, y, th1, th2, th3, th4]`` with ``(x, y)`` the rear tip of the skis P0 and ``th_i`` the
absolute link angles from +x, counter-clockwise positive. Joints: P1 ankle, P2 hip, P3
shoulder, P4 wrist. Relative angles (Hubbard et al. 1989, eq. 12): ``theta = th2 - th1`` (ankle),
``sigma = th2 - th3`` (hip), ``phi = th3 - th4`` (shoulder); flight-path angle
``th0 = -atan2(u_y, u_x)`` and angle of attack ``alpha = th1 + th0`` with ``u = v_cm - wind``.

Generalised forces (Hubbard et al. 1989, eq. 13): the aerodynamic force ``F = L + D`` acts at
P0 together with ``MB = PM + ((r_cm - P0) x F)_z``; ``Ta, Th, Ts`` are the ankle, hip and
shoulder torques, each the torque of link i on link i+1, counter-clockwise positive:
``Q = [Fx, Fy, MB - Ta, Ta - Th, Th - Ts, Ts]``.
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from dataclasses import dataclass, field
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from ski_ocp.environment.aero import Hubbard1989Aero
from ski_ocp.environment.wind import WindField
from ski_ocp.errors import check_interrupt
from ski_ocp.mechanics.planar_chain import Link, PlanarChain, is_symbolic

LINK_NAMES = ("skis", "legs", "torso", "arms")
#: The five-link jumper's links: the legs split at the knee (docs/MODELLING.md).
KNEE_LINK_NAMES = ("skis", "shanks", "thighs", "torso", "arms")


def link_keys(n_links: int) -> tuple:
    """Parameter names of an n-link jumper: l1..ln, b1..bn, m1..mn, I1..In and g."""
    return tuple(f"{p}{i}" for p in "lbmI" for i in range(1, n_links + 1)) + ("g",)


LINK_KEYS = link_keys(4)
KNEE_LINK_KEYS = link_keys(5)

#: The Table 3 jumper of Hubbard et al. 1989 (1.77 m, 60 kg body, 12.5 kg equipment).
DEFAULT_LINKS = {
    "l1": 1.105, "l2": 0.869, "l3": 0.510, "l4": 0.588,
    "b1": 1.200, "b2": 0.543, "b3": 0.336, "b4": 0.311,
    "m1": 14.24, "m2": 17.58, "m3": 34.68, "m4": 6.00,
    "I1": 3.97, "I2": 1.05, "I3": 2.28, "I4": 0.281,
    "g": 9.81,
}

POINT_NAMES = ("ski_tail", "ski_tip", "ankle", "hip", "shoulder", "wrist")
KNEE_POINT_NAMES = ("ski_tail", "ski_tip", "ankle", "knee", "hip", "shoulder", "wrist")

#: Winter's (2009) segment fractions of the shanks and thighs (both legs): mass of the body
#: mass, length of the body height, CM from the distal joint and radius of gyration about the
#: CM, both of the segment length. The chain runs ankle -> knee -> hip, so each CM is measured
#: from the segment's lower end (0.567 l from the ankle, 0.567 l from the knee).
SHANK_FRACTIONS = {"mass": 0.093, "length": 0.246, "com": 0.567, "gyration": 0.302}
THIGH_FRACTIONS = {"mass": 0.200, "length": 0.245, "com": 0.567, "gyration": 0.323}


def knee_links(links4: dict, height: float = 1.77, mass: float = 60.0) -> dict:
    """Five-link parameters: ``links4``'s skis, torso and arms with its legs link replaced by
    shanks (link 2, ankle -> knee) and thighs (link 3, knee -> hip) from Winter's fractions of
    the body ``height`` [m] and ``mass`` [kg]. For the Table 3 jumper: shanks 5.58 kg,
    0.4354 m, b 0.2469 m, I 0.0965 kg m²; thighs 12.0 kg, 0.4337 m, b 0.2459 m, I 0.2354 kg m².
    """
    out = {"l1": links4["l1"], "b1": links4["b1"], "m1": links4["m1"], "I1": links4["I1"],
           "g": links4.get("g", 9.81)}
    for i, fr in ((2, SHANK_FRACTIONS), (3, THIGH_FRACTIONS)):
        length, m = fr["length"] * height, fr["mass"] * mass
        out.update({f"l{i}": length, f"b{i}": fr["com"] * length, f"m{i}": m,
                    f"I{i}": m * (fr["gyration"] * length) ** 2})
    for src, dst in ((3, 4), (4, 5)):
        for p in "lbmI":
            out[f"{p}{dst}"] = links4[f"{p}{src}"]
    return out


def straight_legs(links5: dict) -> dict:
    """The four-link parameters of a five-link jumper with the knee straight: shanks and thighs
    as one rigid legs link (mass sum, CM of the two, inertia by the parallel-axis theorem)."""
    m_s, m_t = links5["m2"], links5["m3"]
    c_s, c_t = links5["b2"], links5["l2"] + links5["b3"]          # from the ankle
    m = m_s + m_t
    c = (m_s * c_s + m_t * c_t) / m
    inertia = links5["I2"] + links5["I3"] + m_s * (c_s - c) ** 2 + m_t * (c_t - c) ** 2
    out = {"l1": links5["l1"], "b1": links5["b1"], "m1": links5["m1"], "I1": links5["I1"],
           "l2": links5["l2"] + links5["l3"], "b2": c, "m2": m, "I2": inertia,
           "g": links5.get("g", 9.81)}
    for src, dst in ((4, 3), (5, 4)):
        for p in "lbmI":
            out[f"{p}{dst}"] = links5[f"{p}{src}"]
    return out


# -- anthropometry -----------------------------------------------------------------------------
def links_from_anthropometry(height: float = 1.77, mass: float = 60.0,
                             equipment_mass: float = 12.5, ski_length: float = 2.57,
                             ski_mass: float = 7.0, g: float = 9.81) -> dict:
    """Link parameters from body height and mass (Winter 2009 / Dempster fractions).

    Body links, fractions of body mass ``mass`` and height ``height``:

    - legs (both thighs + shanks, no feet): mass 2 x (0.100 + 0.0465) = 0.293, length
      0.245 H + 0.246 H = 0.491 H; CM and centroidal inertia composed from the thigh and the
      shank (CM 0.433 of each segment from its proximal end, radii of gyration 0.323 and
      0.302 of segment length) by the parallel-axis theorem;
    - torso+head (trunk-head-neck): mass 0.578, length 0.288 H, CM 0.660 of the length from
      the hip, radius of gyration 0.503 of the length;
    - arms (both total arms): mass 0.100, length 0.332 H, CM 0.530 from the shoulder,
      radius of gyration 0.368 of the length;
    - feet: mass 0.029, lumped with the skis at the ankle.

    Link 1 (skis, boots, bindings, feet), a rule reverse-engineered from the default table: the
    skis are a uniform rod of ``ski_length`` and ``ski_mass`` (a pair of 1980s jumping skis,
    about 3.5 kg each); boots and bindings (``equipment_mass - ski_mass``) and the feet are a
    point mass at the ankle, which sits 0.43 ``ski_length`` from the rear tip (binding set back
    from the ski middle). For the defaults this gives l1 = 1.105, b1 = 1.194, I1 = 3.97
    (table: 1.105, 1.200, 3.97); every other entry reproduces the table to its rounding.
    """
    H, mb = float(height), float(mass)
    if min(H, mb, ski_length) <= 0 or equipment_mass < ski_mass or ski_mass <= 0:
        raise ValueError("need height, mass, ski_length > 0 and 0 < ski_mass <= equipment_mass")
    # legs: thigh (hip -> knee) + shank (knee -> ankle), both legs together
    l_th, l_sh = 0.245 * H, 0.246 * H
    m_th, m_sh = 2 * 0.100 * mb, 2 * 0.0465 * mb            # both legs
    c_th, c_sh = 0.433 * l_th, l_th + 0.433 * l_sh          # from the hip
    m2 = m_th + m_sh
    c2 = (m_th * c_th + m_sh * c_sh) / m2
    I2 = (m_th * (0.323 * l_th) ** 2 + m_sh * (0.302 * l_sh) ** 2
          + m_th * (c_th - c2) ** 2 + m_sh * (c_sh - c2) ** 2)
    l2 = l_th + l_sh
    b2 = l2 - c2                                             # chain runs ankle -> hip
    l3, m3 = 0.288 * H, 0.578 * mb
    b3, I3 = 0.660 * l3, m3 * (0.503 * l3) ** 2
    l4, m4 = 0.332 * H, 0.100 * mb
    b4, I4 = 0.530 * l4, m4 * (0.368 * l4) ** 2
    # skis + boots + feet
    m_feet = 0.029 * mb
    m_lump = equipment_mass - ski_mass + m_feet
    l1 = 0.43 * ski_length
    m1 = ski_mass + m_lump
    b1 = (ski_mass * 0.5 * ski_length + m_lump * l1) / m1
    I1 = (ski_mass * ski_length ** 2 / 12 + ski_mass * (0.5 * ski_length - b1) ** 2
          + m_lump * (l1 - b1) ** 2)
    return {"l1": l1, "l2": l2, "l3": l3, "l4": l4, "b1": b1, "b2": b2, "b3": b3, "b4": b4,
            "m1": m1, "m2": m2, "m3": m3, "m4": m4, "I1": I1, "I2": I2, "I3": I3, "I4": I4,
            "g": g}


def n_links_of(links) -> int:
    """4 (the four-link jumper) or 5 (with knees: the parameters hold ``l5``)."""
    return 5 if "l5" in links else 4


#: The Table 3 jumper with knees (docs/MODELLING.md).
DEFAULT_KNEE_LINKS = knee_links(DEFAULT_LINKS)


def _check_links(links) -> dict:
    keys = link_keys(n_links_of(links))
    missing = [k for k in keys if k not in links]
    if missing:
        raise KeyError(f"link parameters missing: {', '.join(missing)}")
    return {k: float(links[k]) for k in keys}


def _links_key(links) -> tuple:
    checked = _check_links(links)
    return tuple(checked.items())


_CHAINS: dict = {}


def jumper_chain(links) -> PlanarChain:
    """The four-link ``PlanarChain`` of a link-parameter dict (cached)."""
    key = _links_key(links)
    if key not in _CHAINS:
        p = dict(key)
        names = KNEE_LINK_NAMES if n_links_of(p) == 5 else LINK_NAMES
        _CHAINS[key] = PlanarChain(
            [Link(name, p[f"l{i}"], p[f"b{i}"], p[f"m{i}"], p[f"I{i}"])
             for i, name in enumerate(names, start=1)], g=p["g"])
    return _CHAINS[key]


def joint_signs(n_links: int) -> tuple:
    """Signs s_k of the relative joint angles r_k = s_k (th_{k+1} - th_k) along the chain: the
    four-link's (theta, sigma, phi) are (+, -, -), the five-link's (ankle th2 - th1, knee kappa,
    hip th3 - th4, shoulder phi) are (+, +, -, -)."""
    return (1, -1, -1) if n_links == 4 else (1, 1, -1, -1)


def _common_rotation(nq: int) -> np.ndarray:
    """``G`` with ``q'' = G [x'', y'', w]``: every link turning with one acceleration w."""
    G = np.zeros((nq, 3))
    G[0, 0] = G[1, 1] = 1.0
    G[2:, 2] = 1.0
    return G


def _rigid_torque_expr(chain: PlanarChain, q, qd, aero):
    """Torques making every link's angular acceleration equal (docs/MODELLING.md), by one
    nq x nq linear solve.

    With ``q'' = G z``, ``z = [x'', y'', w]`` (one angular acceleration for all links), the
    equations ``M G z - B T = Q_aero - bias`` determine ``z`` and ``T`` together.
    """
    M = chain.mass_matrix(q)
    b = chain.bias(q, qd)
    G = _common_rotation(chain.nq)
    A = ca.horzcat(ca.mtimes(M, G), -chain.torque_map)
    rhs = ca.vertcat(aero[0], aero[1], aero[2], ca.DM.zeros(chain.nq - 3)) - b
    return ca.solve(A, rhs)[3:]


def _posture_expr(chain: PlanarChain, q, qd, aero, rel_acc):
    """(q'', torques) when the relative angles' accelerations are prescribed (four-link:
    ``rel_acc = (theta'', sigma'', phi'')``; five-link: (th2 - th1, kappa, th3 - th4, phi)''):
    x'', y'', th1'' and the joint torques from one linear solve (the rigid-body maintenance
    torques are the case rel_acc = 0)."""
    M = chain.mass_matrix(q)
    b = chain.bias(q, qd)
    G = _common_rotation(chain.nq)
    # th_{k+1}'' = th_k'' + s_k r_k'' (four-link: th2'' = th1'' + theta'', th3'' = th2'' -
    # sigma'', th4'' = th3'' - phi'')
    h, acc = [0, 0, 0], 0
    for s_k, r_k in zip(joint_signs(chain.n), ca.vertsplit(ca.vec(rel_acc))):
        acc = acc + s_k * r_k
        h.append(acc)
    h = ca.vertcat(*h)
    A = ca.horzcat(ca.mtimes(M, G), -chain.torque_map)
    rhs = ca.vertcat(aero[0], aero[1], aero[2], ca.DM.zeros(chain.nq - 3)) - b - ca.mtimes(M, h)
    z = ca.solve(A, rhs)
    return ca.mtimes(G, z[:3]) + h, z[3:]


_FD_CACHE: dict = {}


def forward_dynamics(links) -> ca.Function:
    """``forward_dynamics(q[nq], qd[nq], aero[3] = (Fx, Fy, MB), torques[n-1]) -> qdd``
    (four-link torques (Ta, Th, Ts), five-link (Ta, Tk, Th, Ts))."""
    key = ("fd", _links_key(links))
    if key not in _FD_CACHE:
        chain = jumper_chain(links)
        q, qd = ca.SX.sym("q", chain.nq), ca.SX.sym("qd", chain.nq)
        aero, T = ca.SX.sym("aero", 3), ca.SX.sym("torques", chain.n - 1)
        Q = chain.generalized_forces(q, aero[:2], aero[2], T)
        qdd = ca.solve(chain.mass_matrix(q), Q - chain.bias(q, qd))
        _FD_CACHE[key] = ca.Function("forward_dynamics", [q, qd, aero, T], [qdd],
                                     ["q", "qd", "aero", "torques"], ["qdd"])
    return _FD_CACHE[key]


def rigid_torques(links) -> ca.Function:
    """``rigid_torques(q, qd, aero[3]) -> joint torques``: rigid-body maintenance torques."""
    key = ("rigid", _links_key(links))
    if key not in _FD_CACHE:
        chain = jumper_chain(links)
        q, qd = ca.SX.sym("q", chain.nq), ca.SX.sym("qd", chain.nq)
        aero = ca.SX.sym("aero", 3)
        _FD_CACHE[key] = ca.Function("rigid_torques", [q, qd, aero],
                                     [_rigid_torque_expr(chain, q, qd, aero)],
                                     ["q", "qd", "aero"], ["torques"])
    return _FD_CACHE[key]


# -- the jumper ----------------------------------------------------------------------------------
AERO_OUTPUTS = ("u_x", "u_y", "speed", "th0", "alpha", "theta", "sigma", "phi",
                "L", "D", "PM", "Fx", "Fy", "MB")
#: The five-link jumper's aerodynamic state also holds the knee flexion kappa.
KNEE_AERO_OUTPUTS = AERO_OUTPUTS + ("kappa",)


def posture_angles(q, links) -> tuple:
    """(theta, sigma, phi, kappa) [rad] of the jumper's coordinates (kappa None: four links).

    Four links (Hubbard et al. 1989, eq. 12): theta = th2 - th1, sigma = th2 - th3,
    phi = th3 - th4. Five links: the ankle -> hip line stands for the legs, at the angle
    ``leg = th2 + atan2(l3 sin kappa, l2 + l3 cos kappa)`` with the knee flexion
    ``kappa = th3 - th2``; theta = leg - th1, sigma = leg - th4, phi = th4 - th5. With the
    knee straight the line is the shank and both definitions agree."""
    if n_links_of(links) == 4:
        return q[3] - q[2], q[3] - q[4], q[4] - q[5], None
    kappa = q[4] - q[3]
    if is_symbolic(q):
        turn = ca.atan2(links["l3"] * ca.sin(kappa), links["l2"] + links["l3"] * ca.cos(kappa))
    else:
        turn = np.arctan2(links["l3"] * np.sin(kappa), links["l2"] + links["l3"] * np.cos(kappa))
    leg = q[3] + turn
    return leg - q[2], leg - q[5], q[5] - q[6], kappa


_JUMPER_CACHE: dict = {}


class Jumper:
    """Four- or five-link jumper = planar chain + aerodynamics + wind.

    The link parameters choose the chain: l1..l4 the four-link jumper of Hubbard et al. 1989
    (skis, legs, torso+head, arms), l1..l5 the five-link jumper with knees (skis, shanks,
    thighs, torso+head, arms; docs/MODELLING.md).

    ``wind`` is a constant ``(wx, wy)`` [m/s] or a :class:`WindField` (stations along x, see
    ``docs/WIND.md``); the aerodynamics use the CM velocity relative to the wind at the CM's x.
    Expression-building methods accept SX/MX (returning expressions) or numbers (returning
    numpy); numeric work goes through the cached ``casadi.Function``s in ``functions``.
    """

    def __init__(self, links=DEFAULT_LINKS, aero=None, wind=(0.0, 0.0),
                 ski_length: float = 2.57):
        self.links = _check_links(links)
        self.aero = Hubbard1989Aero() if aero is None else aero
        self.wind = wind if isinstance(wind, WindField) else WindField.constant(*wind)
        self.ski_length = float(ski_length)
        self.chain = jumper_chain(self.links)
        self.n_links = self.chain.n
        self.nq = self.chain.nq
        self.knee = self.n_links == 5
        self.point_names = KNEE_POINT_NAMES if self.knee else POINT_NAMES
        self.aero_outputs = KNEE_AERO_OUTPUTS if self.knee else AERO_OUTPUTS
        key = (_links_key(self.links), self.aero, self.wind, self.ski_length)
        if key not in _JUMPER_CACHE:
            _JUMPER_CACHE[key] = _build_functions(self)
        self.functions: dict = _JUMPER_CACHE[key]

    @property
    def total_mass(self) -> float:
        return self.chain.total_mass

    # -- expressions --------------------------------------------------------------------------
    def _aero_expr(self, q, qd, lift_factor=1.0, drag_factor=1.0, wind_values=None):
        ch = self.chain
        r_cm, v_cm = ch.com(q), ch.com_velocity(q, qd)
        w = self.wind.at(r_cm[0], wind_values)
        u = v_cm - (w if is_symbolic(w) else ca.DM(w))
        speed = ca.sqrt(ca.dot(u, u))
        th0 = -ca.atan2(u[1], u[0])
        alpha = q[2] + th0
        theta, sigma, phi, kappa = posture_angles(q, self.links)
        qdyn = 0.5 * self.aero.rho * speed ** 2
        if kappa is None:
            L, D, PM = self.aero.loads(alpha, theta, sigma, phi, qdyn)
        else:
            L, D, PM = self.aero.loads(alpha, theta, sigma, phi, qdyn, kappa=kappa)
        L, D = lift_factor * L, drag_factor * D
        e = u / speed
        # Lift is u rotated +90 deg, drag along -u (Hubbard et al. 1989, eqs. 10a, 10b).
        F = L * ca.vertcat(-e[1], e[0]) - D * e
        d = r_cm - ca.vertcat(q[0], q[1])
        MB = PM + d[0] * F[1] - d[1] * F[0]
        out = [u[0], u[1], speed, th0, alpha, theta, sigma, phi, L, D, PM, F[0], F[1], MB]
        return out if kappa is None else out + [kappa]

    def aero_state(self, q, qd) -> dict:
        """Relative wind, flight-path and posture angles and aerodynamic loads (docs/MODELLING.md).

        Keys: u (2-vector), speed, th0, alpha, theta, sigma, phi, L, D, PM, Fx, Fy, MB (and
        kappa for the five-link jumper).
        """
        vals = self._call("aero", q, qd)
        names = self.aero_outputs
        out = dict(zip(names, [vals[i] for i in range(len(names))]))
        out["u"] = (ca.vertcat(out["u_x"], out["u_y"]) if is_symbolic(q, qd)
                    else np.array([out["u_x"], out["u_y"]]))
        return out

    def aero_expressions(self, q, qd, lift_factor=1.0, drag_factor=1.0,
                         wind_values=None) -> dict:
        """Symbolic aero state (keys of ``AERO_OUTPUTS``) with lift and drag multiplied by
        factors that may be decision variables (calibration of the lift and drag scales);
        ``wind_values`` (e.g. an NLP constant) replaces the wind field's station values."""
        return dict(zip(self.aero_outputs, self._aero_expr(q, qd, lift_factor, drag_factor,
                                                           wind_values)))

    def with_wind(self, wind) -> "Jumper":
        """The same jumper in another wind (a ``WindField`` or a constant ``(wx, wy)``)."""
        return Jumper(self.links, aero=self.aero, wind=wind, ski_length=self.ski_length)

    def with_aero_factors(self, lift_factor: float, drag_factor: float) -> "Jumper":
        """The same jumper with the aerodynamic model's lift and drag scales multiplied."""
        scales = dict(lift_scale=self.aero.lift_scale * lift_factor,
                      drag_scale=self.aero.drag_scale * drag_factor)
        if dataclasses.is_dataclass(self.aero):
            aero = dataclasses.replace(self.aero, **scales)
        else:  # a TableAero: same grid, new scales
            aero = type(self.aero)(self.aero.axes, self.aero.values, rho=self.aero.rho,
                                   source=self.aero.source, **scales)
        return Jumper(self.links, aero=aero, wind=self.wind, ski_length=self.ski_length)

    def points(self, q) -> dict:
        """Named points: ski_tail (P0), ski_tip, ankle (P1), (knee), hip, shoulder, wrist."""
        P = self._call("points", q, raw=True)
        return {name: P[:, k] for k, name in enumerate(self.point_names)}

    def dynamics_residual(self, q, qd, qdd, torques):
        """``M q'' + bias - Q`` (zero on a trajectory): the implicit form for optimisers."""
        return self._call("residual", q, qd, qdd, torques)

    def qdd(self, q, qd, torques):
        """Explicit accelerations for given joint torques (Ta, Th, Ts; five links Ta, Tk, Th,
        Ts)."""
        return self._call("qdd", q, qd, torques)

    def rigid_torques(self, q, qd):
        """Rigid-body maintenance torques for the current state and aero loads."""
        return self._call("rigid_torques", q, qd)

    def _call(self, name, *args, raw=False):
        fun = self.functions[name]
        if is_symbolic(*args):
            return fun(*args)
        out = np.array(fun(*[np.asarray(a, dtype=float) for a in args]).full())
        if raw:
            return out
        return out[:, 0] if out.shape[1] == 1 else out

    def clearance_function(self, hill) -> ca.Function:
        """``q -> [y - h(x)]`` for the named points (cached per hill, shared by equal
        jumpers)."""
        cache = self.functions["clearance"]
        if hill not in cache:
            q = ca.SX.sym("q", self.nq)
            P = self.functions["points"](q)
            c = ca.vertcat(*[P[1, k] - hill.height(P[0, k])
                             for k in range(len(self.point_names))])
            cache[hill] = ca.Function("clearance", [q], [c], ["q"], ["c"])
        return cache[hill]


def _build_functions(jumper: Jumper) -> dict:
    ch = jumper.chain
    nq, nt = ch.nq, ch.n - 1
    q, qd, qdd = ca.SX.sym("q", nq), ca.SX.sym("qd", nq), ca.SX.sym("qdd", nq)
    T, dT = ca.SX.sym("torques", nt), ca.SX.sym("dT", nt)
    aero = jumper._aero_expr(q, qd)
    F_MB = ca.vertcat(aero[11], aero[12], aero[13])
    M, b = ch.mass_matrix(q), ch.bias(q, qd)
    Q = ch.generalized_forces(q, F_MB[:2], F_MB[2], T)
    P = ch.joint_points(q)
    th1 = q[2]
    tip = P[0] + jumper.ski_length * ca.vertcat(ca.cos(th1), ca.sin(th1))
    points = ca.horzcat(P[0], tip, *P[1:])
    fd = forward_dynamics(jumper.links)
    qdd_expr = fd(q, qd, F_MB, T)
    T_rigid = rigid_torques(jumper.links)(q, qd, F_MB)
    qdd_rigid = fd(q, qd, F_MB, T_rigid + dT)
    x = ca.vertcat(q, qd)
    rel_acc = ca.SX.sym("rel_acc", nt)
    qdd_posture, T_posture = _posture_expr(ch, q, qd, F_MB, rel_acc)
    fun = {
        "aero": ca.Function("aero_state", [q, qd], [ca.vertcat(*aero)], ["q", "qd"], ["aero"]),
        "points": ca.Function("points", [q], [points], ["q"], ["points"]),
        "residual": ca.Function("dynamics_residual", [q, qd, qdd, T], [ca.mtimes(M, qdd) + b - Q],
                                ["q", "qd", "qdd", "torques"], ["residual"]),
        "qdd": ca.Function("qdd", [q, qd, T], [qdd_expr], ["q", "qd", "torques"], ["qdd"]),
        "rigid_torques": ca.Function("rigid_torques", [q, qd], [T_rigid], ["q", "qd"],
                                     ["torques"]),
        # state derivatives for the integrator: absolute torques, or rigid + perturbation
        "rhs": ca.Function("rhs", [x, T], [ca.vertcat(qd, qdd_expr)], ["x", "torques"], ["xdot"]),
        "rhs_rigid": ca.Function("rhs_rigid", [x, dT], [ca.vertcat(qd, qdd_rigid)],
                                 ["x", "dT"], ["xdot"]),
        # prescribed posture: the relative angles' accelerations given, the torques follow
        "rhs_posture": ca.Function("rhs_posture", [x, rel_acc], [ca.vertcat(qd, qdd_posture)],
                                   ["x", "rel_acc"], ["xdot"]),
        "posture_torques": ca.Function("posture_torques", [x, rel_acc], [T_posture],
                                       ["x", "rel_acc"], ["torques"]),
        "outputs": ca.Function("outputs", [q, qd],
                               [ca.vertcat(ch.com(q), ch.com_velocity(q, qd), *aero,
                                           ch.angular_momentum_about_com(q, qd))],
                               ["q", "qd"], ["outputs"]),
        "clearance": weakref.WeakKeyDictionary(),     # hill -> Function, see clearance_function
    }
    return fun


# -- take-off ------------------------------------------------------------------------------------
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


# -- forward simulation --------------------------------------------------------------------------
@dataclass
class Flight:
    """Result of ``simulate_flight``: time histories (columns = samples) and touchdown data."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    alpha: np.ndarray
    th0: np.ndarray
    theta: np.ndarray
    sigma: np.ndarray
    phi: np.ndarray
    L: np.ndarray
    D: np.ndarray
    PM: np.ndarray
    Fx: np.ndarray
    Fy: np.ndarray
    MB: np.ndarray
    angular_momentum: np.ndarray
    torques: np.ndarray
    points: dict
    distance: float
    flight_time: float
    touch_point: str | None
    touchdown_x: float
    ski_angle_to_slope: float
    status: int
    message: str
    dense: Callable | None = field(default=None, repr=False)
    n_rhs: int = 0

    @property
    def success(self) -> bool:
        return self.touch_point is not None

    @property
    def speed(self) -> np.ndarray:
        return np.hypot(self.com_velocity[0], self.com_velocity[1])


_RIGID_DT, _RIGID_CHUNK = 0.02, 25
_RIGID_INTEGRATORS: dict = {}


def _rigid_integrators(jumper: Jumper, rtol: float, atol: float):
    """cvodes over one variable step and on a 0.02 s grid, of the rigid flight x' = f(x), and
    the (ode, options) to build one on any other grid."""
    rhs = jumper.functions["rhs_rigid"]
    key = (id(rhs), rtol, atol)     # the cached entry holds rhs itself, so the id is not reused
    if key not in _RIGID_INTEGRATORS or _RIGID_INTEGRATORS[key][0] is not rhs:
        x, dt = ca.SX.sym("x", 2 * jumper.nq), ca.SX.sym("dt")
        f = rhs(x, ca.DM.zeros(jumper.n_links - 1))
        opts = {"reltol": rtol, "abstol": atol, "max_num_steps": 100000}
        step = ca.integrator("rigid_step", "cvodes", {"x": x, "p": dt, "ode": dt * f}, 0.0, 1.0,
                             opts)
        # the flight is autonomous: one chunk of the grid, called again from where it ended
        chunk = ca.integrator("rigid_chunk", "cvodes", {"x": x, "ode": f}, 0.0,
                              _RIGID_DT * np.arange(1, _RIGID_CHUNK + 1), opts)
        _RIGID_INTEGRATORS[key] = (rhs, step, chunk, ({"x": x, "ode": f}, opts))
    return _RIGID_INTEGRATORS[key][1:]


def _rigid_states(jumper: Jumper, hill, takeoff: Takeoff, t_max: float, rtol: float,
                  atol: float):
    """The rigid flight (rigid-maintenance torques) to the first contact of any point with the
    hill: casadi's cvodes on a 0.02 s grid, the touchdown found by the secant method on the
    clearance of each point that went below between two grid times.

    Returns (t [s], states (2 nq, n), index of the touching point or None, status, message,
    dense): status 1 touchdown, 0 no touchdown before ``t_max``, -1 integration stopped; the
    last sample is the touchdown; ``dense(t)`` integrates from the grid sample before t."""
    step, chunk, (ode, opts) = _rigid_integrators(jumper, rtol, atol)
    dt = _RIGID_DT
    q0, qd0 = initial_state(jumper, takeoff)
    f_clear = jumper.clearance_function(hill)
    X = np.concatenate([q0, qd0])[:, None]
    nq = jumper.nq
    C = np.array(f_clear(X[:nq]).full())                   # (points, samples)
    below = np.zeros(0, dtype=int)
    stopped = None
    while below.size == 0 and (X.shape[1] - 1) * dt < t_max:
        try:
            Xn = np.array(chunk(x0=X[:, -1])["xf"])
        except RuntimeError:   # the integration stopped: keep what is there
            check_interrupt()  # unless it was Ctrl-C inside the integrator
            stopped = (X.shape[1] - 1) * dt
            break
        X = np.hstack([X, Xn])
        C = np.hstack([C, np.array(f_clear.map(Xn.shape[1])(Xn[:nq]).full())])
        below = np.flatnonzero((C < 0).any(axis=0))
    grid = dt * np.arange(X.shape[1])

    def dense_from(t_grid, X_grid):
        def dense(t):
            # one integration from the grid sample before the earliest time asked for, with
            # output at every time asked for (a step per time costs a cvodes start each)
            ts = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
            order = np.argsort(ts, kind="stable")
            k = int(np.clip(np.searchsorted(t_grid, ts[order[0]], side="right") - 1, 0,
                            t_grid.size - 1))
            grid_out = ca.integrator("rigid_dense", "cvodes", ode, 0.0,
                                     ts[order] - t_grid[k], opts)
            out = np.empty((X_grid.shape[0], ts.size))
            out[:, order] = np.array(grid_out(x0=X_grid[:, k])["xf"])
            return out[:, 0] if np.ndim(t) == 0 else out
        return dense

    if below.size == 0:
        keep = grid <= t_max
        grid, X = grid[keep], X[:, keep]
        if stopped is not None:
            message = f"the integration stopped at t = {stopped:.4f} s"
            return grid, X, None, -1, message, dense_from(grid, X)
        message = f"no touchdown before t_max = {t_max:g} s"
        return grid, X, None, 0, message, dense_from(grid, X)
    k = max(int(below[0]), 1)      # (a point already below the hill at take-off: first step)
    xa = X[:, k - 1]
    best = None
    for point in np.flatnonzero(C[:, k] < 0):
        # secant on the clearance of this point over [t_{k-1}, t_k]
        def clearance(tau, point=point):
            xt = np.array(step(x0=xa, p=tau)["xf"]).ravel()
            return float(f_clear(xt[:nq])[point]), xt
        a, b = 0.0, dt
        ca_, cb = float(C[point, k - 1]), float(C[point, k])
        for _ in range(60):
            tau = b - cb * (b - a) / (cb - ca_)
            if not a < tau < b:
                tau = 0.5 * (a + b)
            ct, _ = clearance(tau)
            if abs(ct) < 1e-12 or b - a < 1e-13:
                break
            if ct > 0:
                a, ca_ = tau, ct
            else:
                b, cb = tau, ct
        if best is None or tau < best[0]:
            best = (tau, point)
    tau, point = best
    _, x_td = clearance(tau, point)
    t = np.append(grid[:k], grid[k - 1] + tau)
    X = np.hstack([X[:, :k], x_td[:, None]])
    if t[-1] > t_max:      # the last chunk ran past t_max
        keep = t[:-1] <= t_max
        return (t[:-1][keep], X[:, :-1][:, keep], None, 0,
                f"no touchdown before t_max = {t_max:g} s", dense_from(t, X))
    name = jumper.point_names[point].replace('_', ' ')
    message = f"touchdown of the {name} at t = {t[-1]:.4f} s"
    return t, X, int(point), 1, message, dense_from(t, X)


def _flight(jumper: Jumper, hill, t_arr, X, torques, touch, t_td, status, message, dense,
            n_rhs=0) -> Flight:
    """A Flight from state samples (the last one the touchdown if ``touch`` is not None)."""
    fun = jumper.functions
    N = t_arr.size
    nq, names = jumper.nq, jumper.point_names
    Q, QD = X[:nq], X[nq:]
    outs = np.array(fun["outputs"].map(N)(Q, QD).full())
    named = {name: outs[4 + i] for i, name in enumerate(jumper.aero_outputs)}
    pts_all = np.array(fun["points"].map(N)(Q).full())      # 2 x (6 N)
    points = {name: pts_all[:, k::len(names)] for k, name in enumerate(names)}
    if touch is not None:
        x_td = X[:, -1]
        P_td = np.array(fun["points"](x_td[:nq]).full())
        x_ankle = float(P_td[0, names.index("ankle")])
        distance = float(hill.jump_distance(x_ankle))
        ski_angle = float(x_td[2] - math.atan(hill.slope(x_ankle)))
        touch_point = names[touch]
    else:
        x_ankle = distance = ski_angle = t_td = float("nan")
        touch_point = None
    return Flight(t=t_arr, q=Q, qd=QD, com=outs[0:2], com_velocity=outs[2:4],
                  alpha=named["alpha"], th0=named["th0"], theta=named["theta"],
                  sigma=named["sigma"], phi=named["phi"], L=named["L"], D=named["D"],
                  PM=named["PM"], Fx=named["Fx"], Fy=named["Fy"], MB=named["MB"],
                  angular_momentum=outs[4 + len(jumper.aero_outputs)], torques=torques,
                  points=points,
                  distance=distance, flight_time=float(t_td), touch_point=touch_point,
                  touchdown_x=x_ankle, ski_angle_to_slope=ski_angle, status=int(status),
                  message=message, dense=dense, n_rhs=n_rhs)


def simulate_flight(jumper: Jumper, hill, takeoff: Takeoff, torques=None, perturbation=None,
                    t_max: float = 10.0, rtol: float = 1e-12, atol: float = 1e-12,
                    max_step: float = 0.05, method: str = "DOP853",
                    t_eval: Sequence[float] | None = None, posture=None) -> Flight:
    """Integrate a flight from take-off to the first contact of any named point with the hill.

    Parameters
    ----------
    jumper, hill, takeoff
        The jumper, the hill profile and the take-off state.
    torques : callable, optional
        ``torques(t) -> (Ta, Th, Ts)`` [N m], absolute joint torques.
    perturbation : callable, optional
        ``perturbation(t) -> 3 values`` [N m] added to the rigid-body maintenance torques.
    posture : callable, optional
        ``posture(t, x) -> (theta'', sigma'', phi'')`` [rad/s²] prescribes the joints' motion
        instead (x the state ``[q, qd]``), the torques being what realises it.
    t_max : float
        Longest flight [s].
    rtol, atol : float
        Integrator tolerances.
    max_step, method : float, str
        scipy's ``solve_ivp`` step limit [s] and method, for flights with ``torques`` or a
        ``perturbation``.
    t_eval : sequence of float, optional
        Times [s] to sample (the touchdown is appended); default the integrator's own steps.

    Returns
    -------
    Flight
        Time histories and the touchdown: the distance is the arc length from F to the ankle's
        x at that instant (docs/MODELLING.md).

    Notes
    -----
    With none of ``torques``, ``perturbation`` and ``posture`` this is the rigid flight
    (rigid-maintenance torques): integrated by casadi's cvodes, the same integrator and
    touchdown search that give the optimal flight its initial guess
    (``jumper.guess.rigid_guess``). Otherwise
    scipy's ``solve_ivp`` integrates the Python callables, with a touchdown event ``y - h(x)``
    for each of the six points; points behind the edge (x < 0) are compared with the tangent
    continuation of the profile, far below the take-off table.
    """
    if sum(a is not None for a in (torques, perturbation, posture)) > 1:
        raise ValueError("give one of absolute torques, a perturbation of the rigid torques or "
                         "a posture")
    fun = jumper.functions
    if torques is None and perturbation is None and posture is None:
        t_arr, X, touch, status, message, dense = _rigid_states(jumper, hill, takeoff, t_max,
                                                                 rtol, atol)
        t_td = t_arr[-1] if touch is not None else float("nan")
        if t_eval is not None:
            t_end = t_td if touch is not None else t_arr[-1]
            ts = np.asarray(t_eval, dtype=float)
            ts = ts[(ts >= 0.0) & (ts <= t_end)]
            x_last = X[:, -1]
            X = dense(ts) if ts.size else np.zeros((2 * jumper.nq, 0))
            if touch is not None and (ts.size == 0 or ts[-1] < t_td):
                ts, X = np.append(ts, t_td), np.hstack([X, x_last[:, None]])
            t_arr = ts
        nq = jumper.nq
        tq = np.array(fun["rigid_torques"].map(t_arr.size)(X[:nq], X[nq:]).full())
        return _flight(jumper, hill, t_arr, X, tq, touch, t_td, status, message, dense)
    from scipy.integrate import (
        solve_ivp,  # here: its import costs ~0.6 s of every CLI run
    )
    q0, qd0 = initial_state(jumper, takeoff)
    x0 = np.concatenate([q0, qd0])
    n_calls = [0]
    if posture is not None:
        f_rhs = fun["rhs_posture"]
        control = None
    elif torques is None:
        f_rhs = fun["rhs_rigid"]

        def control(t):
            return np.asarray(perturbation(t), dtype=float)
    else:
        f_rhs = fun["rhs"]

        def control(t):
            return np.asarray(torques(t), dtype=float)

    def rhs(t, x):
        n_calls[0] += 1
        u = control(t) if posture is None else np.asarray(posture(t, x), dtype=float)
        return f_rhs(x, u).full().ravel()

    f_clear = jumper.clearance_function(hill)
    memo = {}

    def clearances(x):
        key = x[:jumper.nq].tobytes()
        if key not in memo:
            if len(memo) > 64:
                memo.clear()
            memo[key] = f_clear(x[:jumper.nq]).full().ravel()
        return memo[key]

    def make_event(k):
        def event(_t, x):
            return clearances(x)[k]
        event.terminal = True
        event.direction = -1
        return event

    events = [make_event(k) for k in range(len(jumper.point_names))]
    sol = solve_ivp(rhs, (0.0, t_max), x0, method=method, t_eval=t_eval, dense_output=True,
                    events=events, rtol=rtol, atol=atol, max_step=max_step)
    hits = [(te[0], k) for k, te in enumerate(sol.t_events) if len(te)]
    t_arr, X = sol.t, sol.y
    if hits:
        t_td, k_td = min(hits)
        x_td = sol.y_events[k_td][0]
        if t_arr.size == 0 or t_arr[-1] < t_td:
            t_arr = np.append(t_arr, t_td)
            X = np.hstack([X, x_td[:, None]])
        message = (f"touchdown of the {jumper.point_names[k_td].replace('_', ' ')} at "
                   f"t = {t_td:.4f} s")
    else:
        t_td, k_td = float("nan"), None
        message = sol.message if sol.status < 0 else f"no touchdown before t_max = {t_max:g} s"
    N = t_arr.size
    nt = jumper.n_links - 1
    Q, QD = X[:jumper.nq], X[jumper.nq:]
    if posture is not None:
        tq = np.column_stack([fun["posture_torques"](X[:, k], posture(t_arr[k], X[:, k])).full()
                              for k in range(N)]) if N else np.zeros((nt, 0))
    elif torques is None:
        tq = np.array(fun["rigid_torques"].map(N)(Q, QD).full())
        if perturbation is not None:
            tq = tq + np.column_stack([control(t) for t in t_arr])
    else:
        tq = np.column_stack([control(t) for t in t_arr]) if N else np.zeros((nt, 0))
    return _flight(jumper, hill, t_arr, X, tq, k_td, t_td, sol.status, message, sol.sol,
                   n_calls[0])
