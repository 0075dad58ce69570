"""The shared assembly (ocp/assembly.py): the scatter matrices, and the KKT linearisation of the
mapped NLP against the whole NLP inlined in SX and differentiated by casadi."""

import casadi as ca
import numpy as np
import pytest
import scipy.sparse as sp

from ski_ocp.ocp import LGR, OCP, transcribe
from ski_ocp.ocp.assembly import KKTLinearisation, scatter


def damped_cart():
    """A cart with quadratic drag pushed to the constant position x_end and stopped there
    (least squared force plus the final time, force bounded, a speed limit as a path row)."""
    ocp = OCP()
    x = ocp.state("x", kind="position")
    v = ocp.state("v", kind="velocity")
    f = ocp.control("f", lb=-2.0, ub=2.0)
    x_end = ocp.constant("x_end", value=1.0)
    ocp.set_der(x, v)
    ocp.set_der(v, f - 0.3 * v * ca.fabs(v))
    ocp.subject_to_path(v, -1.5, 1.5)
    ocp.free_time(0.5, 5.0, init=2.0)
    ocp.initial_state(x, 0.0)
    ocp.initial_state(v, 0.0)
    ocp.subject_to_final(x - x_end, 0, 0)
    ocp.subject_to_final(v, 0, 0)
    ocp.minimize_lagrange(f ** 2, name="effort")
    ocp.minimize_mayer(ocp.final_time, name="time")
    return ocp


def test_scatter_sums_entries_landing_on_one_place_and_folds_into_the_upper_triangle():
    # three local nonzeros, all at (0, 1) once folded: the global nonzero is their sum
    spg, A = scatter(2, 2, np.array([0, 1, 0]), np.array([1, 0, 1]), upper=True)
    assert spg.nnz() == 1 and spg.get_triplet() == ([0], [1])
    assert float(ca.mtimes(A, ca.DM([1.0, 2.0, 3.0]))) == 6.0
    # one local nonzero sent to both halves (a full symmetric matrix)
    spg, A = scatter(2, 2, np.array([0, 1]), np.array([1, 0]), local=np.array([0, 0]))
    assert spg.nnz() == 2
    assert np.array_equal(np.array(ca.mtimes(A, ca.DM([5.0]))).ravel(), [5.0, 5.0])



def test_the_mapped_kkt_linearisation_equals_the_plain_nlps_at_any_point():
    ocp = damped_cart()
    mapped = transcribe(ocp, LGR(3), intervals=6)
    plain = transcribe(ocp, LGR(3), intervals=6, assembly="plain")
    assert mapped.nw == plain.nw and mapped.ng == plain.ng
    rng = np.random.default_rng(1)
    w = rng.uniform(0.2, 1.5, mapped.nw)
    lam = rng.standard_normal(mapped.ng)
    c, dc = np.array([2.0]), np.array([1.0])
    out = []
    for nlp, derivs in ((mapped, mapped.derivative_functions), (plain, {})):
        lin = KKTLinearisation(nlp.symbolic, derivs, derivs, nlp.ng)
        K, dgrad, dg = lin(w, c, lam, dc)
        n = nlp.nw + nlp.ng
        out.append((sp.csc_matrix((K, lin.indices, lin.indptr), shape=(n, n)).toarray(),
                    dgrad, dg))
    (Km, dgm, dgcm), (Kp, dgp, dgcp) = out
    assert np.abs(Km).max() > 1.0                       # not a matrix of zeros
    np.testing.assert_allclose(Km, Kp, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(Km, Km.T, rtol=0, atol=0)  # both triangles of the Hessian
    assert np.all(Km[mapped.nw:, mapped.nw:] == 0)
    # only the final row x(tf) - x_end moves with the constant x_end, by -1 per unit
    np.testing.assert_allclose(dgcm, dgcp, atol=1e-12)
    assert np.count_nonzero(dgcm) == 1 and dgcm[np.flatnonzero(dgcm)[0]] == -1.0
    np.testing.assert_allclose(dgm, dgp, atol=1e-10)


def _one_boundary_row_ocp():
    """A double integrator whose only boundary constraint is one row in two states."""
    from ski_ocp.ocp.statement import OCP
    ocp = OCP()
    x, v = ocp.state("x"), ocp.state("v")
    u = ocp.control("u", lb=-1, ub=1)
    ocp.set_der(x, v)
    ocp.set_der(v, u)
    ocp.fixed_time(1.0)
    ocp.subject_to_path(x, -5, 5)
    ocp.subject_to_final(x + v, 0.3, 0.3)
    ocp.minimize_lagrange(u**2, name="effort")
    return ocp


def test_a_single_boundary_row_in_two_unknowns_is_assembled_and_met():
    # casadi's .nz[:] of a 1 x 2 Jacobian is a row: the assembly must stack it as a column
    from ski_ocp.ocp.nlp import CollocationNLP
    from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseOCP
    sol = CollocationNLP(_one_boundary_row_ocp(), intervals=10).solve()
    assert sol.success
    assert sol.states["x"][-1] + sol.states["v"][-1] == pytest.approx(0.3, abs=1e-9)
    mp = MultiPhaseOCP()
    mp.add_phase("only", _one_boundary_row_ocp(), intervals=10)
    msol = MultiPhaseNLP(mp).solve()
    assert msol.success
    assert msol.objective == pytest.approx(sol.objective, rel=1e-9)
