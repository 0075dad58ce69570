"""The mapped assembly of a collocation NLP's exact derivatives, shared by every layout of it.

The SX functions of ONE interval and of the boundary, with their exact derivatives (sparse
Jacobian, gradient of the quadrature, upper-triangular Hessian of the Lagrangian), are
``map``-ped over the mesh and called once from an MX graph (:func:`mapped_calls`); their local
nonzeros go to the global sparse matrices through constant 0/1 matrices computed once from the
sparsity patterns (:func:`scatter`, :func:`gather`). ``CollocationNLP`` (``ocp/nlp.py``) lays
the unknowns and rows out block by block, ``FatropLayout`` (``ocp/fatrop.py``) stage by stage;
both describe their layout by where each interval's unknowns and rows stand
(:class:`IntervalPlacement`). ``MultiPhaseNLP`` (``ocp/phases/nlp.py``) puts whole NLPs (its
phases) and its linkage rows side by side (:class:`BlockPlacement`, :func:`block_calls`); every
layout's derivative functions are scattered by one :class:`ScatterMaps` and handed to the
solver as one dict (:func:`nlp_derivatives`). The continuation's KKT tangent
(``ocp/continuation.py``) takes the Lagrangian gradient (:func:`lagrangian_gradient`) and the
KKT system (:class:`KKTLinearisation`) from here too.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["triplets", "scatter", "gather", "IntervalPlacement", "BlockPlacement",
           "ScatterMaps", "symbols", "interval_derivatives", "mapped_calls", "block_calls",
           "nlp_derivatives", "lagrangian_gradient", "KKTLinearisation", "to_scipy"]


def triplets(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the structural nonzeros of ``sp``, in casadi's (column-major)
    order."""
    r, c = sp.get_triplet()
    return np.array(r, dtype=int), np.array(c, dtype=int)


def scatter(n_rows: int, n_cols: int, rows, cols, local=None, upper: bool = False):
    """Sparsity of a global ``n_rows`` × ``n_cols`` matrix and the constant 0/1 matrix taking a
    vector of local nonzeros to its nonzeros.

    Parameters
    ----------
    rows, cols : array of int
        Global position of each entry.
    local : array of int, optional
        Which local nonzero each entry takes (default: entry i takes nonzero i); one local
        nonzero may go to several entries (both halves of a symmetric matrix).
    upper : bool
        Fold every entry into the upper triangle (a triangular Hessian's global form).

    Entries landing on the same global position are summed.
    """
    rows, cols = np.asarray(rows, dtype=int), np.asarray(cols, dtype=int)
    if upper:
        rows, cols = np.minimum(rows, cols), np.maximum(rows, cols)
    local = np.arange(rows.size) if local is None else np.asarray(local, dtype=int)
    sp = ca.Sparsity.triplet(n_rows, n_cols, rows.tolist(), cols.tolist())
    gr, gc = triplets(sp)
    pos = np.searchsorted(gc * n_rows + gr, cols * n_rows + rows)
    n_local = int(local.max()) + 1 if local.size else 0
    A = ca.DM.triplet(pos.tolist(), local.tolist(), [1.0] * pos.size, sp.nnz(), n_local)
    return sp, ca.sparsify(A)


def gather(n: int, rows) -> ca.DM:
    """The 0/1 matrix (n × len(rows)) adding local entry i into global entry ``rows[i]``."""
    rows = np.asarray(rows, dtype=int)
    return ca.sparsify(ca.DM.triplet(rows.tolist(), list(range(rows.size)), [1.0] * rows.size,
                                     n, rows.size))


@dataclass
class IntervalPlacement:
    """Where a layout puts the interval and boundary functions' unknowns and rows.

    Attributes
    ----------
    idx : (nv, N) array of int
        Global index of each of interval k's unknowns (column k).
    idx_b : array of int
        Global index of each boundary unknown [x(0), x(t_f), p, t_f].
    row_start : (N,) array of int
        Global row of interval k's first row (its rows are consecutive).
    rows_b : array of int
        Global row of each boundary row (initial, then final constraints).
    """
    idx: np.ndarray
    idx_b: np.ndarray
    row_start: np.ndarray
    rows_b: np.ndarray

    @property
    def intervals(self) -> int:
        return self.idx.shape[1]

    def jacobian_entries(self, funs) -> tuple[np.ndarray, np.ndarray]:
        """Global (rows, columns) of the mapped Jacobian nonzeros, interval after interval (each
        in its local order), then the boundary's: the order :func:`mapped_calls` returns."""
        N = self.intervals
        r, c = triplets(funs["interval_jac"].sparsity_out(0))
        rb, cb = triplets(funs["boundary_jac"].sparsity_out(0))
        k = np.repeat(np.arange(N), r.size)
        return (np.concatenate([self.row_start[k] + np.tile(r, N), self.rows_b[rb]]),
                np.concatenate([self.idx[np.tile(c, N), k], self.idx_b[cb]]))

    def hessian_entries(self, funs) -> tuple[np.ndarray, np.ndarray]:
        """Global (rows, columns) of the mapped upper-triangular Hessian nonzeros."""
        N = self.intervals
        r, c = triplets(funs["interval_hess"].sparsity_out(0))
        rb, cb = triplets(funs["boundary_hess"].sparsity_out(0))
        k = np.repeat(np.arange(N), r.size)
        return (np.concatenate([self.idx[np.tile(r, N), k], self.idx_b[rb]]),
                np.concatenate([self.idx[np.tile(c, N), k], self.idx_b[cb]]))

    def gradient_entries(self) -> np.ndarray:
        """Global index of each mapped (dense) gradient entry."""
        return np.concatenate([self.idx.ravel(order="F"), self.idx_b])


@dataclass
class MappedCalls:
    """The MX results of the interval and boundary functions mapped over the mesh: constraint
    rows ``G`` (one column per interval) and ``gb``, quadratures ``quad``, Mayer terms
    ``mayer``, and the derivatives' local nonzeros as column vectors in the order of
    :class:`IntervalPlacement` (``jac_nz``, ``grad_nz``, ``hess_nz``)."""
    G: ca.MX
    quad: ca.MX
    gb: ca.MX
    mayer: ca.MX
    jac_nz: ca.MX
    grad_nz: ca.MX
    hess_nz: ca.MX


@dataclass
class Block:
    """One block of a layout of whole NLPs side by side: the global index of each of its
    unknowns (``columns``), its first global row (its rows are consecutive), its derivative
    functions in nlpsol's convention (``jac_g`` (x, p) -> (g, J); ``hess_lag`` (x, p, lam_f,
    lam_g) -> upper-triangular H; ``grad_f`` (x, p) -> (f, grad) where it has an objective)
    and its row count."""
    columns: np.ndarray
    row_start: int
    derivs: dict
    n_rows: int


@dataclass
class BlockPlacement:
    """Where a layout of whole NLPs (a multi-phase NLP's phases, its linkage rows) puts each
    block's unknowns and rows; the counterpart of :class:`IntervalPlacement` for blocks."""
    blocks: list

    def jacobian_entries(self) -> tuple[np.ndarray, np.ndarray]:
        """Global (rows, columns) of the blocks' Jacobian nonzeros, block after block (each in
        its local order): the order :func:`block_calls` returns."""
        rows, cols = [], []
        for b in self.blocks:
            r, c = triplets(b.derivs["jac_g"].sparsity_out(1))
            rows.append(b.row_start + r)
            cols.append(b.columns[c])
        return np.concatenate(rows), np.concatenate(cols)

    def hessian_entries(self) -> tuple[np.ndarray, np.ndarray]:
        """Global (rows, columns) of the blocks' upper-triangular Hessian nonzeros."""
        rows, cols = [], []
        for b in self.blocks:
            r, c = triplets(b.derivs["hess_lag"].sparsity_out(0))
            rows.append(b.columns[r])
            cols.append(b.columns[c])
        return np.concatenate(rows), np.concatenate(cols)

    def gradient_entries(self) -> np.ndarray:
        """Global index of each (dense) objective-gradient entry of the blocks that have an
        objective."""
        return np.concatenate([b.columns for b in self.blocks if "grad_f" in b.derivs])


@dataclass
class ScatterMaps:
    """The global sparsity of the Jacobian and the upper-triangular Hessian of a layout and the
    constant 0/1 matrices taking its local nonzeros (in the order of its placement's entries)
    to the global ones; computed once from the sparsity patterns (they do not depend on how the
    functions are evaluated, interpreted or compiled)."""
    spJ: ca.Sparsity
    AJ: ca.DM
    Agrad: ca.DM
    spH: ca.Sparsity
    AH: ca.DM

    @classmethod
    def of(cls, ng: int, nw: int, place, funs=None) -> "ScatterMaps":
        """From a placement of ``nw`` unknowns and ``ng`` rows: an :class:`IntervalPlacement`
        and the interval functions ``funs`` it places, or a :class:`BlockPlacement`."""
        args = () if funs is None else (funs,)
        return cls.from_entries(ng, nw, place.jacobian_entries(*args),
                                place.gradient_entries(), place.hessian_entries(*args))

    @classmethod
    def from_entries(cls, ng: int, nw: int, jacobian, gradient, hessian, hessian_local=None,
                     upper: bool = True) -> "ScatterMaps":
        """From global positions: ``jacobian`` and ``hessian`` (rows, columns) of each local
        nonzero, ``gradient`` the global index of each gradient entry; ``hessian_local``: which
        local Hessian nonzero each entry takes (a full symmetric Hessian from a triangular one,
        ``upper=False``), see :func:`scatter`."""
        spJ, AJ = scatter(ng, nw, *jacobian)
        Agrad = gather(nw, gradient)
        spH, AH = scatter(nw, nw, *hessian, hessian_local, upper=upper)
        return cls(spJ, AJ, Agrad, spH, AH)

    def jacobian(self, jac_nz):
        return ca.MX(self.spJ, ca.mtimes(self.AJ, jac_nz))

    def gradient(self, grad_nz):
        return ca.mtimes(self.Agrad, grad_nz)

    def hessian(self, hess_nz):
        return ca.MX(self.spH, ca.mtimes(self.AH, hess_nz))


def interval_derivatives(F: ca.Function, Fb: ca.Function) -> dict:
    """The SX Functions of ONE interval (``F``: rows and quadratures of v_k) and of the boundary
    (``Fb``: rows and Mayer terms of [x(0), x(t_f), p, t_f]) with their exact derivatives
    (sparse Jacobian, gradient of the quadrature, upper-triangular Hessian of the Lagrangian):
    generated once, whatever the number of intervals (what :func:`mapped_calls` maps)."""
    v, a_xi0, a_dxi, a_tff, a_c = F.sx_in()
    Gk, quadk = F(v, a_xi0, a_dxi, a_tff, a_c)
    lam = ca.SX.sym("lam", Gk.numel())
    sigma = ca.SX.sym("sigma")
    qk = ca.sum1(quadk) if quadk.numel() else ca.SX(0)
    base = [v, a_xi0, a_dxi, a_tff, a_c]
    # (the Hessian first: under JIT the largest translation unit starts compiling first)
    funs = {"interval_hess": ca.Function(
                "interval_hess", base + [lam, sigma],
                [ca.triu(ca.hessian(sigma * qk + ca.dot(lam, Gk), v)[0])]),
            "interval_jac": ca.Function("interval_jac", base, [ca.jacobian(Gk, v)]),
            "interval": F,
            "interval_grad": ca.Function("interval_grad", base, [ca.gradient(qk, v)])}
    vb, b_tff, b_c = Fb.sx_in()
    gb, mb = Fb(vb, b_tff, b_c)
    lamb = ca.SX.sym("lamb", gb.numel())
    mbs = ca.sum1(mb) if mb.numel() else ca.SX(0)
    funs.update({
        "boundary": Fb,
        "boundary_jac": ca.Function("boundary_jac", [vb, b_tff, b_c], [ca.jacobian(gb, vb)]),
        "boundary_grad": ca.Function("boundary_grad", [vb, b_tff, b_c],
                                     [ca.gradient(mbs, vb)]),
        "boundary_hess": ca.Function(
            "boundary_hess", [vb, b_tff, b_c, lamb, sigma],
            [ca.triu(ca.hessian(sigma * mbs + ca.dot(lamb, gb), vb)[0])])})
    return funs


def nlp_derivatives(W, C, SIG, LAM, f, g, grad, jac, hess) -> dict:
    """nlpsol's ``grad_f``, ``jac_g`` and ``hess_lag`` options of a layout's MX graph (``W``
    unknowns, ``C`` constants, ``SIG`` the objective's factor, ``LAM`` the row multipliers)."""
    return {"grad_f": ca.Function("nlp_grad_f", [W, C], [f, grad], ["x", "p"], ["f", "grad"]),
            "jac_g": ca.Function("nlp_jac_g", [W, C], [g, jac], ["x", "p"], ["g", "jac"]),
            "hess_lag": ca.Function("nlp_hess_l", [W, C, SIG, LAM], [hess],
                                    ["x", "p", "lam_f", "lam_g"], ["hess"])}


def symbols(nw: int, nc: int, ng: int) -> tuple[ca.MX, ca.MX, ca.MX, ca.MX]:
    """MX symbols of a layout's unknowns (``nw``), the constants (``nc``), the row multipliers
    (``ng``) and the objective's factor σ."""
    return (ca.MX.sym("w", nw), ca.MX.sym("c", nc), ca.MX.sym("lam_g", ng),
            ca.MX.sym("lam_f"))


def mapped_calls(funs, place: IntervalPlacement, W, C, lam_k, lam_b, sigma, mesh, tff,
                 parallel: str = "serial") -> MappedCalls:
    """Call ``funs`` (the interval and boundary functions with their derivatives, see
    ``CollocationNLP.symbolic_interval_functions``) on the unknowns ``W`` as ``place`` lays
    them out.

    Parameters
    ----------
    W, C : MX
        The layout's unknowns and the NLP constants.
    lam_k : MX (ngk × N)
        Each interval's row multipliers (column k); ``lam_b`` the boundary rows'.
    sigma : MX
        The objective's factor in the Lagrangian.
    mesh : Mesh
        The intervals on [0, 1]; ``tff`` the final time when it is fixed [s].
    """
    N = place.intervals
    xi0, dxi = ca.DM(mesh.starts).T, ca.DM(mesh.lengths).T
    V = ca.reshape(W[place.idx.ravel(order="F").tolist()], place.idx.shape[0], N)
    Vb = W[place.idx_b.tolist()]
    G, quad = funs["interval"].map(N, parallel)(V, xi0, dxi, tff, C)
    gb, mayer = funs["boundary"](Vb, tff, C)
    Jm = funs["interval_jac"].map(N, parallel)(V, xi0, dxi, tff, C)
    Gm = funs["interval_grad"].map(N, parallel)(V, xi0, dxi, tff, C)
    Hm = funs["interval_hess"].map(N, parallel)(V, xi0, dxi, tff, C, lam_k, sigma)
    Jb = funs["boundary_jac"](Vb, tff, C)
    Gb = funs["boundary_grad"](Vb, tff, C)
    Hb = funs["boundary_hess"](Vb, tff, C, lam_b, sigma)
    return MappedCalls(G, quad, gb, mayer, ca.vertcat(ca.vec(Jm.nz[:]), ca.vec(Jb.nz[:])),
                       ca.vertcat(ca.vec(ca.densify(Gm)), ca.densify(Gb)),
                       ca.vertcat(ca.vec(Hm.nz[:]), ca.vec(Hb.nz[:])))


@dataclass
class BlockCalls:
    """The MX results of a :class:`BlockPlacement`'s derivative functions on their slices of
    the unknowns: the objective ``f`` (the sum of the blocks'), the rows ``g`` (stacked), and
    the local nonzeros as column vectors in the order of the placement's entries."""
    f: ca.MX
    g: ca.MX
    jac_nz: ca.MX
    grad_nz: ca.MX
    hess_nz: ca.MX


def block_calls(place: BlockPlacement, W, C, constant_columns: list, LAM, SIG) -> BlockCalls:
    """Call each block's derivative functions on its unknowns ``W[columns]`` and its constants
    ``C[constant_columns[i]]`` (None: all of ``C``), with its rows' multipliers of ``LAM``; f and
    g come from the same calls as their derivatives (one pass)."""
    fs, gs, grads, jac_nz, hess_nz = [], [], [], [], []
    for b, cols in zip(place.blocks, constant_columns):
        Wk = W[b.columns.tolist()] if b.columns.size else type(W)(0, 1)
        Ck = C if cols is None else (C[cols.tolist()] if cols.size else type(W)(0, 1))
        d = b.derivs
        if "grad_f" in d:
            fk, gradk = d["grad_f"](Wk, Ck)
            fs.append(fk)
            grads.append(ca.densify(gradk))
        gk, jack = d["jac_g"](Wk, Ck)
        gs.append(gk)
        jac_nz.append(jack.nz[:])
        hess_nz.append(d["hess_lag"](Wk, Ck, SIG, LAM[b.row_start:b.row_start + b.n_rows]).nz[:])
    # nonzeros as columns: .nz[:] of a one-row matrix is a row (casadi keeps its shape)
    return BlockCalls(ca.densify(sum(fs[1:], fs[0])), ca.vertcat(*gs),
                      ca.vertcat(*[ca.vec(v) for v in jac_nz]), ca.vertcat(*grads),
                      ca.vertcat(*[ca.vec(v) for v in hess_nz]))


def lagrangian_gradient(nlp: dict, derivs: dict, lam_g, sigma=1.0):
    """∇_w (σ f + λᵀ g) of the NLP expressions ``nlp`` (``x``, ``p``, ``f``, ``g``): from the
    derivative functions ``derivs`` (``grad_f``, ``jac_g``) where there are some, without
    differentiating the mapped graph, else by casadi's AD of the expressions."""
    x, p = nlp["x"], nlp["p"]
    if derivs:
        return sigma * derivs["grad_f"](x, p)[1] + ca.mtimes(derivs["jac_g"](x, p)[1].T, lam_g)
    return ca.gradient(sigma * nlp["f"] + ca.dot(lam_g, nlp["g"]), x)


class KKTLinearisation:
    """The KKT equations of an NLP linearised at (w, c, λ_g), as one casadi Function: the KKT
    matrix on a fixed sparsity

        K = [ H   Jᵀ ]      H = ∇²_ww (f + λ_gᵀ g) (both triangles),  J = ∂g/∂w,
            [ J   0  ]

    (the whole diagonal structural; CSC arrays ``indptr``, ``indices`` of n × n,
    n = n_w + n_g) and the derivatives of ∇_w L and g along a direction dc of the constants.

    Parameters
    ----------
    nlp : dict
        The NLP expressions (``x``, ``p``, ``f``, ``g``).
    derivs : dict
        The derivative functions the solver calls (``jac_g``, upper-triangular ``hess_lag``;
        possibly compiled), or empty: the expressions are differentiated.
    symbolic : dict
        The same functions as casadi expressions (``CollocationNLP.derivative_functions``):
        compiled functions have no derivatives along c.
    """

    def __init__(self, nlp: dict, derivs: dict, symbolic: dict, ng: int):
        W, C = nlp["x"], nlp["p"]
        lam = type(W).sym("lam_g", ng)
        dc = type(W).sym("dc", C.numel())
        if derivs:
            Hu = derivs["hess_lag"](W, C, 1.0, lam)
            J = derivs["jac_g"](W, C)[1]
        else:
            Hu = ca.triu(ca.hessian(nlp["f"] + ca.dot(lam, nlp["g"]), W)[0])
            J = ca.jacobian(nlp["g"], W)
        nw = W.numel()
        H = Hu + ca.triu(Hu, False).T          # the strict upper triangle mirrored
        K = ca.blockcat([[H, J.T], [J, type(W)(ng, ng)]])
        # one forward sweep along dc for both (they share the interval functions' derivatives)
        d_grad_g = ca.jtimes(ca.vertcat(lagrangian_gradient(nlp, symbolic, lam), nlp["g"]), C,
                             dc)
        self.function = ca.Function(
            "kkt_linearisation", [W, C, lam, dc],
            [ca.vec(K.nz[:]) if K.nnz() else type(W)(0, 1), d_grad_g[:nw], d_grad_g[nw:]],
            ["w", "c", "lam_g", "dc"], ["K", "dgrad_l", "dg"])
        # called through casadi's buffer interface: numpy arrays in and out without copies
        # (converting 10^5 nonzeros to and from DM costs tens of milliseconds)
        self._buffer, self._evaluate = self.function.buffer()
        self._out = [np.zeros(K.nnz()), np.zeros(nw), np.zeros(ng)]
        for i, o in enumerate(self._out):
            self._buffer.set_res(i, memoryview(o))
        self.n = n = nw + ng
        r, c = triplets(K.sparsity())
        d = np.arange(n)
        sp = ca.Sparsity.triplet(n, n, np.concatenate([r, d]).tolist(),
                                 np.concatenate([c, d]).tolist())
        self.sparsity = sp
        self.indptr = np.array(sp.colind(), dtype=np.int64)
        self.indices = np.array(sp.row(), dtype=np.int64)
        cols = np.repeat(np.arange(n), np.diff(self.indptr))
        self._where = np.searchsorted(cols * n + self.indices, c * n + r)

        self._parts = (W, C, lam, K, nlp, derivs)
        self._newton = None

    def residual(self, w, c, lam_g):
        """(nonzeros of K in the order of ``indptr``/``indices``, ∇_w (f + λ_gᵀ g), g) at
        (w, c, λ_g): the matrix and the residual of a Newton step on the KKT equations (one
        call of the derivative functions; built on first use, without the derivatives along
        the constants)."""
        if self._newton is None:
            W, C, lam, K, nlp, derivs = self._parts
            if derivs:
                g, J = derivs["jac_g"](W, C)
                grad = derivs["grad_f"](W, C)[1] + ca.mtimes(J.T, lam)
            else:
                g = nlp["g"]
                grad = ca.gradient(nlp["f"] + ca.dot(lam, g), W)
            fun = ca.Function("kkt_residual", [W, C, lam],
                              [ca.vec(K.nz[:]) if K.nnz() else type(W)(0, 1), grad, g],
                              ["w", "c", "lam_g"], ["K", "grad_l", "g"])
            buf, ev = fun.buffer()
            outs = [np.zeros(K.nnz()), np.zeros(W.numel()), np.zeros(lam.numel())]
            for i, o in enumerate(outs):
                buf.set_res(i, memoryview(o))
            self._newton = (fun, buf, ev, outs)
        _, buf, ev, outs = self._newton
        args = [np.ascontiguousarray(a, dtype=float) for a in (w, c, lam_g)]
        for i, a in enumerate(args):
            buf.set_arg(i, memoryview(a))
        ev()
        k, grad, g = outs
        out = np.zeros(self.indices.size)
        out[self._where] = k
        return out, grad.copy(), g.copy()

    def __call__(self, w, c, lam_g, dc):
        """(nonzeros of K in the order of ``indptr``/``indices``, ∂(∇_w L)/∂c · dc,
        ∂g/∂c · dc) at (w, c, λ_g)."""
        args = [np.ascontiguousarray(a, dtype=float) for a in (w, c, lam_g, dc)]
        for i, a in enumerate(args):
            self._buffer.set_arg(i, memoryview(a))
        self._evaluate()
        k, dgrad, dg = self._out
        out = np.zeros(self.indices.size)
        out[self._where] = k
        return out, dgrad.copy(), dg.copy()


def to_scipy(M):
    """A casadi matrix as a scipy CSC matrix (its structural nonzeros kept)."""
    import scipy.sparse as sp
    M = ca.DM(M)
    spM = M.sparsity()
    return sp.csc_matrix((np.array(M.nonzeros()), np.array(spM.row()),
                          np.array(spM.colind())), shape=M.shape)
