"""Path-following along NLP constants: a predictor from the KKT sensitivities, a corrector
from the prediction, step control (see docs/CONTINUATION.md).

A sweep point differs from its neighbour only in constants c of one built NLP (take-off
velocity, wind, ...). The converged neighbour (w, lam) is a KKT point; differentiating the KKT
equations of its active set gives the tangent d(w, lam)/dc (:func:`kkt_tangent`), so the
*predictor* is  (w, lam) + tangent · Δc  (first order; the secant through the last two points
where the tangent cannot be computed). The *corrector* is Newton's method on the KKT
equations of the neighbour's active set, corrected after every step where the iterate shows
it wrong (:func:`newton_on_active_set`; ``corrector='newton'``), its point taken only where it
is a KKT point of the NLP; otherwise, and with ``corrector='ipopt'``, Ipopt started from the
predicted primal-dual point with the barrier parameter and the bound pushes at the optimum's
order (``WARM_IPOPT``). *Step control* (Ipopt's): a corrector that fails or needs many
iterations means the step crossed too much (typically a change of active set); the step is
halved and the path followed through intermediate points, which the record lists. A cold
solve is left to the caller (it knows the sport's cold guess).
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ski_ocp.ocp import assembly as _asm
from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseSolution
from ski_ocp.ocp.solution import Solution

__all__ = ["PrimalDual", "ActiveSet", "Continuation", "StepRecord", "kkt_tangent",
           "active_set_of", "newton_on_active_set", "NewtonResult", "WARM_IPOPT",
           "POLISH_FACTOR", "CORRECTORS", "IPOPT_STARTS"]

# Ipopt from a predicted primal-dual point: start the barrier where the prediction is (mu_init
# 1e-9, the optimum's own order) and push nothing off its bounds, so the predicted active
# constraints stay active. Measured on hubbard1989-optimal at vx + 0.5 m/s: 17 iterations from
# the prediction, 18 from the neighbour's primal point with mu_init 1e-6.
WARM_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-9,
              "warm_start_bound_push": 1e-9, "warm_start_bound_frac": 1e-9,
              "warm_start_mult_bound_push": 1e-9, "warm_start_slack_bound_push": 1e-9,
              "warm_start_slack_bound_frac": 1e-9}


# the correctors of a continuation step (``Continuation``, ``corrector``)
CORRECTORS = ("newton", "ipopt")
# how Ipopt corrects a prediction (``Continuation``, ``ipopt_start``): 'primal-dual', from the
# predicted primal-dual point with ``WARM_IPOPT`` at most ``max_corrector_iterations``
# iterations, then the step control; 'primal', from the predicted primal point alone with
# mu_init 1e-9 to the problem's iteration limit at once (the whole jump, whose active set
# changes at every step: docs/CONTINUATION.md, "Whole jumps")
IPOPT_STARTS = ("primal-dual", "primal")
# Newton steps the Newton corrector may take (active-set changes included) before Ipopt takes
# over
NEWTON_MAX_ITERATIONS = 6

# the backward error a Newton step's linear solve is refined to, and the largest taken where
# the refinement stalls: an inexact step still converges (the residual is evaluated exactly,
# and the corrector stops where it does not fall), so the tangent's refinement to rounding
# level would only add triangular solves, and its pivoted fallback (MUMPS' analysis and
# factorisation, 0.25 s at 60 intervals: seven Newton steps) is not worth a step's last digits
NEWTON_BACKWARD_ERROR = (1e-10, 1e-6)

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
    def of(cls, sol) -> "PrimalDual":
        """The point of a solution of the engine (a ``Solution`` or a ``MultiPhaseSolution``)."""
        w = np.array(sol.scaled_unknowns, dtype=float).ravel()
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


class _TangentSystem:
    """The KKT matrix of an active set over all unknowns and rows,
        [ H + δ_H I   Jᵀ    ]
        [ J           −δ_λ I ]
    with every inactive row i replaced by λ_i = 0 and every variable j held at a bound by
    dw_j = 0 (its row and column zeroed, 1 or −1 on the diagonal), so the sparsity is the same
    for every active set: the matrix is one casadi Function of (w, c, λ_g)
    (``assembly.KKTLinearisation``) and its fill-reducing (AMD) ordering is computed once
    per NLP. The small regularisations return least-norm multipliers where collocation repeats
    a path-constraint row at a shared point (a rank-deficient J), without changing the primal
    step.

    Solved by an LU without pivoting in that fixed symmetric order (SuperLU, one numeric
    factorisation) and iterative refinement against the matrix itself: the factorisation of
    this indefinite matrix without pivoting is only accurate to ~1e-3, but each refinement
    step (a pair of triangular solves) gains about an order of magnitude, and the result is
    the pivoted LU's to ~1e-8. Where the refinement does not converge, MUMPS' pivoted LU
    (through casadi's Linsol) solves the same matrix. Measured on hubbard1989-optimal at 60
    intervals (docs/CONTINUATION.md): 0.05 s of CPU per tangent against 0.21-0.23 s with the
    matrix rebuilt in scipy and MUMPS' LU (casadi's MUMPS interface redoes its analysis, with
    MC64 scaling, at every factorisation; its symmetric mode returned wrong solutions on this
    matrix)."""

    max_refinements = 30
    backward_error = 1e-12

    def __init__(self, nlp, funs):
        self.funs = funs
        nw, ng = nlp.nw, nlp.ng
        self.nw, self.n = nw, nw + ng
        self.linearisation = _asm.KKTLinearisation(nlp.symbolic, funs, nlp.derivative_functions,
                                                   ng)
        self.indptr, self.indices = self.linearisation.indptr, self.linearisation.indices
        n = self.n
        self.rows = self.indices
        self.cols = np.repeat(np.arange(n), np.diff(self.indptr))
        self.diag = np.flatnonzero(self.rows == self.cols)      # one per column, in order
        spK = self.sparsity = self.linearisation.sparsity
        _, order = spK.ldl(True)
        self.order = np.asarray(order, dtype=int)
        self.inverse_order = np.empty(n, dtype=int)
        self.inverse_order[self.order] = np.arange(n)
        tag = sp.csc_matrix((np.arange(1.0, self.rows.size + 1), self.indices, self.indptr),
                            shape=(n, n))[self.order][:, self.order].tocsc()
        tag.sort_indices()
        self.p_indptr, self.p_indices = tag.indptr, tag.indices
        self.p_values = tag.data.astype(int) - 1     # nonzero of K at each permuted nonzero
        self.fallbacks = 0

    def reduced(self, K_full, active: ActiveSet) -> np.ndarray:
        """The nonzeros of the active set's regularised matrix (the class docstring)."""
        free_v = active.vars_side == 0
        act_r = active.rows_side != 0
        keep = np.concatenate([free_v, act_r])
        vals = np.where(keep[self.rows] & keep[self.cols], K_full, 0.0)
        vals[self.diag] = np.concatenate([np.where(free_v, K_full[self.diag[:self.nw]] + 1e-10,
                                                   1.0), np.where(act_r, -1e-9, -1.0)])
        return vals

    def solve(self, vals, rhs, enough: float = 0.0, accept: float = 0.0) -> np.ndarray:
        """K x = rhs for the nonzeros ``vals`` of K; the refinement stops at a backward error
        of ``enough`` (a Newton step needs less than the tangent's last digits), and a
        refinement that stalls above it is taken up to ``accept`` (else, and above
        ``backward_error``, the pivoted LU solves it)."""
        K = sp.csc_matrix((vals, self.indices, self.indptr), shape=(self.n, self.n))
        x = self._refined(K, vals, rhs, enough, accept)
        if x is None:
            self.fallbacks += 1
            x = self._pivoted(K, vals, rhs)
        return x

    def _refined(self, K, vals, rhs, enough: float = 0.0, accept: float = 0.0):
        """LU without pivoting in the fixed order, refined until the componentwise backward
        error max |r| / (|K| |x| + |rhs|) stops falling by half a step or reaches ``enough``;
        the best iterate, or None where even that stays above ``backward_error`` (or
        ``enough`` or ``accept``, the largest)."""
        Kp = sp.csc_matrix((vals[self.p_values], self.p_indices, self.p_indptr),
                           shape=(self.n, self.n))
        try:
            lu = spla.splu(Kp, permc_spec="NATURAL", diag_pivot_thresh=0.0, relax=1,
                           panel_size=1, options={"SymmetricMode": True, "Equil": False})
        except RuntimeError:           # an exactly zero pivot
            return None
        order, inverse = self.order, self.inverse_order
        K_abs, b_abs = abs(K), np.abs(rhs)
        x = lu.solve(rhs[order])[inverse]
        best, best_x, previous = np.inf, None, np.inf
        for step in range(self.max_refinements + 1):
            r = rhs - K @ x
            omega = float(np.max(np.abs(r) / (K_abs @ np.abs(x) + b_abs + 1e-300)))
            if not np.isfinite(omega):
                break
            if omega < best:
                best, best_x = omega, x
            if omega <= max(4 * np.finfo(float).eps, enough) or omega > 0.5 * previous:
                break
            previous = omega
            if step < self.max_refinements:
                x = x + lu.solve(r[order])[inverse]
        return best_x if best <= max(self.backward_error, enough, accept) else None

    def _pivoted(self, K, vals, rhs):
        """MUMPS' LU with pivoting (scipy's SuperLU where casadi has no MUMPS)."""
        try:
            lin = ca.Linsol("kkt", "mumps", self.sparsity)
        except RuntimeError:
            return spla.splu(K).solve(rhs)
        Kdm = ca.DM(self.sparsity, vals)
        lin.sfact(Kdm)
        lin.nfact(Kdm)
        return np.array(lin.solve(Kdm, ca.DM(rhs))).ravel()


_TANGENT_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _tangent_system(nlp, funs) -> _TangentSystem:
    k = _TANGENT_CACHE.get(nlp)
    if k is None or k.funs is not funs:
        k = _TangentSystem(nlp, funs)
        _TANGENT_CACHE[nlp] = k
    return k


def kkt_tangent(nlp, point: PrimalDual, dc, funs=None, active_tol: float = 1e-6):
    """d(w, lam_x, lam_g)/ds along the constants' direction ``dc`` (c(s) = c + s dc) at a KKT
    point, by the implicit-function theorem on the KKT equations of its active set
    (:func:`active_set_of`). Same system as ``sensitivity.parametric_sensitivity``, along one
    direction and with the multipliers' derivatives too. Returns (dw, dlam_x, dlam_g)."""
    funs = nlp.derivative_functions if funs is None else funs
    kkt = _tangent_system(nlp, funs)
    act = active_set_of(nlp, point.lam_x, point.lam_g, active_tol)
    K_full, B, Gc = kkt.linearisation(point.w, point.c, point.lam_g, dc)
    free_v, act_r = act.vars_side == 0, act.rows_side != 0
    rhs = -np.concatenate([np.where(free_v, B, 0.0), np.where(act_r, Gc, 0.0)])
    x = kkt.solve(kkt.reduced(K_full, act), rhs)
    if not np.all(np.isfinite(x)):
        raise ValueError("the KKT matrix of the active set is singular")
    nw = nlp.nw
    x[:nw][~free_v] = 0.0
    x[nw:][~act_r] = 0.0
    dw, dlg = x[:nw], x[nw:]
    # bound multipliers from stationarity: d(grad f + Jᵀ lam_g + lam_x) = 0 on fixed variables
    # (rows X of [H Jᵀ] are columns X of the symmetric full matrix)
    dlx = np.zeros(nw)
    X = np.flatnonzero(~free_v)
    K = sp.csc_matrix((K_full, kkt.indices, kkt.indptr), shape=(kkt.n, kkt.n))
    dlx[X] = -(K[:, X].T @ x + B[X])
    return dw.copy(), dlx, dlg.copy()


@dataclass
class NewtonResult:
    """What :func:`newton_on_active_set` did: the point (None if not accepted), its rows' values
    ``g``, its Newton iterations (linear solves), how many constraints and bounds entered or
    left the active set on the way, and why it was not accepted."""
    point: "PrimalDual | None"
    g: np.ndarray | None
    iterations: int
    active_set_changes: int = 0
    reason: str = ""
    residual: float = float("nan")
    history: list = field(default_factory=list)   # (iteration, optimality error) per evaluation


def newton_on_active_set(nlp, funs, start: PrimalDual, pred: PrimalDual, tol: float,
                         max_iter: int = 6, active_tol: float = 1e-6,
                         max_changes: int = 3, target: float | None = None) -> NewtonResult:
    """The KKT point near the predicted point ``pred`` (at its constants), by Newton's method
    on the KKT equations of an active set, starting from the active set of the converged
    ``start`` (:func:`active_set_of`):

        ∇_w (f + λ_gᵀ g) + λ_x = 0,  g_i = its bound (the active rows, equality rows),
        w_j = its bound (the active bounds, fixed unknowns),  λ_i = 0, λ_x,j = 0 (the others),

    each step with the exact Hessian of the Lagrangian and the active set's KKT matrix
    (:class:`_TangentSystem`: the tangent's matrix and its fixed fill-reducing order, refined
    LU). After every step the active set is corrected where the iterate says it is wrong
    (a primal-dual active-set step, at most ``max_changes`` times): an inactive row or bound
    violated beyond ``tol`` enters it on the violated side (a bound variable is put on it), an
    active inequality whose multiplier has the wrong sign beyond ``tol`` leaves it (casadi's
    signs: + at an upper bound, − at a lower one; a bound's multiplier is −∇_w L there).
    Accepted only when the equations are solved (Ipopt's optimality error below ``tol``: the
    free unknowns' stationarity over Ipopt's multiplier scale s_d, and the active rows'
    residual, max-norms) and then no row or bound is violated and
    no multiplier is of the wrong sign: a KKT point of the NLP itself, which is what Ipopt
    converges to from near it. Stopped, not accepted, after ``max_iter`` Newton steps (each
    one evaluation of the KKT system and one linear solve), when the first step from the
    prediction does not lower the residual (the prediction is too far), when it grows a
    thousandfold, or when two steps on one active set have not halved it."""
    kkt = _tangent_system(nlp, funs)
    act = active_set_of(nlp, start.lam_x, start.lam_g, active_tol)
    rows_side, vars_side = act.rows_side.copy(), act.vars_side.copy()
    nw = nlp.nw
    fin_lg, fin_ug = np.isfinite(nlp.lbg), np.isfinite(nlp.ubg)
    fin_lw, fin_uw = np.isfinite(nlp.lbw), np.isfinite(nlp.ubw)
    w = np.clip(pred.w, nlp.lbw, nlp.ubw)
    lam = np.asarray(pred.lam_g, dtype=float).copy()
    c = np.asarray(pred.c, dtype=float)
    it, changes, res = 0, 0, float("inf")
    first, since_change, since_step, previous = None, 0, False, np.inf
    target = tol if target is None else min(target, tol)
    history: list = []

    def result(point, g, reason=""):
        return NewtonResult(point, g, it, changes, reason, res, history)

    while True:
        free_v, act_r = vars_side == 0, rows_side != 0
        fixed = ~free_v
        w[fixed] = np.where(vars_side == 1, nlp.ubw, nlp.lbw)[fixed]
        lam[~act_r] = 0.0
        g_bound = np.where(rows_side == 1, nlp.ubg, nlp.lbg)
        K_full, grad, g = kkt.linearisation.residual(w, c, lam)
        r = np.concatenate([np.where(free_v, grad, 0.0), np.where(act_r, g - g_bound, 0.0)])
        # Ipopt's optimality error: the dual residual over s_d (large multipliers), the primal
        s_d = max(100.0, (np.abs(lam).sum() + np.abs(grad[fixed]).sum())
                  / (lam.size + nw)) / 100.0
        res = float(max(np.max(np.abs(r[:nw]), initial=0.0) / s_d,
                        np.max(np.abs(r[nw:]), initial=0.0)))
        history.append((it, res))
        if not np.isfinite(res) or (first is not None and res > 1e3 * max(first, 1.0)) or (
                since_change >= 2 and res > 0.5 * first) or (
                it == 1 and changes == 0 and res >= history[0][1]):
            return result(None, None, "Newton's iterates diverge")
        first = res if first is None else first
        since_change += 1
        checked, since_step = since_step, False
        # solved: to ``target``, or to ``tol`` where the steps stopped gaining (rounding) or
        # there are no more
        solved = res <= target or (res <= tol and (it >= max_iter or (
            checked and since_change >= 2 and res > 0.1 * previous)))
        previous = res
        if solved or (checked and changes < max_changes):
            # after every step, and once solved on this active set: does it hold?
            lam_x = np.where(fixed, -grad, 0.0)
            with np.errstate(invalid="ignore"):
                up_g = np.where(fin_ug, g - nlp.ubg, -np.inf)
                lo_g = np.where(fin_lg, nlp.lbg - g, -np.inf)
                up_w = np.where(fin_uw, w - nlp.ubw, -np.inf)
                lo_w = np.where(fin_lw, nlp.lbw - w, -np.inf)
            enter_r = (rows_side == 0) & ((up_g > tol) | (lo_g > tol))
            enter_v = (vars_side == 0) & ((up_w > tol) | (lo_w > tol))
            ineq_r, ineq_v = np.abs(rows_side) == 1, np.abs(vars_side) == 1
            leave_r = ineq_r & (-(rows_side * lam) > tol)
            leave_v = ineq_v & (-(vars_side * lam_x) > tol)
            n_change = int(enter_r.sum() + enter_v.sum() + leave_r.sum() + leave_v.sum())
            if solved and n_change == 0:
                return result(PrimalDual(w.copy(), lam_x, lam.copy(), c), g)
            if n_change and changes < max_changes and it < max_iter:
                rows_side[enter_r] = np.where(up_g > tol, 1, -1)[enter_r]
                vars_side[enter_v] = np.where(up_w > tol, 1, -1)[enter_v]
                rows_side[leave_r] = 0
                vars_side[leave_v] = 0
                changes += 1
                first, since_change = None, 0
                since_step = False
                continue
            if solved:
                what = []
                if enter_r.any() or enter_v.any():
                    worst = max(np.max(np.maximum(up_g, lo_g)[enter_r], initial=0.0),
                                np.max(np.maximum(up_w, lo_w)[enter_v], initial=0.0))
                    what.append(f"{int(enter_r.sum() + enter_v.sum())} inactive constraint(s)"
                                f" violated (by up to {worst:.1e})")
                if leave_r.any() or leave_v.any():
                    what.append(f"{int(leave_r.sum() + leave_v.sum())} active multiplier(s) of"
                                " the wrong sign")
                return result(None, None, "the active set changed: " + ", ".join(what))
        if it >= max_iter:
            return result(None, None, f"KKT residual {res:.1e} after {it} Newton iterations")
        x = kkt.solve(kkt.reduced(K_full, ActiveSet(rows_side, vars_side)), -r,
                      *NEWTON_BACKWARD_ERROR)
        if not np.all(np.isfinite(x)):
            it += 1
            return result(None, None, "singular KKT matrix")
        x[:nw][fixed] = 0.0
        x[nw:][~act_r] = 0.0
        w = w + x[:nw]
        lam = lam + x[nw:]
        it += 1
        since_step = True


@dataclass
class StepRecord:
    """One continuation step from a converged point to a target: how it was done."""
    method: str = ""                 # 'newton', 'ipopt-warm' (from the prediction) or 'failed'
    predictor: str = ""              # 'tangent', 'secant', 'zeroth-order'
    iterations: int = 0
    intermediate_steps: list = field(default_factory=list)   # fractions of Δc solved on the way
    halvings: int = 0
    active_set_changed: bool | None = None
    prediction_distance: float | None = None   # max |w - w_predicted| (scaled unknowns)
    corrector: str = "primal-dual"   # of the last step: 'newton', 'primal-dual' or 'primal'
    newton_iterations: int | None = None   # the Newton corrector's (None: not tried)
    notes: list = field(default_factory=list)
    time_s: float = 0.0
    predictor_time_s: float = 0.0

    def to_dict(self) -> dict:
        return {"method": self.method, "predictor": self.predictor,
                "iterations": self.iterations,
                "intermediate_steps": list(self.intermediate_steps),
                "took_intermediate_steps": bool(self.intermediate_steps),
                "halvings": self.halvings, "active_set_changed": self.active_set_changed,
                "corrector": self.corrector, "newton_iterations": self.newton_iterations,
                "prediction_distance": self.prediction_distance, "notes": list(self.notes),
                "time_s": self.time_s, "predictor_time_s": self.predictor_time_s}

    def record_into(self, rec: dict) -> bool:
        """Write the step's fields into a sweep point's attempt record (not ``time_s``: the
        record times the whole attempt); a failed step marks the record failed, its notes the
        reason. Returns whether the step failed."""
        rec.update({k: v for k, v in self.to_dict().items() if k != "time_s"})
        if self.method == "failed":
            rec.update(success=False, status="continuation failed",
                       reason="; ".join(self.notes))
            return True
        return False


class Continuation:
    """Predictor-corrector path-following on one built NLP (a ``CollocationNLP`` or a
    ``MultiPhaseNLP``: any ``ocp/core.py`` ``TranscribedNLP``).

    Parameters
    ----------
    nlp : TranscribedNLP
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
    corrector : {'ipopt', 'newton'}
        'newton': first Newton's method on the KKT equations of the neighbour's active set
        from the prediction (:func:`newton_on_active_set`, at most ``max_newton_iterations``
        steps), accepted only where it converges to a KKT point of the NLP; elsewhere, and
        always with 'ipopt', Ipopt from the prediction.
    ipopt_start : {'primal-dual', 'primal'}
        How Ipopt corrects the prediction (``IPOPT_STARTS``): 'primal-dual' with the step
        control above, 'primal' from the predicted primal point alone (mu_init 1e-9) to the
        problem's iteration limit, the step halved only where that fails.
    """

    def __init__(self, nlp, solver_options: dict | None = None, jit=False, jit_cache=None,
                 jit_flags=("-O1",), predictor: str = "tangent",
                 max_corrector_iterations: int = 10, max_halvings: int = 1,
                 active_tol: float = 1e-6, corrector: str = "ipopt",
                 max_newton_iterations: int = NEWTON_MAX_ITERATIONS,
                 ipopt_start: str = "primal-dual"):
        if predictor not in ("auto", "tangent", "secant", "zeroth-order"):
            raise ValueError(f"unknown predictor {predictor!r}")
        if ipopt_start not in IPOPT_STARTS:
            raise ValueError(f"unknown Ipopt start {ipopt_start!r}")
        if corrector not in CORRECTORS:
            raise ValueError(f"unknown corrector {corrector!r}")
        self.corrector = corrector
        self.max_newton_iterations = int(max_newton_iterations)
        self.nlp = nlp
        self.solver_options = dict(solver_options or {})
        self.jit, self.jit_cache, self.jit_flags = jit, jit_cache, tuple(jit_flags)
        self.predictor = predictor
        self.max_corrector_iterations = max_corrector_iterations
        self.max_halvings, self.active_tol = max_halvings, active_tol
        self.previous: PrimalDual | None = None   # the point before the last one (secant)
        self._note = ""
        self.ipopt_start = ipopt_start
        self._primal_first = ipopt_start == "primal"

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
        first_prediction = None
        if self.corrector == "newton" and self.newton_applies():
            self._note = ""
            tp = time.perf_counter()
            first_prediction = self.predict(base, c_target)
            rec.predictor_time_s += time.perf_counter() - tp
            if self._note:
                rec.notes.append(self._note)
            sol = self.newton(base, first_prediction[0], rec)
            if sol is not None:
                rec.predictor = first_prediction[1]
                rec.method, rec.corrector = "newton", "newton"
                rec.prediction_distance = PrimalDual.of(sol).distance(first_prediction[0])
                a1 = active_set_of(nlp, sol.multipliers["lam_x"], sol.multipliers["lam_g"],
                                   self.active_tol)
                rec.active_set_changed = not active_set_of(
                    nlp, base.lam_x, base.lam_g, self.active_tol).same_as(a1)
                self.previous = base
                rec.time_s = time.perf_counter() - t0
                return sol, rec
        while s < 1.0 - 1e-12:
            h = min(h, 1.0 - s)
            c_next = c0 + (s + h) * (c_target - c0)
            self._note = ""
            tp = time.perf_counter()
            if first_prediction is not None and s == 0.0 and h == 1.0:
                pred, how = first_prediction      # the Newton corrector's, not recomputed
            else:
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
                self._primal_first = (self.ipopt_start == "primal"
                                      or sol.iterations > self.max_corrector_iterations)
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

    def newton_applies(self) -> bool:
        """Whether the Newton corrector can make this NLP's solution (a single-phase
        collocation NLP or a multi-phase one: any NLP whose solution class is built from the
        NLP's unknowns, rows and multipliers)."""
        return isinstance(self.nlp, (CollocationNLP, MultiPhaseNLP))

    def newton(self, start: PrimalDual, pred: PrimalDual, rec: StepRecord) -> Solution | None:
        """The Newton corrector (:func:`newton_on_active_set`) from ``pred``: iterated to the
        polish's tolerance (``tol`` × ``POLISH_FACTOR``), accepted at the problem's ``tol``
        where rounding stops it short of that (the point is polished no further); its
        iterations and, where it is not accepted, why, go into ``rec``. The accepted point as
        a Solution (its ``iterations``: the Newton iterations), or None."""
        t0 = time.perf_counter()
        tol = float(self.solver_options.get("tol", 1e-8))
        out = newton_on_active_set(self.nlp, self._funs(), start, pred, tol,
                                   max_iter=self.max_newton_iterations,
                                   active_tol=self.active_tol, target=tol * POLISH_FACTOR)
        rec.newton_iterations = out.iterations
        rec.iterations += out.iterations
        if out.point is None:
            rec.notes.append(f"Newton corrector not accepted after {out.iterations} "
                             f"iterations: {out.reason}; Ipopt from the prediction")
            return None
        p = out.point
        res = {"x": p.w, "g": out.g, "lam_x": p.lam_x, "lam_g": p.lam_g}
        stats = {"return_status": "Solve_Succeeded", "success": True,
                 "iter_count": out.iterations}
        made = MultiPhaseSolution if isinstance(self.nlp, MultiPhaseNLP) else Solution
        sol = made.from_nlp(self.nlp, res, stats, p.c, build_s=self.nlp.build_s,
                            solve_s=time.perf_counter() - t0)
        sol.messages.append(f"corrected by Newton's method on the KKT equations "
                            f"({out.iterations} iterations, KKT residual {out.residual:.1e})")
        return sol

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
        """The flat constant vector as ``{name: value}`` (what the NLP's ``solve`` takes)."""
        return self.nlp.constants_by_name(c)

    def constants_vector(self, values: dict) -> np.ndarray:
        """The flat constant vector of the NLP with ``values`` ({name: value}) set (names the
        NLP does not declare are left out)."""
        known = self.nlp.constant_slices
        return self.nlp.constant_vector({k: v for k, v in values.items() if k in known})
