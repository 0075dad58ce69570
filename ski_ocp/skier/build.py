"""Validated skier problem → model parameters."""

from __future__ import annotations

import ctypes
import os

import casadi

from ski_ocp.problems.schema import SkierProblem
from ski_ocp.skier import forcedata


def skier_options(problem: SkierProblem) -> dict:
    """SkaterParameters fields from the problem file."""
    b, st, sn, air = problem.skier, problem.stroke, problem.snow, problem.air
    return dict(ski_mass=b.ski_mass, ski_length=b.ski_length, leg_mass=b.leg_mass,
                leg_length=b.leg_length, body_mass=b.body_mass,
                body_inertia=tuple(b.body_inertia), g=b.g, edge_angle_deg=st.edge_deg,
                ski_yaw_deg=st.ski_yaw_deg, track=st.track, track_height=(0.0, st.track_rise),
                track_slope_deg=st.track_slope_deg, leg_roll_deg=tuple(st.leg_roll_deg),
                leg_pitch_deg=tuple(st.leg_pitch_deg), leg_extension=tuple(st.extension),
                law=st.laws, normal_force=sn.normal_force.replace("-", "_"),
                friction_eps=sn.epsilon, rho=air.rho, CdA=air.cda)


def check_inputs(problem: SkierProblem) -> None:
    """Read the force-binding data a problem names, so that a broken file is an
    :class:`InputError` without a replay or a solve (``ski-ocp validate``)."""
    if problem.push.data:
        forcedata.read_force_binding(problem.push.data)


def single_threaded_blas() -> bool:
    """Run the BLAS under casadi's MUMPS on one thread (OpenBLAS' default is one per core).

    The skier DAE's KKT systems have dense fronts of a few hundred rows, where OpenBLAS
    threads: measured on skate-push-max-distance (40 intervals, a loaded 2-core machine) the
    threads doubled the wall time of the factorisations (sys time 6 s of 11 s CPU, spinning
    threads) and made the result depend on thread timing (50 Ipopt iterations and an optimum
    5e-7 m away instead of 33 and the same optimum to 1e-12). Process-wide and idempotent;
    returns False where casadi's OpenBLAS is not found (other platforms, other builds).
    """
    path = os.path.join(os.path.dirname(casadi.__file__), "libcasadi-tp-openblas.so.0")
    try:
        lib = ctypes.CDLL(path)
        lib.openblas_set_num_threads(1)
    except (OSError, AttributeError):
        return False
    return True
