"""A least-squares objective on states at mesh nodes, and parameter standard errors.

Fitting a model to data sampled at times t_j: with every t_j a mesh breakpoint, the state at
t_j is itself an unknown of the transcribed NLP (``x0`` or the last state point of the interval
ending there), so the normalised residuals ``r = (x(t_j) - y_j) / sigma`` are linear in the
unknowns. The term ``weight * sum r^2`` is added to the NLP's objective with its exact gradient
and its constant Hessian (see ``docs/MEASURED_FLIGHTS.md``).

Standard errors are Gauss-Newton estimates: the Hessian of ``sum r^2 + (objective rest)/weight``
with ``J^T J`` for the residual part, reduced on the null space of the equality and active
inequality constraints through the KKT matrix (one sparse factorisation, one solve per
parameter), assuming the data's standard deviations are the given sigmas.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.ocp.nlp import DEFAULT_IPOPT
from ski_ocp.ocp.solution import Solution

__all__ = ["NodeLeastSquares"]


class NodeLeastSquares:
    """``weight * sum_j sum_i ((x_i(t_j) - y_ji) / sigma_i)^2`` added to a transcribed NLP.

    Parameters
    ----------
    nlp : CollocationNLP
        Transcribed on a mesh whose breakpoints include every sample time; fixed final time.
    states : sequence of str
        Names of the (scalar) states measured, one per data column.
    times : array (n,)
        Sample times [time unit of the OCP], each a mesh breakpoint.
    data : array (n, k)
        Measured values, NaN where a value is missing.
    sigma : array (k,)
        Standard deviation of each column (units of the column).
    weight : float
        Multiplier of the sum (``1/m``, m the number of values, gives a mean).
    """

    def __init__(self, nlp, states, times, data, sigma, weight: float = 1.0):
        ocp = nlp.ocp
        if ocp.time_is_free:
            raise InputError("sample-time residuals need a fixed final time", field="times")
        tf = ocp.final_time_bounds[0]
        times = np.asarray(times, dtype=float).ravel()
        data = np.asarray(data, dtype=float).reshape(times.size, -1)
        sigma = np.asarray(sigma, dtype=float).ravel()
        if data.shape[1] != len(states) or sigma.size != len(states):
            raise InputError("one data column and one sigma per state", field="states")
        if np.any(sigma <= 0):
            raise InputError("standard deviations must be positive", field="sigma")
        node = self._node_indices(nlp, times, tf)
        offsets = self._state_offsets(nlp, states)
        sl, nx, s = nlp.slices, nlp.sizes["nx"], nlp.sizes["s"]
        start = np.where(node == 0, sl["x0"].start,
                         sl["Xc"].start + (node - 1) * nx * s + (s - 1) * nx)
        idx = start[:, None] + offsets[None, :]
        keep = np.isfinite(data)
        self.nlp, self.states, self.times = nlp, tuple(states), times
        self.data, self.sigma, self.weight = data, sigma, float(weight)
        self.index = idx[keep]
        # r = a * w[index] - b in the NLP's scaled unknowns w
        self.a = (nlp.w_scale[self.index] / np.broadcast_to(sigma, data.shape)[keep])
        self.b = (data / sigma[None, :])[keep]
        self._keep = keep
        self._solvers: dict = {}

    @staticmethod
    def _node_indices(nlp, times, tf):
        nodes = tf * nlp.mesh.breakpoints
        j = np.searchsorted(nodes, times)
        j = np.clip(j, 0, nodes.size - 1)
        jm = np.clip(j - 1, 0, nodes.size - 1)
        j = np.where(np.abs(nodes[jm] - times) < np.abs(nodes[j] - times), jm, j)
        off = np.abs(nodes[j] - times)
        if np.any(off > 1e-9 * max(tf, 1.0)):
            bad = times[int(np.argmax(off))]
            raise InputError(f"sample time {bad:g} is not a mesh breakpoint", field="times")
        return j

    @staticmethod
    def _state_offsets(nlp, states):
        offsets, off = {}, 0
        for v in nlp.canon.states:
            for i in range(v.size):
                offsets[v.name if v.size == 1 else f"{v.name}[{i}]"] = off + i
            off += v.size
        missing = [n for n in states if n not in offsets]
        if missing:
            raise InputError(f"not a scalar state: {missing[0]}", field="states")
        return np.array([offsets[n] for n in states], dtype=int)

    @property
    def count(self) -> int:
        """Number of measured values m."""
        return int(self.b.size)

    # ---- the NLP with the extra term ----------------------------------------------------
    def _problem(self):
        nlp = self.nlp
        base = nlp.symbolic
        W, C = base["x"], base["p"]
        a, b, idx, wt = self.a, self.b, self.index, self.weight
        r = ca.DM(a) * W[idx.tolist()] - ca.DM(b)
        f_ls = wt * ca.sumsqr(r)
        f = base["f"] + f_ls
        opts = {}
        derivs = nlp.derivative_functions
        if derivs:
            import scipy.sparse as sp
            nw, m = nlp.nw, idx.size
            S = ca.DM(sp.csc_matrix((a, (idx, np.arange(m))), shape=(nw, m)))
            _, g0 = derivs["grad_f"](W, C)
            opts["grad_f"] = ca.Function("ls_grad_f", [W, C], [f, g0 + 2.0 * wt * ca.mtimes(S, r)],
                                         ["x", "p"], ["f", "grad"])
            sig = type(W).sym("lam_f")
            lam = type(W).sym("lam_g", nlp.ng)
            Hd = ca.DM(sp.csc_matrix((2.0 * wt * a ** 2, (idx, idx)), shape=(nw, nw)))
            opts["hess_lag"] = ca.Function("ls_hess_l", [W, C, sig, lam],
                                           [derivs["hess_lag"](W, C, sig, lam) + sig * Hd],
                                           ["x", "p", "lam_f", "lam_g"], ["hess"])
            opts["jac_g"] = derivs["jac_g"]
        problem = {"x": W, "p": C, "f": f, "g": base["g"]}
        return problem, opts, ca.Function("ls_residuals", [W], [r])

    def solve(self, guess=None, solver_options: dict | None = None) -> Solution:
        """Solve the NLP with the least-squares term (Ipopt); ``guess`` as for
        ``CollocationNLP.solve``. The Solution's objective includes the term."""
        nlp = self.nlp
        t0 = time.perf_counter()
        ipopt = dict(DEFAULT_IPOPT)
        ipopt.update(solver_options or {})
        key = tuple(sorted((k, repr(v)) for k, v in ipopt.items()))
        if key not in self._solvers:
            problem, derivs, self._residual_fun = self._problem()
            opts = {"ipopt": ipopt, "print_time": False, "error_on_fail": False,
                    "calc_lam_p": False}
            opts.update(derivs)
            self._solvers[key] = ca.nlpsol("least_squares", "ipopt", problem, opts)
        solver = self._solvers[key]
        w0, _ = nlp.initial_guess(guess)
        cval = nlp.canon.c_value.copy()
        build_s = time.perf_counter() - t0
        t1 = time.perf_counter()
        res = solver(x0=w0, lbx=nlp.lbw, ubx=nlp.ubw, lbg=nlp.lbg, ubg=nlp.ubg, p=cval)
        stats = solver.stats()
        return Solution.from_nlp(nlp, res, stats, cval, build_s=nlp.build_s + build_s,
                                 solve_s=time.perf_counter() - t1)

    def residuals(self, solution: Solution) -> np.ndarray:
        """Normalised residuals (n, k) = (model - data) / sigma at the sample times (NaN where
        no value was measured)."""
        w = self._scaled_unknowns(solution)
        out = np.full(self.data.shape, np.nan)
        out[self._keep] = self.a * w[self.index] - self.b
        return out

    def _scaled_unknowns(self, solution):
        b = solution.blocks
        return self.nlp.pack(b["tf"], b["p"], b["x0"], b["Xc"], b["Z"], b["U"])

    # ---- standard errors ------------------------------------------------------------------
    def parameter_std_errors(self, solution: Solution, active_tol: float = 1e-8) -> dict:
        """Gauss-Newton standard errors of the OCP's parameters by name (physical units).

        The Hessian of ``sum r^2 + (other objective terms)/weight`` with ``J^T J`` for the
        residuals, reduced on the null space of the equality constraints, the inequality
        constraints whose multipliers exceed ``active_tol`` and the active bounds: the
        parameters' block of the inverse KKT matrix, as the inverse of a Schur complement
        (one sparse LU of the KKT matrix without the parameters, one solve per parameter).
        """
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla

        nlp = self.nlp
        w = self._scaled_unknowns(solution)
        lam_x, lam_g = solution.multipliers["lam_x"], solution.multipliers["lam_g"]
        cval = solution.constant_values
        base = nlp.symbolic
        derivs = nlp.derivative_functions
        if derivs:
            jac = derivs["jac_g"](w, cval)[1]
            hess = derivs["hess_lag"](w, cval, 1.0, np.zeros(nlp.ng))
        else:
            W, C = base["x"], base["p"]
            jac = ca.Function("j", [W, C], [ca.jacobian(base["g"], W)])(w, cval)
            hess = ca.Function("h", [W, C], [ca.triu(ca.hessian(base["f"], W)[0])])(w, cval)
        Jg = sp.csc_matrix(jac.sparse())
        Hf = sp.csc_matrix(hess.sparse())
        Hf = Hf + sp.triu(Hf, 1).T
        nw = nlp.nw
        eq = np.flatnonzero(np.isclose(nlp.lbg, nlp.ubg) | (np.abs(lam_g) > active_tol))
        act = np.flatnonzero(np.abs(lam_x) > active_tol)
        A = sp.vstack([Jg[eq], sp.csr_matrix((np.ones(act.size), (np.arange(act.size), act)),
                                             shape=(act.size, nw))]).tocsc()
        JtJ = sp.csc_matrix((self.a ** 2, (self.index, self.index)), shape=(nw, nw))
        H = JtJ + Hf / (2.0 * self.weight)
        K = sp.bmat([[H, A.T], [A, None]]).tocsc()
        p_idx = np.arange(nw)[nlp.slices["p"]]
        # The parameters couple every interval (dense columns, ruinous fill for a sparse LU:
        # ~25-100 s measured on an 11k-unknown tracking problem): factorise the KKT matrix
        # without them (banded, fast) and take their block of the inverse as the inverse of
        # the Schur complement S = K_pp - K_pr K_rr^-1 K_rp.
        rest = np.setdiff1d(np.arange(K.shape[0]), p_idx)
        K_rr = K[rest][:, rest].tocsc()
        K_rp = K[rest][:, p_idx].toarray()
        K_pp = K[p_idx][:, p_idx].toarray()
        lu = spla.splu(K_rr)
        S = K_pp - K_rp.T @ lu.solve(K_rp)
        X = np.linalg.inv(S)
        var = np.abs(np.diag(X))
        se = np.sqrt(var) * nlp.w_scale[p_idx]
        out, off = {}, 0
        for v in nlp.canon.parameters:
            out[v.name] = se[off:off + v.size] if v.size > 1 else float(se[off])
            off += v.size
        return out
