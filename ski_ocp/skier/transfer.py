"""The step from one ski to the other in steady skating (docs/MODELLING.md, "Steady skating").

A skating stroke glides on ski A (yaw +psi); at its end t = T the skier steps onto ski B, the
mirror image of ski A about the track's X-Z plane (yaw -psi), which lands under the body in the
stroke's start posture. The step is an impact: the upper body (body 3) keeps its velocity
``v3(T)``, and the next stroke starts with every body gliding along ski B's line at

    v0+ = v3(T) . e_B,    e_B = (cos a cos psi, -cos a sin psi, sin a)

(ski A: ``e_A = (cos a cos psi, cos a sin psi, sin a)``, ``a`` the track slope uphill along
the ski line). The velocity across the new ski and the old ski's and leg's motion are lost:
``dE = KE(T) - m v0+^2 / 2``. Skating propels because ``e_B`` is not ``e_A``: the sideways
velocity the push gives the body, useless on ski A (the snow's reaction on a ski has no
component along it), has a component along ski B's line, ``sin(2 psi)`` of it.

The mirror ``S = diag(1, -1, 1)`` maps ski B's stroke onto ski A's: positions ``R -> S R``,
rotations ``A -> S A S``, which for the ZXY angles (yaw psi, roll phi, pitch theta) is
``(phi, theta, psi) -> (-phi, theta, -psi)``; the bodies are symmetric about their local x-z
planes (the ski and the lower leg are rods, body 3's inertia is diagonal, the ankle lies in the
ski's x-z plane), so the mirrored system is the same system. Mirrored back, the stroke on ski B
is the stroke on ski A started at ``v0+``: the cycle is ONE stroke linked to itself through
``mirror o transfer``, and steady skating is ``v0+ = v0``.

Everything here is a casadi Function of numbers or symbols (the cyclic OCP uses them as the
impact map; the tests check them on their own).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ski_ocp.mechanics.multibody3d import rot_z
from ski_ocp.skier.model import SkaterParameters, Skier

N_COORDINATES = 18          # three bodies, [Rx, Ry, Rz, phi, theta, psi] each
MIRROR_SIGNS = np.tile([1.0, -1.0, 1.0, -1.0, 1.0, -1.0], 3)


def ski_direction(psi, slope, side: int = 1):
    """Unit vector of a ski's line: ``(cos a cos psi, side cos a sin psi, sin a)``.

    Parameters
    ----------
    psi : float or casadi.SX
        Ski yaw magnitude [rad] (ski A has yaw +psi, ski B -psi).
    slope : float or casadi.SX
        Track slope uphill along the ski line [rad].
    side : int
        +1 for ski A, -1 for ski B.
    """
    return ca.vertcat(ca.cos(slope) * ca.cos(psi), side * ca.cos(slope) * ca.sin(psi),
                      ca.sin(slope))


def mirror_coordinates(x):
    """``S`` applied to a stacked coordinate (or coordinate-rate) vector of the three bodies:
    ``R_y -> -R_y``, ``phi -> -phi``, ``psi -> -psi`` (``theta`` and ``R_x, R_z`` kept)."""
    return ca.DM(MIRROR_SIGNS) * x


def mirror_function() -> ca.Function:
    """casadi Function ``mirror(q, qd) -> (q_m, qd_m)``: the state of the mirror-image skier."""
    q, qd = ca.SX.sym("q", N_COORDINATES), ca.SX.sym("qd", N_COORDINATES)
    return ca.Function("mirror", [q, qd], [mirror_coordinates(q), mirror_coordinates(qd)],
                       ["q", "qd"], ["q_m", "qd_m"])


@dataclass
class StartPosture:
    """The stroke's start posture on ski A at yaw 0 (ski at the origin, leg roll and pitch at
    their laws' t = 0 values, extension l(0)); rotated by the yaw for any other ski."""
    q: np.ndarray                  # 18 coordinates at yaw 0

    @classmethod
    def of(cls, params: SkaterParameters, extension0: float) -> "StartPosture":
        flat = Skier(SkaterParameters(**{**params.__dict__, "ski_yaw_deg": 0.0,
                                         "leg_yaw_deg": None, "drive_extension": False}))
        q, _ = flat.consistent_actuated_state(1.0, extension0, 0.0)
        return cls(np.asarray(q, dtype=float))

    def coordinates(self, psi):
        """The 18 coordinates of the start posture on ski A at yaw ``psi`` [rad]: every
        body's position turned by Rz(psi) about the ski's origin, every yaw increased by psi
        (all rotations of the posture share the ski's yaw)."""
        q0 = ca.DM(self.q)
        Rz = rot_z(psi)
        parts = []
        for b in range(3):
            R = ca.mtimes(Rz, q0[6 * b:6 * b + 3])
            parts += [R, q0[6 * b + 3], q0[6 * b + 4], q0[6 * b + 5] + psi]
        return ca.vertcat(*parts)

    def rates(self, psi, slope, speed):
        """Coordinate rates of the posture gliding rigidly at ``speed`` along ski A's line
        (every body translating at ``speed e_A``, no rotation; the cosine driver laws have
        zero rates at t = 0)."""
        v = speed * ski_direction(psi, slope, 1)
        z = ca.SX.zeros(3) if isinstance(v, ca.SX) else ca.DM.zeros(3)
        return ca.vertcat(v, z, v, z, v, z)


def _system_energy(params: SkaterParameters):
    """casadi Function (q, qd) -> kinetic energy of the three-body skier [J]."""
    sk = Skier(SkaterParameters(**{**params.__dict__, "drive_extension": False}))
    s = sk.system
    return ca.Function("kinetic_energy", [s.q, s.qd], [s.kinetic_energy()])


def transfer_function(params: SkaterParameters, extension0: float) -> ca.Function:
    """The step onto ski B as a casadi Function.

    ``transfer(q_T, qd_T, psi, slope) -> (v0_plus, dE, q_B, qd_B)``: ``v0_plus`` [m/s] the
    glide speed on ski B (body 3's velocity along e_B), ``dE`` [J] the kinetic energy lost
    (``KE(T) - m v0_plus^2 / 2``), ``q_B, qd_B`` the state at the start of the stroke on ski B
    in the world frame: the mirror image of the start posture at yaw ``psi``, translated so
    that body 3 keeps its horizontal position and ski B's origin stands at the height of ski A's
    at T, every body gliding at ``v0_plus e_B``.
    """
    posture = StartPosture.of(params, extension0)
    m = params.total_mass
    KE = _system_energy(params)
    q, qd = ca.SX.sym("q_T", N_COORDINATES), ca.SX.sym("qd_T", N_COORDINATES)
    psi, slope = ca.SX.sym("psi"), ca.SX.sym("slope")
    e_B = ski_direction(psi, slope, -1)
    v3 = qd[12:15]
    v0_plus = ca.dot(v3, e_B)
    dE = KE(q, qd) - 0.5 * m * v0_plus ** 2
    qB = mirror_coordinates(posture.coordinates(psi))
    qdB = mirror_coordinates(posture.rates(psi, slope, v0_plus))
    shift = ca.vertcat(q[12] - qB[12], q[13] - qB[13], q[2] - qB[2])
    qB = qB + ca.vertcat(*[ca.vertcat(shift, ca.SX.zeros(3)) for _ in range(3)])
    return ca.Function("transfer", [q, qd, psi, slope], [v0_plus, dE, qB, qdB],
                       ["q_T", "qd_T", "psi", "slope"], ["v0_plus", "dE", "q_B", "qd_B"])


def cycle_map_function(params: SkaterParameters, extension0: float) -> ca.Function:
    """``mirror o transfer``, translated back to the origin: the start of the next stroke seen
    as a stroke on ski A. ``cycle_map(q_T, qd_T, psi, slope) -> (q_0, qd_0, v0_plus)`` with
    ``q_0`` the start posture at yaw ``psi`` (ski at the origin) and ``qd_0 = v0_plus`` times
    the rigid glide along e_A. (Only velocities carry over: the dynamics do not depend on where
    the stroke starts.)"""
    posture = StartPosture.of(params, extension0)
    tr = transfer_function(params, extension0)
    q, qd = ca.SX.sym("q_T", N_COORDINATES), ca.SX.sym("qd_T", N_COORDINATES)
    psi, slope = ca.SX.sym("psi"), ca.SX.sym("slope")
    v0_plus, _, _, qdB = tr(q, qd, psi, slope)
    return ca.Function("cycle_map", [q, qd, psi, slope],
                       [posture.coordinates(psi), mirror_coordinates(qdB), v0_plus],
                       ["q_T", "qd_T", "psi", "slope"], ["q_0", "qd_0", "v0_plus"])
