r"""Index-3 multibody DAEs in an OCP statement: ``M q'' + Cq^T lam = Q``, ``C(q, t) = 0``.

A model hands over SX expressions in its own symbols ``q, qd, t, lam`` (and any extra
symbols such as a control force): the mass matrix ``M(q)``, the applied plus
quadratic-velocity forces ``Q(q, qd, t, lam, ...)`` (lam may enter, e.g. friction from a
normal constraint force) and the constraints ``C(q, t)``. :func:`add_multibody_dynamics`
declares the states ``q`` and ``v`` (= q' on the constraint manifold), the multipliers
``lam`` as algebraic variables, and writes the dynamics in one of two forms:

``'drift-free'`` (default) -- stabilised index-2 form of Gear, Gupta & Leimkuhler (1985)::

    q' = v + Cq^T gamma,      M v' + Cq^T lam = Q,      C(q, t) = 0,      Cq v + Ct = 0.

The position- and velocity-level constraints are collocation equations, so they hold to the
NLP tolerance at every collocation point, in particular at every mesh node; the extra
multiplier ``gamma`` is the velocity-correction slack of Posa, Kuindersma & Tedrake (2016,
their ``q' = v + J^T gamma``): it makes the over-determined set (constraints at two levels
plus the dynamics) square again and vanishes for the exact solution (it measures the
collocation error). Each point gives n + n + m + m equations for q', v', lam, gamma.
Requires a transcription whose points exclude tau = 0 (LGR / Radau IIA, which converges
for index-2 systems): with a point at the interval start the constraint rows of one interval
would repeat those of the previous interval's end.

``'baumgarte'`` -- index-1 form with the acceleration-level constraint and Baumgarte's
stabilisation (Baumgarte 1972)::

    q' = v,      M v' + Cq^T lam = Q,      Cq v' = Qd - 2 alpha C' - beta^2 C,

where ``Qd = -(Cq v)_q v - 2 Cq_t v - C_tt`` and ``C' = Cq v + Ct``. The drift is damped
but not removed: C and C' at the nodes are of the size of the collocation error.

Drift of both levels at every node (:func:`constraint_drift`) is reported for either form.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError

METHODS = ("drift-free", "baumgarte")


def acceleration_terms(C, q, qd, t):
    """``Cq``, ``Ct``, ``C' = Cq qd + Ct`` and ``Qd`` (with ``Cq q'' = Qd`` on ``C'' = 0``)."""
    Cq = ca.jacobian(C, q)
    Ct = ca.jacobian(C, t)
    Cdot = ca.mtimes(Cq, qd) + Ct
    # C'' = Cq q'' + d(Cdot)/dq qd + d(Cdot)/dt  (Cdot's q-derivative holds (Cq qd)_q and Cqt)
    Qd = -(ca.mtimes(ca.jacobian(Cdot, q), qd) + ca.jacobian(Cdot, t))
    return Cq, Ct, Cdot, Qd


@dataclass
class MultibodyDAE:
    """The pieces of a constrained multibody system, in the model's own symbols.

    ``Q`` is everything on the right of ``M q'' + Cq^T lam = Q`` (applied forces plus the
    quadratic-velocity vector); it may depend on ``lam`` and on ``extra`` symbols that the
    caller maps to OCP controls, parameters or constants.
    """
    q: ca.SX
    qd: ca.SX
    t: ca.SX
    lam: ca.SX
    M: ca.SX
    Q: ca.SX
    C: ca.SX
    names: list | None = None       # constraint names, for drift reports

    def __post_init__(self):
        self.n, self.m = self.q.numel(), self.C.numel()
        if self.lam.numel() != self.m:
            raise InputError(f"{self.lam.numel()} multipliers for {self.m} constraints",
                             field="lam")
        if self.M.shape != (self.n, self.n) or self.Q.numel() != self.n:
            raise InputError("M must be n x n and Q an n-vector", field="dynamics")
        self.Cq, self.Ct, self.Cdot, self.Qd = acceleration_terms(self.C, self.q, self.qd, self.t)
        self.names = list(self.names) if self.names else [f"C{k}" for k in range(self.m)]


@dataclass
class MultibodyVariables:
    """The OCP symbols of a multibody system and the map from model symbols to them."""
    q: ca.SX
    v: ca.SX
    lam: ca.SX
    gamma: ca.SX | None
    qdd: ca.SX                     # der(v)
    method: str
    dae: MultibodyDAE
    baumgarte: tuple | None
    _from: list = field(default_factory=list)
    _to: list = field(default_factory=list)

    def expr(self, e):
        """A model expression (in q, qd, t, lam and the extra symbols) in OCP symbols."""
        return ca.substitute([ca.SX(e)], [ca.vertcat(*self._from)], [ca.vertcat(*self._to)])[0]


def add_multibody_dynamics(ocp, dae: MultibodyDAE, method: str = "drift-free",
                           extra: dict | None = None, baumgarte: tuple = (10.0, 10.0),
                           q_scale=1.0, v_scale=1.0, lam_scale=1.0, gamma_scale=1e-3,
                           residual_scale=1.0, q_init=None, v_init=None,
                           names=("q", "v", "lam", "gamma")):
    """Declare states ``q, v``, algebraics ``lam`` (and ``gamma``) and the DAE rows in ``ocp``.

    ``extra`` maps further model symbols to OCP expressions (e.g. ``{F_sym: ocp_control}``);
    the model's ``t`` becomes ``ocp.time``. ``residual_scale`` divides the force-balance rows
    (N); the constraint rows are left in their own units (m, rad). Returns the
    :class:`MultibodyVariables`, whose ``expr`` rewrites further model expressions (outputs,
    path constraints, objectives) into OCP symbols.
    """
    if method not in METHODS:
        raise InputError(f"must be one of {METHODS}, got {method!r}", field="dae")
    n, m = dae.n, dae.m
    nq, nv, nl, ng = names
    q = ocp.state(nq, n, scale=q_scale, init=q_init, kind="position")
    v = ocp.state(nv, n, scale=v_scale, init=v_init, kind="velocity")
    lam = ocp.algebraic(nl, m, scale=lam_scale)
    gamma = ocp.algebraic(ng, m, scale=gamma_scale) if method == "drift-free" else None
    a = ocp.der(v)
    extra = dict(extra or {})
    src = [dae.q, dae.qd, dae.t, dae.lam] + list(extra)
    dst = [q, v, ocp.time, lam] + [ca.SX(x) for x in extra.values()]
    src_flat = [s for s in src]
    mv = MultibodyVariables(q, v, lam, gamma, a, method, dae,
                            tuple(baumgarte) if method == "baumgarte" else None,
                            src_flat, dst)
    M, Q, C, Cq = (mv.expr(x) for x in (dae.M, dae.Q, dae.C, dae.Cq))
    Cdot, Qd = mv.expr(dae.Cdot), mv.expr(dae.Qd)
    force_balance = ca.mtimes(M, a) + ca.mtimes(Cq.T, lam) - Q
    ocp.set_implicit(force_balance, scale=residual_scale)
    if method == "drift-free":
        ocp.set_der(q, v + ca.mtimes(Cq.T, gamma))
        ocp.set_implicit(C)
        ocp.set_implicit(Cdot)
    else:
        alpha, beta = baumgarte
        ocp.set_der(q, v)
        ocp.set_implicit(ca.mtimes(Cq, a) - Qd + 2 * alpha * Cdot + beta ** 2 * C)
    return mv


def set_index1_simulation(ocp, mv: MultibodyVariables, rates: dict | None = None) -> None:
    """Give ``ocp`` the index-1 form of its multibody system for re-integration (the
    accuracy checks, ``ocp/accuracy.py``): ``q' = v`` and
    ``[M, Cq^T - dQ/dlam; Cq, 0] [v'; lam] = [Q(lam = 0); Qd]``, solved numerically at each
    step (``OCP.set_simulation_rhs`` with a matrix); ``rates`` gives x' of every other state
    ({name: OCP expression}). ``Q`` must be linear in ``lam`` (friction from a normal
    constraint force is). The drift of this form is not stabilised: it serves intervals and
    short horizons, from states on the constraint manifold."""
    dae, rates = mv.dae, dict(rates or {})
    B = ca.jacobian(dae.Q, dae.lam)
    if ca.depends_on(B, dae.lam):
        raise InputError("the index-1 simulation needs forces linear in the multipliers",
                         field="dynamics")
    Q0 = ca.substitute(dae.Q, dae.lam, ca.SX.zeros(dae.m))
    M, G, Cq = (mv.expr(x) for x in (dae.M, dae.Cq.T - B, dae.Cq))
    Q0, Qd = mv.expr(Q0), mv.expr(dae.Qd)
    states = ocp.states
    nx = sum(v.size for v in states)
    n, m = dae.n, dae.m
    E = ca.SX.zeros(nx + m, nx + m)
    rhs = [None] * len(states)
    at = {}
    k = 0
    for i, var in enumerate(states):
        at[var.name] = k
        k += var.size
    iq, iv = (at[_name_of(states, sym)] for sym in (mv.q, mv.v))
    for i, var in enumerate(states):
        j = at[var.name]
        if j == iv:
            E[j:j + n, j:j + n] = M
            E[j:j + n, nx:] = G
            rhs[i] = Q0
        else:
            E[j:j + var.size, j:j + var.size] = ca.SX.eye(var.size)
            rhs[i] = mv.v if j == iq else ca.vec(ca.SX(rates[var.name]))
    E[nx:, iv:iv + n] = Cq
    ocp.set_simulation_rhs(ca.vertcat(*rhs, Qd), matrix=E)


def _name_of(states, symbol) -> str:
    for var in states:
        if var.symbol.numel() == symbol.numel() and ca.is_equal(var.symbol, symbol):
            return var.name
    raise InputError("not a state of this statement", field=str(symbol))


def check_transcription(method: str, transcription) -> None:
    """The drift-free rows need collocation points strictly inside (0, 1] (see module doc)."""
    if method == "drift-free" and np.any(np.asarray(transcription.points) <= 0.0):
        raise InputError(f"the drift-free DAE form needs a transcription without a point at the "
                         f"interval start (LGR); {transcription.name} has one: use dae: baumgarte",
                         field="transcription")


# --------------------------------------------------------------------------------------------
# evaluation on a solution

def _point_inputs(sol, mv: MultibodyVariables):
    """q, v, lam at every state point of the solution (t0 first), shapes (len(t), n|m)."""
    q = np.atleast_2d(sol.states[mv_name(sol, mv.q)])
    v = np.atleast_2d(sol.states[mv_name(sol, mv.v)])
    return sol.t, q, v


def mv_name(sol, symbol) -> str:
    for name, var in sol.nlp.ocp.variables.items():
        if var.symbol.numel() == symbol.numel() and ca.is_equal(var.symbol, symbol):
            return name
    raise InputError("not a variable of this solution", field=str(symbol))


@dataclass
class ConstraintDrift:
    """|C| and |C'| per constraint at the solution's points (rows: times)."""
    t: np.ndarray
    position: np.ndarray          # (len(t), m)
    velocity: np.ndarray
    node_index: np.ndarray        # rows that are mesh nodes (t0 included)
    names: list

    @property
    def max_position(self) -> float:
        return float(np.max(np.abs(self.position)))

    @property
    def max_velocity(self) -> float:
        return float(np.max(np.abs(self.velocity)))

    @property
    def max_position_at_nodes(self) -> float:
        return float(np.max(np.abs(self.position[self.node_index])))

    @property
    def max_velocity_at_nodes(self) -> float:
        return float(np.max(np.abs(self.velocity[self.node_index])))

    def worst(self) -> dict:
        """Largest position- and velocity-level drift per constraint name."""
        return {n: (float(np.max(np.abs(self.position[:, k]))),
                    float(np.max(np.abs(self.velocity[:, k]))))
                for k, n in enumerate(self.names)}

    def to_dict(self) -> dict:
        return {"max_position": self.max_position, "max_velocity": self.max_velocity,
                "max_position_at_nodes": self.max_position_at_nodes,
                "max_velocity_at_nodes": self.max_velocity_at_nodes}


def constraint_drift(sol, mv: MultibodyVariables) -> ConstraintDrift:
    """C(q, t) and Cq v + Ct at every state point (t0 and all collocation points)."""
    dae = mv.dae
    f = ca.Function("drift", [dae.q, dae.qd, dae.t], [dae.C, dae.Cdot])
    t, q, v = _point_inputs(sol, mv)
    out = f.map(t.size)(q.T, v.T, t[None, :])
    s = len(sol.transcription.state_points)
    nodes = np.concatenate([[0], np.arange(s, t.size, s)])
    return ConstraintDrift(t, np.array(out[0]).T, np.array(out[1]).T, nodes, dae.names)


def quadrature(sol, values) -> float:
    """Integral over [0, tf] of a quantity given at the solution's state points (t0 first).

    With LGR the state points are the collocation points and the interval's Radau weights
    integrate exactly what the transcription integrates (the Lagrange terms); otherwise the
    trapezoidal rule on the state points.
    """
    values = np.asarray(values, dtype=float).ravel()
    tr = sol.transcription
    if np.array_equal(tr.points, tr.state_points):
        s = len(tr.state_points)
        h = sol.final_time * sol.mesh.lengths
        per = values[1:].reshape(-1, s)
        return float(np.sum(h[:, None] * tr.weights[None, :] * per))
    return float(np.trapezoid(values, sol.t))


def cumulative_quadrature(sol, values) -> np.ndarray:
    """Running integral at the mesh nodes (t0 first), same rule as :func:`quadrature`."""
    values = np.asarray(values, dtype=float).ravel()
    tr = sol.transcription
    if np.array_equal(tr.points, tr.state_points):
        s = len(tr.state_points)
        h = sol.final_time * sol.mesh.lengths
        per = np.sum(h[:, None] * tr.weights[None, :] * values[1:].reshape(-1, s), axis=1)
        return np.concatenate([[0.0], np.cumsum(per)])
    s = len(tr.state_points)
    from scipy.integrate import cumulative_trapezoid
    full = cumulative_trapezoid(values, sol.t, initial=0.0)
    return full[np.concatenate([[0], np.arange(s, sol.t.size, s)])]
