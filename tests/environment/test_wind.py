"""Wind along the hill: the field, the relative velocity the aerodynamics see, the tangential
wind FIS measures, the hill size and the FIS compensation."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad

from ski_ocp.environment.aero import Hubbard1989Aero
from ski_ocp.environment.hill import Hill
from ski_ocp.environment.wind import WindField, fis_numbers, tangential_wind
from ski_ocp.jumper.model import Jumper
from ski_ocp.jumper.simulation import simulate_flight
from ski_ocp.jumper.takeoffs import TAKEOFFS, initial_state

FIELD = WindField((10.0, 40.0, 70.0), (0.0, -3.0, 1.5), (0.5, 0.0, -1.0))


def _flight(wind, aero=None):
    return simulate_flight(Jumper(wind=wind, aero=aero), Hill.k89(), TAKEOFFS["hubbard1989"])


def test_one_station_flies_like_the_constant_wind():
    one = _flight(WindField((40.0,), (-2.0,), (0.7,)))
    const = _flight((-2.0, 0.7))
    assert abs(one.distance - const.distance) < 1e-9


def test_two_stations_of_one_value_fly_like_the_constant_wind():
    two = _flight(WindField((20.0, 60.0), (1.5, 1.5), (-0.4, -0.4)))
    const = _flight((1.5, -0.4))
    assert abs(two.distance - const.distance) < 1e-9


@pytest.mark.parametrize("x", [-5.0, 10.0, 25.0, 40.0, 55.5, 70.0, 120.0])
def test_field_is_piecewise_linear_between_stations_and_constant_outside(x):
    expected = [np.interp(x, FIELD.x, FIELD.wx), np.interp(x, FIELD.x, FIELD.wy)]
    assert np.allclose(FIELD.at(x), expected, atol=1e-12)
    xs = ca.SX.sym("x")
    sym = ca.Function("w", [xs], [FIELD.at(xs)])
    assert np.allclose(np.array(sym(x).full()).ravel(), expected, atol=1e-12)


@pytest.mark.parametrize("x_cm", [-3.0, 10.0, 27.0, 40.0, 61.0, 95.0])
def test_aerodynamics_use_the_cm_velocity_relative_to_the_wind_at_the_cm(x_cm):
    jumper = Jumper(wind=FIELD)
    q, qd = initial_state(jumper, TAKEOFFS["hubbard1989"])
    q = q.copy()
    q[0] += x_cm - float(jumper.chain.com(q)[0])        # move the jumper: CM at x_cm
    qd = qd + np.array([0.3, -4.0, 0.1, -0.2, 0.3, 0.0])
    v_cm = np.asarray(jumper.chain.com_velocity(q, qd), dtype=float).ravel()
    w = np.array([np.interp(x_cm, FIELD.x, FIELD.wx), np.interp(x_cm, FIELD.x, FIELD.wy)])
    assert np.allclose(jumper.aero_state(q, qd)["u"], v_cm - w, atol=1e-12)


def test_wind_values_as_nlp_constants_give_the_built_in_field():
    """The symbolic station values (an NLP constant) give the loads of the numeric field."""
    jumper = Jumper(wind=FIELD)
    q, qd = initial_state(jumper, TAKEOFFS["hubbard1989"])
    qs, qds, c = ca.SX.sym("q", 6), ca.SX.sym("qd", 6), ca.SX.sym("c", 6)
    st = jumper.aero_expressions(qs, qds, wind_values=c)
    f = ca.Function("f", [qs, qds, c], [ca.vertcat(st["Fx"], st["Fy"], st["MB"])])
    other = FIELD.with_values([1.0, 2.0, -1.0, 0.0, 0.5, 0.3])
    for field in (FIELD, other):
        got = np.array(f(q, qd, field.values).full()).ravel()
        ref = Jumper(wind=field).aero_state(q, qd)
        assert np.allclose(got, [ref["Fx"], ref["Fy"], ref["MB"]], atol=1e-10)


def test_without_aerodynamic_loads_the_wind_changes_nothing():
    none = Hubbard1989Aero(lift_scale=0.0, drag_scale=0.0, pm_alpha=0.0, pm_phi=0.0)
    calm, windy = _flight((0.0, 0.0), none), _flight(FIELD, none)
    assert calm.touch_point is not None
    assert abs(calm.distance - windy.distance) < 1e-12
    assert np.array_equal(calm.q[:, -1], windy.q[:, -1])


def test_tangential_wind_is_the_component_along_the_path_tangent():
    """A ballistic path x = v0 t, y = -g t^2/2: tangent (v0, -g t) / |.| where x = x_m."""
    v0, g = 25.0, 9.81
    t = np.linspace(0.0, 3.0, 301)
    meas = tangential_wind(FIELD, v0 * t, np.full_like(t, v0), -g * t, t,
                           measure_at=(15.0, 40.0, 62.0, 90.0))
    for m in meas[:3]:
        tm = m["x_m"] / v0
        tangent = np.array([v0, -g * tm]) / math.hypot(v0, g * tm)
        w = np.array([np.interp(m["x_m"], FIELD.x, FIELD.wx),
                      np.interp(m["x_m"], FIELD.x, FIELD.wy)])
        assert m["passed"] and abs(m["t_s"] - tm) < 1e-12
        assert abs(m["tangential_mps"] - w @ tangent) < 1e-9
    assert not meas[3]["passed"] and meas[3]["tangential_mps"] is None   # 90 m not reached


def test_hill_size_of_k89_is_the_arc_from_f_to_l():
    hill = Hill.k89()
    prof = hill.profile
    xP = prof.P[0]
    knoll = quad(lambda x: math.hypot(1.0, float(prof.slope(np.array([x]))[0])), 0.0, xP,
                 epsabs=1e-12)[0]
    assert abs(hill.hill_size - (knoll + prof.l1 + prof.l2)) < 1e-3
    assert abs(hill.hill_size - 103.7) < 0.05


def test_fis_compensation_for_k89_is_twg_times_hs_minus_36_over_20():
    hill = Hill.k89()
    flight = _flight(FIELD)
    nums = fis_numbers(FIELD, hill.hill_size, flight.com[0], flight.com_velocity[0],
                       flight.com_velocity[1], flight.t)
    passed = [m["tangential_mps"] for m in nums["wind_measurements"] if m["passed"]]
    assert len(passed) == 5
    twg = float(np.mean(passed))
    assert abs(nums["wind_tangential_mean_mps"] - twg) < 1e-12
    assert abs(nums["fis_wind_compensation_m"] - twg * (hill.hill_size - 36.0) / 20.0) < 1e-12


def test_a_profile_without_landing_area_has_no_hill_size():
    x = np.linspace(0.0, 120.0, 200)
    hill = Hill.from_points(x, -0.5 * x)
    assert hill.hill_size is None
    assert fis_numbers(FIELD, None, x, np.ones_like(x), -np.ones_like(x))[
        "fis_wind_compensation_m"] is None


@pytest.mark.parametrize("x, wx", [((10.0, 10.0), (0.0, 1.0)), ((20.0, 10.0), (0.0, 1.0)),
                                   ((0.0, math.nan), (0.0, 1.0)), ((), ())])
def test_a_field_rejects_unordered_or_non_finite_or_no_stations(x, wx):
    with pytest.raises(ValueError):
        WindField(x, wx, (0.0,) * len(x))
