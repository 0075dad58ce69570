"""Athlete strength: torque generators with activation for the jumper's joints
(docs/MODELLING.md, "Torque generators").

Each joint has two generators, the extensor (``ext``) and the flexor (``flex``), each a
maximum torque falling with the joint's speed and depending on its angle (the torque-generator
models of Yeadon, King & Wilson 2006 and King & Yeadon; the velocity parameters of an elite
gymnast from Jackson 2010 and Anderson et al. 2007)::

    T_max(theta, omega) = T0 * f_omega(omega) * f_theta(theta)

with ``omega`` the generator's own concentric rate (omega > 0: the muscle shortening):

- concentric (omega > 0), Hill's hyperbola ``f_c = (1 - omega/omega_max) / (1 + omega/omega_c)``;
- eccentric (omega < 0) ``f_e = E / (omega_e - omega) + r_ecc`` with
  ``omega_e = (r_ecc - 1) omega_max omega_c / (k (omega_max + omega_c))`` and
  ``E = -(r_ecc - 1) omega_e``, k = 4.3, r_ecc = 1.3: continuous at 0 (f = 1), the eccentric
  slope there k times the concentric one, the plateau r_ecc as omega -> -inf;
- the two joined by a logistic blend of width 0.1 rad/s, each branch's rational factor
  evaluated on its own side through a smooth clamp of omega (the eccentric formula has a pole
  at omega_e > 0, the concentric one at -omega_c), and the result held above zero beyond
  omega_max by a softplus of 1 % of T0;
- the angle term ``f_theta = exp(-(theta - theta_opt)^2 / (2 sigma^2))`` (flat for the
  shoulder).

The joint torque is ``T = a_e T_max,e(theta, omega_e) - a_f T_max,f(theta, omega_f)`` with
activations ``a_e, a_f`` in [0, 1] and ``omega_f = -omega_e``.

Anatomical joint angles, from the absolute link angles ``th1..thn`` (n = 4 or 5):

======== ========================== ===================== ===================================
joint    angle                      five-link             four-link
======== ========================== ===================== ===================================
ankle    dorsiflexion delta         90 deg - (th2 - th1)  90 deg - (th2 - th1) (the legs)
knee     flexion kappa              th3 - th2             (none)
hip      flexion eta                th3 - th4             th2 - th3 (= sigma)
shoulder phi                        th4 - th5             th3 - th4
======== ========================== ===================== ===================================

The extensor's concentric rate is ``omega_e = -delta', -kappa', -eta', +phi'`` (plantarflexion,
knee extension, hip extension, the shoulder raising phi).

**Sign mapping to the chain.** The chain's joint torque ``T_k`` is the torque of link k on link
k+1, counter-clockwise positive (docs/MODELLING.md), and does the power
``T_k (th_{k+1}' - th_k')``. Each anatomical joint's extensor rate is
``omega_e = c_k (th_{k+1}' - th_k')`` with ``c = (+1, -1, +1, -1)`` for (ankle, knee, hip,
shoulder) of the five-link jumper and ``(+1, +1, -1)`` for (ankle, hip, shoulder) of the four-link
one, so the chain's torque is ``T_k = c_k T`` and its power is ``T omega_e``: a positive
(extensor) torque does positive work while the joint extends.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType

import casadi as ca
import numpy as np

from ski_ocp.errors import InputError

#: Eccentric slope at zero speed relative to the concentric one (Yeadon, King & Wilson 2006).
K_ECC = 4.3
#: Eccentric plateau: the torque of fast lengthening relative to the isometric T0.
R_ECC = 1.3
#: Width of the logistic blend of the two branches and of the smooth clamps [rad/s].
BLEND_WIDTH = 0.1
#: Scale of the softplus that holds the concentric torque above zero beyond omega_max
#: (a fraction of T0).
FLOOR = 0.01

JOINTS = ("ankle", "knee", "hip", "shoulder")
DIRECTIONS = ("ext", "flex")
#: Generator names ``<joint>_<ext|flex>``: ankle_ext is plantarflexion, ankle_flex
#: dorsiflexion.
GENERATOR_NAMES = tuple(f"{j}_{d}" for j in JOINTS for d in DIRECTIONS)
#: The anatomical angle each joint's generators read.
ANGLE_NAMES = {"ankle": "delta", "knee": "kappa", "hip": "eta", "shoulder": "phi"}


def joints_of(n_links: int) -> tuple:
    """The joints with generators of an n-link jumper: four links (ankle, hip, shoulder), five
    links (ankle, knee, hip, shoulder)."""
    if n_links == 4:
        return ("ankle", "hip", "shoulder")
    if n_links == 5:
        return JOINTS
    raise ValueError(f"the jumper has 4 or 5 links, not {n_links}")


#: ``c_k``: the extensor's concentric rate is ``c_k (th_{k+1}' - th_k')`` and the chain's
#: torque ``c_k T`` (module docstring).
EXTENSOR_SIGNS = {"ankle": 1.0, "knee": -1.0, "hip": 1.0, "shoulder": -1.0}


def extensor_signs(n_links: int) -> tuple:
    """``c_k`` of each chain joint k of an n-link jumper (the module docstring's mapping):
    five links (+1, -1, +1, -1), four links (+1, +1, -1)."""
    # the hip's sign is +1 on both: eta = th3 - th4 (five links) or th2 - th3 (four links),
    # so -eta' is th4' - th3' or th3' - th2', the later link's rate minus the earlier one's
    return tuple(EXTENSOR_SIGNS[j] for j in joints_of(n_links))


#: The NLP constant of a generator's strength factor: ``strength_<joint>_<ext|flex>``.
FACTOR_PREFIX = "strength_"


def declare_strength_factors(ocp, joints) -> dict:
    """Each generator's strength factor of the ``joints`` as a constant of the OCP ``ocp``
    (``strength_<joint>_<ext|flex>``, value 1), by generator name: a factor multiplies the
    generator's T0, so the optimum's derivative along it is a strength sensitivity
    (docs/MODELLING.md, "Strength sensitivities"). A multiphase problem shares the constants
    of the same name across its phases: one factor per generator for the whole problem.

    The generator's available torque is proportional to its T0 (the module docstring), so a
    factor enters as ``a factor T_max``, at factor 1 equal in value to ``a T_max`` (the squat
    jump's NLP solves with it to the same last bit; the whole jump's is solved without and
    differentiated on a twin with the factors, ``jump.WholeJump.strength_nlp``, because there
    the product changes the Jacobian's rounding). The results' generator columns
    (``activation.generator_columns``) read the generators' table at factor 1: for results at
    another strength, change T0 in the problem's ``strength.generators`` instead of the
    constant."""
    return {f"{j}_{d}": ocp.constant(FACTOR_PREFIX + f"{j}_{d}", 1, 1.0)
            for j in joints for d in DIRECTIONS}


@dataclass(frozen=True)
class Generator:
    """One torque generator (one joint, one direction).

    Attributes
    ----------
    T0 : float
        Isometric maximum torque at the optimum angle [N m] (both sides of the body).
    omega_max : float
        Concentric rate at which the torque vanishes [rad/s].
    omega_c_ratio : float
        ``omega_c / omega_max``, the curvature of Hill's hyperbola.
    theta_opt_deg : float
        Angle of the largest torque [deg] (the joint's anatomical angle).
    sigma_deg : float or None
        Width of the angle term [deg]; None: no angle dependence (f_theta = 1).
    """

    T0: float
    omega_max: float
    omega_c_ratio: float
    theta_opt_deg: float = 0.0
    sigma_deg: float | None = None

    @property
    def omega_c(self) -> float:
        """Hill's constant omega_c [rad/s]."""
        return self.omega_c_ratio * self.omega_max

    @property
    def omega_e(self) -> float:
        """The eccentric branch's asymptote omega_e [rad/s] (its pole, on the concentric side)."""
        return eccentric_asymptote(self.omega_max, self.omega_c)

    def validated(self, name: str) -> "Generator":
        """This generator, or an :class:`InputError` naming ``strength.generators.<name>.<param>``
        for a parameter that is not a finite number or not positive (T0, omega_max, omega_c,
        sigma)."""
        for param in ("T0", "omega_max", "omega_c_ratio", "theta_opt_deg", "sigma_deg"):
            value = getattr(self, param)
            if param == "sigma_deg" and value is None:
                continue
            field = f"strength.generators.{name}.{param}"
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise InputError(f"must be a number, not {value!r}", field=field)
            if not math.isfinite(value):
                raise InputError(f"must be finite, not {value}", field=field)
            if param != "theta_opt_deg" and not value > 0:
                raise InputError(f"must be positive, not {value}", field=field)
        return self


#: ski_ocp's default generators (both sides of the body together). Velocity parameters of an
#: elite gymnast (knee and hip: Jackson 2010; ankle: Anderson et al. 2007, scaled); the angle
#: terms are ski_ocp's own choices for the ski-jump postures, from the in-run crouch to the
#: flight (docs/MODELLING.md). The shoulder's two generators have no angle term.
DEFAULT_GENERATORS: dict[str, Generator] = {
    "ankle_ext": Generator(255.0, 11.8, 2.3, 15.0, 25.0),     # plantarflexion, on delta
    "ankle_flex": Generator(90.0, 11.8, 2.3, 0.0, 35.0),      # dorsiflexion
    "knee_ext": Generator(571.0, 19.2, 0.15, 70.0, 45.0),     # on kappa
    "knee_flex": Generator(286.0, 19.2, 0.15, 40.0, 60.0),
    "hip_ext": Generator(351.0, 9.0, 0.24, 120.0, 60.0),      # on eta
    "hip_flex": Generator(176.0, 9.0, 0.24, 60.0, 60.0),
    "shoulder_ext": Generator(150.0, 15.0, 0.30),
    "shoulder_flex": Generator(150.0, 15.0, 0.30),
}


# -- the generator's factors -------------------------------------------------------------------
def eccentric_asymptote(omega_max, omega_c, r_ecc: float = R_ECC, k: float = K_ECC):
    """``omega_e = (r_ecc - 1) omega_max omega_c / (k (omega_max + omega_c))`` [rad/s]."""
    return (r_ecc - 1.0) * omega_max * omega_c / (k * (omega_max + omega_c))


def _is_numeric(*args) -> bool:
    return not any(isinstance(a, (ca.SX, ca.MX)) for a in args)


def _numeric_out(value, like):
    """A DM from casadi's elementwise operations on numbers, back as a float or an array
    shaped like ``like``."""
    arr = np.array(ca.DM(value).full()).reshape(np.shape(like))
    return float(arr) if arr.ndim == 0 else arr


def _softplus(z):
    # log(1 + e^z); the arguments here stay below r_ecc / FLOOR = 130, far from overflow
    return ca.log1p(ca.exp(z))


def velocity_factor(omega, omega_max, omega_c, r_ecc: float = R_ECC, k: float = K_ECC,
                    width: float = BLEND_WIDTH, floor: float = FLOOR):
    """``f_omega(omega)``: the generator's torque relative to T0 at the concentric rate
    ``omega`` [rad/s] (numbers, numpy arrays or CasADi SX/MX).

    Both branches are ``1 + omega g(omega)`` with the rational factors
    ``g_c = -(1/omega_max + 1/omega_c) / (1 + omega/omega_c)`` (concentric, pole at
    -omega_c) and ``g_e = -(r_ecc - 1) / (omega_e - omega)`` (eccentric, pole at omega_e > 0);
    each factor is evaluated at a smooth clamp of omega to its own side
    (``omega_+ = (omega + sqrt(omega^2 + w^2)) / 2 > 0``, ``omega_- = omega - omega_+ < 0``)
    and the two are joined by the logistic ``s = 1 / (1 + exp(-omega / w))``::

        f = 1 + omega (s g_c(omega_+) + (1 - s) g_e(omega_-))

    so that f(0) = 1 exactly, f is smooth, and f is the concentric or the eccentric formula
    a few widths w (0.1 rad/s) away from 0. The result is then held above zero beyond
    omega_max by ``floor softplus(f / floor)`` (1 % of T0; 0.69 % at omega_max itself).
    """
    numeric = _is_numeric(omega, omega_max, omega_c)
    like = omega
    if numeric:
        omega = np.asarray(omega, dtype=float)
    omega_e = eccentric_asymptote(omega_max, omega_c, r_ecc, k)
    omega_pos = 0.5 * (omega + ca.sqrt(omega ** 2 + width ** 2))
    omega_neg = omega - omega_pos
    g_c = -(1.0 / omega_max + 1.0 / omega_c) / (1.0 + omega_pos / omega_c)
    g_e = -(r_ecc - 1.0) / (omega_e - omega_neg)
    s = 0.5 * (1.0 + ca.tanh(0.5 * omega / width))     # 1 / (1 + exp(-omega / w))
    f = 1.0 + omega * (s * g_c + (1.0 - s) * g_e)
    f = floor * _softplus(f / floor)
    return _numeric_out(f, like) if numeric else f


def angle_factor(theta, theta_opt, sigma):
    """``f_theta = exp(-(theta - theta_opt)^2 / (2 sigma^2))`` (angles [rad]); ``sigma`` None:
    1 (no angle dependence)."""
    if sigma is None:
        return np.ones(np.shape(theta)) if _is_numeric(theta) else 1.0
    numeric = _is_numeric(theta)
    like = theta
    if numeric:
        theta = np.asarray(theta, dtype=float)
    f = ca.exp(-((theta - theta_opt) ** 2) / (2.0 * sigma ** 2))
    return _numeric_out(f, like) if numeric else f


def max_torque(generator: Generator, theta, omega, scale: float = 1.0):
    """``T_max(theta, omega) = scale T0 f_omega(omega) f_theta(theta)`` [N m] of one
    generator at its joint's anatomical angle ``theta`` [rad] and its own concentric rate
    ``omega`` [rad/s]."""
    sigma = None if generator.sigma_deg is None else math.radians(generator.sigma_deg)
    return (scale * generator.T0
            * velocity_factor(omega, generator.omega_max, generator.omega_c)
            * angle_factor(theta, math.radians(generator.theta_opt_deg), sigma))


# -- anatomical angles --------------------------------------------------------------------------
def joint_angles(th, n_links: int) -> dict:
    """The anatomical joint angles [rad] of the absolute link angles ``th = (th1..thn)``
    (module docstring): ``{"ankle": delta, ("knee": kappa,) "hip": eta, "shoulder": phi}``."""
    if n_links == 5:
        return {"ankle": 0.5 * math.pi - (th[1] - th[0]), "knee": th[2] - th[1],
                "hip": th[2] - th[3], "shoulder": th[3] - th[4]}
    if n_links == 4:
        return {"ankle": 0.5 * math.pi - (th[1] - th[0]), "hip": th[1] - th[2],
                "shoulder": th[2] - th[3]}
    raise ValueError(f"the jumper has 4 or 5 links, not {n_links}")


def joint_rates(thd, n_links: int) -> dict:
    """The time derivatives [rad/s] of :func:`joint_angles` from the link rates ``thd``."""
    if n_links == 5:
        return {"ankle": -(thd[1] - thd[0]), "knee": thd[2] - thd[1],
                "hip": thd[2] - thd[3], "shoulder": thd[3] - thd[4]}
    if n_links == 4:
        return {"ankle": -(thd[1] - thd[0]), "hip": thd[1] - thd[2],
                "shoulder": thd[2] - thd[3]}
    raise ValueError(f"the jumper has 4 or 5 links, not {n_links}")


def extensor_rates(thd, n_links: int) -> dict:
    """Each joint's extensor concentric rate ``omega_e`` [rad/s]: ``-delta', (-kappa',) -eta',
    +phi'``; the flexor's is ``-omega_e``."""
    rates = joint_rates(thd, n_links)
    return {j: (rates[j] if j == "shoulder" else -rates[j]) for j in rates}


# -- a jumper's strength --------------------------------------------------------------------------
@dataclass(frozen=True)
class Strength:
    """The generators of a jumper: a table of :class:`Generator` by name and a ``scale`` that
    multiplies every T0.

    Build it with :meth:`default` (the default table, a scale, per-generator overrides);
    every generator is validated (:meth:`Generator.validated`).
    """

    generators: Mapping[str, Generator] = dataclasses.field(
        default_factory=lambda: dict(DEFAULT_GENERATORS))
    scale: float = 1.0

    def __post_init__(self):
        s = self.scale
        if isinstance(s, bool) or not isinstance(s, numbers.Real) or not math.isfinite(s) \
                or not s > 0:
            raise InputError(f"must be a positive finite number, not {s!r}",
                             field="strength.scale")
        unknown = [n for n in self.generators if n not in GENERATOR_NAMES]
        if unknown:
            raise InputError(f"no such generator; known: {', '.join(GENERATOR_NAMES)}",
                             field=f"strength.generators.{unknown[0]}")
        for name, gen in self.generators.items():
            gen.validated(name)
        # read-only, as the rest of the frozen dataclass
        object.__setattr__(self, "generators", MappingProxyType(dict(self.generators)))

    @classmethod
    def default(cls, scale: float = 1.0, overrides: Mapping | None = None,
                n_links: int = 5) -> "Strength":
        """The default generators of the joints an ``n_links`` jumper has (:func:`joints_of`)
        times ``scale``, with ``overrides``: ``{name: {param: value}}`` (e.g.
        ``{"knee_ext": {"T0": 600.0}}``), each a field of :class:`Generator`. An unknown name or
        parameter, or a generator of a joint the jumper has not (the four-link jumper's knee),
        is an :class:`InputError` naming ``strength.generators.<name>[.<param>]``."""
        joints = joints_of(n_links)
        table = {n: g for n, g in DEFAULT_GENERATORS.items() if n.rsplit("_", 1)[0] in joints}
        params = {f.name for f in dataclasses.fields(Generator)}
        for name, changes in (overrides or {}).items():
            where = f"strength.generators.{name}"
            if name not in GENERATOR_NAMES:
                raise InputError(f"no such generator; known: {', '.join(GENERATOR_NAMES)}",
                                 field=where)
            if name not in table:
                raise InputError(f"the {n_links}-link jumper has no {name.rsplit('_', 1)[0]}",
                                 field=where)
            if not isinstance(changes, Mapping):
                raise InputError("expected a mapping of generator parameters", field=where)
            for param in changes:
                if param not in params:
                    raise InputError(f"unknown parameter; known: {', '.join(sorted(params))}",
                                     field=f"{where}.{param}")
            table[name] = dataclasses.replace(table[name], **dict(changes))
        return cls(table, scale)

    def with_scale(self, scale: float) -> "Strength":
        """The same generators with another ``scale``."""
        return Strength(self.generators, scale)

    def check_jumper(self, n_links: int) -> None:
        """An :class:`InputError` if a generator is missing for a joint the n-link jumper has
        or is given for one it has not (the four-link jumper has no knee)."""
        joints = joints_of(n_links)
        for name in self.generators:
            if name.rsplit("_", 1)[0] not in joints:
                raise InputError(f"the {n_links}-link jumper has no "
                                 f"{name.rsplit('_', 1)[0]}", field=f"strength.generators.{name}")
        for j in joints:
            for d in DIRECTIONS:
                if f"{j}_{d}" not in self.generators:
                    raise InputError("missing generator", field=f"strength.generators.{j}_{d}")

    def for_jumper(self, n_links: int) -> "Strength":
        """The generators of the joints an n-link jumper has (the knee's dropped for four
        links)."""
        joints = joints_of(n_links)
        return Strength({n: g for n, g in self.generators.items()
                         if n.rsplit("_", 1)[0] in joints}, self.scale)

    def max_torques(self, th, thd, n_links: int) -> tuple:
        """(T_max,e, T_max,f) [N m], dicts by joint, at link angles ``th`` and rates ``thd``
        (SX/MX expressions or numbers)."""
        angles, omega_e = joint_angles(th, n_links), extensor_rates(thd, n_links)
        ext = {j: max_torque(self.generators[f"{j}_ext"], angles[j], omega_e[j], self.scale)
               for j in joints_of(n_links)}
        flex = {j: max_torque(self.generators[f"{j}_flex"], angles[j], -omega_e[j], self.scale)
                for j in joints_of(n_links)}
        return ext, flex

    def function(self, n_links: int) -> ca.Function:
        """``strength(th[n], thd[n], a_ext[j], a_flex[j]) -> (torques[j], Tmax_ext[j],
        Tmax_flex[j], angles[j], omega_ext[j])`` for the j = n - 1 joints of an n-link jumper
        (cached). ``torques`` are the chain's joint torques (link k on link k+1, module
        docstring's sign mapping), ``angles`` the anatomical angles, ``omega_ext`` the
        extensors' concentric rates. Call it with SX/MX, or with numbers: columns of
        ``(n, nodes)`` arrays are nodes (``function.map``)."""
        own = self.for_jumper(n_links)
        own.check_jumper(n_links)
        return _strength_function(tuple(sorted(own.generators.items())), float(self.scale),
                                  n_links)

    def evaluate(self, th, thd, a_ext, a_flex, n_links: int) -> dict:
        """:meth:`function` at numbers: each of ``th``, ``thd`` (n, nodes), ``a_ext``,
        ``a_flex`` (n - 1, nodes); returns numpy arrays (n - 1, nodes) by output name."""
        th = np.atleast_2d(np.asarray(th, dtype=float).T).T
        nodes = th.shape[1]
        args = [np.asarray(a, dtype=float).reshape(-1, nodes) for a in (th, thd, a_ext, a_flex)]
        fun = self.function(n_links)
        out = fun.map(nodes)(*args)
        return {name: np.array(v.full()) for name, v in zip(fun.name_out(), out)}


@lru_cache(maxsize=32)
def _strength_function(generators: tuple, scale: float, n_links: int) -> ca.Function:
    strength = Strength(dict(generators), scale)
    nj = n_links - 1
    th, thd = ca.SX.sym("th", n_links), ca.SX.sym("thd", n_links)
    a_e, a_f = ca.SX.sym("a_ext", nj), ca.SX.sym("a_flex", nj)
    ext, flex = strength.max_torques(th, thd, n_links)
    joints = joints_of(n_links)
    signs = extensor_signs(n_links)
    anatomical = [a_e[k] * ext[j] - a_f[k] * flex[j] for k, j in enumerate(joints)]
    angles, omega = joint_angles(th, n_links), extensor_rates(thd, n_links)
    return ca.Function(
        "strength", [th, thd, a_e, a_f],
        [ca.vertcat(*[c * t for c, t in zip(signs, anatomical)]),
         ca.vertcat(*[ext[j] for j in joints]), ca.vertcat(*[flex[j] for j in joints]),
         ca.vertcat(*[angles[j] for j in joints]), ca.vertcat(*[omega[j] for j in joints])],
        ["th", "thd", "a_ext", "a_flex"],
        ["torques", "Tmax_ext", "Tmax_flex", "angles", "omega_ext"])
