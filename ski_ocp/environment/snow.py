"""Ski-snow friction (docs/MODELLING.md), shared by the skier models.

Coulomb friction opposes the ski's velocity with magnitude ``mu N``. The direction
``v/|v|`` is undefined at rest, which an integrator or an NLP cannot digest, so the speed is
smoothed: ``|v|_eps = sqrt(v.v + eps^2)``. Above a few ``eps`` the force is Coulomb's to
relative accuracy ``eps^2 / (2 v^2)``; through ``v = 0`` it is a steep, smooth viscous law.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

DEFAULT_MU = 0.03
DEFAULT_EPS = 1e-3  # m/s: negligible at gliding speeds of a few m/s


def smoothed_speed(v, eps: float = DEFAULT_EPS):
    """``sqrt(v.v + eps^2)`` for a CasADi or numpy vector."""
    if isinstance(v, (ca.SX, ca.MX, ca.DM)):
        return ca.sqrt(ca.dot(v, v) + eps ** 2)
    v = np.asarray(v, dtype=float)
    return np.sqrt(np.sum(v * v, axis=0) + eps ** 2)


def coulomb_friction(v, normal_force, mu: float = DEFAULT_MU, eps: float = DEFAULT_EPS):
    """Friction force ``f = -mu N v / sqrt(v.v + eps^2)`` on a ski moving at velocity ``v``.

    ``normal_force`` is the magnitude N (body weight in the dissertation, or a computed normal
    constraint force); ``v`` a 3-vector (CasADi or numpy, numpy may be 3 x n samples).
    """
    return -mu * normal_force * v / smoothed_speed(v, eps)
