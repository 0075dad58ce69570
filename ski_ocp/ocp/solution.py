"""The structured solution of a transcribed OCP: every variable by name, sampled at any time; a
:class:`~ski_ocp.ocp.trajectory.Trajectory` (the result contract every solution follows)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ski_ocp.ocp.collocation import Transcription
from ski_ocp.ocp.mesh import Mesh
from ski_ocp.ocp.trajectory import (  # noqa: F401  (re-exported: the result contract)
    PhaseInfo,
    Trajectory,
    bound_active,
    horizon_times,
)

# casadi's timing statistics of the NLP function evaluations
_STAT_KEYS = ("t_wall_nlp_f", "t_wall_nlp_g", "t_wall_nlp_grad_f", "t_wall_nlp_jac_g",
              "t_wall_nlp_hess_l", "t_wall_nlp_grad")

def by_name(vars_, matrix) -> dict:
    """Split the columns of ``matrix`` (rows = times) into named arrays."""
    out, off = {}, 0
    for v in vars_:
        block = matrix[:, off:off + v.size]
        out[v.name] = block[:, 0].copy() if v.size == 1 else block.copy()
        off += v.size
    return out


def _intervals_hit(k: np.ndarray) -> np.ndarray:
    """The intervals (indices >= 0) some time falls in, ascending: ``np.unique(k)``, counted
    instead (np.unique imports numpy.ma: 20-170 ms of a command's start on the 2-core machine)."""
    return np.flatnonzero(np.bincount(k))


@dataclass(eq=False, repr=False, kw_only=True)
class SolveOutcome:
    """What every solution of the engine keeps of its solve, one phase or many: how Ipopt
    ended (``status``, ``success``, ``iterations``), the objective and its terms by name, the
    worst constraint violation (scaled), the parameters by name, the timings [s] and messages;
    and for warm starts, sensitivities and accuracy checks the NLP, its multipliers and the
    values of the constants it was solved with (keyword fields)."""

    status: str
    success: bool
    iterations: int
    objective: float
    objective_terms: dict
    constraint_violation: float
    parameters: dict
    timings: dict
    messages: list = field(default_factory=list)
    _nlp: object = None
    _lam_x: np.ndarray = None
    _lam_g: np.ndarray = None
    _constants: np.ndarray = None

    @property
    def multipliers(self) -> dict:
        """The NLP's bound and constraint multipliers (``lam_x``, ``lam_g``), for warm starts."""
        return {"lam_x": self._lam_x, "lam_g": self._lam_g}

    @property
    def nlp(self):
        """The NLP this solution solves (None for a solution read from a file)."""
        return self._nlp

    @property
    def constant_values(self) -> np.ndarray:
        """The values of the OCP's constants this solution was solved with (in declaration
        order, flattened)."""
        return self._constants

    def failure_message(self) -> str:
        """One line saying why a solve failed: status, iterations, worst constraint violation."""
        return (f"solver did not converge: {self.status} after {self.iterations} iterations, "
                f"worst constraint violation {self.constraint_violation:.2e}")


@dataclass(eq=False, repr=False, kw_only=True)
class Solution(SolveOutcome):
    """An OCP solution, by name (a :class:`~ski_ocp.ocp.trajectory.Trajectory`). Arrays of
    states, controls and algebraics are aligned with ``t`` (all state points: t0, then each
    interval's state points); size-1 variables are 1-D arrays, larger ones (len(t), size). A
    control at an interval's end point is that interval's own value; an algebraic at t0 comes
    from the first interval's polynomial.

    Two solutions are equal only if they are the same object (their arrays are not compared);
    the repr is one line (status, iterations, objective, horizon, variables)."""

    t: np.ndarray
    states: dict
    controls: dict
    algebraics: dict
    final_time: float
    mesh: Mesh
    transcription: Transcription
    _blocks: dict = None
    _F: np.ndarray = None

    @classmethod
    def from_nlp(cls, nlp, res, stats, cval, build_s, solve_s):
        cn, sz, tr = nlp.canon, nlp.sizes, nlp.tr
        w = np.array(res["x"]).ravel()
        b = nlp.unpack(w)
        N, nx, nz = sz["N"], sz["nx"], sz["nz"]
        tf = b["tf"]
        # f at the points of every interval, for the transcription's dense output
        Fd = nlp.Fd.map(N)
        F = np.array(Fd(w[nlp.idx], nlp.mesh.starts[None, :], nlp.mesh.lengths[None, :],
                        nlp.ocp.final_time_bounds[0], cval))
        F = F.reshape(nx, N, sz["npt"]).transpose(1, 0, 2)     # (N, nx, npt)
        t = nlp.state_times(tf)
        X = np.vstack([b["x0"][None, :], b["Xc"].reshape(N * sz["s"], nx)])
        # controls in effect at each state point
        if sz["nu"]:
            if tr.controls == "constant":
                Uat = np.vstack([b["U"][:1], np.repeat(b["U"], sz["s"], axis=0)])
            else:
                sp = tr.state_points
                Uat = np.vstack([b["U"][:1]]
                                + [b["U"][k] + sp[:, None] * (b["U"][k + 1] - b["U"][k])
                                   for k in range(N)])
        else:
            Uat = np.zeros((t.size, 0))
        # algebraics at each state point from each interval's polynomial
        Zat = np.zeros((t.size, nz))
        if nz:
            Zat[0] = tr.interpolate_algebraic(b["Z"][0].T, [0.0])[0]
            for k in range(N):
                Zat[1 + k * sz["s"]:1 + (k + 1) * sz["s"]] = tr.interpolate_algebraic(
                    b["Z"][k].T, tr.state_points)
        g = np.array(res["g"]).ravel()
        viol_g = np.maximum(np.maximum(nlp.lbg - g, g - nlp.ubg), 0.0) * nlp.g_scale
        viol_w = np.maximum(np.maximum(nlp.lbw - w, w - nlp.ubw), 0.0) * nlp.w_scale
        violation = float(max(np.max(viol_g, initial=0.0), np.max(viol_w, initial=0.0)))
        if not np.isfinite(g).all():
            violation = float("inf")
        terms = np.array(nlp.terms_fun(w, cval)).ravel()
        evals = sum(float(stats.get(k, 0.0)) for k in _STAT_KEYS)
        timings = {"build_s": build_s, "solve_s": solve_s, "nlp_eval_s": evals,
                   "linear_algebra_s": max(solve_s - evals, 0.0)}
        params = by_name(cn.parameters, b["p"][None, :])
        params = {k: (float(v[0]) if np.ndim(v) == 1 else v[0]) for k, v in params.items()}
        status = str(stats.get("return_status", "unknown"))
        return cls(t=t, states=by_name(cn.states, X), controls=by_name(cn.controls, Uat),
                   algebraics=by_name(cn.algebraics, Zat), parameters=params, final_time=tf,
                   status=status, success=bool(stats.get("success", False)),
                   iterations=int(stats.get("iter_count", 0)),
                   objective=float(np.sum(terms)) if terms.size else 0.0,
                   objective_terms=dict(zip(nlp.term_names, map(float, terms))),
                   constraint_violation=violation, timings=timings, mesh=nlp.mesh,
                   transcription=tr, messages=list(nlp.messages), _nlp=nlp, _blocks=b, _F=F,
                   _lam_x=np.array(res["lam_x"]).ravel(), _lam_g=np.array(res["lam_g"]).ravel(),
                   _constants=cval)

    def __repr__(self) -> str:
        names = self.names
        shown = ", ".join(names[:8]) + (f", … ({len(names)} in all)" if len(names) > 8 else "")
        return (f"Solution(status={self.status!r}, success={self.success}, iterations="
                f"{self.iterations}, objective={self.objective:.6g}, final_time="
                f"{self.final_time:.6g} s, {self.t.size} points, variables: {shown})")

    @property
    def phases(self) -> list[PhaseInfo]:
        """The one phase of a single-phase solve: its statement's name, 0 .. ``final_time``,
        and where a free duration ended up against its bounds (the same record a multi-phase
        solution lists for each of its phases)."""
        if self._nlp is None:
            lo = hi = self.final_time
            free, name = False, "main"
        else:
            lo, hi, _ = self._nlp.ocp.final_time_bounds
            free, name = self._nlp.ocp.time_is_free, self._nlp.ocp.name
        return [PhaseInfo(name, 0.0, self.final_time, (lo, hi), free,
                          bound_active(self.final_time, lo, hi, free))]

    @property
    def names(self) -> list[str]:
        """The names :meth:`sample` knows: states, controls, algebraics, parameters."""
        return [*self.states, *self.controls, *self.algebraics, *self.parameters]

    # ---- dense output ---------------------------------------------------------------------
    def _role(self, name):
        var = self._nlp.ocp.variables.get(name)
        if var is None:  # the der(x) algebraics of implicit dynamics live in the canonical form
            var = next((v for v in self._nlp.canon.algebraics if v.name == name), None)
        if var is None:
            raise KeyError(f"no variable {name!r}; known: {', '.join(self.names)}")
        return var

    def _column(self, vars_, name):
        off = 0
        for v in vars_:
            if v.name == name:
                return slice(off, off + v.size)
            off += v.size
        raise KeyError(f"no variable {name!r}; known: {', '.join(self.names)}")

    def sample(self, name: str, t) -> np.ndarray:
        """Value of a state, control, algebraic or parameter at times ``t``, using the
        transcription's own interpolants (states: collocation polynomials; controls:
        piecewise constant or linear as transcribed; algebraics: polynomial through the points).

        Parameters
        ----------
        name : str
            A variable of :attr:`names`.
        t : float or array_like
            Times [s] in the horizon [0, ``final_time``].

        Returns
        -------
        numpy.ndarray
            ``(len(t),)`` for a scalar variable, ``(len(t), size)`` otherwise.

        Raises
        ------
        KeyError
            For an unknown name (the message lists the known ones), whatever the times.
        ValueError
            For a time outside the horizon (no extrapolation, no clamping) or not finite.
        """
        nlp, b, tr = self._nlp, self._blocks, self.transcription
        if name not in self.names or (nlp is None and name not in self.parameters):
            raise KeyError(f"no variable {name!r}; known: {', '.join(self.names)}")
        tf = self.final_time
        t = horizon_times(t, tf)
        if name in self.parameters:
            return np.full(t.shape, self.parameters[name])
        cn = nlp.canon
        var = self._role(name)
        xi = np.clip(t / tf, 0.0, 1.0)
        k = self.mesh.interval_of(xi)
        tau = (xi - self.mesh.starts[k]) / self.mesh.lengths[k]
        h = tf * self.mesh.lengths
        if var.role == "state":
            sl = self._column(cn.states, name)
            out = self._state_samples(t, k, tau, h).copy()
        elif var.role == "control":
            sl = self._column(cn.controls, name)
            U = b["U"]
            if tr.controls == "constant":
                out = U[k]
            else:
                out = U[k] + tau[:, None] * (U[k + 1] - U[k])
        else:
            sl = self._column(cn.algebraics, name)
            out = np.zeros((t.size, nlp.sizes["nz"]))
            for kk in _intervals_hit(k):
                m = k == kk
                out[m] = tr.interpolate_algebraic(b["Z"][kk].T, tau[m])
        out = out[:, sl]
        return out[:, 0] if var.size == 1 else out

    def _state_samples(self, t, k, tau, h) -> np.ndarray:
        """Every state at times ``t`` (in intervals ``k`` at ``tau``; ``h`` the interval
        lengths [s]), from the interpolants of the intervals. The last times asked are kept:
        a table samples each state at the same times, and each call interpolates them all."""
        key = t.tobytes()
        cached = getattr(self, "_sampled", None)
        if cached is not None and cached[0] == key:
            return cached[1]
        b, tr = self._blocks, self.transcription
        Xc = b["Xc"]                                   # (N, s, nx)
        starts = np.vstack([b["x0"][None, :], Xc[:-1, -1, :]])
        out = np.zeros((t.size, self._nlp.sizes["nx"]))
        for kk in _intervals_hit(k):
            m = k == kk
            out[m] = tr.interpolate_state(starts[kk], Xc[kk].T, self._F[kk], h[kk], tau[m])
        out.setflags(write=False)    # kept: each call gets a copy
        self._sampled = (key, out)
        return out

    # ---- what warm starts, sensitivities and accuracy checks read (and SolveOutcome's) -------
    @property
    def blocks(self) -> dict:
        """The NLP's unknowns by block: ``tf``, ``p`` (parameters), ``x0``, ``Xc`` (interval
        state points, (N, s, nx)), ``Z`` (algebraics) and ``U`` (control values per interval)."""
        return self._blocks

    @property
    def scaled_unknowns(self) -> np.ndarray:
        """The NLP's unknowns as Ipopt solved them (scaled; None for a solution read from a
        file)."""
        if self._nlp is None or self._blocks is None:
            return None
        b = self._blocks
        return np.asarray(self._nlp.pack(b["tf"], b["p"], b["x0"], b["Xc"], b["Z"],
                                         b["U"])).ravel()

    def to_dict(self) -> dict:
        """JSON-serialisable summary with the trajectories (lists, floats, strings)."""
        def arr(a):
            a = np.asarray(a, dtype=float)
            out = a.astype(object)
            out[~np.isfinite(a)] = None      # strict JSON has no NaN/inf
            return out.tolist()

        def clean(x):
            x = float(x)
            return x if np.isfinite(x) else None
        return {"status": self.status, "success": self.success, "iterations": self.iterations,
                "objective": clean(self.objective),
                "objective_terms": {k: clean(v) for k, v in self.objective_terms.items()},
                "constraint_violation": clean(self.constraint_violation),
                "final_time": clean(self.final_time),
                "timings": {k: float(v) for k, v in self.timings.items()},
                "transcription": self.transcription.describe(), "mesh": self.mesh.to_list(),
                "t": arr(self.t), "states": {k: arr(v) for k, v in self.states.items()},
                "controls": {k: arr(v) for k, v in self.controls.items()},
                "algebraics": {k: arr(v) for k, v in self.algebraics.items()},
                "parameters": {k: (clean(v) if np.ndim(v) == 0 else arr(v))
                               for k, v in self.parameters.items()},
                "messages": list(self.messages)}


