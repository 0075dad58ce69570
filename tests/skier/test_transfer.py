"""The step onto the mirrored ski (skier/transfer.py): what the impact keeps and what it loses."""

import casadi as ca
import numpy as np
import pytest

from ski_ocp.skier.model import SkaterParameters, Skier
from ski_ocp.skier.transfer import (
    StartPosture,
    cycle_map_function,
    mirror_function,
    ski_direction,
    transfer_function,
)

PARAMS = SkaterParameters(law="cosine", track="incline", track_slope_deg=0.0, duration=0.8,
                          drive_extension=False)
M = PARAMS.total_mass


def _state(seed=0):
    rng = np.random.default_rng(seed)
    q = np.array(StartPosture.of(PARAMS, 0.5).coordinates(np.radians(15))).ravel()
    q = q + 0.05 * rng.standard_normal(18)
    qd = rng.standard_normal(18)
    return q, qd


def _kinetic_energy(q, qd):
    s = Skier(PARAMS).system
    return float(ca.Function("ke", [s.q, s.qd], [s.kinetic_energy()])(q, qd))


def test_mirror_of_the_mirror_is_the_identity():
    q, qd = _state(1)
    mirror = mirror_function()
    qm, qdm = mirror(q, qd)
    qmm, qdmm = mirror(qm, qdm)
    assert np.allclose(np.array(qmm).ravel(), q, atol=0, rtol=0)
    assert np.allclose(np.array(qdmm).ravel(), qd, atol=0, rtol=0)
    # and it is a reflection: the ski's lateral position and yaw change sign
    assert float(qm[1]) == -q[1] and float(qm[5]) == -q[5] and float(qm[4]) == q[4]


def test_mirror_image_of_the_skier_has_the_same_kinetic_energy():
    q, qd = _state(2)
    qm, qdm = mirror_function()(q, qd)
    assert _kinetic_energy(np.array(qm).ravel(), np.array(qdm).ravel()) == pytest.approx(
        _kinetic_energy(q, qd), rel=1e-12)


@pytest.mark.parametrize("slope_deg", [0.0, 3.0])
def test_transfer_keeps_body3_velocity_along_the_new_ski_and_loses_the_reported_energy(
        slope_deg):
    q, qd = _state(3)
    psi, slope = np.radians(15.0), np.radians(slope_deg)
    v0p, dE, qB, qdB = (np.array(x).ravel() for x in
                        transfer_function(PARAMS, 0.5)(q, qd, psi, slope))
    e_B = np.array(ski_direction(psi, slope, -1)).ravel()
    # before: the new glide speed is body 3's velocity along ski B's line
    assert v0p[0] == pytest.approx(np.dot(qd[12:15], e_B), rel=1e-14)
    # after: every body glides along e_B at that speed, none turns
    for b in range(3):
        assert np.allclose(qdB[6 * b:6 * b + 3], v0p[0] * e_B, atol=1e-14)
        assert np.allclose(qdB[6 * b + 3:6 * b + 6], 0.0)
    assert np.dot(qdB[12:15], e_B) == pytest.approx(v0p[0], rel=1e-14)
    # the energy lost is exactly the kinetic energy before minus after
    ke_before, ke_after = _kinetic_energy(q, qd), _kinetic_energy(qB, qdB)
    assert ke_after == pytest.approx(0.5 * M * v0p[0] ** 2, rel=1e-12)
    assert dE[0] == pytest.approx(ke_before - ke_after, rel=1e-12)
    assert dE[0] > 0
    # body 3 keeps its horizontal position; ski B's origin stays at the snow's height
    assert np.allclose(qB[12:14], q[12:14]) and qB[2] == pytest.approx(q[2])


def test_with_zero_yaw_the_transfer_redirects_no_sideways_velocity():
    q, qd = _state(4)
    tr = transfer_function(PARAMS, 0.5)
    lateral = np.zeros(18)
    for psi_deg in (0.0, 15.0):
        psi = np.radians(psi_deg)
        e_A = np.array(ski_direction(psi, 0.0, 1)).ravel()
        across = np.array([-np.sin(psi), np.cos(psi), 0.0])     # horizontal, across ski A
        lateral[12:15] = -across                                 # toward ski B's side
        v_plain = float(tr(q, qd, psi, 0.0)[0])
        v_pushed = float(tr(q, qd + lateral, psi, 0.0)[0])
        # 1 m/s across ski A becomes sin(2 psi) m/s along ski B, nothing when psi = 0
        assert v_pushed - v_plain == pytest.approx(np.sin(2 * psi), abs=1e-14)
        if psi_deg == 0.0:
            assert v_plain == pytest.approx(np.dot(qd[12:15], e_A), abs=1e-14)


def test_start_posture_turned_by_the_yaw_is_the_consistent_state_of_that_ski():
    post = StartPosture.of(PARAMS, 0.5)
    for psi_deg, slope_deg in ((15.0, 0.0), (27.0, 4.0)):
        p = SkaterParameters(**{**PARAMS.__dict__, "ski_yaw_deg": psi_deg,
                                "track_slope_deg": slope_deg})
        psi, slope = np.radians(psi_deg), np.radians(slope_deg)
        q_ref, qd_ref = Skier(p).consistent_actuated_state(3.0 * np.cos(slope), 0.5, 0.0)
        assert np.allclose(np.array(post.coordinates(psi)).ravel(), q_ref, atol=1e-12)
        assert np.allclose(np.array(ca.DM(post.rates(psi, slope, 3.0))).ravel(), qd_ref,
                           atol=1e-12)


def test_cycle_map_starts_the_next_stroke_on_ski_a_on_the_constraint_manifold():
    q, qd = _state(5)
    psi, slope = np.radians(20.0), np.radians(2.0)
    q0, qd0, v0p = (np.array(x).ravel() for x in
                    cycle_map_function(PARAMS, 0.5)(q, qd, psi, slope))
    _, _, _, qdB = transfer_function(PARAMS, 0.5)(q, qd, psi, slope)
    # mirrored back, ski B's start is ski A's start at the new speed
    assert np.allclose(np.array(mirror_function()(q0, qdB)[1]).ravel(), qd0)
    p = SkaterParameters(**{**PARAMS.__dict__, "ski_yaw_deg": 20.0, "track_slope_deg": 2.0})
    num = Skier(p).numeric(False, False)
    C, Cd = num.drift(q0, qd0, 0.0)
    assert np.max(np.abs(C)) < 1e-12 and np.max(np.abs(Cd)) < 1e-12
    assert np.dot(qd0[12:15], np.array(ski_direction(psi, slope, 1)).ravel()) == \
        pytest.approx(v0p[0], rel=1e-13)
