"""The one-phase NLP: an OCP transcribed on a mesh, built once, solved many times. Its layout
(unknowns, rows, bounds, scales) and assembly are here; what every NLP of the engine shares —
the solver and the Ipopt call, the constants, the JIT choice, the same-structure test — is
``ocp/core.py`` (re-exported here: ``DEFAULT_IPOPT``, ``run_ipopt``, ``call_ipopt``), the
assembler ``ocp/assembly.py``.

Fast path (``assembly='mapped'``, the default): the SX Function of one interval
(``collocation.interval_function``) is ``map``-ped over the mesh and called once from an MX
graph. Its exact derivatives are generated ONCE, symbolically in SX, for one interval (sparse
Jacobian, gradient of its quadrature, upper-triangular Hessian of its Lagrangian), mapped over
the mesh, and their nonzeros scattered into the NLP's sparse Jacobian and Hessian by constant
0/1 matrices; they are handed to nlpsol as ``grad_f``/``jac_g``/``hess_lag``. (Letting casadi
differentiate the MX map itself was measured 7x slower per Hessian evaluation; expanding the
whole NLP to SX costs seconds of build time.)
Plain path (``assembly='plain'``): the same interval Function is inlined interval by interval
into one SX NLP; used to cross-check the fast path.

Decision variables are optimised scaled, w = scale * w~ with the ``scale`` of each variable;
defects are divided by the state scales, algebraic residuals and constraints by their own.
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.ocp import assembly as _asm
from ski_ocp.ocp import fatrop as _fatrop
from ski_ocp.ocp import jit as _jit
from ski_ocp.ocp.collocation import (
    LGR,
    Transcription,
    interval_function,
)
from ski_ocp.ocp.core import (  # noqa: F401  (re-exported: the engine's Ipopt call)
    DEFAULT_IPOPT,
    IterationCallback,
    TranscribedNLP,
    call_ipopt,
    run_ipopt,
)
from ski_ocp.ocp.mesh import Mesh
from ski_ocp.ocp.solution import Solution

__all__ = ["solve", "transcribe", "CollocationNLP", "DEFAULT_IPOPT"]




class CollocationNLP(TranscribedNLP):
    """An OCP transcribed on a mesh; build once, solve many times (sweeps, warm starts). The
    solver, the constants, the JIT choice and the same-structure test are the engine's common
    core (``ocp/core.py``)."""

    def __init__(self, ocp, transcription: Transcription | None = None, intervals=60,
                 assembly: str = "mapped", map_parallelization: str = "serial"):
        t_build = time.perf_counter()
        if assembly not in ("mapped", "plain"):
            raise InputError("assembly must be 'mapped' or 'plain'", field="assembly")
        self.ocp = ocp
        self.tr = transcription if transcription is not None else LGR(3)
        self.mesh = Mesh.coerce(intervals)
        self.assembly = assembly
        self.canon = cn = ocp.canonical()
        N, tr = self.mesh.intervals, self.tr
        nx, nz, nu, npar = cn.nx, cn.nz, cn.nu, cn.np_
        s, npt = len(tr.state_points), len(tr.points)
        nU = N if tr.controls == "constant" else N + 1
        self.sizes = dict(N=N, nx=nx, nz=nz, nu=nu, np=npar, s=s, npt=npt, nU=nU)
        self.constant_slices, off = {}, 0
        for cname, (sym, _) in ocp.constants.items():
            self.constant_slices[cname] = slice(off, off + sym.numel())
            off += sym.numel()
        self.declared_constants = np.array(cn.c_value, dtype=float)

        # ---- layout of the decision vector, by block name --------------------------------
        blocks = [("tf", 1 if ocp.time_is_free else 0), ("p", npar), ("x0", nx),
                  ("Xc", nx * s * N), ("Z", nz * npt * N), ("U", nu * nU)]
        self.slices, off = {}, 0
        for name, n in blocks:
            self.slices[name] = slice(off, off + n)
            off += n
        self.nw = off
        xs, zs = cn.bounds("state", "scale"), cn.bounds("algebraic", "scale")
        us, ps = cn.bounds("control", "scale"), cn.bounds("parameter", "scale")
        tf_lb, tf_ub, _ = ocp.final_time_bounds
        scale = np.concatenate([[ocp.final_time_scale] if ocp.time_is_free else [],
                                ps, xs, np.tile(xs, s * N), np.tile(zs, npt * N), np.tile(us, nU)])
        lb = np.concatenate([[tf_lb] if ocp.time_is_free else [], cn.bounds("parameter", "lb"),
                             cn.bounds("state", "lb"), np.tile(cn.bounds("state", "lb"), s * N),
                             np.tile(cn.bounds("algebraic", "lb"), npt * N),
                             np.tile(cn.bounds("control", "lb"), nU)])
        ub = np.concatenate([[tf_ub] if ocp.time_is_free else [], cn.bounds("parameter", "ub"),
                             cn.bounds("state", "ub"), np.tile(cn.bounds("state", "ub"), s * N),
                             np.tile(cn.bounds("algebraic", "ub"), npt * N),
                             np.tile(cn.bounds("control", "ub"), nU)])
        self.w_scale, self.lbw, self.ubw = scale, lb / scale, ub / scale

        # ---- functions of one interval and of the boundaries -----------------------------
        free = ocp.time_is_free
        v_scale = np.concatenate([xs, np.tile(xs, s), np.tile(zs, npt),
                                  np.tile(us, tr.n_control_values), ps,
                                  [ocp.final_time_scale] if free else []])
        self.F, self.Fd = interval_function(cn, tr, v_scale, free)
        for where, cons in (("initial", ocp.initial_constraints), ("final", ocp.final_constraints)):
            cn.check_boundary([c.expr for c in cons], where)
        cn.check_boundary([t.expr for t in cn.mayer], "mayer")
        self.Fb = self._boundary_function(v_scale)
        self.idx = self._interval_indices()            # (nv, N) global indices
        self.idx_b = np.concatenate([self.idx[:nx, 0], self.idx[nx * s:nx * s + nx, -1],
                                     np.arange(self.nw)[self.slices["p"]],
                                     np.arange(self.nw)[self.slices["tf"]]])
        self.term_names = [t.name for t in cn.lagrange] + [t.name for t in cn.mayer]

        # ---- bounds and scales of the constraint rows (interval-major, then boundary) -----
        def _cat(cons, attr, divide=True):
            if not cons:
                return np.zeros(0)
            return np.concatenate([getattr(c, attr) / (c.scale if divide else 1.0) for c in cons])
        npp = len(tr.path_points)
        path_lb, path_ub = _cat(cn.path, "lb"), _cat(cn.path, "ub")
        path_sc = _cat(cn.path, "scale", False)
        zeros_k = np.zeros(nx * s + nz * npt)
        bnd = ocp.initial_constraints + ocp.final_constraints
        self.ngk = nx * s + nz * npt + path_lb.size * npp
        self.lbg = np.concatenate([np.tile(np.concatenate([zeros_k, np.tile(path_lb, npp)]), N),
                                   _cat(bnd, "lb")])
        self.ubg = np.concatenate([np.tile(np.concatenate([zeros_k, np.tile(path_ub, npp)]), N),
                                   _cat(bnd, "ub")])
        interval_scale = np.concatenate([np.tile(xs, s), np.tile(cn.g_scale, npt),
                                         np.tile(path_sc, npp)])
        self.g_scale = np.concatenate([np.tile(interval_scale, N), _cat(bnd, "scale", False)])
        self.ng = self.lbg.size
        self.n_defect_rows = nx * s
        # path constraints exempt at t = tf: free the rows of the last interval's end point
        if tr.points[-1] == 1.0 and any(not c.at_final for c in cn.path):
            first = (N - 1) * self.ngk + zeros_k.size + (npp - 1) * path_lb.size
            off = 0
            for c in cn.path:
                n = c.lb.size
                if not c.at_final:
                    self.lbg[first + off:first + off + n] = -np.inf
                    self.ubg[first + off:first + off + n] = np.inf
                off += n

        # ---- assemble ---------------------------------------------------------------------
        self.map_parallelization = map_parallelization
        # the interpreted (nlp, derivative options, terms): assembled on first use on the
        # mapped path, where a solve on the compiled functions never needs them
        self._interpreted = None
        if assembly == "mapped":
            self._sx_funs = _asm.interval_derivatives(self.F, self.Fb)
            self.placement = _asm.IntervalPlacement(
                self.idx, self.idx_b, self.ngk * np.arange(N),
                self.ngk * N + np.arange(self.ng - self.ngk * N))
            self.scatter_maps = _asm.ScatterMaps.of(self.ng, self.nw, self.placement,
                                                    self._sx_funs)
        else:
            W = ca.SX.sym("w", self.nw)
            C = ca.SX.sym("c", cn.c.numel())
            xi0, dxi = ca.DM(self.mesh.starts).T, ca.DM(self.mesh.lengths).T
            tff = ocp.final_time_bounds[0]
            outs = [self.F(W[self.idx[:, k].tolist()], xi0[k], dxi[k], tff, C) for k in range(N)]
            G, quad = ca.horzcat(*[o[0] for o in outs]), ca.horzcat(*[o[1] for o in outs])
            gb, mayer = self.Fb(W[self.idx_b.tolist()], tff, C)
            lagrange = ca.sum2(quad) if cn.lagrange else ca.SX(0, 1)
            terms = ca.vertcat(lagrange, mayer)
            g = ca.vertcat(ca.vec(G), gb)
            f = ca.sum1(terms) if terms.numel() else ca.SX(0)
            self._interpreted = ({"x": W, "p": C, "f": f, "g": g}, {},
                                 ca.Function("terms", [W, C], [terms]))
        self._compiled = None       # (nlp, derivative options) with compiled interval functions
        self._compiled_terms = None
        self._background_started = False
        self._solvers: dict = {}
        self._fatrop = None          # the stage-wise Fatrop solver, built on first use
        self.build_s = time.perf_counter() - t_build
        self.messages: list[str] = []

    def _interpreted_parts(self) -> tuple:
        if self._interpreted is None:
            self._interpreted = self._assemble(self._sx_funs, self.map_parallelization)
        return self._interpreted

    @property
    def _nlp(self) -> dict:
        """The NLP's expressions on the interpreted functions (``symbolic``)."""
        return self._interpreted_parts()[0]

    @property
    def _derivative_options(self) -> dict:
        """The interpreted derivative functions (``derivative_functions``)."""
        return self._interpreted_parts()[1]

    @property
    def terms_fun(self) -> ca.Function:
        """The objective's terms (Lagrange, then Mayer) of the scaled unknowns and the
        constants: on the compiled functions once they are loaded, else interpreted."""
        if self._compiled_terms is not None:
            return self._compiled_terms
        return self._interpreted_parts()[2]

    @property
    def symbolic_interval_functions(self) -> dict:
        """The SX functions of one interval and of the boundary with their exact derivatives
        (mapped assembly only): what other layouts of this NLP are assembled from."""
        return self._sx_funs

    def _boundary_function(self, v_scale) -> ca.Function:
        """[initial; final] constraints and the Mayer terms of vb = [x0, x(tf), p, tf] (scaled)."""
        cn, ocp = self.canon, self.ocp
        nx, npar = cn.nx, cn.np_
        free = ocp.time_is_free
        sc = np.concatenate([v_scale[:nx], v_scale[:nx], v_scale[-(npar + free):] if npar + free
                             else []])
        vb = ca.SX.sym("vb", 2 * nx + npar + free)
        vp = vb * ca.DM(sc)
        x0, xf, p = vp[:nx], vp[nx:2 * nx], vp[2 * nx:2 * nx + npar]
        tf_fixed = ca.SX.sym("tf_fixed")
        tf = vp[-1] if free else tf_fixed
        c = ca.SX.sym("c", cn.c.numel())
        sub_from = ca.vertcat(cn.x, cn.p, cn.tf, cn.c)

        def at(expr, x):
            return ca.substitute([expr], [sub_from], [ca.vertcat(x, p, tf, c)])[0]
        rows = [at(k.expr / k.scale, x0) for k in ocp.initial_constraints]
        rows += [at(k.expr / k.scale, xf) for k in ocp.final_constraints]
        mayer = [at(t.expr, xf) for t in cn.mayer]
        return ca.Function("boundary", [vb, tf_fixed, c],
                           [ca.vertcat(*rows) if rows else ca.SX(0, 1),
                            ca.vertcat(*mayer) if mayer else ca.SX(0, 1)])

    def _interval_indices(self) -> np.ndarray:
        """Global decision-vector indices of each interval's variables v_k (columns)."""
        sz, sl = self.sizes, self.slices
        N, nx, nz, nu, s, npt = sz["N"], sz["nx"], sz["nz"], sz["nu"], sz["s"], sz["npt"]
        ar = np.arange(self.nw)
        ncu = self.tr.n_control_values
        cols = []
        for k in range(N):
            x_start = ar[sl["x0"]] if k == 0 else \
                sl["Xc"].start + (k - 1) * nx * s + (s - 1) * nx + np.arange(nx)
            cols.append(np.concatenate([
                x_start, sl["Xc"].start + k * nx * s + np.arange(nx * s),
                sl["Z"].start + k * nz * npt + np.arange(nz * npt),
                sl["U"].start + k * nu + np.arange(nu * ncu), ar[sl["p"]], ar[sl["tf"]]]))
        return np.array(cols, dtype=int).T.reshape(-1, N)

    def _assemble(self, funs, parallel="serial") -> tuple[dict, dict, ca.Function]:
        """The NLP (f, g), nlpsol's ``grad_f``/``jac_g``/``hess_lag`` and the objective's
        terms as MX graphs calling the interval and boundary functions ``funs`` mapped over
        the mesh."""
        N, ngk = self.sizes["N"], self.ngk
        W, C, LAM, SIG = _asm.symbols(self.nw, self.n_constants, self.ng)
        m = _asm.mapped_calls(funs, self.placement, W, C, ca.reshape(LAM[:ngk * N], ngk, N),
                              LAM[ngk * N:], SIG, self.mesh, self.ocp.final_time_bounds[0],
                              parallel)
        lagrange = ca.sum2(m.quad) if self.canon.lagrange else ca.MX(0, 1)
        terms = ca.vertcat(lagrange, m.mayer)
        g = ca.vertcat(ca.vec(m.G), m.gb)
        f = ca.sum1(terms) if terms.numel() else ca.MX(0)
        sm = self.scatter_maps
        nlp = {"x": W, "p": C, "f": f, "g": g}
        derivs = _asm.nlp_derivatives(W, C, SIG, LAM, f, g, sm.gradient(m.grad_nz),
                                      sm.jacobian(m.jac_nz), sm.hessian(m.hess_nz))
        return nlp, derivs, ca.Function("terms", [W, C], [terms])

    def unpack(self, w_scaled) -> dict:
        """Numeric blocks by name from a scaled decision vector (physical units)."""
        sz, sl = self.sizes, self.slices
        w = np.asarray(w_scaled, dtype=float).ravel() * self.w_scale
        N, nx, nz, nu, s, npt = sz["N"], sz["nx"], sz["nz"], sz["nu"], sz["s"], sz["npt"]
        tf = float(w[sl["tf"]][0]) if self.ocp.time_is_free else self.ocp.final_time_bounds[0]
        # column-major reshapes, as casadi's reshape
        Xc = w[sl["Xc"]].reshape(N, s, nx)
        Z = w[sl["Z"]].reshape(N, npt, nz)
        U = w[sl["U"]].reshape(sz["nU"], nu)
        return {"tf": tf, "p": w[sl["p"]], "x0": w[sl["x0"]], "Xc": Xc, "Z": Z, "U": U}

    def pack(self, tf, p, x0, Xc, Z, U) -> np.ndarray:
        """Scaled decision vector from physical blocks (inverse of ``unpack``)."""
        w = np.concatenate([[tf] if self.ocp.time_is_free else [], np.ravel(p), np.ravel(x0),
                            np.ravel(Xc), np.ravel(Z), np.ravel(U)])
        return w / self.w_scale

    # ---- times of the unknowns -----------------------------------------------------------
    def state_times(self, tf) -> np.ndarray:
        xi = self.mesh.starts[:, None] + self.tr.state_points[None, :] * self.mesh.lengths[:, None]
        return tf * np.concatenate([[0.0], xi.ravel()])

    def point_times(self, tf) -> np.ndarray:
        m = self.mesh
        return tf * (m.starts[:, None] + self.tr.points[None, :] * m.lengths[:, None])

    def control_times(self, tf) -> np.ndarray:
        if self.tr.controls == "constant":
            return tf * (self.mesh.starts + 0.5 * self.mesh.lengths)
        return tf * self.mesh.breakpoints

    # ---- solver ---------------------------------------------------------------------------
    def _compiled_functions(self, jit, jit_cache, jit_flags):
        """(nlp, derivative options) calling the compiled interval and boundary functions, or
        None (with a message) when they are not available. ``jit=True`` compiles now (seconds,
        once per problem structure) and warns if it cannot; ``jit='auto'`` uses a cached
        library, otherwise starts compiling it in the background and solves interpreted;
        ``jit='cached'`` uses a cached library, otherwise solves interpreted (no compiling)."""
        if self._compiled is not None:
            return self._compiled
        cache = Path(jit_cache) if jit_cache else _jit.default_cache()
        flags = list(jit_flags)
        if jit in ("auto", "cached"):
            target = _jit.library_path(self._sx_funs, cache, flags)
            if not target.exists() and jit == "cached":
                self._jit_fallback("JIT: no compiled library in the cache (solver.jit: true "
                                   "compiles one); using the interpreted NLP", jit)
                return None
            if not target.exists():
                ok, info = _jit.jit_available()
                if not ok:
                    self._jit_fallback(f"JIT unavailable ({info}); using the interpreted NLP",
                                       jit)
                    return None
                if not self._background_started:
                    self._background_started = True
                    try:
                        self.messages.append(_jit.compile_in_background(self._sx_funs, cache, info,
                                                                    flags))
                    except OSError as exc:
                        self._jit_fallback(f"JIT: background compilation failed ({exc})", jit)
                return None
            so = target
        else:
            info = self._compiler(jit)
            if info is None:
                return None
            try:
                so = _jit.compile_functions(self._sx_funs, cache, info, flags)
            except Exception as exc:  # a broken toolchain must not stop the solve
                self._jit_fallback(f"JIT compilation failed ({exc}); using the interpreted NLP",
                                   jit)
                return None
        try:
            ext = {name: ca.external(f.name(), str(so)) for name, f in self._sx_funs.items()}
            nlp, derivs, terms = self._assemble(ext, self.map_parallelization)
            self._compiled, self._compiled_terms = (nlp, derivs), terms
        except Exception as exc:  # e.g. a truncated or foreign library in the cache
            self._jit_fallback(f"JIT: cannot load {so} ({exc}); using the interpreted NLP", jit)
            return None
        self.messages.append(f"JIT: interval functions compiled in {so}")
        return self._compiled

    def _whole_compiled_solver(self, opts, jit, jit_cache, jit_flags):
        """The plain (whole-SX) NLP compiled as one library (cross-checks only)."""
        info = self._compiler(jit)
        if info is None:
            return None
        try:
            nlpf = ca.Function("nlp", [self._nlp["x"], self._nlp["p"]],
                               [self._nlp["f"], self._nlp["g"]])
            digest = hashlib.sha256((ca.__version__ + self.assembly + repr(jit_flags)
                                     + nlpf.serialize()).encode()).hexdigest()[:20]
            cache = Path(jit_cache) if jit_cache else _jit.default_cache()
            so = cache / f"nlp_{digest}.so"
            if not so.exists():
                base = ca.nlpsol("nlp", "ipopt", self._nlp, opts)
                so = _jit.compile_nlp(base, digest, cache, info, jit_flags)
            solver = ca.nlpsol("nlp", "ipopt", str(so), opts)
            self.messages.append(f"JIT: using compiled NLP {so}")
            return solver
        except Exception as exc:
            self._jit_fallback(f"JIT compilation failed ({exc}); using the interpreted NLP",
                               jit)
            return None

    def solve(self, guess=None, solver_options: dict | None = None, jit: bool | str = False,
              jit_cache=None, jit_flags=("-O1",), constants: dict | None = None,
              callback=None, warm_start: bool = True,
              initial_point: tuple | None = None, bounds: tuple | None = None,
              solver: str = "ipopt") -> "Solution":
        """Solve with Ipopt. ``guess``: None, a Solution, a callable t -> {name: value} or a
        dict of time samples {'t': ..., name: ..., 'final_time': ...}; ``constants`` overrides
        the values of ``ocp.constant`` symbols; ``callback(iteration, objective, inf_pr, inf_du)``.
        ``jit``: True compiles the interval and boundary functions and their derivatives with
        the system C compiler (cached on disk, see ``_jit.compile_functions``) and warns if that
        is impossible; ``'auto'`` does the same but only notes a fallback in ``messages``
        (``'cached'``: only a library already in the cache, never a compile);
        False evaluates them in casadi's SX virtual machine. ``initial_point``: a primal-dual
        point (scaled w, lam_x, lam_g) to start from instead of ``guess`` (a predictor's);
        ``bounds``: (lbw, ubw, lbg, ubg) of the scaled NLP in place of its own (a corrector that
        holds an active set); the Solution's violation is still measured against its own.
        ``solver='fatrop'``: Fatrop on the stage-wise layout (``ocp/fatrop.py``; primal start
        only, ``tol``/``max_iter`` of ``solver_options``; needs a C compiler).
        """
        if solver == "fatrop":
            return self._solve_fatrop(guess, solver_options or {}, jit_cache, jit_flags,
                                      constants, initial_point)
        if solver != "ipopt":
            raise InputError("must be 'ipopt' or 'fatrop'", field="solver.name")
        res, stats, cval, build_extra, solve_s = run_ipopt(
            self, self.constant_vector(constants), guess, solver_options, jit, jit_cache,
            jit_flags, callback, warm_start, initial_point, bounds)
        return Solution.from_nlp(self, res, stats, cval, build_s=self.build_s + build_extra,
                                  solve_s=solve_s)

    def _solve_fatrop(self, guess, options, jit_cache, jit_flags, constants, initial_point):
        t0 = time.perf_counter()
        if self._fatrop is None:
            self._fatrop = _fatrop.FatropSolver(self, jit_cache, jit_flags)
        cval = self.constant_vector(constants)
        w0 = np.clip(np.asarray(initial_point[0], dtype=float), self.lbw, self.ubw) \
            if initial_point is not None else self.initial_guess(guess)[0]
        fopts = {"tol": float(options.get("tol", 1e-8)),
                 "max_iter": int(options.get("max_iter", 1000)), "print_level": 0}
        build_extra = time.perf_counter() - t0
        t1 = time.perf_counter()
        res, stats = self._fatrop(w0, cval, fopts)
        solve_s = time.perf_counter() - t1
        # Fatrop's return_status is a number; say it as Ipopt would where it succeeded
        stats["return_status"] = "Solve_Succeeded" if stats.get("success") else \
            f"fatrop: {stats.get('unified_return_status', stats.get('return_status'))}"
        return Solution.from_nlp(self, res, stats, cval, build_s=self.build_s + build_extra,
                                 solve_s=solve_s)

    def phase_layouts(self) -> list[tuple]:
        """(None, mesh, transcription): one phase, unnamed (statements of other names on the
        same mesh and transcription are NLPs of the same structure)."""
        return [(None, self.mesh, self.tr)]

    # ---- initial guess -------------------------------------------------------------------
    def initial_guess(self, guess):
        cn, sz = self.canon, self.sizes
        lam = None
        if isinstance(guess, Solution):
            tf = guess.final_time
            # held at the guess's end beyond its horizon (a final time clipped to new bounds)
            def get(name, t):
                try:
                    return guess.sample(name, np.clip(t, 0.0, tf))
                except KeyError:          # a solution of another statement: init or derived
                    return None
            p_get = guess.parameters
            lam_x, lam_g = guess.multipliers["lam_x"], guess.multipliers["lam_g"]
            same_nlp = (guess.nlp is not None and self.same_structure(guess.nlp)
                        and lam_x is not None and lam_x.size == self.nw
                        and lam_g.size == self.ng)
            if same_nlp and guess.success:
                lam = (lam_x, lam_g)
            if same_nlp and guess.blocks is not None:
                # the same unknowns: take them as they are (what sampling the solution at its
                # own nodes gives, without interpolating every variable on every interval)
                b = guess.blocks
                w0 = self.pack(b["tf"], b["p"], b["x0"], b["Xc"], b["Z"], b["U"])
                return np.clip(w0, self.lbw, self.ubw), lam
        elif guess is None:
            tf = self.ocp.final_time_bounds[2]
            get, p_get = (lambda name, t: None), {}
        elif callable(guess):
            tf = self.ocp.final_time_bounds[2]
            samples = {}

            def get(name, t):
                if name not in samples:
                    samples[name] = None
                vals = [guess(float(ti)) for ti in np.atleast_1d(t)]
                if not vals or name not in vals[0]:
                    return None
                return np.array([np.ravel(v[name]) for v in vals])
            p_get = {}
            probe = guess(0.0)
            tf = float(probe.get("final_time", tf))
            p_get = {v.name: probe[v.name] for v in cn.parameters if v.name in probe}
        elif isinstance(guess, dict):
            if "t" not in guess:
                raise InputError("a sampled guess needs the sample times 't'", field="guess")
            t_samples = np.asarray(guess["t"], dtype=float)
            tf = float(guess.get("final_time", t_samples[-1] if self.ocp.time_is_free
                                 else self.ocp.final_time_bounds[0]))

            def get(name, t):
                if name not in guess:
                    return None
                vals = np.asarray(guess[name], dtype=float).reshape(t_samples.size, -1)
                return np.column_stack([np.interp(t, t_samples, vals[:, i])
                                        for i in range(vals.shape[1])])
            p_get = {v.name: guess[v.name] for v in cn.parameters if v.name in guess}
        else:
            raise InputError("guess must be None, a Solution, a callable or a dict", field="guess")
        if self.ocp.time_is_free:
            lo, hi, _ = self.ocp.final_time_bounds
            tf = float(np.clip(tf, lo, hi))
        else:
            tf = self.ocp.final_time_bounds[0]

        def fill(vars_, t):
            cols = []
            for v in vars_:
                val = get(v.name, t)
                if val is None:
                    val = np.tile(v.init, (len(t), 1))
                cols.append(np.asarray(val, dtype=float).reshape(len(t), v.size))
            return np.hstack(cols) if cols else np.zeros((len(t), 0))
        N, s, npt = sz["N"], sz["s"], sz["npt"]
        ts = self.state_times(tf)
        X = fill(cn.states, ts)
        derived = [v for v in cn.states
                   if v.name in self.ocp.state_guesses and get(v.name, ts[:1]) is None]
        if derived:
            offsets = np.cumsum([0] + [v.size for v in cn.states])
            for v in derived:
                k = cn.states.index(v)
                fn = ca.Function("guess", [cn.x, cn.c], [self.ocp.state_guesses[v.name]])
                vals = np.array(fn.map(len(ts))(X.T, np.tile(cn.c_value[:, None], len(ts)))
                                .full()).T
                X[:, offsets[k]:offsets[k + 1]] = vals.reshape(len(ts), v.size)
        Xc = X[1:].reshape(N, s, sz["nx"])
        Z = fill(cn.algebraics, self.point_times(tf).ravel()).reshape(N, npt, sz["nz"])
        U = fill(cn.controls, self.control_times(tf))
        p = np.concatenate([np.ravel(p_get.get(v.name, v.init)) for v in cn.parameters]) \
            if cn.parameters else np.zeros(0)
        w0 = self.pack(tf, p, X[0], Xc, Z, U)
        return np.clip(w0, self.lbw, self.ubw), lam


def transcribe(ocp, transcription: Transcription | None = None, intervals=60,
               assembly: str = "mapped") -> CollocationNLP:
    """Build the NLP once (reuse it for sweeps: ``nlp.solve(guess=..., constants=...)``)."""
    return CollocationNLP(ocp, transcription, intervals, assembly)


def solve(ocp, transcription: Transcription | None = None, intervals=60, guess=None,
          solver_options: dict | None = None, jit: bool = False, assembly: str = "mapped",
          callback=None, constants: dict | None = None, **kwargs) -> "Solution":
    """Transcribe ``ocp`` on ``intervals`` (a count, breakpoints or a Mesh) and solve it."""
    nlp = CollocationNLP(ocp, transcription, intervals, assembly)
    return nlp.solve(guess=guess, solver_options=solver_options, jit=jit, callback=callback,
                     constants=constants, **kwargs)


