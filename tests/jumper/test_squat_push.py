"""The squat jump's two readings of "the push starts at once" (docs/MODELLING.md, "The squat
jump"): the CM's no-countermovement alone lets the optimum stand still while it re-postures
(the knee flexes further first); with the legs extending from the start the CM rises at once
and the jump cannot be higher."""

import numpy as np
import pytest

from ski_ocp.errors import InputError
from ski_ocp.jumper.squat import EXTENDING_JOINTS, build_squat_jump, solve_squat_jump
from ski_ocp.jumper.strength import JOINTS

COARSE = {"intervals": 12, "degree": 3}


@pytest.fixture(scope="module")
def pushes():
    return {push: solve_squat_jump(1.0, push=push, **COARSE) for push in ("cm", "at-once")}


def _first_rise(result, speed=0.05):
    """When the CM's vertical velocity first exceeds ``speed`` [m/s]."""
    v = result.values
    return float(v["t"][np.argmax(v["v_cm"][1] > speed)])


def test_with_the_cm_alone_the_knee_flexes_further_while_the_cm_stands_still(pushes):
    cm = pushes["cm"]
    knee = JOINTS.index("knee")
    assert np.min(cm.values["omega_ext"][knee]) < -0.5          # the knee flexes first
    assert _first_rise(cm) > 0.1


def test_at_once_the_legs_extend_from_the_start_and_the_cm_rises_at_once(pushes):
    at_once = pushes["at-once"]
    for joint in EXTENDING_JOINTS:
        assert np.all(at_once.values["omega_ext"][JOINTS.index(joint)] >= -1e-6)
    assert np.all(at_once.values["v_cm"][1] >= -1e-6)
    assert _first_rise(at_once) < 0.5 * _first_rise(pushes["cm"])


def test_the_stricter_protocol_jumps_no_higher(pushes):
    assert pushes["at-once"].height <= pushes["cm"].height + 1e-4
    assert pushes["at-once"].height > 0.5 * pushes["cm"].height


def test_an_unknown_push_is_refused():
    with pytest.raises(InputError, match="push"):
        build_squat_jump(push="slow")
