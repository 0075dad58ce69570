"""Parametric sensitivity of a converged collocation NLP: the derivative of its solution with
respect to the OCP constants, by the implicit-function theorem on the KKT system, and the
derivative of its optimal objective alone by the envelope theorem (one gradient, any NLP of the
engine)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ski_ocp.ocp import assembly as _asm


def parametric_sensitivity(sol, active_tol: float = 1e-6) -> dict:
    """d(solution)/d(constants) of a converged collocation NLP by the implicit-function theorem.

    At a KKT point with strict complementarity, the active set (equality rows, inequality rows
    and variable bounds whose multipliers exceed ``active_tol``) is locally constant, and
    differentiating  ∇_w L(w, λ; c) = 0,  g_A(w; c) = 0  (bound-active variables fixed) gives

        [ H_FF   J_AFᵀ ] [dw_F]      [ ∂(∇_w L)/∂c |_F ]
        [ J_AF   0     ] [dλ_A] = −  [ ∂g_A/∂c         ]

    with H the Hessian of the Lagrangian f + λᵀg, J the constraint Jacobian — the very
    functions Ipopt used. Collocation repeats some path-constraint rows at shared points, so
    the active Jacobian can lose rank; a tiny regularisation (1e-9 on the multiplier block,
    1e-10 on H) returns the least-norm multipliers without changing dw. CasADi's own nlpsol
    derivative fails on this NLP (mapped MX with user-supplied derivatives), hence this
    explicit form.

    Returns the derivatives of every objective term w.r.t. every constant (``dterms_dc``,
    terms × constants), of the objective (``dJ_dc``) and the envelope theorem's ∂L/∂c at the
    solution (``envelope_dJ_dc``, an independent check of ``dJ_dc``).
    """
    # scipy on first use: the envelope sensitivity below, which every whole jump with torque
    # generators reports, needs none
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    nlp, b = sol.nlp, sol.blocks
    w = np.asarray(nlp.pack(b["tf"], b["p"], b["x0"], b["Xc"], b["Z"], b["U"])).ravel()
    c, lam_g, lam_x = sol.constant_values, sol.multipliers["lam_g"], sol.multipliers["lam_x"]
    W, C, f, g = nlp.symbolic["x"], nlp.symbolic["p"], nlp.symbolic["f"], nlp.symbolic["g"]
    lam = ca.MX.sym("lam", nlp.ng) if isinstance(W, ca.MX) else ca.SX.sym("lam", nlp.ng)
    L = f + ca.dot(lam, g)
    deriv = nlp.derivative_functions or {}
    if "hess_lag" in deriv and "jac_g" in deriv:
        H = _asm.to_scipy(deriv["hess_lag"](w, c, 1.0, lam_g))
        J = _asm.to_scipy(deriv["jac_g"](w, c)[1])
    else:
        H = _asm.to_scipy(ca.Function("H", [W, C, lam], [ca.hessian(L, W)[0]])(w, c, lam_g))
        J = _asm.to_scipy(ca.Function("J", [W, C], [ca.jacobian(g, W)])(w, c))
    if sp.tril(H, -1).nnz == 0 and sp.triu(H, 1).nnz:   # upper triangle only
        H = H + sp.triu(H, 1).T
    terms = nlp.terms_fun(W, C)
    F = ca.Function("sens_c", [W, C, lam],
                    [ca.jacobian(ca.gradient(L, W), C), ca.jacobian(g, C), ca.jacobian(L, C),
                     ca.jacobian(terms, W), ca.jacobian(terms, C)])
    B, Gc, Lc, Tw, Tc = [np.array(ca.DM(x)) for x in F(w, c, lam_g)]
    eq = nlp.lbg == nlp.ubg
    active = eq | (np.abs(lam_g) > active_tol)
    fixed = np.abs(lam_x) > active_tol
    Fi, Ai = np.where(~fixed)[0], np.where(active)[0]
    K = sp.bmat([[H[Fi][:, Fi] + 1e-10 * sp.eye(Fi.size), J[Ai][:, Fi].T],
                 [J[Ai][:, Fi], -1e-9 * sp.eye(Ai.size)]]).tocsc()
    rhs = -np.vstack([B[Fi], Gc[Ai]])
    X = spla.splu(K).solve(rhs)
    dw = np.zeros((nlp.nw, c.size))
    dw[Fi] = X[:Fi.size]
    dterms = Tw @ dw + Tc
    names = list(nlp.term_names)
    return {"terms": names, "dterms_dc": dterms, "dJ_dc": dterms.sum(axis=0),
            "envelope_dJ_dc": Lc.ravel(), "dw_dc": dw,
            "active_inequalities": int((active & ~eq).sum()), "active_bounds": int(fixed.sum()),
            "active_tol": active_tol}


def envelope_sensitivity(sol, nlp=None) -> dict:
    """The derivative of a converged solve's optimal objective along each of its NLP's
    constants, ``{name: dJ*/dc}`` (arrays, one value per element of the constant), by the
    envelope theorem: ``dJ*/dc = dL/dc`` at the solution (``x*``, ``lam*``), the partial
    derivative of the Lagrangian ``f + lam_g^T g`` (one reverse sweep, no KKT solve). One
    phase or many (``sol.nlp``, ``sol.scaled_unknowns``, ``sol.multipliers``,
    ``sol.constant_values``). ``nlp``: evaluate on this NLP instead of the solution's own, one
    of the same unknowns and rows (:meth:`~ski_ocp.ocp.core.TranscribedNLP.same_structure`)
    whose constants include the solution's, its others at their declared values (a twin that
    declares constants only to be differentiated along).

    First order and local: the derivative of this local optimum, valid while its active set
    holds (a step of the constant that changes which bounds are active, or jumps to another
    local optimum, is not described by it).

    Raises
    ------
    ValueError
        If the solution has no NLP (read from a file), did not converge, or ``nlp`` is not of
        its unknowns and rows.
    """
    own = sol.nlp
    if own is None or sol.scaled_unknowns is None:
        raise ValueError("the envelope sensitivity needs a solution with its NLP")
    if not sol.success:
        raise ValueError(f"the envelope sensitivity needs a converged solve, not {sol.status}")
    c = sol.constant_values
    if nlp is None:
        nlp = own
    else:
        if not (type(nlp) is type(own) and nlp.nw == own.nw and nlp.ng == own.ng
                and np.array_equal(nlp.w_scale, own.w_scale)
                and np.array_equal(nlp.g_scale, own.g_scale)):
            raise ValueError("the envelope sensitivity's NLP is not of the solution's unknowns "
                             "and rows")
        c = nlp.constant_vector(own.constants_by_name(c))
    grad = nlp.lagrangian_constant_gradient(sol.scaled_unknowns, sol.multipliers["lam_g"], c)
    return {name: grad[sl].copy() for name, sl in nlp.constant_slices.items()}


def constant_offset(nlp, name) -> int:
    """Where constant ``name`` starts in the NLP's constant vector (KeyError if undeclared)."""
    return nlp.constant_slices[name].start
