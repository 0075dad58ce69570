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
import weakref

import casadi as ca
import numpy as np

from ski_ocp.environment.aero import Hubbard1989Aero
from ski_ocp.environment.wind import WindField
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
