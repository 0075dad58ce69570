"""Path-following along NLP constants: a predictor from the KKT sensitivities, a corrector
from the prediction, step control (see docs/CONTINUATION.md).

A sweep point differs from its neighbour only in constants c of one built NLP (take-off
velocity, wind, ...). The converged neighbour (w, lam) is a KKT point; differentiating the KKT
equations of its active set gives the tangent d(w, lam)/dc (:func:`kkt_tangent`), so the
*predictor* is  (w, lam) + tangent · Δc  (first order; the secant through the last two points
where the tangent cannot be computed). The *corrector* is Ipopt started from the predicted
primal-dual point with the barrier parameter and the bound pushes at the optimum's order
(``WARM_IPOPT``). *Step control*: a corrector that fails or needs many iterations means the
step crossed too much (typically a change of active set); the step is halved and the path
followed through intermediate points, which the record lists. A cold solve is left to the
caller (it knows the sport's cold guess).
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ski_ocp.ocp.solution import Solution

__all__ = ["PrimalDual", "ActiveSet", "Continuation", "StepRecord", "kkt_tangent",
           "active_set_of", "WARM_IPOPT", "POLISH_FACTOR"]

# Ipopt from a predicted primal-dual point: start the barrier where the prediction is (mu_init
# 1e-9, the optimum's own order) and push nothing off its bounds, so the predicted active
# constraints stay active. Measured on hubbard1989-optimal at vx + 0.5 m/s: 17 iterations from
# the prediction, 18 from the neighbour's primal point with mu_init 1e-6.
WARM_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-9,
              "warm_start_bound_push": 1e-9, "warm_start_bound_frac": 1e-9,
              "warm_start_mult_bound_push": 1e-9, "warm_start_slack_bound_push": 1e-9,
              "warm_start_slack_bound_frac": 1e-9}


# the tolerance a sweep point is corrected to (:meth:`Continuation.polish`), relative to the
# problem's: measured on hubbard1989-optimal at vx 23 (tol 1e-8), distances of a cold and a
# continued solve polished to 1e-10 agree to 1e-9 m, 1e-12 moves them by another 1e-9 m
POLISH_FACTOR = 1e-2


@dataclass
class PrimalDual:
    """A primal-dual point of a CollocationNLP: scaled unknowns ``w``, bound multipliers
    ``lam_x``, constraint multipliers ``lam_g`` (casadi's sign convention: positive at an upper
    bound, negative at a lower one) at the constants ``c``."""
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    c: np.ndarray

    @classmethod
    def of(cls, sol: Solution) -> "PrimalDual":
        nlp, b = sol.nlp, sol.blocks
        w = np.asarray(nlp.pack(b["tf"], b["p"], b["x0"], b["Xc"], b["Z"], b["U"])).ravel()
        m = sol.multipliers
        return cls(w, np.array(m["lam_x"], dtype=float), np.array(m["lam_g"], dtype=float),
                   np.array(sol.constant_values, dtype=float))

    def distance(self, other: "PrimalDual") -> float:
        """Largest difference of the scaled unknowns (the unknowns are scaled to order one)."""
        return float(np.max(np.abs(self.w - other.w), initial=0.0))


@dataclass(frozen=True)
class ActiveSet:
    """Which rows and bounds hold with equality: ``rows_side``/``vars_side`` are -1 (lower
    bound), +1 (upper bound), 0 (inactive), 2 (an equality row or a fixed variable)."""
    rows_side: np.ndarray
    vars_side: np.ndarray

    def same_as(self, other: "ActiveSet") -> bool:
        return bool(np.array_equal(self.rows_side, other.rows_side)
                    and np.array_equal(self.vars_side, other.vars_side))

    def changes(self, other: "ActiveSet") -> int:
        return int(np.sum(self.rows_side != other.rows_side)
                   + np.sum(self.vars_side != other.vars_side))


def active_set_of(nlp, lam_x, lam_g, tol: float = 1e-6) -> ActiveSet:
    """The active set read from multipliers: |multiplier| > ``tol`` (casadi's signs say which
    bound); equality rows and fixed variables always."""
    rows = np.where(lam_g > tol, 1, np.where(lam_g < -tol, -1, 0))
    rows[nlp.lbg == nlp.ubg] = 2
    var = np.where(lam_x > tol, 1, np.where(lam_x < -tol, -1, 0))
    var[nlp.lbw == nlp.ubw] = 2
    # a side whose bound is infinite cannot be active (a multiplier of noise)
    rows[(rows == 1) & ~np.isfinite(nlp.ubg)] = 0
    rows[(rows == -1) & ~np.isfinite(nlp.lbg)] = 0
    var[(var == 1) & ~np.isfinite(nlp.ubw)] = 0
    var[(var == -1) & ~np.isfinite(nlp.lbw)] = 0
    return ActiveSet(rows, var)


def _to_scipy(M) -> sp.csc_matrix:
    M = ca.DM(M)
    r, c = M.sparsity().get_triplet()
    return sp.csc_matrix((np.array(M.nonzeros()), (r, c)), shape=M.shape)


class _KKT:
    """The NLP's KKT functions evaluated numerically (one instance per CollocationNLP)."""

    def __init__(self, nlp, funs):
        self.nlp = nlp
        self.funs = funs
        W, C, g = nlp.symbolic["x"], nlp.symbolic["p"], nlp.symbolic["g"]
        f = nlp.symbolic["f"]
        lam = type(W).sym("lam", nlp.ng)
        dc = type(W).sym("dc", C.numel())
        symbolic = nlp.derivative_functions   # compiled functions have no derivatives
        if symbolic:
            grad = symbolic["grad_f"](W, C)[1]
            jac = symbolic["jac_g"](W, C)[1]
            grad_l = grad + ca.mtimes(jac.T, lam)
        else:
            grad_l = ca.gradient(f + ca.dot(lam, g), W)
        # forward derivative along the constants: the right-hand side of the tangent system
        self.dir_c = ca.Function("kkt_dir_c", [W, C, lam, dc],
                                 [ca.jtimes(grad_l, C, dc), ca.jtimes(g, C, dc)])
        if not funs:
            self._plain = ca.Function("kkt_plain", [W, C, lam],
                                      [ca.gradient(f, W), g, ca.jacobian(g, W),
                                       ca.triu(ca.hessian(f + ca.dot(lam, g), W)[0])])

    def evaluate(self, w, c, lam_g):
        """(grad f, g, J, H full symmetric) at (w, c, lam_g)."""
        if self.funs:
            grad = np.array(self.funs["grad_f"](w, c)[1]).ravel()
            g, J = self.funs["jac_g"](w, c)
            H = _to_scipy(self.funs["hess_lag"](w, c, 1.0, lam_g))
        else:
            grad, g, J, H = self._plain(w, c, lam_g)
            grad = np.array(grad).ravel()
            H = _to_scipy(H)
        H = H + sp.triu(H, 1).T
        return grad, np.array(g).ravel(), _to_scipy(J).tocsr(), H.tocsr()


_KKT_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _kkt_of(nlp, funs) -> _KKT:
    k = _KKT_CACHE.get(nlp)
    if k is None or k.funs is not funs:
        k = _KKT(nlp, funs)
        _KKT_CACHE[nlp] = k
    return k


class _ReducedSystem:
    """The KKT matrix of an active set over all unknowns and rows,
        [ H + δ_H I   Jᵀ    ]
        [ J           −δ_λ I ]
    with every inactive row i replaced by λ_i = 0 and every variable j held at a bound by
    dw_j = 0 (its row and column zeroed, 1 on the diagonal), so the sparsity is the same for
    every active set and the pattern is built once per NLP (the ordering is redone with every
    factorisation). The small
    regularisations return least-norm multipliers where collocation repeats a path-constraint
    row at a shared point (a rank-deficient J), without changing the primal step. Factorised by
    MUMPS through casadi's Linsol in its general (LU) mode: its symmetric mode returned wrong
    solutions on this matrix, and scipy's SuperLU took 3-4 s on the 60-interval jumper against
    0.3-1 s (measured on a loaded machine)."""

    _symbolic: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # pattern per NLP

    def __init__(self, nlp, H, J, active: ActiveSet):
        nw, ng = nlp.nw, nlp.ng
        self.nw = nw
        self.F = np.where(active.vars_side == 0)[0]
        self.A = np.where(active.rows_side != 0)[0]
        free_v = (active.vars_side == 0).astype(float)
        act_r = (active.rows_side != 0).astype(float)
        Hm = sp.diags(free_v) @ H @ sp.diags(free_v) + sp.diags(1e-10 * free_v + (1 - free_v))
        Jm = sp.diags(act_r) @ J @ sp.diags(free_v)
        D = sp.diags(-1e-9 * act_r - (1 - act_r))
        K = sp.bmat([[Hm, Jm.T], [Jm, D]]).tocsr()
        self.n = nw + ng
        cache = self._symbolic.get(nlp)
        if cache is None:
            # the union pattern of H, J and the diagonal, from their structural entries
            Hc, Jc = H.tocoo(), J.tocoo()
            d = np.arange(nw + ng)
            r = np.concatenate([Hc.row, Jc.row + nw, Jc.col, d])
            c = np.concatenate([Hc.col, Jc.col, Jc.row + nw, d])
            pat = sp.csc_matrix((np.ones(r.size), (r, c)), shape=(nw + ng, nw + ng))
            pat.sum_duplicates()
            pat.sort_indices()
            pr = np.repeat(np.arange(pat.shape[1]), np.diff(pat.indptr))   # column of each
            spK = ca.Sparsity(pat.shape[0], pat.shape[1], pat.indptr.tolist(),
                              pat.indices.tolist())
            try:
                lin = ca.Linsol("kkt", "mumps", spK)
            except RuntimeError:      # casadi built without MUMPS
                lin = None
            cache = {"rows": pat.indices.copy(), "cols": pr, "sparsity": spK, "linsol": lin}
            self._symbolic[nlp] = cache
        self.lu, self._scipy = cache["linsol"], None
        if self.lu is None:
            self._scipy = spla.splu(K.tocsc())
            return
        values = np.asarray(K[cache["rows"], cache["cols"]]).ravel()
        self.K = ca.DM(cache["sparsity"], values.tolist())
        # the ordering is redone for every factorisation: MUMPS' analysis of one active set's
        # values on the union pattern made the factorisation of another take minutes (measured
        # on sweep-wind-phase at 60 intervals, where each step changes many constraints)
        self.lu.sfact(self.K)
        self.lu.nfact(self.K)

    def solve(self, rhs_F, rhs_A):
        rhs = np.zeros(self.n)
        rhs[self.F] = rhs_F
        rhs[self.nw + self.A] = rhs_A
        if self._scipy is not None:
            x = self._scipy.solve(rhs)
        else:
            x = np.array(self.lu.solve(self.K, ca.DM(rhs))).ravel()
        return x[self.F], x[self.nw + self.A]


def kkt_tangent(nlp, point: PrimalDual, dc, funs=None, active_tol: float = 1e-6):
    """d(w, lam_x, lam_g)/ds along the constants' direction ``dc`` (c(s) = c + s dc) at a KKT
    point, by the implicit-function theorem on the KKT equations of its active set
    (:func:`active_set_of`). Same system as ``sensitivity.parametric_sensitivity``, along one
    direction and with the multipliers' derivatives too. Returns (dw, dlam_x, dlam_g)."""
    funs = nlp.derivative_functions if funs is None else funs
    kkt = _kkt_of(nlp, funs)
    act = active_set_of(nlp, point.lam_x, point.lam_g, active_tol)
    grad, g, J, H = kkt.evaluate(point.w, point.c, point.lam_g)
    B, Gc = (np.array(x).ravel() for x in kkt.dir_c(point.w, point.c, point.lam_g, dc))
    red = _ReducedSystem(nlp, H, J, act)
    dwF, dlA = red.solve(-B[red.F], -Gc[red.A])
    dw = np.zeros(nlp.nw)
    dw[red.F] = dwF
    dlg = np.zeros(nlp.ng)
    dlg[red.A] = dlA
    # bound multipliers from stationarity: d(grad f + Jᵀ lam_g + lam_x) = 0 on fixed variables
    dlx = np.zeros(nlp.nw)
    X = np.where(act.vars_side != 0)[0]
    dlx[X] = -(H[X] @ dw + J[:, X].T @ dlg + B[X])
    return dw, dlx, dlg


@dataclass
class StepRecord:
    """One continuation step from a converged point to a target: how it was done."""
    method: str = ""                 # 'ipopt-warm' (from the prediction) or 'failed'
    predictor: str = ""              # 'tangent', 'secant', 'zeroth-order'
    iterations: int = 0
    intermediate_steps: list = field(default_factory=list)   # fractions of Δc solved on the way
    halvings: int = 0
    active_set_changed: bool | None = None
    prediction_distance: float | None = None   # max |w - w_predicted| (scaled unknowns)
    corrector: str = "primal-dual"   # of the last step: 'primal-dual' or 'primal' (fallback)
    notes: list = field(default_factory=list)
    time_s: float = 0.0
    predictor_time_s: float = 0.0

    def to_dict(self) -> dict:
        return {"method": self.method, "predictor": self.predictor,
                "iterations": self.iterations,
                "intermediate_steps": list(self.intermediate_steps),
                "took_intermediate_steps": bool(self.intermediate_steps),
                "halvings": self.halvings, "active_set_changed": self.active_set_changed,
                "corrector": self.corrector,
                "prediction_distance": self.prediction_distance, "notes": list(self.notes),
                "time_s": self.time_s, "predictor_time_s": self.predictor_time_s}


class Continuation:
    """Predictor-corrector path-following on one built CollocationNLP.

    Parameters
    ----------
    nlp : CollocationNLP
        The NLP; the points differ only in its constants.
    solver_options : dict, optional
        The problem's Ipopt options; ``WARM_IPOPT`` goes on top for the corrector.
    jit, jit_cache, jit_flags
        As ``CollocationNLP.solve``.
    predictor : {'auto', 'tangent', 'secant', 'zeroth-order'}
        'tangent' falls back to the secant (last two points) where the KKT matrix is singular;
        'auto' takes the secant where the last two points and the new one lie on a line, else
        the tangent.
    max_corrector_iterations : int
        The primal-dual corrector is stopped after this many Ipopt iterations, a sign that the
        step was too long (an active-set change, a far prediction): the step is halved, or,
        once ``max_halvings`` is reached, the primal prediction alone is corrected by Ipopt
        (mu_init 1e-9) to the problem's iteration limit.
    max_halvings : int
        How often the step may be halved before giving up (the caller then solves cold).
    active_tol : float
        |multiplier| above which a row or bound counts as active (tangent, active sets).
    """

    def __init__(self, nlp, solver_options: dict | None = None, jit=False, jit_cache=None,
                 jit_flags=("-O1",), predictor: str = "tangent",
                 max_corrector_iterations: int = 10, max_halvings: int = 1,
                 active_tol: float = 1e-6):
        if predictor not in ("auto", "tangent", "secant", "zeroth-order"):
            raise ValueError(f"unknown predictor {predictor!r}")
        self.nlp = nlp
        self.solver_options = dict(solver_options or {})
        self.jit, self.jit_cache, self.jit_flags = jit, jit_cache, tuple(jit_flags)
        self.predictor = predictor
        self.max_corrector_iterations = max_corrector_iterations
        self.max_halvings, self.active_tol = max_halvings, active_tol
        self.previous: PrimalDual | None = None   # the point before the last one (secant)
        self._note = ""
        self._primal_first = False

    def _funs(self):
        return self.nlp.evaluation_functions(self.jit, self.jit_cache, self.jit_flags)

    def predict(self, start: PrimalDual, c_new, how: str | None = None):
        """(predicted PrimalDual, predictor used): first order along Δc = c_new − c."""
        how = how or self.predictor
        c_new = np.asarray(c_new, dtype=float)
        dc = c_new - start.c
        nlp = self.nlp
        if how == "auto":
            # the secant is free and, on a line of equal steps, as accurate as the tangent to
            # second order; the tangent (a KKT factorisation) where there is no line yet
            prev = self.previous
            d_old = None if prev is None else start.c - prev.c
            ratio = None if d_old is None or not d_old @ d_old else \
                float(dc @ d_old) / float(d_old @ d_old)
            aligned = ratio is not None and 0 < ratio <= 2 and np.allclose(
                dc, ratio * d_old, atol=1e-12 * (1 + np.abs(dc).max()))
            how = "secant" if aligned else "tangent"
        if how == "tangent":
            try:
                dw, dlx, dlg = kkt_tangent(nlp, start, dc, self._funs(), self.active_tol)
                return PrimalDual(np.clip(start.w + dw, nlp.lbw, nlp.ubw), start.lam_x + dlx,
                                  start.lam_g + dlg, c_new), "tangent"
            except (RuntimeError, ValueError) as exc:   # singular KKT matrix: no tangent
                how = "secant"
                self._note = f"no tangent ({exc}); secant"
        prev = self.previous
        if how == "secant" and prev is not None:
            d_old = start.c - prev.c
            denom = float(d_old @ d_old)
            if denom > 0:
                s = float(dc @ d_old) / denom
                return PrimalDual(np.clip(start.w + s * (start.w - prev.w), nlp.lbw, nlp.ubw),
                                  start.lam_x + s * (start.lam_x - prev.lam_x),
                                  start.lam_g + s * (start.lam_g - prev.lam_g), c_new), "secant"
        return PrimalDual(start.w.copy(), start.lam_x.copy(), start.lam_g.copy(),
                          c_new), "zeroth-order"

    def correct(self, pred: PrimalDual, max_iter: int | None = None,
                duals: bool = True, tol: float | None = None) -> Solution:
        """Ipopt from the predicted point, at most ``max_iter`` iterations (the problem's own
        limit if None): primal-dual with ``WARM_IPOPT``, or (``duals=False``) the predicted
        primal point only with mu_init 1e-9 — the robust start where the active set changes,
        since predicted multipliers are wrong exactly where bounds switch (measured: 9 against
        27 iterations at vx + 0.1 m/s from hubbard1989-optimal). ``tol``: Ipopt's tolerance
        in place of the problem's (:meth:`polish`)."""
        opts = dict(self.solver_options)
        if tol is not None:
            opts["tol"] = float(tol)
        if duals:
            opts.update(WARM_IPOPT)
        else:
            opts.update({"warm_start_init_point": "no", "mu_init": 1e-9})
        if max_iter is not None:
            opts["max_iter"] = min(int(max_iter), int(opts.get("max_iter", max_iter)))
        return self.nlp.solve(initial_point=(pred.w, pred.lam_x, pred.lam_g),
                              constants=self.constants_dict(pred.c), solver_options=opts,
                              jit=self.jit, jit_cache=self.jit_cache, jit_flags=self.jit_flags,
                              warm_start=duals)

    def step(self, start: Solution, c_target) -> tuple[Solution | None, StepRecord]:
        """From the converged ``start`` to the constants ``c_target``: predict, correct, halve
        the step where the corrector fails or needs more than ``max_corrector_iterations``.
        Returns (Solution or None, StepRecord); None means the caller should solve cold."""
        t0 = time.perf_counter()
        rec = StepRecord()
        nlp = self.nlp
        c_target = np.asarray(c_target, dtype=float)
        base = PrimalDual.of(start)
        c0 = base.c.copy()
        point, sol_here, s, h = base, start, 0.0, 1.0
        while s < 1.0 - 1e-12:
            h = min(h, 1.0 - s)
            c_next = c0 + (s + h) * (c_target - c0)
            self._note = ""
            tp = time.perf_counter()
            pred, how = self.predict(point, c_next)
            rec.predictor_time_s += time.perf_counter() - tp
            if self._note:
                rec.notes.append(self._note)
            rec.predictor = rec.predictor or how
            last_try = rec.halvings >= self.max_halvings
            # a primal-dual corrector that needs more iterations than the cap is stopped there
            # (the step crossed a change of the active set); after the last allowed halving the
            # primal prediction alone is corrected, to the problem's own iteration limit. After
            # a step that needed that, the next one goes straight to it (steps of this length
            # keep crossing changes of the active set), until one converges within the cap.
            if self._primal_first and rec.halvings == 0:
                sol = self.correct(pred, None, duals=False)
                rec.iterations += sol.iterations
                rec.corrector = "primal"
                self._primal_first = sol.iterations > self.max_corrector_iterations
                if sol.success:
                    last_try = True   # accept it below
            else:
                sol = self.correct(pred, self.max_corrector_iterations)
                rec.iterations += sol.iterations
                rec.corrector = "primal-dual"
            if not sol.success and last_try:
                self._primal_first = True
                rec.notes.append(f"step to s={s + h:.4g}: primal-dual corrector {sol.status} "
                                 f"after {sol.iterations} iterations; primal prediction only")
                sol = self.correct(pred, None, duals=False)
                rec.iterations += sol.iterations
                rec.corrector = "primal"
            if not sol.success:
                rec.notes.append(f"step to s={s + h:.4g}: {sol.status}, {sol.iterations} "
                                 "iterations")
                if last_try:
                    break
                h *= 0.5
                rec.halvings += 1
                continue
            new_point = PrimalDual.of(sol)
            if s + h >= 1.0 - 1e-12:
                rec.prediction_distance = new_point.distance(pred)
            self.previous = point
            point, sol_here, s = new_point, sol, s + h
            if s < 1.0 - 1e-12:
                rec.intermediate_steps.append(round(s, 12))
        rec.time_s = time.perf_counter() - t0
        if s < 1.0 - 1e-12:
            rec.method = "failed"
            return None, rec
        rec.method = "ipopt-warm"
        a0 = active_set_of(nlp, base.lam_x, base.lam_g, self.active_tol)
        a1 = active_set_of(nlp, point.lam_x, point.lam_g, self.active_tol)
        rec.active_set_changed = not a0.same_as(a1)
        return sol_here, rec

    def polish(self, sol: Solution) -> tuple[Solution, int]:
        """The converged ``sol`` corrected once more, from its own primal-dual point
        (``WARM_IPOPT``), to ``POLISH_FACTOR`` times the problem's tolerance: (Solution,
        iterations it took). Ipopt stops anywhere within its tolerance of the optimum, and where
        depends on the start (cold, a neighbour's prediction, a saved neighbour): on the jumper's
        flat optimum that is 2e-5 m of jump distance at tol 1e-8 (hubbard1989-optimal, vx 23:
        88.362901 m cold, 88.362921 m continued). Tightened from where it stopped, every start
        lands on the same point (to 1e-9 m there); a polish that fails keeps ``sol``."""
        tol = float(self.solver_options.get("tol", 1e-8)) * POLISH_FACTOR
        tight = self.correct(PrimalDual.of(sol), tol=tol)
        return (tight if tight.success else sol), int(tight.iterations)

    def constants_dict(self, c) -> dict:
        """The flat constant vector as ``{name: value}`` (what ``CollocationNLP.solve`` takes)."""
        out, off = {}, 0
        for name, (sym, _) in self.nlp.ocp.constants.items():
            n = sym.numel()
            out[name] = np.asarray(c[off:off + n], dtype=float)
            off += n
        return out

    def constants_vector(self, values: dict) -> np.ndarray:
        """The flat constant vector of the NLP with ``values`` ({name: value}) set."""
        c = np.array(self.nlp.canon.c_value, dtype=float)
        off = 0
        for name, (sym, _) in self.nlp.ocp.constants.items():
            n = sym.numel()
            if name in values:
                c[off:off + n] = np.ravel(values[name])
            off += n
        return c
