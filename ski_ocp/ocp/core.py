"""What every transcribed NLP of the engine is and answers, one phase or many: the constants, the
derivative functions, the same-structure test, the choice of compiled or interpreted functions
(JIT), the Ipopt solver and its iteration callback, and the Ipopt call.

``CollocationNLP`` (``ocp/nlp.py``, one phase) and ``MultiPhaseNLP`` (``ocp/phases/nlp.py``,
the phases side by side with their linkage rows) are both a :class:`TranscribedNLP`: they lay
out their unknowns and rows and assemble their functions with ``ocp/assembly.py``; what is done
with the result (solved by Ipopt, continued in its constants by ``ocp/continuation.py``,
differentiated by ``ocp/sensitivity.py``) is written once, here, against this class.

A subclass sets, in its constructor: ``nw``, ``ng`` (unknowns and rows of the scaled NLP),
``lbw``, ``ubw``, ``lbg``, ``ubg`` (their bounds), ``w_scale``, ``g_scale``, ``term_names``,
``terms_fun``, ``assembly`` ('mapped' or 'plain'), ``constant_slices`` ({constant name: slice of
the constant vector}), ``declared_constants`` (their declared values, flattened), the NLP
expressions ``_nlp`` and the derivative options ``_derivative_options``; and it implements
``initial_guess``, ``phase_layouts`` and ``_compiled_functions``.
"""

from __future__ import annotations

import time
import warnings

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError, Interrupted, check_interrupt
from ski_ocp.ocp import assembly as _asm
from ski_ocp.ocp import jit as _jit

__all__ = ["TranscribedNLP", "IterationCallback", "DEFAULT_IPOPT", "nlpsol_options",
           "run_ipopt", "call_ipopt"]


# MUMPS: no MC64 permutation/scaling and the QAMD ordering. Measured on the jumper OCPs
# (hubbard1989, nykanen1988, ulaga1988, edwards1988, vx 22 and 26): with MUMPS's automatic
# choices Ipopt needed 34-333 iterations (one inertia correction after another) at ~100 ms each,
# with these 20-32 iterations at ~40 ms, to the same optimum (distances equal to 3e-9).
# mumps_mem_percent: workspace 20 % above MUMPS's estimate, not Ipopt's 1000 % (allocating and
# clearing that every factorization was ~10 % of Ipopt's time; MUMPS asks for more if needed).
DEFAULT_IPOPT = {"print_level": 0, "sb": "yes", "linear_solver": "mumps",
                 "mumps_permuting_scaling": 0, "mumps_pivot_order": 6, "mumps_mem_percent": 20}
_INTERRUPT_STATUSES = ("User_Requested_Stop", "Interrupted")


def nlpsol_options(ipopt_options: dict, derivs: dict) -> dict:
    """The options of an Ipopt ``nlpsol`` of the engine: ``ipopt_options``, no failure raised,
    and the exact derivative functions ``derivs`` (``grad_f``, ``jac_g``, ``hess_lag``)."""
    # calc_lam_p off: the multipliers of the constants are never used, and computing them
    # would need the reverse derivative of the whole mapped graph once more per solve
    opts = {"ipopt": dict(ipopt_options), "print_time": False, "error_on_fail": False,
            "calc_lam_p": False}
    opts.update(derivs)
    return opts


class IterationCallback(ca.Callback):
    """Reports (iteration, objective, inf_pr, inf_du) to a user function each Ipopt iteration.

    ``residual_fun(w, lam_g, c)`` is the gradient of the Lagrangian; ``bounds`` (lbw, ubw, lbg,
    ubg, c) the scaled NLP's own bounds and the constants of the solve."""

    def __init__(self, nw, ng, npar, user, residual_fun, bounds):
        ca.Callback.__init__(self)
        self.nw, self.ng, self.npar = nw, ng, npar
        self.user, self.residual_fun, self.bounds = user, residual_fun, bounds
        self.iteration = 0
        self.construct("iteration_callback", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n == "f":
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nw)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity.dense(self.npar)

    def eval(self, arg):
        d = dict(zip([ca.nlpsol_out(i) for i in range(ca.nlpsol_n_out())], arg))
        lbw, ubw, lbg, ubg, cval = self.bounds
        w, g = np.array(d["x"]).ravel(), np.array(d["g"]).ravel()
        inf_pr = max(float(np.max(np.maximum(lbg - g, g - ubg), initial=0.0)),
                     float(np.max(np.maximum(lbw - w, w - ubw), initial=0.0)))
        grad = np.array(self.residual_fun(d["x"], d["lam_g"], cval)).ravel() \
            + np.array(d["lam_x"]).ravel()
        self.user(self.iteration, float(d["f"]), inf_pr, float(np.max(np.abs(grad), initial=0)))
        self.iteration += 1
        return [0]


class TranscribedNLP:
    """The common core of the engine's NLPs (see the module docstring for what a subclass
    provides). Build once, solve many times."""

    solver_name = "nlp"

    # ---- the functions ----------------------------------------------------------------------
    @property
    def symbolic(self) -> dict:
        """The NLP as casadi expressions: ``x`` (scaled unknowns), ``p`` (constants), ``f`` and
        ``g``."""
        return self._nlp

    @property
    def derivative_functions(self) -> dict:
        """The exact derivative functions handed to the solver (``grad_f``, ``jac_g``,
        ``hess_lag``, interpreted; empty on the plain path, where casadi differentiates the
        expressions)."""
        return self._derivative_options

    def solver_functions(self, jit: bool | str = False, jit_cache=None,
                         jit_flags=("-O1",)) -> tuple[dict, dict]:
        """(NLP expressions, derivative options) as the solver is handed them: on the compiled
        interval functions where ``jit`` allows and their library exists (``ocp/jit.py``;
        ``jit``: True compiles now and warns if it cannot, 'auto' uses the cache or compiles
        in the background, 'cached' uses the cache only), else interpreted."""
        if jit and self.assembly == "mapped":
            compiled = self._compiled_functions(jit, jit_cache, list(jit_flags))
            if compiled is not None:
                return compiled
        return self._nlp, self._derivative_options

    def evaluation_functions(self, jit: bool | str = False, jit_cache=None,
                             jit_flags=("-O1",)) -> dict:
        """``grad_f``, ``jac_g``, ``hess_lag`` (upper triangle) of the NLP as the solver calls
        them (:meth:`solver_functions`). Used by correctors that evaluate the KKT system
        themselves (see ``continuation``)."""
        return self.solver_functions(jit, jit_cache, jit_flags)[1]

    def _compiled_functions(self, jit, jit_cache, jit_flags):
        """(nlp, derivative options) on compiled functions, or None: interpreted."""
        return None

    def _jit_fallback(self, msg: str, jit) -> None:
        """Note why the interpreted functions are used (and warn where ``jit`` is True)."""
        if msg not in self.messages:
            self.messages.append(msg)
        if jit is True:
            warnings.warn(msg, RuntimeWarning, stacklevel=4)

    def _compiler(self, jit) -> str | None:
        """The C compiler for ``jit=True``, or None after noting (and warning) why not."""
        ok, info = _jit.jit_available()
        if ok:
            return info
        self._jit_fallback(f"JIT requested but unavailable ({info}); using the interpreted NLP",
                           jit)
        return None

    # ---- the constants ------------------------------------------------------------------------
    @property
    def n_constants(self) -> int:
        """Length of the constant vector (every constant's values, flattened)."""
        return int(self.declared_constants.size)

    def constant_vector(self, constants: dict | None = None) -> np.ndarray:
        """The NLP's constant vector: the declared values, with ``constants`` ({name: value})
        put in place.

        Raises
        ------
        InputError
            For a name that is not a declared constant.
        """
        cval = np.array(self.declared_constants, dtype=float)
        for name, value in (constants or {}).items():
            if name not in self.constant_slices:
                raise InputError("not a declared constant", field=name)
            cval[self.constant_slices[name]] = np.ravel(value)
        return cval

    def constants_by_name(self, c) -> dict:
        """The flat constant vector ``c`` as ``{name: value}`` (what ``solve`` takes)."""
        c = np.asarray(c, dtype=float)
        return {name: c[sl].copy() for name, sl in self.constant_slices.items()}

    def lagrangian_constant_gradient(self, w, lam_g, c) -> np.ndarray:
        """``dL/dc`` of the Lagrangian ``L = f + lam_g^T g`` at the scaled unknowns ``w``, the
        row multipliers ``lam_g`` and the constant vector ``c``: at a solution, the derivative
        of the optimal objective along the constants (the envelope theorem; the bounds on the
        unknowns and rows are numbers, so their multipliers do not enter). CasADi's own
        ``lam_p`` is its negative (``calc_lam_p``, off in :func:`nlpsol_options`: this one
        reverse sweep is made only when asked for). The function is built on first use."""
        fun = getattr(self, "_constant_gradient", None)
        if fun is None:
            nlp = self._nlp
            lam = type(nlp["x"]).sym("lam_g", self.ng)
            lag = nlp["f"] + ca.dot(lam, nlp["g"])
            fun = ca.Function("lagrangian_constant_gradient", [nlp["x"], nlp["p"], lam],
                              [ca.gradient(lag, nlp["p"])])
            self._constant_gradient = fun
        return np.array(fun(w, c, lam_g)).ravel()

    # ---- structure ------------------------------------------------------------------------------
    def phase_layouts(self) -> list[tuple]:
        """(phase name, mesh, transcription) of each phase, in the order of the unknowns."""
        raise NotImplementedError

    def same_structure(self, other) -> bool:
        """Whether ``other`` is an NLP of the same unknowns and rows: the same class, sizes,
        phases, meshes and transcriptions (its solutions are then starts as they are)."""
        if other is self:
            return True
        if type(other) is not type(self) or other.nw != self.nw or other.ng != self.ng:
            return False
        mine, theirs = self.phase_layouts(), other.phase_layouts()
        return len(mine) == len(theirs) and all(
            a[0] == b[0] and a[1].same_as(b[1]) and a[2].describe() == b[2].describe()
            for a, b in zip(mine, theirs))

    # ---- the solver ---------------------------------------------------------------------------
    def solver(self, ipopt_options: dict, jit: bool | str = False, jit_cache=None,
               jit_flags=("-O1",), callback=None, cval=None) -> ca.Function:
        """The Ipopt ``nlpsol`` of this NLP with ``ipopt_options`` on the functions
        :meth:`solver_functions` chooses (cached, except where a ``callback(iteration,
        objective, inf_pr, inf_du)`` is shown, which reports against the NLP's own bounds at
        the constant vector ``cval``, the declared values if None)."""
        nlp, derivs = self.solver_functions(jit, jit_cache, jit_flags)
        whole_jit = bool(jit) and self.assembly == "plain"
        key = (tuple(sorted((k, repr(v)) for k, v in ipopt_options.items())), id(nlp),
               whole_jit)
        if callback is None and key in self._solvers:
            return self._solvers[key]
        opts = nlpsol_options(ipopt_options, derivs)
        if callback is not None:
            lam_g = type(nlp["x"]).sym("lam_g", self.ng)
            grad_lag = ca.Function("grad_lag", [nlp["x"], lam_g, nlp["p"]],
                                   [_asm.lagrangian_gradient(nlp, derivs, lam_g)])
            cval = self.constant_vector() if cval is None else cval
            self._callback = IterationCallback(self.nw, self.ng, self.n_constants, callback,
                                               grad_lag,
                                               (self.lbw, self.ubw, self.lbg, self.ubg, cval))
            opts["iteration_callback"] = self._callback
        solver = self._whole_compiled_solver(opts, jit, jit_cache, list(jit_flags)) \
            if whole_jit else None
        if solver is None:
            solver = ca.nlpsol(self.solver_name, "ipopt", nlp, opts)
        if callback is None:
            self._solvers[key] = solver
        return solver

    def _whole_compiled_solver(self, opts, jit, jit_cache, jit_flags):
        """The plain NLP compiled as one library, or None: solved interpreted."""
        msg = "JIT: the plain assembly is solved interpreted"
        if msg not in self.messages:
            self.messages.append(msg)
        return None


def run_ipopt(nlp: TranscribedNLP, cval, guess, solver_options, jit, jit_cache, jit_flags,
              callback, warm_start, initial_point, bounds):
    """The Ipopt call of a transcribed NLP: start point (``initial_point`` or the NLP's
    ``initial_guess(guess)``), warm-start options when multipliers are given, the solve, and a
    failure kept as a status, never lost. Ctrl-C inside Ipopt comes back as a stopped or
    raising solve: it is an interrupt of the command (:class:`~ski_ocp.errors.Interrupted`),
    never a failed solve (the iteration callback never asks Ipopt to stop). Returns (res,
    stats, cval, build time [s], solve time [s])."""
    t0 = time.perf_counter()
    ipopt = dict(DEFAULT_IPOPT)
    ipopt.update(solver_options or {})
    if initial_point is not None:
        w0 = np.clip(np.asarray(initial_point[0], dtype=float), nlp.lbw, nlp.ubw)
        lam = (np.asarray(initial_point[1]), np.asarray(initial_point[2]))
    else:
        w0, lam = nlp.initial_guess(guess)
    lbw, ubw, lbg, ubg = bounds if bounds is not None else (nlp.lbw, nlp.ubw, nlp.lbg, nlp.ubg)
    args = {"x0": w0, "lbx": lbw, "ubx": ubw, "lbg": lbg, "ubg": ubg, "p": cval}
    if lam is not None and warm_start:
        args["lam_x0"], args["lam_g0"] = lam
        ipopt.setdefault("warm_start_init_point", "yes")
        ipopt.setdefault("mu_init", 1e-6)
        ipopt.setdefault("warm_start_bound_push", 1e-9)
        ipopt.setdefault("warm_start_mult_bound_push", 1e-9)
        ipopt.setdefault("warm_start_slack_bound_push", 1e-9)
    solver = nlp.solver(ipopt, jit, jit_cache, list(jit_flags), callback, cval)
    build_extra = time.perf_counter() - t0
    t1 = time.perf_counter()
    res, stats = call_ipopt(solver, args, nlp.nw, nlp.ng)
    return res, stats, cval, build_extra, time.perf_counter() - t1


def call_ipopt(solver, args: dict, nw: int, ng: int) -> tuple[dict, dict]:
    """(res, stats) of one call of an Ipopt ``nlpsol``: a solver error is kept as a failed
    status (the start point returned), and Ctrl-C inside Ipopt, which comes back as a stopped
    or raising solve, raises :class:`~ski_ocp.errors.Interrupted`, never a failed solve."""
    error = None
    try:
        res = solver(**args)
        stats = solver.stats()
    except RuntimeError as exc:   # keep the failure inside the solution, never lose it
        error = str(exc).splitlines()[0] if str(exc) else repr(exc)
        res = {"x": ca.DM(args["x0"]), "lam_x": ca.DM.zeros(nw), "lam_g": ca.DM.zeros(ng),
               "g": ca.DM.zeros(ng), "f": ca.DM(np.nan)}
        stats = {"return_status": f"exception: {error}", "success": False, "iter_count": 0}
    check_interrupt()
    if (stats.get("return_status") in _INTERRUPT_STATUSES
            or "KeyboardInterrupt" in (error or "")):
        raise Interrupted()
    return res, stats
