r"""Direct-collocation transcriptions: what happens inside one mesh interval.

An interval [t_k, t_k + h] is mapped to tau in [0, 1], t = t_k + h tau. Each transcription has

- *points* tau_r where the dynamics x' = f(x, z, u, p, t), the algebraic equations g = 0, the
  path constraints (points with tau > 0) and the Lagrange integrand are evaluated;
- *state points*: the interval's own state unknowns X_1..X_s (the last one is always tau = 1,
  which is the next interval's start x_{k+1}); X_0 = x_k is the interval's start;
- *defects* (residuals with the units of x) and *quadrature weights* w_r,
  integral over the interval ~= h sum_r w_r L(tau_r).

Legendre–Gauss–Radau, degree d (``LGR(d)``, d = 1..9)
    Collocation points tau_1 < ... < tau_d = 1 are the roots of
    P_{d-1}(s) + P_d(s) mapped from s in [-1, 1] by tau = (1 - s)/2 reversed, i.e. the Radau
    points that include the interval end (``casadi.collocation_points(d, 'radau')``).
    The state is the degree-d polynomial through (tau_0 = 0, x_k), (tau_j, X_j):
        x(tau) = sum_{j=0..d} X_j l_j(tau),  l_j(tau) = prod_{m != j} (tau - tau_m)/(tau_j - tau_m).
    Differentiation matrix D_{rj} = l_j'(tau_r) (r = 1..d, j = 0..d); defects
        sum_j D_{rj} X_j - h f(X_r, Z_r, u(tau_r), p, t_k + h tau_r) = 0,   r = 1..d.
    Quadrature weights w_r = integral_0^1 of the degree-(d-1) Lagrange basis through
    tau_1..tau_d (exact for polynomials of degree 2d - 2). Mesh-point states converge as
    h^(2d-1) for smooth problems; d = 1 is implicit Euler.

Trapezoidal (``Trapezoidal()``): points {0, 1}, state point {1},
    x_{k+1} - x_k - h/2 (f_0 + f_1) = 0,   w = (1/2, 1/2); order 2.

Hermite–Simpson, separated form (``HermiteSimpson()``): points {0, 1/2, 1}, state points
{1/2, 1} (the midpoint state X_m is an unknown),
    X_m - (x_k + x_{k+1})/2 - h/8 (f_0 - f_1) = 0,
    x_{k+1} - x_k - h/6 (f_0 + 4 f_m + f_1) = 0,   w = (1/6, 4/6, 1/6); order 4.

Controls: ``controls='constant'`` (one value per interval, the default) or ``'linear'``
(continuous, piecewise linear between node values U_k, U_{k+1}: u(tau) = U_k + tau (U_{k+1} - U_k)).
Algebraic unknowns Z_r exist at every point of every interval (with piecewise-constant controls
an algebraic such as an acceleration jumps at a mesh node, so neighbours do not share it).

``interval_function`` builds ONE casadi SX Function of an interval (defects, algebraic residuals,
path constraints, quadrature), which ``nlp.py`` maps over the mesh.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError

__all__ = ["LGR", "HermiteSimpson", "Trapezoidal", "Transcription", "lagrange_basis"]


_BASIS_CACHE: dict = {}


def lagrange_matrix(nodes: np.ndarray, tau) -> np.ndarray:
    """L[i, j] = l_j(tau_i) for the Lagrange polynomials of ``nodes`` (vectorised, cached)."""
    key = tuple(np.round(np.asarray(nodes, dtype=float), 15))
    coeffs = _BASIS_CACHE.get(key)
    if coeffs is None:
        coeffs = np.array([b.coeffs if b.coeffs.size == len(key) else
                           np.concatenate([np.zeros(len(key) - b.coeffs.size), b.coeffs])
                           for b in lagrange_basis(np.asarray(nodes, dtype=float))])
        _BASIS_CACHE[key] = coeffs
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    return np.vander(tau, len(key)) @ coeffs.T


def lagrange_basis(nodes: np.ndarray) -> list[np.poly1d]:
    """The Lagrange polynomials l_j of ``nodes`` (l_j(node_m) = delta_jm)."""
    basis = []
    for j, tj in enumerate(nodes):
        poly = np.poly1d([1.0])
        for m, tm in enumerate(nodes):
            if m != j:
                poly = poly * np.poly1d([1.0, -tm]) / (tj - tm)
        basis.append(poly)
    return basis


class Transcription:
    """Common interface; subclasses fill the coefficients in ``__init__``."""

    name = "transcription"
    points: np.ndarray          # tau of the evaluation points
    state_points: np.ndarray    # tau of the interval's own state unknowns (last = 1)
    weights: np.ndarray         # quadrature weights at the points
    order: int                  # expected order of accuracy of mesh-point states

    def __init__(self, controls: str = "constant"):
        if controls not in ("constant", "linear"):
            raise InputError("controls must be 'constant' or 'linear'", field="controls")
        self.controls = controls

    # positions of the path-constraint points among ``points`` (tau > 0: t0 is excluded)
    @property
    def path_points(self) -> np.ndarray:
        return np.flatnonzero(self.points > 0)

    @property
    def n_control_values(self) -> int:
        """Control values an interval reads (its own, or the two node values)."""
        return 1 if self.controls == "constant" else 2

    def states_at_points(self, x0, Xc: list) -> list:
        raise NotImplementedError

    def defects(self, x0, Xc: list, hf: list) -> list:
        raise NotImplementedError

    def controls_at(self, U: list, tau: float):
        if self.controls == "constant":
            return U[0]
        return U[0] + tau * (U[1] - U[0])

    def describe(self) -> dict:
        return {"name": self.name, "controls": self.controls}

    def __repr__(self):
        return f"{type(self).__name__}({self.describe()})"

    # --- dense output -----------------------------------------------------------------------
    def interpolate_state(self, x0, Xc, F, h, tau):
        """x(tau) on the interval from the transcription's own polynomial.

        x0: (nx,), Xc: (nx, s), F: (nx, n_points) values of f, tau: array -> (len(tau), nx).
        """
        raise NotImplementedError

    def interpolate_algebraic(self, Z, tau):
        """Z: (nz, n_points) -> (len(tau), nz) by the polynomial through the points."""
        tau = np.atleast_1d(tau)
        if Z.shape[1] == 1:
            return np.repeat(Z.T, tau.size, axis=0)
        return lagrange_matrix(self.points, tau) @ Z.T


class LGR(Transcription):
    """Legendre–Gauss–Radau orthogonal collocation of degree 1..9 (see module docstring)."""

    name = "LGR"

    def __init__(self, degree: int = 3, controls: str = "constant"):
        super().__init__(controls)
        if int(degree) != degree or not 1 <= degree <= 9:
            raise InputError("LGR degree must be an integer from 1 to 9", field="degree")
        self.degree = d = int(degree)
        tau_c = np.array(ca.collocation_points(d, "radau"))
        self.points = tau_c
        self.state_points = tau_c
        nodes = np.concatenate([[0.0], tau_c])
        # D[r, j] = l_j'(tau_r): derivative of the degree-d basis at collocation point r
        basis = lagrange_basis(nodes)
        self.D = np.array([[basis[j].deriv()(tau_c[r]) for j in range(d + 1)] for r in range(d)])
        self.nodes = nodes
        # weights of the Radau quadrature on the collocation points alone
        self.weights = np.array([b.integ()(1.0) - b.integ()(0.0) for b in lagrange_basis(tau_c)])
        self.order = 2 * d - 1

    def describe(self):
        return {"name": self.name, "degree": self.degree, "controls": self.controls}

    def states_at_points(self, x0, Xc):
        return list(Xc)

    def defects(self, x0, Xc, hf):
        X = [x0] + list(Xc)
        return [sum(self.D[r, j] * X[j] for j in range(self.degree + 1)) - hf[r]
                for r in range(self.degree)]

    def interpolate_state(self, x0, Xc, F, h, tau):
        return lagrange_matrix(self.nodes, tau) @ np.column_stack([x0, Xc]).T


class Trapezoidal(Transcription):
    name = "trapezoidal"

    def __init__(self, controls: str = "constant"):
        super().__init__(controls)
        self.points = np.array([0.0, 1.0])
        self.state_points = np.array([1.0])
        self.weights = np.array([0.5, 0.5])
        self.order = 2

    def states_at_points(self, x0, Xc):
        return [x0, Xc[0]]

    def defects(self, x0, Xc, hf):
        return [Xc[0] - x0 - 0.5 * (hf[0] + hf[1])]

    def interpolate_state(self, x0, Xc, F, h, tau):
        # the trapezoidal rule's own interpolant: x' linear between f_0 and f_1
        tau = np.atleast_1d(tau)[:, None]
        return x0[None, :] + h * (F[:, 0][None, :] * tau
                                  + 0.5 * (F[:, 1] - F[:, 0])[None, :] * tau ** 2)


class HermiteSimpson(Transcription):
    name = "hermite-simpson"

    def __init__(self, controls: str = "constant"):
        super().__init__(controls)
        self.points = np.array([0.0, 0.5, 1.0])
        self.state_points = np.array([0.5, 1.0])
        self.weights = np.array([1.0, 4.0, 1.0]) / 6.0
        self.order = 4

    def states_at_points(self, x0, Xc):
        return [x0, Xc[0], Xc[1]]

    def defects(self, x0, Xc, hf):
        xm, x1 = Xc
        return [xm - 0.5 * (x0 + x1) - 0.125 * (hf[0] - hf[2]),
                x1 - x0 - (hf[0] + 4.0 * hf[1] + hf[2]) / 6.0]

    def interpolate_state(self, x0, Xc, F, h, tau):
        # cubic Hermite through (x_k, f_0) and (x_{k+1}, f_1): the Simpson polynomial
        tau = np.atleast_1d(tau)[:, None]
        x1 = Xc[:, 1][None, :]
        f0, f1 = h * F[:, 0][None, :], h * F[:, 2][None, :]
        x0 = x0[None, :]
        h00 = 2 * tau ** 3 - 3 * tau ** 2 + 1
        h10 = tau ** 3 - 2 * tau ** 2 + tau
        h01 = -2 * tau ** 3 + 3 * tau ** 2
        h11 = tau ** 3 - tau ** 2
        return h00 * x0 + h10 * f0 + h01 * x1 + h11 * f1


def interval_layout(canon, tr: Transcription, free_time: bool) -> list[tuple[str, int]]:
    """Blocks of an interval's variable vector v, in order: start state, own states,
    algebraics, controls, parameters, final time (when free)."""
    return [("x0", canon.nx), ("Xc", canon.nx * len(tr.state_points)),
            ("Z", canon.nz * len(tr.points)), ("U", canon.nu * tr.n_control_values),
            ("p", canon.np_), ("tf", 1 if free_time else 0)]


def interval_function(canon, tr: Transcription, v_scale: np.ndarray,
                      free_time: bool) -> tuple[ca.Function, ca.Function]:
    """One SX Function of an interval, and one giving f at its points (for dense output).

    Inputs: v (the interval's scaled variables, blocks of ``interval_layout``; physical value =
    ``v_scale`` * v), xi0 (interval start as a fraction of tf), dxi (its length as a fraction),
    tf_fixed (the final time when not free), c (constants). Outputs: G = [defects / x_scale;
    algebraic residuals / their scale; path constraints at the path points / their scale] and
    the Lagrange quadratures of the interval.
    """
    nx, nz, nu = canon.nx, canon.nz, canon.nu
    s, npt, ncu = len(tr.state_points), len(tr.points), tr.n_control_values
    layout = interval_layout(canon, tr, free_time)
    v = ca.SX.sym("v", sum(n for _, n in layout))
    vp = v * ca.DM(v_scale)
    blocks, off = {}, 0
    for name, n in layout:
        blocks[name] = vp[off:off + n]
        off += n
    xi0, dxi, tf_fixed = ca.SX.sym("xi0"), ca.SX.sym("dxi"), ca.SX.sym("tf_fixed")
    c = ca.SX.sym("c", canon.c.numel())
    x0, p = blocks["x0"], blocks["p"]
    tf = blocks["tf"] if free_time else tf_fixed
    Xc = [blocks["Xc"][i * nx:(i + 1) * nx] for i in range(s)]
    Z = [blocks["Z"][i * nz:(i + 1) * nz] for i in range(npt)]
    U = [blocks["U"][i * nu:(i + 1) * nu] for i in range(ncu)]
    x_scale = v_scale[:nx]
    h = tf * dxi
    point_fun = ca.Function("point", canon.point_inputs(),
                            [canon.f, canon.g, canon.path_expr, canon.lagrange_expr])
    Xp = tr.states_at_points(x0, Xc)
    hf, g_out, path_out, f_out = [], [], [], []
    quad = ca.SX.zeros(canon.lagrange_expr.numel())
    path_scale = (np.concatenate([k.scale for k in canon.path]) if canon.path else np.zeros(0))
    path_idx = set(tr.path_points.tolist())
    for r, tau in enumerate(tr.points):
        u_r = tr.controls_at(U, float(tau))
        t_r = tf * (xi0 + tau * dxi)
        f_r, g_r, c_r, L_r = point_fun(Xp[r], Z[r], u_r, p, t_r, tf, c)
        hf.append(h * f_r)
        f_out.append(f_r)
        g_out.append(g_r / canon.g_scale if nz else g_r)
        if r in path_idx:
            path_out.append(c_r / path_scale if canon.path else c_r)
        quad += h * tr.weights[r] * L_r
    defects = [d / x_scale for d in tr.defects(x0, Xc, hf)]
    inputs, names = [v, xi0, dxi, tf_fixed, c], ["v", "xi0", "dxi", "tf_fixed", "c"]
    G = ca.vertcat(*defects, *g_out, *path_out)
    F = ca.Function("interval", inputs, [G, quad], names, ["G", "quad"])
    Fd = ca.Function("interval_derivatives", inputs, [ca.horzcat(*f_out)], names, ["f"])
    return F, Fd
