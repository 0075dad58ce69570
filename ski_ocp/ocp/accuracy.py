"""Accuracy checks: re-integration of every collocation interval with its own controls, and
of the whole horizon."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ski_ocp.errors import check_interrupt
from ski_ocp.ocp.solution import Solution, by_name

# cvodes for the accuracy checks: Adams with functional iteration first (at rtol 1e-10 its high
# orders take ~2.5x fewer steps than BDF + Newton on the jumper, defects equal to 2e-8), BDF
# where that fails (a stiff system)
_NONSTIFF = {"linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"}


# the integrators made for an NLP, by (rtol, atol, stiff): the interval check and the
# whole-horizon re-simulation of a solve share one, and a sweep's points the NLP's
_INTEGRATORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _interval_integrator(nlp, rtol: float, atol: float,
                         stiff: bool = True) -> tuple[ca.Function, str]:
    """casadi integrator over tau in [0, 1] of one interval (cvodes, or idas for a DAE) and
    its plugin's name; made once per NLP and tolerances."""
    made = _INTEGRATORS.setdefault(nlp, {})
    key = (float(rtol), float(atol), bool(stiff))
    if key not in made:
        made[key] = _make_interval_integrator(nlp, rtol, atol, stiff)
    return made[key]


def _make_interval_integrator(nlp, rtol: float, atol: float, stiff: bool):
    cn, tr, ocp = nlp.canon, nlp.tr, nlp.ocp
    nu, ncu = cn.nu, tr.n_control_values
    tau = ca.SX.sym("tau")
    Uv = ca.SX.sym("U", nu * ncu)
    ts, h = ca.SX.sym("t_start"), ca.SX.sym("h")
    U = [Uv[i * nu:(i + 1) * nu] for i in range(ncu)]
    u = U[0] if ncu == 1 else U[0] + tau * (U[1] - U[0])
    t = ts + h * tau
    par = ca.vertcat(Uv, cn.p, ts, h, cn.tf, cn.c)
    use_sim = ocp.simulation_rhs is not None and cn.nz > 0
    if cn.nz and not use_sim:
        f = ca.substitute([cn.f, cn.g], [ca.vertcat(cn.u, cn.t)], [ca.vertcat(u, t)])
        dae = {"x": cn.x, "z": cn.z, "p": par, "t": tau, "ode": h * f[0], "alg": f[1]}
        plugin = "idas"
    elif use_sim and getattr(ocp, "simulation_matrix", None) is not None:
        dae = _linearly_implicit_dae(cn, tr, ocp.simulation_matrix, ocp.simulation_rhs)
        plugin = "cvodes"
    else:
        rhs = ocp.simulation_rhs if use_sim else cn.f
        f = ca.substitute([rhs], [ca.vertcat(cn.u, cn.t)], [ca.vertcat(u, t)])[0]
        dae = {"x": cn.x, "p": par, "t": tau, "ode": h * f}
        plugin = "cvodes"
    opts = {"reltol": rtol, "abstol": atol, "max_num_steps": 100000}
    if plugin == "cvodes" and not stiff:
        opts.update(_NONSTIFF)
    return ca.integrator("interval", plugin, dae, 0.0, 1.0, opts), plugin


def _linearly_implicit_dae(cn, tr, matrix, rhs) -> dict:
    """The interval ODE of a simulation form ``E y = rhs``, x' = y[:nx] (``set_simulation_rhs``
    with a matrix), in the inputs of :func:`_interval_integrator`: E and rhs as one SX
    function, the system solved by LU at each evaluation (an MX graph)."""
    nu, ncu, nx = cn.nu, tr.n_control_values, cn.x.numel()
    terms = ca.Function("simulation_terms", [cn.x, cn.u, cn.p, cn.t, cn.tf, cn.c],
                        [matrix, rhs])
    x, tau = ca.MX.sym("x", nx), ca.MX.sym("tau")
    Uv, ts, h = ca.MX.sym("U", nu * ncu), ca.MX.sym("t_start"), ca.MX.sym("h")
    p, tf, c = ca.MX.sym("p", cn.p.numel()), ca.MX.sym("tf"), ca.MX.sym("c", cn.c.numel())
    u = Uv[:nu] if ncu == 1 else Uv[:nu] + tau * (Uv[nu:2 * nu] - Uv[:nu])
    E, r = terms(x, u, p, ts + h * tau, tf, c)
    y = ca.solve(E, r, "lapacklu")
    return {"x": x, "p": ca.vertcat(Uv, p, ts, h, tf, c), "t": tau, "ode": h * y[:nx]}


def _interval_inputs(sol: Solution):
    nlp, b = sol.nlp, sol.blocks
    sz, tr = nlp.sizes, nlp.tr
    N = sz["N"]
    if sz["nu"]:
        Uint = b["U"].T if tr.controls == "constant" else np.vstack([b["U"][:-1].T, b["U"][1:].T])
    else:
        Uint = np.zeros((0, N))
    tf = sol.final_time
    P = np.vstack([Uint, np.tile(b["p"][:, None], (1, N)), tf * nlp.mesh.starts[None, :],
                   tf * nlp.mesh.lengths[None, :], np.full((1, N), tf),
                   np.tile(sol.constant_values[:, None], (1, N))])
    return P


@dataclass
class IntervalDefects:
    """Largest |x_integrated - x_solution| at each interval end, per scalar state component."""

    per_interval: np.ndarray          # (N, n_components)
    component_names: list
    component_kinds: list
    integrator: str

    @property
    def max(self) -> float:
        return float(np.max(self.per_interval)) if self.per_interval.size else 0.0

    @property
    def max_by_state(self) -> dict:
        out = {}
        for name, col in zip(self.component_names, self.per_interval.T):
            base = name.split("[")[0]
            out[base] = max(out.get(base, 0.0), float(np.max(col)))
        return out

    @property
    def max_by_kind(self) -> dict:
        out = {}
        for kind, col in zip(self.component_kinds, self.per_interval.T):
            out[kind] = max(out.get(kind, 0.0), float(np.max(col)))
        return out

    @property
    def worst_interval(self) -> int:
        return int(np.argmax(np.max(self.per_interval, axis=1)))

    def to_dict(self) -> dict:
        return {"max": self.max, "max_by_state": self.max_by_state, "max_by_kind": self.max_by_kind,
                "worst_interval": self.worst_interval, "integrator": self.integrator}


def _components(cn):
    names, kinds = [], []
    for v in cn.states:
        for i in range(v.size):
            names.append(v.name if v.size == 1 else f"{v.name}[{i}]")
            kinds.append(v.kind or "state")
    return names, kinds


def interval_defects(sol: Solution, rtol: float = 1e-10, atol: float = 1e-12) -> IntervalDefects:
    """Re-integrate EVERY mesh interval from the solution's state at its start with the
    interval's own controls (cvodes; idas for a DAE, unless a simulation rhs is given) and
    compare with the solution's state at the interval end."""
    ends = reintegrated_interval_ends(sol, rtol, atol)
    names, kinds = _components(sol.nlp.canon)
    return IntervalDefects(np.abs(ends.integrated - ends.solution).T, names, kinds,
                           ends.integrator)


@dataclass
class IntervalEnds:
    """Each mesh interval's end state: the solution's, and the one its re-integration from the
    interval's start reaches (both (states, intervals), in the canonical state order)."""

    solution: np.ndarray
    integrated: np.ndarray
    integrator: str


def reintegrated_interval_ends(sol: Solution, rtol: float = 1e-10,
                               atol: float = 1e-12) -> IntervalEnds:
    """The re-integration of :func:`interval_defects`: every interval from the solution's
    state at its start with its own controls; failed intervals end at inf."""
    nlp, b = sol.nlp, sol.blocks
    N, nx = nlp.sizes["N"], nlp.sizes["nx"]
    Xc = b["Xc"]
    X_start = np.vstack([b["x0"][None, :], Xc[:-1, -1, :]]).T      # (nx, N)
    X_end = Xc[:, -1, :].T
    args = {"x0": X_start, "p": _interval_inputs(sol)}
    X_sim = None
    integ, plugin = _interval_integrator(nlp, rtol, atol, stiff=False)
    if plugin == "cvodes":
        try:
            X_sim = np.array(integ.map(N)(**args)["xf"])
        except RuntimeError:
            check_interrupt()  # Ctrl-C inside the integrator
            integ, plugin = _interval_integrator(nlp, rtol, atol)
    if plugin == "idas":
        args["z0"] = b["Z"][:, 0, :].T
    try:
        if X_sim is None:
            X_sim = np.array(integ.map(N)(**args)["xf"])
    except RuntimeError:
        check_interrupt()  # Ctrl-C inside the integrator
        # one interval's integration failed (e.g. an unconverged, wild iterate): integrate
        # interval by interval and report the failed ones as infinite defects
        X_sim = np.full((nx, N), np.inf)
        for k in range(N):
            one = {key: val[:, k] for key, val in args.items()}
            try:
                X_sim[:, k] = np.array(integ(**one)["xf"]).ravel()
            except RuntimeError:
                check_interrupt()  # Ctrl-C inside the integrator
                pass
    return IntervalEnds(X_end, X_sim, plugin)


@dataclass
class Resimulation:
    t: np.ndarray                  # mesh-node times
    states: dict                   # simulated states at the mesh nodes, by name
    deviation: dict                # max |simulated - solution| over the nodes, by state
    max_deviation: float


def resimulate(sol: Solution, rtol: float = 1e-10, atol: float = 1e-12) -> Resimulation:
    """Integrate the whole horizon from x(t0) with the solution's controls (open loop).
    Reported beside, never instead of, ``interval_defects``: unstable systems diverge."""
    nlp, b = sol.nlp, sol.blocks
    N = nlp.sizes["N"]
    P = _interval_inputs(sol)
    for stiff in (False, True):
        integ, plugin = _interval_integrator(nlp, rtol, atol, stiff=stiff)
        x = b["x0"].copy()
        X = [x]
        for k in range(N):
            args = {"x0": x, "p": P[:, k]}
            if plugin == "idas":
                args["z0"] = b["Z"][k, 0, :]
            try:
                x = np.array(integ(**args)["xf"]).ravel()
            except RuntimeError:
                check_interrupt()  # Ctrl-C inside the integrator
                x = np.full_like(x, np.nan)
            X.append(x)
        X = np.array(X)
        if plugin != "cvodes" or np.isfinite(X).all():
            break
    return _resimulation(sol, X)


def _resimulation(sol: Solution, X) -> "Resimulation":
    nlp, b = sol.nlp, sol.blocks
    X_sol = np.vstack([b["x0"][None, :], b["Xc"][:, -1, :]])
    dev = np.abs(X - X_sol)
    cn = nlp.canon
    t = sol.final_time * nlp.mesh.breakpoints
    dev_by = {k: float(np.nanmax(v)) if np.ndim(v) == 1 else float(np.nanmax(v))
              for k, v in by_name(cn.states, dev).items()}
    return Resimulation(t, by_name(cn.states, X), dev_by, float(np.nanmax(dev)))
