"""Optimal-control problem statement, independent of any transcription.

What is solved lives here; how it is solved (transcription, mesh, solver) lives in
``collocation.py``, ``mesh.py`` and ``nlp.py``. The statement reads like the mathematics::

    ocp = OCP()
    x = ocp.state("x", lb=-1, ub=2, kind="position")
    v = ocp.state("v", kind="velocity")
    u = ocp.control("u", lb=-10, ub=10)
    ocp.set_der(x, v)
    ocp.set_der(v, u)
    ocp.fixed_time(1.0)
    ocp.initial_state(x, 0.0); ocp.initial_state(v, 0.0)
    ocp.subject_to_final(x, 1.0, 1.0); ocp.subject_to_final(v, 0.0, 0.0)
    ocp.minimize_lagrange(u**2, name="effort")

Dynamics: ``set_der(x, rhs)`` gives x' = rhs explicitly; ``set_implicit(residual)`` adds rows of a
general residual F(x', x, z, u, p, t, tf) = 0, where ``ocp.der(x)`` is the symbol of x'. The
system must be square: rows of ``set_der`` plus rows of ``set_implicit`` = states + algebraics.
Internally every problem is brought to the semi-explicit form x' = f(x, z, u, p, t, tf),
0 = g(x, z, u, p, t, tf): a state without ``set_der`` gets an extra algebraic variable w = x'
(named ``der(x)``) that replaces the symbol ``der(x)`` in the residual, so all transcriptions
treat one form.

Time starts at t0 = 0; ``time`` is t and ``final_time`` is tf (a decision variable with
``free_time``). Initial and final constraints are written with the state symbols, meaning the
state at t0 or at tf. Path constraints hold at every collocation point after t0 (the initial
point is governed by the initial constraints, which is what a fixed take-off state needs).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError

INF = np.inf


@dataclass
class Variable:
    """A named block of decision variables of one role (state, control, algebraic, parameter)."""

    name: str
    role: str
    symbol: ca.SX
    lb: np.ndarray
    ub: np.ndarray
    scale: np.ndarray
    init: np.ndarray
    kind: str | None = None   # physical tag, e.g. 'position', 'angle', 'velocity'

    @property
    def size(self) -> int:
        return self.symbol.numel()


@dataclass
class Constraint:
    name: str
    expr: ca.SX
    lb: np.ndarray
    ub: np.ndarray
    scale: np.ndarray
    at_final: bool = True     # path constraints: also imposed at t = tf


@dataclass
class ObjectiveTerm:
    name: str
    expr: ca.SX
    kind: str        # 'mayer' or 'lagrange'


def values_vector(value, size: int, what: str) -> np.ndarray:
    """``value`` as ``size`` floats: a scalar repeated, else exactly ``size`` values
    (InputError naming ``what`` otherwise)."""
    arr = np.asarray(value, dtype=float).ravel()
    if arr.size == 1:
        arr = np.full(size, float(arr[0]))
    if arr.size != size:
        raise InputError(f"expected {size} values, got {arr.size}", field=what)
    return arr


def _as_sx(expr) -> ca.SX:
    if isinstance(expr, ca.SX):
        return expr
    return ca.SX(ca.DM(np.atleast_1d(np.asarray(expr, dtype=float))))


class OCP:
    """A continuous optimal-control problem on t in [0, tf]; ``name`` is what its solution
    calls its one phase (``Solution.phases``; a multi-phase problem names each phase itself)."""

    def __init__(self, name: str = "main"):
        if not isinstance(name, str) or not name:
            raise InputError("a statement needs a non-empty name", field="name")
        self.name = name
        self.variables: dict[str, Variable] = {}
        self.time = ca.SX.sym("t")
        self.final_time = ca.SX.sym("tf")
        self._tf_lb, self._tf_ub, self._tf_init = 1.0, 1.0, 1.0
        self._tf_free = False
        self._explicit: dict[str, ca.SX] = {}       # state name -> rhs
        self._implicit: list[tuple[ca.SX, np.ndarray]] = []  # (residual rows, scale)
        self._der_symbols: dict[str, ca.SX] = {}
        self.state_guesses: dict[str, ca.SX] = {}   # state name -> guess from the others
        self.path_constraints: list[Constraint] = []
        self.initial_constraints: list[Constraint] = []
        self.final_constraints: list[Constraint] = []
        self.objective_terms: list[ObjectiveTerm] = []
        self.constants: dict[str, tuple[ca.SX, np.ndarray]] = {}
        self.simulation_rhs: ca.SX | None = None
        self.simulation_matrix: ca.SX | None = None
        self.fixed_time(1.0)

    # --- variables -------------------------------------------------------------------------
    def _add(self, role, name, size, lb, ub, scale, init, kind=None) -> ca.SX:
        if not isinstance(name, str) or not name:
            raise InputError("a variable needs a non-empty name", field="name")
        if name in self.variables or name in self.constants:
            raise InputError(f"'{name}' is declared twice", field=name)
        if int(size) < 1:
            raise InputError("size must be at least 1", field=name)
        size = int(size)
        sym = ca.SX.sym(name, size)
        lb, ub = values_vector(lb, size, name + ".lb"), values_vector(ub, size, name + ".ub")
        scale = values_vector(scale, size, name + ".scale")
        if np.any(lb > ub):
            raise InputError(f"lower bound above upper bound ({lb} > {ub})", field=name)
        if np.any(scale <= 0) or not np.all(np.isfinite(scale)):
            raise InputError("scale must be positive and finite", field=name)
        if init is None:
            init = np.clip(np.zeros(size), lb, ub)
        init = values_vector(init, size, name + ".init")
        self.variables[name] = Variable(name, role, sym, lb, ub, scale, init, kind)
        return sym

    def state(self, name, size=1, lb=-INF, ub=INF, scale=1.0, init=None, kind=None) -> ca.SX:
        """Declare a differential state; ``kind`` tags it for accuracy reports ('angle', ...)."""
        return self._add("state", name, size, lb, ub, scale, init, kind)

    def control(self, name, size=1, lb=-INF, ub=INF, scale=1.0, init=None) -> ca.SX:
        return self._add("control", name, size, lb, ub, scale, init)

    def algebraic(self, name, size=1, lb=-INF, ub=INF, scale=1.0, init=None) -> ca.SX:
        return self._add("algebraic", name, size, lb, ub, scale, init)

    def parameter(self, name, size=1, lb=-INF, ub=INF, init=None, scale=1.0) -> ca.SX:
        """A static decision variable (e.g. take-off omega, an aerodynamic scale factor)."""
        return self._add("parameter", name, size, lb, ub, scale, init)

    def constant(self, name, size=1, value=0.0) -> ca.SX:
        """A fixed number that may change between solves without rebuilding the NLP (sweeps)."""
        if name in self.variables or name in self.constants:
            raise InputError(f"'{name}' is declared twice", field=name)
        sym = ca.SX.sym(name, int(size))
        self.constants[name] = (sym, values_vector(value, int(size), name))
        return sym

    def _by_role(self, role) -> list[Variable]:
        return [v for v in self.variables.values() if v.role == role]

    @property
    def states(self):
        return self._by_role("state")

    @property
    def controls(self):
        return self._by_role("control")

    @property
    def algebraics(self):
        return self._by_role("algebraic")

    @property
    def parameters(self):
        return self._by_role("parameter")

    def _find(self, symbol, role=None) -> Variable:
        for v in self.variables.values():
            if (role is None or v.role == role) and v.symbol.numel() == symbol.numel() \
                    and ca.is_equal(v.symbol, symbol):
                return v
        raise InputError("not a declared " + (role or "variable") + " symbol", field=str(symbol))

    # --- time ------------------------------------------------------------------------------
    def fixed_time(self, T: float):
        if not T > 0:
            raise InputError("the final time must be positive", field="final_time")
        self._tf_free = False
        self._tf_lb = self._tf_ub = self._tf_init = float(T)

    def free_time(self, lb: float, ub: float, init: float | None = None,
                  scale: float | None = None):
        if not (0 < lb <= ub):
            raise InputError("free final time needs 0 < lb <= ub", field="final_time")
        self._tf_free = True
        self._tf_lb, self._tf_ub = float(lb), float(ub)
        self._tf_init = float(init if init is not None
                              else 0.5 * (lb + ub) if np.isfinite(ub) else lb)
        self._tf_scale = float(scale) if scale else max(abs(self._tf_init), 1e-3)

    @property
    def time_is_free(self) -> bool:
        return self._tf_free

    @property
    def final_time_bounds(self):
        return self._tf_lb, self._tf_ub, self._tf_init

    @property
    def final_time_scale(self) -> float:
        return getattr(self, "_tf_scale", 1.0) if self._tf_free else 1.0

    # --- dynamics --------------------------------------------------------------------------
    def der(self, x) -> ca.SX:
        """The symbol of x' (for implicit residuals)."""
        var = self._find(x, "state")
        if var.name not in self._der_symbols:
            self._der_symbols[var.name] = ca.SX.sym(f"der({var.name})", var.size)
        return self._der_symbols[var.name]

    def set_der(self, x, rhs):
        var = self._find(x, "state")
        rhs = _as_sx(rhs)
        if rhs.numel() != var.size:
            raise InputError(f"rhs has {rhs.numel()} rows, the state {var.size}", field=var.name)
        if var.name in self._explicit:
            raise InputError("the derivative is set twice", field=var.name)
        self._explicit[var.name] = ca.vec(rhs)

    def set_implicit(self, residual, scale=1.0):
        """Add residual rows F(x', x, z, u, p, t, tf) = 0 (scaled by ``scale`` in the NLP)."""
        residual = ca.vec(_as_sx(residual))
        self._implicit.append((residual, values_vector(scale, residual.numel(), "implicit.scale")))

    def set_simulation_rhs(self, rhs: dict | ca.SX, matrix=None):
        """Explicit x' = f(x, u, p, t, tf) used only to re-integrate implicit problems.

        With ``matrix`` E(x, u, p, t, tf) (square, of ``rhs``'s length, at least as many rows
        as there are state components), x' is the first entries of the solution y of
        ``E y = rhs``, solved numerically at every evaluation (LU): the index-1 form of a
        constrained multibody system, ``[M, Cq^T; Cq, 0] [v'; lam] = [Q; Qd]``, whose
        symbolic inverse would be large (docs/MODELLING.md)."""
        if isinstance(rhs, dict):
            rhs = ca.vertcat(*[ca.vec(_as_sx(rhs[v.name])) for v in self.states])
        rhs = ca.vec(_as_sx(rhs))
        if matrix is not None:
            matrix = _as_sx(matrix)
            if matrix.shape != (rhs.numel(), rhs.numel()):
                raise InputError(f"the simulation matrix must be {rhs.numel()} x "
                                 f"{rhs.numel()}, got {matrix.shape}", field="simulation_rhs")
        self.simulation_rhs, self.simulation_matrix = rhs, matrix

    # --- constraints -----------------------------------------------------------------------
    def _constraint(self, expr, lb, ub, scale, name, where) -> Constraint:
        expr = ca.vec(_as_sx(expr))
        n = expr.numel()
        lb, ub = values_vector(lb, n, f"{where}.lb"), values_vector(ub, n, f"{where}.ub")
        if np.any(lb > ub):
            raise InputError("lower bound above upper bound", field=name or where)
        return Constraint(name or f"{where}{n}", expr, lb, ub,
                          values_vector(scale, n, f"{where}.scale"))

    def subject_to_path(self, expr, lb=-INF, ub=INF, scale=1.0, name=None, at_final=True):
        """lb <= expr(x, z, u, p, t, tf) <= ub at every collocation point after t0
        (``at_final=False``: except at t = tf itself, where the final constraints govern)."""
        con = self._constraint(expr, lb, ub, scale, name, "path")
        con.at_final = bool(at_final)
        self.path_constraints.append(con)

    def subject_to_initial(self, expr, lb=-INF, ub=INF, scale=1.0, name=None):
        """lb <= expr(x(t0), p, tf) <= ub."""
        self.initial_constraints.append(self._constraint(expr, lb, ub, scale, name, "initial"))

    def subject_to_final(self, expr, lb=-INF, ub=INF, scale=1.0, name=None):
        """lb <= expr(x(tf), p, tf) <= ub."""
        self.final_constraints.append(self._constraint(expr, lb, ub, scale, name, "final"))

    def guess_state_from(self, x, expr):
        """Where a guess does not give the state ``x``, guess it as ``expr`` of the other
        states (and the constants) at each time, e.g. an energy accumulator as the energy of
        the guessed motion."""
        var = self._find(x, "state")
        expr = _as_sx(expr)
        if expr.numel() != var.size:
            raise InputError(f"the guess of '{var.name}' has {expr.numel()} rows for "
                             f"{var.size}", field=var.name)
        self.state_guesses[var.name] = expr

    def initial_state(self, x, value):
        """x(t0) = value, where value may be an expression of the parameters."""
        var = self._find(x, "state")
        scale = var.scale
        self.subject_to_initial((x - _as_sx(value)), 0.0, 0.0, scale, name=f"initial {var.name}")

    # --- objective -------------------------------------------------------------------------
    def _objective(self, expr, name, kind):
        expr = _as_sx(expr)
        if expr.numel() != 1:
            raise InputError("an objective term must be scalar", field=name)
        if any(t.name == name for t in self.objective_terms):
            raise InputError("objective term named twice", field=name)
        self.objective_terms.append(ObjectiveTerm(name, expr, kind))

    def minimize_mayer(self, expr, name="mayer"):
        """Add expr(x(tf), p, tf) to the objective."""
        self._objective(expr, name, "mayer")

    def minimize_lagrange(self, integrand, name="lagrange"):
        """Add the integral over [0, tf] of integrand(x, z, u, p, t, tf)."""
        self._objective(integrand, name, "lagrange")

    # --- canonical form for transcriptions --------------------------------------------------
    def canonical(self) -> "CanonicalOCP":
        """The semi-explicit form x' = f, 0 = g, with all symbols stacked (see module doc)."""
        states = self.states
        if not states:
            raise InputError("the problem has no state")
        algebraics = list(self.algebraics)
        f_rows, subs_from, subs_to = [], [], []
        extra = []
        for v in states:
            if v.name in self._explicit:
                f_rows.append(self._explicit[v.name])
            else:
                w = ca.SX.sym(f"der({v.name})", v.size)
                extra.append(Variable(f"der({v.name})", "algebraic", w, np.full(v.size, -INF),
                                      np.full(v.size, INF), v.scale.copy(),
                                      np.zeros(v.size)))
                f_rows.append(w)
                if v.name in self._der_symbols:
                    subs_from.append(self._der_symbols[v.name])
                    subs_to.append(w)
        for v in states:
            if v.name in self._explicit and v.name in self._der_symbols:
                subs_from.append(self._der_symbols[v.name])
                subs_to.append(self._explicit[v.name])
        algebraics = algebraics + extra
        g_rows = [r for r, _ in self._implicit]
        g_scale = [s for _, s in self._implicit]
        n_g = sum(r.numel() for r in g_rows)
        n_z = sum(v.size for v in algebraics)
        if n_g != n_z:
            raise InputError(f"the dynamics are not square: {n_g} implicit residual rows for "
                             f"{n_z} algebraic unknowns (algebraics plus states without set_der)",
                             field="dynamics")
        g = ca.vertcat(*g_rows) if g_rows else ca.SX(0, 1)
        f = ca.vertcat(*f_rows)
        if subs_from:
            g = ca.substitute([g], [ca.vertcat(*subs_from)], [ca.vertcat(*subs_to)])[0]
            f = ca.substitute([f], [ca.vertcat(*subs_from)], [ca.vertcat(*subs_to)])[0]
        return CanonicalOCP(self, states, self.controls, algebraics, self.parameters, f, g,
                            np.concatenate(g_scale) if g_scale else np.zeros(0))


def _stack(vs) -> ca.SX:
    return ca.vertcat(*[v.symbol for v in vs]) if vs else ca.SX(0, 1)


def _cat(vs, attr) -> np.ndarray:
    return np.concatenate([getattr(v, attr) for v in vs]) if vs else np.zeros(0)


@dataclass
class CanonicalOCP:
    """Stacked symbols and expressions of the semi-explicit form, what transcriptions read."""

    ocp: OCP
    states: list
    controls: list
    algebraics: list
    parameters: list
    f: ca.SX
    g: ca.SX
    g_scale: np.ndarray
    x: ca.SX = field(init=False)
    z: ca.SX = field(init=False)
    u: ca.SX = field(init=False)
    p: ca.SX = field(init=False)
    c: ca.SX = field(init=False)

    def __post_init__(self):
        self.x, self.z = _stack(self.states), _stack(self.algebraics)
        self.u, self.p = _stack(self.controls), _stack(self.parameters)
        consts = list(self.ocp.constants.values())
        self.c = ca.vertcat(*[s for s, _ in consts]) if consts else ca.SX(0, 1)
        self.c_value = np.concatenate([v for _, v in consts]) if consts else np.zeros(0)
        self.t, self.tf = self.ocp.time, self.ocp.final_time
        ocp = self.ocp
        self.path = ocp.path_constraints
        self.path_expr = ca.vertcat(*[c.expr for c in self.path]) if self.path else ca.SX(0, 1)
        self.lagrange = [t for t in ocp.objective_terms if t.kind == "lagrange"]
        self.mayer = [t for t in ocp.objective_terms if t.kind == "mayer"]
        self.lagrange_expr = (ca.vertcat(*[t.expr for t in self.lagrange])
                              if self.lagrange else ca.SX(0, 1))

    def bounds(self, role, attr) -> np.ndarray:
        vs = {"state": self.states, "control": self.controls, "algebraic": self.algebraics,
              "parameter": self.parameters}[role]
        return _cat(vs, attr)

    @property
    def nx(self):
        return self.x.numel()

    @property
    def nz(self):
        return self.z.numel()

    @property
    def nu(self):
        return self.u.numel()

    @property
    def np_(self):
        return self.p.numel()

    def point_inputs(self):
        """Symbols every pointwise expression may use, in a fixed order."""
        return [self.x, self.z, self.u, self.p, self.t, self.tf, self.c]

    def check_boundary(self, exprs, where):
        allowed = ca.vertcat(self.x, self.p, self.tf, self.c)
        bad = ca.vertcat(self.z, self.u, self.t)
        for e in exprs:
            if bad.numel() and ca.depends_on(e, bad):
                raise InputError("boundary expressions may use states, parameters and tf only",
                                 field=where)
        return allowed
