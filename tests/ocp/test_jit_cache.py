"""The JIT library's cache key (``ocp/jit.library_path``): the same functions find the same
library; a change in any of them, a derived one included, finds another."""

import casadi as ca

from ski_ocp.ocp import jit


def _funs(k_hess=2.0, k_f=1.0):
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    f = ca.Function("interval", [x, p], [k_f * ca.sin(x[0]) * x[1] + p])
    # a stand-in for the derived Hessian: only its constant differs between variants (the
    # same sparsity and instruction count)
    h = ca.Function("interval_hess", [x, p], [k_hess * ca.cos(x[0]) * x[1]])
    return {"interval": f, "interval_hess": h}


def test_the_same_functions_rebuilt_find_the_same_library(tmp_path):
    assert jit.library_path(_funs(), tmp_path, ["-O1"]) == jit.library_path(_funs(), tmp_path,
                                                                            ["-O1"])


def test_another_derived_function_or_flag_or_primal_finds_another_library(tmp_path):
    base = jit.library_path(_funs(), tmp_path, ["-O1"])
    assert jit.library_path(_funs(k_hess=3.0), tmp_path, ["-O1"]) != base
    assert jit.library_path(_funs(k_f=1.5), tmp_path, ["-O1"]) != base
    assert jit.library_path(_funs(), tmp_path, ["-O2"]) != base
